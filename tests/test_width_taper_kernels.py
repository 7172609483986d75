"""The element of a link tapering in height and width (derive/width_taper.py): its symbolic limits, and the
generated kernels against a 50-digit reference on the alpha grid of the one-parameter kernels times a grid of
beta (with beta ~ alpha and tiny alpha, beta)."""
import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from derive import geometric_stiffness as gs
from derive import tapered_element as te
from derive import width_taper as wt
from test_element_kernels import ALPHAS, PARAMS
import taperarm.model.element as element

a, b = te.alpha, wt.beta
BETAS = sorted({0.0, 10.0, 2.0, 0.5, -0.5, -0.9, -0.95} | {sgn * 10.0**p for sgn in (1, -1) for p in (-9, -6, -3, -1)})
#: beta on and next to the line beta = alpha, relative and absolute
NEAR = (lambda x: x, lambda x: x * (1 + 1e-9), lambda x: x * (1 - 1e-6) + 1e-12, lambda x: x + 1e-7)
PAIRS = sorted({(x, y) for x in ALPHAS for y in BETAS} | {(x, f(x)) for x in ALPHAS for f in NEAR if f(x) > -1})
TOL = 1e-12
DPS = 200  # the closed forms lose up to ~60 digits next to beta = alpha ~ 1e-9; 200 leave > 100


# ------------------------------------------------------------------------------------- the symbolic limits
@pytest.mark.parametrize("k", [0, 1, 2, -1])
def test_the_substitution_is_an_identity_of_the_integrands(k):
    assert wt.substitution_identity(k) == 0


def test_constant_width_is_the_thesis_law():
    """b = 0: g_k and c0 are those of I ~ (1 + a s), A ~ (1 + a s), hence so is the stiffness (the same rational
    function of them, :func:`derive.tapered_element.stiffness_in_g`); mass and load alike."""
    forms = wt.g_substituted_closed_forms()
    for got, want in zip(forms, (*te.g_closed_forms(1), te.axial_closed_form())):
        assert sp.simplify(got.subs(b, 0) - want) == 0
    assert wt.stiffness_in_g() == te.stiffness_in_g()
    assert (wt.mass_consistent().subs(b, 0) - te.mass_consistent()).applyfunc(sp.expand) == sp.zeros(6, 6)
    load = wt.inertia_load_consistent().subs(b, 0) - te.inertia_load_consistent()
    assert load.applyfunc(sp.expand) == sp.zeros(6, 1)


def test_constant_height_is_the_bending_depth_law():
    """a = 0: g_k are those of I ~ (1 + b s)**3 (the n = 3 law of the one-parameter kernels)."""
    for got, want in zip(wt.g_substituted_closed_forms()[:3], te.g_closed_forms(3)):
        one_plus_b = sp.Symbol("y", positive=True)  # 1 + b > 0, the range of the section law
        diff = (got.subs(a, 0) - want.subs(a, b)).subs(b, one_plus_b - 1)
        assert sp.simplify(sp.expand_log(diff, force=True)) == 0


def test_no_taper_is_the_uniform_element():
    """a = b = 0: U = 1, w = 0, e = 0 and G_m(0) = 1/(m + 1) (the series' constant term): Eqs. 2.10, 2.11."""
    G0 = {wt.G[m]: te.g_series_coefficients(1, m, 0)[0] for m in range(3)}
    g = [f.subs({wt.U: 1, wt.w: 0, **G0}) for f in wt.flexibility_integrals_substituted()]
    assert g == [1, sp.Rational(1, 2), sp.Rational(1, 3), 1]
    K = wt.stiffness_in_g().subs(dict(zip((*te.g, te.c0), g)))
    assert sp.simplify(K - te.stiffness_uniform()) == sp.zeros(6, 6)
    assert sp.simplify(wt.mass_consistent().subs({a: 0, b: 0}) - te.mass_uniform()) == sp.zeros(6, 6)


def test_the_substituted_and_the_partial_fraction_forms_agree():
    x, y = sp.Rational(3, 10), sp.Rational(-7, 10)
    for got, want in zip(wt.g_substituted_closed_forms(), wt.g_partial_fraction_closed_forms()):
        assert abs(sp.N((got - want).subs({a: x, b: y}), 50)) < 1e-45


def test_the_quartic_axial_force_and_its_geometric_stiffness_reduce_to_the_cubic():
    coeffs = wt.axial_force_coefficients()
    assert [sp.expand(c.subs(b, 0) - d) for c, d in zip(coeffs, gs.axial_force_coefficients())] == [0] * 4
    assert sp.expand(coeffs[4].subs(b, 0)) == 0
    assert (wt.geometric_stiffness_quartic().subs(wt.n[4], 0) - gs.geometric_stiffness()).applyfunc(sp.expand) \
        == sp.zeros(6, 6)


# ------------------------------------------------------------------------------ the kernels against 50 digits
def _reference_integrals():
    """(alpha, beta) -> (g0, g1, g2, c0) with DPS digits, from the partial-fraction closed forms (the lines
    a = b, a = 0, b = 0 from their own forms)."""
    cases = {"generic": (), "a=b": ((a, b),), "a=0": ((a, 0),), "b=0": ((b, 0),), "0": ((a, 0), (b, 0))}
    fns = {k: sp.lambdify([a, b], list(wt.g_partial_fraction_closed_forms(v)), "mpmath") for k, v in cases.items()}

    def integrals(x, y):
        mp.mp.dps = DPS
        case = "0" if x == y == 0 else "a=b" if x == y else "a=0" if x == 0 else "b=0" if y == 0 else "generic"
        return fns[case](mp.mpf(x), mp.mpf(y))
    return integrals


@pytest.fixture(scope="module")
def reference_stiffness():
    integrals = _reference_integrals()
    consts = {te.E: PARAMS["E"], te.A1: PARAMS["A1"], te.I1: PARAMS["I1"], te.L: PARAMS["L"]}
    K = sp.lambdify([*te.g, te.c0], wt.stiffness_in_g().subs({k: sp.Float(v, 60) for k, v in consts.items()}),
                    "mpmath")
    return lambda x, y: mp.matrix(K(*integrals(x, y)))


def _row_scaled_error(computed, reference) -> float:
    """max |computed - reference| / (row max of |reference|); a zero row must be computed exactly zero."""
    worst = 0.0
    for i in range(reference.rows):
        row = max(abs(reference[i, j]) for j in range(reference.cols))
        if row == 0:
            assert not np.any(np.asarray(computed)[i]), f"row {i} must be zero"
            continue
        for j in range(reference.cols):
            worst = max(worst, float(abs(mp.mpf(float(computed[i, j])) - reference[i, j]) / row))
    return worst


def test_stiffness_accurate_on_the_alpha_beta_grid(reference_stiffness):
    al, be = np.array(PAIRS).T
    K = element.stiffness(PARAMS["E"], PARAMS["A1"], PARAMS["I1"], PARAMS["L"], al, beta=be)
    errors = [_row_scaled_error(K[i], reference_stiffness(x, y)) for i, (x, y) in enumerate(PAIRS)]
    worst = int(np.argmax(errors))
    print(f"stiffness_hw: {len(PAIRS)} pairs, worst {errors[worst]:.2g} at {PAIRS[worst]}")
    assert errors[worst] <= TOL, (PAIRS[worst], errors[worst])


def test_reference_agrees_with_quadrature_of_the_section_law(reference_stiffness):
    """The reference itself against mpmath quadrature of s^k I1/I(s), independent of any closed form."""
    integrals = _reference_integrals()
    for x, y in ((-0.9, 2.0), (0.5, 0.5 + 1e-7), (10.0, -0.5), (1e-6, -1e-3)):
        mp.mp.dps = 50
        quad = [mp.quad(sp.lambdify(te.s, wt.flexibility_integrand(k).subs({a: x, b: y}), "mpmath"), [0, 0.5, 1])
                for k in (0, 1, 2, -1)]
        ref = integrals(x, y)
        assert max(abs(q - r) / abs(r) for q, r in zip(quad, ref)) < mp.mpf(10) ** -45


def test_mass_and_load_accurate_on_the_alpha_beta_grid():
    mp.mp.dps = 50
    consts = {te.rho: PARAMS["rho"], te.A1: PARAMS["A1"], te.L: PARAMS["L"]}
    acc = {te.a0x: 1.3, te.a0y: -2.1, te.a1x: 0.7, te.a1y: 4.0}
    M_ref = sp.lambdify([a, b], wt.mass_consistent().subs(consts), "mpmath")
    f_ref = sp.lambdify([a, b], wt.inertia_load_consistent().subs({**consts, **acc}), "mpmath")
    al, be = np.array(PAIRS).T
    M = element.mass(PARAMS["rho"], PARAMS["A1"], PARAMS["L"], al, beta=be)
    f = element.inertia_load(PARAMS["rho"], PARAMS["A1"], PARAMS["L"], al, [1.3, -2.1], [0.7, 4.0], beta=be)
    for i, (x, y) in enumerate(PAIRS):
        assert _row_scaled_error(M[i], mp.matrix(M_ref(mp.mpf(x), mp.mpf(y)))) <= TOL, (x, y)
        ref = mp.matrix(f_ref(mp.mpf(x), mp.mpf(y)))
        scale = max(abs(r) for r in ref)
        assert max(float(abs(mp.mpf(float(f[i][j])) - ref[j]) / scale) for j in range(6)) <= TOL, (x, y)


def test_quartic_geometric_stiffness_against_the_derivation():
    mp.mp.dps = 50
    coeffs = [0.7, -1.1, 2.3, 0.4, -0.9]
    ref = sp.lambdify([], wt.geometric_stiffness_quartic().subs({te.L: PARAMS["L"], **dict(zip(wt.n, coeffs))}),
                      "mpmath")
    KG = element.geometric_stiffness(PARAMS["L"], coeffs)
    assert _row_scaled_error(KG, mp.matrix(ref())) <= TOL


def test_constant_width_through_the_width_kernels_is_todays_element():
    """beta = 0 in the width kernels gives the one-parameter kernels' numbers (to round-off; U = 1, w = 0 and
    e = alpha are exact there) and alpha = 0 the n = 3 law's stiffness (both kernels within TOL of the truth)."""
    al = np.array([x for x in ALPHAS])
    K_hw = element.stiffness(PARAMS["E"], PARAMS["A1"], PARAMS["I1"], PARAMS["L"], al, beta=0.0 * al)
    K_1 = element.stiffness(PARAMS["E"], PARAMS["A1"], PARAMS["I1"], PARAMS["L"], al)
    assert np.max(np.abs(K_hw - K_1) / np.abs(K_1).max(axis=-1, keepdims=True)) <= 1e-15
    K_hw3 = element.stiffness(PARAMS["E"], PARAMS["A1"], PARAMS["I1"], PARAMS["L"], 0.0 * al, beta=al)
    K_3 = element.stiffness(PARAMS["E"], PARAMS["A1"], PARAMS["I1"], PARAMS["L"], al, n=3)
    assert np.max(np.abs(K_hw3 - K_3) / np.abs(K_3).max(axis=-1, keepdims=True)) <= TOL


@pytest.mark.parametrize("call, word", [
    (lambda: element.stiffness(71e9, 1e-4, 1e-9, 0.1, 0.0, beta=-1.0), "taper ratio beta must be > -1 (section must stay positive), got -1.0"),
    (lambda: element.stiffness(71e9, 1e-4, 1e-9, 0.1, 0.0, n=3, beta=0.1), "n must be 1, got 3"),
    (lambda: element.mass(2700.0, 1e-4, 0.1, 0.0, beta=float("nan")), "beta must be finite"),
    (lambda: element.geometric_stiffness(0.1, [1.0] * 6), "last dimension of 4 (n0..n3) or 5"),
])
def test_bad_width_taper_input_names_the_value(call, word):
    with pytest.raises(ValueError) as info:
        call()
    assert word in str(info.value) and "\n" not in str(info.value)
