"""Generalized-alpha coefficients for first-order systems.

Convention (Jansen, Whiting & Hulbert 2000, the first-order form of Chung & Hulbert 1993): for
M y' + G(y, t) = 0 a step from t_n to t_{n+1} = t_n + dt solves

    M ydot_{n+alpha_m} + G(y_{n+alpha_f}, t_{n+alpha_f}) = 0,
    y_{n+1} = y_n + dt ydot_n + gamma dt (ydot_{n+1} - ydot_n),
    x_{n+a} = x_n + a (x_{n+1} - x_n),

with alpha_m = (3 - rho) / (2 (1 + rho)), alpha_f = 1 / (1 + rho), gamma = 1/2 + alpha_m - alpha_f,
where rho = rho_inf is the spectral radius of the amplification matrix as omega dt -> infinity.
rho = 1 is the implicit midpoint rule (no numerical dissipation); rho = 0 annihilates the highest
modes in one step.  Second order holds when gamma = 1/2 + alpha_m - alpha_f, unconditional
stability when alpha_m >= alpha_f >= 1/2.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GeneralizedAlpha:
    """Validated generalized-alpha parameters built from ``rho_inf`` (see module docstring)."""

    rho_inf: float
    alpha_m: float
    alpha_f: float
    gamma: float

    @classmethod
    def from_rho_inf(cls, rho_inf: float) -> "GeneralizedAlpha":
        """Parameters of the second-order, unconditionally stable family for rho_inf in [0, 1]."""
        if not 0.0 <= rho_inf <= 1.0:
            raise ValueError(f"numerics.rho_inf: must be in [0, 1], got {rho_inf:g}")
        alpha_m = 0.5 * (3.0 - rho_inf) / (1.0 + rho_inf)
        alpha_f = 1.0 / (1.0 + rho_inf)
        return cls(rho_inf, alpha_m, alpha_f, 0.5 + alpha_m - alpha_f)

    def __post_init__(self):
        if abs(self.gamma - (0.5 + self.alpha_m - self.alpha_f)) > 1e-14:
            raise ValueError("generalized-alpha: gamma != 1/2 + alpha_m - alpha_f (not second order)")
        if not self.alpha_m >= self.alpha_f >= 0.5:
            raise ValueError("generalized-alpha: needs alpha_m >= alpha_f >= 1/2 for unconditional stability")
