"""Arms whose links taper in width as well as in height: the system file keys, the exact model (the width-taper
kernels) against the stepped model (mid-length sections) and its own fine mesh, the geometric stiffening of the
quartic axial force, and today's numbers untouched when the widths are equal."""
import dataclasses

import numpy as np
import pytest
import sympy as sp

from derive import tapered_element as te
from derive import width_taper as wt
from taperarm import build_model, load_system
from taperarm.core.data import data_file
from taperarm.model import geometric
from taperarm.model.system_edit import parameter_value, system_to_toml, with_parameters
from taperarm.modal import natural_frequencies
from taperarm.transient import simulate

POSE = (0.3, 1.2)  # rad: a pose with both links bent away from the axes


def _sy1_with(width1: str, width2: str) -> str:
    """sy1's file with the two links' ``width = 0.006`` lines replaced."""
    text = data_file("systems/sy1.toml").read_text()
    head, tail = text.split("[link2]")
    head = head.replace("width = 0.006", width1, 1)
    return head + "[link2]" + tail.replace("width = 0.006", width2, 1)


@pytest.fixture(scope="module")
def tapered(tmp_path_factory):
    """sy1 with link 1 narrowing in width from 10 to 6 mm and link 2 from 8 to 4 mm."""
    path = tmp_path_factory.mktemp("w") / "sy1w.toml"
    path.write_text(_sy1_with("width = 0.010\nwidth_tip = 0.006", "width = 0.008\nwidth_tip = 0.004")
                    .replace('name = "sy1"', 'name = "sy1w"'))
    return load_system(str(path))


@pytest.fixture(scope="module")
def exact_fine(tapered):
    return natural_frequencies(build_model(tapered, "exact", elements=(200, 200)), *POSE)[:3]


def test_the_file_keys_load(tapered):
    assert (tapered.link1.width, tapered.link1.width_tip) == (0.010, 0.006)
    assert tapered.link2.tapers_in_width and tapered.link2.width_at(tapered.link2.length) == 0.004
    el = build_model(tapered, "exact", elements=(4, 8)).elements
    # the element ends' widths from the kernel's beta: w(x0 + L) = w(x0) (1 + beta)
    w0 = np.where(el.link == 1, 0.010 - 0.004 * el.x_start / tapered.link1.length,
                  0.008 - 0.004 * el.x_start / tapered.link2.length)
    w1 = np.where(el.link == 1, 0.010 - 0.004 * (el.x_start + el.length) / tapered.link1.length,
                  0.008 - 0.004 * (el.x_start + el.length) / tapered.link2.length)
    np.testing.assert_allclose(w0 * (1 + el.beta), w1, rtol=1e-14)
    assert build_model(tapered, "stepped", elements=(4, 8)).elements.beta is None  # uniform elements


def test_the_links_layout_keys_load_to_the_same_system(tapered, tmp_path):
    text = """name = "sy1w"
description = ""
[material]
E = 71.0e9
rho = 2700.0
[[links]]
length = 0.4635
height_root = 0.100
height_tip = 0.060
width_root = 0.010
width_tip = 0.006
elements = 20
joint_stiffness = 16000.0
[[links]]
length = 0.575
height_root = 0.080
height_tip = 0.040
width_root = 0.008
width_tip = 0.004
elements = 40
joint_stiffness = 16000.0
motor_mass = 3.2553409
motor_inertia = 0.0134189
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
    path = tmp_path / "links.toml"
    path.write_text(text)
    s = load_system(str(path))
    assert (s.link1, s.link2) == (tapered.link1, tapered.link2)


def test_the_link_mass_is_the_integral_of_h_w(tapered):
    el = build_model(tapered, "exact", elements=(3, 5)).elements
    for number, link in enumerate(tapered.links, start=1):
        (h0, h1), (w0, w1) = (link.height_root, link.height_tip), (link.width, link.width_tip)
        dh, dw = h1 - h0, w1 - w0  # rho L int_0^1 (h0 + dh s)(w0 + dw s) ds
        exact = tapered.rho * link.length * (h0 * w0 + (h0 * dw + w0 * dh) / 2 + dh * dw / 3)
        assert el.element_mass[el.link == number].sum() == pytest.approx(exact, rel=1e-14)


def test_stepped_converges_to_the_exact_model_as_h_squared(tapered, exact_fine):
    counts = (10, 20, 40, 80)
    f = np.array([natural_frequencies(build_model(tapered, "stepped", elements=(n, n)), *POSE)[:3] for n in counts])
    err = np.abs(f / exact_fine - 1)
    slopes = [np.polyfit(np.log(1.0 / np.array(counts)), np.log(err[:, j]), 1)[0] for j in range(3)]
    print("stepped error slopes", slopes, "errors at 80", err[-1])
    assert all(1.95 <= p <= 2.05 for p in slopes), slopes  # measured 2.000, 2.019, 1.994
    # Richardson on the O(h^2) error: the two models' limits agree
    richardson = (4 * f[-1] - f[-2]) / 3
    print("Richardson of stepped 40, 80 against exact 200", np.abs(richardson / exact_fine - 1))
    assert np.max(np.abs(richardson / exact_fine - 1)) <= 1e-7  # measured 3.2e-8


def test_the_exact_model_converges_on_its_own_fine_mesh(tapered, exact_fine):
    errors = [np.max(np.abs(natural_frequencies(build_model(tapered, "exact", elements=(n, n)), *POSE)[:3]
                            / exact_fine - 1)) for n in (2, 3, 5, 10)]
    print("exact coarse-mesh errors", errors)
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert errors[2] <= 5e-5 and errors[3] <= 4e-6  # measured 2.1e-5 and 1.7e-6 at 5 and 10 per link


def test_equal_widths_give_todays_numbers_bit_for_bit(tmp_path):
    path = tmp_path / "sy1eq.toml"
    path.write_text(_sy1_with("width = 0.006\nwidth_tip = 0.006", "width = 0.006\nwidth_tip = 0.006"))
    same, sy1 = load_system(str(path)), load_system("sy1")
    assert dataclasses.replace(same, source=sy1.source) == sy1
    for model in ("exact", "stepped"):
        a, b = build_model(same, model), build_model(sy1, model)
        assert a.elements.beta is None
        np.testing.assert_array_equal(a.k_local, b.k_local)
        np.testing.assert_array_equal(natural_frequencies(a, *POSE), natural_frequencies(b, *POSE))


def test_the_quartic_axial_force_is_the_derivations():
    rho, A1, L, al, be, a0x, a1x, N2 = 2700.0, 4.8e-4, 0.03, -0.07, -0.12, 1.7, -0.4, 3.1
    vals = {te.rho: rho, te.A1: A1, te.L: L, te.alpha: al, wt.beta: be, te.a0x: a0x, te.a1x: a1x,
            sp.Symbol("N2", real=True): N2}
    want = [float(c.subs(vals)) for c in wt.axial_force_coefficients()]
    got = geometric.axial_force_coefficients(rho, A1, L, al, a0x, a1x, N2, beta=be)
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14 * max(map(abs, want)))


def test_stiffened_move_fast_and_reference_backends_agree(tapered):
    """The compiled step loop with five axial-force coefficients per element against the dense reference."""
    arm = build_model(tapered, "exact", elements=(6, 10))
    runs = [simulate(tapered, "exact", case="FR", k=2, tm=1.0, tres=0.5, arm=arm, backend=b, scheme="newmark")
            for b in ("fast", "reference")]
    assert geometric.components(arm).shape[1] == 5
    fast, ref = (r.rms_residual for r in runs)
    assert fast == pytest.approx(ref, rel=1e-8)
    plain = simulate(tapered, "exact", case="FR", k=2, tm=1.0, tres=0.5, arm=arm, scheme="newmark", stiffening=False)
    assert plain.rms_residual != pytest.approx(fast, rel=1e-4)  # the stiffening acts


def test_a_width_taper_round_trips_through_the_parameter_names(tapered, tmp_path):
    assert parameter_value(tapered, "link2.width_tip") == 0.004
    assert parameter_value(load_system("sy1"), "link2.width_tip") == 0.006  # a constant width
    wider = with_parameters(tapered, {"link2.width_tip": 0.005})
    assert wider.link2.width_tip == 0.005 and wider.link1 == tapered.link1
    path = tmp_path / "back.toml"
    path.write_text(system_to_toml(tapered))
    assert dataclasses.replace(load_system(str(path)), source="") == dataclasses.replace(tapered, source="")


@pytest.mark.parametrize("old, new, words", [
    ("width = 0.008\nwidth_tip = 0.004", "width = 0.008\nwidth_tip = -0.004", ("link2.width_tip must be > 0", "-0.004")),
    ("width = 0.008\nwidth_tip = 0.004", "width = 0.008\nwidth_tip = 0", ("link2.width_tip must be > 0, got 0.0",)),
    ("width = 0.008\nwidth_tip = 0.004", "width = 0.008\nwidth_tip = \"thin\"", ("link2.width_tip must be a finite number",)),
])
def test_bad_width_taper_values_are_refused_in_one_line(tmp_path, fails, old, new, words):
    text = _sy1_with("width = 0.010\nwidth_tip = 0.006", "width = 0.008\nwidth_tip = 0.004")
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new))
    fails(["modal", "--system", str(path)], *words)


def test_thesis_mode_refuses_a_width_taper(tapered, tmp_path, fails):
    path = tmp_path / "sy1w.toml"
    path.write_text(system_to_toml(tapered))
    fails(["modal", "--system", str(path), "--thesis"], "--thesis", "link1 tapers in width (0.01 to 0.006 m)")
