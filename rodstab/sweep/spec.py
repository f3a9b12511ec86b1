"""The sweep spec: a base scene, axes of dotted keys, and the quantity to compute at each point.

A spec is a TOML (or JSON) file, or the same nested dict::

    name = "slack_load"               # optional; default: the file's stem
    quantity = "summary"              # summary | critical | onset | "package.module:function"
    base = "prestressed_stokes"       # a scene file (relative to the spec), a shipped scene's
                                      # name, or an inline scene table; default: the defaults
    mode = "grid"                     # grid: every combination of the axes; zip: axes paired
    plot = "frequency_hz"             # optional: the result column to plot

    [scene]                           # optional overrides on top of base (scene-file keys)
    numerics = { nodes = 16, t_end = 2.0 }

    [options]                         # options of the quantity, e.g. param = "tip_follower"

    [axes]                            # dotted scene keys -> values
    "loads.follower_density" = [5.0, 10.0, 15.0]
    "prestress.end_to_end" = { start = 0.5, stop = 0.9, num = 5 }   # linspace, ends included
    "drag.law" = ["stokes", "morrison"]
    # also { start, stop, step } (ends included when hit) and { start, stop, num, log = true }

    [[points]]                        # optional explicit list of points (dotted keys -> value);
    "ends.right" = "free"             # with axes too, every point is combined with every grid
                                      # node

Every point's scene is built and validated when the spec is read, before any work starts; a bad
value raises `SceneError` naming the scene key and the sweep point.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import SceneError
from ..scene import Scene, read_table, resolve_scene, scene_from_dict

SPEC_KEYS = ("name", "quantity", "base", "scene", "options", "axes", "points", "mode", "plot")
MODES = ("grid", "zip")
RANGE_KEYS = {"start", "stop", "num", "step", "log"}
MAX_POINTS = 1_000_000


@dataclass(frozen=True)
class Point:
    """One point of a sweep.

    Attributes
    ----------
    index : int
        Position in the sweep's order (grid order: the last axis varies fastest).
    values : dict of str -> value
        The swept values at this point, by dotted scene key.
    scene : Scene
        The validated scene of the point.
    """

    index: int
    values: dict
    scene: Scene


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep spec (see the module docstring for the file format).

    Attributes
    ----------
    name : str
    quantity : str
        Registry name (`rodstab.sweep.quantities.QUANTITIES`) or ``"module:function"``.
    options : dict
        Options of the quantity.
    base : dict
        Nested scene dict every point starts from (base scene plus the ``[scene]`` overrides).
    axes : tuple of (str, tuple)
        Dotted key and its values, in the spec's order.
    points : tuple of dict
        Explicit points (dotted key -> value).
    mode : str
        ``grid`` or ``zip``.
    plot : str or None
        Result column to plot (default: the quantity's primary column).
    source : str or None
        The spec file, when read from one.
    """

    name: str
    quantity: str
    options: dict = field(default_factory=dict)
    base: dict = field(default_factory=dict)
    axes: tuple = ()
    points: tuple = ()
    mode: str = "grid"
    plot: str | None = None
    source: str | None = None

    @property
    def axis_keys(self) -> tuple[str, ...]:
        """Dotted keys that vary over the sweep (axes first, then the keys of explicit points)."""
        keys = [k for k, _ in self.axes]
        for p in self.points:
            keys += [k for k in p if k not in keys]
        return tuple(keys)

    def expand(self) -> list[Point]:
        """Every point of the sweep with its validated scene (raises `SceneError` on a bad one)."""
        if self.mode == "zip" and self.axes:
            lengths = {k: len(v) for k, v in self.axes}
            if len(set(lengths.values())) > 1:
                raise SceneError("spec.axes", f"mode = 'zip' needs axes of one length, got "
                                              f"{', '.join(f'{k}: {n}' for k, n in lengths.items())}")
            combos = [dict(zip([k for k, _ in self.axes], vals))
                      for vals in zip(*[v for _, v in self.axes])]
        else:
            combos = [dict(zip([k for k, _ in self.axes], vals))
                      for vals in itertools.product(*[v for _, v in self.axes])]
        explicit = list(self.points) or [{}]
        total = len(explicit) * len(combos)
        if total > MAX_POINTS:
            raise SceneError("spec.axes", f"gives {total} points; allowed at most {MAX_POINTS}")
        out = []
        for i, (extra, combo) in enumerate(itertools.product(explicit, combos)):
            values = {**extra, **combo}
            out.append(Point(i, values, _point_scene(self.base, values, i)))
        return out


def _point_scene(base: Mapping, values: Mapping[str, Any], index: int) -> Scene:
    data = {sec: dict(v) for sec, v in base.items()}
    for key, value in values.items():
        section, _, name = key.partition(".")
        if not name or "." in name:
            raise SceneError(key, "a swept key must be 'section.key', e.g. 'loads.follower_density'")
        data.setdefault(section, {})
        if not isinstance(data[section], dict):
            raise SceneError(section, "must be a table of keys")
        data[section][name] = value
    try:
        return scene_from_dict(data)
    except SceneError as exc:
        what = ", ".join(f"{k} = {v!r}" for k, v in values.items())
        raise SceneError(exc.key, f"{_message(exc)} (sweep point {index}: {what or 'base scene'})"
                         ) from None


def _message(exc: SceneError) -> str:
    text = str(exc)
    prefix = f"{exc.key}: "
    return text[len(prefix):] if text.startswith(prefix) else text


def _plain(key: str, value: Any) -> Any:
    """A swept value as a plain Python scalar (numpy scalars from ranges become float/int)."""
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, (int, float)):
        return value
    raise SceneError(key, f"swept values must be numbers, strings or booleans, got {value!r}")


def _axis_values(key: str, raw: Any) -> tuple:
    """The values of one axis: a list, or a range table {start, stop, num | step [, log]}."""
    where = f"spec.axes.{key}"
    if isinstance(raw, (list, tuple)):
        if not raw:
            raise SceneError(where, "must list at least one value")
        return tuple(_plain(where, v) for v in raw)
    if isinstance(raw, Mapping):
        unknown = set(raw) - RANGE_KEYS
        if unknown:
            raise SceneError(where, f"unknown range key {sorted(unknown)[0]!r}; a range is "
                                    f"{{start, stop, num}} or {{start, stop, step}} (log = true "
                                    f"with num)")
        for k in ("start", "stop"):
            v = raw.get(k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise SceneError(f"{where}.{k}", f"must be a finite number, got {v!r}")
        start, stop = float(raw["start"]), float(raw["stop"])
        if ("num" in raw) == ("step" in raw):
            raise SceneError(where, "a range needs exactly one of num or step")
        log = raw.get("log", False)
        if not isinstance(log, bool):
            raise SceneError(f"{where}.log", f"must be true or false, got {log!r}")
        if "num" in raw:
            num = raw["num"]
            if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= MAX_POINTS:
                raise SceneError(f"{where}.num", f"must be an integer in [1, {MAX_POINTS}], "
                                                 f"got {num!r}")
            if log:
                if start <= 0 or stop <= 0:
                    raise SceneError(where, "log = true needs start and stop > 0")
                vals = np.geomspace(start, stop, num)
            else:
                vals = np.linspace(start, stop, num)
            return tuple(float(v) for v in vals)
        if log:
            raise SceneError(f"{where}.log", "log = true needs num, not step")
        step = raw["step"]
        if isinstance(step, bool) or not isinstance(step, (int, float)) or not math.isfinite(step) \
                or step == 0 or (stop - start) * step < 0:
            raise SceneError(f"{where}.step", f"must be a finite number of the sign of stop - start, "
                                              f"got {step!r}")
        # k * step from start, not a running sum: no drift, and stop is hit exactly when it is
        # a whole number of steps away (to a relative 1e-9)
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if n > MAX_POINTS:
            raise SceneError(where, f"gives {n} values; allowed at most {MAX_POINTS}")
        return tuple(start + k * step for k in range(n))
    raise SceneError(where, f"must be a list of values or a range table, got {raw!r}")


def _flatten_axes(raw: Mapping, prefix: str = "") -> dict[str, Any]:
    """Dotted keys of the axes table; an unquoted TOML key ``loads.x = [...]`` arrives nested."""
    out: dict[str, Any] = {}
    for k, v in raw.items():
        if not isinstance(k, str):
            raise SceneError("spec.axes", f"keys must be strings, got {k!r}")
        key = f"{prefix}{k}"
        if isinstance(v, Mapping) and not (set(v) & {"start", "stop"}):
            out.update(_flatten_axes(v, key + "."))
        else:
            out[key] = v
    return out


def _base_scene(base: Any, root: Path | None) -> dict:
    if base is None:
        return {}
    if isinstance(base, Mapping):
        return {str(k): dict(v) if isinstance(v, Mapping) else v for k, v in base.items()}
    if not isinstance(base, str):
        raise SceneError("spec.base", f"must be a scene file, a shipped scene name or a table, "
                                      f"got {base!r}")
    candidates = []
    path = Path(base)
    if not path.is_absolute() and root is not None:
        candidates.append(root / path)
    for c in candidates:
        if c.is_file():
            return read_table(c, "spec.base")
    return read_table(resolve_scene(base, "spec.base"), "spec.base")


def _merge(base: dict, over: Mapping) -> dict:
    out = {k: dict(v) if isinstance(v, Mapping) else v for k, v in base.items()}
    for sec, vals in over.items():
        if not isinstance(vals, Mapping):
            raise SceneError(f"spec.scene.{sec}", "must be a table of keys")
        out.setdefault(sec, {})
        if not isinstance(out[sec], dict):
            raise SceneError(str(sec), "must be a table of keys")
        out[sec].update(vals)
    return out


def spec_from_dict(data: Mapping[str, Any], *, root: str | Path | None = None,
                   name: str | None = None, source: str | None = None) -> SweepSpec:
    """Parse and check a sweep spec given as a nested dict (see the module docstring).

    Parameters
    ----------
    data : mapping
        The spec.
    root : path, optional
        Folder that a relative ``base`` path is taken from (the spec file's folder).
    name : str, optional
        Default name when the spec has none.

    Raises
    ------
    SceneError
        Naming ``spec.<key>`` for a bad spec entry; the quantity and every point are checked
        later by `rodstab.sweep.run.prepare`.
    """
    if not isinstance(data, Mapping):
        raise SceneError("spec", f"must be a table, got {type(data).__name__}")
    for key in data:
        if key not in SPEC_KEYS:
            import difflib
            near = difflib.get_close_matches(str(key), SPEC_KEYS, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise SceneError(f"spec.{key}", f"unknown key{hint}; allowed: {', '.join(SPEC_KEYS)}")
    quantity = data.get("quantity")
    if not isinstance(quantity, str) or not quantity:
        raise SceneError("spec.quantity", f"must name the quantity (summary | critical | onset | "
                                          f"module:function), got {quantity!r}")
    mode = data.get("mode", "grid")
    if mode not in MODES:
        raise SceneError("spec.mode", f"must be one of {' | '.join(MODES)}, got {mode!r}")
    options = data.get("options", {})
    if not isinstance(options, Mapping):
        raise SceneError("spec.options", "must be a table")
    plot = data.get("plot")
    if plot is not None and not isinstance(plot, str):
        raise SceneError("spec.plot", f"must be a result column name, got {plot!r}")
    root = Path(root) if root is not None else None
    base = _base_scene(data.get("base"), root)
    over = data.get("scene", {})
    if not isinstance(over, Mapping):
        raise SceneError("spec.scene", "must be a table of scene sections")
    base = _merge(base, over)
    axes_raw = data.get("axes", {})
    if not isinstance(axes_raw, Mapping):
        raise SceneError("spec.axes", "must be a table of dotted scene keys")
    axes = tuple((k, _axis_values(k, v)) for k, v in _flatten_axes(axes_raw).items())
    points_raw = data.get("points", [])
    if not isinstance(points_raw, (list, tuple)) or not all(isinstance(p, Mapping)
                                                            for p in points_raw):
        raise SceneError("spec.points", "must be a list of tables of dotted scene keys")
    points = tuple({k: _plain(f"spec.points.{k}", v) for k, v in _flatten_axes(p).items()}
                   for p in points_raw)
    nm = data.get("name", name or "sweep")
    if not isinstance(nm, str) or not nm or any(c in nm for c in "/\\\0"):
        raise SceneError("spec.name", f"must be a non-empty name without path separators, got {nm!r}")
    return SweepSpec(name=nm, quantity=quantity, options=dict(options), base=base, axes=axes,
                     points=points, mode=mode, plot=plot, source=source)


def load_spec(path: str | Path) -> SweepSpec:
    """Read a sweep spec from a TOML file (or a JSON file, by its ``.json`` suffix)."""
    path = Path(path)
    data = read_table(path, "spec")
    return spec_from_dict(data, root=path.parent, name=path.stem, source=str(path))
