"""The ``taperarm`` command line.  Sub-commands live in :mod:`taperarm.commands`.

Every user error (:class:`taperarm.core.errors.TaperarmError`, ``ValueError`` from argument parsing) is a
single line on stderr and exit code 2; never a traceback.  Exit codes (docs/limits-and-errors.md): 0 done,
1 a run that could not finish (a file that cannot be written, a numerical failure, items that failed),
2 bad input, 130 interrupted (Ctrl-C), 141 the reader of the output went away (``| head``).
"""
from __future__ import annotations

import argparse
import importlib
import os
import re
import sys

from taperarm import __version__
from taperarm.commands import COMMANDS
from taperarm.commands._common import option_message
from taperarm.core.errors import TaperarmError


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


def main(argv: list[str] | None = None) -> int:
    import warnings  # noqa: PLC0415 - start-up path: stdlib only when the CLI runs

    # overflow and the like are caught by the checks of non-finite results (taperarm.core.limits.check_finite)
    warnings.filterwarnings("ignore", category=RuntimeWarning, message="(overflow|invalid value|divide by zero)")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = int(args._run(args) or 0)
        sys.stdout.flush()
        return code
    except TaperarmError as exc:
        print(f"taperarm: {option_message(exc, args)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("taperarm: interrupted", file=sys.stderr)
        return 130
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
