"""Run every registered study and write ``results.md``: each claim of the paper, the number it
gives, rodstab's number from each solver, and the verdict."""
from __future__ import annotations

import json
import sys
import time
import traceback
from pathlib import Path

from ..files import plain_json
from . import available
from .common import RunCache


def reproduce(out: Path, quick: bool = False, only: list[str] | None = None,
              progress: bool = True, workers: int = 2) -> dict:
    """Run the studies (all, or ``only``) under ``out``; returns the `rodstab reproduce` JSON.

    The studies are independent and write distinct files: ``workers`` of them run at once,
    each in its own process (a study's own parallel parts then share the cores).  With
    ``progress`` one line per study goes to stderr when it is queued and when it ends.
    """
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    mods = available()
    if only:
        from ..errors import SceneError
        bad = [n for n in only if n not in mods]
        if bad:
            raise SceneError("--only", f"unknown study {bad[0]!r}; available: {', '.join(mods)}")
        mods = {n: m for n, m in mods.items() if n in only}
    names = list(mods)
    done = {}

    def report(i, name, r):
        if progress:
            print(f"rodstab reproduce: [{i}/{len(names)}] {name} "
                  f"{'FAILED' if r.get('error') else 'done'} in {r['runtime_s']:.0f} s "
                  f"(total {time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)

    if workers > 1 and len(names) > 1:
        # studies in parallel, two at a time (most of a study's time runs on one core); those
        # that share cached runs go together, in one process, in the registry's order
        from concurrent.futures import ProcessPoolExecutor, as_completed
        tasks = _tasks(names)
        with ProcessPoolExecutor(min(workers, len(tasks))) as pool:
            futures = {}
            for task in tasks:
                if progress:
                    print(f"rodstab reproduce: queued {' + '.join(task)}", file=sys.stderr,
                          flush=True)
                futures[pool.submit(_run_studies, task, quick, out)] = task
            for fut in as_completed(futures):
                for name, r in zip(futures[fut], fut.result()):
                    done[name] = r
                    report(names.index(name) + 1, name, r)
    else:
        cache = RunCache()
        for i, name in enumerate(names, 1):
            if progress:
                print(f"rodstab reproduce: [{i}/{len(names)}] {name} ...", file=sys.stderr,
                      flush=True)
            done[name] = _run_study(name, quick, out, cache)
            report(i, name, done[name])
    results = {name: done[name] for name in names}          # the registry's order
    outputs = [o for r in results.values() for o in r.get("outputs", [])]
    md = write_results_md(out / "results.md", results, quick, time.perf_counter() - t0)
    (out / "results.json").write_text(json.dumps(results, indent=1, default=plain_json))
    outputs += [str(md), str(out / "results.json")]
    return {"studies": {n: {"runtime_s": r["runtime_s"], "claims": len(r["claims"]),
                            "error": r.get("error")} for n, r in results.items()},
            "runtime_s": time.perf_counter() - t0, "outputs": outputs, "quick": quick}


#: studies that share beating runs through one `rodstab.studies.common.RunCache`
SHARED_RUNS = ("shapes", "harmonics", "frequency")
#: the order in which the parallel tasks are queued, longest first (a scheduling hint from the
#: quick run's times: the shared group about 135 s, boundary and regimes3d about 95 s each)
LONGEST_FIRST = ("frequency", "boundary", "regimes3d", "cycles", "workprecision")


def _tasks(names: list[str]) -> list[list[str]]:
    """The studies grouped into tasks (the shared-run group together), longest first."""
    group = [n for n in names if n in SHARED_RUNS]
    tasks = [[n] for n in names if n not in SHARED_RUNS]
    if group:
        tasks.append(group)

    def rank(task):
        hits = [LONGEST_FIRST.index(n) for n in task if n in LONGEST_FIRST]
        return min(hits) if hits else len(LONGEST_FIRST)
    return sorted(tasks, key=rank)


def _run_studies(task: list[str], quick: bool, out: Path) -> list[dict]:
    cache = RunCache()          # shared by the studies of the task that reuse beating runs
    return [_run_study(name, quick, out, cache) for name in task]


def _run_study(name: str, quick: bool, out: Path, cache: RunCache | None = None) -> dict:
    """One study's result, its claims as dicts (picklable across processes); a failure is
    reported in it, not raised.  The studies of `SHARED_RUNS` take their beating runs from
    ``cache``."""
    t = time.perf_counter()
    try:
        study = available()[name]
        r = (study.run(quick, out, cache=cache) if name in SHARED_RUNS and cache is not None
             else study.run(quick, out))
    except Exception as exc:  # a failed study is reported, the others still run
        r = {"name": name, "claims": [], "numbers": {}, "outputs": [],
             "error": f"{type(exc).__name__}: {exc}", "trace": traceback.format_exc()}
    r.setdefault("runtime_s", time.perf_counter() - t)
    r["claims"] = [_claim_dict(c) for c in r.get("claims", [])]
    return r


def _claim_dict(c) -> dict:
    """A claim as a dict whether a study returned a dict, a `Claim` or another dataclass."""
    if isinstance(c, dict):
        return c
    if hasattr(c, "as_dict"):
        return c.as_dict()
    import dataclasses
    if dataclasses.is_dataclass(c):
        return dataclasses.asdict(c)
    return {"claim": str(c), "paper": "", "time_domain": "", "spectral": "", "verdict": ""}


def write_results_md(path: Path, results: dict, quick: bool, runtime: float) -> Path:
    lines = ["# rodstab reproduction of Fatehiboroujeni, Gopinath & Goyal (IDETC 2018)", "",
             f"Mode: {'quick (reduced resolution)' if quick else 'full'}; total run time "
             f"{runtime:.0f} s.", ""]
    if quick:
        lines += ["Quick mode: fewer and shorter runs than the full one (`rodstab reproduce`), "
                  "never coarser numerics than the converged beating branch needs (96 nodes, "
                  "dt = 0.005 s for every Stokes beating run; the full run: 128 nodes); the "
                  "Morrison dense grid (32 nodes, one slack) and the time-domain onsets (32 and "
                  "64 nodes) are coarser: docs/studies.md lists their quick "
                  "and full values side by side.", ""]
    lines += ["| study | claim | paper | rodstab, time domain | rodstab, spectral | verdict | note |",
              "|---|---|---|---|---|---|---|"]
    esc = lambda s: str(s).replace("|", "/").replace("\n", " ")
    for name, r in results.items():
        for c in r["claims"]:
            cells = [name] + [c.get(k, "") for k in ("claim", "paper", "time_domain",
                                                      "spectral", "verdict", "note")]
            lines.append("| " + " | ".join(esc(v) for v in cells) + " |")
    lines += ["", "## Run times and outputs", ""]
    for name, r in results.items():
        lines.append(f"* **{name}** ({r['runtime_s']:.0f} s): "
                     + (f"FAILED: {r['error']}" if r.get("error") else
                        ", ".join(Path(o).name for o in r.get("outputs", []))))
        for note in r.get("notes", []):
            lines.append(f"  * note: {note}")
    limits = [l for r in results.values() for l in r.get("limits", [])]
    if limits:
        lines += ["", "## Limits found (cases that stop with a message)", ""]
        lines += [f"* {l}" for l in limits]
    path.write_text("\n".join(lines) + "\n")
    return path
