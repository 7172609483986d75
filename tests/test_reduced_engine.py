"""The reduced-order transient engine (taperarm.transient.reduced_engine): Sim2, robustness, its parts, refusals.

The comparison with the full model on the 40 sy1 cells of Tables 5.10/5.11 is in tests/test_transient_converged.py
(it reuses that module's full-order runs)."""
import numpy as np
import pytest

import taperarm.transient.reduced_engine as engine
from taperarm.core.errors import TaperarmError
from taperarm.model.arm import build_model
from taperarm.model.poses import load_case
from taperarm.transient.free_vibration import free_responses
from taperarm.transient.profiles import TrapezoidalProfile, deceleration_time_profile
from taperarm.transient.simulation import simulate, target_f1


@pytest.fixture(scope="module")
def sy2():
    return build_model("sy2", model="stepped")


@pytest.fixture(scope="module")
def sy1():
    return build_model("sy1", model="exact")


def test_sim2_within_one_percent_of_the_full_model(sy2):
    """Table 5.10's Sim2 grid (sy2, 16 cells): the reduced engine within 1 % of the full model (measured: max
    1.8e-4, sy2 FR k = 1 the one cell where the estimate, 1.6e-5 of the RMS, falls short of the error, 3.4e-5)."""
    for case in ("FF", "FS", "FR", "SR"):
        f1 = target_f1(sy2, load_case(case))
        for k in (1, 2, 3, 4):
            profile = deceleration_time_profile(3.0, f1, k)
            full = simulate("sy2", arm=sy2, case=case, k=k, profile=profile).rms_residual
            red = simulate("sy2", arm=sy2, case=case, k=k, profile=profile, engine="reduced")
            assert abs(red.rms_residual / full - 1) <= 1e-2, (case, k)
            assert red.reduction_error_estimate <= 1e-2 * red.rms_residual, (case, k)


@pytest.mark.parametrize("case,k", [("FS", 2), ("FR", 2), ("FF", 4)])
def test_switching_time_shifts_move_no_rms(sy1, case, k):
    """Shifting every switching time by +-1e-12 s moves the reduced RMS by < 1e-9 relative (the steps land on the
    switching instants and the loads are the pieces' own)."""
    base = deceleration_time_profile(3.0, target_f1(sy1, load_case(case)), k)
    r = simulate("sy1", arm=sy1, case=case, k=k, profile=base, engine="reduced").rms_residual
    for shift in (1e-12, -1e-12):
        q = simulate("sy1", arm=sy1, case=case, k=k, engine="reduced",
                     profile=TrapezoidalProfile(base.tacc + shift, base.tcon, base.tdec)).rms_residual
        assert abs(q - r) <= 1e-9 * r


def test_stiffening_off_matches_the_full_model_without_it(sy1):
    """Without the geometric stiffening the reduced engine follows the full model without it (FR k = 2, the cell
    where the stiffening matters most: 3.6 % here), and the two engines' stiffening effects agree."""
    kw = dict(case="FR", k=2)
    full = {s: simulate("sy1", arm=sy1, stiffening=s, **kw).rms_residual for s in (True, False)}
    red = {s: simulate("sy1", arm=sy1, stiffening=s, engine="reduced", **kw) for s in (True, False)}
    assert not red[False].stiffening and red[True].stiffening
    assert abs(red[False].rms_residual / full[False] - 1) <= 1e-3
    assert abs(red[True].rms_residual / full[True] - 1) <= 1e-3
    effect_full, effect_red = full[True] / full[False] - 1, red[True].rms_residual / red[False].rms_residual - 1
    assert abs(effect_full) > 1e-2 and abs(effect_red - effect_full) <= 2e-3


def test_records_are_the_full_engines(sy1):
    """The result records what the full engine records: the same residual window and sample times, the sensor
    signal there within 2 % of the full one's peak (the first samples carry the modes the basis lacks), the
    RMS the signal's, and the recorded DOFs (tip deflection, joint torques) close to the full ones."""
    full = simulate("sy1", arm=sy1, case="FR", k=1)
    red = simulate("sy1", arm=sy1, case="FR", k=1, engine="reduced")
    fw, rw = full.signal[full.window[0]:], red.signal[red.window[0]:]
    assert np.array_equal(full.t[full.window[0]:], red.t[red.window[0]:])
    assert np.abs(fw - rw).max() <= 2e-2 * np.abs(fw).max()
    assert red.rms_residual == pytest.approx(np.sqrt(np.mean(rw**2)), rel=1e-14)
    for f, r in ((full.tip_deflection, red.tip_deflection), (full.joint_torques[1], red.joint_torques[1])):
        assert np.abs(f[full.window[0]:] - r[red.window[0]:]).max() <= 2e-2 * np.abs(f).max()
        moving = red.t[:red.window[0]]
        fm = np.interp(moving, full.t[:full.window[0] + 1], f[:full.window[0] + 1])
        assert np.abs(fm - r[:red.window[0]]).max() <= 2e-2 * np.abs(f).max()


def test_numpy_step_loop_is_the_compiled_one(sy1, monkeypatch):
    """The numpy fallback (no compiler) and the compiled step loop give the same end state to round-off."""
    c = load_case("FR")
    rarm = engine.reduced_arm(sy1, c.start[1], c.target[1])
    from taperarm.transient.motions import trapezoid_motion

    motion = trapezoid_motion(deceleration_time_profile(3.0, 4.35, 2), c.move)
    compiled = engine.integrate(rarm, motion, c.start, engine.RATE)
    monkeypatch.setattr(engine, "_library", lambda: None)
    plain = engine.integrate(rarm, motion, c.start, engine.RATE)
    scale = np.abs(compiled.eta).max()
    assert np.abs(compiled.eta - plain.eta).max() <= 1e-9 * scale
    assert np.abs(compiled.etadd - plain.etadd).max() <= 1e-9 * np.abs(compiled.etadd).max()


def test_residual_phase_is_the_reduced_modes_closed_form(sy1):
    """At the target pose the reduced matrices are Mr = I, Kr = diag(ω²) and the damping a I + b Kr: the residual
    phase of the closed form is exact for them (checked against the reduced equation's residual at rest)."""
    from taperarm.model import reduced

    c = load_case("FS")
    rarm = engine.reduced_arm(sy1, c.start[1], c.target[1])
    red = rarm.red
    B = reduced.trig(red.phi_target)
    M, C = reduced.combine(red.mass, B), reduced.combine(red.velocity["1"], B)
    r = red.size
    assert np.abs(M - np.eye(r)).max() <= 1e-12
    a, b = sy1.system.rayleigh_alpha, sy1.system.rayleigh_beta
    np.testing.assert_allclose(C, a * np.eye(r) + b * np.diag(rarm.omega**2), atol=1e-9 * np.abs(C).max())
    modes = engine._target_records(sy1, rarm, np.arange(3), (c.target[0], sum(c.target)), sum(c.target))
    rng = np.random.default_rng(0)
    eta0, etad0 = rng.normal(size=(2, r))
    s = np.linspace(0.0, 0.05, 11)
    modal = type(modes)(modes.omega, modes.zeta, np.eye(r), modes.mass)
    U, V, A = free_responses(modal, [(eta0, etad0)], s, np.arange(r))[0]
    resid = A + V * (2 * modes.zeta * modes.omega) + U * modes.omega**2
    assert np.abs(resid).max() <= 1e-8 * np.abs(A).max()


def test_refusals(sy1, fails, tmp_path):
    """Bad input: one line, the offending value named (API: TaperarmError; CLI: exit 2)."""
    with pytest.raises(TaperarmError, match="'quick'"):
        simulate("sy1", arm=sy1, case="FF", engine="quick")
    with pytest.raises(TaperarmError, match="--thesis"):
        simulate("sy1", case="FF", thesis=True, engine="reduced")
    with pytest.raises(TaperarmError, match="dt"):
        simulate("sy1", arm=sy1, case="FF", engine="reduced", dt=1e-3)
    with pytest.raises(TaperarmError, match="newmark"):
        simulate("sy1", arm=sy1, case="FF", engine="reduced", scheme="newmark")
    fails(["simulate", "--engine", "reduced", "--thesis"], "--thesis", "--engine reduced")
    fails(["table", "--engine", "reduced", "--thesis"], "--thesis", "--engine reduced")
    grid = tmp_path / "g.toml"
    grid.write_text('engine = "reduced"\nthesis = true\n[axes]\ncase = ["FF"]\n')
    fails(["sweep", str(grid), "--out", str(tmp_path / "o.csv")], "engine", "thesis")
    grid.write_text('engine = "quick"\n[axes]\ncase = ["FF"]\n')
    fails(["sweep", str(grid), "--out", str(tmp_path / "o.csv")], "'quick'")


def test_closed_form_power_is_the_sampled_sum(sy1):
    """free_vibration.sampled_power: the sum of the squared samples in closed form (geometric series of the
    sampled damped exponentials) equals the sum over free_responses' samples — the reduced modes of FR hold
    underdamped and overdamped ones (zeta up to 1.9); a critically damped mode takes the sampled path."""
    from taperarm.transient.free_vibration import ModalBasis, sampled_power

    c = load_case("FR")
    rarm = engine.reduced_arm(sy1, c.start[1], c.target[1])
    modes = engine._target_records(sy1, rarm, np.arange(3), (c.target[0], sum(c.target)), sum(c.target))
    assert (modes.zeta > 1).any() and (modes.zeta < 1).any()
    rng = np.random.default_rng(2)
    state = tuple(rng.normal(size=(2, rarm.red.size)))
    for rate, count in ((400.0, 1601), (1000.0, 37), (50.0, 1)):
        y = free_responses(modes, [state], np.arange(count) / rate, np.array([3]))[0][2][:, 0]
        assert sampled_power(modes, state, 3, rate, count) == pytest.approx(y @ y, rel=1e-13)
    critical = ModalBasis(np.array([10.0, 30.0]), np.array([1.0, 0.05]), np.array([[1.0, 0.5]]), np.eye(2))
    y = free_responses(critical, [(np.ones(2), -np.ones(2))], np.arange(200) / 100.0, np.array([0]))[0][2][:, 0]
    assert sampled_power(critical, (np.ones(2), -np.ones(2)), 0, 100.0, 200) == pytest.approx(y @ y, rel=1e-13)


def test_samples_and_estimate_are_computed_on_first_access(sy1):
    """A reduced run computes its RMS at once and its samples and error estimate only when read (each once);
    what it then reports is what an eager run gives: summary() carries the estimate."""
    r = simulate("sy1", arm=sy1, case="FS", k=2, engine="reduced")
    run = r.run
    assert "_errors" not in run.__dict__ and "_samples" not in run.__dict__
    summary = r.summary()
    assert "_errors" in run.__dict__ and summary["reduction_error_estimate"] == r.reduction_error_estimate > 0
    assert summary["time_error_estimate"] == r.time_error_estimate <= r.reduction_error_estimate
    assert "_samples" not in run.__dict__
    first, last = r.window
    assert r.signal.size == r.t.size == last + 1 and "_samples" in run.__dict__
    assert r.rms_residual == pytest.approx(np.sqrt(np.mean(r.signal[first:] ** 2)), rel=1e-14)
