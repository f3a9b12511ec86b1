"""Shared scenes and helpers for the tests."""
import os

# The tests solve many small dense and banded systems; BLAS threads only contend on 2 cores.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from rodstab.scene import scene_from_dict  # noqa: E402


def unit_rod(**sections):
    """A dimensionless rod (L = m = EI = 1, thin: d = 1e-3) with the given extra sections."""
    data = {"rod": {"length": 1.0, "bending_stiffness": 1.0, "mass_per_length": 1.0,
                    "diameter": 1e-3}}
    for key, value in sections.items():
        data.setdefault(key, {}).update(value)
    return scene_from_dict(data)


def cantilever_mode(beta, s):
    """Euler-Bernoulli clamped-free mode w(s) and slope w'(s) for root beta (L = 1)."""
    sig = (np.cosh(beta) + np.cos(beta)) / (np.sinh(beta) + np.sin(beta))
    w = np.cosh(beta * s) - np.cos(beta * s) - sig * (np.sinh(beta * s) - np.sin(beta * s))
    dw = beta * (np.sinh(beta * s) + np.sin(beta * s) - sig * (np.cosh(beta * s) - np.cos(beta * s)))
    return w, dw


def velocity_start(slope, component="in"):
    """Initial state at rest in the straight shape with a transverse velocity field.

    The angular velocity is the slope of the velocity profile and the velocity is its
    trapezoidal integral, so the discrete constraint E3 holds exactly.
    """
    n = slope.size
    h = 1.0 / (n - 1)
    y = np.zeros((n, 12))
    integral = np.concatenate([[0.0], np.cumsum(0.5 * h * (slope[1:] + slope[:-1]))])
    if component == "in":          # v1 with w2 = dv1/ds
        y[:, 4], y[:, 0] = slope, integral
    else:                          # v2 with w1 = -dv2/ds
        y[:, 3], y[:, 1] = -slope, integral
    return y


@pytest.fixture
def cantilever():
    return unit_rod(ends={"left": "clamped", "right": "free"})
