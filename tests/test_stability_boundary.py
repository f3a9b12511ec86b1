"""Reduced eigenproblem, automatic resolution, fold continuation, eigenvalue paths and the CLI of
rodstab.stability, each against an independent reference (the full QZ pencil, a fixed high
resolution, a full search, the simulator's own statics, closed forms)."""
import json

import numpy as np
import pytest

from rodstab.cli import main
from rodstab.errors import ConvergenceError, SceneError
from rodstab.scene import load_scene, scene_from_dict
from rodstab.sim import static_state
from rodstab.stability import base_state as bs
from rodstab.stability import bifurcation as bf
from rodstab.stability import cheb, defining, eigen, linear
from rodstab.stability.paths import eigen_paths
from regression_values import DRIFT_AT_HALF, FOLD_AT_HALF, PINNED_FREE_DRIFT_BETA

EB_ROD = {"length": 1.0, "mass_per_length": 1.0, "bending_stiffness": 1.0, "diameter": 1e-8}
PAPER = {"prestress": {"end_to_end": 0.9}, "drag": {"law": "stokes"}}

@pytest.fixture(scope="module")
def stokes_folds():
    """Full critical_load searches (the reference of the continuation and CLI tests)."""
    return {e: bf.critical_load(scene_from_dict({**PAPER, "prestress": {"end_to_end": e}}))
            for e in (0.9, 0.8)}


SCENES = {
    "clamped-clamped, Stokes": {"prestress": {"end_to_end": 0.9}, "drag": {"law": "stokes"},
                                "loads": {"follower_density": 5.0}},
    "clamped-clamped, undamped": {"prestress": {"end_to_end": 0.7},
                                  "loads": {"follower_density": 5.0}},
    "Beck": {"rod": EB_ROD, "ends": {"left": "clamped", "right": "free"},
             "loads": {"tip_follower": 15.0}},
    "overdamped filament": {"rod": {"length": 1.0, "mass_per_length": 0.0,
                                    "bending_stiffness": 1.0},
                            "ends": {"left": "clamped", "right": "free"},
                            "loads": {"follower_density": 50.0}, "drag": {"law": "stokes"}},
    "pinned-pinned, Stokes": {"ends": {"left": "pinned", "right": "pinned"},
                              "prestress": {"end_to_end": 0.8}, "drag": {"law": "stokes"}},
}


@pytest.mark.parametrize("name", list(SCENES))
def test_reduced_pencil_has_the_finite_eigenvalues_of_the_full_one(name):
    sc = scene_from_dict(SCENES[name])
    ops = linear.operators(sc, bs.equilibrium(sc, N=28))
    full, _ = eigen.eigenvalues(ops, vectors=False, reduced=False)
    red, V = eigen.eigenvalues(ops)
    assert eigen.reduce(ops) is not None
    # compare the low part (|lambda| < 5 % of the largest): the top of a collocation spectrum is
    # unresolved anyway, and there the full QZ (badly scaled infinite part) and the reduction
    # differ at 1e-7; the QZ also keeps some spurious finite values up there
    cut = 0.05 * np.abs(red).max()
    lo_red, lo_full = red[np.abs(red) < cut], full[np.abs(full) < cut]
    d = np.min(np.abs(lo_red[:, None] - full[None, :]), axis=1) / np.maximum(np.abs(lo_red), 1.0)
    assert d.max() < 1e-8
    d2 = np.min(np.abs(lo_full[:, None] - red[None, :]), axis=1) / np.maximum(np.abs(lo_full), 1.0)
    assert d2.max() < 1e-8      # and no eigenvalue is lost by the reduction
    # modes: residual of the quadratic pencil, relative to |lambda|^2 |M| + |K|
    for k in range(6):
        lam, v = red[k], V[:, k]
        r = (lam ** 2 * ops.M + lam * ops.C + ops.K) @ v
        assert np.linalg.norm(r) < 1e-8 * (abs(lam) ** 2 * np.linalg.norm(ops.M)
                                           + abs(lam) * np.linalg.norm(ops.C)
                                           + np.linalg.norm(ops.K))
        w = eigen.mode(ops, lam)
        assert abs(abs(np.vdot(w, v)) - 1) < 1e-8  # the single-mode solve gives the same mode


def test_max_deflection_maximises_the_interpolant():
    st = bs.equilibrium(scene_from_dict({**PAPER, "loads": {"follower_density": 8.0}}), N=40)
    s = np.linspace(0.0, st.s[-1], 40001)
    x = cheb.evaluate(st.x, st.s[-1], s)   # chord along e3 through the origin: distance = |x|
    assert abs(st.max_deflection - np.abs(x).max()) < 1e-9 * st.max_deflection
    assert st.max_deflection > np.abs(st.x).max() * (1 + 1e-5)  # the peak is between points


def test_automatic_resolution_at_large_slack():
    """At L_ee/L = 0.5, N = 32 resolves the fold only to ~1e-6 (its estimate: 8e-6 against an
    actual 1e-8; the search used to fail there, having nothing trusted on the way); the default
    chooses N from the base state's Chebyshev tail and raises it until the error estimate is
    below 1e-8 of the value."""
    sc = scene_from_dict({**PAPER, "prestress": {"end_to_end": 0.5}})
    coarse = bf.critical_load(sc, N=32)
    assert abs(coarse.value - FOLD_AT_HALF) <= coarse.error_estimate
    assert coarse.error_estimate > 1e-8 * coarse.value
    cp = bf.critical_load(sc)
    assert cp.kind == "fold" and cp.N_coarse >= 40
    assert cp.error_estimate < 1e-8 * cp.value
    # reference: the fold system re-solved at N = 80 from the coarse solution
    sc0 = sc.with_values(**{"loads.follower_density": 0.0})
    below = bs.equilibrium(sc.with_values(**{"loads.follower_density": 0.999 * cp.value}), N=80)
    K = linear.operators(sc0, below).K
    x0 = np.linalg.svd(K)[2][-1]
    ref = defining.fold_system(sc0, "follower_density", 80, below.params, below.u, x0,
                               0.999 * cp.dimensionless)
    assert abs(cp.dimensionless / ref["p"] - 1) < 1e-9
    assert cp.value == pytest.approx(FOLD_AT_HALF, rel=1e-9)


def test_fold_continuation_in_end_to_end_matches_full_searches(stokes_folds):
    sc = scene_from_dict(PAPER)
    b = bf.boundary(sc, values=[0.9, 0.85, 0.8])
    assert b.method == ("search", "continued", "continued")
    assert all(k == "fold" for k in b.kind) and np.all(b.frequency == 0.0)
    assert abs(b.value[-1] / stokes_folds[0.8].value - 1) < 2e-9
    assert np.all(b.error_estimate < 1e-8 * b.value)
    # stable just below each continued fold: every trusted eigenvalue damped (Stokes)
    assert np.all(b.checked_growth[1:] < -0.5)
    assert np.all(np.diff(b.value) > 0)      # F_cr rises as L_ee/L falls


def test_fold_is_drag_independent_and_matches_the_simulator_statics(stokes_folds):
    """A fold is a property of the static branch: no drag law enters (Morrison drag linearises to
    zero, Stokes drag only damps).  The simulator's own discrete statics (257 nodes, O(h^2)
    shifted by ~2.5e-4) have a rest state at 0.999 F_cr and none at 1.001 F_cr."""
    e = 0.8
    stokes = stokes_folds[e]
    morrison = bf.critical_load(scene_from_dict({"prestress": {"end_to_end": e},
                                                 "drag": {"law": "morrison"}}))
    assert stokes.kind == morrison.kind == "fold"
    assert abs(stokes.value / morrison.value - 1) < 1e-10
    sc = scene_from_dict({"prestress": {"end_to_end": e}})
    static_state(sc.with_values(**{"loads.follower_density": 0.999 * stokes.value}), nodes=257)
    with pytest.raises(ConvergenceError):
        static_state(sc.with_values(**{"loads.follower_density": 1.001 * stokes.value}),
                     nodes=257)


def test_both_ends_held_straight_is_a_scene_error(tmp_path, capsys):
    sc = scene_from_dict({"loads": {"follower_density": 1.0}})   # design.md default: L_ee/L = 1
    with pytest.raises(SceneError, match="prestress.end_to_end"):
        bf.critical_load(sc)
    with pytest.raises(SceneError, match="prestress.end_to_end"):
        bs.equilibrium(sc, N=24)
    path = tmp_path / "straight.toml"
    path.write_text("[loads]\nfollower_density = 1.0\n")
    assert main(["critical", "--json", str(path)]) == 2
    assert "prestress.end_to_end" in capsys.readouterr().err
    # without a load the convention (zero tension: the rod just fits) is exact: clamped-clamped
    # beam frequencies (checked in test_stability_linear); a spectrum is defined
    assert eigen.spectrum(scene_from_dict({}), N=24).trusted.any()


@pytest.mark.parametrize("law", ["stokes", "morrison"])
def test_no_hopf_or_flutter_before_the_fold_and_a_saddle_after_it(law, stokes_folds):
    """Trusted eigenvalues along the branch from F = 0 through the fold (pseudo-arclength):
    before it every pair is damped (Stokes, Re ~ -1/s) or neutral (Morrison linearised: no
    damping, and no two frequencies merge); past it exactly one real eigenvalue is positive."""
    sc = scene_from_dict({"prestress": {"end_to_end": 0.9}, "drag": {"law": law}})
    cp = stokes_folds[0.9]   # = the Morrison value (drag-independent fold, tested above)
    ep = eigen_paths(sc, to=15.0, points=25, count=12)
    assert ep.folds.size >= 1 and abs(ep.folds[0] / cp.value - 1) < 2e-3
    lower, upper = ep.branch == 0, ep.branch == 1
    if law == "stokes":
        assert np.nanmax(ep.max_growth[lower]) < -0.5
    else:
        assert np.nanmax(np.abs(ep.eigenvalues[lower].real)) < 1e-8 * np.nanmax(
            np.abs(ep.eigenvalues[lower]))
    # past the fold (leaving out the first point, within a step of the double zero eigenvalue)
    lam = ep.eigenvalues[np.flatnonzero(upper)[1:]]
    positive = np.nansum(lam.real > 1e-6, axis=1)
    assert np.all(positive == 1)
    top = lam[:, 0]
    assert np.all(np.abs(top.imag) < 1e-9) and np.all(top.real > 0)


def test_cli_boundary_and_spectrum(tmp_path, capsys, stokes_folds):
    import rodstab.cli as cli
    scene = str(cli.DEFAULT_SCENE)
    assert main(["boundary", scene, "--values", "0.9,0.8", "--json", "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["kind"] == ["fold", "fold"] and out["runtime_s"] > 0
    for got, e in zip(out["critical"], (0.9, 0.8)):
        assert got == pytest.approx(stokes_folds[e].value, rel=2e-9)
    rows = (tmp_path / "boundary.csv").read_text().splitlines()
    assert len(rows) == 3 and (tmp_path / "boundary.png").stat().st_size > 0
    assert main(["spectrum", scene, "--value", "5", "--json", "--out", str(tmp_path)]) == 0
    sp_json = json.loads(capsys.readouterr().out)
    sp = eigen.spectrum(scene_from_dict({**PAPER, "loads": {"follower_density": 5.0}}),
                        N=sp_json["N"])
    assert complex(*sp_json["least_stable"]) == pytest.approx(sp.least_stable()[0], rel=1e-10)
    saved = json.loads((tmp_path / "spectrum.json").read_text())
    assert len(saved["trusted"]) == sp.trusted.sum()
    assert main(["spectrum", scene, "--json"]) == 3   # 15 N/m is past the fold: no rest state


def test_cli_boundary_of_both_families(tmp_path, capsys, stokes_folds):
    # 0.5: the out-of-plane drift (7.1991355 N/m, its Jordan chain and the time-domain growth on
    # both sides are tested in test_outofplane*) comes long before the fold; 0.9: the fold first
    import rodstab.cli as cli
    assert main(["boundary", str(cli.DEFAULT_SCENE), "--values", "0.9,0.5", "--family", "both",
                 "--json", "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["first_family"] == ["in-plane", "out-of-plane"]
    assert out["out_of_plane"][0]["value"] is None and "fold" in out["out_of_plane"][0]["reason"]
    assert out["out_of_plane"][1]["kind"] == "drift"
    assert out["first"][1] == pytest.approx(DRIFT_AT_HALF, abs=2e-6)
    assert out["first"][0] == pytest.approx(stokes_folds[0.9].value, rel=2e-9)
    header = (tmp_path / "boundary.csv").read_text().splitlines()[0]
    assert header.endswith("out_of_plane_cr,out_of_plane_kind,first_family,state,"
                           "drift_rate_per_unit_load")


def test_hopf_and_flutter_continuation_in_the_other_load():
    """Hopf (inertial cantilever, Stokes) and flutter (Beck-Leipholz) points continued in the
    second load agree with full searches; the ends of the flutter line are Beck's and (nearly)
    Leipholz's values (P + q/2 ~ constant)."""
    from rodstab import reference as ref
    hopf_scene = scene_from_dict({"ends": {"left": "clamped", "right": "free"},
                                  "loads": {"follower_density": 1.0}, "drag": {"law": "stokes"}})
    b = bf.boundary(hopf_scene, "follower_density", second="tip_follower", values=[0.0, 1.0, 2.0])
    assert b.method == ("search", "continued", "continued") and set(b.kind) == {"hopf"}
    full = bf.critical_load(hopf_scene.with_values(**{"loads.tip_follower": 2.0}))
    assert abs(b.value[-1] / full.value - 1) < 1e-10
    assert abs(b.frequency[-1] / full.frequency - 1) < 1e-10
    beck = scene_from_dict({"rod": EB_ROD, "ends": {"left": "clamped", "right": "free"},
                            "loads": {"tip_follower": 1.0}})
    b = bf.boundary(beck, "tip_follower", second="follower_density", values=[0.0, 10.0, 20.0])
    assert b.method == ("search", "continued", "continued") and set(b.kind) == {"flutter"}
    assert abs(b.value[0] / ref.beck_critical_load()[0] - 1) < 1e-10
    full = bf.critical_load(beck.with_values(**{"loads.follower_density": 20.0}), "tip_follower")
    assert abs(b.value[-1] / full.value - 1) < 1e-10
    q_leip = ref.leipholz_critical_load()[0]
    assert b.value[-1] + 20.0 / 2 == pytest.approx(q_leip / 2, rel=2e-3)


def test_pinned_free_drift_matches_the_simulator_jacobian():
    """Pinned-free rod (Table 1, Stokes) under a follower load: the rigid rotation about the pin
    is a neutral mode at every load, and the loss of stability is a real eigenvalue through zero
    next to it (kind drift, beta = F L^3/EI = 30.5722).  The simulator's discrete Jacobian
    (129 nodes; in body-frame unknowns the rigid rotation is invisible) has its crossing real
    eigenvalue change sign between 0.99 and 1.01 F_cr."""
    from rodstab.sim.discrete import PLANAR
    from rodstab.sim.linearize import discrete_spectrum
    sc = scene_from_dict({"ends": {"left": "pinned", "right": "free"},
                          "loads": {"follower_density": 1.0}, "drag": {"law": "stokes"}})
    cp = bf.critical_load(sc)
    assert cp.kind == "drift" and cp.frequency == 0.0
    assert cp.error_estimate < 1e-8 * cp.value
    assert cp.dimensionless == pytest.approx(PINNED_FREE_DRIFT_BETA, rel=1e-8)
    signs = []
    for f in (0.99, 1.01):
        s2 = sc.with_values(**{"loads.follower_density": f * cp.value})
        lam = discrete_spectrum(s2, static_state(s2, nodes=129).state_vector(), PLANAR)
        lam = lam[np.isfinite(lam) & (np.abs(lam) < 1e6)]
        real = lam[np.abs(lam.imag) < 1e-9 * np.maximum(1.0, np.abs(lam))].real
        signs.append(np.sign(real.max()))
        # the spectral module sees the same crossing eigenvalue (up to the simulator's O(h^2))
        sp = eigen.spectrum(s2, N=32)
        lam_s = sp.trusted_eigenvalues
        lam_s = lam_s[np.abs(lam_s) > 1e-6 * sp.rate]           # the neutral rotation mode
        near = lam_s[np.argmin(np.abs(lam_s - real.max()))]
        assert abs(near - real.max()) < 5e-3
    assert signs == [-1.0, 1.0]


def test_cli_modes_and_paths(tmp_path, capsys):
    """`rodstab modes` on the unloaded Beck scene gives the clamped-free beam frequencies
    beta_n^2 sqrt(EI / (m L^4)) (rotary inertia shifts them by < 1e-6); `rodstab paths` on the
    damped cantilever crosses into instability between the two points around the Hopf load."""
    from pathlib import Path

    from rodstab import reference as ref
    scenes = Path(bf.__file__).parents[1] / "scenes"
    assert main(["modes", str(scenes / "beck.toml"), "--param", "tip_follower", "--value", "0",
                 "--count", "3", "--json", "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    sc = scene_from_dict({"ends": {"left": "clamped", "right": "free"}})
    w0 = np.sqrt(sc.rod.EI2 / (sc.rod.mass_per_length * sc.rod.length ** 4))
    roots = np.array([float(r) for r in ref.beam_roots("clamped-free", 3)])
    w = np.array([im for _, im in out["eigenvalues"]])
    assert np.max(np.abs(w / (roots ** 2 * w0) - 1)) < 1e-5
    assert (tmp_path / "modes.png").stat().st_size > 0
    scene = str(scenes / "cantilever_follower.toml")
    assert main(["paths", scene, "--to", "4", "--points", "20", "--json",
                 "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    cp = bf.critical_load(load_scene(scene))
    assert cp.kind == "hopf"
    assert out["folds"] == [] and out["max_growth_before_first_fold"] > 0
    assert cp.value < out["first_unstable_load"] < cp.value + 4.0 / 20 * 1.01
    rows = (tmp_path / "paths.csv").read_text().splitlines()
    assert len(rows) == out["points"] + 1
