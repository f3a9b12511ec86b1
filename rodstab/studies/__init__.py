"""Reproduction studies of the reference paper, one module per result.

Every study module exposes ``NAME`` and ``run(quick: bool, out: Path) -> dict`` that writes its
figures (PNG) and tables (CSV) under ``out`` and returns ``{"name", "claims", "numbers",
"outputs", "runtime_s"}`` (``claims``: dicts of `common.Claim`).  `REGISTRY` lists them in run
order; `available()` imports those present (the 3D regimes study is added when installed).
"""
from __future__ import annotations

import importlib

REGISTRY = ("beck", "boundary", "shapes", "harmonics", "frequency", "cycles", "filaments",
            "extreme", "workprecision", "regimes3d")
OPTIONAL = {"regimes3d"}


def available() -> dict:
    """name -> module of every importable study, in `REGISTRY` order."""
    out = {}
    for name in REGISTRY:
        try:
            out[name] = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if name in OPTIONAL and exc.name and exc.name.endswith(name):
                continue
            raise
    return out


__all__ = ["REGISTRY", "available"]
