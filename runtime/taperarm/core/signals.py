"""The signals a taperarm process acts on, Ctrl-C (SIGINT) and SIGTERM: their handlers swapped and restored in
one place, for the command line (:func:`taperarm.cli.main` turns them into exceptions) and for the few steps
that must not be parted by them (:func:`deferred`: an output's rename and its journal entry, a report's
replacement)."""
from __future__ import annotations

import contextlib
import signal
import threading
from typing import Callable

#: the signals handled: Ctrl-C and SIGTERM
HANDLED = (signal.SIGINT, signal.SIGTERM)


def swap_handlers(handler: Callable) -> dict:
    """Install ``handler`` for each of :data:`HANDLED` and return the handlers it replaced, for
    :func:`restore_handlers`.  A handler set outside Python (``getsignal`` gives None) is left as it is, and
    nothing is swapped in a thread other than the main one, where handlers cannot be set."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {}
    for sig in HANDLED:
        current = signal.getsignal(sig)
        if current is not None:
            signal.signal(sig, handler)
            previous[sig] = current
    return previous


def restore_handlers(previous: dict) -> None:
    """Put back the handlers :func:`swap_handlers` replaced."""
    for sig, handler in previous.items():
        signal.signal(sig, handler)


@contextlib.contextmanager
def deferred():
    """Ctrl-C and SIGTERM held back for the block, then acted on as if they came at its end: for a few steps
    that must not be parted, as a rename and its journal entry.  Their handlers are swapped for one that notes
    the signal (a signal mask would not do: another thread of the process, a pool's or BLAS's, would take the
    signal and the main thread would still act on it at once).  In a thread other than the main one (where
    handlers cannot be set) the block runs as it is."""
    caught: list[int] = []
    previous = swap_handlers(lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        restore_handlers(previous)
        if caught:
            signal.raise_signal(caught[0])
