"""``taperarm bench``: time the computational kernels against in-process references."""
from __future__ import annotations

import json

NAME = "bench"
HELP = "time the kernels against reference implementations run in the same process"


def add_arguments(p):
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quick", action="store_true", help="fewer repetitions (for tests)")


def run(args) -> int:
    from ..bench import run_all

    results = run_all(quick=args.quick)
    if args.json:
        print(json.dumps(results, sort_keys=True))
    else:
        width = max((len(k) for k in results), default=0)
        for key, value in results.items():
            print(f"{key:<{width}}  {value:.6g}" if isinstance(value, float) else f"{key:<{width}}  {value}")
    return 0
