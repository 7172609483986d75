"""``taperarm sweep``: grids over poses, k, tm and design parameters, local pool or Dask, resumable."""
from __future__ import annotations

import dataclasses

from taperarm.core.errors import TaperarmError
from taperarm.study.sweep.grid import load_grid
from taperarm.study.sweep.run import run_sweep
from taperarm.study.sweep.store import read_results, record_views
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
    p.add_argument("--chunk", type=int, default=None, help=f"rows per task (default {CHUNK})")
    p.add_argument("--plot", default=None, metavar="PREFIX",
                   help="draw the standard views as PREFIX_rms.png, PREFIX_f1map.png, PREFIX_f1mass.png "
                        "(after the run; without a grid, from the --out results file); a view the results do "
                        "not support is removed, and a later run adding rows to --out removes the views")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("--no-stiffening", dest="no_stiffening", action="store_true",
                   help="rms rows without the geometric stiffening (as the grid key stiffening = false; the default "
                        "has it, a thesis = true grid never)")
    p.add_argument("--damping", default=None, choices=DAMPINGS,
                   help="the damping of the rms rows (as the grid key damping; default the grid's, rayleigh)")


#: rows per task when --chunk is not given
CHUNK = 4
#: the options of a run of the grid: (attribute, option)
RUN_OPTIONS = (("workers", "--workers"), ("scheduler", "--scheduler"), ("chunk", "--chunk"),
               ("no_stiffening", "--no-stiffening"), ("damping", "--damping"))


def refuse_ignored_options(args, grid=None) -> None:
    """A one-line error for an option this invocation would ignore: the run options without a grid (only the
    views of --out are drawn), --workers with --scheduler (the cluster's workers run the rows), and the options
    of the rms rows on a grid without the rms output."""
    given = [option for attr, option in RUN_OPTIONS if getattr(args, attr) not in (None, False)]
    if args.grid is None and given:
        raise TaperarmError(f"{given[0]} sets how a grid runs; without a grid file sweep only draws the views of "
                            f"--out {args.out}")
    if args.scheduler is not None and args.workers is not None:
        raise TaperarmError("--workers sets the local pool; with --scheduler the Dask cluster's workers run the "
                            "rows (give one of them)")
    if grid is not None and "rms" not in grid.outputs:
        for attr, option in (("no_stiffening", "--no-stiffening"), ("damping", "--damping")):
            if getattr(args, attr) not in (None, False):
                raise TaperarmError(f"{option} sets the rms rows; {grid.source} computes only "
                                    f"{', '.join(grid.outputs)} (outputs = {list(grid.outputs)!r})")


def run(args) -> int:
    if args.out is None:
        raise TaperarmError("give --out RESULTS.parquet or RESULTS.csv")
    if args.grid is None and args.plot is None:
        raise TaperarmError("give a grid file to run, or --plot PREFIX to draw the views of --out")
    refuse_ignored_options(args)
    if args.grid is not None:
        output_path(args, args.out, "results file", (".csv", ".parquet"), foreign=False)  # the store's own rule
    if args.plot is not None:  # every view it may draw, before the sweep runs
        from taperarm.study.sweep.plots import VIEWS, view_path

        for view in VIEWS:
            output_path(args, view_path(args.plot, view), "plot file")
    if args.grid is not None:
        grid = load_grid(args.grid)
        refuse_ignored_options(args, grid)
        if args.no_stiffening:
            grid = dataclasses.replace(grid, stiffening=False)
        if args.damping is not None:
            check_damping(args.damping, grid.thesis, grid.scheme)
            grid = dataclasses.replace(grid, damping=args.damping)
        s = run_sweep(grid, args.out, workers=args.workers, scheduler=args.scheduler,
                      chunk=CHUNK if args.chunk is None else args.chunk,
                      quiet=args.quiet)
        print(f"{args.out}: {s.total} rows ({s.skipped} already present, {s.computed} computed, "
              f"{s.infeasible} infeasible)")
    if args.plot is not None:
        # imported here: keeps matplotlib off the CLI start-up path
        from taperarm.study.sweep.plots import plot_views

        written = plot_views(read_results(args.out), args.plot, args.out)
        record_views(args.out, written)  # removed by a run that appends rows to --out (they would be stale)
        for path in written:
            print(f"wrote {path}")
    return 0
