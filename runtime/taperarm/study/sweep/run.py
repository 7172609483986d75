"""Running a sweep: rows not yet in the results file, on a local process pool (default), in this process
(``workers=1``), or on a Dask cluster (``scheduler="tcp://host:port"``, needs ``dask[distributed]``).

Rows go out in chunks (one task each, :func:`taperarm.study.sweep.row.evaluate_rows`) with a bounded number in
flight, and every finished row is written at once (:mod:`taperarm.study.sweep.store`).  A row whose move is
infeasible (e.g. k too large for tm) is a finished row with its reason in ``status``, not a failure.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
import concurrent.futures as cf

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_workers
from taperarm.core.pools import executor, stop, worker_count
from taperarm.core.progress import Progress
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


def _local(grid: Grid, chunks, workers: int):
    pool = executor(workers)
    try:
        pending = set()
        it = iter(chunks)
        for chunk in it:
            pending.add(pool.submit(evaluate_rows, grid.settings(), chunk, grid.design_names))
            if len(pending) >= 4 * workers:
                break
        while pending:
            done, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                yield fut.result()
                nxt = next(it, None)
                if nxt is not None:
                    pending.add(pool.submit(evaluate_rows, grid.settings(), nxt, grid.design_names))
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


def _dask(grid: Grid, chunks, client):
    from distributed import as_completed  # the optional extra, present once connect() succeeded

    futures = [client.submit(evaluate_rows, grid.settings(), c, grid.design_names, pure=False) for c in chunks]
    for fut in as_completed(futures):
        yield fut.result()


def run_sweep(grid: Grid, out, workers: int | None = None, scheduler: str | None = None, chunk: int = 4,
              quiet: bool = False) -> SweepSummary:
    """Compute every row of ``grid`` missing from ``out`` and stream it there (see the module docstring)."""
    check_workers(workers)
    if chunk < 1:
        raise TaperarmError(f"chunk must be >= 1, got {chunk}")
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
        chunks = list(_chunks(todo, chunk))
        if client is not None:
            results = _dask(grid, chunks, client)
        elif worker_count(workers) == 1 or len(chunks) <= 1:
            results = (evaluate_rows(grid.settings(), c, grid.design_names) for c in chunks)
        else:
            results = _local(grid, chunks, min(worker_count(workers), len(chunks)))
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
