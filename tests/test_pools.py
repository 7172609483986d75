"""The thread map of taperarm.core.pools: the results of the serial order, serial where threads would oversubscribe
or deadlock, and the converged scheme's three runs on it give the numbers of one run after the other."""
import os
import threading

import numpy as np
import pytest

import taperarm.core.pools as pools
from taperarm.model.arm import build_model
from taperarm.transient.simulation import simulate


def _where(i):
    return i, threading.current_thread().name


def test_results_in_the_order_of_the_calls():
    out = pools.thread_map(_where, [(i,) for i in range(7)])
    assert [i for i, _ in out] == list(range(7))


def test_serial_in_a_process_pool_worker(monkeypatch):
    monkeypatch.setattr(pools, "_IN_POOL_WORKER", True)
    main = threading.current_thread().name
    assert {name for _, name in pools.thread_map(_where, [(i,) for i in range(4)])} == {main}


def test_a_nested_map_runs_serially_instead_of_waiting_forever():
    def outer(i):
        return pools.thread_map(_where, [(i,), (i + 10,)])

    out = pools.thread_map(outer, [(i,) for i in range(4)])  # more tasks than threads, each mapping again
    for i, inner in enumerate(out):
        assert [j for j, _ in inner] == [i, i + 10]
        assert len({name for _, name in inner}) == 1  # on the outer task's own thread


def test_an_error_in_a_call_reaches_the_caller():
    def fail(i):
        if i == 2:
            raise ValueError("call 2")
        return i

    with pytest.raises(ValueError, match="call 2"):
        pools.thread_map(fail, [(i,) for i in range(4)])


def test_threaded_runs_give_the_serial_numbers(monkeypatch):
    """The converged scheme's three runs on threads and one after the other: the same RMS, estimate and record to
    the bit (with the geometric stiffening, whose fixed-point iteration runs in every step)."""
    arm = build_model("sy1", model="stepped", elements=(4, 8))
    kw = dict(case="FR", k=2, tm=1.0, tres=0.5)
    threaded = simulate("sy1", arm=arm, **kw)
    if (os.cpu_count() or 1) > 1:
        assert os.getpid() in pools._THREADS  # the runs did go on threads
    monkeypatch.setattr(pools, "_IN_POOL_WORKER", True)
    serial = simulate("sy1", arm=arm, **kw)
    assert threaded.rms_residual == serial.rms_residual
    assert threaded.time_error_estimate == serial.time_error_estimate
    assert np.array_equal(threaded.signal, serial.signal)


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: thread_map is serial")
def test_the_threads_do_not_hold_the_process_at_exit():
    """Daemon threads: after Ctrl-C the process ends without waiting for the runs still queued or running (the
    interpreter joins a ThreadPoolExecutor's threads at exit)."""
    pools.thread_map(_where, [(0,), (1,)])
    ours = [t for t in threading.enumerate() if t.name.startswith(pools._THREAD_PREFIX)]
    assert ours and all(t.daemon for t in ours)
