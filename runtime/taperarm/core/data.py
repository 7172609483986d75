"""The package's data files (``taperarm/data/``): the system files, the pose and case catalogue, the study
configurations and the thesis's published tables, read through :mod:`importlib.resources` so they work from a
wheel as from a checkout."""
from __future__ import annotations

import tomllib
from importlib import resources
from importlib.abc import Traversable

PACKAGE = "taperarm.data"


def data_file(name: str) -> Traversable:
    """``taperarm/data/<name>`` (``name`` may contain ``/``)."""
    node = resources.files(PACKAGE)
    for part in name.split("/"):
        node = node.joinpath(part)
    return node


def read_toml(name: str) -> dict:
    """The parsed TOML file ``taperarm/data/<name>``."""
    return tomllib.loads(data_file(name).read_text())


def system_file_names() -> list[str]:
    """The shipped system names (``data/systems/<name>.toml``), sorted."""
    return sorted(p.name[:-5] for p in data_file("systems").iterdir() if p.name.endswith(".toml"))
