"""Regime classification of the 3D study on synthetic mid-span tracks with known answers."""
import numpy as np
import pytest

from rodstab.studies.regimes3d import classify, non_planarity

L = 8.0
t = np.linspace(0.0, 20.0, 2001)


def test_swirl_rate_is_the_rotation_frequency():
    f = 0.2420  # Hz, a rigid rotation about the chord at radius 2.9 m
    mid = np.stack([2.9 * np.cos(2 * np.pi * f * t), 2.9 * np.sin(2 * np.pi * f * t),
                    0 * t], axis=1)
    res = classify(t, mid, np.full(t.size, 0.3), L)
    assert res["regime"] == "swirling"
    assert res["frequency_hz"] == pytest.approx(f, rel=1e-3)


def test_turned_planar_state_is_planar_and_beating_frequency():
    # planar beating in a plane turned by 0.3 rad about the chord (the neutral rotation)
    x = 2.0 + 0.5 * np.sin(2 * np.pi * 1.1 * t)
    mid = np.stack([x * np.cos(0.3), x * np.sin(0.3), 0 * t], axis=1)
    res = classify(t, mid, np.zeros(t.size), L)
    assert res["regime"] == "planar beating"
    assert res["frequency_hz"] == pytest.approx(1.1, rel=1e-2)
    shapes = np.zeros((3, 11, 3))
    s = np.linspace(0, 1, 11)
    shapes[:, :, 0] = np.sin(np.pi * s) * np.cos(0.3)
    shapes[:, :, 1] = np.sin(np.pi * s) * np.sin(0.3)
    assert non_planarity(shapes) < 1e-15
