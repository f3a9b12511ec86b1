"""Self-contact detection: the model has no contact forces, so a rod that reaches itself is stopped.

The centreline is a polyline of N segments; two segments that are not neighbours along the rod
(separated by more than two diameters of arc length) come into contact when their distance
falls below the diameter.  The pairs are tested at once (vectorised), by the closest points of two
segments (clamped parameters on both).  A check that only needs to know whether some pair is
closer than a distance r first keeps the pairs whose midpoints are within r + h of each other (a
k-d tree, O(N log N)): two segments of length h whose midpoints are farther apart cannot come
closer than r.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def segment_distances(p: np.ndarray, q: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Distances between segments [p, q] and [r, s], element-wise; arrays of shape (..., 3)."""
    d1, d2, w = q - p, s - r, p - r
    a = np.einsum("...i,...i", d1, d1)
    e = np.einsum("...i,...i", d2, d2)
    b = np.einsum("...i,...i", d1, d2)
    c = np.einsum("...i,...i", d1, w)
    f = np.einsum("...i,...i", d2, w)
    den = a * e - b * b
    with np.errstate(invalid="ignore", divide="ignore"):
        t1 = np.where(den > 1e-14 * a * e, np.clip((b * f - c * e) / den, 0.0, 1.0), 0.0)
        t2 = (b * t1 + f) / e
        # clamp the second parameter and recompute the first for it
        t2c = np.clip(t2, 0.0, 1.0)
        t1 = np.where(t2 != t2c, np.clip((b * t2c - c) / a, 0.0, 1.0), t1)
    diff = (p + t1[..., None] * d1) - (r + t2c[..., None] * d2)
    return np.sqrt(np.einsum("...i,...i", diff, diff))


def closest_approach(positions: np.ndarray, diameter: float, h: float,
                     within: float | None = None):
    """Smallest distance between non-neighbouring segments and where it occurs.

    Parameters
    ----------
    positions : ndarray, shape (N + 1, 3)
        Node positions.
    diameter, h : float
        Rod diameter and segment length; segments closer than 2 d + h along the rod are
        neighbours and are not compared.
    within : float, optional
        Only distances below this one are wanted: pairs that cannot be closer are skipped.  The
        answer is exact when it is below ``within``; otherwise it is some distance >= ``within``
        (inf when no pair is left).  Default: all pairs.

    Returns
    -------
    distance : float
        Smallest distance (inf when no pair is compared).
    i, j : int
        The two segments (s in [i h, (i + 1) h] and [j h, (j + 1) h]).
    """
    n = positions.shape[0] - 1
    gap = int(np.ceil(2 * diameter / h)) + 1
    if within is None:
        i, j = np.triu_indices(n, k=gap + 1)
    else:
        mid = 0.5 * (positions[1:] + positions[:-1])
        pairs = cKDTree(mid).query_pairs(within + h, output_type="ndarray")
        i, j = pairs[pairs[:, 1] - pairs[:, 0] > gap].T     # query_pairs gives i < j
    if i.size == 0:
        return np.inf, -1, -1
    d = segment_distances(positions[i], positions[i + 1], positions[j], positions[j + 1])
    k = int(np.argmin(d))
    return float(d[k]), int(i[k]), int(j[k])
