"""Exponents of a sampled signal by the matrix-pencil method (Hua & Sarkar 1990).

A small perturbation of an equilibrium is a sum of modes c_k exp(lambda_k t); the pencil of two
shifted Hankel matrices of the samples has the eigenvalues z_k = exp(lambda_k dt), so growth rates
(Re lambda) and frequencies (Im lambda) come from one SVD and one small eigenproblem, with no
initial guess and no need for many periods (a least-squares fit of sinusoids needs both).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Exponents", "matrix_pencil", "leading"]


@dataclass(frozen=True)
class Exponents:
    """Modes of a signal x(t) ~ sum_k c_k exp(lambda_k t).

    Attributes
    ----------
    lam : ndarray of complex, shape (M,)
        Exponents (1/s): real part the growth rate, imaginary part the angular frequency.
    amplitude : ndarray, shape (M,)
        |c_k| at the first sample (units of the signal).
    residual : float
        RMS misfit of the model relative to the RMS of the signal.
    """

    lam: np.ndarray
    amplitude: np.ndarray
    residual: float


def matrix_pencil(t: np.ndarray, x: np.ndarray, *, order: int | None = None,
                  max_order: int = 12, rank_tol: float = 1e-6, samples: int = 400) -> Exponents:
    """Exponents of a uniformly sampled real signal.

    Parameters
    ----------
    t, x : ndarray, shape (n,)
        Uniform sample times (s) and values.
    order : int, optional
        Number of exponents; default: the numerical rank of the Hankel matrix (singular values
        above ``rank_tol`` of the largest), at most ``max_order``.
    samples : int
        The signal is decimated to about this many samples (the pencil costs O(n^3) and needs
        only a few samples per period of the modes of interest).
    """
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    step = max(1, x.size // samples)
    t, x = t[::step], x[::step]
    n = x.size
    if n < 8:
        raise ValueError(f"matrix_pencil needs at least 8 samples, got {n}")
    dt = t[1] - t[0]
    Lp = n // 3
    Y = np.lib.stride_tricks.sliding_window_view(x, Lp + 1)       # (n - Lp, Lp + 1)
    _, sv, Vh = np.linalg.svd(Y, full_matrices=False)
    if order is None:
        order = int(np.sum(sv > rank_tol * sv[0]))
    order = max(1, min(order, max_order, Lp))
    V = Vh[:order].conj().T                                         # (Lp + 1, M)
    z = np.linalg.eigvals(np.linalg.pinv(V[:-1]) @ V[1:])
    z = z[np.abs(z) > 1e-12]
    lam = np.log(z.astype(complex)) / dt
    # amplitudes by least squares on the Vandermonde basis
    A = np.power.outer(z, np.arange(n)).T                           # (n, M)
    c = np.linalg.lstsq(A, x.astype(complex), rcond=None)[0]
    fit = (A @ c).real
    rms = max(np.sqrt(np.mean(x ** 2)), 1e-300)
    return Exponents(lam=lam, amplitude=np.abs(c), residual=float(np.sqrt(np.mean((fit - x) ** 2)) / rms))


def leading(exps: Exponents, *, rel_amplitude: float = 1e-3, constant_below: float = 0.0) -> complex:
    """The exponent with the largest growth rate among the modes that carry at least
    ``rel_amplitude`` of the largest amplitude (spurious pencil roots carry almost none);
    of a conjugate pair, the member with positive frequency.

    Modes with |lambda| < ``constant_below`` are taken as the signal's constant part (a rest
    value) and skipped; NaN when no mode is left.
    """
    const = np.abs(exps.lam) < constant_below
    lam, amp = exps.lam[~const], exps.amplitude[~const]
    if lam.size == 0:
        return complex(np.nan, np.nan)
    lam = lam[amp >= rel_amplitude * np.max(amp)]
    k = int(np.argmax(lam.real + 1e-9 * np.abs(lam.imag) * (lam.imag > 0)))
    val = lam[k]
    return complex(val.real, abs(val.imag))
