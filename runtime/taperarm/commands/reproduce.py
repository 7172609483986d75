"""``taperarm reproduce``: the whole study (tables, figures, CSVs, report.md) in one directory."""
from __future__ import annotations

import json

NAME = "reproduce"
HELP = "regenerate the study: Tables 5.1-5.3, 5.10, 5.11, 5.13, figures, calibration, errata, optimal profiles"


def add_arguments(p):
    p.add_argument("--out", default="reproduce", help="output directory (replaced atomically; default reproduce/)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--no-optimal", action="store_true", help="leave out the optimal-profile section")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("--json", action="store_true", help="print {seconds, sections, files, out}")


def run(args) -> int:
    from ..errors import TaperarmError
    from ..reproduce import reproduce

    if args.workers is not None and args.workers < 1:
        raise TaperarmError(f"workers must be >= 1, got {args.workers}")
    info = reproduce(args.out, workers=args.workers, quiet=args.quiet, optimal=not args.no_optimal)
    if args.json:
        print(json.dumps(info))
    else:
        print(f"wrote {info['out']}/report.md and {len(info['files']) - 1} files in {info['seconds']:.1f} s")
    return 0
