"""What a sweep computes at each point: a registry of quantities.

A quantity is a module-level function ``f(scene, options) -> dict`` (picklable by reference, so
that it runs in a worker process or on a Dask worker) returning a JSON-ready dict.  A result
with a ``"failure"`` entry is a point whose solver gave up (a finished, stored result: it is not
recomputed); whatever the solver computed until then stays in the dict.

Built in: ``summary`` (a time run, `rodstab.analysis.summary`), ``critical``
(`rodstab.stability.critical_load`) and ``onset`` (``rodstab.onset.find_onset`` where that
module exists; a spec asking for it in a build without it gets a one-line error).  Others are
added by `register_quantity`, or named in a spec as ``"package.module:function"``.
"""
from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from ..errors import ConvergenceError, SceneError
from ..files import finite_plain
from ..model import LOADS
from ..scene import Scene


@dataclass(frozen=True)
class Quantity:
    """A registered quantity.

    Attributes
    ----------
    name : str
    func : callable
        ``func(scene, options) -> dict``, module level.
    resolve : callable
        ``resolve(scene, options) -> dict``: the options with every default filled in for this
        scene (the store key hashes the resolved options, so an omitted default and the same
        value given explicitly share one result); raises `SceneError` on a bad option.
    primary : str
        Result column plotted by default.
    columns : tuple of str
        Result columns put first in the summary table.
    version : str
        Part of the store key: bump it when the function's results change meaning.
    available : callable
        ``available() -> str | None``: None when usable, else why not.
    """

    name: str
    func: Callable[[Scene, dict], dict]
    resolve: Callable[[Scene, dict], dict]
    primary: str
    columns: tuple = ()
    version: str = "1"
    available: Callable[[], str | None] = field(default=lambda: None)


QUANTITIES: dict[str, Quantity] = {}


def register_quantity(name: str, func: Callable, *, resolve: Callable | None = None,
                      primary: str = "value", columns: tuple = (), version: str = "1",
                      available: Callable[[], str | None] | None = None) -> Quantity:
    """Add a quantity to the registry (returns it); see `Quantity` for the arguments."""
    q = Quantity(name=name, func=func, resolve=resolve or _no_options(name), primary=primary,
                 columns=tuple(columns), version=version,
                 available=available or (lambda: None))
    QUANTITIES[name] = q
    return q


def _no_options(name: str):
    return lambda scene, options: _check_options(name, options, {})


def _check_options(name: str, options: Mapping, allowed: Mapping[str, Any]) -> dict:
    for k in options:
        if k not in allowed:
            listed = ", ".join(allowed) or "none"
            raise SceneError(f"spec.options.{k}", f"unknown option of quantity {name!r}; "
                                                  f"allowed: {listed}")
    return dict(options)


#: a result made JSON-ready for the store: numpy values plain, NaN and infinities as None
jsonable = finite_plain


# -- summary: a time run ------------------------------------------------------------------------
def summary_record(scene: Scene):
    """The record selection of ``rodstab simulate`` (mid-span position, shear; ~50 Hz)."""
    from ..sim import RecordSpec
    dt = scene.numerics.time_step
    every = max(1, int(round(0.02 / dt))) if dt < 0.02 else 1
    return RecordSpec(every=every, positions_at=(0.5 * scene.rod.length,))


def summary_quantity(scene: Scene, options: dict) -> dict:
    """`rodstab.analysis.summary` of a time run of the scene with its own numerics.

    The record selection is that of ``rodstab simulate`` (so the numbers equal its JSON but for
    the run time).  A Newton failure gives the summary of the part computed, with ``failure``
    (the message) and ``failure_time`` (s).
    """
    from ..analysis import summary
    from ..sim import simulate
    try:
        traj = simulate(scene, record=summary_record(scene))
    except ConvergenceError as exc:
        out = summary(exc.partial) if exc.partial is not None and exc.partial.t.size else {}
        out.update(failure=str(exc), failure_time=exc.time)
        return out
    return summary(traj)


register_quantity("summary", summary_quantity, primary="frequency_hz",
                  columns=("frequency_hz", "amplitude", "closure_error_max", "steps",
                           "newton_iterations_mean", "runtime_s"))


# -- critical: the spectral critical load -------------------------------------------------------
def _resolve_critical(scene: Scene, options: dict) -> dict:
    from ..stability import default_param
    opts = _check_options("critical", options, {"param": None, "N": None, "N_refine": None,
                                                "family": None})
    param = opts.get("param") or default_param(scene)
    if param not in LOADS:
        raise SceneError("spec.options.param", f"must be {' | '.join(LOADS)}, got {param!r}")
    family = opts.get("family", "both")
    if family not in CRITICAL_FAMILIES:
        raise SceneError("spec.options.family",
                         f"must be {' | '.join(CRITICAL_FAMILIES)}, got {family!r}")
    # no N: the resolution is chosen to meet the scene's rtol, as `rodstab critical` does
    out = {"param": param, "family": family,
           "N": opts.get("N", scene.numerics.chebyshev_points)}
    out["N_refine"] = opts.get("N_refine", None if out["N"] is None else out["N"] + 16)
    for k in ("N", "N_refine"):
        v = out[k]
        if v is not None and (isinstance(v, bool) or not isinstance(v, int)
                              or not 8 <= v <= 4096):
            raise SceneError(f"spec.options.{k}", f"must be an integer in [8, 4096], got {v!r}")
    return out


#: the ``family`` option of the critical quantity, as `rodstab critical --family`
CRITICAL_FAMILIES = ("both", "in-plane")


def critical_quantity(scene: Scene, options: dict) -> dict:
    """The first loss of stability (`rodstab.stability.critical_load`, or with ``family`` both
    `rodstab.stability.outofplane.critical_load_3d`): value, kind, family, frequency, error
    estimate, run time."""
    from ..stability import critical_load
    from ..stability.outofplane import critical_load_3d
    solve = critical_load_3d if options.get("family", "both") == "both" else critical_load
    try:
        cp = solve(scene, options["param"], N=options["N"], N_refine=options["N_refine"])
    except ConvergenceError as exc:
        return {"param": options["param"], "failure": str(exc)}
    keep = ("param", "value", "units", "kind", "frequency", "error_estimate", "runtime_s", "N",
            "N_coarse", "value_coarse", "dimensionless", "family", "stable_at_zero")
    data = {**cp.to_dict(), "family": getattr(cp, "family", "in-plane")}
    return {k: jsonable(data[k]) for k in keep if k in data}


register_quantity("critical", critical_quantity, resolve=_resolve_critical, primary="value",
                  columns=("param", "value", "units", "kind", "family", "frequency",
                           "error_estimate", "runtime_s"))


# -- onset: time-domain onset, from rodstab.onset when that module exists ---------------------
def _onset_available() -> str | None:
    try:
        module = importlib.import_module("rodstab.onset")
    except ModuleNotFoundError:
        return "needs rodstab.onset.find_onset, which this build does not have"
    if not hasattr(module, "find_onset"):
        return "needs rodstab.onset.find_onset, which rodstab.onset does not define"
    return None


# keyword options passed through to find_onset (the others would change nothing or nest pools)
ONSET_OPTIONS = ("guess", "rel_tol", "ramp_time", "hold_time", "jump_tol", "max_probes")


def _resolve_onset(scene: Scene, options: dict) -> dict:
    from ..stability import default_param
    opts = _check_options("onset", options, {"param": None, **dict.fromkeys(ONSET_OPTIONS)})
    for k in ONSET_OPTIONS:
        v = opts.get(k)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))
                              or not math.isfinite(v) or v <= 0):
            raise SceneError(f"spec.options.{k}", f"must be a positive number, got {v!r}")
    return {**opts, "param": opts.get("param") or default_param(scene)}


def onset_quantity(scene: Scene, options: dict) -> dict:
    """``rodstab.onset.find_onset(scene, param, ...)``: its ``rodstab onset`` JSON."""
    from ..onset import find_onset  # absent builds are refused by `_onset_available` first
    kwargs = {k: options[k] for k in ONSET_OPTIONS if options.get(k) is not None}
    if "max_probes" in kwargs:
        kwargs["max_probes"] = int(kwargs["max_probes"])
    try:
        res = find_onset(scene, options["param"], **kwargs)
    except ConvergenceError as exc:
        return {"param": options["param"], "failure": str(exc)}
    return jsonable(res.to_dict())


register_quantity("onset", onset_quantity, resolve=_resolve_onset, primary="value",
                  columns=("param", "value", "bracket", "kind", "runtime_s"),
                  available=_onset_available)


def get_quantity(name: str) -> Quantity:
    """The quantity of a spec: a registry name or ``"package.module:function"``.

    Raises
    ------
    SceneError
        ``spec.quantity`` when the name is unknown, not importable, or not available here.
    """
    if name in QUANTITIES:
        q = QUANTITIES[name]
        why = q.available()
        if why:
            usable = ", ".join(n for n, x in QUANTITIES.items() if not x.available())
            raise SceneError("spec.quantity", f"{name!r} {why}; available here: {usable}")
        return q
    if ":" in name:
        module_name, _, func_name = name.partition(":")
        try:
            func = getattr(importlib.import_module(module_name), func_name)
        except (ImportError, AttributeError) as exc:
            raise SceneError("spec.quantity", f"cannot import {name!r}: {exc}") from None
        if not callable(func):
            raise SceneError("spec.quantity", f"{name!r} is not a function")
        return Quantity(name=name, func=func, resolve=lambda scene, options: dict(options),
                        primary="value")
    usable = ", ".join(n for n, x in QUANTITIES.items() if not x.available())
    raise SceneError("spec.quantity", f"unknown quantity {name!r}; available: {usable}, "
                                      f"or 'package.module:function'")


def available_quantities() -> list[str]:
    """Names of the registered quantities usable in this build."""
    return [n for n, q in QUANTITIES.items() if not q.available()]
