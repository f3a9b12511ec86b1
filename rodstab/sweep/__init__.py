"""Parameter sweeps: a grid or list of scenes, one quantity per point, a content-keyed store.

Layers, lowest first: `spec` (the sweep file) and `store` (finished points by content key)
<- `quantities` (what is computed: a registry) <- `executors` (serial, local processes, Dask)
<- `run` (`run_sweep`, the summary table) <- `commands` (``rodstab sweep``).

    >>> from rodstab.sweep import run_sweep                                 # doctest: +SKIP
    >>> res = run_sweep("slack_load.toml", store="out/store", workers=2)    # doctest: +SKIP
    >>> res.column("frequency_hz")                                          # doctest: +SKIP
"""
from .executors import DaskExecutor, LocalExecutor, SerialExecutor, make_executor
from .quantities import QUANTITIES, Quantity, available_quantities, get_quantity, register_quantity
from .run import PointResult, SweepResult, Task, prepare, run_sweep, run_task, write_table
from .spec import Point, SweepSpec, load_spec, spec_from_dict
from .store import Store, point_key

__all__ = ["DaskExecutor", "LocalExecutor", "SerialExecutor", "make_executor", "QUANTITIES",
           "Quantity", "available_quantities", "get_quantity", "register_quantity",
           "PointResult", "SweepResult", "Task", "prepare", "run_sweep", "run_task",
           "write_table", "Point", "SweepSpec", "load_spec", "spec_from_dict", "Store",
           "point_key"]
