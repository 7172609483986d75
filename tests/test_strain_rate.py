"""The strain-rate damping (``damping="strain-rate"``, transient/strain_rate.py): its physics (a deformed shape
turning rigidly with the arm is not damped by it, and is by the thesis's C u̇), nothing at rest, the compiled
loop and its numpy twin against the dense references, and the measured effect against the independent
nonlinear references (validation/results.json, validation/results_nlink.json)."""
import functools
import json
from pathlib import Path

import numpy as np
import pytest

from taperarm import build_model
from taperarm.cli import main
from taperarm.core.errors import TaperarmError
from taperarm.model.axes import link_axes_to_global
from taperarm.study.sweep.grid import load_grid
from taperarm.transient import newmark_fast, stiffening, strain_rate
from taperarm.transient.kinematics import RigidMotion
from taperarm.transient.newmark import NewmarkCoefficients
from taperarm.transient.profiles import TrapezoidalProfile
from taperarm.transient.simulation import simulate

VALIDATION = Path(__file__).resolve().parents[1] / "validation"
EXUDYN = {(r["case"], r["k"]): r["exudyn"] for r in json.loads((VALIDATION / "results.json").read_text())["table"]}
NLINK = json.loads((VALIDATION / "results_nlink.json").read_text())["transient"]
ARM3_MOVE = dict(case=None, start=tuple(NLINK["move"]["start"]), move=tuple(NLINK["move"]["move"]),
                 tm=NLINK["move"]["tm"], tres=NLINK["move"]["tres"], f1=NLINK["f1_target_hz"])


def _turning(arm, q, omegas, t):
    """A rigid motion of the links at the pose ``q`` (joint angles) turning at the absolute rates ``omegas``."""
    angles = np.cumsum(q)[:, None] + np.asarray(omegas)[:, None] * np.atleast_1d(t)[None, :]
    return RigidMotion(np.atleast_1d(t), angles, np.repeat(np.asarray(omegas, float)[:, None], angles.shape[1], 1),
                       np.zeros_like(angles))


@pytest.mark.parametrize("system, elements", [("sy1", (3, 4)), ("arm3", (2, 3, 2))])
def test_a_deformed_shape_turning_rigidly_is_damped_by_rayleigh_only(system, elements):
    """The whole arm, deformed, turning rigidly at ω about the shoulder: u(t) = Pᵀ(t) q with q fixed in the
    links' axes.  Its strain does not change, so the strain-rate damping force βK u̇ + K_D u vanishes (to the
    central difference's O(h²), measured 1e-10 of βK u̇), while the thesis's βK u̇ does not (the velocity
    ω J u of the turning shape)."""
    arm = build_model(system, model="exact", elements=elements)
    n_links = arm.layout.n_links
    q_pose = np.deg2rad([30.0, -50.0, 70.0][:n_links])
    q = np.random.default_rng(1).normal(scale=1e-3, size=arm.n_dofs)
    omega, h = 0.8, 1e-5

    def u_at(t):
        rigid = _turning(arm, q_pose, [omega] * n_links, t)
        return link_axes_to_global(arm.layout, q[None, :], *rigid.angles)[0]

    u, udot = u_at(0.0), (u_at(h) - u_at(-h)) / (2 * h)
    rigid = _turning(arm, q_pose, [omega] * n_links, 0.0)
    beta = arm.system.rayleigh_beta
    thesis = beta * (arm.stiffness(tuple(q_pose)) @ udot)
    objective = thesis + strain_rate.dense_correction(arm, rigid, 0) @ u
    assert np.linalg.norm(objective) < 1e-8 * np.linalg.norm(thesis)


def test_links_turning_at_different_rates_strain_only_the_joint_elements():
    """sy1, link 2 turning faster than link 1, a shape fixed in the links' axes: only the joint element (link
    2's first, whose root is link 1's end) is strained by the relative turning, so the strain-rate force is
    nonzero and confined to its DOFs; the thesis's force is everywhere."""
    arm = build_model("sy1", model="exact", elements=(3, 4))
    q_pose, rates = np.deg2rad([20.0, 40.0]), [0.5, 1.7]
    q = np.random.default_rng(2).normal(scale=1e-3, size=arm.n_dofs)
    h = 1e-5

    def u_at(t):
        return link_axes_to_global(arm.layout, q[None, :], *_turning(arm, q_pose, rates, t).angles)[0]

    u, udot = u_at(0.0), (u_at(h) - u_at(-h)) / (2 * h)
    beta = arm.system.rayleigh_beta
    thesis = beta * (arm.stiffness(tuple(q_pose)) @ udot)
    objective = thesis + strain_rate.dense_correction(arm, _turning(arm, q_pose, rates, 0.0), 0) @ u
    joint = arm.element_dofs[arm.layout.first_element(2)]
    elsewhere = np.setdiff1d(np.arange(arm.n_dofs), joint)
    assert np.linalg.norm(objective[joint]) > 1e-3 * np.linalg.norm(thesis)
    assert np.linalg.norm(objective[elsewhere]) < 1e-8 * np.linalg.norm(thesis)


def test_at_rest_the_option_is_nothing():
    """No rates, no K_D: the dense correction is None, and the compiled loop with the strain-rate data of a
    motion at rest (an arm vibrating freely from a nonzero acceleration) is bit-identical to the plain loop."""
    arm = build_model("arm3", model="exact", elements=(2, 3, 2))
    n = arm.n_dofs
    rest = RigidMotion.at_rest(np.arange(200) * 1e-3, 0.3, 0.9, 1.4)
    assert strain_rate.dense_correction(arm, rest, 5) is None
    pos = newmark_fast.mass_plan(arm).pos
    kd = stiffening.step_stiffening(arm, pos, rest, geometric=False, strain_rate=True)
    assert np.all(kd.row == -1)
    a0 = np.random.default_rng(3).normal(size=n)
    coeffs = NewmarkCoefficients(0.0, 1e-3)
    runs = [newmark_fast.integrate_fast(arm, rest.joint_angles, np.zeros((1, n)), coeffs, a0, stiffening=s)
            for s in (None, kd)]
    assert np.any(runs[0].a != 0)
    for field in ("u", "v", "a"):
        assert np.array_equal(getattr(runs[0], field), getattr(runs[1], field))


@pytest.fixture(scope="module")
def sy1_small():
    return build_model("sy1", model="exact", elements=(4, 6))


def test_fast_path_with_the_strain_rate_damping_is_the_dense_reference(sy1_small):
    """sy1 FR k = 2 (the cancelling move), stiffening and strain-rate damping: the compiled loop (K_G + K_D in its
    fixed-point iteration) against the dense reference, which adds K_D to K and solves.  RMS within 1e-9
    (measured 2.6e-11); the option itself moves the RMS by 5.5e-4 here."""
    run = functools.partial(simulate, "sy1", arm=sy1_small, case="FR", k=2)
    fast, ref = run(damping="strain-rate"), run(damping="strain-rate", backend="reference")
    assert fast.rms_residual == pytest.approx(ref.rms_residual, rel=1e-9)
    assert abs(fast.rms_residual / run().rms_residual - 1) > 1e-4
    assert fast.damping == "strain-rate" and fast.summary()["damping"] == "strain-rate"


def test_thirtyfold_strain_rate_term_on_three_links_fast_and_reference_agree(monkeypatch):
    """arm3 (the joint elements of two joints), K_D × 30 on both backends and no stiffening, so that a
    formulation difference between them could not hide under their round-off: a short move (tm = 1.5 s), the
    RMS moves by +1.6e-3 (against -4.5e-5 at the true size) and the backends agree to 1e-9 (measured 1.3e-11)."""
    arm = build_model("arm3", model="exact", elements=(3, 3, 3))
    run = functools.partial(simulate, "arm3", arm=arm, stiffening=False, k=2, **dict(ARM3_MOVE, tm=1.5, tres=1.0))
    plain = run()
    monkeypatch.setattr(strain_rate, "step_rates", lambda model, rigid: 30 * model.system.rayleigh_beta
                        * np.ascontiguousarray(np.asarray(rigid.omegas, float).T))
    monkeypatch.setattr(stiffening, "step_rates", strain_rate.step_rates)
    dense = strain_rate.dense_correction

    def thirtyfold(*args):
        m = dense(*args)
        return None if m is None else 30 * m
    monkeypatch.setattr(strain_rate, "dense_correction", thirtyfold)
    fast, ref = run(damping="strain-rate"), run(damping="strain-rate", backend="reference")
    assert abs(fast.rms_residual / plain.rms_residual - 1) > 1e-3
    assert fast.rms_residual == pytest.approx(ref.rms_residual, rel=1e-9)


def test_numpy_twin_is_the_compiled_loop(sy1_small, monkeypatch):
    """Without a compiler the numpy step loop runs the same iteration (double precision): a short FR move,
    stiffening and strain-rate damping, within 1e-9 of the compiled loop's RMS (measured 1.4e-12)."""
    run = functools.partial(simulate, "sy1", arm=sy1_small, case="FR", tres=1.0, damping="strain-rate",
                            profile=TrapezoidalProfile(0.4, 0.4, 0.4))
    compiled = run()
    monkeypatch.setattr(newmark_fast, "_library", lambda: None)
    assert run().rms_residual == pytest.approx(compiled.rms_residual, rel=1e-9)


@pytest.fixture(scope="module")
def sy1_cells():
    """The three sy1 Table 5.10 cells (exact, tm = 3 s, default mesh) the strain-rate term moves most, with both
    dampings."""
    arm = build_model("sy1", model="exact")
    return {cell: [simulate("sy1", arm=arm, case=cell[0], k=cell[1], damping=d).rms_residual
                   for d in strain_rate.DAMPINGS] for cell in (("FS", 2.0), ("FR", 4.0), ("SR", 4.0))}


@pytest.mark.parametrize("cell, measured", [(("FS", 2.0), (-1.040, -1.008)), (("FR", 4.0), (-0.293, -0.181)),
                                            (("SR", 4.0), (0.282, 0.225))])
def test_the_strain_rate_damping_moves_sy1_cells_toward_the_nonlinear_reference(sy1_cells, cell, measured):
    """Against Exudyn (validation/results.json, its strain-rate damping): the relative differences in per cent
    (rayleigh, strain-rate), measured; every cell of Table 5.10 moves by at most 0.11 % (docs/validation.md)."""
    rayleigh, objective = sy1_cells[cell]
    ref = EXUDYN[cell]
    assert abs(objective - ref) < abs(rayleigh - ref)
    assert [100 * (x / ref - 1) for x in (rayleigh, objective)] == pytest.approx(measured, abs=0.002)


@pytest.fixture(scope="module")
def arm3_cells():
    arm = build_model("arm3", model="exact", elements=(4, 4, 4))
    return [[simulate("arm3", arm=arm, k=k, damping=d, **ARM3_MOVE).rms_residual for d in strain_rate.DAMPINGS]
            for k in (1, 2, 3, 4)]


@pytest.mark.parametrize("k, measured", [(1, (-0.293, -0.306)), (2, (-4.606, -4.605)), (3, (-0.032, -0.042)),
                                         (4, (-2.029, -1.887))])
def test_arm3_against_the_n_link_reference_with_both_dampings(arm3_cells, k, measured):
    """The three-link move (4 elements per link; 20 per link: -4.628 % and -4.627 % at k = 2) against the N-link
    reference: the strain-rate term moves k = 4 by +0.14 % toward it and leaves k = 2 where it was, 4.6 % low:
    it does not explain that cell's gap (the 3 % target, the xfail of tests/test_transient_nlink.py)."""
    ref = NLINK["cells"][k - 1]["rms"]
    got = [100 * (x / ref - 1) for x in arm3_cells[k - 1]]
    assert got == pytest.approx(measured, abs=0.002)
    if k == 2:
        assert got[1] < -3.0


@pytest.mark.parametrize("extra, message", [
    (["--thesis"], "the strain-rate damping is not part of the thesis formulation"),
    (["--scheme", "newmark"], "the strain-rate damping is built in the converged scheme"),
])
def test_where_the_option_is_not_built_it_is_refused_in_one_line(capsys, extra, message):
    assert main(["simulate", "--system", "sy1", "--case", "FR", "--damping", "strain-rate", *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err


def test_the_cli_names_the_damping(capsys):
    argv = ["--system", "sy1", "--model", "exact", "--elements", "2,3", "--tres", "0.5"]
    assert main(["simulate", *argv, "--case", "FR", "--damping", "strain-rate", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["damping"] == "strain-rate"
    assert main(["simulate", *argv, "--case", "FR", "--damping", "strain-rate"]) == 0
    assert "--damping strain-rate" in capsys.readouterr().out
    assert main(["table", *argv, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["damping"] == "rayleigh"


def test_a_sweep_grid_takes_the_damping(tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text('damping = "strain-rate"\n[axes]\ncase = ["FR"]\n')
    grid = load_grid(path)
    assert grid.damping == "strain-rate" and grid.settings()["damping"] == "strain-rate"
    path.write_text('[axes]\ncase = ["FR"]\n')
    assert "damping" not in load_grid(path).settings()  # the default keeps the digest of existing results
    path.write_text('damping = "strain-rate"\nthesis = true\n[axes]\ncase = ["FR"]\n')
    with pytest.raises(TaperarmError, match="not part of the thesis formulation"):
        load_grid(path)
    path.write_text('damping = "viscous"\n[axes]\ncase = ["FR"]\n')
    with pytest.raises(TaperarmError, match="unknown damping 'viscous'"):
        load_grid(path)


def test_the_iteration_with_k_d_takes_about_four_solves_a_step():
    """sy1 exact FR k = 1 (20 + 40 elements), stiffening and strain-rate damping: the spectral radius of
    α dt² S⁻¹ (K_G + K_D) is ~4e-4 at the peak rates (K_G alone ~4e-5), one solve more per step than K_G alone.
    Measured at dt, dt/2, dt/4: 4.45, 4.19, 4.01 solves per step, at most 5 (K_G alone 3.77, 3.51, 3.07)."""
    from taperarm.model.poses import load_case
    from taperarm.transient.converged import integrate_motion
    from taperarm.transient.motions import trapezoid_motion
    from taperarm.transient.profiles import deceleration_time_profile
    from taperarm.transient.simulation import recorded_dofs, target_f1
    arm = build_model("sy1", model="exact")
    case = load_case("FR")
    motion = trapezoid_motion(deceleration_time_profile(3.0, target_f1(arm, case), 1), case.move)
    for refine in (1, 4):
        counts = {sr: integrate_motion(arm, motion, case.start, arm.system.dt, recorded_dofs(arm), refine=refine,
                                       stiffening=True, strain_rate=sr).stiffening_solves for sr in (False, True)}
        (plain, _, steps), (total, most, steps_kd) = counts[False], counts[True]
        assert steps == steps_kd and total / steps <= 4.6 and most <= 5
        assert total > plain
