"""``rodstab reproduce [--quick] [--out DIR] [--only NAME ...] [--json]``: every study of the
paper, figures and tables under DIR and ``results.md`` with the claims and verdicts."""
from __future__ import annotations

from pathlib import Path


def cmd_reproduce(args) -> dict:
    from ..studies.reproduce import reproduce
    only = [n for item in (args.only or []) for n in item.split(",") if n]
    result = reproduce(Path(args.out), quick=args.quick, only=only or None)
    failed = [n for n, r in result["studies"].items() if r["error"]]
    if failed:
        import sys
        print(f"rodstab reproduce: {len(failed)} of {len(result['studies'])} studies failed "
              f"({', '.join(failed)}); see {Path(args.out) / 'results.md'}", file=sys.stderr)
        result["exit_status"] = 3
    return result


def register(subparsers, common) -> None:
    p = subparsers.add_parser("reproduce", help="run every study of the paper")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quick", action="store_true", help="reduced resolution (minutes, not hours)")
    p.add_argument("--out", default="reproduce_out", help="output folder")
    p.add_argument("--only", action="append", help="run only these studies (repeat or comma list)")
    p.set_defaults(func=cmd_reproduce)
