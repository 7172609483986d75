"""Arms of N links: the generalisation checked against the two-link arm (a link split by a stiff joint), a
one-link closed form (the clamped cantilever), the invariance in q1, the global-axes assembly and mesh
convergence; and the one-line refusals of what is built for two links only."""
import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.optimize

from taperarm import TaperarmError, build_model, load_system
from taperarm.cli import main
from taperarm.modal.analysis import frequency_map, natural_frequencies, natural_frequencies_dense
from taperarm.model.system import Link, PointMass

F_S_R = [(0.0, 0.0), (math.radians(45), math.radians(90)), (math.radians(90), math.radians(180))]


@pytest.fixture(scope="module")
def arm3():
    return load_system("arm3")


def _split_last_link(system, stiffness=1e10):
    """``system`` with its last link cut at mid-length into two collinear links joined by a joint of
    ``stiffness`` (N m/rad) carrying no motor."""
    last = system.links[-1]
    half = 0.5 * last.length
    mid = last.height(half)
    a = replace(last, length=half, height_tip=mid, elements=last.elements // 2)
    b = replace(last, length=half, height_root=mid, elements=last.elements // 2, joint_stiffness=stiffness,
                motor_mass=0.0, motor_inertia=0.0)
    return replace(system, links=(*system.links[:-1], a, b), name=f"{system.name}-split")


@pytest.mark.parametrize("model", ["stepped", "exact"])
def test_sy1_with_link_2_split_by_a_stiff_joint_has_the_unsplit_frequencies(model):
    sy1 = load_system("sy1")
    whole = build_model(sy1, model)
    split = build_model(_split_last_link(sy1), model)
    assert split.layout.counts == (20, 20, 20) and split.n_dofs == whole.n_dofs + 1
    for t2, t3 in F_S_R:
        f = natural_frequencies(whole, t2, t3, 4)
        g = natural_frequencies(split, (t2, t3, 0.0), n_modes=4)
        assert np.max(np.abs(g / f - 1)) < 1e-6


def test_q1_changes_no_frequency_and_the_link_axes_pencil_is_the_global_one(arm3):
    model = build_model(arm3, "exact", elements=(4, 4, 3))
    for q23 in [(0.0, 0.0), (1.0, -0.5), (2.0, 1.0)]:
        ref = natural_frequencies(model, (0.0, *q23), n_modes=4)
        for q1 in (0.7, -2.5):
            assert np.array_equal(natural_frequencies(model, (q1, *q23), n_modes=4), ref)
            dense = natural_frequencies_dense(model, (q1, *q23), n_modes=4)  # global axes: q1 rotates every element
            assert np.max(np.abs(dense / ref - 1)) < 1e-9


def _cantilever(tip_mass=0.0, elements=100, joint=1e12):
    """One uniform link clamped by a joint of stiffness ``joint`` at its root (N = 1)."""
    sy1 = load_system("sy1")
    link = Link(length=0.5, height_root=0.05, height_tip=0.05, width=0.006, elements=elements,
                joint_stiffness=joint)
    return replace(sy1, links=(link,), tip=PointMass(tip_mass, 0.0), name="cantilever"), link


def _beta_l(mass_ratio: float, count: int) -> np.ndarray:
    """Roots of the clamped-free frequency equation with a tip point mass (ratio to the beam's mass):
    1 + cos b cosh b + r b (cos b sinh b - sin b cosh b) = 0 (r = 0: beta_n L = 1.8751, 4.6941, 7.8548)."""
    def g(b):  # divided by cosh b: well scaled for large b
        return 1.0 / math.cosh(b) + math.cos(b) + mass_ratio * b * (math.cos(b) * math.tanh(b) - math.sin(b))
    grid = np.linspace(0.5, 20.0, 4000)
    roots = [scipy.optimize.brentq(g, a, b, xtol=1e-15) for a, b in zip(grid[:-1], grid[1:]) if g(a) * g(b) < 0]
    return np.array(roots[:count])


@pytest.mark.parametrize("mass_ratio", [0.0, 0.5])
def test_one_link_with_a_rigid_joint_is_the_clamped_cantilever(mass_ratio):
    system, link = _cantilever()
    beam_mass = system.rho * link.area(0.0) * link.length
    system = replace(system, tip=PointMass(mass_ratio * beam_mass, 0.0))
    EI, rhoA, L = system.E * link.second_moment(0.0), system.rho * link.area(0.0), link.length
    expected = _beta_l(mass_ratio, 3) ** 2 * math.sqrt(EI / (rhoA * L**4)) / (2 * math.pi)
    if mass_ratio == 0.0:
        assert np.allclose(_beta_l(0.0, 3), [1.875104, 4.694091, 7.854757], atol=1e-6)
    model = build_model(system, "exact")
    assert model.layout.counts == (100,) and model.n_dofs == 301
    f = natural_frequencies(model, (0.3,), n_modes=4)
    bending = f[np.abs(f[:, None] / expected[None, :] - 1).min(axis=1) < 1e-3]  # the axial mode lies among them
    assert bending.size == 3
    assert np.max(np.abs(bending / expected - 1)) < 1e-7  # the mesh's error: 7e-7 on f3 with 40 elements


def test_three_links_exact_f1_with_3_elements_per_link_is_within_1e_5_of_200(arm3):
    """f1, the frequency of the convergence study (``taperarm converge``); the higher modes converge more slowly
    (f2, f3 with 3 elements per link: 1.3e-5 and 4.5e-5 at the stretched pose)."""
    coarse = build_model(arm3, "exact", elements=(3, 3, 3))
    fine = build_model(arm3, "exact", elements=(200, 200, 200))
    for pose in [(0.0, 0.0, 0.0), (0.0, math.radians(60), math.radians(-60)), (0.0, math.radians(150), 2.0)]:
        f3, f200 = natural_frequencies(coarse, pose, n_modes=3), natural_frequencies(fine, pose, n_modes=3)
        assert abs(f3[0] / f200[0] - 1) < 1e-5
        assert np.all(np.abs(f3 / f200 - 1) < 1e-4)


def test_a_map_over_joint_3_is_the_modes_pose_by_pose(arm3):
    model = build_model(arm3, "exact", elements=(5, 5, 4))
    values = np.radians(np.arange(-180.0, 181.0, 30.0))
    held = (0.2, math.radians(40), 0.0)
    f = frequency_map(model, values, n_modes=3, pose=held, joint=3)
    for q3, row in zip(values, f):
        ref = natural_frequencies(model, (held[0], held[1], q3), n_modes=3)
        assert np.max(np.abs(row / ref - 1)) < 1e-10


@pytest.mark.parametrize("argv, message", [
    (["modal", "--system", "arm3", "--pose", "10,20"], "pose must be 3 numbers 'q1,...,q3' in degrees (one per joint), "
                                                       "got '10,20'"),
    (["modal", "--system", "arm3", "--pose", "R"], "pose 'R' names a location of the thesis's two-link arm"),
    (["modal", "--system", "arm3", "--elements", "3,3"], "elements must be 3 integers, one per link, 'n1,...,n3', "
                                                         "got '3,3'"),
    (["modal", "--system", "arm3", "--elements", "3,0,3"], "element count n2 must be an integer >= 1, got 0"),
    (["modal", "--system", "arm3", "--thesis"], "--thesis (the appendix code's reading of the two-link arm) is "
                                                "built for two-link arms only; this arm has 3 links"),
    (["modal", "--system", "arm3", "--speed", "10,10"], "--speed must be 3 finite numbers 'w1,...,w3' in deg/s"),
    (["map", "--system", "arm3", "--joint", "4"], "--joint must be one of 1..3 (the arm has 3 links), got 4"),
    (["simulate", "--system", "arm3"], "a move of an arm of 3 links needs --move 'd1,...,d3' (degrees)"),
    (["table", "--system", "arm3"], "the transient analysis (table) is built for two-link arms only"),
    (["optimize", "--system", "arm3"], "a move of an arm of 3 links needs --move 'd1,...,d3' (degrees)"),
    (["optimize", "--system", "arm3", "--case", "FR", "--move", "1,2,3"], "--case names a move of the thesis's "
                                                                          "two-link arm; this arm has 3 links"),
    (["optimize", "--system", "arm3", "--move", "10,20,30", "--limits", "speed=1:2"],
     "--limits: speed='1:2' must be one value or 3 'joint1:...:joint3'"),
    (["calibrate", "--system", "arm3", "--fit", "E", "--measured", "F=3.0"],
     "pose 'F' names a location of the thesis's two-link arm; this arm has 3 links: give 3 angles 'q1:...:q3'"),
    (["calibrate", "--system", "arm3", "--fit", "links[4].length", "--measured", "0:0:0=3.0"],
     "links[4].length: arm3 has 3 links"),
    (["calibrate", "--system", "arm3", "--fit", "kmot2", "--measured", "0:0:0=3.0"],
     "kmot2 names a parameter of the thesis's two-link arm; arm3 has 3 links: use links[i].joint_stiffness"),
])
def test_bad_or_unbuilt_n_link_requests_are_refused_in_one_line(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err


def test_a_bad_third_link_is_named_as_written(tmp_path):
    text = (load_system.__globals__["data_file"]("systems/arm3.toml").read_text()
            .replace("height_tip = 0.025", "height_tip = -0.03"))
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(TaperarmError, match=r"links\[3\]\.height_tip must be > 0, got -0\.03"):
        load_system(str(path))


def test_identify_overlays_a_three_link_models_frequencies(arm3, tmp_path, capsys):
    """A free vibration made of arm3's first three modes at a pose (damped sinusoids, 1 kHz) is identified, and
    ``--system arm3 --pose q1,q2,q3`` overlays the model's frequencies at that pose; the two-link names of a pose
    are refused."""
    import json
    pose_deg = (30.0, 60.0, -45.0)
    f = natural_frequencies(build_model(arm3, "stepped"), tuple(math.radians(q) for q in pose_deg), n_modes=3)
    t = np.arange(8000) / 1000.0
    a = sum(amp * np.exp(-0.01 * 2 * np.pi * fj * t) * np.sin(2 * np.pi * fj * t + ph)
            for fj, amp, ph in zip(f, (1.0, 0.5, 0.3), (0.1, 0.7, 1.3)))
    path = tmp_path / "arm3_record.csv"
    path.write_text("t,a\n" + "\n".join(f"{x:.9g},{y:.12g}" for x, y in zip(t, a)) + "\n")
    assert main(["identify", str(path), "--after", "0", "--json", "--system", "arm3", "--pose", "30,60,-45",
                 "--modes", "3"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert np.allclose(out["model_frequencies_hz"], f, rtol=1e-12, atol=0)
    found = np.array([m["frequency_hz"] for m in out["modes"]])
    assert found.size == 3 and np.allclose(np.sort(found), f, rtol=1e-4)
    assert main(["identify", str(path), "--system", "arm3", "--pose", "F"]) == 2
    assert "names a location of the thesis's two-link arm" in capsys.readouterr().err


def test_compare_a_three_link_record_with_its_simulated_move(tmp_path, capsys):
    """``compare`` on arm3: a record that is the simulated residual itself (400 Hz from the stop on) agrees with
    the simulated move to round-off; the move is given as N angles."""
    import json
    from taperarm.transient.simulation import simulate
    r = simulate("arm3", "exact", None, 2, tm=1.5, tres=2.0, start=(0, 0, 0), move=(30, 45, 20), elements=(4, 4, 4))
    first = r.window[0]
    path = tmp_path / "arm3_record.csv"
    path.write_text("t,a\n" + "\n".join(f"{x:.17g},{y:.17g}" for x, y in zip(r.t[first:], r.signal[first:])) + "\n")
    argv = ["compare", str(path), "--system", "arm3", "--model", "exact", "--elements", "4,4,4", "--from", "0,0,0",
            "--move", "30,45,20", "--k", "2", "--tm", "1.5", "--tres", "2", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["rms_simulated"] == pytest.approx(r.rms_residual, rel=1e-12)
    assert out["rms_difference"] < 1e-9 * r.rms_residual
    assert main(["compare", str(path), "--system", "arm3", "--case", "FF"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--case names a move of the thesis's two-link arm; this arm has 3 links" in err and "\n" not in err
