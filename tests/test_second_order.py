"""The second-order (von Kármán) correction (taperarm.transient.second_order): its load is minus the gradient of
the cubic strain energy (an independent quadrature here, central differences), it vanishes for a rigid
translation and is quadratic in the response, the dense runs reproduce the converged linear model, and on
the three-link move it brings every k = 1..4 cell within 3 % of the independent Exudyn N-link reference
(validation/results_nlink.json), where the linear model leaves k = 2 at -4.6 %."""
import json
from pathlib import Path

import numpy as np
import pytest

from taperarm import build_model
from taperarm.cli import main
from taperarm.model.axes import element_rotation
from taperarm.transient.second_order import second_order_load, second_order_residual
from taperarm.transient.simulation import simulate

REFERENCE = json.loads((Path(__file__).resolve().parents[1] / "validation" / "results_nlink.json").read_text())
MOVE = REFERENCE["transient"]["move"]
F1 = REFERENCE["transient"]["f1_target_hz"]


def _cubic_energy(model, u, pose):
    """U₃ = Σ_e p'_e ∫ ½ EA(x) q'(x)² dx, written out element by element (8-point Gauss, own rotation)."""
    els, layout = model.elements, model.layout
    link_angles = np.cumsum(pose)
    beta = np.zeros(els.count) if els.beta is None else els.beta
    x, w = np.polynomial.legendre.leggauss(8)
    x, w = (x + 1) / 2, w / 2
    total = 0.0
    for e in range(els.count):
        dofs = layout.element_dofs(e)
        d = np.array([u[i] if i >= 0 else 0.0 for i in dofs])
        p1, q1, t1, p2, q2, t2 = element_rotation(link_angles[els.link[e] - 1]) @ d
        L = els.length[e]
        slope = ((6 * x * x - 6 * x) / L * q1 + (3 * x * x - 4 * x + 1) * t1 + (6 * x - 6 * x * x) / L * q2
                 + (3 * x * x - 2 * x) * t2)
        EA = els.E * els.A1[e] * (1 + els.alpha[e] * x) * (1 + beta[e] * x)
        total += (p2 - p1) / L * L * np.sum(w * 0.5 * EA * slope**2)
    return total


@pytest.mark.parametrize("system, elements, pose", [("sy1", (3, 4), (0.3, 1.1)),
                                                     ("arm3", (2, 3, 2), (0.2, -0.7, 1.3))])
def test_the_load_is_minus_the_gradient_of_the_cubic_strain_energy(system, elements, pose):
    """arm3's link 2 tapers in width too (the five-coefficient axial force)."""
    model = build_model(system, model="exact", elements=elements)
    rng = np.random.default_rng(7)
    u = 1e-3 * rng.normal(size=model.n_dofs)
    f = second_order_load(model, u, pose, None)
    h = 1e-7
    grad = np.array([(_cubic_energy(model, u + h * e, pose) - _cubic_energy(model, u - h * e, pose)) / (2 * h)
                     for e in np.eye(model.n_dofs)])
    assert np.max(np.abs(f + grad)) < 1e-6 * np.max(np.abs(grad))


def test_the_load_is_quadratic_and_vanishes_without_bending():
    model = build_model("arm3", model="exact", elements=(2, 2, 2))
    pose = (0.4, 0.5, -0.9)
    rng = np.random.default_rng(3)
    u = 1e-3 * rng.normal(size=model.n_dofs)
    f = second_order_load(model, u, pose, None)
    assert np.allclose(second_order_load(model, 3 * u, pose, None), 9 * f, rtol=1e-12, atol=1e-12 * np.abs(f).max())
    # the links in line (pose 0.3, 0, 0) stretched uniformly along the line: an axial force, but no slope
    els, layout = model.elements, model.layout
    offsets = np.concatenate([[0.0], np.cumsum([link.length for link in model.system.links])])
    stretch = np.zeros(model.n_dofs)
    for e in range(els.count):
        d = layout.element_dofs(e)
        for node, x in ((0, els.x_start[e]), (3, els.x_start[e] + els.length[e])):
            s = offsets[els.link[e] - 1] + x
            for k, value in ((0, 1e-4 * s * np.cos(0.3)), (1, 1e-4 * s * np.sin(0.3))):
                if d[node + k] >= 0:
                    stretch[d[node + k]] = value
    assert np.max(np.abs(second_order_load(model, stretch, (0.3, 0.0, 0.0), None))) < 1e-9


def test_the_two_terms_add_up_and_an_unknown_term_is_refused():
    from taperarm import TaperarmError
    from taperarm.transient.motions import trapezoid_motion
    from taperarm.transient.profiles import deceleration_time_profile

    model = build_model("arm3", model="exact", elements=(2, 2, 2))
    pose = (0.1, 0.9, -0.4)
    u = 1e-3 * np.random.default_rng(5).normal(size=model.n_dofs)
    parts = [second_order_load(model, u, pose, None, (term,)) for term in ("stiffness", "foreshortening")]
    both = second_order_load(model, u, pose, None)
    assert np.allclose(parts[0] + parts[1], both, rtol=0, atol=1e-12 * np.abs(both).max())
    motion = trapezoid_motion(deceleration_time_profile(1.0, 3.0, 1.0), np.deg2rad((10.0, 10.0, 10.0)))
    with pytest.raises(TaperarmError, match="terms must be among stiffness, foreshortening"):
        second_order_residual(model, motion, (0.0, 0.0, 0.0), 0.5, ("bogus",))


def test_the_batched_load_is_the_load_of_each_sample():
    """(nt, n) displacements with per-sample poses and axial forces, across the batch's blocks, against one
    call per sample (the same element arithmetic: equal to round-off)."""
    from taperarm.transient import second_order

    model = build_model("arm3", model="exact", elements=(2, 3, 2))
    rng = np.random.default_rng(11)
    nt = second_order._BLOCK + 5
    u = 1e-3 * rng.normal(size=(nt, model.n_dofs))
    poses = rng.uniform(-1, 1, size=(3, nt))
    N0 = rng.normal(size=(nt, model.elements.count, 5))
    batched = second_order_load(model, u, poses, N0)
    single = np.array([second_order_load(model, u[i], poses[:, i], N0[i]) for i in range(nt)])
    assert np.allclose(batched, single, rtol=0, atol=1e-13 * np.abs(single).max())


@pytest.mark.parametrize("system, elements, case", [("sy1", (4, 8), "FR"), ("arm3", (2, 2, 2), None)])
def test_the_compiled_loop_gives_the_dense_loops_answer(system, elements, case):
    """The same steps, jumps and samples on the compiled link-axes loop and on the dense global-axes one (each
    step's matrices rebuilt and factored): the same linear and corrected RMS to round-off.  Measured on sy1 at
    4 + 8 elements: 1.2e-10, and 5e-12 on arm3 at 4 per link (0.24 s against 5.4 s)."""
    arm = build_model(system, model="exact", elements=elements)
    move = dict(case=case) if case else dict(start=(0.0, 0.0, 0.0), move=(60.0, 90.0, 45.0))
    linear = simulate(system, arm=arm, k=2, tm=1.0, tres=0.5, damping="strain-rate", **move)
    fast, dense = (second_order_residual(arm, linear.joint_motion, linear.case.start, 0.5, backend=b)
                   for b in ("fast", "reference"))
    assert fast.rms_residual == pytest.approx(dense.rms_residual, rel=1e-8)
    assert fast.rms_linear == pytest.approx(dense.rms_linear, rel=1e-8)
    assert np.allclose(fast.signal, dense.signal, rtol=0, atol=1e-8 * np.abs(dense.signal).max())
    assert abs(fast.rms_residual / fast.rms_linear - 1) > 1e-4  # the correction is there to be compared


def test_segments_of_the_compiled_runs_change_nothing_but_round_off(monkeypatch):
    """A piece or the residual phase run in segments (the bound on the histories' memory): 5-step segments against
    whole pieces, the same RMS to round-off (measured 2.5e-12) and the same residual samples."""
    from taperarm.transient import second_order

    arm = build_model("sy1", model="exact", elements=(4, 8))
    linear = simulate("sy1", arm=arm, case="FR", k=2, tm=1.0, tres=0.5, damping="strain-rate")
    whole = second_order_residual(arm, linear.joint_motion, linear.case.start, 0.5)
    monkeypatch.setattr(second_order, "SEGMENT", 5)
    cut = second_order_residual(arm, linear.joint_motion, linear.case.start, 0.5)
    assert cut.signal.size == whole.signal.size
    assert cut.rms_residual == pytest.approx(whole.rms_residual, rel=1e-10)
    assert cut.rms_linear == pytest.approx(whole.rms_linear, rel=1e-10)


def test_a_sampled_motion_is_refined_too():
    """A motion sampled at 5 kHz has pieces of 0.2 ms, shorter than dt/4: the two runs' grids still differ by 2 in
    every piece, and the linear run gives the converged scheme's RMS (measured 2.7e-8 relative).  With steps of
    at most dt/2 and dt/4 both runs had one step per piece: 1.9e-5 here, and 0.45 % with an estimate of 8e-8 on a
    saved sy1 optimum (4e-4 m/s², a residual left after large responses cancel)."""
    from taperarm.transient.motions import sampled_motion
    from taperarm.transient.simulation import simulate_motion

    arm = build_model("sy1", model="exact", elements=(4, 8))
    tm, rate = 1.0, 5000
    t = np.arange(int(tm * rate) + 1) / rate
    omega = np.outer(2 * np.radians([90.0, 120.0]) / tm, np.sin(np.pi * t / tm) ** 2)
    phi = np.concatenate([np.zeros((2, 1)), np.cumsum((omega[:, 1:] + omega[:, :-1]) / 2 / rate, axis=1)], axis=1)
    motion = sampled_motion(t, phi, omega)
    linear = simulate_motion(arm, motion, (0.0, 0.0), 0.5, damping="strain-rate")
    so = second_order_residual(arm, motion, (0.0, 0.0), 0.5)
    assert so.rms_linear == pytest.approx(linear.rms_residual, rel=1e-6)


@pytest.fixture(scope="module")
def arm3_second_order():
    """The reference's three-link move at k = 1..4, 4 elements per link (the reference's own f1)."""
    arm = build_model("arm3", model="exact", elements=(4, 4, 4))
    out = []
    for k in (1, 2, 3, 4):
        linear = simulate("arm3", k=k, start=MOVE["start"], move=MOVE["move"], tm=MOVE["tm"], tres=MOVE["tres"],
                          f1=F1, arm=arm, damping="strain-rate")
        out.append((linear, second_order_residual(arm, linear.joint_motion, linear.case.start, MOVE["tres"])))
    return out


def test_the_dense_runs_reproduce_the_converged_linear_model(arm3_second_order):
    """The correction's linear run (trapezoidal rule on the nested grids of its two levels, extrapolated; the
    residual in closed form) against the converged scheme's (its own schedule).  Measured: ≤ 1.9e-5 of the RMS."""
    for linear, so in arm3_second_order:
        assert so.rms_linear == pytest.approx(linear.rms_residual, rel=1e-4)


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_three_link_residual_rms_within_3_percent_of_the_exudyn_reference_with_the_correction(
        arm3_second_order, k):
    """Measured at 4 elements per link: +0.145 %, -0.039 %, +0.019 %, +0.070 % (the linear model with the same
    damping: -0.31 %, -4.6 %, -0.04 %, -1.9 %).  The correction's step error is far below it (≤ 6.7e-5 m/s²)."""
    ref = REFERENCE["transient"]["cells"][k - 1]["rms"]
    _, so = arm3_second_order[k - 1]
    assert so.rms_residual == pytest.approx(ref, rel=0.03)
    assert so.time_error_estimate < 1e-3 * so.rms_residual


def test_the_correction_is_what_closes_the_k2_gap(arm3_second_order):
    ref = REFERENCE["transient"]["cells"][1]["rms"]
    linear, so = arm3_second_order[1]
    assert abs(linear.rms_residual / ref - 1) > 0.03
    assert abs(so.rms_residual / ref - 1) < 0.005


@pytest.mark.parametrize("extra, message", [
    ([], "--second-order needs --damping strain-rate"),
    (["--damping", "strain-rate", "--no-stiffening"], "cannot be combined with --no-stiffening"),
    (["--damping", "strain-rate", "--sample-rate", "800"], "cannot be combined with --sample-rate"),
    (["--damping", "strain-rate", "--csv", "out.csv"], "--csv writes the linear model's signal"),
])
def test_second_order_option_refusals_are_one_line(capsys, extra, message):
    code = main(["simulate", "--system", "arm3", "--from", "0,0,0", "--move", "60,90,45", "--second-order", *extra])
    err = capsys.readouterr().err.strip()
    assert code == 2 and message in err and len(err.splitlines()) == 1


def test_the_cli_reports_the_corrected_rms(capsys):
    argv = ["simulate", "--system", "arm3", "--from", "0,0,0", "--move", "60,90,45", "--k", "2", "--elements",
            "2,2,2", "--tm", "1", "--tres", "0.5", "--damping", "strain-rate", "--second-order"]
    assert main([*argv, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["rms_second_order_linear"] == pytest.approx(s["rms_residual"], rel=1e-3)
    assert s["rms_second_order"] > 0 and s["second_order_time_error_estimate"] < 1e-2 * s["rms_second_order"]
    assert main(argv) == 0
    assert "second-order correction: RMS residual =" in capsys.readouterr().out
    # every switching time shifted by -1e-12 s (tm = 1 - 1e-12): the same RMS to round-off
    assert main([*[x if x != "1" else "0.999999999999" for x in argv], "--json"]) == 0
    shifted = json.loads(capsys.readouterr().out)
    assert shifted["rms_second_order"] == pytest.approx(s["rms_second_order"], rel=1e-9)
