"""The package's pools, the one place they are made.

* Local process pools for reproduce and sweep: forked workers (they inherit the imported modules) with
  single-threaded BLAS (they run side by side), which leave Ctrl-C to the main process -- it stops them, so an
  interrupt is one line, not a traceback from every worker.  A worker dies of SIGTERM (the main process's
  handler of it is not inherited) and, on Linux, when the process that made the pool ends, however it ends
  (``kill -9`` too): a worker never outlives its sweep, idle and holding the terminal's pipes.
  :func:`worker_count` resolves ``workers`` (None: all cores); :func:`executor` is a concurrent.futures pool
  (:class:`Inline` for one worker: each task runs at submission, in this process); :func:`task_pool` a
  multiprocessing.Pool (terminated at once by ``terminate()``); :func:`stop` ends an executor without waiting
  for its running tasks.
* Threads for the independent parts of one computation (:func:`thread_map`: the converged scheme's three runs
  of a move), which overlap because the compiled step loops release the GIL.  A process of a pool above runs
  them one after the other: its siblings already use every core.
"""
from __future__ import annotations

import concurrent.futures as cf
import ctypes
import multiprocessing
import os
import queue
import signal
import sys
import threading
from typing import Callable, Sequence

#: this process's thread pool, by process id (a forked child makes its own), and whether this process is a worker
#: of a process pool (then :func:`thread_map` is serial)
_THREADS: dict[int, "_Threads"] = {}
_IN_POOL_WORKER = False
_THREAD_PREFIX = "taperarm-thread"


def worker_count(workers: int | None) -> int:
    """``workers``, or all cores when None (at least 1)."""
    return workers or os.cpu_count() or 1


def fork_context():
    """The fork start method where there is one (else None: the default).  BLAS is single-threaded in the workers
    as in this process: ``import taperarm`` sets the variables before numpy is imported, and workers inherit them."""
    return multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None


#: prctl's option that sends a signal to this process when its parent ends (linux/prctl.h)
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int | None) -> None:
    """Have SIGKILL sent to this process when its parent ends (Linux; elsewhere nothing), and end at once if
    the parent ``parent`` (a process id) has ended already.  Linux sends it when the parent's thread that made
    the worker ends: the pools here are made and fed by the thread that waits for their results."""
    if not sys.platform.startswith("linux"):
        return
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        return
    if parent is not None and os.getppid() != parent:
        os._exit(1)


def quiet_worker(parent: int | None = None) -> None:
    """Pool initializer: SIGINT is ignored in the worker (the main process handles it), SIGTERM ends it (not the
    CLI's handler, which turns it into an exception in the main process), the worker ends with the process
    ``parent`` that made the pool (:func:`_die_with_parent`); :func:`thread_map` runs serially there."""
    global _IN_POOL_WORKER
    _IN_POOL_WORKER = True
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent(parent)


class _Threads:
    """Daemon worker threads with a concurrent.futures interface (``submit``).  Not a ThreadPoolExecutor: the
    interpreter joins those at exit, so after Ctrl-C the process would wait for every queued run to finish; a
    daemon thread ends with the process."""

    def __init__(self, count: int):
        self._tasks = queue.SimpleQueue()
        for i in range(count):
            threading.Thread(target=self._work, name=f"{_THREAD_PREFIX}-{i}", daemon=True).start()

    def _work(self) -> None:
        while True:
            future, fn, args = self._tasks.get()
            if future.set_running_or_notify_cancel():
                try:
                    future.set_result(fn(*args))
                except BaseException as exc:  # noqa: BLE001 - re-raised by future.result()
                    future.set_exception(exc)

    def submit(self, fn: Callable, *args) -> cf.Future:
        future = cf.Future()
        self._tasks.put((future, fn, args))
        return future


def thread_map(fn: Callable, calls: Sequence[tuple]) -> list:
    """``[fn(*args) for args in calls]``, on this process's threads (one per core) when there are several cores
    and this is not a process-pool worker.  The calls must be independent and must not share mutable state
    (each result is then the same as in the serial order); pass the longest first, since they start in order.
    A call made from one of these threads runs serially (a task waiting for tasks queued behind it on the same
    threads would never finish).  On an error or Ctrl-C the calls not yet started are dropped."""
    threads = min(len(calls), os.cpu_count() or 1)
    if _IN_POOL_WORKER or threads <= 1 or threading.current_thread().name.startswith(_THREAD_PREFIX):
        return [fn(*args) for args in calls]
    pool = _THREADS.get(os.getpid())
    if pool is None:
        pool = _THREADS[os.getpid()] = _Threads(os.cpu_count() or 1)
    futures = [pool.submit(fn, *args) for args in calls]
    try:
        return [f.result() for f in futures]
    except BaseException:
        for f in futures:
            f.cancel()
        raise


class Inline:
    """The executor interface, running each task at submission (one worker)."""

    def submit(self, fn, *args):
        fut = cf.Future()
        try:
            fut.set_result(fn(*args))
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # noqa: BLE001 - re-raised by fut.result()
            fut.set_exception(exc)
        return fut

    def shutdown(self, *a, **k):
        pass


def executor(workers: int):
    """A concurrent.futures process pool of ``workers`` quiet workers (:class:`Inline` for one)."""
    if workers <= 1:
        return Inline()
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=fork_context(), initializer=quiet_worker,
                                  initargs=(os.getpid(),))


def task_pool(workers: int):
    """A multiprocessing.Pool of ``workers`` (at least 1) quiet workers: ``terminate()`` ends it at once."""
    return (fork_context() or multiprocessing).Pool(processes=max(1, workers), initializer=quiet_worker,
                                                    initargs=(os.getpid(),))


def stop(pool) -> None:
    """End an executor at once: its running tasks are not waited for (after Ctrl-C or an error)."""
    if isinstance(pool, Inline):
        return
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
