"""Pages generated from rodstab's registries when the docs are built.

Writes ``docs/_generated/*.md`` (ignored by git) before Sphinx reads the sources; the pages
include them with MyST's ``{include}``.  Every table here is read off the code: the end
conditions (`rodstab.model.ENDS`), the loads (`rodstab.model.LOADS`), the drag laws
(`rodstab.drag.DRAG_LAWS`) and the shipped scenes (`rodstab.scene.shipped_scenes`).
"""
from pathlib import Path

COMPONENTS = ["v1", "v2", "v3", "w1", "w2", "w3", "f1", "f2", "f3", "k1", "k2", "k3"]


def _table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def ends_table() -> str:
    from rodstab.model import ENDS
    rows = [(f"`{e.kind}`", e.meaning, "yes" if e.held else "no", f"`{e.in_plane}`",
             f"`{e.out_of_plane}`", ", ".join(COMPONENTS[c] for c in e.fixed), e.orientation)
            for e in ENDS.values()]
    return _table(["kind", "meaning", "held", "in the plane", "out of the plane",
                   "simulator fixes", "closure keeps of the frame"], rows)


def loads_table() -> str:
    from rodstab.model import LOADS
    rows = [(f"`loads.{x.key}`", x.units, x.meaning, "along the rod" if x.distributed
             else "at the free right end", f"EI/L^{x.exponent}") for x in LOADS.values()]
    return _table(["key", "units", "meaning", "acts", "dimensionless unit"], rows)


def drag_table() -> str:
    from rodstab.drag import DRAG_LAWS
    rows = [(f"`{d.name}`", "yes" if d.linear else "no", "yes" if d.damps_at_rest else "no")
            for d in DRAG_LAWS.values()]
    return _table(["`drag.law`", "linear in the velocity", "damps small motions about rest"],
                  rows)


def scenes_table() -> str:
    from rodstab.scene import scene_summary, shipped_scenes
    rows = [(f"`{name}`", scene_summary(path)) for name, path in shipped_scenes().items()]
    return _table(["name", "what it is"], rows)


def calibration_table() -> str:
    """Default answers (no numerics given) against their independent references, computed now:
    the unit-rod columns against mpmath and the paper's rod's rest states against the mpmath
    elastica and Richardson (the cases of `rodstab.calibration` whose reference is cheap: the
    refined-run references of the paper's rod take 15 s each and are left to the benchmark)."""
    from rodstab.calibration import calibrate, cases
    chosen = [c for c in cases() if c.quick and "3D" not in c.name
              and (c.command == "static" or "unit rod" in c.name or "filament" in c.name)]
    rows = [(f"`{r.command}`", r.name, f"{r.value:.10g}", f"{r.reference:.10g}", r.source,
             f"{r.error:.1e}", f"{r.estimate:.1e}", "yes" if r.bounded else "**no**",
             f"{r.runtime_s:.2f}") for r in calibrate(chosen)]
    return _table(["command", "case", "value", "reference", "source", "actual error",
                   "estimate", "bounded", "time (s)"], rows)


PAGES = {"ends.md": ends_table, "loads.md": loads_table, "drag_laws.md": drag_table,
         "scenes.md": scenes_table, "calibration.md": calibration_table}


def write_pages(app) -> None:
    out = Path(app.srcdir) / "_generated"
    out.mkdir(exist_ok=True)
    for name, make in PAGES.items():
        text = make()
        path = out / name
        if not path.exists() or path.read_text() != text:  # unchanged files keep the build cache
            path.write_text(text)


def setup(app):
    app.connect("builder-inited", write_pages)
    return {"parallel_read_safe": True, "version": "1"}
