"""The first-order standard form of the damped quadratic pencil (`eigen._first_order`) against
QZ on its companion pencil: the same finite eigenvalues, and QZ kept where K is singular."""
import numpy as np
import pytest

import rodstab.stability.eigen as eigen
from rodstab.model import time_scale
from rodstab.scene import load_scene, resolve_scene
from rodstab.stability.bifurcation import PlanarBranch
from rodstab.stability.outofplane import OutOfPlaneBranch
from rodstab.studies.common import paper_scene


def companion_qz(red):
    n = red.K.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-red.K, -red.C]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), red.M]])
    return eigen._finite_pairs(A, B, False)[0]


@pytest.mark.parametrize("branch", [PlanarBranch, OutOfPlaneBranch])
def test_first_order_form_gives_the_companion_pencils_eigenvalues(branch):
    """The paper's rod at L_ee/L = 0.5 under 50 EI/L^3 (N = 48): every eigenvalue below
    10^3 times the rate, to 1e-9 of its modulus (the out-of-plane mass matrix is singular:
    one massless direction), and the same count in all."""
    scene = paper_scene(0.5, 0.0)
    red = eigen.reduce(branch(scene, "follower_density", 48, None).ops(50.0))
    first = eigen._first_order(red.M, red.C, red.K, False)
    assert first is not None
    lam, ref = first[0], companion_qz(red)
    assert lam.size == ref.size
    rate = 1.0 / time_scale(scene)
    slow = ref[np.abs(ref) < 1e3 * rate]
    dist = np.min(np.abs(slow[:, None] - lam[None, :]), axis=1)
    assert np.all(dist <= 1e-9 * np.abs(slow))


def test_singular_stiffness_keeps_qz_for_its_neutral_pair():
    """The shipped pinned-free rod's out-of-plane pencil has a rigid turn about the pin (K
    singular): the first-order form declines it, since B^{-1} A splits the neutral Jordan pair
    to 1.6e-3 of the rate where QZ leaves 2e-5."""
    scene = load_scene(resolve_scene("pinned_free"))
    red = eigen.reduce(OutOfPlaneBranch(scene, "tip_follower", 48, None).ops(10.0))
    assert eigen._rcond(red.K) < eigen.FIRST_ORDER_K_RCOND
    assert eigen._first_order(red.M, red.C, red.K, False) is None
