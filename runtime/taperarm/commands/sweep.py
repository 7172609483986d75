"""``taperarm sweep``: grids over poses, k, tm and design parameters, local pool or Dask, resumable."""
from __future__ import annotations

import dataclasses

from taperarm.core.errors import TaperarmError
from taperarm.study.sweep.grid import load_grid
from taperarm.study.sweep.run import run_sweep
from taperarm.study.sweep.store import read_results
from taperarm.transient.strain_rate import DAMPINGS, check_damping

from ._common import output_path

NAME = "sweep"
HELP = "run a grid (poses, k, tm, taper, thickness, ...) on a process pool or a Dask cluster; resumable"


def add_arguments(p):
    p.add_argument("grid", nargs="?", default=None, help="grid file (TOML, see taperarm.study.sweep.grid)")
    p.add_argument("--out", default=None, metavar="RESULTS.parquet|.csv",
                   help="results file; rows stream in as they finish, a restart skips finished rows")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="run on this Dask scheduler")
    p.add_argument("--chunk", type=int, default=4, help="rows per task (default 4)")
    p.add_argument("--plot", default=None, metavar="PREFIX",
                   help="draw the standard views as PREFIX_rms.png, PREFIX_f1map.png, PREFIX_f1mass.png "
                        "(after the run; without a grid, from the --out results file)")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("--no-stiffening", dest="no_stiffening", action="store_true",
                   help="rms rows without the geometric stiffening (as the grid key stiffening = false; the default "
                        "has it, a thesis = true grid never)")
    p.add_argument("--damping", default=None, choices=DAMPINGS,
                   help="the damping of the rms rows (as the grid key damping; default the grid's, rayleigh)")


def run(args) -> int:
    if args.out is None:
        raise TaperarmError("give --out RESULTS.parquet or RESULTS.csv")
    if args.grid is None and args.plot is None:
        raise TaperarmError("give a grid file to run, or --plot PREFIX to draw the views of --out")
    if args.grid is not None:
        output_path(args, args.out, "results file", (".csv", ".parquet"), foreign=False)  # the store's own rule
    if args.plot is not None:  # every view it may draw, before the sweep runs
        from taperarm.study.sweep.plots import VIEWS, view_path

        for view in VIEWS:
            output_path(args, view_path(args.plot, view), "plot file")
    if args.grid is not None:
        grid = load_grid(args.grid)
        if args.no_stiffening:
            grid = dataclasses.replace(grid, stiffening=False)
        if args.damping is not None:
            check_damping(args.damping, grid.thesis, grid.scheme)
            grid = dataclasses.replace(grid, damping=args.damping)
        s = run_sweep(grid, args.out, workers=args.workers, scheduler=args.scheduler, chunk=args.chunk,
                      quiet=args.quiet)
        print(f"{args.out}: {s.total} rows ({s.skipped} already present, {s.computed} computed, "
              f"{s.infeasible} infeasible)")
    if args.plot is not None:
        # imported here: keeps matplotlib off the CLI start-up path
        from taperarm.study.sweep.plots import plot_views

        for path in plot_views(read_results(args.out), args.plot):
            print(f"wrote {path}")
    return 0
