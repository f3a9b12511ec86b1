"""Definitions every solver shares: the end conditions, the loads a scene can carry and the
scene's time scale.

This is the model layer (with `rodstab.scene` and `rodstab.drag`): the simulator, the statics,
the spectral modules, the onset search and the periodic orbits take an end's conditions, a
load's units and scale, and a scene's natural time from here.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .drag import drag_prefactors
from .errors import SceneError


@dataclass(frozen=True)
class EndCondition:
    """What an end of the rod holds, as every solver reads it.

    Attributes
    ----------
    kind : str
        Its value of ``ends.left`` / ``ends.right``.
    held : bool
        Its position is held (a support), so the end-to-end approach applies to it.
    in_plane, out_of_plane : str
        The kind whose conditions it imposes on motion in the plane of the rod (the planar
        statics, the planar simulator, the in-plane spectrum) and out of it (the out-of-plane
        spectrum): ``clamped`` (position and turn held), ``pinned`` (position held, moment
        free) or ``free`` (force and moment given).
    fixed : tuple of int
        The simulator's nodal components y = [v, w, f, k] (body frame) fixed at the end.
    orientation : str
        What a held end's frame keeps in the simulator's geometric closure: ``all`` (a clamp),
        ``axis`` (the body axis a2 stays on e2: a revolute joint) or ``none``.
    meaning : str
    """

    kind: str
    held: bool
    in_plane: str
    out_of_plane: str
    fixed: tuple
    orientation: str
    meaning: str

    # The solvers ask an end these questions instead of comparing its name, so that a new kind
    # registered below is handled everywhere its answers fit.
    @property
    def free(self) -> bool:
        """Nothing holds it: force and moment given (where a tip follower load can act)."""
        return not self.held

    @property
    def clamps(self) -> bool:
        """Its position and its whole frame are held."""
        return self.held and self.orientation == "all"

    @property
    def pins(self) -> bool:
        """Its position is held and it turns freely about every axis (a ball joint)."""
        return self.held and self.orientation == "none"

    @property
    def in_plane_end(self) -> EndCondition:
        """The condition it imposes on motion in the plane of the rod."""
        return ENDS[self.in_plane]

    @property
    def out_of_plane_end(self) -> EndCondition:
        """The condition it imposes on motion out of the plane of the rod."""
        return ENDS[self.out_of_plane]


ENDS: dict[str, EndCondition] = {
    "clamped": EndCondition("clamped", True, "clamped", "clamped", (0, 1, 2, 3, 4, 5), "all",
                            "position and orientation held"),
    "pinned": EndCondition("pinned", True, "pinned", "pinned", (0, 1, 2, 9, 10, 11), "none",
                           "ball joint: position held, no moment about any axis"),
    # a revolute joint about e2, the normal to the plane of the (buckled) rod: moment-free about
    # the hinge axis, so pinned in the plane; its turn out of the plane and about the chord held,
    # so clamped for out-of-plane motion (w1 = w3 = 0 keeps a2 on the hinge axis)
    "hinged": EndCondition("hinged", True, "pinned", "clamped", (0, 1, 2, 3, 5, 10), "axis",
                           "revolute joint: position held, turns only about the normal e2 to "
                           "the plane of the rod"),
    "free": EndCondition("free", False, "free", "free", (6, 7, 8, 9, 10, 11), "none",
                         "free end: force (a tip follower load) and moment given"),
}


def end(kind: str, key: str = "ends") -> EndCondition:
    """The registered end condition ``kind``; a `SceneError` naming the allowed ones otherwise."""
    try:
        return ENDS[kind]
    except KeyError:
        raise SceneError(key, f"must be one of {' | '.join(ENDS)}, got {kind!r}") from None


def ends_of(scene) -> tuple[EndCondition, EndCondition]:
    """(left, right) end conditions of a scene."""
    return end(scene.ends.left, "ends.left"), end(scene.ends.right, "ends.right")


def in_plane_ends(scene) -> tuple[EndCondition, EndCondition]:
    """(left, right) end conditions as motion in the plane of the rod sees them."""
    return tuple(e.in_plane_end for e in ends_of(scene))


def out_of_plane_ends(scene) -> tuple[EndCondition, EndCondition]:
    """(left, right) end conditions as motion out of the plane of the rod sees them."""
    return tuple(e.out_of_plane_end for e in ends_of(scene))


def clamp_frame(turns: float) -> np.ndarray:
    """The right clamp's frame (columns the directors) for ``prestress.twist`` = ``turns``: the
    left clamp's, the identity, turned about the chord e3 by that many turns (right-handed about
    e3, the direction from the left end to the right)."""
    angle = 2.0 * np.pi * turns
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Load:
    """A follower load a scene can carry.

    Attributes
    ----------
    key : str
        Its key in ``[loads]``.
    units : str
    exponent : int
        One dimensionless unit of the load is EI / L^exponent.
    distributed : bool
        It acts along the whole rod (a force per length), else at the free right end.
    meaning : str
    """

    key: str
    units: str
    exponent: int
    distributed: bool
    meaning: str


LOADS: dict[str, Load] = {
    "follower_density": Load("follower_density", "N/m", 3, True,
                             "compressive tangential force per unit length"),
    "tip_follower": Load("tip_follower", "N", 2, False,
                         "compressive tangential force at a free end"),
}

#: units of each load, by key
UNITS = {key: load.units for key, load in LOADS.items()}


def load(key: str) -> Load:
    """The registered load ``key``; a `SceneError` naming the allowed ones otherwise."""
    try:
        return LOADS[key]
    except KeyError:
        raise SceneError("param", f"must be one of {' | '.join(LOADS)}, got {key!r}") from None


def load_scale(scene, key: str) -> float:
    """EI / L^k: the dimensional value of one dimensionless unit of the load ``key``."""
    return scene.rod.EI2 / scene.rod.length ** load(key).exponent


def time_scale(scene) -> float:
    """The scene's natural time (s).

    With inertia, sqrt(m L^4 / EI); overdamped, the relaxation time of bending against drag:
    zeta_n L^4 / EI for Stokes drag (zeta_n = rho_f d Cn / 2), and, for Morrison drag
    c_n |v| v, the time sqrt(c_n L^5 / EI) at which that drag balances bending at speed L / T.
    1 s when the scene has neither (it cannot move).
    """
    rod = scene.rod
    L, EI = rod.length, rod.EI2
    if rod.mass_per_length > 0:
        return float(np.sqrt(rod.mass_per_length * L ** 4 / EI))
    cn = drag_prefactors(scene.drag, rod.diameter)[0]
    if cn <= 0 or scene.drag.law == "none":
        return 1.0
    if scene.drag.law == "morrison":
        return float(np.sqrt(cn * L ** 5 / EI))
    return float(cn * L ** 4 / EI)
