"""CLI sub-commands.  Each module defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and
``run(args) -> int``; add the module name to ``COMMANDS`` to expose it as ``taperarm NAME``."""

COMMANDS = [
    "bench",
    "simulate",
    "table",
    "modal",
    "map",
    "converge",
    "calibrate",
    "sweep",
    "reproduce",
    "optimize",
    "identify",
    "compare",
]
