"""The discrete operator: analytic Jacobians against finite differences, planar fast path."""
import numpy as np
import pytest

from conftest import unit_rod
from rodstab.sim.discrete import FULL, PLANAR
from rodstab.sim.integrator import Stepper, operator_for


def random_states(planar, n=9, seed=0):
    rng = np.random.default_rng(seed)
    y0, yd0 = rng.normal(size=(n, 12)), rng.normal(size=(n, 12))
    y1 = y0 + 0.01 * rng.normal(size=(n, 12))
    if planar:
        off = np.setdiff1d(FULL, PLANAR)
        for y in (y0, yd0, y1):
            y[:, off] = 0.0
    return y0, yd0, y1


@pytest.mark.parametrize("law", ["none", "stokes", "morrison"])
@pytest.mark.parametrize("planar", [True, False])
def test_step_jacobian_matches_finite_differences(law, planar):
    """d(residual)/d(y_{n+1}) as assembled for Newton, including the held right end."""
    scene = unit_rod(prestress={"end_to_end": 0.9}, loads={"follower_density": 5.0},
                     drag={"law": law, "Cn": 2.0, "Ct": 0.5})
    st = Stepper(scene, 9, 0.01, rho_inf=0.5, planar=planar)
    y0, yd0, y1 = random_states(planar)
    res = st.residual(y1, y0, yd0, 0.0, st.ga, st.dt)[0]
    ga = st.ga
    yb = st.op.averages(y0 + ga.alpha_f * (y1 - y0))[0]     # where the Jacobian is evaluated
    st.refactor(yb, y1, y0, st.ga, st.dt)
    blocks = st.op.node_blocks(yb, ga.alpha_m / (ga.gamma * st.dt), ga.alpha_f, st.comps)
    A = st.row_scale[:, None] * st.system.dense(blocks) * st.col_scale[None, :]
    D = st.factors[1][0]
    A[st.geo_rows] += D                     # the geometric rows as Newton sees them
    n = A.shape[0]
    fd = np.zeros_like(A)
    eps = 1e-7
    for j in range(n):
        node, c = divmod(j, st.nc)
        y = y1.copy()
        y[node, st.comps[c]] += eps * st.col_scale[j]
        fd[:, j] = (st.residual(y, y0, yd0, 0.0, st.ga, st.dt)[0] - res) / eps
    scale = np.abs(fd).max()
    interior = np.setdiff1d(np.arange(n), st.geo_rows)
    assert np.abs(fd - A)[interior].max() < 1e-5 * scale
    assert np.abs(fd - A)[st.geo_rows].max() < 1e-5 * scale


@pytest.mark.parametrize("law", ["morrison", "stokes"])
def test_planar_fast_path_equals_the_3d_equations(law):
    """The planar residual's matrix form (interval and nodal), with a nonlinear and a linear
    (folded) drag law, against the 3D equations restricted to the plane."""
    scene = unit_rod(loads={"follower_density": 3.0}, drag={"law": law})
    op = operator_for(scene, 9)
    y0, yd0, _ = random_states(True)
    yb, yp = op.averages(y0)
    ydb = op.averages(yd0)[0]
    full = op.interval_residual(ydb, yb, yp, 3.0)[:, PLANAR]
    fast = op.planar_residual(ydb, yb, yp, 3.0)
    assert np.max(np.abs(full - fast)) < 1e-13 * np.max(np.abs(full))
    nodal = op.planar_nodal_residual(yd0, y0, 3.0)
    assert np.max(np.abs(full - nodal)) < 1e-13 * np.max(np.abs(full))
    Jd, J, Jp = op.jacobians(yb)
    pd, pJ, pp = op.planar_jacobians(yb)
    sel = np.ix_(PLANAR, PLANAR)
    assert np.allclose(Jd[sel], pd) and np.allclose(Jp[sel], pp)
    assert np.allclose(J[:, PLANAR][:, :, PLANAR], pJ, atol=1e-14)
