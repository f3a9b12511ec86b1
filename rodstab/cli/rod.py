"""The rod's own commands: ``simulate``, ``static``, ``critical`` and ``scenes``."""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np

from ..errors import ConvergenceError, RodstabError
from ..files import plain_json, write_json
from ..scene import Scene, load_scene, scene_summary, shipped_scenes, with_numerics


def _write_outputs(out: Path, name: str, traj, summary: dict, scene: Scene) -> list[str]:
    from .. import plots
    out.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out / f"{name}.npz", t=traj.t, s=traj.s, state=traj.state,
                        **{k: v for k, v in traj.records.items()})
    write_json(out / f"{name}.json", {"summary": summary, "scene": scene.to_dict()})
    png = plots.plot_trajectory(traj, out / f"{name}.png", title=name)
    return [str(out / f"{name}.npz"), str(out / f"{name}.json"), str(png)]


def cmd_simulate(args) -> dict:
    from ..accuracy import checked_simulate, default_dt
    from ..analysis import summary
    from ..sim import RecordSpec
    scene = with_numerics(load_scene(args.scene), t_end=args.t_end, dt=args.dt, nodes=args.nodes,
                          rtol=args.rtol)
    num = scene.numerics
    n_shapes = 10
    # ten shapes over the last ~second of the run (one beat at the paper's frequencies)
    span = min(num.t_end, 1.0)
    shapes = tuple(num.t_end - span + span * k / n_shapes for k in range(1, n_shapes + 1))
    # sample at 200 Hz or every step: the shear force carries harmonics far above the beat
    dt = num.dt or default_dt(scene)
    every = max(1, int(round(0.005 / dt)))
    # the mid-span first (the summary's amplitude); the quarter points let the motion
    # classifier tell a rigid whirl from a changing shape, and the twist at mid-span is kept
    # for the swirl reversals of a 3D run
    L = scene.rod.length
    spec = RecordSpec(every=every, positions_at=(0.5 * L, 0.25 * L, 0.75 * L), shapes_at=shapes,
                      state_at=() if scene.is_planar else (0.5 * L,))
    name = Path(args.scene).stem
    checkpoint = None
    if args.checkpoint_every is not None:
        checkpoint = Path(args.out or ".") / f"{name}.checkpoint.npz"
    options = dict(progress=not args.json and sys.stderr.isatty(), contact=args.contact,
                   checkpoint_every=args.checkpoint_every, checkpoint_path=checkpoint,
                   resume_from=args.resume, time_rtol=args.time_rtol)
    try:
        # the coarse run of the error estimate on the second core, when there is one
        run = checked_simulate(scene, spec, until_steady=args.until_steady,
                               parallel=(os.cpu_count() or 1) > 1, **options)
    except ConvergenceError as exc:
        if args.out and exc.partial is not None:
            _write_outputs(Path(args.out), name + "_partial", exc.partial, summary(exc.partial), scene)
        raise
    result = run.summary
    if args.out:
        result["outputs"] = _write_outputs(Path(args.out), name, run.trajectory, result, scene)
    return result


def cmd_static(args) -> dict:
    from ..accuracy import rest_state
    scene = with_numerics(load_scene(args.scene), nodes=args.nodes, rtol=args.rtol)
    st = rest_state(scene)
    result = st.to_dict()
    if args.out:
        from .. import plots
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(out / "static.npz", s=st.s, x=st.x, z=st.z, theta=st.theta, f3=st.f3)
        result["outputs"] = [str(out / "static.npz"),
                             str(plots.plot_static(st, out / "static.png", Path(args.scene).stem))]
    return result


def cmd_critical(args) -> dict:
    try:
        from ..stability import critical_load
    except ImportError as exc:  # pragma: no cover - depends on the installed modules
        raise RodstabError(f"critical: the spectral module is not available ({exc})") from None
    scene = with_numerics(load_scene(args.scene), chebyshev_points=args.chebyshev_points,
                          rtol=args.rtol)
    from ..stability.outofplane import critical_load_3d, critical_load_out_of_plane
    if scene.prestress.twist != 0.0:
        d = _twisted_critical(scene, args.param, args.family)
    elif args.family == "in-plane":
        d = {**critical_load(scene, args.param).to_dict(), "family": "in-plane",
             "state": "planar"}
    elif args.family == "out-of-plane":
        d = critical_load_out_of_plane(scene, args.param).to_dict()
    else:
        d = critical_load_3d(scene, args.param).to_dict()
        if d.get("stable_at_zero") is False and d.get("family") == "out-of-plane":
            d = _non_planar_critical(scene, args.param, d)
    return json.loads(json.dumps(d, default=plain_json))


def _non_planar_critical(scene, param, planar: dict) -> dict:
    """Where the planar state is unstable out of its plane without load, the rod rests in 3D:
    the loss of stability of that state (`rodstab.sim.critical3d`), the planar analysis kept
    under ``planar_state``; the planar result alone where that is not computed."""
    from ..errors import SceneError
    from ..model import end
    from ..sim.critical3d import spatial_critical_load
    if not end(scene.ends.left).clamps or not end(scene.ends.right).held:
        return planar
    try:
        spatial = spatial_critical_load(scene, param or "follower_density").to_dict()
    except SceneError as exc:
        return {**planar, "note": f"the rod rests out of its plane; {exc}"}
    return {**spatial, "planar_state": planar}


def _twisted_critical(scene, param, family: str) -> dict:
    """A twisted rod is never planar: the loss of stability of its 3D rest state
    (`rodstab.sim.critical3d`), for both families together only."""
    from ..errors import SceneError
    from ..sim.critical3d import spatial_critical_load
    if family != "both":
        raise SceneError("family", f"= {family!r}: a twisted rod (prestress.twist) has no "
                                   f"planar state to split into families; use both")
    return spatial_critical_load(scene, param or "follower_density").to_dict()


def cmd_scenes(args) -> dict:
    """``rodstab scenes``: the shipped scenes, by name, with their descriptions."""
    return {name: scene_summary(path) for name, path in shipped_scenes().items()}


def register(sub, common) -> None:
    s = common(sub.add_parser("simulate", help="integrate a scene in time"))
    s.add_argument("--t-end", type=float, dest="t_end")
    s.add_argument("--dt", type=float)
    s.add_argument("--nodes", type=int)
    s.add_argument("--rtol", type=float, help="relative tolerance of the summary numbers "
                                              "(default 1e-2)")
    s.add_argument("--time-rtol", type=float, dest="time_rtol",
                   help="control the local error of each time step to this relative tolerance; "
                        "dt is then the output step and the largest step (default: fixed steps)")
    s.add_argument("--until-steady", type=int, default=0, dest="until_steady", metavar="K",
                   help="while the motion is not steady, double the run's length, at most K "
                        "times (default 0)")
    s.add_argument("--out", help="folder for NPZ, JSON and PNG outputs")
    s.add_argument("--contact", choices=["stop", "ignore"], default="stop",
                   help="stop when the rod reaches itself (default), or let it pass through")
    s.add_argument("--checkpoint-every", type=float, dest="checkpoint_every",
                   help="write OUT/<scene>.checkpoint.npz every this many simulated seconds")
    s.add_argument("--resume", help="continue an interrupted run (same scene and options) "
                                    "from its checkpoint file")
    s.set_defaults(func=cmd_simulate)

    s = sub.add_parser("scenes", help="list the shipped scenes (usable by name on every command)")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.set_defaults(func=cmd_scenes)

    s = common(sub.add_parser("static", help="rest state of a scene (planar or 3D)"))
    s.add_argument("--nodes", type=int, help="the simulator's grid state at this many nodes "
                                             "(default: the Chebyshev equilibrium)")
    s.add_argument("--rtol", type=float, help="relative tolerance on the compression "
                                              "(default 1e-6)")
    s.add_argument("--out")
    s.set_defaults(func=cmd_static)

    s = common(sub.add_parser("critical", help="critical follower load from the spectrum"))
    s.add_argument("--param", choices=["follower_density", "tip_follower"])
    s.add_argument("--chebyshev-points", type=int, dest="chebyshev_points")
    s.add_argument("--rtol", type=float, help="relative tolerance on the critical load "
                                              "(default 1e-8)")
    s.add_argument("--family", choices=["both", "in-plane", "out-of-plane"], default="both",
                   help="perturbation family: the first loss over both (default), or one")
    s.set_defaults(func=cmd_critical)
