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
    from ..orbit.cycle import periodic_orbit
    scene = with_numerics(load_scene(args.scene), nodes=args.nodes, dt=args.dt, rtol=args.rtol,
                          t_end=args.t_end)
    orbit = periodic_orbit(scene, check=not args.no_check, progress=_progress(args))
    result = orbit.to_dict()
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


def cmd_orbits(args) -> dict:
    from ..orbit.continuation import continue_cycle
    scene = with_numerics(load_scene(args.scene), nodes=args.nodes, dt=args.dt, t_end=args.t_end)
    param = args.param or ("tip_follower" if scene.loads.tip_follower and
                           not scene.loads.follower_density else "follower_density")
    branch = continue_cycle(scene, param, args.to, first_step=args.step,
                            max_points=args.max_points, check=not args.no_check,
                            progress=_progress(args))
    result = branch.to_dict()
    if args.out:
        from ..plots.orbit import plot_branch
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        name = Path(args.scene).stem
        cols, rows = branch.table()
        csv = out / f"{name}_orbits.csv"
        np.savetxt(csv, rows, delimiter=",", header=",".join(cols), comments="")
        png = plot_branch(branch, out / f"{name}_orbits.png", title=name,
                          rest_critical=_rest_critical(scene, param))
        result["outputs"] = [str(csv), str(png)]
    return result


def _rest_critical(scene, param):
    """The rest state's first loss of stability in the parameter (for the branch diagram), or
    None when the spectral search finds none."""
    from ..errors import RodstabError
    from ..stability import critical_load
    try:
        return critical_load(scene, param)
    except RodstabError:
        return None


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

    p = common(subparsers.add_parser(
        "orbits", help="continue the beating cycle in a load, with its stability and "
                       "bifurcations (folds, period doubling, torus, out-of-plane)"))
    p.add_argument("--param", choices=["follower_density", "tip_follower"])
    p.add_argument("--to", type=float, required=True, help="continue until the load passes this")
    p.add_argument("--step", type=float, help="first load step (default 2 %% of the range)")
    p.add_argument("--max-points", type=int, default=40, dest="max_points")
    p.add_argument("--no-check", action="store_true", dest="no_check",
                   help="skip locating each bifurcation again on the coarser discretisation")
    p.add_argument("--nodes", type=int)
    p.add_argument("--dt", type=float)
    p.add_argument("--t-end", type=float, dest="t_end", help="length of the settling run (s)")
    p.add_argument("--out", help="folder for the CSV and the branch diagram")
    p.set_defaults(func=cmd_orbits)
