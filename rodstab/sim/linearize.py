"""Small motions about a rest state, from the simulator's own discrete Jacobian.

The semi-discrete box scheme is M ydot + G(y) = 0 with M = dR/dydot, constant, and G's
derivative J = dR/dy from `RodOperator.jacobians`.  About a rest state y* the perturbations obey
M dy' + J dy = 0, so the discrete spectrum is the finite part of the pencil (-J, M): the
eigenvalues the time integrator would reproduce as dt -> 0.  Boundary rows hold their
components at zero; a held right end is held by position, as in the integrator.

The spectral module's eigenvalues are checked against these (same scene, same base state): they
must agree to the simulator's O(h^2) discretisation error.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from ..scene import Scene
from .banded import BandedSystem
from .discrete import boundary_components
from .closure import SpatialClamp
from .integrator import operator_for
from ..model import clamp_frame, end


# Transverse in-plane subset (v1, w2, f1, k2): about a straight rod with no axial force it
# decouples from the axial unknowns, whose inextensible tension is otherwise undetermined.
TRANSVERSE_IN_PLANE = np.array([0, 4, 6, 10])


def discrete_pencil(scene: Scene, y_rest: np.ndarray, comps: np.ndarray,
                    space_weight: float = 0.5, held: str = "position"):
    """The linearised discrete rod as a pencil (A, B): lambda B x = A x, x the kept unknowns
    node by node (shape ((N + 1) len(comps),)); the parameters are those of
    `discrete_spectrum`.  B is singular (constraint rows), so some eigenvalues are infinite.
    """
    return _assemble(scene, y_rest, comps, space_weight, held)


def _assemble(scene, y_rest, comps, space_weight, held):
    """(A, B) of `discrete_pencil`."""
    nodes = y_rest.shape[0]
    op = operator_for(scene, nodes, space_weight)
    yb = op.averages(y_rest)[0]
    pos = {c: j for j, c in enumerate(comps)}

    def bcs(kind):
        cols = boundary_components(kind, planar=False)
        return [pos[c] for c in cols if c in pos]
    left, right = bcs(scene.ends.left), bcs(scene.ends.right)
    nc = comps.size
    if len(left) != nc // 2 or len(right) != nc // 2:
        raise ValueError("the component subset does not leave half its size of conditions per end")
    system = BandedSystem(nodes, nc, left, right)
    J = system.dense(op.node_blocks(yb, 0.0, 1.0, comps))
    M = system.dense(op.node_blocks(yb, 1.0, 0.0, comps))
    nb = nc // 2
    M[:nb] = 0.0
    M[-nb:] = 0.0
    if held == "position" and end(scene.ends.left).held and end(scene.ends.right).held:
        # as in the time integrator: the right end's velocity rows become the linearised
        # condition that the reconstructed end stays on the clamp (rodstab.sim.closure)
        clamp = SpatialClamp(op.h, space_weight, end(scene.ends.right).orientation,
                             frame=clamp_frame(scene.prestress.twist))
        G = clamp.jacobian(y_rest[:, 9:12], np.eye(3), np.zeros(3))   # rows R1 R2 R3 (e1 e2 e3)
        full = [c for c in boundary_components(scene.ends.right, planar=False)]
        geometric = {c: g for g, c in enumerate(c for c in full if c < 6)}   # its clamp rows
        rcols3 = [c for c in full if c in pos]
        n = system.n
        for j, c in enumerate(rcols3):
            if c >= 6:
                continue
            row = n - nb + j
            J[row] = 0.0
            for k in range(3):       # curvature components kept in the subset
                if 9 + k in pos:
                    J[row, pos[9 + k]::nc] = G[geometric[c], k::3]
    elif held not in ("position", "velocity"):
        raise ValueError(f"held must be 'position' or 'velocity', got {held!r}")
    return -J, M


def discrete_spectrum(scene: Scene, y_rest: np.ndarray, comps: np.ndarray,
                      space_weight: float = 0.5, held: str = "position") -> np.ndarray:
    """Finite eigenvalues lambda (1/s) of the linearised discrete rod, sorted by imaginary part.

    Parameters
    ----------
    scene : Scene
        Rod, ends, loads and drag.
    y_rest : ndarray, shape (N + 1, 12)
        Rest state (v = w = 0), e.g. `StaticState.state_vector()`.
    comps : ndarray of int
        Unknowns kept (e.g. `rodstab.sim.discrete.PLANAR` or `TRANSVERSE_IN_PLANE`); the
        equations kept are the same indices, and each end holds the kept components of its kind.
    held : {"position", "velocity"}
        How a clamped or pinned right end (with a held left end) is held: by the reconstructed
        end position and angle, as the time integrator does (default), or by its velocities.
    """
    A, B = _assemble(scene, y_rest, comps, space_weight, held)
    lam = pencil_eigenvalues(A, B, _shift(scene))[0]
    return lam[np.argsort(lam.imag)]


def discrete_modes(scene: Scene, y_rest: np.ndarray, comps: np.ndarray,
                   space_weight: float = 0.5, held: str = "position"):
    """Finite eigenvalues and eigenvectors of the linearised discrete rod.

    Parameters are those of `discrete_spectrum`.

    Returns
    -------
    lam : ndarray, shape (k,), complex
        Finite eigenvalues (1/s), sorted by imaginary part.
    modes : ndarray, shape (k, N + 1, len(comps)), complex
        The eigenvectors as node-by-component arrays (unknowns in the order of ``comps``),
        each scaled to largest magnitude 1 (real and positive there): a perturbation of the
        rest state that the simulator evolves as exp(lambda t) at linear order.
    """
    A, B = _assemble(scene, y_rest, comps, space_weight, held)
    lam, V = pencil_eigenvalues(A, B, _shift(scene), vectors=True)
    order = np.argsort(lam.imag)
    lam, V = lam[order], V[:, order]
    peak = V[np.argmax(np.abs(V), axis=0), np.arange(V.shape[1])]
    V = V / peak
    return lam, V.T.reshape(lam.size, y_rest.shape[0], len(comps))


#: a real shift of the pencil, in units of the rod's inverse time scale: generic (no
#: eigenvalue is expected there), on the stable side
SHIFT = -0.7313
#: reciprocal condition number of A - sigma B below which the shift is not used (QZ instead)
SHIFT_RCOND = 1e-12


def _shift(scene: Scene) -> float:
    from ..model import time_scale
    return SHIFT / time_scale(scene)


def pencil_eigenvalues(A: np.ndarray, B: np.ndarray, sigma: float, *, vectors: bool = False):
    """Finite eigenvalues (and right eigenvectors) of A x = lambda B x, B singular.

    The standard problem (A - sigma B)^-1 B x = mu x, lambda = sigma + 1 / mu, one LU and one
    real nonsymmetric eig: 3 to 6 times faster than QZ on the pencil (0.03 s against 0.10 s
    for 390 unknowns), the same eigenvalues to 4e-12 relative.  B's null space gives mu = 0,
    the pencil's infinite eigenvalues, left out.  QZ where A - sigma B is near-singular.

    Returns
    -------
    lam : ndarray
    V : ndarray or None
        Columns the eigenvectors (``vectors``).
    """
    lu = scipy.linalg.lu_factor(A - sigma * B, check_finite=False)
    diag = np.abs(np.diag(lu[0]))
    if diag.min() <= SHIFT_RCOND * diag.max():
        if vectors:
            lam, V = scipy.linalg.eig(A, B)
        else:
            lam, V = scipy.linalg.eigvals(A, B), None
        keep = np.isfinite(lam)
        return lam[keep], (V[:, keep] if vectors else None)
    C = scipy.linalg.lu_solve(lu, B, check_finite=False)
    if vectors:
        mu, V = scipy.linalg.eig(C, check_finite=False)
    else:
        mu, V = scipy.linalg.eigvals(C, check_finite=False), None
    # mu = 0 (to rounding) for the infinite eigenvalues: B's null space
    keep = np.abs(mu) > 1e-13 * np.max(np.abs(mu))
    lam = sigma + 1.0 / mu[keep]
    return lam, (V[:, keep] if vectors else None)
