"""The per-link system file layout ([[links]]): it loads to the same System as the two-link tables, and its
errors name the keys as written."""
import subprocess
import sys
import tomllib
from dataclasses import replace

import pytest

from taperarm import TaperarmError, build_model, load_system
from taperarm.core.data import data_file
from taperarm.modal import natural_frequencies

ARM3 = """
name = "arm3"
description = "a three-link arm"

[material]
E = 71.0e9
rho = 2700.0

[[links]]
length = 0.40
height_root = 0.090
height_tip = 0.060
width = 0.006
elements = 20
joint_stiffness = 16000.0

[[links]]
length = 0.35
height_root = 0.060
height_tip = 0.040
width_root = 0.008
width_tip = 0.005
elements = 20
joint_stiffness = 12000.0
motor_mass = 2.0
motor_inertia = 0.008

[[links]]
length = 0.30
height_root = 0.040
height_tip = 0.030
width = 0.005
elements = 10
joint_stiffness = 8000.0
motor_mass = 1.0
motor_inertia = 0.002

[tip]
mass = 0.25
inertia = 5.0e-5

[sensor]
distance = 0.05

[damping]
rayleigh_alpha = 0.0
rayleigh_beta = 0.00038

[newmark]
gamma = 0.005
dt = 0.0025
"""


def _toml_value(v):
    return f'"{v}"' if isinstance(v, str) else repr(v)


def links_form(name: str) -> str:
    """The packaged system ``name`` rewritten in the per-link layout (a transcription, by key)."""
    d = tomllib.loads(data_file(f"systems/{name}.toml").read_text())
    link1 = dict(d["link1"], joint_stiffness=d["joints"]["kmot2"])
    link2 = dict(d["link2"], joint_stiffness=d["joints"]["kmot3"], motor_mass=d["elbow"]["mass"],
                 motor_inertia=d["elbow"]["inertia"])
    lines = [f'name = "{d["name"]}"', f'description = "{d["description"]}"']
    for table in ("material", "tip", "sensor", "damping", "newmark"):
        lines += [f"[{table}]", *(f"{k} = {_toml_value(v)}" for k, v in d[table].items())]
    for link in (link1, link2):
        lines += ["[[links]]", *(f"{k} = {_toml_value(v)}" for k, v in link.items())]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("name", ["sy1", "sy2", "sy3"])
def test_the_shipped_systems_load_identically_from_the_links_layout(tmp_path, name):
    path = tmp_path / f"{name}_links.toml"
    path.write_text(links_form(name))
    a, b = load_system(name), load_system(str(path))
    assert replace(b, source=a.source) == a
    ma, mb = build_model(a, model="exact"), build_model(b, model="exact")
    for pose in ((0.0, 0.0), (0.785, 1.571)):
        assert (natural_frequencies(ma, *pose) == natural_frequencies(mb, *pose)).all()  # bit-identical


def _edited(tmp_path, old: str, new: str, text: str = ARM3):
    assert old in text
    path = tmp_path / "arm.toml"
    path.write_text(text.replace(old, new, 1))
    return str(path)


def _two_links(text: str = ARM3) -> str:
    """ARM3 without its third link, and with one width for link 2."""
    head, third = text.split("[[links]]\nlength = 0.30")
    third_rest = third.split("[tip]", 1)[1]
    return (head + "[tip]" + third_rest).replace("width_root = 0.008\nwidth_tip = 0.005", "width = 0.006")


@pytest.mark.parametrize("old, new, message", [
    ("height_tip = 0.040", "height_tip = -0.04", "links[2].height_tip must be > 0, got -0.04"),
    ("elements = 20\njoint_stiffness = 16000.0", "elements = 0\njoint_stiffness = 16000.0",
     "links[1].elements must be an integer >= 1, got 0"),
    ("joint_stiffness = 12000.0", "joint_stiffness = 0.0", "links[2].joint_stiffness must be > 0, got 0.0"),
    ("joint_stiffness = 12000.0", "joint_stiffness = 12000.0\ncolour = 1",
     "unknown key links[2].colour"),
    ("joint_stiffness = 16000.0", "joint_stiffness = 16000.0\nmotor_mass = 1.0",
     "links[1].motor_mass/motor_inertia: the first joint's motor sits on the ground"),
    ("joint_stiffness = 12000.0", "", "missing key links[2].joint_stiffness"),
    ("distance = 0.05", "distance = 0.5", "sensor.distance must be < links[2].length = 0.35, got 0.5"),
    ("[tip]\nmass = 0.25", "[tip]\nmass = -0.25", "tip.mass must be >= 0, got -0.25"),
])
def test_bad_links_files_name_the_key_as_written(tmp_path, old, new, message):
    path = _edited(tmp_path, old, new, _two_links())
    with pytest.raises(TaperarmError) as err:
        load_system(path)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_the_issues_three_link_file_loads_every_link_and_joint(tmp_path):
    path = tmp_path / "arm3.toml"
    path.write_text(ARM3)
    system = load_system(str(path))
    assert system.n_links == 3 and system.element_counts == (20, 20, 10)
    assert system.joint_stiffnesses == (16000.0, 12000.0, 8000.0)
    assert [(link.motor_mass, link.motor_inertia) for link in system.links] == [(0.0, 0.0), (2.0, 0.008), (1.0, 0.002)]
    assert (system.links[1].width, system.links[1].width_tip) == (0.008, 0.005)
    with pytest.raises(TaperarmError, match="kmot2 is built for two-link arms only; this arm has 3 links"):
        system.kmot2


def test_a_link_tapering_in_width_loads_with_both_widths(tmp_path):
    text = _two_links().replace("width = 0.006\nelements = 20\njoint_stiffness = 12000.0",
                                "width_root = 0.008\nwidth_tip = 0.005\nelements = 20\njoint_stiffness = 12000.0")
    path = tmp_path / "w.toml"
    path.write_text(text)
    link2 = load_system(str(path)).link2
    assert (link2.width, link2.width_tip, link2.tapers_in_width) == (0.008, 0.005, True)


def test_equal_root_and_tip_widths_are_one_width(tmp_path):
    text = _two_links().replace("width = 0.006\nelements = 20\njoint_stiffness = 12000.0",
                                "width_root = 0.006\nwidth_tip = 0.006\nelements = 20\njoint_stiffness = 12000.0")
    a, b = (tmp_path / "a.toml", tmp_path / "b.toml")
    a.write_text(_two_links())
    b.write_text(text)
    assert replace(load_system(str(b)), source="") == replace(load_system(str(a)), source="")


def test_a_two_link_file_in_the_links_layout_runs_the_cli(tmp_path):
    path = tmp_path / "arm2.toml"
    path.write_text(_two_links())
    proc = subprocess.run([sys.executable, "-m", "taperarm.cli", "modal", "--system", str(path), "--json"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    system = load_system(str(path))
    assert (system.kmot2, system.kmot3, system.elbow.mass, system.elbow.inertia) == (16000.0, 12000.0, 2.0, 0.008)
    assert system.poisson == 0.33  # informational, defaulted when a per-link file leaves it out
