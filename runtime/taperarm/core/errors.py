"""The one exception type users see: a clear, one-line message naming the offending value."""


class TaperarmError(ValueError):
    """Bad input or an impossible request.  The CLI prints ``taperarm: <message>`` and exits 2."""


def counted(n: int, noun: str, many: str | None = None) -> str:
    """``n`` and ``noun`` in the number that fits a message: "1 link", "3 links", "1 joint angle"; ``many`` is the
    plural when it is not ``noun + "s"`` (``counted(2, "frequency", "frequencies")``)."""
    return f"{n} {noun if n == 1 else many or noun + 's'}"


def numbered(symbol: str, n: int, separator: str = ",") -> str:
    """The names ``symbol``1 to ``symbol``n as a message writes them: "q1" for one, "q1,q2" for two, "q1,...,q5"
    (``separator`` between them)."""
    if n <= 2:
        return separator.join(f"{symbol}{i}" for i in range(1, n + 1))
    return separator.join((f"{symbol}1", "...", f"{symbol}{n}"))


class Terminated(KeyboardInterrupt):
    """SIGTERM received by the command-line process (:func:`taperarm.cli.main` turns the signal into this
    exception).  A KeyboardInterrupt, so that every path that cleans up after Ctrl-C -- the temporary files of
    an atomic write, a report's staging folder, a sweep's pool -- cleans up after ``kill`` too; the CLI prints
    ``taperarm: terminated`` and exits 143."""
