"""A progress display on stderr: a redrawn bar on a terminal, one line per step otherwise (logs, CI)."""
from __future__ import annotations

import sys
import time


class Progress:
    """``with Progress(total, "sweep") as p: ... p.advance("row 3")``.  ``quiet`` prints nothing."""

    def __init__(self, total: int, label: str = "", stream=None, quiet: bool = False, every: int = 1):
        self.total = max(int(total), 0)
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.quiet = quiet
        self.every = max(int(every), 1)
        self.done = 0
        self.t0 = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if not self.quiet and self.tty:
            self.stream.write("\n")
            self.stream.flush()
        return False

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def advance(self, what: str = "", count: int = 1) -> None:
        self.done += count
        if self.quiet:
            return
        if not self.tty and self.done % self.every and self.done != self.total:
            return
        elapsed = self.elapsed()
        frac = self.done / self.total if self.total else 1.0
        eta = elapsed / frac - elapsed if frac > 0 else float("nan")
        head = f"{self.label}: " if self.label else ""
        text = f"{head}{self.done}/{self.total} {elapsed:6.1f} s (eta {eta:5.1f} s) {what}"
        if self.tty:
            width = 24
            bar = "#" * int(round(width * frac))
            self.stream.write(f"\r[{bar:<{width}}] {text[:100]:<100}")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
