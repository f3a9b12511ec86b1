"""``rodstab onset SCENE [--param P] [--guess G] [--nodes N] [--dt DT] [--rho-inf R]
[--rel-tol TOL] [--hysteresis] [--json]``: the critical load from time runs alone."""
from __future__ import annotations

from ..scene import load_scene


def cmd_onset(args) -> dict:
    from ..accuracy import checked_onset
    scene = load_scene(args.scene)
    return checked_onset(scene, args.param, guess=args.guess, rel_tol=args.rel_tol,
                         nodes=args.nodes, dt=args.dt, rho_inf=args.rho_inf,
                         hysteresis=args.hysteresis, workers=args.workers)


def register(subparsers, common) -> None:
    p = common(subparsers.add_parser("onset", help="critical load from time-domain runs"))
    p.add_argument("--param", choices=["follower_density", "tip_follower"])
    p.add_argument("--guess", type=float, help="where to look first (only changes the cost)")
    p.add_argument("--nodes", type=int)
    p.add_argument("--dt", type=float)
    p.add_argument("--rho-inf", type=float, dest="rho_inf")
    p.add_argument("--rel-tol", type=float, default=1e-3, dest="rel_tol")
    p.add_argument("--hysteresis", action="store_true", help="also sweep the load down")
    p.add_argument("--workers", type=int, default=1)
    p.set_defaults(func=cmd_onset)
