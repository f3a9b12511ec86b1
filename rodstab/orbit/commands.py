"""Command line of the periodic-orbit package: ``rodstab orbit SCENE``."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..scene import load_scene, with_numerics


def _progress(args):
    if args.json or not sys.stderr.isatty():
        return None
    return lambda line: print(line, file=sys.stderr, flush=True)


def cmd_orbit(args) -> dict:
    from .cycle import periodic_orbit
    scene = with_numerics(load_scene(args.scene), nodes=args.nodes, dt=args.dt, rtol=args.rtol,
                          t_end=args.t_end)
    orbit = periodic_orbit(scene, check=not args.no_check, progress=_progress(args))
    result = orbit.to_json()
    if args.out:
        from ..plots.orbit import plot_orbit
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        name = Path(args.scene).stem
        fine = orbit.fine
        mults = np.array([v for v, _ in orbit.multipliers])
        np.savez_compressed(out / f"{name}_orbit.npz", shapes=fine.shapes,
                            states=np.asarray(fine.path), t=np.linspace(0, orbit.period,
                                                                        fine.steps + 1),
                            multipliers=mults,
                            families=np.array([f for _, f in orbit.multipliers]))
        png = plot_orbit(orbit, out / f"{name}_orbit.png", title=name)
        result["outputs"] = [str(out / f"{name}_orbit.npz"), str(png)]
    return result


def register(subparsers, common) -> None:
    p = common(subparsers.add_parser(
        "orbit", help="the beating cycle as a periodic orbit: period, amplitude, multipliers"))
    p.add_argument("--nodes", type=int)
    p.add_argument("--dt", type=float, help="time step (the period is split into round(T/dt) "
                                            "equal steps)")
    p.add_argument("--t-end", type=float, dest="t_end", help="length of the settling run (s)")
    p.add_argument("--rtol", type=float, help="relative tolerance of the frequency (default 1e-2)")
    p.add_argument("--no-check", action="store_true", dest="no_check",
                   help="skip the coarser orbit of the error estimate")
    p.add_argument("--out", help="folder for NPZ and PNG outputs")
    p.set_defaults(func=cmd_orbit)
