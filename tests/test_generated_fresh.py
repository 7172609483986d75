"""generated/ must be what `make derive` produces from the current derive/ sources."""
import json
from pathlib import Path

import casadi

from derive import codegen

ROOT = Path(__file__).resolve().parents[1]
GEN = ROOT / "generated"


def test_manifest_matches_derive_sources():
    manifest = json.loads((GEN / "manifest.json").read_text())
    assert manifest["derive_source_sha256"] == codegen.source_hash(ROOT / "derive"), \
        "generated/ is stale: run `make derive`"
    assert manifest["casadi_version"] == casadi.__version__


def test_regeneration_is_byte_identical(tmp_path):
    import subprocess
    import sys
    subprocess.run([sys.executable, "-m", "derive", str(tmp_path)], cwd=ROOT, check=True, capture_output=True)
    produced = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    committed = {p.name: p.read_bytes() for p in GEN.iterdir() if p.is_file() and p.name in produced}
    assert sorted(produced) == sorted(committed)
    for name in produced:
        assert produced[name] == committed[name], f"generated/{name} is stale: run `make derive`"
