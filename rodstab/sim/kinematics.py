"""Shape reconstruction from the body-frame curvature, consistent with the box scheme.

On interval i the curvature is the interval value k_bar_i; the frame turns by the exact rotation
exp(h k_bar_i) across it and the position advances by h along the tangent of the interval's
midpoint frame, Lambda_{i-1} exp(h k_bar_i / 2) e3.  In the plane this is theta_i = theta_{i-1} +
h k2_bar_i and x, z advance by h (sin, cos) of the mean angle: the same equations the static
solver imposes, so a static state reconstructs exactly onto its clamps.

Frames are accumulated along s by a parallel prefix product (log2 N batched matrix products),
not by a loop over grid points.
"""
from __future__ import annotations

import numpy as np


def rotation_exp(phi: np.ndarray) -> np.ndarray:
    """Rotation matrices exp(skew(phi)) by Rodrigues' formula; phi (n, 3) -> (n, 3, 3)."""
    angle = np.linalg.norm(phi, axis=1)
    small = angle < 1e-8
    safe = np.where(small, 1.0, angle)
    a = np.where(small, 1.0 - angle ** 2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - angle ** 2 / 24.0, (1.0 - np.cos(safe)) / safe ** 2)
    from .discrete import skew
    S = skew(phi)
    return np.eye(3)[None] + a[:, None, None] * S + b[:, None, None] * (S @ S)


def prefix_products(mats: np.ndarray) -> np.ndarray:
    """Cumulative products P_i = M_0 M_1 ... M_i of (n, 3, 3) matrices (Hillis-Steele scan)."""
    out = mats.copy()
    shift = 1
    n = out.shape[0]
    while shift < n:
        out[shift:] = out[:-shift] @ out[shift:]
        shift *= 2
    return out


def reconstruct(kappa_bar: np.ndarray, h: float, frame0: np.ndarray, r0: np.ndarray):
    """Frames and positions at the nodes from interval curvatures.

    Parameters
    ----------
    kappa_bar : ndarray, shape (N, 3)
        Interval curvature (body frame).
    h : float
        Interval length.
    frame0 : ndarray, shape (3, 3)
        Lambda at s = 0 (columns a1, a2, a3 in inertial components).
    r0 : ndarray, shape (3,)
        Position at s = 0.

    Returns
    -------
    frames : ndarray, shape (N + 1, 3, 3)
    positions : ndarray, shape (N + 1, 3)
    """
    steps = rotation_exp(h * kappa_bar)
    half = rotation_exp(0.5 * h * kappa_bar)
    frames = np.empty((kappa_bar.shape[0] + 1, 3, 3))
    frames[0] = frame0
    frames[1:] = frame0[None] @ prefix_products(steps)
    tangents = (frames[:-1] @ half)[:, :, 2]
    positions = np.empty((kappa_bar.shape[0] + 1, 3))
    positions[0] = r0
    positions[1:] = r0 + h * np.cumsum(tangents, axis=0)
    return frames, positions


def reconstruct_planar(k2_bar: np.ndarray, h: float, theta0: float, r0: np.ndarray,
                       weight: float = 0.5):
    """Planar version: angles theta (N + 1,) and positions (N + 1, 3) in the (e1, e3) plane.

    The tangent of interval i is taken at theta_{i-1} + weight h k2_bar_i (the interval weight
    of the box scheme; 1/2 is the midpoint).
    """
    theta = np.concatenate([[theta0], theta0 + h * np.cumsum(k2_bar)])
    mean = theta[:-1] + weight * h * k2_bar
    pos = np.zeros((theta.size, 3))
    pos[0] = r0
    pos[1:, 0] = r0[0] + h * np.cumsum(np.sin(mean))
    pos[1:, 2] = r0[2] + h * np.cumsum(np.cos(mean))
    return theta, pos


def principal_plane(cross: np.ndarray) -> tuple[np.ndarray, float]:
    """The plane through the chord (the e3 axis) that best holds a set of points.

    Parameters
    ----------
    cross : ndarray, shape (..., 2)
        Cross-plane coordinates (R1, R2) of the points (m).

    Returns
    -------
    normal : ndarray, shape (2,)
        Unit normal of the plane in the (e1, e2) plane: the points' distances from it are
        ``cross @ normal``.
    angle : float
        Degrees in [0, 180) about the chord from the (e1, e3) plane.
    """
    flat = np.asarray(cross, float).reshape(-1, 2)
    _, vecs = np.linalg.eigh(flat.T @ flat)
    return vecs[:, 0], float(np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1]))) % 180.0
