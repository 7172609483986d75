"""The docstring examples (``>>>``) of the package, run as doctests.

Discovery reads the sources under ``runtime/taperarm`` (a module without an example is not imported), so an
example added to any module is run here with no list to keep up to date.  Options: ``ELLIPSIS`` and
``NORMALIZE_WHITESPACE``; numpy 2 prints scalars as ``np.float64(...)`` (write ``float(x)`` or ``print(x)``).
While no module has an example the parametrised test is skipped (empty parameter set); the other tests check
that discovery sees every module of the package and that the runner fails on a wrong example.
"""
import doctest
import importlib
import importlib.util
import sys
from pathlib import Path

import pytest

import taperarm

PACKAGE = Path(taperarm.__file__).resolve().parent
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def module_name(path: Path, package: Path = PACKAGE) -> str:
    """``.../taperarm/transient/newmark.py`` -> ``taperarm.transient.newmark`` (a package: its ``__init__``)."""
    parts = path.relative_to(package.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules_with_examples(package: Path = PACKAGE) -> list[str]:
    return sorted(module_name(p, package) for p in package.rglob("*.py") if ">>>" in p.read_text(encoding="utf-8"))


def run_examples(module) -> doctest.TestResults:
    """(failed, attempted) of the module's examples; a failure's report goes to stdout (shown by pytest)."""
    return doctest.testmod(module, optionflags=FLAGS, report=True, verbose=False)


@pytest.mark.parametrize("name", modules_with_examples())
def test_docstring_examples(name):
    failed, attempted = run_examples(importlib.import_module(name))
    assert attempted > 0, f"{name} has '>>>' outside any docstring doctest finds: the example is not run"
    assert failed == 0, f"{failed} of {attempted} examples of {name} failed (see the captured stdout)"


def test_discovery_names_every_module_of_the_package():
    """Every source file maps to the module name Python imports it by (checked without importing the leaves)."""
    files = sorted(PACKAGE.rglob("*.py"))
    names = {module_name(p) for p in files}
    assert {"taperarm", "taperarm.cli", "taperarm.transient.newmark", "taperarm.optimal.shooting"} <= names
    assert len(names) == len(files)
    for p in files:
        if p.name == "__init__.py":
            spec = importlib.util.find_spec(module_name(p))
            assert spec is not None and Path(spec.origin).resolve() == p, p


def test_the_runner_fails_on_a_wrong_example_and_passes_a_right_one(tmp_path, monkeypatch):
    pkg = tmp_path / "fakepkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "plain.py").write_text("def f():\n    return 1\n")
    (pkg / "good.py").write_text('def f():\n    """\n    >>> f() + 1\n    2\n    """\n    return 1\n')
    (pkg / "bad.py").write_text('def f():\n    """\n    >>> f()\n    3\n    """\n    return 1\n')
    assert modules_with_examples(pkg) == ["fakepkg.bad", "fakepkg.good"]
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        assert run_examples(importlib.import_module("fakepkg.good")) == (0, 1)
        assert run_examples(importlib.import_module("fakepkg.bad")) == (1, 1)
    finally:
        for name in [m for m in sys.modules if m == "fakepkg" or m.startswith("fakepkg.")]:
            del sys.modules[name]
