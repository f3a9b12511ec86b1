"""Local error control in time for the generalized-alpha steps.

**The error constant.** On y' = lambda y the principal root R(z), z = lambda dt, of the first-order
generalized-alpha scheme (`rodstab.galpha`) satisfies, with x = R - 1,

    x (1 + alpha_m x) = z (1 + alpha_f x)(1 + gamma x),

whose series is x = z + z^2 / 2 + b z^3 + ..., b = (alpha_f + gamma) / 2 + alpha_f gamma - alpha_m.
A step therefore commits the local error C dt^3 y''' with C = b - 1/6 (1/12 for rho_inf = 1, the
midpoint rule; 1/9 for rho_inf = 0.5).

**The rates on variable steps.** The scheme's rates ydot_n approximate y' not at t_n but at
t_n + delta dt, delta = alpha_f - alpha_m (the stage equation M ydot_{n+alpha_m} = -G(y_{n+alpha_f})
holds to second order only so).  A step of another length therefore needs rates shifted to it,
ydot_n += delta (dt_new - dt_old) y''; without that shift each change of step commits an error of
order delta y'' dt^2 (first order), which excites the scheme's parasitic root (1 - 1/alpha_m per
step) and which a controller reacting to it would only make worse by shrinking the step again.

**The estimate.** The second divided difference of the rates over the last three accepted steps,
at their shifted times, estimates y''' to first order on variable steps; the estimate of the
step's error is |C| dt^3 |y'''|.  It costs a few vector operations and no extra solve (the
Milne-device idea, applied to the rates the scheme already carries).

**The norm.** Only components whose own time derivative shapes the motion count: the curvatures
always, the velocities when the rod has mass (an overdamped rod's v is algebraic; the angular
velocities, whose rotary inertia is negligible, follow the curvature's rate).  Each is
weighed as solve_ivp does, |e_i| / (rtol (|y_i| + s_i)), with s_i the simulator's scale of that
unknown; the step is accepted when the root mean square is <= 1.

**The controller.** The requested step dt is both the output step (records stay on its grid)
and the largest step: each output interval is cut into k equal sub-steps, k chosen from the last
errors by the elementary controller h_new = h min(2, max(0.2, 0.9 err^(-1/3))).  A sub-step whose
error exceeds 1, or whose Newton solve fails, is rejected and the rest of the interval is cut
finer.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..galpha import GeneralizedAlpha

SAFETY = 0.9
MAX_GROWTH = 2.0
MAX_SHRINK = 0.2
FAILED_SOLVE_SHRINK = 0.25
FIRST_STEP = 0.01           # of the output step, while there is no history to estimate from


def error_constant(ga: GeneralizedAlpha) -> float:
    """C in the local error C dt^3 y''' of one step (see the module docstring)."""
    b = 0.5 * (ga.alpha_f + ga.gamma) + ga.alpha_f * ga.gamma - ga.alpha_m
    return b - 1.0 / 6.0


def third_derivative(rates: tuple, steps: tuple) -> np.ndarray:
    """y''' from the rates at three successive accepted times (second divided difference).

    Parameters
    ----------
    rates : (ydot_{n-1}, ydot_n, ydot_{n+1})
    steps : (h_{n-1}, h_n)
        The two step lengths between them.
    """
    u0, u1, u2 = rates
    h0, h1 = steps
    return 2.0 * ((u2 - u1) / h1 - (u1 - u0) / h0) / (h0 + h1)


@dataclass
class StepController:
    """Chooses the sub-steps of each output interval to keep the local error below ``rtol``.

    Parameters
    ----------
    rtol : float
        Relative tolerance of the local error per step.
    ga : GeneralizedAlpha
        The scheme (its error constant).
    columns : ndarray of int
        Columns of the nodal state that enter the error norm.
    scale : ndarray
        The simulator's scale of each of those columns (the absolute part of the weights).
    """

    rtol: float
    ga: GeneralizedAlpha
    columns: np.ndarray
    scale: np.ndarray
    step: float | None = None                 # the next sub-step the controller proposes
    history: tuple | None = None              # (ydot_{n-1}, h_{n-1}) of the last accepted step
    stats: dict = field(default_factory=lambda: dict(accepted=0, rejected=0, max_error=0.0,
                                                     smallest_step=math.inf))

    def __post_init__(self):
        self.constant = abs(error_constant(self.ga))
        self.shift = self.ga.alpha_f - self.ga.alpha_m

    def shifted_rates(self, yd: np.ndarray, h_from: float, h_to: float) -> np.ndarray:
        """The rates yd, consistent with steps of h_from, made consistent with steps of h_to."""
        if self.history is None or h_to == h_from:
            return yd
        yd_prev, h_prev = self.history
        second = (yd - yd_prev) / (h_prev + self.shift * (h_from - h_prev))
        return yd + self.shift * (h_to - h_from) * second

    def substeps(self, interval: float) -> int:
        """Number of equal sub-steps for an interval of this length.  Before any error could be
        estimated (it needs two steps of history) the steps are ``FIRST_STEP`` of the interval,
        from which the controller grows them at most twofold per step."""
        if self.step is None:
            return math.ceil(1.0 / FIRST_STEP)
        return max(1, math.ceil(interval / self.step * (1 - 1e-9)))

    def error(self, y1: np.ndarray, yd0: np.ndarray, yd1: np.ndarray, h: float) -> float | None:
        """Weighted RMS norm of the estimated local error of the step h that ended at y1
        (None before two steps of history exist)."""
        if self.history is None:
            return None
        yd_prev, h_prev = self.history
        c = self.columns
        spacing = h_prev + self.shift * (h - h_prev)        # between the shifted rate times
        y3 = third_derivative((yd_prev[:, c], yd0[:, c], yd1[:, c]), (spacing, h))
        weight = self.rtol * (np.abs(y1[:, c]) + self.scale)
        return float(np.sqrt(np.mean((self.constant * h ** 3 * y3 / weight) ** 2)))

    def accept(self, yd0: np.ndarray, h: float, err: float | None) -> None:
        """Record an accepted step of length h that started with the rates yd0."""
        self.history = (yd0, h)
        self.stats["accepted"] += 1
        self.stats["smallest_step"] = min(self.stats["smallest_step"], h)
        if err is not None:
            self.stats["max_error"] = max(self.stats["max_error"], err)
            self.step = h * self._factor(err)

    def reject(self, h: float, err: float | None) -> None:
        """A step of length h failed (err > 1, or no Newton convergence when err is None)."""
        self.stats["rejected"] += 1
        factor = FAILED_SOLVE_SHRINK if err is None else min(SAFETY, self._factor(err))
        self.step = h * factor

    @staticmethod
    def _factor(err: float) -> float:
        if err == 0.0:
            return MAX_GROWTH
        return min(MAX_GROWTH, max(MAX_SHRINK, SAFETY * err ** (-1.0 / 3.0)))
