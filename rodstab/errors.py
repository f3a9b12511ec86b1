"""Exceptions raised by rodstab.

`SceneError` is raised for bad input before any work starts; its message is one line that names
the offending key, the value given and what is allowed.  `ConvergenceError` is raised by a solver
that cannot continue; it says where (time, iteration, residual) and carries what was computed up
to that point, so that a long run is never lost to one bad step.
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
    """A nonlinear solve failed.

    Attributes
    ----------
    time : float or None
        Simulated time of the step that failed (s), None for a static solve.
    iteration : int
        Newton iteration at which the solver gave up.
    residual : float
        Scaled residual norm at that iteration.
    partial : Any
        The result computed until the failure (a `Trajectory` for a time run), or None.
    """

    def __init__(self, message: str, *, time: float | None, iteration: int, residual: float,
                 partial: Any = None):
        self.time = time
        self.iteration = iteration
        self.residual = residual
        self.partial = partial
        where = f"t = {time:.6g} s, " if time is not None else ""
        super().__init__(f"{message} ({where}Newton iteration {iteration}, residual {residual:.3e})")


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
        self.iteration = 0
        self.residual = float("nan")
        self.partial = partial
