"""Local process pools for reproduce and sweep: forked workers (they inherit the imported modules) with
single-threaded BLAS (they run side by side), which leave Ctrl-C to the main process -- it stops them, so an
interrupt is one line, not a traceback from every worker."""
from __future__ import annotations

import multiprocessing
import os
import signal
import concurrent.futures as cf


def fork_context():
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    return multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None


def quiet_worker() -> None:
    """Pool initializer: SIGINT is ignored in the worker (the main process handles it)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def executor(workers: int):
    """A concurrent.futures process pool of ``workers`` quiet workers."""

    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=fork_context(), initializer=quiet_worker)


def stop(pool) -> None:
    """End a ProcessPoolExecutor at once: its running tasks are not waited for (after Ctrl-C or an error)."""
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
