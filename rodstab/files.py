"""Files and content hashes: the one place rodstab writes to disk and fingerprints inputs.

* `content_hash` / `canonical_json`: a SHA-256 key of nested data (scenes, numerics, arrays)
  that equal inputs share whatever their spelling (``8`` and ``8.0``); the sweep store keys its
  points and a checkpoint its run by it.
* `atomic_write_bytes`: a file is replaced whole or not at all (a killed run leaves the previous
  one intact).
* `write_csv`, `write_json`, `plain_json`: the tables and JSON files of commands and studies.
"""
from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np


def _canonical(value: Any) -> Any:
    """Plain JSON data of a value, with numbers made uniform so equal inputs hash equally.

    Integers and floats are one kind (``8`` and ``8.0`` give the same result, so they must give
    the same key); floats are written by ``float.hex`` (exact, no decimal rounding); mappings
    are sorted by key; tuples become lists; arrays become their shape, dtype and bytes' digest.
    """
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float, np.integer, np.floating)):
        f = float(value)
        if not math.isfinite(f):
            raise ValueError(f"cannot hash a non-finite number {f!r}")
        return {"float": f.hex()}
    if isinstance(value, Mapping):
        return {str(k): _canonical(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        return {"array": list(a.shape), "dtype": a.dtype.str,
                "sha256": hashlib.sha256(a.tobytes()).hexdigest()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _canonical(dataclasses.asdict(value))
    raise TypeError(f"cannot hash a value of type {type(value).__name__}")


def canonical_json(value: Any) -> str:
    """The canonical JSON text of a value (see `_canonical`): the material of `content_hash`."""
    return json.dumps(_canonical(value), sort_keys=True, separators=(",", ":"))


def content_hash(value: Any) -> str:
    """SHA-256 hex digest of the canonical JSON of a value (nested dicts, lists, numbers, arrays)."""
    return hashlib.sha256(canonical_json(value).encode()).hexdigest()


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file and `os.replace` (never half a file)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def plain_json(value: Any) -> Any:
    """``default=`` for `json.dumps`: what `plain` converts (arrays, numpy scalars, complex
    numbers, dataclasses), the rest as text."""
    out = plain(value)
    return str(value) if out is value else out


def write_json(path: str | Path, value: Any, indent: int | None = 2) -> Path:
    """Write ``value`` as JSON (numpy values made plain), creating the folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(value, indent=indent, default=plain_json))
    return path


def write_csv(path: str | Path, header: Sequence[str], rows: Iterable[Sequence]) -> Path:
    """Write a table as CSV, creating the folder; floats with 10 significant digits."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([f"{v:.10g}" if isinstance(v, (float, np.floating)) else v for v in r])
    return path


def plain(value: Any) -> Any:
    """Plain data of a value: dataclasses as dicts of their fields (or their own ``to_dict``),
    arrays as nested lists, complex numbers as ``[re, im]``, numpy scalars as numbers."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        own = getattr(value, "to_dict", None)
        if own is not None and not isinstance(value, PlainData):
            return own()
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, np.ndarray):
        if np.iscomplexobj(value):
            return plain(np.stack([value.real, value.imag], axis=-1))
        return value.tolist()
    if isinstance(value, (complex, np.complexfloating)):
        return [float(value.real), float(value.imag)]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def finite_plain(value: Any) -> Any:
    """`plain`, with NaN and infinities as None and anything else unknown as its repr: data
    that strict JSON (``allow_nan=False``) accepts."""
    value = plain(value)
    if isinstance(value, dict):
        return {k: finite_plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [finite_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return repr(value)


class PlainData:
    """A result dataclass whose `to_dict` is every field as plain data (`plain`)."""

    def to_dict(self) -> dict:
        """Every field as plain data (lists, numbers, strings): ready for JSON."""
        return {f.name: plain(getattr(self, f.name)) for f in dataclasses.fields(self)}
