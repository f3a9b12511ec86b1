"""The scene: what is simulated, apart from how.

A scene is the rod, its end conditions, the pre-stress, the loads, the drag law and the initial
disturbance; `Numerics` says how it is solved.  Scenes are frozen dataclasses built from a TOML
file (`load_scene`) or a nested dict (`scene_from_dict`) whose keys are those of
``docs/scene_format.md``.  Every value is validated before any work starts; a bad value raises a
`SceneError` naming the dotted key and what is allowed.

Conventions
-----------
Arc length s runs from 0 to L.  The body frame (a1, a2, a3) has a3 along the tangent.  The straight
reference rod lies along the inertial e3 axis from the origin; planar motion is in the (e1, e3)
plane, bending about a2.  Follower loads are compressive: they act along -a3 (toward s = 0).
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .drag import DRAG_LAWS as _DRAG_REGISTRY
from .errors import SceneError
from .model import ENDS as _END_REGISTRY

END_KINDS = tuple(_END_REGISTRY)        # the kinds of `rodstab.model.ENDS`
DRAG_LAWS = tuple(_DRAG_REGISTRY)       # the names of `rodstab.drag.DRAG_LAWS`
PLANES = ("in", "out", "both")

# Upper bounds of the grid sizes and of a time run's length: far beyond any useful value, low
# enough that a typo (nodes = 64000000) fails at once instead of exhausting memory or time.
MAX_NODES = 100_000
MAX_CHEBYSHEV = 4096
MAX_NEWTON_ITER = 10_000
MAX_STEPS = 1e8


def _number(key: str, value: Any, *, low: float | None = None, high: float | None = None,
            low_open: bool = False, high_open: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(key, f"must be a number, got {_short(value)}")
    try:
        value = float(value)
    except OverflowError:  # an integer beyond the float range
        raise SceneError(key, "must be finite, got an integer beyond the float range") from None
    if not math.isfinite(value):
        raise SceneError(key, f"must be finite, got {value!r}")
    if low is not None and (value < low or (low_open and value == low)):
        rel = ">" if low_open else ">="
        raise SceneError(key, f"must be {rel} {low:g}, got {value:g}")
    if high is not None and (value > high or (high_open and value == high)):
        rel = "<" if high_open else "<="
        raise SceneError(key, f"must be {rel} {high:g}, got {value:g}")
    return value


def _short(value: Any, limit: int = 60) -> str:
    """repr of a bad value, on one line and cut to ``limit`` characters (messages stay one line)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _choice(key: str, value: Any, allowed: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise SceneError(key, f"must be one of {' | '.join(allowed)}, got {_short(value)}")
    return value


def _integer(key: str, value: Any, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SceneError(key, f"must be an integer, got {_short(value)}")
    if value < low:
        raise SceneError(key, f"must be >= {low}, got {value}")
    if high is not None and value > high:
        # a bound on the grid sizes keeps a typo from exhausting memory instead of failing
        raise SceneError(key, f"must be <= {high}, got {_short(value)}")
    return value


@dataclass(frozen=True)
class Rod:
    """Material and geometry of a uniform, straight-when-unstressed rod (SI units).

    The defaults are Table 1 of the reference paper as printed.  ``bending_stiffness`` and
    ``torsional_stiffness`` override E*I1 (= E*I2) and G*I3 when given.
    """

    length: float = 8.0
    diameter: float = 0.0096
    mass_per_length: float = 0.2019
    youngs_modulus: float = 68.95e9
    shear_modulus: float = 27.58e9
    I1: float = 4.24e-10
    I2: float | None = None
    I3: float = 8.48e-10
    bending_stiffness: float | None = None
    torsional_stiffness: float | None = None

    def __post_init__(self):
        _number("rod.length", self.length, low=0.0, low_open=True)
        _number("rod.diameter", self.diameter, low=0.0, low_open=True)
        _number("rod.mass_per_length", self.mass_per_length, low=0.0)
        for name in ("youngs_modulus", "shear_modulus", "I1", "I3"):
            _number(f"rod.{name}", getattr(self, name), low=0.0, low_open=True)
        for name in ("I2", "bending_stiffness", "torsional_stiffness"):
            if getattr(self, name) is not None:
                _number(f"rod.{name}", getattr(self, name), low=0.0, low_open=True)
        if self.diameter >= self.length:
            raise SceneError("rod.diameter", f"must be smaller than rod.length = {self.length:g}, "
                                             f"got {self.diameter:g}")

    @property
    def EI1(self) -> float:
        """Bending stiffness about a1 (N m^2)."""
        if self.bending_stiffness is not None:
            return self.bending_stiffness
        return self.youngs_modulus * self.I1

    @property
    def EI2(self) -> float:
        """Bending stiffness about a2 (N m^2); the in-plane stiffness of planar scenes."""
        if self.bending_stiffness is not None:
            return self.bending_stiffness
        return self.youngs_modulus * (self.I1 if self.I2 is None else self.I2)

    @property
    def GJ(self) -> float:
        """Torsional stiffness (N m^2)."""
        if self.torsional_stiffness is not None:
            return self.torsional_stiffness
        if self.bending_stiffness is not None:
            # keep the Table 1 ratio G I3 / (E I1) when only EI is given
            return self.bending_stiffness * (self.shear_modulus * self.I3) / (self.youngs_modulus * self.I1)
        return self.shear_modulus * self.I3

    @property
    def stiffness(self) -> np.ndarray:
        """Diagonal of the constitutive matrix B = diag(EI1, EI2, GJ), shape (3,)."""
        return np.array([self.EI1, self.EI2, self.GJ])

    @property
    def area(self) -> float:
        """Cross-section area pi d^2 / 4 (m^2)."""
        return math.pi * self.diameter ** 2 / 4.0

    @property
    def rotary_inertia(self) -> np.ndarray:
        """Diagonal of the moment-of-inertia tensor per unit length (kg m), shape (3,).

        The density is m / A, so I_m = (m / A) diag(I1, I2, I3).  When ``bending_stiffness``
        is given (a scene without material data), the second moments are those of the circular
        section of the given diameter: I_m = m d^2 diag(1/16, 1/16, 1/8).
        """
        if self.bending_stiffness is not None:
            return self.mass_per_length * self.diameter ** 2 * np.array([1 / 16, 1 / 16, 1 / 8])
        rho = self.mass_per_length / self.area
        i2 = self.I1 if self.I2 is None else self.I2
        return rho * np.array([self.I1, i2, self.I3])

    @property
    def slenderness(self) -> float:
        """L / d."""
        return self.length / self.diameter


@dataclass(frozen=True)
class Ends:
    """End conditions at s = 0 (``left``) and s = L (``right``)."""

    left: str = "clamped"
    right: str = "clamped"

    def __post_init__(self):
        _choice("ends.left", self.left, END_KINDS)
        _choice("ends.right", self.right, END_KINDS)
        if self.left == "free" and self.right == "free":
            raise SceneError("ends", "a free-free rod has no support: set ends.left or ends.right "
                                     "to clamped, pinned or hinged")


@dataclass(frozen=True)
class Prestress:
    """Pre-stress by bringing the ends together, end_to_end = L_ee / L in (0, 1], and by
    turning the right clamp about the chord by ``twist`` turns (an initially twisted rod)."""

    end_to_end: float = 1.0
    twist: float = 0.0

    def __post_init__(self):
        _number("prestress.end_to_end", self.end_to_end, low=0.0, high=1.0, low_open=True)
        _number("prestress.twist", self.twist, low=-50.0, high=50.0)


@dataclass(frozen=True)
class Loads:
    """Follower loads, compressive (directed along -a3, toward s = 0)."""

    follower_density: float = 0.0
    tip_follower: float = 0.0

    def __post_init__(self):
        _number("loads.follower_density", self.follower_density)
        _number("loads.tip_follower", self.tip_follower)


@dataclass(frozen=True)
class Drag:
    """Fluid drag, paper Eqs. 7 (Stokes, linear) and 8 (Morrison, quadratic)."""

    law: str = "none"
    fluid_density: float = 1000.0
    Cn: float = 0.1
    Ct: float = 0.01

    @property
    def model(self):
        """The registered `rodstab.drag.DragLaw` of ``law``."""
        return _DRAG_REGISTRY[self.law]

    def __post_init__(self):
        _choice("drag.law", self.law, DRAG_LAWS)
        _number("drag.fluid_density", self.fluid_density, low=0.0)
        _number("drag.Cn", self.Cn, low=0.0)
        _number("drag.Ct", self.Ct, low=0.0)


@dataclass(frozen=True)
class Perturbation:
    """Initial disturbance of a time-domain run.

    In the plane (``plane = "in"``) the rod starts at rest in the static shape it takes under an
    extra small transverse load p(s) = sin(pi s / L) + sin(2 pi s / L) / 2 (which excites the
    symmetric and the antisymmetric modes), scaled so that the peak transverse displacement from
    the base state equals ``amplitude``.  A rod whose left end is not clamped turns freely under
    follower loads, so no static shape holds that disturbance: it starts in its base shape with
    an in-plane bending velocity field instead.  Out of the plane (``"out"``) the rod starts in
    its base shape with an out-of-plane velocity field.  Velocity fields peak at ``amplitude``
    times the lowest clamped-clamped bending frequency of the straight rod (EI / (c_n L^4)
    without inertia).  ``"both"`` applies the in-plane and the out-of-plane disturbance.
    """

    amplitude: float = 1e-3
    plane: str = "in"

    def __post_init__(self):
        _number("perturbation.amplitude", self.amplitude, low=0.0)
        _choice("perturbation.plane", self.plane, PLANES)


#: Resolutions used where a scene leaves them to rodstab and the command has no accuracy
#: control of its own (the starting point of the commands that do).
DEFAULT_NODES = 64
DEFAULT_DT = 0.01
DEFAULT_CHEBYSHEV = 32


@dataclass(frozen=True)
class Numerics:
    """How a scene is solved (not what): accuracy, grids, time step, dissipation, Newton tolerances.

    ``nodes``, ``dt`` and ``chebyshev_points`` are ``None`` unless the scene (or the command line)
    gives them: rodstab then chooses the resolution to meet ``rtol`` (each command has its own
    default tolerance).  Given, they fix the numerics and the result says whether its own error
    check passed.  `grid_nodes`, `time_step` and `chebyshev_degree` are the values used where no
    accuracy control applies.
    """

    nodes: int | None = None
    dt: float | None = None
    rho_inf: float = 0.5
    t_end: float = 60.0
    chebyshev_points: int | None = None
    rtol: float | None = None
    newton_tol: float = 1e-10
    newton_max_iter: int = 25

    def __post_init__(self):
        if self.nodes is not None:
            _integer("numerics.nodes", self.nodes, 4, MAX_NODES)
        if self.dt is not None:
            _number("numerics.dt", self.dt, low=0.0, low_open=True)
        _number("numerics.rho_inf", self.rho_inf, low=0.0, high=1.0)
        _number("numerics.t_end", self.t_end, low=0.0)
        if self.chebyshev_points is not None:
            _integer("numerics.chebyshev_points", self.chebyshev_points, 8, MAX_CHEBYSHEV)
        if self.rtol is not None:
            _number("numerics.rtol", self.rtol, low=1e-13, high=0.5)
        _number("numerics.newton_tol", self.newton_tol, low=0.0, low_open=True)
        _integer("numerics.newton_max_iter", self.newton_max_iter, 1, MAX_NEWTON_ITER)
        # impossible combinations: a run that could never end, or one with no step at all
        dt = self.time_step
        if self.t_end / dt > MAX_STEPS:
            raise SceneError("numerics.dt", f"gives t_end / dt = {self.t_end / dt:.3g} steps; "
                                            f"allowed at most {MAX_STEPS:.0e} (raise dt or lower "
                                            f"numerics.t_end)")
        if self.dt is not None and 0.0 < self.t_end < self.dt:
            raise SceneError("numerics.dt", f"must be <= numerics.t_end = {self.t_end:g} (or set "
                                            f"t_end = 0 for no time run), got {self.dt:g}")

    @property
    def grid_nodes(self) -> int:
        """Simulator grid: ``nodes`` if given, else `DEFAULT_NODES`."""
        return DEFAULT_NODES if self.nodes is None else self.nodes

    @property
    def time_step(self) -> float:
        """Time step: ``dt`` if given, else `DEFAULT_DT`."""
        return DEFAULT_DT if self.dt is None else self.dt

    @property
    def chebyshev_degree(self) -> int:
        """Chebyshev degree: ``chebyshev_points`` if given, else `DEFAULT_CHEBYSHEV`."""
        return DEFAULT_CHEBYSHEV if self.chebyshev_points is None else self.chebyshev_points


@dataclass(frozen=True)
class Scene:
    """A complete scene: what is solved (rod, ends, prestress, loads, drag, perturbation) and the
    default numerics to solve it with."""

    rod: Rod = field(default_factory=Rod)
    ends: Ends = field(default_factory=Ends)
    prestress: Prestress = field(default_factory=Prestress)
    loads: Loads = field(default_factory=Loads)
    drag: Drag = field(default_factory=Drag)
    perturbation: Perturbation = field(default_factory=Perturbation)
    numerics: Numerics = field(default_factory=Numerics)

    def __post_init__(self):
        if self.prestress.end_to_end < 1.0 and "free" in (self.ends.left, self.ends.right):
            raise SceneError("prestress.end_to_end",
                             f"< 1 needs both ends clamped or pinned, got ends "
                             f"{self.ends.left}-{self.ends.right}")
        if self.prestress.twist != 0.0 and (self.ends.left, self.ends.right) != ("clamped",
                                                                                 "clamped"):
            raise SceneError("prestress.twist", f"turns the right clamp: it needs both ends "
                                                f"clamped, got {self.ends.left}-"
                                                f"{self.ends.right}")
        if self.loads.tip_follower != 0.0 and self.ends.right != "free":
            raise SceneError("loads.tip_follower",
                             f"acts at a free right end, but ends.right = {self.ends.right!r}")
        if self.perturbation.amplitude >= self.rod.length:
            # an inextensible rod cannot move a point further than its own length
            raise SceneError("perturbation.amplitude",
                             f"must be smaller than rod.length = {self.rod.length:g}, "
                             f"got {self.perturbation.amplitude:g}")

    @property
    def is_planar(self) -> bool:
        """True when nothing drives motion out of the (e1, e3) plane: no out-of-plane
        disturbance and no twist (a twisted rod is never planar)."""
        return self.perturbation.plane == "in" and self.prestress.twist == 0.0

    def with_values(self, **dotted: Any) -> "Scene":
        """A copy with some values changed, by dotted key: ``scene.with_values(**{"loads.tip_follower": 2.0})``."""
        data = scene_to_dict(self)
        for key, value in dotted.items():
            section, _, name = key.partition(".")
            if section not in data or not name:
                raise SceneError(key, f"unknown key; sections are {', '.join(data)}")
            data[section][name] = value
        return scene_from_dict(data)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The scene as a nested dict of plain values (round-trips through `scene_from_dict`)."""
        return scene_to_dict(self)


SECTIONS: dict[str, type] = {
    "rod": Rod, "ends": Ends, "prestress": Prestress, "loads": Loads, "drag": Drag,
    "perturbation": Perturbation, "numerics": Numerics,
}


def _close_matches(word: str, options) -> str:
    import difflib
    near = difflib.get_close_matches(word, list(options), n=1)
    return f" (did you mean {near[0]!r}?)" if near else ""


def scene_from_dict(data: Mapping[str, Any]) -> Scene:
    """Build and validate a `Scene` from a nested mapping with the scene file's keys.

    Raises
    ------
    SceneError
        For an unknown section or key, a value of the wrong type, or a value out of range.
    """
    if not isinstance(data, Mapping):
        raise SceneError("scene", f"must be a table of sections, got {type(data).__name__}")
    parts: dict[str, Any] = {}
    for section, values in data.items():
        if not isinstance(section, str):
            raise SceneError("scene", f"section names must be strings, got {_short(section)}")
        if section not in SECTIONS:
            raise SceneError(section, f"unknown section{_close_matches(section, SECTIONS)}; "
                                      f"allowed: {', '.join(SECTIONS)}")
        if not isinstance(values, Mapping):
            raise SceneError(section, "must be a table of keys")
        cls = SECTIONS[section]
        allowed = [f.name for f in fields(cls)]
        for key in values:
            if not isinstance(key, str):
                raise SceneError(section, f"key names must be strings, got {_short(key)}")
            if key not in allowed:
                raise SceneError(f"{section}.{key}", f"unknown key{_close_matches(key, allowed)}; "
                                                     f"allowed: {', '.join(allowed)}")
        try:
            parts[section] = cls(**dict(values))
        except TypeError as exc:  # pragma: no cover - guarded by the key check above
            raise SceneError(section, str(exc)) from None
    return Scene(**parts)


def scene_to_dict(scene: Scene) -> dict[str, dict[str, Any]]:
    """Nested dict of a scene's values, ``None`` values omitted (TOML has no null)."""
    out: dict[str, dict[str, Any]] = {}
    for section in SECTIONS:
        part = getattr(scene, section)
        out[section] = {k: v for k, v in dataclasses.asdict(part).items() if v is not None}
    return out


def read_table(path: str | Path, key: str) -> dict:
    """The table in a TOML file (JSON with a ``.json`` suffix); unreadable or malformed files raise
    a one-line `SceneError` under ``key``."""
    import json

    path = Path(path)
    fmt = "JSON" if path.suffix == ".json" else "TOML"
    try:
        text = path.read_text()
    except OSError as exc:
        raise SceneError(key, f"cannot read {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise SceneError(key, f"{path} is not a text (UTF-8 {fmt}) file") from None
    try:
        return json.loads(text) if fmt == "JSON" else tomllib.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else "decode error"
        raise SceneError(key, f"{path} is not valid {fmt}: {first}") from None


SCENES_DIR = Path(__file__).resolve().parent / "scenes"


def shipped_scenes() -> dict[str, Path]:
    """The scenes that ship with rodstab, by name (the file stem): ``{"beck": Path(...), ...}``."""
    return {p.stem: p for p in sorted(SCENES_DIR.glob("*.toml"))}


def scene_summary(path: Path) -> str:
    """A scene file's description: its leading comment lines joined into one sentence block."""
    lines = []
    for line in Path(path).read_text().splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    return " ".join(lines)


def resolve_scene(name_or_path: str | Path, key: str = "scene") -> Path:
    """The file of a scene given as a path or as the name of a shipped scene.

    A path that exists wins over a shipped name, so a local ``beck.toml`` is read in place of
    the shipped one.  Neither raises a one-line `SceneError` that lists the shipped names.
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    shipped = shipped_scenes()
    name = path.stem if path.suffix == ".toml" and path.parent == Path(".") else str(name_or_path)
    if name in shipped:
        return shipped[name]
    raise SceneError(key, f"no scene file {str(name_or_path)!r} and no shipped scene of that name; "
                          f"shipped: {', '.join(shipped)} (`rodstab scenes` describes them)")


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene: a TOML file (keys of ``docs/scene_format.md``) or the name of a
    shipped scene (`shipped_scenes`)."""
    return scene_from_dict(read_table(resolve_scene(path), "scene"))


def require_determinate(scene: Scene, consequence: str) -> None:
    """Refuse a straight rod held at both ends at full length: inextensible, its axial force is
    indeterminate there (any uniform tension is an equilibrium).  ``consequence`` says what
    that leaves undefined for the caller."""
    held = "free" not in (scene.ends.left, scene.ends.right)
    if held and scene.prestress.end_to_end >= 1.0:
        raise SceneError("prestress.end_to_end",
                         "= 1 with both ends held: the axial force of the straight inextensible "
                         "rod is indeterminate (any uniform tension is an equilibrium)"
                         f"{consequence}; use end_to_end < 1 (pre-buckled) or free one end")


def require_untwisted(scene: Scene, what: str) -> None:
    """Refuse ``prestress.twist``: the twisted rod's rest state is not the planar one every
    solver starts from, and no solver computes it yet."""
    if scene.prestress.twist != 0.0:
        raise SceneError("prestress.twist", f"= {scene.prestress.twist:g}: {what} does not "
                                            "support a twisted rod yet")


def with_numerics(scene: Scene, **overrides: Any) -> Scene:
    """A copy of ``scene`` whose numerics take the given non-None overrides (CLI options)."""
    given = {k: v for k, v in overrides.items() if v is not None}
    return replace(scene, numerics=replace(scene.numerics, **given)) if given else scene
