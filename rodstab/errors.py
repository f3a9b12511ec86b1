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
