"""``rodstab sweep SPEC [--scheduler ADDRESS] [--workers N] [--out DIR] [--store DIR] [--json]``.

Outputs under ``--out`` (default ``<spec name>_sweep`` in the current folder): the store
(``store/``, unless ``--store`` puts it elsewhere, e.g. one store shared by several sweeps), the
summary table ``<name>.csv``, every point's result ``<name>.json`` and the plot ``<name>.png``.
Progress of the whole sweep goes to stderr.  Exit status 0 when every point has a result (a
solver failure at a point is a result: its row says when and why); 3 when some point raised.
"""
from __future__ import annotations

import json
from pathlib import Path

from ..errors import RodstabError


def cmd_sweep(args) -> dict:
    from ..sweep.run import run_sweep, write_table
    from ..sweep.spec import load_spec
    spec = load_spec(args.spec)
    out = Path(args.out) if args.out else Path(f"{spec.name}_sweep")
    store = Path(args.store) if args.store else out / "store"
    if args.workers is not None and args.workers < 1:
        raise RodstabError(f"--workers must be >= 1, got {args.workers}")
    res = run_sweep(spec, store, workers=args.workers, scheduler=args.scheduler,
                    progress=not args.quiet)
    csv_path = write_table(res, out / f"{spec.name}.csv")
    json_path = out / f"{spec.name}.json"
    json_path.write_text(json.dumps(
        {"summary": res.to_dict(),
         "points": [{"index": p.index, "values": p.values, "status": p.status, "key": p.key,
                     "source": p.source, "result": p.result} for p in res.points]},
        indent=1, allow_nan=False))
    outputs = [str(csv_path), str(json_path)]
    try:
        from ..plots.sweep import plot_sweep
        outputs.append(str(plot_sweep(res, out / f"{spec.name}.png")))
    except ValueError as exc:  # e.g. nothing numeric to plot; the table is still written
        outputs.append(f"no plot: {exc}")
    d = res.to_dict()
    d["outputs"] = outputs
    if res.errors:
        first = next(p for p in res.points if p.status == "error")
        raise RodstabError(f"{res.errors} of {len(res.points)} points raised (first: point "
                           f"{first.index}: {first.result.get('error')}); the others are in "
                           f"{csv_path}")
    return d


def register(subparsers, common) -> None:
    """Add ``rodstab sweep`` (its positional argument is the sweep spec, not a scene)."""
    sp = subparsers.add_parser("sweep", help="a grid or list of scenes, in parallel, with a "
                                             "resumable result store")
    sp.add_argument("spec", help="sweep spec (TOML or .json): base scene, axes, quantity")
    sp.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    sp.add_argument("--scheduler", help="Dask scheduler address (tcp://host:8786); default: "
                                        "local worker processes")
    sp.add_argument("--workers", type=int, help="local worker processes (default: the cores; "
                                                "1 runs in this process)")
    sp.add_argument("--out", help="output folder (default: <spec name>_sweep)")
    sp.add_argument("--store", help="result store folder (default: OUT/store)")
    sp.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    sp.set_defaults(func=cmd_sweep)
