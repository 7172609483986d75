"""The transient analysis of an arm of N links (the converged scheme): the N-link axial forces against a free
body and a split link, the loads against the
consistent mass matrix, the deceleration-time rule on a three-link move and the independent Exudyn N-link
reference (validation/results_nlink.json) on the compiled fast path, and the one-line refusals.  The fast path
against the reference: tests/test_transient_nlink_fast.py."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from taperarm import build_model, load_system
from taperarm.cli import main
from taperarm.model.geometric import axial_forces, element_resultant, link_axial_forces
from taperarm.transient.kinematics import RigidMotion, joint_accelerations, link_point_acceleration
from taperarm.transient.loads import inertia_loads_direct, rigid_nodal_accelerations
from taperarm.transient.simulation import simulate
from test_nlink import _split_last_link

REFERENCE = json.loads((Path(__file__).resolve().parents[1] / "validation" / "results_nlink.json").read_text())
MOVE = REFERENCE["transient"]["move"]
F1 = REFERENCE["transient"]["f1_target_hz"]


def _random_motion(n, seed):
    rng = np.random.default_rng(seed)
    q, w, a = rng.normal(size=(3, n))
    return q, RigidMotion(np.zeros(1), np.cumsum(q)[:, None], w[:, None], a[:, None])


def test_n_link_axial_forces_are_the_free_body_of_everything_outboard():
    """At the start of every element the axial force is minus the inertia resultant of all the mass beyond it
    (links, motors, payload) projected on the link: computed here from the global rigid accelerations."""
    arm = build_model("arm3", "exact", elements=(3, 3, 3))
    q, m = _random_motion(3, 3)
    coef = link_axial_forces(arm, q[1:, None], m.omegas, m.alphas)[0]
    el, lengths = arm.elements, [link.length for link in arm.system.links]
    jx, jy = joint_accelerations(m, lengths)
    bx, by = link_point_acceleration(m, lengths, 2, np.array([lengths[2]]))
    for e0 in range(el.count):
        link = el.link[e0] - 1
        F = -arm.system.tip.mass * np.array([bx[0, 0], by[0, 0]])
        for e in range(e0, el.count):
            i = el.link[e] - 1
            a0 = np.ravel(link_point_acceleration(m, lengths, i, np.array([el.x_start[e]])))
            a1 = np.ravel(link_point_acceleration(m, lengths, i, np.array([el.x_start[e] + el.length[e]])))
            F -= element_resultant(el.rho, el.A1[e], el.length[e], el.alpha[e], a0, a1 - a0, el.beta[e])
        for j in range(link + 2, 4):  # the motors of the joints beyond this link's root
            F -= arm.system.links[j - 1].motor_mass * np.array([jx[j - 1, 0], jy[j - 1, 0]])
        psi = m.angles[link, 0]
        assert coef[e0, 0] == pytest.approx(F[0] * math.cos(psi) + F[1] * math.sin(psi), rel=1e-12, abs=1e-14)


def test_a_collinear_split_link_carries_the_unsplit_axial_forces():
    sy1 = load_system("sy1")
    whole, split = build_model(sy1, "exact"), build_model(_split_last_link(sy1), "exact")
    phi, w2, a2, w3, a3 = np.random.default_rng(0).normal(size=(5, 7))
    expected = axial_forces(whole, phi, w2, a2, w3, a3)
    got = link_axial_forces(split, np.stack([phi, 0 * phi]), np.stack([w2, w3, w3]), np.stack([a2, a3, a3]))
    assert np.max(np.abs(got - expected)) < 1e-14 * np.max(np.abs(expected))


def test_n_link_inertia_loads_are_minus_the_mass_matrix_times_the_rigid_accelerations():
    arm = build_model("arm3", "exact", elements=(3, 3, 3))
    q, m = _random_motion(3, 5)
    acc = rigid_nodal_accelerations(arm, m)[0]
    f = inertia_loads_direct(arm, m)[0]
    expected = -arm.mass(tuple(q)) @ acc
    assert np.max(np.abs(f - expected)) < 1e-12 * np.max(np.abs(expected))


@pytest.fixture(scope="module")
def arm3_moves():
    """The reference's three-link move at k = 1..4 (4 elements per link: the exact element is mesh-converged
    there to 1e-4 of the RMS), stiffening on (the default), on the compiled fast path (the default)."""
    arm = build_model("arm3", model="exact", elements=(4, 4, 4))
    return [simulate("arm3", k=k, start=MOVE["start"], move=MOVE["move"], tm=MOVE["tm"], tres=MOVE["tres"],
                     f1=F1, arm=arm) for k in (1, 2, 3, 4)]


def test_the_deceleration_time_rule_works_on_three_links(arm3_moves):
    k1, k2 = arm3_moves[:2]
    assert k2.rms_residual < 0.1 * k1.rms_residual
    assert k1.stiffening and len(k1.peak_speeds) == 3
    assert k1.peak_speeds == pytest.approx([k1.profile.peak_speed(math.radians(d)) for d in MOVE["move"]])
    # the converged scheme's estimate within a tenth of its tolerance, 1e-3 relative + 1e-4 m/s^2 (measured: at
    # most 0.073 of it, k = 2; the error against a run at dt/4 0.012 of it)
    assert max(r.time_error_estimate / (1e-3 * r.rms_residual + 1e-4) for r in arm3_moves) < 0.1


@pytest.mark.parametrize("k, tolerance", [(1, 0.01), (2, 0.05), (3, 0.01), (4, 0.03)])
def test_three_link_residual_rms_against_the_exudyn_n_link_reference(arm3_moves, k, tolerance):
    """Measured: -0.29 %, -4.6 %, -0.03 %, -2.1 % (stiffening on): the linear model misses the 3 % of the
    issue at k = 2; its second-order correction meets it in every cell (tests/test_second_order.py)."""
    ref = REFERENCE["transient"]["cells"][k - 1]["rms"]
    assert arm3_moves[k - 1].rms_residual == pytest.approx(ref, rel=tolerance)


@pytest.mark.parametrize("extra, message", [
    (["--thesis"], "--thesis (the appendix code's reading of the two-link arm) is built for two-link arms only"),
    (["--scheme", "newmark"], "the 'newmark' time scheme is not built yet"),
    (["--backend", "reference", "--scheme", "newmark"], "the 'newmark' time scheme is not built yet"),
    (["--case", "FF"], "arm3: --case names a move of the thesis's two-link arm; this arm has 3 links"),
    (["--move", "10,20"], "move must be 3 numbers 'q1,...,q3' in degrees"),
])
def test_unbuilt_n_link_transient_requests_are_refused_in_one_line(capsys, extra, message):
    argv = ["simulate", "--system", "arm3", "--from", "0,0,0", "--move", "60,90,45", *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err
