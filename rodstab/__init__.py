"""rodstab: nonlinear dynamics and stability of slender elastic rods under follower forces.

Layers (each imports only from lower ones)::

    model (scene, drag, galpha, errors)  <-  sim, stability  <-  analysis  <-  cli, plots, studies

Front door: `load_scene` / `scene_from_dict` build a validated `Scene`; `simulate` integrates it
in time; `static_state` gives its planar rest state.
"""
from .errors import ConvergenceError, RodstabError, SceneError
from .scene import Scene, load_scene, scene_from_dict
from .sim import RecordSpec, StaticState, Trajectory, simulate, static_state

__version__ = "0.1.0"

__all__ = ["ConvergenceError", "RodstabError", "SceneError", "Scene", "load_scene",
           "scene_from_dict", "RecordSpec", "StaticState", "Trajectory", "simulate",
           "static_state", "__version__"]
