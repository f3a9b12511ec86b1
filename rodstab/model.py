"""Definitions every solver shares: the loads a scene can carry and the scene's time scale.

This is the model layer (with `rodstab.scene` and `rodstab.drag`): the simulator, the spectral
module, the onset search and the periodic orbits all take a load's units and scale, and a
scene's natural time, from here.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .drag import drag_prefactors
from .errors import SceneError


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
    meaning : str
    """

    key: str
    units: str
    exponent: int
    meaning: str


LOADS: dict[str, Load] = {
    "follower_density": Load("follower_density", "N/m", 3,
                             "compressive tangential force per unit length"),
    "tip_follower": Load("tip_follower", "N", 2, "compressive tangential force at a free end"),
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
