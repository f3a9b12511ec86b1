"""Generalized-alpha coefficients: the amplification matrix of the scheme on y' = i w y."""
import numpy as np
import pytest

from rodstab.galpha import GeneralizedAlpha


def amplification(ga, z):
    """Amplification matrix of (y, ydot) for y' = lam y, z = lam dt (independent derivation)."""
    am, af, g = ga.alpha_m, ga.alpha_f, ga.gamma
    # unknowns (y1, yd1): am yd1 + (1-am) yd0 = lam (af y1 + (1-af) y0)
    #                     y1 = y0 + dt((1-g) yd0 + g yd1)      (dt = 1, lam = z)
    A = np.array([[-af * z, am], [1.0, -g]], dtype=complex)
    B = np.array([[(1 - af) * z, -(1 - am)], [1.0, 1 - g]], dtype=complex)
    return np.linalg.solve(A, B)


@pytest.mark.parametrize("rho", [0.0, 0.3, 0.5, 0.8, 1.0])
def test_spectral_radius_at_infinity_is_rho_inf(rho):
    ga = GeneralizedAlpha.from_rho_inf(rho)
    # the limit is a double root -rho (a Jordan block): its two roots split as z^(-1/2), their
    # product |det| converges to rho^2 as 1/z
    amp = amplification(ga, 1j * 1e8)
    assert abs(np.linalg.det(amp)) == pytest.approx(rho ** 2, abs=1e-6)
    assert max(abs(np.linalg.eigvals(amp))) == pytest.approx(rho, abs=1e-3)


@pytest.mark.parametrize("rho", [0.0, 0.5, 1.0])
def test_second_order_phase_and_stability(rho):
    ga = GeneralizedAlpha.from_rho_inf(rho)
    errs = []
    for z in (0.1, 0.05):
        lam = np.linalg.eigvals(amplification(ga, 1j * z))
        principal = lam[np.argmin(abs(lam - np.exp(1j * z)))]
        errs.append(abs(principal - np.exp(1j * z)))
    # local error O(z^3): halving z divides it by 8
    assert np.log2(errs[0] / errs[1]) == pytest.approx(3.0, abs=0.1)
    for z in np.logspace(-3, 4, 50):
        assert max(abs(np.linalg.eigvals(amplification(ga, 1j * z)))) <= 1 + 1e-12


def test_bad_rho_is_rejected():
    with pytest.raises(ValueError, match="rho_inf"):
        GeneralizedAlpha.from_rho_inf(1.5)
