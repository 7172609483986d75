"""Running a sweep: rows not yet in the results file, on a local process pool (default), in this process
(``workers=1``), or on a Dask cluster (``scheduler="tcp://host:port"``, needs ``dask[distributed]``).

Rows go out in chunks (one task each, :func:`taperarm.study.sweep.row.evaluate_rows`) with a bounded number in
flight, and every finished row is written at once (:mod:`taperarm.study.sweep.store`).  A row whose move is
infeasible (e.g. k too large for tm) is a finished row with its reason in ``status``, not a failure.
"""
from __future__ import annotations

import json
import re
from dataclasses import dataclass
import concurrent.futures as cf

import taperarm

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_flag, check_integer, check_workers
from taperarm.core.pools import executor, stop, worker_count
from taperarm.core.progress import Progress
from taperarm.model.system_edit import system_to_dict
from .grid import Grid
from .row import evaluate_rows
from .store import ResultStore


@dataclass(frozen=True)
class SweepSummary:
    total: int
    skipped: int  #: rows already in the results file
    computed: int
    infeasible: int  #: computed rows with a status other than "ok"


def _chunks(rows: list, size: int):
    for i in range(0, len(rows), size):
        yield rows[i:i + size]


#: chunks in flight per worker (local pool or Dask threads): enough to keep every worker busy, few enough that a
#: grid of millions of rows is not queued at once
IN_FLIGHT_PER_WORKER = 4


def _local(grid: Grid, chunks, workers: int, system_json: str):
    pool = executor(workers)
    try:
        pending = set()
        it = iter(chunks)
        for chunk in it:
            pending.add(pool.submit(evaluate_rows, grid.settings(), chunk, grid.design_names, system_json))
            if len(pending) >= IN_FLIGHT_PER_WORKER * workers:
                break
        while pending:
            done, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                yield fut.result()
                nxt = next(it, None)
                if nxt is not None:
                    pending.add(pool.submit(evaluate_rows, grid.settings(), nxt, grid.design_names, system_json))
    except BaseException:
        stop(pool)
        raise
    pool.shutdown(wait=True)


_ADDRESS = re.compile(r"^(tcp|tls|ucx)://[^:/\s]+:[0-9]{1,5}$")


def connect(scheduler: str):
    """A dask.distributed Client for ``tcp://host:port`` (validated first; one-line errors)."""
    if not _ADDRESS.match(scheduler):
        raise TaperarmError(f"scheduler must be tcp://HOST:PORT (or tls://, ucx://), got {scheduler!r}")
    try:  # the optional extra taperarm[sweep], imported only for --scheduler
        from distributed import Client
    except ImportError:
        raise TaperarmError("--scheduler needs dask.distributed: pip install 'taperarm[sweep]'") from None
    try:
        return Client(scheduler, timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        raise TaperarmError(f"cannot connect to the Dask scheduler {scheduler}: {str(exc).splitlines()[0]}") from None


def _passed_through() -> tuple:
    """The failures of a row that the command reports as it would from this process (bad input, a file, memory,
    the linear algebra)."""
    import numpy as np

    from taperarm.modal.banded_eig import EigenError

    return (TaperarmError, OSError, MemoryError, ArithmeticError, np.linalg.LinAlgError, EigenError)


def _dask(grid: Grid, chunks, client, system_json: str):
    from distributed import as_completed  # the optional extra, present once connect() succeeded

    def submit(c):
        fut = client.submit(evaluate_rows, grid.settings(), c, grid.design_names, system_json, pure=False)
        futures[fut] = c
        return fut

    futures: dict = {}
    it = iter(chunks)
    bound = IN_FLIGHT_PER_WORKER * max(1, sum(client.nthreads().values()))
    queue = as_completed([submit(c) for _, c in zip(range(bound), it)])
    for fut in queue:
        try:
            rows = fut.result()
        except _passed_through():
            raise
        except Exception as exc:  # noqa: BLE001 - a worker that cannot run the task: one line, not its traceback
            rows = ", ".join(str(r["row"]) for r in futures[fut])
            text = (str(exc).strip().splitlines() or [""])[0]
            raise TaperarmError(f"a Dask worker failed on rows {rows}: {type(exc).__name__}: {text} (do "
                                f"the cluster's workers run taperarm {taperarm.__version__}, as this process "
                                "does?)") from None
        del futures[fut]
        nxt = next(it, None)
        if nxt is not None:
            queue.add(submit(nxt))
        yield rows


def run_sweep(grid: Grid, out, workers: int | None = None, scheduler: str | None = None, chunk: int = 4,
              quiet: bool = False) -> SweepSummary:
    """Compute every row of ``grid`` missing from ``out`` and stream it there (see the module docstring).
    ``grid`` (a :class:`Grid`, e.g. :func:`taperarm.study.sweep.grid.load_grid`'s) is checked as a grid file is;
    ``workers`` (None: all cores) and ``chunk`` are integers >= 1, ``quiet`` a bool, ``scheduler`` a text."""
    if not isinstance(grid, Grid):
        raise TaperarmError(f"grid must be a Grid (taperarm.study.sweep.grid.load_grid), got {grid!r}")
    check_workers(workers)
    check_integer("chunk", chunk)
    check_flag("quiet", quiet)
    if scheduler is not None and not isinstance(scheduler, str):
        raise TaperarmError(f"scheduler must be tcp://HOST:PORT, got {scheduler!r}")
    grid = grid.checked()
    system = grid.base_system()
    grid.check_size(system)
    client = connect(scheduler) if scheduler else None
    try:
        store = ResultStore(out, grid, system)
    except BaseException:
        if client is not None:
            client.close()
        raise
    try:
        # rows of one design together: each worker builds a design's model once (sweep_row caches a few)
        todo = sorted((r for r in grid.rows() if r["row"] not in store.done),
                      key=lambda r: tuple(r[n] for n in grid.design_names))
        skipped = len(grid) - len(todo)
        if todo:  # the views drawn from fewer rows would be stale
            store.drop_views()
        chunks = list(_chunks(todo, chunk))
        # the rows are computed on the system as read here (its content is in the store's record)
        system_json = json.dumps(system_to_dict(system), sort_keys=True)
        if client is not None:
            results = _dask(grid, chunks, client, system_json)
        elif worker_count(workers) == 1 or len(chunks) <= 1:
            results = (evaluate_rows(grid.settings(), c, grid.design_names, system_json) for c in chunks)
        else:
            results = _local(grid, chunks, min(worker_count(workers), len(chunks)), system_json)
        infeasible = 0
        with Progress(len(todo), f"sweep {out}", quiet=quiet, every=max(1, len(todo) // 20)) as bar:
            for rows in results:
                for row in rows:
                    store.append(row)
                    infeasible += row["status"] != "ok"
                bar.advance(f"row {rows[-1]['row']}", len(rows))
        store.finish()
    finally:
        store.close()
        if client is not None:
            client.close()
    return SweepSummary(len(grid), skipped, len(todo), infeasible)
