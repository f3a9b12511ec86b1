"""Periodic orbits of the discrete rod by Newton-Krylov shooting on the period map.

Unknowns are the state x on the orbit and the period T; the equations are

    P(x, T) - x = 0,          c . (x - x_k) = 0,

the second a phase condition: the correction is orthogonal to the flow c = dx/dt at the current
iterate x_k (it fixes where on the orbit x lies).  Each Newton correction solves the bordered
system

    [ M - I   dP/dT ] [dx]     [P(x, T) - x]
    [  c^T      0   ] [dT] = - [     0     ]

by GMRES, with M v applied by the exact tangent of `PeriodMap` (N banded solves with the step's
own factors; no extra period integration).  The beating cycles of a damped rod have few
multipliers away from 0, so M - I has its eigenvalues clustered at -1 and GMRES needs about as
many iterations as there are slow multipliers.

A rod whose equations are unchanged by a turn R(a) about its chord (`ChordTurn`: both ends on
the axis, an isotropic section) also has cycles that come back turned, P(x, T) = R(a) x, a
relative periodic orbit, and every cycle comes with the family of its turned copies.  With
``turn`` given, the drift a per period is a third unknown, the equation is R(-a) P(x, T) - x = 0,
and a second phase condition keeps the correction orthogonal to the turn's direction G x_k; a
cycle that swings back and forth converges with a = 0 to the step map's error.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse.linalg import LinearOperator, gmres

from ..errors import ConvergenceError
from ..sim.integrator import ROUNDOFF_FLOOR
from .period_map import PeriodMap

#: Newton stops when max |P(x) - x| is below this fraction of max |x| (the scaled state is O(1);
#: the step solves are converged to 1e-10 in the same scaling, so 1e-9 is above their noise)
SHOOTING_RTOL = 1e-9
MAX_NEWTON = 12
DAMPING_HALVINGS = 4


@dataclass(frozen=True)
class ShootingResult:
    """A converged fixed point of the period map.

    Attributes
    ----------
    state : ndarray, shape (size,)
        Scaled state x on the orbit (`PeriodMap.pack`).
    period : float
        T (s).
    residual : float
        max |P(x, T) - x| / max |x| at the end.
    newton_iterations, krylov_iterations, periods_integrated : int
        Work done.
    history : list of float
        The relative residual before each Newton correction.
    runtime_s : float
    drift : float
        The turn about the chord over one period (rad; 0 unless shot with a `ChordTurn`).
    load : float or None
        The load solved for with the period held (``free_load``), else None.
    """

    state: np.ndarray
    period: float
    residual: float
    newton_iterations: int
    krylov_iterations: int
    periods_integrated: int
    history: list
    runtime_s: float
    drift: float = 0.0
    load: float | None = None


def flow_direction(pmap: PeriodMap, x: np.ndarray) -> np.ndarray:
    """Unit vector along dx/dt of the nodal unknowns at x (the rates' own rates are unknown,
    and left out of the phase condition)."""
    y, yd = pmap.unpack(x)
    c = np.zeros_like(x)
    n = pmap.nodes * pmap.nc
    c[:n] = (yd[:, pmap.comps] / pmap.y_scale).ravel() * pmap.stepper.T
    return c / max(np.linalg.norm(c), 1e-300)


def return_time(pmap: PeriodMap, x0: np.ndarray, period0: float, *, reach: float = 1.6):
    """First return of the flow from x0 to the hyperplane through x0 normal to the flow there.

    Integrates up to ``reach`` periods at the step period0 / N and returns the crossing (in the
    direction of the flow, interpolated linearly between steps) nearest to x0 in state space, or
    None.  It turns a frequency estimate from a time series into a period accurate to the
    distance of x0 from the cycle, which Newton needs.
    """
    dt = period0 / pmap.steps
    c = flow_direction(pmap, x0)
    states = pmap.walk(x0, dt, int(np.ceil(reach * pmap.steps)))
    g = np.array([c @ (x - x0) for x in states])
    best = None
    for n in range(pmap.steps // 2, len(states) - 1):
        if g[n] < 0.0 <= g[n + 1]:
            frac = -g[n] / (g[n + 1] - g[n])
            gap = np.linalg.norm((1 - frac) * states[n] + frac * states[n + 1] - x0)
            if best is None or gap < best[1]:
                best = ((n + frac) * dt, gap)
    return None if best is None else best[0]


def shoot(pmap: PeriodMap, x0: np.ndarray, period0: float, *, rtol: float = SHOOTING_RTOL,
          max_newton: int = MAX_NEWTON, progress=None, turn=None,
          drift0: float = 0.0, free_load: bool = False, symmetry=None,
          from_run: bool = True) -> ShootingResult:
    """Converge a periodic orbit from a guess (x0, period0) near it; with ``turn`` (a
    `ChordTurn`) a cycle that may come back turned about the chord, from the drift guess
    ``drift0`` (rad per period); with ``free_load`` the cycle of period ``period0``, its load
    the unknown (from the one `pmap.set_param` gave); with ``symmetry`` (a linear map S of the
    state, e.g. `ChordMirror.apply`) a solution of S P(x, T) = x, the map's period then a
    fraction of the cycle's.  ``from_run`` says the guess is a time run's state, so that a
    failure from far away can say what that run may have reached.

    Newton stops when the relative residual is below ``rtol``, or when a correction leaves a
    residual already below ``ROUNDOFF_FLOOR * rtol`` no better than half of what it was (the
    rounding floor of the period map; ``residual`` in the result says where it stopped).

    Raises
    ------
    ConvergenceError
        When the residual does not fall below ``rtol`` in ``max_newton`` corrections; it says
        at which correction and with which residual.
    """
    t_wall = time.perf_counter()
    free = _Free(pmap, period0, free_load)
    x, a = np.array(x0, float), float(drift0)
    s = free.value
    history, krylov, periods = [], 0, 0
    r, rel = free.residual(x, s, turn, a, symmetry)
    for it in range(max_newton + 1):
        periods += 1
        history.append(rel)
        if progress:
            turned = f", drift {a:.6g} rad" if turn is not None else ""
            progress(f"orbit: Newton {it}, residual {rel:.2e}, {free.describe(s)}{turned}")
        if rel < rtol or _stalled(history, ROUNDOFF_FLOOR * rtol):
            free.set(s)
            return ShootingResult(x, free.period(s), rel, it, krylov, periods, history,
                                  time.perf_counter() - t_wall, a, free.load(s))
        if it == max_newton:
            break
        dx, ds, da, k_it = _correction(pmap, x, free.column(s), r, turn, a,
                                       symmetry=symmetry)
        ds *= free.scale(s)
        krylov += k_it
        # damped Newton: halve the correction while the map fails on it or the residual grows
        for damping in range(DAMPING_HALVINGS + 1):
            lam = 0.5 ** damping
            try:
                r_new, rel_new = free.residual(x + lam * dx, s + lam * ds, turn, a + lam * da,
                                               symmetry)
            except ConvergenceError:
                periods += 1
                continue
            if rel_new < 2.0 * rel or damping == DAMPING_HALVINGS:
                break
            periods += 1
        else:
            raise ConvergenceError(f"shooting for a cycle failed: every damped Newton "
                                   f"correction {it + 1} leaves the period map unsolvable"
                                   f"{_far(history, from_run)}", time=None, iteration=it + 1,
                                   residual=rel)
        x, s, a, r, rel = x + lam * dx, s + lam * ds, a + lam * da, r_new, rel_new
    raise ConvergenceError(f"shooting for a cycle did not converge in {max_newton} Newton "
                           f"corrections ({free.describe(s)}){_far(history, from_run)}", time=None,
                           iteration=max_newton, residual=history[-1])


class _Free:
    """The shooting's scalar unknown besides the state: the period, or the load at a held
    period.  Its Newton column is dP/ds times the unknown's scale (an O(1) column)."""

    def __init__(self, pmap: PeriodMap, period: float, free_load: bool):
        if free_load and pmap.param is None:
            raise RuntimeError("shooting in the load needs set_param first")
        self.pmap, self.T, self.free_load = pmap, float(period), free_load
        self.value = float(pmap.value) if free_load else self.T

    def period(self, s: float) -> float:
        return self.T if self.free_load else s

    def load(self, s: float):
        return s if self.free_load else None

    def set(self, s: float) -> None:
        if self.free_load:
            self.pmap.set_param(self.pmap.param, s)

    def scale(self, s: float) -> float:
        return max(abs(s), 1.0) if self.free_load else s

    def residual(self, x, s, turn, a, symmetry=None):
        self.set(s)
        return _residual(self.pmap, x, self.period(s), turn, a, symmetry)

    def column(self, s: float) -> np.ndarray:
        """dP/ds times the scale, along the map's last linearisation (at s)."""
        zero = np.zeros(self.pmap.size)
        if self.free_load:
            return self.pmap.tangent(zero, None, np.array([self.scale(s)]))
        return self.pmap.tangent(zero, np.array([s]))

    def describe(self, s: float) -> str:
        if self.free_load:
            return f"{self.pmap.param} {s:.8g} at period {self.T:.8g} s"
        return f"period {s:.8g} s"


def _stalled(history: list, floor: float) -> bool:
    """The last correction did not halve a residual that was already below ``floor``.

    As for the time step's own Newton (`rodstab.sim.integrator`), a stall within
    ``ROUNDOFF_FLOOR`` tolerances is the rounding floor, not a failure: the step solves' noise,
    summed over a long period, can lie above the shooting's rtol (3D, 76 nodes, 636 steps:
    about 3e-9)."""
    return len(history) >= 2 and history[-2] < floor and history[-1] > 0.5 * history[-2]


def _far(history: list, from_run: bool = True) -> str:
    """What a failure from far away says about the guess it started from (about the motion,
    when the guess is a time run's state)."""
    if not history or history[0] <= 0.1:
        return ""
    far = f"; the start was {history[0]:.2g} of the state away from closing after one period"
    if not from_run:
        return far
    return (far + ": the motion the time run reached may be quasi-periodic or irregular "
            "rather than a cycle, or still settling (raise numerics.t_end)")


def _residual(pmap: PeriodMap, x: np.ndarray, T: float, turn=None, drift: float = 0.0,
              symmetry=None):
    """P(x, T) - x, R(-drift) P(x, T) - x with a turn or S P(x, T) - x with a symmetry (the map
    is left linearised at x), and its size relative to x."""
    end = pmap.advance(x, T, linearise=True)
    if turn is not None:
        end = turn.apply(end, -drift)
    if symmetry is not None:
        end = symmetry(end)
    r = end - x
    return r, float(np.max(np.abs(r)) / max(np.max(np.abs(x)), 1e-300))


def bordered_solve(pmap: PeriodMap, columns: list, rows: list, rhs: np.ndarray,
                   rtol: float, tangent=None) -> tuple[np.ndarray, int]:
    """Solve [[M - I, columns], [rows]] z = rhs by GMRES, M applied by the map's tangent (or
    by ``tangent``, a function of one state vector, in its place).

    ``columns`` are the k extra columns (each of the state's size), ``rows`` the k extra rows
    (each of size + k); returns the solution and the number of products with M.
    """
    n, k = pmap.size, len(columns)
    count = [0]
    tangent = tangent or pmap.tangent

    def matvec(z):
        z = np.asarray(z).ravel()
        count[0] += 1
        out = np.empty(n + k)
        out[:n] = tangent(z[:n]) - z[:n]
        for j, col in enumerate(columns):
            out[:n] += col * z[n + j]
        for i, row in enumerate(rows):
            out[n + i] = row @ z
        return out

    op = LinearOperator((n + k, n + k), matvec=matvec, dtype=float)
    sol, info = gmres(op, rhs, rtol=rtol, atol=0.0, restart=100, maxiter=4)
    if info < 0:
        raise ConvergenceError("the Krylov solve of a Newton correction broke down",
                               residual=float(np.max(np.abs(rhs))))
    return sol, count[0]


def period_tangent(pmap: PeriodMap, result: ShootingResult, turn=None, symmetry=None):
    """(dx/dT, dp/dT, d drift/dT) along the branch of cycles of held period, at a cycle
    converged with ``free_load`` (the map linearised along it, at its load).  A fold of cycles
    in the load is where dp/dT vanishes.  The tangent solves the Newton system with dP/dT in
    place of the residual; the phase rows fix its gauge (and leave dp/dT alone)."""
    free = _Free(pmap, result.period, True)
    b_T = pmap.tangent(np.zeros(pmap.size), np.array([result.period]))     # dP/dT times T
    if turn is not None:
        b_T = turn.apply(b_T, -result.drift)
    if symmetry is not None:
        b_T = symmetry(b_T)
    on_cycle = np.zeros(pmap.size)   # R(-drift) P(x) = x to the shooting's tolerance
    dx, q, da, _ = _correction(pmap, result.state, free.column(result.load), on_cycle, turn,
                               result.drift, rhs=-b_T, symmetry=symmetry)
    T = result.period
    return dx / T, float(q * free.scale(result.load) / T), float(da / T)


def _correction(pmap: PeriodMap, x: np.ndarray, b: np.ndarray, r: np.ndarray, turn=None,
                drift: float = 0.0, rhs: np.ndarray | None = None, symmetry=None):
    """One bordered Newton correction (dx, ds, d drift) by GMRES, with b the scaled column of
    the scalar unknown s (the period, or the load; `_Free`) and ds in its scale; ``rhs``
    replaces -r in the state rows.  With a turn, M is R(-drift) M, the drift's column
    -G R(-drift) P (the turn's generator at the period's end, r + x) and its row the turn's
    direction at x.  With a symmetry S (and no turn), M is S M and the column S b."""
    n = x.size
    rhs = -r if rhs is None else rhs
    if turn is None:
        phase_row = np.concatenate([flow_direction(pmap, x), [0.0]])
        tangent = None
        if symmetry is not None:
            b, tangent = symmetry(b), (lambda z: symmetry(pmap.tangent(z)))
        sol, products = bordered_solve(pmap, [b], [phase_row], np.concatenate([rhs, [0.0]]),
                                       1e-10, tangent=tangent)
        return sol[:n], sol[n], 0.0, products
    back = lambda v: turn.apply(v, -drift)
    g = turn.generator(x)
    rows = [np.concatenate([flow_direction(pmap, x), [0.0, 0.0]]),
            np.concatenate([g / max(np.linalg.norm(g), 1e-300), [0.0, 0.0]])]
    columns = [back(b), -turn.generator(r + x)]
    sol, products = bordered_solve(pmap, columns, rows, np.concatenate([rhs, [0.0, 0.0]]),
                                   1e-10, tangent=lambda z: back(pmap.tangent(z)))
    return sol[:n], sol[n], sol[n + 1], products
