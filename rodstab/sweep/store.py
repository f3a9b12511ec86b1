"""A content-keyed result store: one JSON file per finished point.

The key of a point is the SHA-256 of the canonical JSON (`rodstab.files.canonical_json`)
of everything that changes its result: the full validated scene (numerics included), the
quantity's name and version, its options with every default filled in, and the rodstab
version.  Two sweeps that share a point share its result; a sweep started again finds every
point it finished.

Layout under the store's root::

    points/ab/abcdef....json    one per finished point (``ab`` = the key's first two digits)
    tasks.log                   one line per event: time, pid, event (submit | done | failed |
                                error), key -- an audit of what was computed, and when

A point file is written through a temporary file and `os.replace`, so it is either whole or
absent: a sweep killed at any instant loses at most the points still running.
"""
from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path
from typing import Any, Iterator

from ..files import atomic_write_bytes, content_hash

STORE_VERSION = 1


def point_key(scene_dict: dict, quantity: str, quantity_version: str, options: dict,
              rodstab_version: str) -> str:
    """Content key of one point (hex SHA-256); see the module docstring for what enters it."""
    return content_hash({"store": STORE_VERSION, "scene": scene_dict, "quantity": quantity,
                         "quantity_version": quantity_version, "options": options,
                         "rodstab": rodstab_version})


class Store:
    """Finished points of sweeps, one JSON file each, keyed by `point_key`.

    Parameters
    ----------
    root : str or Path
        Folder of the store (created when missing).
    """

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.points = self.root / "points"
        self.points.mkdir(parents=True, exist_ok=True)
        self.log_path = self.root / "tasks.log"

    def path(self, key: str) -> Path:
        """File of a point's record."""
        return self.points / key[:2] / f"{key}.json"

    def get(self, key: str) -> dict | None:
        """The record of a finished point, or None when it is not in the store.

        A file that does not parse (not written by this store: writes are atomic) counts as
        missing, so the point is computed again and the file replaced.
        """
        try:
            with open(self.path(key)) as fh:
                rec = json.load(fh)
        except FileNotFoundError:
            return None
        except (OSError, ValueError):
            return None
        return rec if isinstance(rec, dict) and rec.get("key") == key else None

    def __contains__(self, key: str) -> bool:
        return self.get(key) is not None

    def put(self, key: str, record: dict[str, Any]) -> Path:
        """Write a finished point's record atomically (adds ``key``, ``written_at``, host, pid)."""
        rec = dict(record)
        rec.update(key=key, store_version=STORE_VERSION, written_at=time.time(),
                   host=socket.gethostname(), pid=os.getpid())
        return atomic_write_bytes(self.path(key), (json.dumps(rec, indent=1, allow_nan=False)
                                                   + "\n").encode())

    def keys(self) -> Iterator[str]:
        """Keys of every finished point in the store."""
        for p in self.points.glob("*/*.json"):
            yield p.stem

    def log(self, event: str, key: str) -> None:
        """Append one line to ``tasks.log`` (one write of one short line: lines never interleave)."""
        line = f"{time.time():.6f} {os.getpid()} {event} {key}\n".encode()
        fd = os.open(self.log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        try:
            os.write(fd, line)
        finally:
            os.close(fd)

    def events(self) -> list[tuple[float, int, str, str]]:
        """The parsed ``tasks.log``: (time, pid, event, key) per line (a torn last line skipped)."""
        out = []
        try:
            text = self.log_path.read_text()
        except FileNotFoundError:
            return out
        for line in text.splitlines():
            parts = line.split()
            if len(parts) == 4:
                try:
                    out.append((float(parts[0]), int(parts[1]), parts[2], parts[3]))
                except ValueError:
                    continue
        return out
