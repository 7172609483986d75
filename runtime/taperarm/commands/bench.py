"""``taperarm bench``: time the computational kernels against in-process references."""
from __future__ import annotations

import json
import os
import sys

NAME = "bench"
HELP = "time the kernels against reference implementations run in the same process"


def add_arguments(p):
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quick", action="store_true", help="fewer repetitions (for tests)")


def run(args) -> int:
    # Both the fast paths and the dense references run single-threaded: OpenBLAS threads thrash on the
    # reference's 182x182 solves on a 2-core machine and would inflate the ratios.  The variable must be
    # set before numpy is imported, hence the re-exec.
    if os.environ.get("OPENBLAS_NUM_THREADS") != "1":
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        argv = [sys.executable, "-m", "taperarm.cli", "bench"] + ["--json"] * args.json + ["--quick"] * args.quick
        sys.stdout.flush()
        os.execve(sys.executable, argv, env)
    # imported here: after the re-exec above, and keeps casadi's optimal-control problems off the CLI start-up path
    from taperarm.bench.harness import run_all

    results = run_all(quick=args.quick)
    if args.json:
        print(json.dumps(results, sort_keys=True))
    else:
        width = max((len(k) for k in results), default=0)
        for key, value in results.items():
            print(f"{key:<{width}}  {value:.6g}" if isinstance(value, float) else f"{key:<{width}}  {value}")
    return 0
