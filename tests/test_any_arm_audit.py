"""Arms of any number of links, each link its own taper, mesh, joint spring and motor, written as ``[[links]]``
files: the consistency checks of every N-link command, and the cases each test pins:

* a point mass many orders of magnitude heavier than the links (whose faster modes the pencil's round-off would
  return out of order, off by factors or as ``nan``) is refused in one line naming the mass;
* a pencil the solver cannot factor (a link of a micrometre in 50 elements, a chain of 25000 elements) is refused
  in one line naming the link or the mesh;
* the reduced engine runs on a one-link arm of one element (fewer DOFs than its basis asks modes);
* the reduced engine's error stays within its estimate on a stiff one-link arm (more steps per second than the
  15 of the arms it was measured on, which would damp the second mode out of both runs of the step-halving
  estimate) and on a tapered one-link arm (a basis of modes x poses modes of its single pose);
* a move far faster than the arm's first mode (10 degrees in 2 ns, which the engines would integrate to a
  residual of 3.6e7 m/s²) is refused as the spinning arm's modes are.
"""
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from taperarm import build_model, load_system
from taperarm.cli import main
from taperarm.modal.analysis import natural_frequencies
from taperarm.transient.simulation import simulate

E, RHO = 71.0e9, 2700.0


def _link(length, height_root, height_tip, elements, k, width=None, widths=None, motor=None):
    """One ``[[links]]`` entry: ``width`` (constant) or ``widths`` (root, tip); ``motor`` (mass, inertia)."""
    text = (f"[[links]]\nlength = {length!r}\nheight_root = {height_root!r}\nheight_tip = {height_tip!r}\n"
            f"elements = {elements}\njoint_stiffness = {k!r}\n")
    text += f"width = {width!r}\n" if widths is None else f"width_root = {widths[0]!r}\nwidth_tip = {widths[1]!r}\n"
    if motor is not None:
        text += f"motor_mass = {motor[0]!r}\nmotor_inertia = {motor[1]!r}\n"
    return text


def _arm(tmp_path, name, links, tip=(0.2, 1e-5), sensor=0.01, beta=0.00038):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\n[material]\nE = {E}\nrho = {RHO}\n\n' + "\n".join(links) +
                    f"\n[tip]\nmass = {tip[0]!r}\ninertia = {tip[1]!r}\n[sensor]\ndistance = {sensor!r}\n"
                    f"[damping]\nrayleigh_alpha = 0.0\nrayleigh_beta = {beta!r}\n[newmark]\ngamma = 0.005\n"
                    "dt = 0.0025\n")
    return str(path)


def _four_links(tmp_path, name="arm4", motor2=2.0, elements=(3, 50, 7, 5)):
    """Four links: height taper; height and width taper; width taper; height taper, on an uneven mesh."""
    n1, n2, n3, n4 = elements
    return _arm(tmp_path, name, [
        _link(0.5, 0.1, 0.07, n1, 20000.0, width=0.008),
        _link(0.4, 0.07, 0.05, n2, 12000.0, widths=(0.008, 0.005), motor=(motor2, 0.01)),
        _link(0.3, 0.05, 0.05, n3, 8000.0, widths=(0.006, 0.003), motor=(1.0, 0.004)),
        _link(0.25, 0.04, 0.02, n4, 5000.0, width=0.004, motor=(0.5, 0.001))], sensor=0.05)


def _one_link(tmp_path, name, height_tip=0.05, widths=(0.01, 0.004), k=1e4, elements=20):
    return _arm(tmp_path, name, [_link(0.6, 0.05, height_tip, elements, k, widths=widths)], tip=(0.1, 0.0))


def _modal(argv, capsys):
    assert main([*argv, "--json"]) == 0
    return np.array(json.loads(capsys.readouterr().out)["frequencies_hz"])


# ------------------------------------------------------------------------------------------ heavy point masses
@pytest.mark.parametrize("mass", [1e16, 1e18])
def test_a_motor_far_heavier_than_the_links_is_refused_naming_it(tmp_path, fails, mass):
    # 1e16 kg: f5 = 38.5 Hz, f6 = 33.5 Hz (out of order); 1e18 kg: f3 = 5.31 Hz for the clamped 3.345 Hz; exit 0
    arm = _four_links(tmp_path, motor2=mass)
    fails(["modal", "--system", arm, "--model", "exact", "--modes", "6"], f"links[2].motor_mass = {mass:g} kg",
          "kinetic energy of mode 1", "too heavy for double precision")
    fails(["modal", "--system", arm, "--model", "stepped", "--modes", "4"], "links[2].motor_mass")


@pytest.mark.parametrize("key,value", [("motor_mass = 2.0", "motor_mass = 1e150"),
                                       ("motor_mass = 2.0", "motor_mass = 1e300"),
                                       ("motor_inertia = 0.01", "motor_inertia = 1e300"),
                                       ("[tip]\nmass = 0.2", "[tip]\nmass = 1e150")])
def test_an_absurd_point_mass_is_one_line_with_exit_2_and_no_nan(tmp_path, capsys, key, value):
    # motor_mass 1e150 kg printed "f1 = nan Hz ... may reach nan" (exit 2); 1e300 kg or kg m^2 a LAPACK failure
    # with exit 1, naming nothing
    path = tmp_path / "absurd.toml"
    path.write_text(open(_four_links(tmp_path)).read().replace(key, value, 1))
    assert main(["modal", "--system", str(path), "--model", "exact", "--modes", "3"]) == 2
    out, err = capsys.readouterr()
    name = value.split("\n")[-1].split(" = ")[0]
    name = "tip.mass" if value.startswith("[tip]") else f"links[2].{name}"
    assert out == "" and err.count("\n") == 1 and "nan" not in err, err
    assert f"{name} = {float(value.split(' = ')[-1]):g} " in err and "too heavy for double precision" in err, err


def test_a_heavy_motor_within_reach_of_double_precision_clamps_its_joint(tmp_path, capsys):
    """1e11 kg is a fixed point for the arm's faster modes: f3.. are those of the arm with that joint's
    translations held (1e12 kg gives the same to 1e-8), and the two slow modes are the motor on the links'
    springs, f ~ 1/sqrt(m)."""
    heavy = _modal(["modal", "--system", _four_links(tmp_path, "a", 1e11), "--model", "exact", "--modes", "6"],
                   capsys)
    heavier = _modal(["modal", "--system", _four_links(tmp_path, "b", 1e12), "--model", "exact", "--modes", "6"],
                     capsys)
    assert np.all(np.diff(heavy) > 0) and np.max(np.abs(heavier[2:] / heavy[2:] - 1)) < 1e-8
    assert heavier[:2] / heavy[:2] == pytest.approx(np.full(2, math.sqrt(0.1)), rel=1e-6)


# ------------------------------------------------------------------------------------- pencils beyond double
def test_a_micrometre_link_in_many_elements_is_named(tmp_path, fails):
    # K's banded Cholesky failed: "numerical failure ... check E, rho, the stiffnesses", exit 1
    arm = _arm(tmp_path, "tiny", [_link(0.4, 0.09, 0.06, 3, 16000.0, width=0.006),
                                  _link(1e-6, 0.06, 0.04, 50, 12000.0, widths=(0.008, 0.005), motor=(2.0, 0.008)),
                                  _link(0.3, 0.04, 0.025, 7, 8000.0, width=0.005, motor=(1.2, 0.004))])
    fails(["modal", "--system", arm, "--model", "exact", "--modes", "3"], "links[2].length = 1e-06 m",
          "too short for double precision")


def test_a_chain_too_fine_for_double_precision_names_its_mesh(tmp_path, fails):
    # 50 links of 500 elements: K not positive definite in double, exit 1 without a name
    links = [_link(0.25, 0.05, 0.05, 500, 1e5, width=0.006, motor=None if i == 0 else (0.1, 1e-4))
             for i in range(50)]
    arm = _arm(tmp_path, "arm50", links, tip=(0.0, 0.0))
    fails(["modal", "--system", arm, "--model", "exact", "--modes", "2", "--pose", ",".join(["0"] * 50)],
          "25000 elements on 50 links", "500 per link")


# ------------------------------------------------------------------------------------------ the reduced engine
def test_the_reduced_engine_runs_a_one_link_arm_of_one_element(tmp_path, capsys):
    # 4 DOFs against a basis of 5 modes: ValueError from scipy's eigh, a traceback
    arm = _arm(tmp_path, "cant", [_link(1.0, 0.05, 0.05, 1, 1e12, width=0.01)], tip=(0.0, 0.0), sensor=0.0)
    kw = dict(model="exact", case=None, start=(0.0,), move=(10.0,), k=1, tm=3.0)
    full, red = simulate(arm, dt=1e-4, **kw), simulate(arm, engine="reduced", **kw)
    assert red.run.basis_size == 4  # every mode of the arm: the reduced model is the full one
    assert abs(red.rms_residual - full.rms_residual) <= red.reduction_error_estimate + full.time_error_estimate
    assert main(["simulate", "--system", arm, "--from", "0", "--move", "10", "--engine", "reduced"]) == 0
    capsys.readouterr()


@pytest.mark.parametrize("name,height_tip,widths,k", [("wonly", 0.05, (0.01, 0.004), 1),
                                                      ("wonly", 0.05, (0.01, 0.004), 2),
                                                      ("honly", 0.02, (0.007, 0.007), 2),
                                                      ("both", 0.03, (0.01, 0.004), 2),
                                                      ("both", 0.03, (0.01, 0.004), 4)])
def test_the_reduced_engine_on_one_link_agrees_with_the_full_model_within_its_estimate(tmp_path, name, height_tip,
                                                                                     widths, k):
    # wonly k = 1 (f1 = 16.7 Hz, f2 = 82 Hz): 3.7e-3 m/s^2 off with an estimate of 7.9e-4 (4.7 times);
    # honly k = 2: 1.3e-5 with 4.2e-6 (3.2 times); both k = 2: 4.3e-5 with 1.6e-5 (2.7 times)
    arm = _one_link(tmp_path, name, height_tip, widths)
    kw = dict(model="exact", case=None, start=(0.0,), move=(90.0,), k=k, tm=2.0)
    full = simulate(arm, dt=1e-4, **kw)  # the converged reference (its estimate below 1e-6 m/s^2)
    red = simulate(arm, engine="reduced", **kw)
    error = abs(red.rms_residual - full.rms_residual)
    assert full.time_error_estimate < 0.1 * red.reduction_error_estimate
    assert error <= 0.7 * red.reduction_error_estimate, (error, red.reduction_error_estimate)


def test_a_stiff_arm_gets_more_reduced_steps_and_sy1_keeps_its_own(tmp_path):
    from taperarm.transient import reduced_engine

    stiff = simulate(_one_link(tmp_path, "wonly"), model="exact", case=None, start=(0.0,), move=(90.0,), k=1,
                     tm=2.0, engine="reduced")
    f1, f2 = np.sort(stiff.run.rarm.omega)[:2] / (2 * math.pi)
    factor = math.ceil(max(f1 / reduced_engine.RATE_FREQUENCIES[0], f2 / reduced_engine.RATE_FREQUENCIES[1]))
    assert factor > 1 and stiff.run.rate == reduced_engine.RATE * factor  # an integer multiple of the rate
    sy1 = simulate("sy1", model="exact", case="FR", k=2, engine="reduced")
    assert sy1.run.rate == reduced_engine.RATE


# ------------------------------------------------------------------------------------------ too fast a move
@pytest.mark.parametrize("extra", [["--engine", "reduced"], ["--no-stiffening"], []])
def test_a_move_far_faster_than_the_first_mode_is_refused(tmp_path, fails, extra):
    # 10 degrees in 2 ns: RMS 3.6e7 m/s^2 (reduced) and 1e4 m/s^2 (--no-stiffening) with exit 0
    arm = _four_links(tmp_path, elements=(3, 10, 4, 3))
    fails(["simulate", "--system", arm, "--from", "0,0,0,0", "--move", "10,0,0,0", "--tacc", "1e-9", "--tcon",
           "0", "--tdec", "1e-9", *extra], "the move's peak link speeds", "link 1", "one period of the first mode")


# ---------------------------------------------------------------------------------------------- consistency
def test_sy1_written_link_by_link_is_sy1_to_the_last_bit(tmp_path):
    sy1 = load_system("sy1")
    links = [_link(l.length, l.height_root, l.height_tip, l.elements, l.joint_stiffness, width=l.width,
                   motor=None if i == 0 else (l.motor_mass, l.motor_inertia)) for i, l in enumerate(sy1.links)]
    arm = _arm(tmp_path, "sy1n", links, tip=(sy1.tip.mass, sy1.tip.inertia), sensor=sy1.sensor_distance,
               beta=sy1.rayleigh_beta)
    for model in ("stepped", "exact"):
        a, b = build_model("sy1", model), build_model(arm, model)
        for pose in [(0.0, 0.0), (0.3, 1.2), (1.0, -2.5)]:
            assert np.array_equal(natural_frequencies(a, pose, n_modes=5), natural_frequencies(b, pose, n_modes=5))
    kw = dict(model="exact", case=None, start=(0.0, 0.0), move=(90.0, 90.0), k=2, tm=2.0)
    for engine in ("full", "reduced"):
        assert simulate("sy1", engine=engine, **kw).rms_residual == simulate(arm, engine=engine, **kw).rms_residual


def test_a_move_of_four_links_does_not_depend_on_where_the_arm_points(tmp_path):
    arm = _four_links(tmp_path, elements=(3, 10, 4, 3))
    for engine in ("full", "reduced"):
        rms = [simulate(arm, model="exact", case=None, k=2, tm=3.0, start=(q1, 0.0, 30.0, 0.0),
                        move=(60.0, 90.0, 45.0, -30.0), engine=engine).rms_residual for q1 in (0.0, 37.0, -123.0)]
        assert max(rms) / min(rms) - 1 < 1e-11, (engine, rms)


def test_the_stepped_four_link_arm_converges_as_h_squared_to_the_exact_one(tmp_path):
    arm = load_system(_four_links(tmp_path))
    limit = natural_frequencies(build_model(arm, "exact", elements=(40, 40, 40, 40)), (0.0, 0.3, -0.5, 1.0), n_modes=3)
    err = [np.abs(natural_frequencies(build_model(arm, "stepped", elements=(n,) * 4), (0.0, 0.3, -0.5, 1.0), n_modes=3)
                  / limit - 1) for n in (8, 16, 32)]
    order = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all(np.abs(order - 2.0) < 0.05), order


def test_frequencies_rise_with_every_joint_spring_and_the_modulus(tmp_path):
    arm = load_system(_four_links(tmp_path, elements=(3, 10, 4, 3)))
    pose = (0.0, 0.3, -0.5, 1.0)
    base = natural_frequencies(build_model(arm, "exact"), pose, n_modes=6)
    assert np.all(base > 0) and np.all(np.diff(base) > 0)
    for i in range(4):
        links = list(arm.links)
        links[i] = replace(links[i], joint_stiffness=2 * links[i].joint_stiffness)
        assert np.all(natural_frequencies(build_model(replace(arm, links=tuple(links)), "exact"), pose, n_modes=6) > base)
    assert np.all(natural_frequencies(build_model(replace(arm, E=1.1 * arm.E), "exact"), pose, n_modes=6) > base)
