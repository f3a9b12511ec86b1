"""Exceptions raised by rodstab.

`SceneError` is raised for bad input before any work starts; its message is one line that names
the offending key, the value given and what is allowed.  `ConvergenceError` is raised by a solver
that cannot continue; it says where (time, iteration, residual) and carries what was computed up
to that point, so that a long run is never lost to one bad step.  Two kinds of it end a
computation without a failed iteration: `NothingFound` (a search ran its course) and
`UnresolvedSpectrum` (no eigenvalue is trusted at the resolutions tried).
"""
from __future__ import annotations

from typing import Any


class RodstabError(Exception):
    """Base class of every error rodstab raises on purpose."""


class SceneError(RodstabError, ValueError):
    """A scene value is missing, misspelled, of the wrong type or out of range.

    Parameters
    ----------
    key : str
        Dotted name of the offending key, e.g. ``"prestress.end_to_end"``.
    message : str
        What is wrong and what is allowed.
    """

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(f"{key}: {message}")


class ConvergenceError(RodstabError, RuntimeError):
    """A solver could not produce its answer.

    Raised as such for a Newton (or other iterative) solve that failed; its message says where
    (the simulated time, the iteration, the residual).  Its subclasses are the other ways a
    computation ends without its answer: `NothingFound` (a search ran its course) and
    `UnresolvedSpectrum` (no eigenvalue is trusted at the resolutions tried), whose messages
    carry no iteration or residual because none failed.

    Attributes
    ----------
    time : float or None
        Simulated time of the step that failed (s), None for a static solve.
    iteration : int or None
        Iteration at which the solver gave up; None where no iteration failed.
    residual : float or None
        Scaled residual norm at that iteration.
    partial : Any
        The result computed until the failure (a `Trajectory` for a time run), or None.
    """

    def __init__(self, message: str, *, time: float | None = None, iteration: int | None = None,
                 residual: float | None = None, partial: Any = None):
        self.time = time
        self.iteration = iteration
        self.residual = residual
        self.partial = partial
        where = []
        if time is not None:
            where.append(f"t = {time:.6g} s")
        if iteration is not None:
            where.append(f"Newton iteration {iteration}")
        if residual is not None:
            where.append(f"residual {residual:.3e}")
        super().__init__(f"{message} ({', '.join(where)})" if where else message)


class NothingFound(ConvergenceError):
    """A search ended without finding what it looks for: no instability up to the largest load
    searched, no sign change over a grid, the probes exhausted.  Often a physical answer (the
    rod is stable there), which no change of resolution alters.  ``partial`` holds what the
    search computed."""

    def __init__(self, message: str, *, partial: Any = None):
        super().__init__(message, partial=partial)


class UnresolvedSpectrum(ConvergenceError):
    """No eigenvalue agrees between the two resolutions compared: the spectrum is not resolved.

    Attributes ``N`` (the resolution, or None) and ``partial``, beside those of
    `ConvergenceError`.
    """

    def __init__(self, message: str, *, N: int | None = None, partial: Any = None):
        self.N = N
        super().__init__(message, partial=partial)


class SelfContactError(ConvergenceError):
    """The rod reached itself (the model has no contact forces): the run stops there.

    Attributes as `ConvergenceError`, plus ``distance`` (m, between the closest non-neighbouring
    segments) and ``s_pair`` (their arc lengths, m).
    """

    def __init__(self, *, time: float | None, distance: float, s_pair: tuple[float, float],
                 diameter: float, partial: Any = None):
        self.distance = distance
        self.s_pair = s_pair
        when = f"at t = {time:.6g} s" if time is not None else "in its rest state"
        RuntimeError.__init__(self, f"self-contact: the rod reaches itself {when} "
                                    f"(s = {s_pair[0]:.4g} m and {s_pair[1]:.4g} m are "
                                    f"{distance:.3g} m apart, diameter {diameter:.3g} m); "
                                    f"the model has no contact forces, so the run stops")
        self.time = time
        self.iteration = None
        self.residual = None
        self.partial = partial
