"""Command-line face of the spectral module: ``spectrum``, ``modes``, ``paths``, ``boundary``.

Each command returns one JSON-ready dict (with ``runtime_s`` and the ``outputs`` written under
``--out``); `rodstab.cli` prints it.  Numerics: ``--chebyshev-points`` fixes N, otherwise N is
chosen by `rodstab.stability.bifurcation.resolution` (the base state's Chebyshev tail).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..errors import ConvergenceError, SceneError, UnresolvedSpectrum
from ..files import write_csv, write_json
from ..scene import Scene, load_scene
from ..stability.base_state import equilibrium
from ..model import UNITS
from ..stability.bifurcation import (SECOND_KEYS, boundary, default_param, is_unstable,
                                     next_degree, resolution)
from ..stability.eigen import spectrum
from ..stability.paths import eigen_paths

LOADS = ("follower_density", "tip_follower")


def _pair(z: complex) -> list[float]:
    return [float(np.real(z)), float(np.imag(z))]


def _scene(args) -> Scene:
    scene = load_scene(args.scene)
    param = getattr(args, "param", None)
    value = getattr(args, "value", None)
    if value is not None:
        scene = scene.with_values(**{f"loads.{param or default_param(scene)}": float(value)})
    return scene


def _out(args) -> Path | None:
    if not getattr(args, "out", None):
        return None
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    return out


def _base(scene: Scene, N: int | None):
    try:
        return equilibrium(scene, N=resolution(scene) if N is None else N)
    except ConvergenceError as exc:
        param = default_param(scene)
        raise ConvergenceError(f"no planar static state of this scene at {param} = "
                               f"{getattr(scene.loads, param):g} {UNITS[param]} (past a fold? "
                               f"see `rodstab critical`): {str(exc).rsplit(' (', 1)[0]}", time=None,
                               iteration=exc.iteration, residual=exc.residual) from None


def _resolved_spectrum(scene: Scene, N: int | None):
    """(base state, Spectrum): at N if given, else from `resolution` up through `AUTO_N` until
    some eigenvalues are trusted (they agree between N and 1.5 N to the drift tolerance)."""
    if N is not None:
        base = _base(scene, N)
        return base, spectrum(scene, base)
    n = resolution(scene)
    while True:
        base = _base(scene, n)
        sp = spectrum(scene, base)
        finer = next_degree(n)
        if sp.trusted.any() or finer is None:
            return base, sp
        n = finer


def _errors(sp, which) -> list[float]:
    """Absolute error estimate (1/s) of the eigenvalues ``sp.eigenvalues[which]``: the distance
    of each to the nearest eigenvalue at the finer resolution N2."""
    lam = sp.eigenvalues[which]
    return [float(e) for e in sp.drift[which] * np.maximum(np.abs(lam), sp.rate)]


def cmd_spectrum(args) -> dict:
    t0 = time.perf_counter()
    scene = _scene(args)
    base, sp = _resolved_spectrum(scene, args.chebyshev_points)
    if not sp.trusted.any():
        raise UnresolvedSpectrum(f"no eigenvalue agrees between N = {sp.N} and {sp.N2}, the "
                                 f"finest resolutions tried", N=sp.N, partial=sp)
    lam = sp.trusted_eigenvalues
    least, _ = sp.least_stable()
    off, off_spectrum = _out_of_plane_family(scene, base, args.chebyshev_points)
    in_plane_stable = not is_unstable(least.real / sp.rate)
    unstable = [f for f, ok in (("in-plane", in_plane_stable),
                                ("out-of-plane", off.get("stable", True))) if not ok]
    # an unresolved out-of-plane family leaves the verdict open unless the in-plane one is
    # already unstable
    stable = False if unstable else (None if "failure" in off else True)
    outputs = []
    out = _out(args)
    if out is not None:
        from ..plots.stability import plot_spectrum
        data = {"N": sp.N, "N2": sp.N2, "drift_tol": sp.drift_tol, "trust": sp.trust.to_dict(),
                "rate": sp.rate,
                "trusted": [_pair(z) for z in lam],
                "drift": [float(d) for d in sp.drift[sp.trusted]], "out_of_plane": off}
        write_json(out / "spectrum.json", data, indent=1)
        outputs += [str(out / "spectrum.json"),
                    str(plot_spectrum(sp, out / "spectrum.png", title=Path(args.scene).stem,
                                      other=off_spectrum))]
    return {"family": "in-plane", "N": sp.N, "N2": sp.N2, "trust": sp.trust.to_dict(),
            "count": int(lam.size), "trusted": [_pair(z) for z in lam],
            "errors": _errors(sp, sp.trusted), "least_stable": _pair(least),
            "in_plane_stable": in_plane_stable, "out_of_plane": off,
            "stable": stable, "unstable_families": unstable,
            "runtime_s": time.perf_counter() - t0, "outputs": outputs}


def _out_of_plane_family(scene: Scene, base, N: int | None):
    """(JSON block, OutOfPlaneSpectrum or None) of the out-of-plane perturbations of the planar
    state: its trusted eigenvalues with their errors, the least stable one and whether it is
    stable (the neutral symmetry modes left out); N raised as for the in-plane family while
    nothing is trusted.  A failure is reported in the block, not raised."""
    from ..stability import outofplane
    try:
        trust = outofplane.tracker_trust()
        sp = outofplane.spectrum(scene, base, trust=trust)
        n = base.N
        while not sp.trusted.any() and N is None and next_degree(n) is not None:
            n = next_degree(n)
            sp = outofplane.spectrum(scene, _base(scene, n), trust=trust)
    except (ConvergenceError, SceneError) as exc:
        return {"family": "out-of-plane", "failure": str(exc)}, None
    if not sp.trusted.any():
        return {"family": "out-of-plane", "N": sp.N, "N2": sp.N2,
                "failure": f"no out-of-plane eigenvalue agrees between N = {sp.N} and "
                           f"{sp.N2}"}, sp
    lam = sp.trusted_eigenvalues
    # the searches' verdict: real parts below the rounding guard are no growth
    growth = sp.trust.growth(lam, lam, sp.rate)
    least = lam[int(np.argmax(growth))]
    return {"family": "out-of-plane", "N": sp.N, "N2": sp.N2, "trust": sp.trust.to_dict(),
            "count": int(lam.size), "trusted": [_pair(z) for z in lam],
            "errors": _errors(sp, sp.trusted), "least_stable": _pair(least),
            "neutral": int(sp.neutral_eigenvalues.size),
            "stable": not is_unstable(growth.max())}, sp


def cmd_modes(args) -> dict:
    t0 = time.perf_counter()
    scene = _scene(args)
    base, sp = _resolved_spectrum(scene, args.chebyshev_points)
    idx = _leading(sp, np.flatnonzero(sp.trusted), args.count)
    lam = sp.eigenvalues[idx]
    off, off_sp = _out_of_plane_family(scene, base, args.chebyshev_points)
    off_idx = np.zeros(0, int)
    if off_sp is not None and "failure" not in off:
        off_idx = _leading(off_sp, np.flatnonzero(off_sp.trusted), args.count)
        off = {"family": "out-of-plane", "N": off_sp.N,
               "eigenvalues": [_pair(z) for z in off_sp.eigenvalues[off_idx]],
               "errors": _errors(off_sp, off_idx)}
    outputs = []
    out = _out(args)
    if out is not None:
        from ..plots.stability import plot_modes, plot_out_of_plane_modes
        outputs.append(str(plot_modes(base, lam, sp.modes[:, idx], out / "modes.png",
                                      title=Path(args.scene).stem)))
        if off_idx.size:
            outputs.append(str(plot_out_of_plane_modes(
                off_sp.eigenvalues[off_idx], off_sp.modes[:, off_idx], base,
                out / "modes_out_of_plane.png", title=Path(args.scene).stem)))
    return {"family": "in-plane", "N": sp.N, "eigenvalues": [_pair(z) for z in lam],
            "errors": _errors(sp, idx), "out_of_plane": off,
            "runtime_s": time.perf_counter() - t0, "outputs": outputs}


def _leading(sp, idx: np.ndarray, count: int) -> np.ndarray:
    """The first ``count`` of the eigenvalues ``sp.eigenvalues[idx]``: one member of each
    conjugate pair (Im >= 0), least stable first, and among equally stable ones (an undamped
    spectrum is all neutral) the lowest frequency first."""
    lam_t = sp.eigenvalues[idx]
    idx = idx[lam_t.imag >= -1e-12 * np.abs(lam_t)]
    lam_t = sp.eigenvalues[idx]
    return idx[np.lexsort((np.abs(lam_t.imag), -np.round(lam_t.real / sp.rate, 6)))][:count]


def cmd_paths(args) -> dict:
    t0 = time.perf_counter()
    scene = load_scene(args.scene)
    ep = eigen_paths(scene, args.param, args.to, N=args.chebyshev_points, points=args.points,
                     count=args.count)
    outputs = []
    out = _out(args)
    if out is not None:
        from ..plots.stability import plot_paths
        path = out / "paths.csv"
        header = ([f"{ep.param}_{ep.units.replace('/', '_per_')}", "branch", "max_growth"]
                  + [f"{part}{j + 1}" for j in range(ep.eigenvalues.shape[1])
                     for part in ("re", "im")])
        write_csv(path, header, ([repr(float(L)), int(b), repr(float(g))]
                                 + [repr(float(x)) for z in lam for x in (z.real, z.imag)]
                                 for L, b, g, lam in zip(ep.load, ep.branch, ep.max_growth,
                                                         ep.eigenvalues)))
        outputs += [str(path), str(plot_paths(ep, out / "paths.png", title=Path(args.scene).stem))]
    lower = ep.branch == 0
    first, bracket = _first_unstable(ep)
    off = _out_of_plane_path(scene, ep)
    first_family = "in-plane" if first is not None else None
    if off["value"] is not None and (first is None or off["value"] < first):
        first_family = "out-of-plane"
    return {"family": "in-plane", "param": ep.param, "units": ep.units,
            "points": int(ep.load.size), "N": ep.N,
            "folds": [float(f) for f in ep.folds],
            "max_growth_before_first_fold": float(np.nanmax(ep.max_growth[lower])),
            "first_unstable_load": first, "first_unstable_bracket": bracket,
            # the path samples the load: a crossing or a fold is known to the sampling step
            # (`rodstab critical` locates it on its defining system)
            "errors": {"first_unstable_load": None if bracket is None
                       else float(bracket[1] - bracket[0]),
                       "folds": [float(w) for w in _fold_steps(ep)]},
            "out_of_plane": off, "first_unstable_family": first_family,
            "runtime_s": time.perf_counter() - t0, "outputs": outputs}


def _out_of_plane_path(scene: Scene, ep) -> dict:
    """The out-of-plane family along the same planar branch, up to the path's largest load (and
    below its first fold): its first loss of stability located on its defining system
    (`critical_load_out_of_plane`, with its error estimate), 0 where the planar state is
    unstable out of its plane without load, None with the reason where it stays stable."""
    from ..model import load_scale
    from ..stability.bifurcation import NoInstability, UnstableAtRest
    from ..stability.outofplane import critical_load_out_of_plane
    top = float(np.nanmax(ep.load))
    fold = float(ep.folds[0]) if len(ep.folds) else None
    try:
        cp = critical_load_out_of_plane(scene, ep.param, load_max=top / load_scale(scene, ep.param),
                                        fold_at=fold)
    except UnstableAtRest as exc:
        return {"family": "out-of-plane", "value": 0.0, "stable_at_zero": False,
                "error_estimate": 0.0, "reason": str(exc)}
    except NoInstability as exc:
        return {"family": "out-of-plane", "value": None, "reason": str(exc)}
    except ConvergenceError as exc:
        return {"family": "out-of-plane", "value": None, "failure": str(exc)}
    return {"family": "out-of-plane", "value": cp.value, "kind": cp.kind,
            "frequency": cp.frequency, "error_estimate": cp.error_estimate, "N": cp.N}


def _first_unstable(ep) -> tuple[float | None, list[float] | None]:
    """The first sampled load with a growing trusted eigenvalue, and a bracket of loads that
    holds the crossing: the step from the last stable sample, widened by the fold's own step
    where the branch turns there (the load at a fold exceeds both samples around it)."""
    growing = np.flatnonzero(ep.max_growth > 1e-9)
    if growing.size == 0:
        return None, None
    i = int(growing[0])
    lo, hi = sorted((float(ep.load[max(i - 1, 0)]), float(ep.load[i])))
    turns = [int(j) for j in np.flatnonzero(np.diff(ep.branch) != 0) if i - 2 <= j <= i - 1]
    if turns:
        j = turns[0]
        hi += abs(float(ep.load[j + 1] - ep.load[j]))
    return float(ep.load[i]), [lo, hi]


def _fold_steps(ep) -> list[float]:
    """The sampling step at each fold: the load interval in which the branch turned."""
    turns = np.flatnonzero(np.diff(ep.branch) != 0)
    return [abs(float(ep.load[j + 1] - ep.load[j])) for j in turns]


def _values(text: str) -> np.ndarray:
    """``a:b:n`` (n values from a to b) or a comma-separated list."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            return np.linspace(float(a), float(b), int(n))
        return np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise SceneError("values",
                         f"must be a:b:n or a comma-separated list, got {text!r}") from None


def _boundary_of(path: str, param: str | None, second: str, values: np.ndarray, N):
    scene = load_scene(path)
    param = param or default_param(scene)
    # continue from the least deformed end (cheapest first search), report in the given order
    order = np.argsort(-values) if second == "end_to_end" else np.arange(values.size)
    b = boundary(scene, param, second, values[order], N=N)
    back = np.argsort(order)
    return {"scene": path, "drag": scene.drag.law, "param": param,
            "points": [b.points[i] for i in back], "method": [b.method[i] for i in back],
            "growth": b.checked_growth[back]}


def _out_of_plane_of(curve: dict, second: str, values: np.ndarray, N) -> list:
    """The out-of-plane first loss (`critical_load_out_of_plane`) at each value of the second
    parameter, searched up to the in-plane critical load (and below its fold); None where the
    out-of-plane family does not cross first (the reason is kept)."""
    from ..stability.outofplane import out_of_plane_before
    scene = load_scene(curve["scene"])
    out = []
    for v, ip in zip(values, curve["points"]):
        sc = scene.with_values(**{SECOND_KEYS[second]: float(v)})
        cp, reason = out_of_plane_before(sc, ip, N=N)
        out.append({"value": cp.value, "kind": cp.kind, "frequency": cp.frequency,
                    "error_estimate": cp.error_estimate, "reason": ""} if cp is not None else
                   {"value": None, "kind": None, "frequency": None, "error_estimate": None,
                    "reason": reason})
    return out


def _non_planar_of(curve: dict, second: str, values: np.ndarray) -> list:
    """Where the planar state is unstable out of its plane without load (an out-of-plane
    divergence at 0), the rod rests in 3D: the first loss of stability of that state
    (`rodstab.sim.critical3d.spatial_critical_load`: a drift at 0, with its rate) at each such
    value of the second parameter; None elsewhere, and where it is not computed (a rod not
    free to turn about its chord: the reason is kept as ``note``)."""
    from ..sim.critical3d import spatial_critical_load
    scene = load_scene(curve["scene"])
    out = []
    for v, o in zip(values, curve["out"]):
        if o["value"] != 0.0 or o["kind"] != "divergence":
            out.append(None)
            continue
        sc = scene.with_values(**{SECOND_KEYS[second]: float(v)})
        try:
            cp = spatial_critical_load(sc, curve["param"])
        except SceneError as exc:
            out.append({"value": None, "note": f"the rod rests out of its plane; {exc}"})
            continue
        out.append({"value": cp.value, "kind": cp.kind, "drift_rate": cp.drift_rate,
                    "drift_rate_error": cp.drift_rate_error,
                    "non_planarity": cp.non_planarity})
    return out


def _first_family(ip, out: dict, spatial: dict | None = None) -> str:
    if spatial is not None and spatial.get("value") is not None:
        return "3d"
    return "out-of-plane" if out["value"] is not None and out["value"] < ip.value else "in-plane"


def _state(spatial: dict | None) -> str:
    return "non-planar" if spatial is not None and spatial.get("value") is not None else "planar"


def cmd_boundary(args) -> dict:
    t0 = time.perf_counter()
    values = _values(args.values)
    curves = [_boundary_of(path, args.param, args.second, values, args.chebyshev_points)
              for path in [args.scene] + list(args.also or [])]
    both = args.family == "both"
    for c in curves:
        c["out"] = (_out_of_plane_of(c, args.second, values, args.chebyshev_points) if both
                    else [None] * values.size)
        c["3d"] = (_non_planar_of(c, args.second, values) if both else [None] * values.size)
    main, param = curves[0], curves[0]["param"]
    outputs = []
    out = _out(args)
    if out is not None:
        from ..plots.stability import plot_boundary
        path = out / "boundary.csv"
        header = (["scene", "drag", args.second, f"{param}_cr", "units", "kind",
                   "frequency_rad_s", "error_estimate", "N", "method", "max_growth_at_0.98_per_s"]
                  + (["out_of_plane_cr", "out_of_plane_kind", "first_family", "state",
                      "drift_rate_per_unit_load"] if both else []))
        rows = []
        for c in curves:
            for v, cp, m, g, o, sp in zip(values, c["points"], c["method"], c["growth"],
                                          c["out"], c["3d"]):
                row = [Path(c["scene"]).stem, c["drag"], repr(float(v)), repr(cp.value),
                       cp.units, cp.kind, repr(cp.frequency), f"{cp.error_estimate:.3e}",
                       cp.N, m, repr(float(g))]
                if both:
                    row += ["" if o["value"] is None else repr(o["value"]), o["kind"] or "",
                            _first_family(cp, o, sp), _state(sp),
                            repr(sp["drift_rate"]) if _state(sp) == "non-planar" else ""]
                rows.append(row)
        write_csv(path, header, rows)
        series = {}
        for c in curves:
            label = f"{Path(c['scene']).stem} ({c['drag']})"
            series[label + (", in-plane" if both else "")] = (
                values, [cp.value for cp in c["points"]], [cp.kind for cp in c["points"]])
            if both:
                three = [_state(sp) == "non-planar" for sp in c["3d"]]
                ok = [o["value"] is not None and not t for o, t in zip(c["out"], three)]
                series[label + ", out-of-plane"] = (
                    values[ok], [o["value"] for o, k in zip(c["out"], ok) if k],
                    [o["kind"] for o, k in zip(c["out"], ok) if k])
                if any(three):
                    series[label + ", non-planar rest state"] = (
                        values[three], [0.0] * sum(three), ["drift"] * sum(three))
        plot = plot_boundary(
            series, out / "boundary.png", xlabel=args.second,
            ylabel=f"{param} critical ({UNITS[param]})",
            title="critical load (first loss of stability of the rest state)"
                  + ("; the lower curve comes first" if both else ""))
        outputs += [str(path), str(plot)]

    def keys(c):
        pts = c["points"]
        d = {"critical": [cp.value for cp in pts], "kind": [cp.kind for cp in pts],
             "frequency": [cp.frequency for cp in pts],
             "error_estimate": [cp.error_estimate for cp in pts], "N": [cp.N for cp in pts],
             "method": c["method"]}
        if both:
            d["out_of_plane"] = c["out"]
            d["first_family"] = [_first_family(cp, o, sp)
                                 for cp, o, sp in zip(pts, c["out"], c["3d"])]
            d["first"] = [min(cp.value, o["value"]) if o["value"] is not None else cp.value
                          for cp, o in zip(pts, c["out"])]
            # the rest state each point belongs to: below the load-free out-of-plane limit
            # the rod rests in 3D and its first loss of stability is that state's
            d["state"] = [_state(sp) for sp in c["3d"]]
            d["non_planar"] = c["3d"]
        return d

    result = {"param": param, "units": UNITS[param], "second": args.second,
              "values": [float(v) for v in values], **keys(main)}
    if len(curves) > 1:
        result["also"] = [{"scene": c["scene"], "drag": c["drag"], **keys(c)} for c in curves[1:]]
    result.update(runtime_s=time.perf_counter() - t0, outputs=outputs)
    return result


def register(subparsers, common) -> None:
    """Add the spectral commands to the rodstab CLI."""
    def numerics(s):
        s.add_argument("--chebyshev-points", type=int, dest="chebyshev_points",
                       help="Chebyshev degree N (default: chosen from the base state)")
        s.add_argument("--out", help="folder for the PNG/CSV/JSON outputs")
        return s

    s = numerics(common(subparsers.add_parser(
        "spectrum", help="trusted eigenvalues of the planar equilibrium (plot + JSON)")))
    s.add_argument("--param", choices=LOADS)
    s.add_argument("--value", type=float, help="load value replacing the scene's (units of param)")
    s.set_defaults(func=cmd_spectrum)

    s = numerics(common(subparsers.add_parser("modes", help="eigenmode shapes (plot)")))
    s.add_argument("--count", type=int, default=4)
    s.add_argument("--param", choices=LOADS)
    s.add_argument("--value", type=float)
    s.set_defaults(func=cmd_modes)

    s = numerics(common(subparsers.add_parser(
        "paths", help="eigenvalue paths as a load grows from 0, through folds (plot + CSV)")))
    s.add_argument("--param", choices=LOADS)
    s.add_argument("--to", type=float, help="final load (default: the scene's, else 100 EI/L^3)")
    s.add_argument("--points", type=int, default=40)
    s.add_argument("--count", type=int, default=8)
    s.set_defaults(func=cmd_paths)

    s = numerics(common(subparsers.add_parser(
        "boundary", help="critical load against a second parameter (CSV + plot)")))
    s.add_argument("--param", choices=LOADS)
    s.add_argument("--second", default="end_to_end", choices=list(SECOND_KEYS))
    s.add_argument("--values", default="0.5:0.98:20", help="a:b:n or a comma-separated list")
    s.add_argument("--also", action="append", metavar="SCENE",
                   help="another scene on the same CSV and plot (repeatable)")
    s.add_argument("--family", choices=["in-plane", "both"], default="in-plane",
                   help="in-plane perturbations only (default), or also the out-of-plane "
                        "family (about 6 s more per value)")
    s.set_defaults(func=cmd_boundary)
