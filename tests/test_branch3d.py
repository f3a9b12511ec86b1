"""Branches of 3D rest states in L_ee/L (`rodstab.stability.branch3d`): the unloaded clamped
rod's out-of-plane pitchfork against the spectral module's load-free limit."""
import numpy as np
import pytest

from rodstab.stability.branch3d import spatial_branch
from rodstab.stability.outofplane import load_free_stability
from rodstab.studies.common import paper_scene


def test_non_planar_branch_ends_at_the_spectral_limit_as_a_supercritical_pitchfork():
    """GJ/EI = 0.8.  Followed up in L_ee/L by the Chebyshev 3D statics, the non-planar branch
    exists just below the spectral module's load-free limit (0.410391) and has merged into the
    planar one just above it.  Its distance from its plane grows as the square root of the
    distance from the limit (the pitchfork's normal form: twice the distance, 1.992 times the
    square; asserted to 1 %), it is stable where the planar state is unstable, and the planar
    state is stable past the limit."""
    sc = paper_scene(0.5, 0.0)
    limit = float(load_free_stability(sc, ratios=(0.8,)).end_to_end_critical[0])
    values = [0.38, limit - 0.004, limit - 0.002, limit + 0.002]
    b = spatial_branch(sc, "prestress.end_to_end", values)
    assert np.all(np.isfinite(b.non_planarity[:3]))
    assert b.ended_at == pytest.approx(limit + 0.002)
    ratio = (b.non_planarity[1] / b.non_planarity[2]) ** 2
    assert ratio == pytest.approx(2.0, rel=0.01)
    assert np.all(b.growth[:3] < 0.0) and np.all(b.planar_growth[:3] > 0.0)
    assert b.planar_growth[3] < 0.0
    # the non-planar state relieves the compression: below the planar one's
    assert np.all(b.compression[:3] < b.planar_compression[:3])


def test_branch_in_gj_over_ei_ends_where_the_spectral_limit_passes_the_slack():
    """At L_ee/L = 0.45, followed in GJ/EI (through the shear modulus): the non-planar branch
    exists just below the ratio at which the spectral module's load-free limit equals 0.45
    (0.68830, by Brent's method on it) and has merged into the planar branch just above it;
    stable where the planar state is unstable."""
    from scipy.optimize import brentq
    sc = paper_scene(0.45, 0.0)
    G0, r0 = sc.rod.shear_modulus, sc.rod.GJ / sc.rod.EI1

    def limit_minus_slack(r):
        return float(load_free_stability(sc, ratios=(r,), e_min=0.3, e_max=0.7)
                     .end_to_end_critical[0]) - 0.45

    r_star = brentq(limit_minus_slack, 0.6, 0.75, xtol=1e-5)
    ratios = [0.55, r_star - 0.005, r_star + 0.005]
    b = spatial_branch(sc, "rod.shear_modulus", [G0 * r / r0 for r in ratios])
    assert np.all(np.isfinite(b.non_planarity[:2]))
    assert b.ended_at == pytest.approx(G0 * ratios[2] / r0)
    assert np.all(b.growth[:2] < 0.0) and np.all(b.planar_growth[:2] > 0.0)
    assert b.planar_growth[2] < 0.0
