"""Shooting with the period held and the load the unknown, against a closed form.

The map is the exact flow of r' = r (mu - r^2), theta' = 1 + r^2, whose cycle r^2 = mu has the
period T = 2 pi / (1 + mu): held at T, the load is mu = 2 pi / T - 1, and along the branch of
held period dmu/dT = -2 pi / T^2.
"""
import numpy as np
import pytest

from rodstab.orbit.shooting import period_tangent, shoot
from test_shooting_floor import _NoisyNormalForm


def _flow(x, t, mu):
    q0, th0 = x @ x, np.arctan2(x[1], x[0])
    grow = np.exp(2.0 * mu * t)
    q = mu * q0 * grow / (mu + q0 * (grow - 1.0))
    th = th0 + t + 0.5 * np.log1p(q0 * (grow - 1.0) / mu)
    return np.sqrt(q) * np.array([np.cos(th), np.sin(th)])


def _field(x, mu):
    q = x @ x
    return np.array([x[0] * (mu - q) - x[1] * (1 + q), x[1] * (mu - q) + x[0] * (1 + q)])


class _NormalForm(_NoisyNormalForm):
    """What `shoot` asks of a period map with a load, for one node with two unknowns (the
    noisy normal form's layout, without noise)."""

    def __init__(self):
        self.param, self.value = None, None

    def set_param(self, name, value):
        self.param, self.value = name, float(value)

    def unpack(self, x):
        return x[None, :], _field(x, self.value)[None, :]

    def advance(self, x, T, linearise=False):
        self.x, self.T = np.array(x, float), float(T)
        return _flow(self.x, self.T, self.value)

    def tangent(self, v, dT=None, dparam=None):
        h, mu = 1e-6, self.value
        jac = np.column_stack([(_flow(self.x + h * e, self.T, mu)
                                - _flow(self.x - h * e, self.T, mu)) / (2 * h)
                               for e in np.eye(2)])
        out = jac @ v
        if dT is not None:
            out = out + _field(_flow(self.x, self.T, mu), mu) * dT[0]
        if dparam is not None:
            d_mu = (_flow(self.x, self.T, mu + h) - _flow(self.x, self.T, mu - h)) / (2 * h)
            out = out + d_mu * dparam[0]
        return out


def test_held_period_gives_the_load_of_the_closed_form():
    """Held at T = 2 pi / 1.5 from mu = 0.4 and a guess off the cycle: mu = 0.5 to 1e-8, on the
    cycle r^2 = mu, and the period tangent's dmu/dT = -2 pi / T^2 to 1e-5."""
    pmap = _NormalForm()
    pmap.set_param("follower_density", 0.4)
    T = 2 * np.pi / 1.5
    result = shoot(pmap, np.array([0.6, 0.1]), T, free_load=True)
    assert result.period == T
    assert result.load == pytest.approx(0.5, abs=1e-8)
    assert pmap.value == result.load
    assert result.state @ result.state == pytest.approx(0.5, abs=1e-8)
    pmap.advance(result.state, result.period, linearise=True)
    _, slope, _ = period_tangent(pmap, result)
    assert slope == pytest.approx(-2 * np.pi / T ** 2, rel=1e-5)


def test_symmetric_shooting_finds_half_the_period_of_the_closed_form():
    """The cycle is its own image under x -> -x half a period later: shot on S P(x, T/2) = x
    with S = -1 (period free, mu = 0.5), the half period is pi / (1 + mu) to 1e-8."""
    pmap = _NormalForm()
    pmap.set_param("follower_density", 0.5)
    result = shoot(pmap, np.array([0.6, 0.1]), 2.0, symmetry=np.negative)
    assert result.period == pytest.approx(np.pi / 1.5, abs=1e-8)
    assert result.state @ result.state == pytest.approx(0.5, abs=1e-8)
