"""rodstab: nonlinear dynamics and stability of slender elastic rods under follower forces.

Layers (each imports only from its own and lower ones; ``tests/test_layers.py`` enforces it)::

    model         errors, files, drag, galpha, model, scene, reference
    solvers       sim, stability
    analysis      analysis, motion, accuracy, onset, orbit, calibration
    plots         plots (the only importer of matplotlib; draws result objects)
    applications  sweep, studies
    command line  cli

Front door: `load_scene` / `scene_from_dict` build a validated `Scene`; `simulate` integrates it
in time; `static_state` gives its planar rest state.
"""
import os as _os
import sys as _sys

# rodstab's linear algebra is many small dense and banded solves, which multi-threaded BLAS makes
# several times slower (Beck's P_cr: 1.5 s with OpenBLAS threads, 0.19 s without, on 2 cores).
# One thread unless the user chose otherwise; this only takes effect before numpy is loaded.
if "numpy" not in _sys.modules:
    _os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .errors import ConvergenceError, RodstabError, SceneError  # noqa: E402
from .scene import Scene, load_scene, scene_from_dict  # noqa: E402
from .sim import RecordSpec, StaticState, Trajectory, simulate, static_state  # noqa: E402

__version__ = "0.1.0"

__all__ = ["ConvergenceError", "RodstabError", "SceneError", "Scene", "load_scene",
           "scene_from_dict", "RecordSpec", "StaticState", "Trajectory", "simulate",
           "static_state", "__version__"]
