"""The strain-rate damping in the reduced model (taperarm.model.reduced, ``strain_rate=True``): its projected K_D
against the full-order one (transient/strain_rate.py) at random angles, two and three links; the reduced engine
and the optimal-control problem with ``damping="strain-rate"``."""
import json
import types

import numpy as np
import pytest

import taperarm.model.reduced as reduced
import taperarm.optimal as optimal
from taperarm.cli import main
from taperarm.core.errors import TaperarmError
from taperarm.model.arm import build_model
from taperarm.model.axes import link_axes_matrix
from taperarm.model.poses import load_case
from taperarm.optimal.problem import reduced_model
from taperarm.optimal.studies import verification_options
from taperarm.transient import strain_rate
from taperarm.transient.profiles import deceleration_time_profile
from taperarm.transient.simulation import simulate, target_f1


@pytest.fixture(scope="module")
def sy1():
    return build_model("sy1", "exact")


@pytest.fixture(scope="module")
def arm3():
    return build_model("arm3", "exact", elements=(4, 4, 4))


def _projected_full_order_kd(arm, X, relative, link):
    """(T X)ᵀ P K_D Pᵀ (T X) of a unit absolute rate of ``link`` (0-based), K_D the full-order dense correction
    (global axes) at the pose (0.3, relative...), P its link-axes map."""
    relative = np.atleast_1d(np.asarray(relative, float))
    n = arm.layout.n_links
    omegas = np.zeros((n, 1))
    omegas[link] = 1.0
    pose = np.concatenate([[0.3], relative])
    rigid = types.SimpleNamespace(omegas=omegas, joint_angles=pose[:, None])
    KD = strain_rate.dense_correction(arm, rigid, 0)
    P = link_axes_matrix(arm.layout, *np.cumsum(pose))
    T = reduced.relative_operators(arm, relative).T @ X
    return T.T @ P @ KD @ P.T @ T


def _check_against_full_order(arm, plain, with_kd, poses):
    """S_(ω_l) of ``with_kd`` is that of ``plain`` plus the projected full-order K_D of ω_l at every pose (to 1e-12
    of its largest entry); every other term, and the basis, bit for bit the plain model's."""
    assert with_kd.strain_rate and not plain.strain_rate
    assert np.array_equal(with_kd.basis, plain.basis) and np.array_equal(with_kd.mass, plain.mass)
    for part in ("velocity", "load"):
        assert all(np.array_equal(getattr(with_kd, part)[m], A) for m, A in getattr(plain, part).items())
    rates = reduced.rate_names(arm.layout.n_links)[0]
    for m in set(plain.position) - set(rates):
        assert np.array_equal(with_kd.position[m], plain.position[m]), m
    for relative in poses:
        B = reduced.basis_values(plain.frequencies, relative)
        for link, m in enumerate(rates):
            direct = _projected_full_order_kd(arm, plain.basis, relative, link)
            got = reduced.combine(with_kd.position[m], B) - reduced.combine(plain.position[m], B)
            assert np.abs(direct).max() > 0
            np.testing.assert_allclose(got, direct, atol=1e-12 * np.abs(direct).max())


def test_two_link_projected_kd_is_the_full_order_one_at_any_angle(sy1):
    plain = reduced.reduce(sy1, 0.0, np.deg2rad(170.0), 3)
    with_kd = reduced.reduce(sy1, 0.0, np.deg2rad(170.0), 3, strain_rate=True)
    _check_against_full_order(sy1, plain, with_kd, np.random.default_rng(5).uniform(-np.pi, np.pi, 3))


def test_three_link_projected_kd_is_the_full_order_one_at_any_angles(arm3):
    """Within the pair-angle basis (the fit of :func:`reduced.pose_components` is checked there too)."""
    start, target = np.zeros(2), np.deg2rad([90.0, 45.0])
    plain = reduced.reduce(arm3, start, target)
    with_kd = reduced.reduce(arm3, start, target, strain_rate=True)
    _check_against_full_order(arm3, plain, with_kd, np.random.default_rng(6).uniform(-np.pi, np.pi, (3, 2)))


def test_link_stiffnesses_sum_to_the_link_axes_stiffness_without_the_springs(sy1):
    frame = reduced.RelativeFrame(sy1)
    K = frame.matrices(0.9)[1]
    parts = frame.link_stiffnesses(0.9)
    springs = K - sum(parts)
    rotations = np.ones(sy1.n_dofs, bool)
    rotations[np.concatenate(sy1.layout.node_pairs()).ravel()] = False
    assert np.abs(springs[~rotations]).max() <= 1e-12 * np.abs(K).max()  # the springs act on rotations only
    assert np.abs(parts[0] - frame.link_stiffnesses(-2.0)[0]).max() == 0  # link 1 has no joint element
    assert np.abs(parts[1] - frame.link_stiffnesses(-2.0)[1]).max() > 1e-3 * np.abs(parts[1]).max()


@pytest.mark.parametrize("case,k", [("FR", 4), ("FS", 2)])
def test_reduced_engine_moves_with_the_damping_as_the_full_model(sy1, case, k):
    """sy1 exact, tm = 3 s: the strain-rate damping changes the reduced RMS by what it changes the full model's
    (measured: FR k = 4 +5.37e-4 against +5.46e-4 m/s², FS k = 2 +1.06e-4 against +1.06e-4), and the reduced RMS
    with it stays within 3e-4 of the full model's (measured 2.8e-5, 2.1e-4)."""
    profile = deceleration_time_profile(3.0, target_f1(sy1, load_case(case)), k)
    runs = {(e, d): simulate("sy1", arm=sy1, case=case, k=k, profile=profile, engine=e, damping=d).rms_residual
            for e in ("full", "reduced") for d in strain_rate.DAMPINGS}
    full = runs["full", "strain-rate"] - runs["full", "rayleigh"]
    red = runs["reduced", "strain-rate"] - runs["reduced", "rayleigh"]
    assert abs(full) > 1e-4 * runs["full", "rayleigh"]
    assert abs(red - full) <= 0.05 * abs(full), (red, full)
    assert abs(runs["reduced", "strain-rate"] / runs["full", "strain-rate"] - 1) <= 3e-4


def test_the_reduced_engine_takes_the_damping_at_the_cli(capsys):
    argv = ["simulate", "--system", "sy1", "--model", "exact", "--elements", "2,3", "--tres", "0.5", "--case", "FR",
            "--engine", "reduced", "--json"]
    assert main(argv + ["--damping", "strain-rate"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["damping"] == "strain-rate" and out["engine"] == "reduced"
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["rms_residual"] != out["rms_residual"]


def test_the_ocp_takes_the_damping_into_its_model_and_its_verification(sy1):
    assert optimal.OcpSettings().damping == "rayleigh"  # the default: the thesis's
    settings = optimal.OcpSettings(damping="strain-rate")
    assert verification_options(settings) == {"backend": "fast", "stiffening": True, "damping": "strain-rate"}
    assert verification_options(optimal.OcpSettings()) == {"backend": "fast", "stiffening": True}
    move = np.deg2rad([90.0, 170.0])
    assert reduced_model(sy1, (0.0, 0.0), move, settings).strain_rate
    assert not reduced_model(sy1, (0.0, 0.0), move).strain_rate
    with pytest.raises(TaperarmError, match="unknown damping 'viscous'"):
        optimal.OcpSettings(damping="viscous")
