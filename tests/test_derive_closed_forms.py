"""Proofs as tests: the thesis closed forms (Eqs. 3.21-3.48) against the SymPy derivation."""
from pathlib import Path

import pytest
import sympy as sp

from derive import errata
from derive import tapered_element as te
from derive.thesis_forms import ALL_FORMS

CHECKS = errata.check_all()
#: printed forms that disagree with the derivation (see generated/errata.md); pinned here
EXPECTED_ERRATA = {("3.32", (3, 3)), ("3.47", (4, 5))}


@pytest.mark.parametrize("check", CHECKS, ids=lambda c: f"Eq{c.form.equation}-{c.entry}")
def test_printed_form_proved_or_recorded(check):
    key = (check.form.equation, check.entry)
    assert check.proved == (key not in EXPECTED_ERRATA)


def test_every_entry_of_both_matrices_is_covered():
    covered = {(c.form.matrix, *sorted(c.entry)) for c in CHECKS}
    missing = [(m, i, j) for m in ("stiffness", "mass") for i in range(6) for j in range(i, 6)
               if (m, i, j) not in covered]
    assert missing == []


def test_errata_point_at_the_derived_form():
    derived = te.mass_consistent()
    assert sp.expand(derived[3, 3] - te.rho * te.A1 * te.L * (3 * te.alpha + 4) / 12) == 0
    assert sp.expand(derived[4, 5] + te.rho * te.A1 * te.L**2 * (15 * te.alpha + 22) / 420) == 0


def test_errata_file_lists_exactly_the_errata():
    text = errata.errata_markdown(CHECKS)
    generated = (Path(__file__).resolve().parents[1] / "generated" / "errata.md").read_text()
    assert text == generated
    for eq, _ in EXPECTED_ERRATA:
        assert f"| {eq} |" in text.split("## Proved")[0]


@pytest.mark.parametrize("n", [1, 3])
def test_uniform_limit_of_exact_stiffness_is_eq_2_10(n):
    K = te.stiffness_closed_form(n)
    lim = K.applyfunc(lambda e: sp.limit(e, te.alpha, 0))
    assert sp.simplify(lim - te.stiffness_uniform()) == sp.zeros(6, 6)


def test_uniform_limit_of_mass_is_eq_2_11():
    assert sp.simplify(te.mass_consistent().subs(te.alpha, 0) - te.mass_uniform()) == sp.zeros(6, 6)


@pytest.mark.parametrize("n", [1, 3])
def test_stiffness_annihilates_rigid_body_motions(n):
    K = te.stiffness_closed_form(n)
    translation_x = sp.Matrix([1, 0, 0, 1, 0, 0])
    translation_y = sp.Matrix([0, 1, 0, 0, 1, 0])
    rotation = sp.Matrix([0, 0, 1, 0, te.L, 1])  # small rotation about node 1
    for mode in (translation_x, translation_y, rotation):
        assert sp.simplify(K * mode) == sp.zeros(6, 1)


def test_stiffness_is_symmetric():
    K = te.stiffness_in_g()
    assert sp.simplify(K - K.T) == sp.zeros(6, 6)


@pytest.mark.parametrize("n", [1, 3])
def test_flexibility_of_cantilever_is_reproduced(n):
    """Independent check of §3.2: clamp node 1; the tip flexibility of the tapered cantilever from
    the unit-load method, int (L-x)^2/EI dx, must equal the inverse of the (v2, th2) stiffness block."""
    K = te.stiffness_closed_form(n)
    k22 = K.extract([4, 5], [4, 5])
    ap = sp.Symbol("ap", positive=True)
    EI = te.E * te.I1 * (1 + ap * te.x / te.L) ** n
    f = sp.Matrix([[sp.integrate((te.L - te.x) ** 2 / EI, (te.x, 0, te.L)), sp.integrate((te.L - te.x) / EI, (te.x, 0, te.L))],
                   [0, sp.integrate(1 / EI, (te.x, 0, te.L))]])
    f[1, 0] = f[0, 1]
    prod = (k22.subs(te.alpha, ap) * f).applyfunc(sp.simplify)
    assert prod == sp.eye(2)


@pytest.mark.parametrize("n", [1, 3])
@pytest.mark.parametrize("k", [0, 1, 2])
def test_series_coefficients_are_the_taylor_series(n, k):
    closed = te.g_closed_forms(n)[k]
    series = sp.series(closed, te.alpha, 0, 7).removeO()
    coeffs = te.g_series_coefficients(n, k, 6)
    assert sp.expand(series - sum(c * te.alpha**j for j, c in enumerate(coeffs))) == 0


def test_inertia_load_of_uniform_element_matches_textbook():
    """Uniform transverse load q = rho A a: forces qL/2 and end moments +-qL^2/12 (opposite signs)."""
    f = te.inertia_load_consistent().subs({te.alpha: 0, te.a0x: 0, te.a1x: 0, te.a1y: 0})
    q = te.rho * te.A1 * te.a0y
    expected = sp.Matrix([0, q * te.L / 2, q * te.L**2 / 12, 0, q * te.L / 2, -q * te.L**2 / 12])
    assert sp.simplify(f - expected) == sp.zeros(6, 1)


def test_inertia_load_resultant_is_mass_times_mean_acceleration():
    f = te.inertia_load_consistent()
    s = te.s
    total_y = sp.integrate(te.rho * te.area() * te.L * (te.a0y + te.a1y * s), (s, 0, 1))
    assert sp.simplify(f[1] + f[4] - total_y) == 0


@pytest.mark.parametrize("nodes", [(1, 2), (1,)])
def test_rotation_components_reconstruct_the_rotated_matrix(nodes):
    parts, ksym = te.rotation_components_symbolic(nodes)
    T = te.rotation_matrix(nodes=nodes)
    th = te.theta
    basis = [1, sp.cos(th), sp.sin(th), sp.cos(2 * th), sp.sin(2 * th)]
    recon = sum((b * p for b, p in zip(basis, parts)), sp.zeros(6, 6))
    assert (T.T * ksym * T - recon).applyfunc(lambda e: sp.simplify(sp.expand_trig(e))) == sp.zeros(6, 6)
