"""Spectral accuracy of the Chebyshev kernels on smooth functions."""
import numpy as np
import pytest

from rodstab.stability import cheb


@pytest.mark.parametrize("L", [1.0, 8.0])
def test_derivative_spectral_accuracy(L):
    errors = []
    for N in (8, 16, 24, 32):
        s = cheb.points(N, L)
        f = np.exp(np.sin(2.0 * s / L))
        df = np.cos(2.0 * s / L) * (2.0 / L) * f
        errors.append(np.max(np.abs(cheb.diff_matrix(N, L) @ f - df)) * L)
    assert errors[-1] < 1e-12
    assert errors[1] < 1e-3 * errors[0]  # geometric decay, not algebraic


def test_points_and_ends():
    s = cheb.points(10, 3.0)
    assert s[0] == 0.0 and s[-1] == 3.0
    assert np.all(np.diff(s) > 0)
    assert np.allclose(s + s[::-1], 3.0, atol=1e-15)


def test_second_derivative_and_boundary_rows():
    N, L = 30, 2.0
    s = cheb.points(N, L)
    f = np.sin(3 * s)
    I, D, D2 = cheb.diff_matrices(N, L, 2)
    assert np.max(np.abs(D2 @ f + 9 * f)) < 1e-9
    assert abs(cheb.boundary_row(N, L, "right", 1) @ f - 3 * np.cos(3 * L)) < 1e-12
    assert cheb.boundary_row(N, L, "left", 0) @ f == f[0]


def test_clenshaw_curtis():
    for N in (9, 10, 20):
        for L in (1.0, 5.0):
            s = cheb.points(N, L)
            # exact for polynomials up to degree N
            assert abs(cheb.integrate(s ** N, L) - L ** (N + 1) / (N + 1)) < 1e-12 * L ** (N + 1)
    N = 24
    s = cheb.points(N, 2.0)
    assert abs(cheb.integrate(np.exp(s), 2.0) - (np.e ** 2 - 1)) < 1e-14 * np.e ** 2


def test_interpolation_and_coefficients():
    N, L = 64, 4.0  # poles at s = 1 +- i: geometric rate ~ 1.8^-N
    s = cheb.points(N, L)
    f = 1.0 / (1.0 + (s - 1.0) ** 2)
    s_new = np.linspace(0, L, 57)
    exact = 1.0 / (1.0 + (s_new - 1.0) ** 2)
    assert np.max(np.abs(cheb.interp_matrix(N, L, s_new) @ f - exact)) < 1e-13
    assert np.max(np.abs(cheb.evaluate(f, L, s_new) - exact)) < 1e-13
    c = cheb.coefficients(f)
    assert abs(c[-1]) < 1e-14 and abs(c[0]) > 0.1


def test_replace_rows():
    A = np.eye(4)
    b = np.arange(4.0)
    A2, b2 = cheb.replace_rows(A, [0, 3], np.ones((2, 4)), b, np.array([7.0, 8.0]))
    assert np.all(A2[0] == 1) and np.all(A2[3] == 1) and b2[0] == 7 and b2[3] == 8
    assert A[0, 1] == 0  # original untouched
