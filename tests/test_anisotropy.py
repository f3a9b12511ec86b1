"""Unequal bending stiffnesses: Beck's and Leipholz's columns lose stability in the softer plane,
at the closed-form load of that plane's stiffness (mpmath, `rodstab.reference`).

The closed forms are for Euler-Bernoulli beams; the Kirchhoff rod carries rotary inertia, which
moves a flutter load by the order of (r_g / L)^2 = 9e-8 for this section: measured 9.8e-7 below
Beck's load for the isotropic rod at every Chebyshev degree from 32 to 64, and 9.8e-9 for a
rod ten times longer (the 1/L^2 of rotary inertia); hence the 1e-5.
"""
import pytest

from rodstab import reference
from rodstab.scene import scene_from_dict
from rodstab.stability import critical_load
from rodstab.stability.outofplane import critical_load_3d, critical_load_out_of_plane

I1 = 4.24e-10


def _column(I2, load):
    return scene_from_dict({"rod": {"I1": I1, "I2": I2},
                            "ends": {"left": "clamped", "right": "free"},
                            "loads": {load: 1.0}})


@pytest.mark.parametrize("load, closed_form, exponent", [
    ("tip_follower", reference.beck_critical_load, 2),
    ("follower_density", reference.leipholz_critical_load, 3)])
@pytest.mark.parametrize("ratio", [2.0, 0.5])
def test_follower_columns_flutter_in_the_softer_plane(load, closed_form, exponent, ratio):
    """I2 = 2 I1: the out-of-plane family (bending about a1, EI1) goes first, at p_cr EI1 / L^k;
    I2 = I1 / 2: the in-plane one, at p_cr EI2 / L^k; each family alone flutters at its own."""
    sc = _column(ratio * I1, load)
    L, rod = sc.rod.length, sc.rod
    p_cr = float(closed_form()[0])
    cp = critical_load_3d(sc, load)
    soft = "out-of-plane" if ratio > 1 else "in-plane"
    EI = {"out-of-plane": rod.EI1, "in-plane": rod.EI2}
    assert cp.family == soft and cp.kind == "flutter"
    assert cp.value == pytest.approx(p_cr * EI[soft] / L ** exponent, rel=1e-5)
    # each family on its own, the stiffer one past the first loss
    inplane = critical_load(sc, load)
    outplane = critical_load_out_of_plane(sc, load)
    assert inplane.value == pytest.approx(p_cr * rod.EI2 / L ** exponent, rel=1e-5)
    assert outplane.value == pytest.approx(p_cr * rod.EI1 / L ** exponent, rel=1e-5)
    assert inplane.kind == outplane.kind == "flutter"
