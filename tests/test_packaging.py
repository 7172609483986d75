"""The built distributions hold the whole runtime.

`make setup` installs editable (the whole folder is mapped), so a module or data file left out of the
package configuration would only break a `pip install .`; this builds the sdist and, from it, the wheel
(as `python -m build` does) and compares the wheel with the source tree.  It builds from a copy without
the *.egg-info folders: setuptools adds every file listed in an existing SOURCES.txt to the sdist, and
then to the wheel, so a checkout that was built before would hide what a fresh clone lacks.  .ci/smoke_wheel.sh then runs
the commands from the installed distributions.
"""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import taperarm
import taperarm.cli as cli

ROOT = Path(__file__).resolve().parents[1]
#: source folder -> its place in the wheel (pyproject.toml's package-dir)
PACKAGE_DIRS = {ROOT / "runtime" / "taperarm": "taperarm", ROOT / "generated": "taperarm/_generated"}
#: not part of a fresh clone: build and install artefacts (and the git database)
ARTEFACTS = shutil.ignore_patterns(".git", ".venv", "*.egg-info", "build", "dist", "reproduce", "__pycache__", "*.so")
#: what the runtime imports or reads: modules, TOML, C sources, and what `make derive` writes
SUFFIXES = {".py", ".toml", ".c", ".h", ".json", ".casadi", ".md"}


def _source_files() -> set[str]:
    return {f"{dest}/{p.relative_to(src).as_posix()}"
            for src, dest in PACKAGE_DIRS.items() for p in src.rglob("*")
            if p.is_file() and p.suffix in SUFFIXES and "__pycache__" not in p.parts}


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("packaging")
    src, out = tmp / "src", tmp / "dist"
    shutil.copytree(ROOT, src, ignore=ARTEFACTS)
    # --no-isolation: the dev extra has build and setuptools, so nothing is downloaded (a few seconds)
    done = subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(out), str(src)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    (whl,) = out.glob("*.whl")
    return whl


def test_wheel_holds_every_runtime_file(wheel):
    with zipfile.ZipFile(wheel) as z:
        packed = {n for n in z.namelist() if n.startswith("taperarm/") and Path(n).suffix in SUFFIXES}
    source = _source_files()
    assert sorted(source - packed) == [], "missing from the wheel: check pyproject.toml's package-data / setup.py"
    assert sorted(packed - source) == [], "in the wheel but not in the source tree"


def test_wheel_metadata(wheel):
    assert wheel.name.startswith(f"taperarm-{taperarm.__version__}-")
    with zipfile.ZipFile(wheel) as z:
        info = f"taperarm-{taperarm.__version__}.dist-info"
        metadata = z.read(f"{info}/METADATA").decode()
        assert "License-Expression: MIT" in metadata
        assert f"{info}/licenses/LICENSE" in z.namelist()
        assert "taperarm = taperarm.cli:main" in z.read(f"{info}/entry_points.txt").decode()
        for extra in ("sweep", "dev"):
            assert f"Provides-Extra: {extra}" in metadata


def test_version_option(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"taperarm {taperarm.__version__}"
