"""Systems: the packaged files carry the thesis values; every bad value is a one-line error naming it."""
import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from taperarm.core.errors import TaperarmError
from taperarm.model.system import load_system
from taperarm.cli import main
from taperarm.model.system import packaged_systems

DATA = json.loads((Path(__file__).parent / "data" / "thesis_modal_tables.json").read_text())
SYSTEMS_DIR = Path(__file__).parents[1] / "runtime" / "taperarm" / "data" / "systems"


def test_packaged_systems_listed():
    assert {"sy1", "sy2", "sy3"} <= set(packaged_systems())


def test_sy1_has_the_appendix_values():
    ref = DATA["sy1_appendix_values"]
    s = load_system("sy1")
    assert (s.E, s.rho) == (ref["E"], ref["rho"])
    assert (s.link1.length, s.link2.length) == (ref["l2"], ref["l3"])
    assert (s.link1.height_root, s.link1.height_tip) == tuple(ref["height_link1"])
    assert (s.link2.height_root, s.link2.height_tip) == tuple(ref["height_link2"])
    assert s.link1.width == s.link2.width == ref["width"]
    assert (s.elbow.mass, s.elbow.inertia, s.tip.mass, s.tip.inertia) == (ref["m2"], ref["ig2"], ref["m3"], ref["ig3"])
    assert (s.kmot2, s.kmot3) == (ref["kmot2"], ref["kmot3"])
    assert s.element_counts == (ref["ne2"], ref["ne3"])
    assert (s.rayleigh_alpha, s.rayleigh_beta) == (ref["rayleigh_alpha"], ref["rayleigh_beta"])
    assert (s.sensor_distance, s.newmark_gamma, s.dt) == (ref["dsensor"], ref["newmark_gamma"], ref["dt"])


def test_sy2_is_sy1_with_uniform_heights():
    s1, s2 = load_system("sy1"), load_system("sy2")
    ref = DATA["sy2_heights"]
    assert (s2.link1.height_root, s2.link1.height_tip) == tuple(ref["height_link1"])
    assert (s2.link2.height_root, s2.link2.height_tip) == tuple(ref["height_link2"])
    for attr in ("E", "rho", "kmot2", "kmot3", "elbow", "tip", "rayleigh_beta", "dt"):
        assert getattr(s1, attr) == getattr(s2, attr)
    assert s1.link1.length == s2.link1.length and s1.link2.length == s2.link2.length


def test_sy3_has_table_4_3_and_says_its_nominal_values():
    ref = DATA["sy3_table_4_3"]
    s = load_system("sy3")
    assert s.link1.width == ref["width"]
    assert (s.link1.height_root, s.link1.height_tip) == tuple(ref["height_link1"])
    assert (s.link2.height_root, s.link2.height_tip) == tuple(ref["height_link2"])
    assert [s.link1.length, s.link2.length] == ref["nominal_lengths"]
    assert s.tip.mass == 0.0
    assert "NOMINAL" in (SYSTEMS_DIR / "sy3.toml").read_text()


def test_section_is_linear_in_height():
    link = load_system("sy1").link1
    assert link.height(0) == link.height_root and math.isclose(link.height(link.length), link.height_tip)
    assert math.isclose(link.second_moment(0.2), link.height(0.2) * link.width**3 / 12)
    assert math.isclose(link.area(0.2), link.height(0.2) * link.width)


def test_load_by_path_equals_by_name():
    assert load_system(SYSTEMS_DIR / "sy1.toml").link2 == load_system("sy1").link2


def _write(tmp_path, mutate):
    data = tomllib.loads((SYSTEMS_DIR / "sy1.toml").read_text())
    mutate(data)
    lines = []
    for key in ("name", "description"):
        if key in data:
            lines.append(f"{key} = {json.dumps(data.pop(key))}")
    for key, value in list(data.items()):
        if not isinstance(value, dict):
            lines.append(f"{key} = {json.dumps(value)}")
            data.pop(key)
    for table, values in data.items():
        lines.append(f"[{table}]")
        for k, v in values.items():
            lines.append(f"{k} = {'nan' if isinstance(v, float) and math.isnan(v) else json.dumps(v)}")
    path = tmp_path / "arm.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


BAD = [
    ("link1.length", -0.4, lambda d: d["link1"].__setitem__("length", -0.4)),
    ("link2.height_tip", 0.0, lambda d: d["link2"].__setitem__("height_tip", 0.0)),
    ("link1.height_root", -0.01, lambda d: d["link1"].__setitem__("height_root", -0.01)),
    ("link1.width", 0.0, lambda d: d["link1"].__setitem__("width", 0.0)),
    ("link2.elements", 0, lambda d: d["link2"].__setitem__("elements", 0)),
    ("link1.elements", 2.5, lambda d: d["link1"].__setitem__("elements", 2.5)),
    ("material.E", -71e9, lambda d: d["material"].__setitem__("E", -71e9)),
    ("material.rho", "nan", lambda d: d["material"].__setitem__("rho", float("nan"))),
    ("material.poisson", 0.6, lambda d: d["material"].__setitem__("poisson", 0.6)),
    ("joints.kmot2", 0.0, lambda d: d["joints"].__setitem__("kmot2", 0.0)),
    ("tip.mass", -1.0, lambda d: d["tip"].__setitem__("mass", -1.0)),
    ("damping.rayleigh_beta", "'x'", lambda d: d["damping"].__setitem__("rayleigh_beta", "x")),
    ("newmark.dt", 0.0, lambda d: d["newmark"].__setitem__("dt", 0.0)),
    ("sensor.distance", 0.9, lambda d: d["sensor"].__setitem__("distance", 0.9)),
    ("link1.lenght", None, lambda d: d["link1"].__setitem__("lenght", 0.4)),
    ("joints.kmot3", None, lambda d: d["joints"].pop("kmot3")),
    ("[elbow]", None, lambda d: d.pop("elbow")),
    ("colour", None, lambda d: d.__setitem__("colour", "red")),
]


@pytest.mark.parametrize("key, value, mutate", BAD, ids=[b[0] for b in BAD])
def test_bad_system_file_names_key_and_value(tmp_path, key, value, mutate):
    path = _write(tmp_path, mutate)
    with pytest.raises(TaperarmError) as info:
        load_system(path)
    message = str(info.value)
    assert "\n" not in message
    assert key in message
    if value is not None:
        assert str(value) in message


def test_bad_system_file_cli_exit_2_one_line(tmp_path, capsys):
    path = _write(tmp_path, lambda d: d["link2"].__setitem__("height_tip", -0.04))
    assert main(["modal", "--system", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "link2.height_tip" in err and "-0.04" in err


def test_invalid_toml_and_missing_file(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("[material\nE = 1\n")
    with pytest.raises(TaperarmError, match="invalid TOML"):
        load_system(bad)
    with pytest.raises(TaperarmError, match="not found"):
        load_system(tmp_path / "missing.toml")
    with pytest.raises(TaperarmError, match="unknown system 'sy9'"):
        load_system("sy9")


def test_cli_process_exit_code_and_no_traceback(tmp_path):
    path = _write(tmp_path, lambda d: d["link1"].__setitem__("elements", 0))
    proc = subprocess.run([sys.executable, "-m", "taperarm.cli", "modal", "--system", str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "link1.elements" in proc.stderr


def test_numpy_numbers_are_numbers_of_a_system():
    """The values are checked by core.limits (a Python or numpy number, not a bool): a system built in Python
    from numpy values loads as its file does."""
    import numpy as np

    from taperarm.model.system import system_from_dict

    data = tomllib.loads((SYSTEMS_DIR / "sy1.toml").read_text())
    data["link1"] = {**data["link1"], "elements": np.int64(20), "length": np.float32(0.5)}
    data["joints"] = {**data["joints"], "kmot2": np.float64(16000.0)}
    s = system_from_dict(data)
    assert s.link1.elements == 20 and type(s.link1.elements) is int and s.link1.length == 0.5 and s.kmot2 == 16000.0
    for key, bad in (("length", np.bool_(True)), ("length", True), ("elements", True), ("elements", np.bool_(True)),
                     ("elements", 20.0)):
        with pytest.raises(TaperarmError, match=f"link1.{key} must be"):
            system_from_dict({**data, "link1": {**data["link1"], key: bad}})
