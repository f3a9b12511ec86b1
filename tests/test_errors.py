"""The error types say what ended a computation: a failed iteration says where, a search that
found nothing and an unresolved spectrum say what they found, with no iteration or residual."""
import pytest

from rodstab.errors import ConvergenceError, NothingFound, UnresolvedSpectrum
from rodstab.scene import scene_from_dict
from rodstab.stability import critical_load
from rodstab.stability.bifurcation import NoInstability

BECK_UNIT = {"rod": {"length": 1.0, "mass_per_length": 1.0, "bending_stiffness": 1.0,
                     "diameter": 1e-8},
             "ends": {"left": "clamped", "right": "free"}, "loads": {"tip_follower": 1.0}}


def test_a_failed_iteration_says_where():
    exc = ConvergenceError("Newton diverged", time=0.25, iteration=5, residual=2.8e12)
    assert str(exc) == "Newton diverged (t = 0.25 s, Newton iteration 5, residual 2.800e+12)"
    assert (exc.time, exc.iteration, exc.residual) == (0.25, 5, 2.8e12)


def test_a_search_that_found_nothing_says_only_that():
    # Beck's column flutters at 20.05 EI/L^2 (mpmath, test_stability_linear): a search that
    # stops at 15 finds the column stable, a physical answer with no failed iteration
    scene = scene_from_dict(BECK_UNIT)
    with pytest.raises(NoInstability) as info:
        critical_load(scene, load_max=15.0, N=24)
    exc = info.value
    assert isinstance(exc, NothingFound) and isinstance(exc, ConvergenceError)
    assert str(exc).startswith("stable up to tip_follower = 15")
    assert "Newton" not in str(exc) and "residual" not in str(exc)
    assert exc.iteration is None and exc.residual is None


def test_an_unresolved_spectrum_keeps_its_resolution_and_partial_result():
    exc = UnresolvedSpectrum("no eigenvalue agrees between N = 8 and 12", N=8, partial="sp")
    assert str(exc) == "no eigenvalue agrees between N = 8 and 12"
    assert exc.N == 8 and exc.partial == "sp" and isinstance(exc, ConvergenceError)
