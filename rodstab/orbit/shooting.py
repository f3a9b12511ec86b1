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
          drift0: float = 0.0) -> ShootingResult:
    """Converge a periodic orbit from a guess (x0, period0) near it; with ``turn`` (a
    `ChordTurn`) a cycle that may come back turned about the chord, from the drift guess
    ``drift0`` (rad per period).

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
    x, T, a = np.array(x0, float), float(period0), float(drift0)
    history, krylov, periods = [], 0, 0
    r, rel = _residual(pmap, x, T, turn, a)
    for it in range(max_newton + 1):
        periods += 1
        history.append(rel)
        if progress:
            turned = f", drift {a:.6g} rad" if turn is not None else ""
            progress(f"orbit: Newton {it}, residual {rel:.2e}, period {T:.8g} s{turned}")
        if rel < rtol or _stalled(history, ROUNDOFF_FLOOR * rtol):
            return ShootingResult(x, T, rel, it, krylov, periods, history,
                                  time.perf_counter() - t_wall, a)
        if it == max_newton:
            break
        dx, dT, da, k_it = _correction(pmap, x, T, r, turn, a)
        krylov += k_it
        # damped Newton: halve the correction while the map fails on it or the residual grows
        for damping in range(DAMPING_HALVINGS + 1):
            lam = 0.5 ** damping
            try:
                r_new, rel_new = _residual(pmap, x + lam * dx, T + lam * dT, turn, a + lam * da)
            except ConvergenceError:
                periods += 1
                continue
            if rel_new < 2.0 * rel or damping == DAMPING_HALVINGS:
                break
            periods += 1
        else:
            raise ConvergenceError(f"shooting for a cycle failed: every damped Newton "
                                   f"correction {it + 1} leaves the period map unsolvable"
                                   f"{_far(history)}", time=None, iteration=it + 1,
                                   residual=rel)
        x, T, a, r, rel = x + lam * dx, T + lam * dT, a + lam * da, r_new, rel_new
    raise ConvergenceError(f"shooting for a cycle did not converge in {max_newton} Newton "
                           f"corrections (period {T:.6g} s){_far(history)}", time=None,
                           iteration=max_newton, residual=history[-1])


def _stalled(history: list, floor: float) -> bool:
    """The last correction did not halve a residual that was already below ``floor``.

    As for the time step's own Newton (`rodstab.sim.integrator`), a stall within
    ``ROUNDOFF_FLOOR`` tolerances is the rounding floor, not a failure: the step solves' noise,
    summed over a long period, can lie above the shooting's rtol (3D, 76 nodes, 636 steps:
    about 3e-9)."""
    return len(history) >= 2 and history[-2] < floor and history[-1] > 0.5 * history[-2]


def _far(history: list) -> str:
    """What a failure from far away says about the motion it started from."""
    if history and history[0] > 0.1:
        return (f"; the start was {history[0]:.2g} of the state away from closing after one "
                "period: the motion the time run reached may be quasi-periodic or irregular "
                "rather than a cycle, or still settling (raise numerics.t_end)")
    return ""


def _residual(pmap: PeriodMap, x: np.ndarray, T: float, turn=None, drift: float = 0.0):
    """P(x, T) - x, or R(-drift) P(x, T) - x with a turn (the map is left linearised at x), and
    its size relative to x."""
    end = pmap.advance(x, T, linearise=True)
    if turn is not None:
        end = turn.apply(end, -drift)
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


def _correction(pmap: PeriodMap, x: np.ndarray, T: float, r: np.ndarray, turn=None,
                drift: float = 0.0):
    """One bordered Newton correction (dx, dT, d drift) by GMRES; the period unknown is scaled
    by T.  With a turn, M is R(-drift) M, the drift's column -G R(-drift) P (the turn's
    generator at the period's end) and its row the turn's direction at x."""
    n = x.size
    b = pmap.tangent(np.zeros(n), np.array([T]))        # dP/dT times T
    if turn is None:
        phase_row = np.concatenate([flow_direction(pmap, x), [0.0]])
        sol, products = bordered_solve(pmap, [b], [phase_row], np.concatenate([-r, [0.0]]),
                                       1e-10)
        return sol[:n], T * sol[n], 0.0, products
    back = lambda v: turn.apply(v, -drift)
    g = turn.generator(x)
    rows = [np.concatenate([flow_direction(pmap, x), [0.0, 0.0]]),
            np.concatenate([g / max(np.linalg.norm(g), 1e-300), [0.0, 0.0]])]
    columns = [back(b), -turn.generator(r + x)]
    sol, products = bordered_solve(pmap, columns, rows, np.concatenate([-r, [0.0, 0.0]]), 1e-10,
                                   tangent=lambda z: back(pmap.tangent(z)))
    return sol[:n], T * sol[n], sol[n + 1], products
