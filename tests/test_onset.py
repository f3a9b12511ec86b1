"""Time-domain onset detection against closed forms, mpmath references and the spectral module."""
import numpy as np
import pytest

from rodstab import reference
from rodstab.errors import SceneError
from rodstab.onset import find_onset, matrix_pencil, leading
from rodstab.onset.detect import load_scale
from rodstab.scene import load_scene
from rodstab.sim.static import static_branch_end
from rodstab.cli import DEFAULT_SCENE
from pathlib import Path

SCENES = Path(DEFAULT_SCENE).parent
BECK, BECK_OMEGA = (float(v) for v in reference.beck_critical_load())   # 20.0509536, 11.0


def test_pencil_recovers_exponents():
    t = np.linspace(0.0, 30.0, 3001)
    x = (np.exp(-0.05 * t) * np.cos(2.1 * t) + 0.3 * np.exp(-0.4 * t) * np.cos(5.0 * t + 1.0)
         + 0.2 * np.exp(0.02 * t))
    e = matrix_pencil(t, x)
    lam = np.sort_complex(e.lam[e.lam.imag >= 0])
    want = np.sort_complex(np.array([-0.05 + 2.1j, -0.4 + 5.0j, 0.02 + 0j]))
    assert np.allclose(lam, want, atol=1e-8)
    assert leading(e) == pytest.approx(0.02, abs=1e-8)
    # the constant part (a rest value) is skipped on request
    e2 = matrix_pencil(t, 1.5 + np.exp(-0.3 * t) * np.cos(t))
    assert leading(e2, constant_below=1e-3) == pytest.approx(-0.3 + 1j, abs=1e-8)


def _beck(nodes, rel_tol=3e-3):
    sc = load_scene(SCENES / "beck.toml")
    k = load_scale(sc, "tip_follower")
    o = find_onset(sc, "tip_follower", guess=20.05 * k, nodes=nodes, dt=0.01, rho_inf=1.0,
                   rel_tol=rel_tol)
    return o, o.value / k


def test_beck_flutter_time_domain_richardson():
    """Beck's column from time runs only: second-order in the grid, Richardson within 0.5 %."""
    o16, p16 = _beck(16)
    o32, p32 = _beck(32)
    assert o16.kind == o32.kind == "flutter"
    assert p16 > p32 > BECK                      # second-order convergence from above
    rich = p32 + (p32 - p16) / 3.0
    assert abs(rich - BECK) / BECK < 5e-3
    # the onset frequency: Beck's merged frequency (mpmath), within 1 %
    sc = load_scene(SCENES / "beck.toml")
    T = np.sqrt(sc.rod.mass_per_length * sc.rod.length ** 4 / sc.rod.EI2)
    assert o32.frequency * T == pytest.approx(BECK_OMEGA, rel=1e-2)


@pytest.mark.slow
def test_beck_flutter_time_domain_64_nodes():
    """The simulator issue's check: Beck's P_cr from time runs within 0.5 % of 20.05."""
    o, p = _beck(64, rel_tol=1e-3)
    assert o.kind == "flutter"
    assert abs(p - BECK) / BECK < 5e-3


def _discrete_fold(scene, nodes, lo=10.0, hi=14.0, bisections=16):
    """The simulator's own static branch ends (continuation fails) between lo and hi."""
    return static_branch_end(scene, nodes, lo, hi, bisections)


def test_fold_onset_matches_static_branch_end():
    """Paper rod, L_ee/L = 0.9: the time-domain onset is the fold of the same discrete equations."""
    sc = load_scene(SCENES / "prestressed_stokes.toml")
    fold = _discrete_fold(sc, 32)
    o = find_onset(sc, "follower_density", guess=11.3, nodes=32, dt=0.01, rel_tol=2e-3)
    assert o.kind == "fold"
    assert o.bracket[0] <= fold * (1 + 1e-4) and fold <= o.bracket[1] * (1 + 1e-4)
    assert abs(o.value - fold) / fold < 2e-3


@pytest.mark.slow
def test_fold_onset_matches_spectral_fold():
    """Richardson of the 64- and 128-node onsets within 0.5 % of the Chebyshev fold (11.183)."""
    from rodstab.stability import critical_load
    sc = load_scene(SCENES / "prestressed_stokes.toml")
    cp = critical_load(sc)
    vals = [find_onset(sc, guess=cp.value * 1.003, nodes=n, dt=0.01, rel_tol=1e-3).value
            for n in (64, 128)]
    rich = vals[1] + (vals[1] - vals[0]) / 3.0
    assert abs(vals[1] - cp.value) / cp.value < 5e-3
    assert abs(rich - cp.value) / cp.value < 1e-3


def test_onset_rejects_unknown_param():
    sc = load_scene(SCENES / "beck.toml")
    with pytest.raises(SceneError, match="param"):
        find_onset(sc, "gravity")


def test_beating_and_rest_coexist_below_the_fold():
    """Bistability, both solvers: at 0.9 of the simulator's own fold (32 nodes, Stokes drag;
    Morrison drag vanishes at rest, so its rest spectrum is neutral) the rest state is stable by
    the spectral module, yet a beating state carried down from above the fold keeps beating at
    large amplitude (the window reaches 0.52 of the fold at 64 nodes)."""
    from rodstab.onset import sweep_down
    from rodstab.stability import eigen
    sc = load_scene(SCENES / "prestressed_stokes.toml")
    fold = _discrete_fold(sc, 32)
    rest = sc.with_values(**{"loads.follower_density": 0.9 * fold})
    lam = eigen.spectrum(rest, N=40).trusted_eigenvalues
    assert np.max(lam.real) < -1e-3
    h = sweep_down(sc, "follower_density", fold, fold, nodes=32, dt=0.01, rho_inf=0.5,
                   stages=6, stage_time=20.0)
    assert h.loop and min(h.persists) == pytest.approx(0.91 * fold, rel=1e-9)
    assert min(h.amplitudes[:-1]) > 0.3          # peak-to-peak of the mid-span, in L


def test_fold_seen_through_undamped_oscillations_is_a_fold():
    """Morrison drag leaves the rest state's oscillations undamped at linear order, so below
    the fold the fits find ~10 rad/s modes; the departing probe turns at 0.72 rad/s.  Recorded
    probes of the paper rod, L_ee/L = 0.6, 128 nodes (the spectral fold is 12.5377 N/m)."""
    from rodstab.onset.detect import Probe, _classify
    sc = load_scene(SCENES / "prestressed_morrison.toml").with_values(
        **{"prestress.end_to_end": 0.6})
    rec = [(12.1737, False, -0.011398, 3.88515), (12.3620, False, -0.002807, 10.10563),
           (12.5267, False, -0.001001, 9.90950), (12.5385, False, -0.001659, 9.88392),
           (12.5502, True, 0.101624, 0.72487), (12.9267, True, np.nan, np.nan)]
    probes = [Probe(value=v, start=0.0, unstable=u, departed=u, growth_rate=g, frequency=f,
                    excursion=0.3 if u else 1e-4, runtime_s=1.0, failure=None)
              for v, u, g, f in rec]
    kind, value, _, _ = _classify(sc, probes, 12.5385, 12.5502)
    assert kind == "fold" and value == pytest.approx(0.5 * (12.5385 + 12.5502))
