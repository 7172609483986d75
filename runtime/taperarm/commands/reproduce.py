"""``taperarm reproduce``: the whole study (tables, figures, CSVs, report.md) in one directory.

The output folder must be new, empty or a report taperarm wrote (its stamp lists every file); a run with a
failed item writes its report beside a complete one (``<out>.incomplete``), prints the failures on stderr and
exits 1 unless ``--allow-incomplete``."""
from __future__ import annotations

import json
import sys

from taperarm.core.limits import check_workers

NAME = "reproduce"
HELP = "regenerate the study: Tables 5.1-5.3, 5.10, 5.11, 5.13, figures, calibration, errata, optimal profiles"


def add_arguments(p):
    p.add_argument("--out", default="reproduce",
                   help="output directory: new, empty or a previous report (replaced atomically; default reproduce/)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--no-optimal", action="store_true", help="leave out the optimal-profile section")
    p.add_argument("--allow-incomplete", action="store_true",
                   help="exit 0 even if an item failed (the report marks it FAILED; a complete report is still kept)")
    p.add_argument("--config", default=None, metavar="SETTINGS.toml",
                   help="settings in the layout of the packaged reproduce.toml (a section left out is not computed)")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("--json", action="store_true", help="print {seconds, sections, files, out, complete, failed}")


def run(args) -> int:
    # imported here: keeps casadi's optimal-control problems and scipy.optimize (the report's sections, 0.7 s of
    # imports) off the CLI start-up path
    from taperarm.study.reproduce import load_config, reproduce

    check_workers(args.workers)
    config = load_config(args.config) if args.config is not None else None
    info = reproduce(args.out, workers=args.workers, quiet=args.quiet, optimal=not args.no_optimal, config=config)
    if args.json:
        print(json.dumps(info))
    else:
        print(f"wrote {info['out']}/report.md and {len(info['files']) - 1} files in {info['seconds']:.1f} s"
              + ("" if info["complete"] else f" (INCOMPLETE: {len(info['failed'])} item(s) failed)"))
    if info["failed"]:
        kept = "" if info["out"] == str(args.out).rstrip("/") else f"; the complete report in {args.out} is kept"
        print(f"taperarm: reproduce: {len(info['failed'])} item(s) FAILED{kept}:", file=sys.stderr)
        for line in info["failed"]:
            print(f"  {line}", file=sys.stderr)
        return 0 if args.allow_incomplete else 1
    return 0
