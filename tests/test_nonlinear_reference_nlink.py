"""The independent N-link Exudyn reference (validation/exudyn_nlink.py) on cheap settings (a few seconds).

It must be the two-link reference (validation/exudyn_arm.py) for a two-link file, its joints must behave as
joints, and on the three-link test arm (runtime/taperarm/data/systems/arm3.toml) it must reproduce its own recorded convergence
(validation/results_nlink.json, ``python -m validation.nlink_study all``).
"""
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("exudyn")

from taperarm import load_system  # noqa: E402
from validation import exudyn_arm as ea  # noqa: E402
from validation import exudyn_nlink as en  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ARM3 = ROOT / "runtime" / "taperarm" / "data" / "systems" / "arm3.toml"  # the packaged example
RESULTS = json.loads((ROOT / "validation" / "results_nlink.json").read_text())

#: sy1 (runtime/taperarm/data/systems/sy1.toml) in the per-link form; {link2} is replaced by link 2's entries
SY1_LINKS = """\
name = "sy1"
[material]
E = 71.0e9
rho = 2700.0
[[links]]
length = 0.4635
height_root = 0.100
height_tip = 0.060
width = 0.006
elements = 20
joint_stiffness = 16000.0
{link2}
[tip]
mass = 0.4002648
inertia = 0.0000938
[sensor]
distance = 0.085
[damping]
rayleigh_alpha = 0.0
rayleigh_beta = 0.00038
[newmark]
gamma = 0.005
dt = 0.0025
"""
SY1_LINK2 = """\
[[links]]
length = 0.575
height_root = 0.080
height_tip = 0.040
width = 0.006
elements = 40
joint_stiffness = {k}
motor_mass = 3.2553409
motor_inertia = 0.0134189
"""
POSES_SY1 = {"F": (0.0, 0.0), "S": (45.0, 90.0), "R": (90.0, 170.0)}


@pytest.fixture(scope="module")
def sy1_links(tmp_path_factory):
    p = tmp_path_factory.mktemp("nlink") / "sy1_links.toml"
    p.write_text(SY1_LINKS.format(link2=SY1_LINK2.format(k="16000.0")))
    return p


@pytest.fixture(scope="module")
def sy1():
    return load_system("sy1")


@pytest.mark.parametrize("pose", POSES_SY1.values(), ids=POSES_SY1.keys())
def test_two_link_file_gives_exudyn_arms_frequencies(sy1, sy1_links, pose):
    """Same nodes, sections, constraints and masses in the same order as exudyn_arm: the same numbers (measured
    identical to the last bit at 16 + 20 elements; 1e-12 relative allowed for the eigen-solver's round-off)."""
    a = ea.frequencies(ea.build(sy1, (16, 20), np.deg2rad(pose)), 3)
    b = en.frequencies(sy1_links, pose, (16, 20))
    np.testing.assert_allclose(b, a, rtol=1e-12, atol=0)


def test_two_link_file_gives_exudyn_arms_table_5_10_cell(sy1, sy1_links):
    """Table 5.10, FF k = 1 (from 0, 0 by 90, 0 degrees in 3 s) on a coarse mesh: the same RMS as exudyn_arm
    (measured identical)."""
    f1, kw = 2.98, dict(elements=(8, 10), dt=2.5e-3)
    a = ea.simulate(sy1, (0.0, 0.0), np.deg2rad((90.0, 0.0)), tm=3.0, k=1, f1=f1, **kw)
    b = en.simulate(sy1_links, (0.0, 0.0), (90.0, 0.0), tm=3.0, k=1, f1=f1, **kw)
    assert b.rms == pytest.approx(a.rms, rel=1e-12, abs=0)
    np.testing.assert_allclose(b.signal, a.signal, rtol=0, atol=1e-12 * np.abs(a.signal).max())


def test_a_link_split_by_a_stiff_joint_is_the_unsplit_link(tmp_path):
    """sy1's link 2 cut at its 10th node of 17 inboard of the sensor into two collinear links joined by a 1e10
    N m/rad joint without a motor: the same nodes and sections, so the same frequencies up to the joint's
    compliance and the round-off of its stiffness in the eigen-problem (measured within 1.3e-8 at F, S, R)."""
    L, d, n_in = 0.575, 0.085, 17
    cut = 10 * (L - d) / n_in
    h = 0.080 + (0.040 - 0.080) * cut / L
    split = (f"[[links]]\nlength = {cut!r}\nheight_root = 0.080\nheight_tip = {h!r}\nwidth = 0.006\n"
             f"joint_stiffness = 16000.0\nmotor_mass = 3.2553409\nmotor_inertia = 0.0134189\n"
             f"[[links]]\nlength = {L - cut!r}\nheight_root = {h!r}\nheight_tip = 0.040\nwidth = 0.006\n"
             f"joint_stiffness = 1e10\n")
    p = tmp_path / "split.toml"
    p.write_text(SY1_LINKS.format(link2=split))
    one = tmp_path / "one.toml"
    one.write_text(SY1_LINKS.format(link2=SY1_LINK2.format(k="16000.0")))
    for q1, q2 in POSES_SY1.values():
        a = en.frequencies(one, (q1, q2), (16, 20))
        b = en.frequencies(p, (q1, q2, 0.0), (16, 10, 10))
        np.testing.assert_allclose(b, a, rtol=1e-7, atol=0)


def test_arm3_file_and_q1_invariance():
    """The three-link file loads (link 2 tapering in width), and the at-rest frequencies do not depend on q1 (the
    arm has no gravity): measured equal to 2.3e-9 relative on the coarse mesh (the eigen-solver's round-off of the
    rotated matrices, against the stiff axial and shear modes)."""
    arm = en.load_arm(ARM3)
    assert arm.n_links == 3 and arm.links[1].width_root == 0.008 and arm.links[1].width_tip == 0.005
    a = en.frequencies(arm, (0.0, 60.0, -45.0), 10)
    b = en.frequencies(arm, (30.0, 60.0, -45.0), 10)
    np.testing.assert_allclose(b, a, rtol=1e-8, atol=0)


@pytest.mark.parametrize("pose", ["zero", "bent", "folded"])
def test_arm3_frequencies_reproduce_the_recorded_convergence(pose):
    """The 24-per-link frequencies are those recorded (to the solver's round-off), and the Richardson value from
    12 and 24 per link lies within 2e-5 of the recorded extrapolation from 48 and 96 (measured ≤ 1.1e-6; the
    12-element level alone is 3e-3 off on f3), whose estimated error is ≪ 1e-4 (measured ≤ 1.2e-7)."""
    rec = RESULTS["frequencies"][pose]
    arm = en.load_arm(ARM3)
    f12 = en.frequencies(arm, rec["pose_deg"], 12)
    f24 = en.frequencies(arm, rec["pose_deg"], 24)
    np.testing.assert_allclose(f24, rec["physical"]["raw"][0], rtol=1e-9)
    np.testing.assert_allclose(en.richardson(f12, f24), rec["physical"]["extrapolated"], rtol=2e-5)
    assert max(rec["physical"]["rel_error"]) < 1e-5


@pytest.fixture(scope="module")
def coarse_moves():
    """The recorded three-link move, k = 1 and 2, on a coarse setting (6 per link, dt = 2.5 ms)."""
    tr = RESULTS["transient"]
    m = tr["move"]
    arm = en.load_arm(ARM3)
    return {k: en.simulate(arm, m["start"], m["move"], tm=m["tm"], k=k, tres=m["tres"], f1=tr["f1_target_hz"],
                           elements=6, dt=2.5e-3) for k in (1, 2)}


def test_arm3_move_coarse_against_the_recorded_extrapolation(coarse_moves):
    """The coarse runs stay within 2 % of the recorded converged cells (measured +0.14 % on k = 1, -0.37 % on
    k = 2: the O(h^2) and O(dt^2) errors of the coarse setting), the recorded cells' estimated errors stay small
    (measured ≤ 1.2e-4 relative), and the deceleration-time rule does its job on three joints: RMS(k = 2) is a
    small fraction of RMS(k = 1) (measured 4.7 %)."""
    cells = {c["k"]: c for c in RESULTS["transient"]["cells"]}
    for k, r in coarse_moves.items():
        assert r.t.size == 2001 and r.t[0] == pytest.approx(3.0)
        assert r.rms == pytest.approx(cells[k]["rms"], rel=2e-2), (k, r.rms, cells[k]["rms"])
        assert cells[k]["rel_error"] < 1e-3
    assert coarse_moves[2].rms < 0.1 * coarse_moves[1].rms


def test_a_sampled_motion_replays_the_trapezoid(coarse_moves):
    """simulate_profile on the trapezoid's own knots (speeds linear between them) is the trapezoid: the same RMS
    to the Newton tolerance."""
    tr = RESULTS["transient"]
    m = tr["move"]
    mot = ea.trapezoid(m["tm"], 1, tr["f1_target_hz"], np.deg2rad(m["move"]))
    r = en.simulate_profile(ARM3, mot.knots, mot.phi, mot.omega, m["start"], elements=6, dt=2.5e-3)
    assert r.rms == pytest.approx(coarse_moves[1].rms, rel=1e-9)


@pytest.mark.parametrize("edit, message", [
    (("height_tip = 0.040", "height_tip = -0.04"), "links[2].height_tip must be > 0, got -0.04"),
    (("width_root = 0.008", "width = 0.008"), "links[2]: give width, or width_root and width_tip, not both"),
    (("joint_stiffness = 8000.0", "joint_stiffness = \"stiff\""), "links[3].joint_stiffness must be a finite"),
    (("distance = 0.05", "distance = 0.5"), "sensor.distance must be < the last link's length 0.3, got 0.5"),
    (("rayleigh_beta = 0.00038", "rayleigh_beta = -1.0"), "damping.rayleigh_beta must be >= 0, got -1.0"),
])
def test_bad_input_is_one_line_naming_the_key(tmp_path, edit, message):
    p = tmp_path / "bad.toml"
    p.write_text(ARM3.read_text().replace(*edit, 1))
    with pytest.raises(ValueError) as exc:
        en.load_arm(p)
    assert str(exc.value).startswith(message) and "\n" not in str(exc.value)


def test_bad_model_input_is_refused():
    with pytest.raises(ValueError, match="elements: 3 counts expected"):
        en.frequencies(ARM3, (0, 0, 0), (10, 10))
    with pytest.raises(ValueError, match="start: 3 joint angles expected"):
        en.frequencies(ARM3, (0, 0), 10)
    with pytest.raises(ValueError, match="tacc"):
        en.simulate(ARM3, (0, 0, 0), (10, 10, 10), tm=0.3, k=4, f1=3.49)


def test_taperarm_three_link_frequencies_against_the_reference():
    """taperarm's N-link exact model of the packaged arm3 against the reference's stored Euler-Bernoulli limit
    (rho I = 0, GA = 100 EA: the beam taperarm models; extrapolated in the mesh, its error <= 1.5e-6): the first
    three frequencies at the three stored poses within 1e-4 (the target).  Measured: <= 9.4e-7 (against the
    physical reference with rho I and finite GA: <= 1.8e-5)."""
    import json

    from taperarm import build_model
    from taperarm.modal import natural_modes

    stored = json.loads((ROOT / "validation" / "results_nlink.json").read_text())["frequencies"]
    arm = build_model("arm3", model="exact")
    worst = 0.0
    for entry in stored.values():
        f = natural_modes(arm, np.deg2rad(entry["pose_deg"]), n_modes=3).frequencies_hz
        worst = max(worst, float(np.max(np.abs(np.asarray(f) / entry["euler_bernoulli"]["extrapolated"] - 1))))
    assert worst <= 1e-4, worst
    assert worst <= 3e-6, worst  # regression gate at ~3x the measured 9.4e-7
