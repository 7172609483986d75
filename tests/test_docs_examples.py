"""The Python examples of the docs and the README name the API as it is: every ```python block compiles, its
imports import, and every ``alias.name`` it uses on an imported module exists (a moved or renamed function fails
here, not in a user's hands).  The examples are not run: they call the optimiser and use placeholders."""
import ast
import importlib
import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
BLOCK = re.compile(r"```python\n(.*?)```", re.S)


def _blocks():
    for page in PAGES:
        for i, code in enumerate(BLOCK.findall(page.read_text())):
            yield pytest.param(code, id=f"{page.relative_to(ROOT)}#{i + 1}")


def test_the_docs_have_python_examples():
    assert len(list(_blocks())) >= 5


@pytest.mark.parametrize("code", list(_blocks()))
def test_example_names_exist(code):
    tree = ast.parse(code)
    modules = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                mod = importlib.import_module(a.name)
                modules[a.asname or a.name.split(".")[0]] = mod if a.asname else importlib.import_module(
                    a.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom):
            mod = importlib.import_module(node.module)
            for a in node.names:
                assert hasattr(mod, a.name) or importlib.util.find_spec(f"{node.module}.{a.name}"), \
                    f"{node.module} has no {a.name}"
                value = getattr(mod, a.name, None)
                if value is None:
                    value = importlib.import_module(f"{node.module}.{a.name}")
                if isinstance(value, type(ast)):
                    modules[a.asname or a.name] = value
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in modules:
            assert hasattr(modules[node.value.id], node.attr), f"{node.value.id}.{node.attr} does not exist"


SHELL_BLOCK = re.compile(r"```(?:bash|sh|console|shell)\n(.*?)```", re.S)


def _commands():
    for page in PAGES:
        for code in SHELL_BLOCK.findall(page.read_text()):
            for line in code.replace("\\\n", " ").splitlines():
                line = line.strip().removeprefix("$ ")
                if line.startswith("taperarm ") and "[" not in line and "..." not in line:  # not a synopsis
                    yield pytest.param(line, id=f"{page.relative_to(ROOT)}: {line[:60]}")


def test_the_docs_have_command_examples():
    assert len(list(_commands())) >= 15


@pytest.mark.parametrize("line", list(_commands()))
def test_command_example_parses(line):
    """Every ``taperarm ...`` line of a shell block parses with the CLI's own parser (flags and choices exist)."""
    import shlex

    from taperarm.cli import build_parser

    argv = shlex.split(line.split(" #")[0].split(" > ")[0].split(" | ")[0])[1:]
    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:
        raise AssertionError(f"the CLI refuses: {line}") from exc
