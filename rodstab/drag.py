"""Drag laws in the body frame, paper Eqs. 7 (Stokes) and 8 (Morrison).

With the tangent t = a3, the body components of the velocity split into v_perp = (v1, v2, 0) and
v . t = v3.  Each law returns the force per unit length and its derivative with respect to v, both
evaluated at many points at once:

    force(v) -> F, shape (n, 3);  jacobian(v) -> dF/dv, shape (n, 3, 3).

Laws are registered by name in `DRAG_LAWS`; a scene picks one with ``drag.law``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

# Morrison's |v_perp| is not differentiable at rest; Newton needs a derivative there, so the
# magnitude is regularised as sqrt(|v_perp|^2 + eps^2) with eps far below any resolved velocity.
MORRISON_EPS = 1e-12


@dataclass(frozen=True)
class DragLaw:
    """A drag law: ``force(v, c)`` and ``jacobian(v, c)`` with c = (cn, ct) the prefactors
    cn = rho_f d Cn / 2 and ct = pi rho_f d Ct / 2."""

    name: str
    force: Callable[[np.ndarray, tuple[float, float]], np.ndarray]
    jacobian: Callable[[np.ndarray, tuple[float, float]], np.ndarray]
    linear: bool

    @property
    def acts(self) -> bool:
        """It exerts a force on a moving rod (every law but ``none``)."""
        return self.name != "none"

    @property
    def damps_at_rest(self) -> bool:
        """Its linearisation about a rod at rest is not zero (Stokes; Morrison's is)."""
        return self.acts and self.linear


def _stokes_force(v, c):
    cn, ct = c
    return -np.stack([cn * v[:, 0], cn * v[:, 1], ct * v[:, 2]], axis=1)


def _stokes_jacobian(v, c):
    cn, ct = c
    jac = np.zeros((v.shape[0], 3, 3))
    jac[:, 0, 0] = -cn
    jac[:, 1, 1] = -cn
    jac[:, 2, 2] = -ct
    return jac


def _perp_speed(v):
    return np.sqrt(v[:, 0] ** 2 + v[:, 1] ** 2 + MORRISON_EPS ** 2)


def _morrison_force(v, c):
    cn, ct = c
    w = _perp_speed(v)
    return -np.stack([cn * w * v[:, 0], cn * w * v[:, 1], ct * w * v[:, 2]], axis=1)


def _morrison_jacobian(v, c):
    cn, ct = c
    w = _perp_speed(v)
    dw = np.stack([v[:, 0] / w, v[:, 1] / w, np.zeros_like(w)], axis=1)  # d|v_perp|/dv
    coef = np.array([cn, cn, ct])
    jac = -(coef[None, :, None] * v[:, :, None]) * dw[:, None, :]
    idx = np.arange(3)
    jac[:, idx, idx] -= coef[None, :] * w[:, None]
    return jac


def _none_force(v, c):
    return np.zeros_like(v)


def _none_jacobian(v, c):
    return np.zeros((v.shape[0], 3, 3))


DRAG_LAWS: dict[str, DragLaw] = {
    "none": DragLaw("none", _none_force, _none_jacobian, linear=True),
    "stokes": DragLaw("stokes", _stokes_force, _stokes_jacobian, linear=True),
    "morrison": DragLaw("morrison", _morrison_force, _morrison_jacobian, linear=False),
}


def drag_prefactors(drag, diameter: float) -> tuple[float, float]:
    """(cn, ct) = (rho_f d Cn / 2, pi rho_f d Ct / 2) of a scene's `Drag` section."""
    half = 0.5 * drag.fluid_density * diameter
    return half * drag.Cn, half * np.pi * drag.Ct
