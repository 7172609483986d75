"""The reduced model of N links (taperarm.model.reduced) on moves whose relative joints turn little or not at all: a
pure shoulder move (every relative angle constant), one joint alone, two of three.  The basis of such a move is
the modes of (nearly) one pose, in which some projected terms cancel to near zero (the Rayleigh term of a link
rate, (T X)ᵀ C (J_i T + T_[i]) X: K T X cancels to ω² M T X); their pair-angle fit is then round-off, to be
judged against the size of the factors (:func:`reduced.factor_size`), not against the term's own entries.
arm3 is coarse here (4 exact elements per link, as in tests/test_reduced_engine_nlink.py)."""
from pathlib import Path

import numpy as np
import pytest

import taperarm
import taperarm.model.reduced as reduced
import taperarm.optimal as optimal
from taperarm.cli import main
from taperarm.core.errors import TaperarmError
from taperarm.modal.analysis import first_natural_frequency
from taperarm.model.arm import build_model
from taperarm.model.geometric import link_axes_geometric_stiffness_at
from taperarm.optimal.problem import reduced_model
from taperarm.transient.simulation import simulate

START3 = np.zeros(3)
#: moves (deg) that the fit refused before: a shoulder move, one joint alone, two of three, small ones
SMALL_MOVES = [(90.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (5.0, 0.0, 5.0)]


@pytest.fixture(scope="module")
def arm3():
    return build_model("arm3", "exact", elements=(4, 4, 4))


@pytest.mark.parametrize("move", SMALL_MOVES + [(0.0, 1.0, 0.0), (1.0, 1.0, 1.0), (0.1, 0.0, 0.1)])
@pytest.mark.parametrize("options", [dict(), dict(static=True, strain_rate=True)])
def test_the_reduced_model_of_a_move_with_still_joints_builds(arm3, move, options):
    """Every such move builds (stiffened, and with the static vectors and the strain-rate terms), and its model
    at the start and the target is the direct projection of the full one there (exact: round-off)."""
    rel = np.deg2rad(move)[1:]
    red = reduced.reduce(arm3, np.zeros(2), rel, **options)
    frame = reduced.RelativeFrame(arm3)
    for phi in (np.zeros(2), rel):
        _assert_model_is_the_projection(red, frame, phi)


@pytest.fixture(scope="module")
def arm3_shipped():
    return build_model("arm3", "exact")


#: every move of the report (deg): refused on arm3 as shipped (20 exact elements per link), in the OCP's basis
REPORTED = ["90,0,0", "1,1,1", "1,0,0", "0,0,1", "0,1,0", "5,0,5", "10,0,1", "1,0,1", "0.1,0,0.1"]


@pytest.mark.parametrize("move", REPORTED)
def test_every_reported_move_builds_on_the_shipped_arm(arm3_shipped, move):
    """The OCP's reduced model (``taperarm.optimal.problem.reduced_model``: 3 modes at 3 poses, stiffened) of each reported move,
    exact at its target (round-off; the model's misfit at the fit's check poses was up to 4e-2 of the cancelling
    terms' own entries)."""
    rel = np.deg2rad([float(x) for x in move.split(",")])
    red = reduced_model(arm3_shipped, START3, rel)
    assert red.links == 3 and red.stiffening and red.size >= 3
    _assert_model_is_the_projection(red, reduced.RelativeFrame(arm3_shipped), rel[1:])


def _assert_model_is_the_projection(red, frame, phi):
    """Mass, η̇ and η terms and loads of ``red`` at the relative angles ``phi`` against
    :func:`reduced._projected_terms` (+ the geometric and strain-rate terms) there, to 1e-12 of the larger of each
    term's entries and its factors' size (a term that cancels to near zero is round-off of that size)."""
    direct, sizes = reduced._projected_terms(frame, red.basis, phi, sizes=True)
    extra = [reduced._geometric_terms] * red.stiffening + [reduced._strain_rate_terms] * red.strain_rate
    for terms in extra:
        more, more_sizes = terms(frame, red.basis, phi, sizes=True)
        for key, A in more.items():
            direct[key] = direct[key] + A
            sizes[key] = sizes[key] + more_sizes[key]
    values = np.asarray(reduced.basis_values(red.frequencies, phi))
    model = {"mass": red.mass, **{f"v:{m}": X for m, X in red.velocity.items()},
             **{f"p:{m}": X for m, X in red.position.items()}, **{f"f:{m}": X for m, X in red.load.items()}}
    assert set(model) == set(direct)
    for key, X in model.items():
        tol = 1e-12 * max(np.abs(direct[key]).max(), sizes[key])
        np.testing.assert_allclose(np.tensordot(values, X, axes=1), direct[key], rtol=0, atol=tol, err_msg=key)
        # and not vacuously: the non-vanishing terms to 1e-9 of their own entries
        if np.abs(direct[key]).max() > 1e-6 * sizes[key]:
            np.testing.assert_allclose(np.tensordot(values, X, axes=1), direct[key], rtol=0,
                                       atol=1e-9 * np.abs(direct[key]).max(), err_msg=key)


def test_a_shoulder_move_is_exact_at_every_pair_angle(arm3):
    """The shoulder alone (relative angles constant): the fitted model holds the projection at any pair angles,
    not only the move's, from the straight pose (the reported 90,0,0) and from a bent one.  From the straight
    pose the Rayleigh terms of the link rates cancel to round-off (below 1e-12 of their factors' size): judged
    on their own entries (the old check) that round-off misfits by 1e-2 and was refused."""
    frame = reduced.RelativeFrame(arm3)
    for start in (np.zeros(2), np.deg2rad([20.0, -35.0])):
        red = reduced.reduce(arm3, start, start)
        for phi in (start, np.array([0.7, -1.9]), np.array([-2.5, 3.0])):
            _assert_model_is_the_projection(red, frame, phi)
    red = reduced.reduce(arm3, np.zeros(2), np.zeros(2))
    terms, sizes = reduced._projected_terms(frame, red.basis, np.array([0.7, -1.9]), sizes=True)
    for key in ("p:w2", "p:w3", "p:w4"):
        assert np.abs(terms[key]).max() < 1e-12 * sizes[key], key


def test_a_wrong_pair_angle_basis_is_still_refused_with_the_factor_sizes(arm3):
    """The round-off bound does not hide a genuine misfit: without the pair q2 + q3 the fit of a shoulder move's
    terms is refused, far above the tolerance."""
    red = reduced.reduce(arm3, np.zeros(2), np.zeros(2))
    frame = reduced.RelativeFrame(arm3)
    with pytest.raises(TaperarmError, match="is not a trigonometric polynomial of the pair angles"):
        reduced.pose_components(lambda p: reduced._projected_terms(frame, red.basis, p, sizes=True),
                                ((1, 0), (0, 1)), 2)


def test_factor_size_bounds_the_product():
    """|(Lᵀ G B)_ij| <= factor_size(L, G, B), for a matrix and a vector B."""
    rng = np.random.default_rng(3)
    L, G, B = rng.normal(size=(9, 3)), rng.normal(size=(9, 9)), rng.normal(size=(9, 4))
    assert np.abs(L.T @ G @ B).max() <= reduced.factor_size(L, G, B)
    assert np.abs(L.T @ G @ B[:, 0]).max() <= reduced.factor_size(L, G, B[:, 0])


def test_the_geometric_terms_are_the_projection(arm3):
    """The sized form of the geometric terms is the plain one, value for value."""
    red = reduced.reduce(arm3, np.zeros(2), np.zeros(2), stiffening=False)
    frame = reduced.RelativeFrame(arm3)
    phi = np.array([0.4, -0.3])
    plain = reduced._geometric_terms(frame, red.basis, phi)
    sized, sizes = reduced._geometric_terms(frame, red.basis, phi, sizes=True)
    T = frame.transform(phi) @ red.basis
    KG = link_axes_geometric_stiffness_at(arm3, phi, *reduced.geometric_units(3)["w2w2"])
    np.testing.assert_array_equal(plain["p:w2w2"], T.T @ KG @ T)
    for key in plain:
        np.testing.assert_array_equal(plain[key], sized[key])
        assert np.abs(sized[key]).max() <= sizes[key]


@pytest.mark.parametrize("move", SMALL_MOVES)
def test_the_reduced_engine_follows_the_full_model_on_small_moves(arm3, move):
    """The reduced engine against the full one (the bound of tests/test_reduced_engine_nlink.py: 1e-3 of the RMS).
    Measured (k = 1, 2): relative error 2.3e-5, 5.8e-7 (90,0,0); 2.3e-5, 5.1e-8 (1,0,0); 1.7e-4, 4.2e-4 (0,0,1);
    2.9e-5, 5.1e-5 (5,0,5); the error at most 0.99 of the estimate, the estimate at most 1.1e-3 of the RMS."""
    for k in (1, 2):
        kw = dict(k=k, start=tuple(START3), move=move, tm=1.5, tres=2.0, arm=arm3, case=None)
        full, red = simulate("arm3", **kw), simulate("arm3", engine="reduced", **kw)
        assert red.engine == "reduced" and red.run.basis_size >= 7
        assert abs(red.rms_residual - full.rms_residual) <= 1e-3 * full.rms_residual, (move, k)
        # the estimate runs the check basis (3 modes at 3 poses, the OCP's: the one the fit refused)
        assert red.reduction_error_estimate < 0.01 * full.rms_residual, (move, k)


def test_a_shoulder_only_optimum_on_three_links(arm3):
    """The OCP of a shoulder move (its reduced model the one that was refused): solved, to the target."""
    move, tm = np.deg2rad([90.0, 0.0, 0.0]), 1.5
    f1 = first_natural_frequency(arm3, tuple(START3 + move))
    base = optimal.baseline_motions(arm3, START3, move, tm, f1)
    sol = optimal.solve_ocp(arm3, START3, move, tm, optimal.default_limits(base))
    assert sol.status == "Solve_Succeeded" and sol.motion.joints == 3
    np.testing.assert_allclose(sol.motion.final_rotation, move, atol=1e-9)


def test_the_cli_optimizes_and_simulates_a_shoulder_move(capsys):
    """The commands of the report: ``optimize --move 90,0,0`` (3 elements per link) and ``simulate --move 90,0,0
    --engine reduced`` (arm3 as shipped, 20 per link: the summary reads the estimate) exit 0."""
    assert main(["optimize", "--system", "arm3", "--elements", "3,3,3", "--tm", "1.5", "--tres", "0.5",
                 "--move", "90,0,0"]) == 0
    assert "Solve_Succeeded" in capsys.readouterr().out
    assert main(["simulate", "--system", "arm3", "--move", "90,0,0", "--engine", "reduced"]) == 0
    assert "reduced engine (" in capsys.readouterr().out


def test_four_links_with_still_joints(tmp_path):
    """A four-link arm (arm3 with a fourth link), 1,1,1,1 and a shoulder move: the reduced engine builds and
    follows the full one."""
    text = (Path(taperarm.__file__).parent / "data" / "systems" / "arm3.toml").read_text()
    fourth = ("[[links]]\nlength = 0.20\nheight_root = 0.025\nheight_tip = 0.020\nwidth = 0.004\nelements = 3\n"
              "joint_stiffness = 4000.0\nmotor_mass = 0.6\nmotor_inertia = 0.002\n\n[tip]")
    path = tmp_path / "arm4.toml"
    path.write_text(text.replace('name = "arm3"', 'name = "arm4"').replace("[tip]", fourth, 1))
    arm = build_model(str(path), "exact", elements=(3, 3, 3, 3))
    assert arm.layout.n_links == 4
    for move in ((1.0, 1.0, 1.0, 1.0), (90.0, 0.0, 0.0, 0.0)):
        kw = dict(k=1, start=(0.0,) * 4, move=move, tm=1.5, tres=2.0, arm=arm, case=None)
        full, red = simulate(str(path), **kw), simulate(str(path), engine="reduced", **kw)
        assert abs(red.rms_residual - full.rms_residual) <= 1e-3 * full.rms_residual, move
        assert red.reduction_error_estimate < 0.01 * full.rms_residual, move
