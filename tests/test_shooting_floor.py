"""Shooting stops at the period map's rounding floor, and only there.

The map is the exact flow of the Hopf normal form r' = r (1 - r^2), theta' = 1 (its cycle r = 1
has the period 2 pi), with an error of fixed size and alternating sign added to the end state of
each integration: the stand-in for the step solves' noise summed over a long period, which no
Newton correction can remove.
"""
import numpy as np
import pytest

from rodstab.errors import ConvergenceError
from rodstab.orbit.shooting import ROUNDOFF_FLOOR, SHOOTING_RTOL, shoot


def _flow(x, t):
    r0, th0 = np.hypot(*x), np.arctan2(x[1], x[0])
    r = (1.0 + (r0 ** -2 - 1.0) * np.exp(-2.0 * t)) ** -0.5
    return r * np.array([np.cos(th0 + t), np.sin(th0 + t)])


def _field(x):
    r2 = x @ x
    return np.array([x[0] * (1 - r2) - x[1], x[1] * (1 - r2) + x[0]])


class _NoisyNormalForm:
    """What `shoot` asks of a period map, for a state of one node with two unknowns."""

    nodes, nc, size = 1, 2, 2
    comps = np.arange(2)
    y_scale = np.ones(2)

    class stepper:
        T = 1.0

    def __init__(self, noise: float):
        self.noise, self.calls = noise, 0

    def unpack(self, x):
        return x[None, :], _field(x)[None, :]

    def advance(self, x, T, linearise=False):
        self.x, self.T = np.array(x, float), float(T)
        self.calls += 1
        return _flow(self.x, self.T) + self.noise * (-1) ** self.calls * np.array([1.0, -1.0])

    def tangent(self, v, dT=None):
        h = 1e-6
        jac = np.column_stack([(_flow(self.x + h * e, self.T) - _flow(self.x - h * e, self.T))
                               / (2 * h) for e in np.eye(2)])
        out = jac @ v
        if dT is not None:
            out = out + _field(_flow(self.x, self.T)) * dT[0]
        return out


def test_shooting_stops_at_a_noise_floor_below_its_bound():
    """Noise of 1e-8 (10 rtol, under ROUNDOFF_FLOOR rtol): Newton stops once a correction no
    longer halves the residual, on the cycle to the noise (period 2 pi to 1e-7)."""
    result = shoot(_NoisyNormalForm(1e-8), np.array([1.2, 0.1]), 6.0)
    assert SHOOTING_RTOL < result.residual < ROUNDOFF_FLOOR * SHOOTING_RTOL
    assert result.period == pytest.approx(2 * np.pi, rel=1e-7)
    assert np.hypot(*result.state) == pytest.approx(1.0, abs=1e-7)


def test_shooting_still_fails_above_the_floor():
    """Noise of 1e-6, above ROUNDOFF_FLOOR rtol: not converged, and it says so."""
    with pytest.raises(ConvergenceError, match="did not converge"):
        shoot(_NoisyNormalForm(1e-6), np.array([1.2, 0.1]), 6.0)


@pytest.mark.parametrize("from_run", [True, False])
def test_failure_from_far_speaks_of_the_time_run_only_when_the_guess_came_from_one(from_run):
    """A guess far from closing (r = 0.3 grows to about 1 in a period) that Newton is not
    allowed to correct: the message gives the distance, and the advice to run longer only
    when the guess is a time run's state (a resampled or predicted cycle has no run to
    lengthen)."""
    with pytest.raises(ConvergenceError, match="away from closing") as failure:
        shoot(_NoisyNormalForm(0.0), np.array([0.3, 0.0]), 6.0, max_newton=0,
              from_run=from_run)
    assert ("raise numerics.t_end" in str(failure.value)) == from_run
