"""The compiled fast path of the transient analysis on arms of N links: against the dense global-axes reference
(three links, a middle link of one element, one link), the work-energy balance of the stepped motion and the
energy of the closed-form residual (damping off), and the N-joint profile, --csv and --export files."""
import dataclasses
import json

import numpy as np
import pytest

from taperarm import build_model, load_system
from taperarm.cli import main
from taperarm.transient import converged, stiffening as geometric
from taperarm.transient.export import csv_columns, read_export_csv
from taperarm.transient.loads import inertia_loads_direct, link_axes_inertia_loads
from taperarm.transient.motion_file import columns, read_profile, save_motion
from taperarm.transient.motions import rigid_motion_from, sampled_motion, trapezoid_motion
from taperarm.transient.profiles import deceleration_time_profile
from taperarm.transient.simulation import simulate, simulate_motion
from taperarm.model.axes import link_axes_to_global
from test_nlink import _cantilever
from test_transient_nlink import _random_motion

MOVE = dict(case=None, start=(0.0, 0.0, 0.0), move=(60.0, 90.0, 45.0), tm=3.0)
F1 = 3.4909053  # arm3's f1 at the target pose (validation/results_nlink.json)


def _fast_and_reference(system, arm, **kw):
    return tuple(simulate(system, arm=arm, backend=backend, **kw) for backend in ("fast", "reference"))


def _peak_relative(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.fixture(scope="module")
def arm3_k2():
    """arm3 (4 elements per link), the cancelling k = 2 move, stiffening on: fast and reference."""
    arm = build_model("arm3", model="exact", elements=(4, 4, 4))
    return _fast_and_reference("arm3", arm, k=2, f1=F1, tres=5.0, **MOVE)


def test_three_links_fast_path_is_the_dense_reference(arm3_k2):
    """Measured: RMS -7.2e-11; tip deflection and joint torques 1.0e-10 to 1.1e-10 of their peaks; the sensor
    acceleration 1.1e-9 of its peak (the dense reference's own round-off: its solve in double at every step;
    two links: 2e-8)."""
    fast, ref = arm3_k2
    assert fast.rms_residual == pytest.approx(ref.rms_residual, rel=1e-9)
    assert _peak_relative(fast.tip_deflection, ref.tip_deflection) < 1e-9
    for a, b in zip(fast.joint_torques, ref.joint_torques, strict=True):
        assert _peak_relative(a, b) < 1e-9
    assert _peak_relative(fast.signal, ref.signal) < 2e-9
    assert fast.time_error_estimate == pytest.approx(ref.time_error_estimate, rel=1e-4)


def test_a_middle_link_of_one_element_couples_two_joints_in_the_border():
    """Link 2 of one element: its joint element's node 2 is joint 3 (the border's off-diagonal block)."""
    arm = build_model("arm3", model="exact", elements=(3, 1, 2))
    fast, ref = _fast_and_reference("arm3", arm, k=2, f1=F1, tres=1.0, **dict(MOVE, tm=1.5))
    assert fast.rms_residual == pytest.approx(ref.rms_residual, rel=1e-9)
    assert _peak_relative(fast.signal, ref.signal) < 1e-9


@pytest.mark.parametrize("k", [1, 2])
def test_one_link_fast_path_is_the_dense_reference(k):
    """N = 1: no border, S factored whole (a tapered link on a soft joint, a tip mass)."""
    system, link = _cantilever(tip_mass=0.1, elements=6, joint=2000.0)
    system = dataclasses.replace(system, links=(dataclasses.replace(link, height_tip=0.03),))
    arm = build_model(system, model="exact")
    fast, ref = _fast_and_reference(system, arm, case=None, start=(0.3,), move=(60.0,), tm=1.0, tres=2.0, k=k)
    assert fast.rms_residual == pytest.approx(ref.rms_residual, rel=1e-9)
    assert _peak_relative(fast.signal, ref.signal) < 1e-9
    summary = fast.summary()  # one joint: the lists, not the two-link peak_speed_2/3
    assert summary["peak_speeds"] == list(fast.peak_speeds) and "peak_speed_2" not in summary


def test_link_axes_loads_are_the_element_by_element_loads_on_three_links():
    arm = build_model("arm3", "exact", elements=(3, 2, 3))
    _, m = _random_motion(3, 7)
    direct = inertia_loads_direct(arm, m)
    basis = link_axes_to_global(arm.layout, link_axes_inertia_loads(arm, m), *m.angles)
    assert np.max(np.abs(basis - direct)) < 1e-12 * np.max(np.abs(direct))


# ------------------------------------------------------------------------------------------------ energy
@pytest.fixture(scope="module")
def undamped():
    system = dataclasses.replace(load_system("arm3"), rayleigh_alpha=0.0, rayleigh_beta=0.0)
    return system, build_model(system, model="exact", elements=(4, 4, 4))


def _balance_defect(arm, motion, start, h, refine):
    """(E(tm) - W, Σ|terms of W|) of the stepped motion phase (fast path, stiffening on, all DOFs recorded)."""
    ph = converged.integrate_motion(arm, motion, start, h, np.arange(arm.n_dofs), refine=refine, stiffening=True)
    u, v, q = ph.history.u, ph.history.v, ph.rigid.joint_angles
    M, K = zip(*(arm.matrices(tuple(q[:, i]))[:2] for i in range(ph.t.size)))

    def kg_u(rigid, i, at):
        kg = geometric.sample_stiffness(arm, rigid, i)
        return 0.0 if kg is None else kg @ u[at]

    left = inertia_loads_direct(arm, ph.rigid) - np.array([kg_u(ph.rigid, i, i) for i in range(ph.t.size)])
    right = left.copy()  # at a switching instant the interval after it starts from the right limit
    for p, b in enumerate(motion.breakpoints):
        i = int(np.argmin(np.abs(ph.t - b)))
        limit = rigid_motion_from(lambda t: motion.evaluate_pieces(t, np.array([p + 1])), start, np.array([b]))
        right[i] = inertia_loads_direct(arm, limit)[0] - kg_u(limit, 0, i)
    terms = [(u[i + 1] - u[i]) @ (right[i] + left[i + 1]) / 2
             + 0.5 * ((v[i] + v[i + 1]) / 2) @ (M[i + 1] - M[i]) @ ((v[i] + v[i + 1]) / 2)
             + 0.5 * ((u[i] + u[i + 1]) / 2) @ (K[i + 1] - K[i]) @ ((u[i] + u[i + 1]) / 2)
             for i in range(ph.t.size - 1)]
    energy = 0.5 * v[-1] @ M[-1] @ v[-1] + 0.5 * u[-1] @ K[-1] @ u[-1]
    return energy - float(np.sum(terms)), float(np.sum(np.abs(terms)))


def test_the_stepped_move_satisfies_the_work_energy_balance_to_second_order(undamped):
    """Without damping, from rest, d/dt (1/2 u'ᵀ M u' + 1/2 uᵀ K u) = u'ᵀ (f - K_G u) + 1/2 u'ᵀ Ṁ u' + 1/2 uᵀ K̇ u
    (multiply M ü + (K + K_G) u = f by u'ᵀ; M, K of the pose in global axes, f the element-by-element loads —
    neither the fast path's link axes nor its load basis). The trapezoidal rule conserves this balance exactly
    for a constant pose; along the move its defect, E(tm) minus the work summed interval by interval (the
    midpoint rule for the pose terms), is the scheme's O(h²): measured 6.64e-2 and 1.52e-2 of Σ|work| at h and
    h/2 (ratio 4.00), and their Richardson combination closes the balance to 8.7e-6 of it. A wrong rotation, load
    or coupling in the step loop is an O(1) defect that does not shrink with h."""
    system, arm = undamped
    motion = trapezoid_motion(deceleration_time_profile(3.0, F1, 2), np.radians(MOVE["move"]))
    (d1, s1), (d2, s2) = (_balance_defect(arm, motion, MOVE["start"], system.dt, r) for r in (1, 2))
    assert d1 / d2 == pytest.approx(4.0, rel=0.02)
    assert abs(4 * d2 - d1) / 3 < 1e-4 * s2


def test_the_closed_form_residual_keeps_the_energy_of_the_state_at_tm(undamped):
    """Without damping the residual phase (fixed pose, K_G = 0) conserves 1/2 u'ᵀ M u' + 1/2 uᵀ K u: over the
    closed form's samples to 1.8e-10 (measured), and at tm it is the energy of the extrapolated stepped state
    (3e-11: only the modes above the quasi-static cut, 25 kHz here, start from their quasi-static state).
    Modes of a wrong pose, or a mode missing from the basis, break both."""
    system, arm = undamped
    r = simulate(system, arm=arm, k=2, f1=F1, tres=2.0, full_history=True, **MOVE)
    first = r.window[0]
    M, K, _ = arm.matrices(tuple(r.motion.joint_angles[:, first]))
    u, v = r.history.u[first:], r.history.v[first:]
    energy = 0.5 * np.einsum("ti,ij,tj->t", v, M, v) + 0.5 * np.einsum("ti,ij,tj->t", u, K, u)
    assert np.max(np.abs(energy - energy[0])) < 1e-9 * energy[0]
    run = converged.converged_motion(arm, r.joint_motion, r.case.start, system.dt, np.arange(arm.n_dofs),
                                     stiffening=True)
    if run.schedule.step != r.step:  # the result was refined (its estimate above RELATIVE_TARGET of the RMS)
        run = converged.converged_motion(arm, r.joint_motion, r.case.start, system.dt, np.arange(arm.n_dofs),
                                         stiffening=True, plan=converged.finer(run.schedule, system.dt))
    assert run.schedule.step == r.step
    at_tm = 0.5 * run.v_end @ M @ run.v_end + 0.5 * run.u_end @ K @ run.u_end
    assert energy[0] == pytest.approx(at_tm, rel=1e-9)


def test_three_link_k2_leaves_less_residual_than_k1_without_damping(undamped):
    """The deceleration-time rule on three links, without damping too (so not the damping's doing)."""
    system, arm = undamped
    k1, k2 = (simulate(system, arm=arm, k=k, f1=F1, tres=1.0, **MOVE).rms_residual for k in (1, 2))
    assert k2 < 0.1 * k1


# ------------------------------------------------------------------------------------------------ files
@pytest.fixture(scope="module")
def arm3_small():
    return build_model("arm3", model="exact", elements=(4, 4, 4))


def test_a_saved_three_link_move_replays_its_rms(arm3_small, tmp_path):
    """Saved at dt/8 (t,theta1..theta3,omega1..omega3) and replayed: 2.9e-6 relative (measured, k = 1 from
    10,20,-30; the trapezoid's speed kinks are rounded over one sample, as for two links)."""
    r = simulate("arm3", arm=arm3_small, case=None, start=(10.0, 20.0, -30.0), move=(60.0, 90.0, 45.0), k=1)
    path = tmp_path / "arm3.csv"
    save_motion(path, r.joint_motion, r.case.start, arm3_small.system.dt / 8)
    assert path.read_text().splitlines()[0] == ",".join(columns(3)) == "t,theta1,theta2,theta3,omega1,omega2,omega3"
    saved = read_profile(path)
    assert saved.joints == 3 and saved.start_deg == pytest.approx((10.0, 20.0, -30.0), abs=1e-12)
    q = simulate_motion(arm3_small, saved.motion, saved.start)
    assert q.rms_residual == pytest.approx(r.rms_residual, rel=1e-5)


def test_three_link_csv_export_and_profile_from_the_command_line(tmp_path, capsys):
    out, traj = tmp_path / "run.csv", tmp_path / "traj.csv"
    argv = ["simulate", "--system", "arm3", "--elements", "4,4,4", "--from", "0,0,0", "--move", "60,90,45",
            "--tres", "1"]
    assert main([*argv, "--csv", str(out), "--export", str(traj), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    header = out.read_text().splitlines()[0]
    assert header == "t_s,sensor_acc_m_s2,tip_deflection_m,joint1_torque_Nm,joint2_torque_Nm,joint3_torque_Nm"
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (s["n_samples"], 6) and np.all(np.isfinite(data))
    tr = read_export_csv(traj)
    assert traj.read_text().splitlines()[0] == ",".join(csv_columns(3)) and tr.position.shape[0] == 3
    assert np.allclose(np.rad2deg(tr.position[:, -1] - tr.position[:, 0]), [60.0, 90.0, 45.0])
    replay = simulate_motion(build_model("arm3", model="stepped", elements=(4, 4, 4)),
                             sampled_motion(tr.t, tr.position - tr.position[:, :1], tr.velocity),
                             tuple(tr.position[:, 0]), tres=1.0)
    assert replay.rms_residual == pytest.approx(s["rms_residual"], rel=0.03)  # 1 kHz samples: measured -3.2e-5
    profile = tmp_path / "arm3.csv"
    save_motion(profile, trapezoid_motion(deceleration_time_profile(3.0, s["f1_target_hz"], 1),
                                          np.radians([60.0, 90.0, 45.0])), (0.0, 0.0, 0.0), 0.0025 / 8)
    assert main(["simulate", "--system", "arm3", "--elements", "4,4,4", "--profile", str(profile), "--tres", "1",
                 "--json"]) == 0
    replayed = json.loads(capsys.readouterr().out)
    assert replayed["rms_residual"] == pytest.approx(s["rms_residual"], rel=1e-5)  # measured -2.8e-6
    assert replayed["move_deg"] == pytest.approx([60.0, 90.0, 45.0], abs=1e-9)


@pytest.mark.parametrize("system, text, message", [
    ("sy1", "t,theta1,theta2,theta3,omega1,omega2,omega3\n0,0,0,0,0,0,0\n0.5,0.5,0.5,0.5,2,2,2\n1,1,1,1,0,0,0\n",
     "a profile of 3 joints; the arm sy1 has 2 links"),
    ("arm3", "t,theta1,theta2,theta3,omega1,omega2\n0,0,0,0,0,0\n1,1,1,1,0,0\n", "missing column(s) omega3"),
    ("arm3", "t,theta1,theta2,theta3,omega1,omega2,omega3\n0,0,0,0,0,0,0\n1,1,1,1,0,0,2\n",
     "must end at rest, but omega3 = 2 deg/s"),
])
def test_bad_n_joint_profiles_are_refused_in_one_line(tmp_path, capsys, system, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    assert main(["simulate", "--system", system, "--profile", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_the_numpy_step_loop_is_the_compiled_one_on_three_links(monkeypatch):
    """The fallback without a compiler (double precision, the same algorithm), stiffening on, with a middle link
    of one element: the RMS and the signal to 1e-10 (measured 1.4e-14 and 7.5e-12 of the peak at tm = 1.5 s;
    the test runs tm = 1 s)."""
    from taperarm.core.jit import compiler
    from taperarm.transient import newmark_fast

    if compiler() is None:
        pytest.skip("no C compiler: nothing compiled to compare the numpy loop with")
    arm = build_model("arm3", model="exact", elements=(3, 1, 2))
    kw = dict(arm=arm, k=2, f1=F1, tres=0.5, **dict(MOVE, tm=1.0))
    compiled = simulate("arm3", **kw)
    monkeypatch.setattr(newmark_fast, "_library", lambda: None)
    numpy_loop = simulate("arm3", **kw)
    assert numpy_loop.rms_residual == pytest.approx(compiled.rms_residual, rel=1e-10)
    assert _peak_relative(numpy_loop.signal, compiled.signal) < 1e-10
