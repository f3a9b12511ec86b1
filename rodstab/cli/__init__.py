"""Command line: ``rodstab COMMAND SCENE [options] [--json]`` (reference in docs/commands.md).

SCENE is a TOML file or the name of a shipped scene (``rodstab scenes`` lists them).

Every command prints one JSON object on stdout with ``--json`` (a short text report otherwise).
Bad input exits with status 2 and one line on stderr naming the key; a solver failure exits with
status 3 and one line saying where it failed (and ``--out`` still receives what was computed).
"""
from __future__ import annotations

import argparse
import json
import sys
import time

from .. import __version__
from ..errors import ConvergenceError, RodstabError, SceneError
from . import onset, orbit, rod, stability, studies, sweep

DEFAULT_SCENE = "prestressed_stokes"

# Each command module has ``register(subparsers, common)``, where ``common(parser)`` adds the
# SCENE argument and --json, and sets ``func`` on its parsers; ``func(args)`` returns the
# JSON-ready dict and raises rodstab errors on bad input or failure.  The order is --help's.
COMMAND_MODULES = (rod, stability, sweep, studies, onset, orbit)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rodstab", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"rodstab {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp):
        sp.add_argument("scene", nargs="?", default=DEFAULT_SCENE,
                        help="scene file (TOML) or shipped scene name (`rodstab scenes`); "
                             f"default: {DEFAULT_SCENE}, the pre-stressed rod with Stokes drag")
        sp.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        return sp

    for module in COMMAND_MODULES:
        module.register(sub, common)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    t0 = time.perf_counter()
    try:
        result = args.func(args)
    except SceneError as exc:
        print(f"rodstab {args.command}: {exc}", file=sys.stderr)
        return 2
    except (ConvergenceError, RodstabError) as exc:
        print(f"rodstab {args.command}: {exc}", file=sys.stderr)
        return 3
    except ValueError as exc:  # e.g. a numerics override out of range
        print(f"rodstab {args.command}: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    # a command that finished but wants a failure status (e.g. a study of `reproduce` failed,
    # everything else written) says so by "exit_status"
    status = int(result.pop("exit_status", 0)) if isinstance(result, dict) else 0
    try:
        if args.json:
            print(json.dumps(result, default=float))
        else:
            for k, v in result.items():
                if k != "settings":
                    print(f"{k:>24}: {v}")
            print(f"{'wall time':>24}: {time.perf_counter() - t0:.2f} s")
        sys.stdout.flush()
    except BrokenPipeError:
        # the reader (head, a pager) stopped reading: not an error of the command
        sys.stdout = None
    return status
