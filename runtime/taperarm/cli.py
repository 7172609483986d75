"""The ``taperarm`` command line.  Sub-commands live in :mod:`taperarm.commands`.

Every user error (:class:`taperarm.core.errors.TaperarmError`, ``ValueError`` from argument parsing) is a
single line on stderr and exit code 2; never a traceback.  Exit codes (docs/limits-and-errors.md): 0 done,
1 a run that could not finish (a file that cannot be written, a numerical failure, items that failed),
2 bad input, 130 interrupted (Ctrl-C), 141 the reader of the output went away (``| head``), 143 terminated
(SIGTERM: raised as :class:`taperarm.core.errors.Terminated`, so the same clean-up as after Ctrl-C runs).

Only the standard library and the light package modules are imported at module level: the sub-commands (numpy,
the model) are imported inside :func:`main`, where an interrupt during the imports is the one-line message too.
"""
from __future__ import annotations

import argparse
import importlib
import os
import re
import signal
import sys

from taperarm import __version__
from taperarm.commands import COMMANDS
from taperarm.core import signals
from taperarm.core.errors import TaperarmError, Terminated


#: what argparse must read as a value, not an option: a negative number or a comma/colon list starting with one
#: (``--pose -123,90``, ``--move -90,45``, ``--bounds`` not affected: it starts with a name)
_NEGATIVE = re.compile(r"^-(\d|\.\d|inf|nan)[\w.,:+\-]*$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self._negative_number_matcher = _NEGATIVE

    def error(self, message):  # argparse's own errors: one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="taperarm", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        module = importlib.import_module(f"taperarm.commands.{name}")
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def _numerical_errors() -> tuple:
    """Exceptions of the linear algebra that absurd inputs (E = 1e300, rho = 1e-300) end in."""
    # imported here: keeps numpy and the model off the CLI start-up path (needed only after a failure)
    import numpy as np

    from taperarm.modal.banded_eig import EigenError

    return (np.linalg.LinAlgError, EigenError, FloatingPointError, OverflowError)


def _silence_stdout() -> None:
    """After a broken pipe: point stdout at /dev/null so the interpreter's final flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


#: the process that installed the handlers below, and the signals (SIGINT, SIGTERM) it received during the command
_HANDLER_PID = 0
_RECEIVED: list[int] = []


def _on_signal(signum, frame):
    """The CLI process's handler of SIGINT and SIGTERM: note the signal, raise KeyboardInterrupt (SIGINT) or
    :class:`Terminated` (SIGTERM).  A forked child that still has the handler (a pool worker before its
    initializer ran) acts as it would without it."""
    if os.getpid() != _HANDLER_PID:
        if signum == signal.SIGINT:
            signal.default_int_handler(signum, frame)
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)
        return
    _RECEIVED.append(signum)
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def _install_handlers() -> dict:
    """Install :func:`_on_signal` for SIGINT and SIGTERM; the previous handlers (none where they cannot be set:
    a thread other than the main one)."""
    global _HANDLER_PID
    _RECEIVED.clear()
    _HANDLER_PID = os.getpid()
    return signals.swap_handlers(_on_signal)


def _raise_if_signalled() -> None:
    """Raise the exception of the first signal received during the command, if any: a library that turned it
    into an error or a result of its own (CasADi turns the KeyboardInterrupt raised in a callback of IPOPT into
    a failed solve) must not make an interrupt look like bad input, or like a run that finished."""
    if _RECEIVED:
        raise Terminated() if _RECEIVED[0] == signal.SIGTERM else KeyboardInterrupt()


def main(argv: list[str] | None = None) -> int:
    previous = _install_handlers()
    try:
        return _main(argv)
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM, also during the imports and the parsing
        terminated = isinstance(exc, Terminated)
        print(f"taperarm: {'terminated' if terminated else 'interrupted'}", file=sys.stderr)
        return 143 if terminated else 130
    finally:
        signals.restore_handlers(previous)


def _main(argv: list[str] | None) -> int:
    import warnings  # noqa: PLC0415 - start-up path: stdlib only when the CLI runs

    from taperarm.commands._common import option_message

    # overflow and the like are caught by the checks of non-finite results (taperarm.core.limits.check_finite)
    warnings.filterwarnings("ignore", category=RuntimeWarning, message="(overflow|invalid value|divide by zero)")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        try:
            code = int(args._run(args) or 0)
        except Exception:
            _raise_if_signalled()
            raise
        _raise_if_signalled()
        sys.stdout.flush()
        return code
    except TaperarmError as exc:
        print(f"taperarm: {option_message(exc, args)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        _silence_stdout()
        return 141
    except MemoryError:
        print("taperarm: out of memory (see docs/limits-and-errors.md for the size limits)", file=sys.stderr)
        return 1
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"taperarm: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except _numerical_errors() as exc:
        text = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        print(f"taperarm: numerical failure ({text}): the system's values are outside what the model can "
              "solve (check E, rho, the stiffnesses and the element counts)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
