"""Command line of the periodic-orbit package: ``rodstab orbit``, ``orbits`` and ``window``."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..errors import SceneError
from ..scene import load_scene, with_numerics


def _progress(args):
    if args.json or not sys.stderr.isatty():
        return None
    return lambda line: print(line, file=sys.stderr, flush=True)


def cmd_orbit(args) -> dict:
    from ..orbit.cycle import periodic_orbit
    if args.spatial:
        return _spatial_orbit(args)
    _require_spatial_for_settle_from(args)
    scene = with_numerics(load_scene(args.scene), nodes=args.nodes, dt=args.dt, rtol=args.rtol,
                          t_end=args.t_end)
    orbit = periodic_orbit(scene, check=not args.no_check, progress=_progress(args))
    result = orbit.to_dict()
    if args.out:
        from ..plots.orbit import plot_orbit
        result["outputs"] = _orbit_files(args, orbit, "orbit", plot_orbit,
                                         states=np.asarray(orbit.fine.path))
    return result


def _spatial_orbit(args) -> dict:
    """``orbit --spatial``: the cycle of the full 3D rod (`rodstab.orbit.spatial`)."""
    from ..orbit.spatial import spatial_orbit
    scene = with_numerics(load_scene(args.scene), rtol=args.rtol, t_end=args.t_end)
    options = _spatial_options(args, scene)
    orbit = spatial_orbit(scene, check=not args.no_check, progress=_progress(args), **options)
    result = orbit.to_dict()
    if args.out:
        from ..plots.orbit import plot_spatial_orbit
        result["outputs"] = _orbit_files(args, orbit, "spatial_orbit", plot_spatial_orbit,
                                         azimuth=orbit.fine.azimuth(), drift=orbit.drift)
    return result


def _orbit_files(args, orbit, suffix: str, plot, **arrays) -> list[str]:
    """The orbit's NPZ (shapes over the period, multipliers and their families, ``arrays``)
    and its figure in ``args.out``."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = Path(args.scene).stem
    fine = orbit.fine
    npz = out / f"{name}_{suffix}.npz"
    np.savez_compressed(npz, shapes=fine.shapes, t=np.linspace(0, orbit.period, fine.steps + 1),
                        multipliers=np.array([v for v, _ in orbit.multipliers]),
                        families=np.array([f for _, f in orbit.multipliers]), **arrays)
    return [str(npz), str(plot(orbit, out / f"{name}_{suffix}.png", title=name))]


def cmd_orbits(args) -> dict:
    from ..orbit.continuation import continue_cycle
    if args.spatial:
        return _spatial_orbits(args)
    _require_spatial_for_settle_from(args)
    scene = with_numerics(load_scene(args.scene), nodes=args.nodes, dt=args.dt, t_end=args.t_end)
    param = _param(args, scene)
    branch = continue_cycle(scene, param, args.to, first_step=args.step,
                            max_points=args.max_points or 40, check=not args.no_check,
                            progress=_progress(args))
    result = branch.to_dict()
    if args.out:
        from ..plots.orbit import plot_branch
        result["outputs"] = _branch_files(
            args, "orbits", branch.table(),
            lambda png, title: plot_branch(branch, png, title=title,
                                           rest_critical=_rest_critical(scene, param)))
    return result


def _branch_files(args, suffix: str, table: tuple, draw) -> list[str]:
    """A branch's CSV (``table``: columns and rows) and its figure (``draw(path, title)``) in
    ``args.out``, named after the scene."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = Path(args.scene).stem
    cols, rows = table
    csv = out / f"{name}_{suffix}.csv"
    np.savetxt(csv, np.array(rows, dtype=float), delimiter=",", header=",".join(cols),
               comments="")
    return [str(csv), str(draw(out / f"{name}_{suffix}.png", name))]


def _spatial_orbits(args) -> dict:
    """``orbits --spatial``: the non-planar cycle the scene's 3D run settles on, followed in its
    period towards the load ``--to`` (`rodstab.orbit.spatial_continuation`)."""
    from ..orbit.spatial import spatial_orbit
    from ..orbit.spatial_continuation import continue_spatial_cycle
    scene = with_numerics(load_scene(args.scene), t_end=args.t_end)
    param = _param(args, scene)
    options = _spatial_options(args, scene)
    progress = _progress(args)
    orbit = spatial_orbit(scene, check=False, progress=progress, **options)
    result = continue_spatial_cycle(scene, orbit.fine, param, args.to, first_step=args.step,
                                    max_points=args.max_points or 60, check=not args.no_check,
                                    progress=progress)
    out = result.to_dict()
    out["runtime_s"] += orbit.runtime_s
    if args.out:
        from ..plots.orbit import plot_spatial_continuation
        out["outputs"] = _branch_files(
            args, "spatial_orbits", result.table(),
            lambda png, title: plot_spatial_continuation(result, png, title=title))
    return out


def _spatial_options(args, scene) -> dict:
    """`spatial_orbit`'s numerics from the command line, and the load its settling run starts
    at (``--settle-from``, in the load ``--param`` or the scene's own)."""
    options = {k: v for k, v in (("nodes", args.nodes), ("dt", args.dt)) if v is not None}
    if args.settle_from is not None:
        options["settle_from"] = {f"loads.{_param(args, scene)}": args.settle_from}
    return options


def _require_spatial_for_settle_from(args) -> None:
    if args.settle_from is not None:
        raise SceneError("--settle-from", "applies only with --spatial (the planar cycle "
                         "starts from the scene's rest state)")


def _param(args, scene) -> str:
    from ..orbit.spatial import scene_load_param
    return getattr(args, "param", None) or scene_load_param(scene)


def cmd_window(args) -> dict:
    from ..orbit.window import window_end
    scene = load_scene(args.scene)
    param = _param(args, scene)
    w = window_end(scene, param, nodes=args.nodes, dt=args.dt, stage=args.stage,
                   stage_time=args.stage_time, check=not args.no_check,
                   run_checks=not args.no_runs, max_points=args.max_points,
                   progress=_progress(args))
    result = w.to_dict()
    if not args.json:      # the text report: the branch and the sweep in one line each
        pts = w.branch.points
        result["branch"] = (f"{len(pts)} cycles from {pts[0].value:.6g} to "
                            f"{pts[-1].value:.6g}, stopped at: {w.branch.stopped}")
        result["sweep"] = " ".join(f"{s.value:.4g}" + ("" if s.moving else " (rest)")
                                   for s in w.sweep)
    if args.out:
        from ..plots.orbit import plot_window_end
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        name = Path(args.scene).stem
        cols, rows = w.branch.table()
        csv = out / f"{name}_window_branch.csv"
        np.savetxt(csv, rows, delimiter=",", header=",".join(cols), comments="")
        png = plot_window_end(w, out / f"{name}_window.png", title=name)
        result["outputs"] = [str(csv), str(png)]
    return result


def cmd_connection(args) -> dict:
    """``connection``: the connection from the planar rest state to a turned copy of it
    (`rodstab.orbit.heteroclinic`), refined until it converges unless ``--no-check``."""
    from ..orbit.heteroclinic import connection_ladder, locate_connection, motion_from_rest
    scene = load_scene(args.scene)
    param = _param(args, scene)
    lo, hi = args.between
    options = {k: v for k, v in (("nodes", args.nodes), ("dt", args.dt)) if v is not None}
    progress = _progress(args)
    if args.no_check:
        found = locate_connection(scene, param, (lo, hi), progress=progress, **options)
        result, fine = found.to_dict(), found
    else:
        if args.rtol is not None:
            options["rtol"] = args.rtol
        ladder = connection_ladder(scene, param, (lo, hi), progress=progress, **options)
        result, fine = ladder.to_dict(), ladder.fine
        result["load"] = fine.load
    if args.out:
        from ..plots.orbit import plot_connection
        table = (["load", "splitting", "turn", "distance", "time"],
                 [[e.load, e.value, e.turn, e.distance, e.time] for e in fine.evaluations])
        step = 1e-3 * abs(fine.load)
        motions = {v: motion_from_rest(scene.with_values(**{f"loads.{param}": v}), fine.nodes,
                                       fine.dt)
                   for v in (fine.load - step, fine.load, fine.load + step)}
        result["outputs"] = _branch_files(
            args, "connection", table,
            lambda png, title: plot_connection(fine, motions, png, title=title))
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
    p.add_argument("--spatial", action="store_true",
                   help="the cycle of the full 3D rod, in or out of its plane (a swing about "
                        "the chord, or a cycle that comes back turned): both ends on the chord, "
                        "an isotropic section; 32 nodes and dt 0.01 s unless given, refined "
                        "until the frequency meets rtol")
    _settle_from_option(p)
    p.add_argument("--out", help="folder for NPZ and PNG outputs")
    p.set_defaults(func=cmd_orbit)

    p = common(subparsers.add_parser(
        "orbits", help="continue the beating cycle in a load, with its stability and "
                       "bifurcations (folds, period doubling, torus, out-of-plane)"))
    p.add_argument("--param", choices=["follower_density", "tip_follower"])
    p.add_argument("--to", type=float, required=True, help="continue until the load passes this")
    p.add_argument("--step", type=float, help="first load step (default 2 %% of the range)")
    p.add_argument("--max-points", type=int, dest="max_points",
                   help="cycles on the branch (default 40; with --spatial 60)")
    p.add_argument("--no-check", action="store_true", dest="no_check",
                   help="skip locating each bifurcation again on the coarser discretisation")
    p.add_argument("--nodes", type=int)
    p.add_argument("--dt", type=float)
    p.add_argument("--t-end", type=float, dest="t_end", help="length of the settling run (s)")
    p.add_argument("--spatial", action="store_true",
                   help="the non-planar cycle of the full 3D rod (as orbit --spatial), followed "
                        "in its period with the load solved for, through folds in the load, "
                        "until the load passes --to or turns back past the start, the period "
                        "changes fourfold or --max-points; 32 nodes and dt 0.01 s unless given")
    _settle_from_option(p)
    p.add_argument("--out", help="folder for the CSV and the branch diagram")
    p.set_defaults(func=cmd_orbits)

    _register_connection(subparsers, common)

    p = common(subparsers.add_parser(
        "window", help="lower the load from a beating state and locate where the beating "
                       "branch ends: the fold of cycles at the end of the bistable window"))
    p.add_argument("--param", choices=["follower_density", "tip_follower"])
    p.add_argument("--nodes", type=int, help="default: the scene's, else 64")
    p.add_argument("--dt", type=float, help="default: the scene's, else 0.01 s")
    p.add_argument("--stage", type=float, default=0.05,
                   help="each sweep stage lowers the load by this fraction of the scene's")
    p.add_argument("--stage-time", type=float, default=20.0, dest="stage_time",
                   help="seconds per sweep stage")
    p.add_argument("--max-points", type=int, default=30, dest="max_points")
    p.add_argument("--no-check", action="store_true", dest="no_check",
                   help="skip locating the fold again at 3/4 of the nodes and 4/3 of the step")
    p.add_argument("--no-runs", action="store_true", dest="no_runs",
                   help="skip the time runs either side of the fold")
    p.add_argument("--out", help="folder for the branch CSV and the figure")
    p.set_defaults(func=cmd_window)


def _register_connection(subparsers, common) -> None:
    p = common(subparsers.add_parser(
        "connection", help="the load at which the motion from the planar rest state lands on "
                           "a copy of it turned about the chord (where a branch of swings "
                           "ends), refined in nodes and steps until it converges"))
    p.add_argument("--between", type=float, nargs=2, required=True, metavar=("LO", "HI"),
                   help="loads where the motion turns on past the copy at one and back at "
                        "the other")
    p.add_argument("--param", choices=["follower_density", "tip_follower"])
    p.add_argument("--nodes", type=int, help="first level of the ladder (default 24)")
    p.add_argument("--dt", type=float, help="its time step (default 0.01 s)")
    p.add_argument("--rtol", type=float, help="relative tolerance of the load (default 1e-4)")
    p.add_argument("--no-check", action="store_true", dest="no_check",
                   help="the connection at the first level alone, no estimate")
    p.add_argument("--out", help="folder for the CSV of the splittings and the figure")
    p.set_defaults(func=cmd_connection)


def _settle_from_option(p) -> None:
    p.add_argument("--settle-from", type=float, dest="settle_from", metavar="LOAD",
                   help="with --spatial: settle first at this value of the load (--param, or "
                        "the scene's), then at the scene's, to reach the cycle that lives on "
                        "that side where two coexist")
