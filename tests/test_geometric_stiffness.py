"""The consistent geometric stiffness (derive/geometric_stiffness.py): proofs of its limits and invariances,
the generated kernel against 50-digit evaluation and against direct quadrature of int N phi_i' phi_j' dx."""
import functools
import json
import shutil
import subprocess
from pathlib import Path

import casadi as ca
import mpmath as mp
import numpy as np
import pytest
import sympy as sp

import taperarm.model.kernels as kernels
from derive import geometric_stiffness as gs
from derive import tapered_element as te

GENERATED = Path(__file__).resolve().parents[1] / "generated"
SERIALIZED = GENERATED / "taperarm_kernels.casadi"


@functools.lru_cache(maxsize=None)
def _serialized(name: str) -> ca.Function:
    """The generated CasADi function ``name`` from generated/'s serialized copy (the no-compiler fallback)."""
    return {f.name(): f for f in ca.StringDeserializer(SERIALIZED.read_text()).unpack()}[name]


def kernel(name: str) -> ca.Function:
    """The generated CasADi function ``name`` as the runtime loads it (compiled, or the in-process fallback)."""
    return kernels.function(name)


#: the stability grid of the element kernels' tests, and the element tapers of sy1's exact model (Model-II,
#: alpha = h_end/h_start - 1 of each of link 1's 20 and link 2's 40 elements) and of the --thesis reading
ALPHAS = sorted({0.0, 10.0, -0.95, -0.9, -0.7, -0.5, -0.4999, 0.5, 0.5001, 2.0, 5.0}
                | {sgn * 10.0**p for sgn in (1, -1) for p in range(-9, 0)}
                | {sgn * 3e-3 for sgn in (1, -1)} | {0.25, -0.25, 0.49, -0.49, 0.51, -0.51}
                | {-0.002 / (0.100 - 0.002 * e) for e in range(20)}
                | {-0.001 / (0.080 - 0.001 * e) for e in range(40)} | {0.001 / 0.041})
TOL = 1e-12
#: a link-2 element of sy1 spinning at 3 rad/s, 0.3 m from the elbow, 2 N of tension beyond it; and the whole
#: link as one element, its joint accelerating at -2 m/s^2 along it, with a free end (N2 = 0: the force varies
#: from its maximum to zero)
ELEMENT = dict(rho=2700.0, A1=0.080 * 0.006, L=0.575 / 40, a0x=-9.0 * 0.3, a1x=-9.0 * 0.575 / 40, N2=2.0)
WHOLE_LINK = dict(rho=2700.0, A1=0.080 * 0.006, L=0.575, a0x=-2.0, a1x=-9.0 * 0.575, N2=0.0)


def _axial_force_coefficients(case, alpha):
    """n0..n3 of Eq. (1) for ``case`` at ``alpha``, evaluated with 50 digits and rounded to double."""
    mp.mp.dps = 50
    syms = [te.rho, te.A1, te.L, te.a0x, te.a1x, gs.N2, te.alpha]
    f = sp.lambdify(syms, sp.Matrix(gs.axial_force_coefficients()), modules="mpmath")
    vals = [mp.mpf(case[k]) for k in ("rho", "A1", "L", "a0x", "a1x", "N2")] + [mp.mpf(alpha)]
    return [float(v) for v in f(*vals)]


def _reference(L, ns):
    """K_G(L, n0..n3) of the derivation with 50 significant digits at the (double) inputs."""
    mp.mp.dps = 50
    f = sp.lambdify([te.L, *gs.n], gs.geometric_stiffness(), modules="mpmath")
    return np.array(mp.matrix(f(mp.mpf(L), *map(mp.mpf, ns))).tolist(), dtype=object)


def _errors(computed, reference):
    """(entry error / the row's largest reference entry, entry error / the entry) over the nonzero entries."""
    err = np.array([[abs(mp.mpf(float(computed[i, j])) - reference[i, j]) for j in range(6)] for i in range(6)])
    ref = np.abs(reference)
    row = np.max(ref, axis=1, keepdims=True)
    nz = ref != 0
    assert np.all(np.asarray(computed, dtype=float)[~nz] == 0.0)
    return float(np.max(err[nz] / np.broadcast_to(row, ref.shape)[nz])), float(np.max(err[nz] / ref[nz]))


def _evaluate(L, ns):
    return np.array(kernel("geometric_stiffness")(L, *ns), dtype=float)


# --------------------------------------------------------------------------------------------------------------
# proofs
# --------------------------------------------------------------------------------------------------------------
KG = gs.geometric_stiffness()


def test_built_on_the_mass_matrix_shape_functions_which_do_not_depend_on_the_taper():
    """K_G uses the transverse row of te.shape_functions, the one of the consistent mass (checked: its Gram
    matrix is the mass's bending block at alpha = 0); alpha does not enter K_G."""
    phi = te.shape_functions()[1, :]
    gram = (phi.T * phi).applyfunc(lambda e: sp.integrate(sp.expand(e), (te.s, 0, 1)))
    bend = list(te.BENDING)
    assert sp.simplify((te.rho * te.A1 * te.L * gram - te.mass_consistent().subs(te.alpha, 0)).extract(bend, bend)) \
        == sp.zeros(4, 4)
    assert KG.free_symbols == {te.L, *gs.n}


def test_constant_force_gives_the_classic_beam_column_matrix():
    """N = n0: n0/(30L) [[36, 3L, -36, 3L], [3L, 4L^2, -3L, -L^2], ...] (6/5, 1/10, 2/15 in n0/L units), for every
    taper alpha (alpha does not enter), in particular alpha -> 0."""
    const = KG.subs({gs.n[1]: 0, gs.n[2]: 0, gs.n[3]: 0})
    assert sp.simplify(const - gs.geometric_stiffness_uniform_force()) == sp.zeros(6, 6)
    kb = const.extract(list(te.BENDING), list(te.BENDING)) * te.L / gs.n[0]
    assert (kb[0, 0], kb[0, 1] / te.L, kb[1, 1] / te.L**2, kb[1, 3] / te.L**2) == \
        (sp.Rational(6, 5), sp.Rational(1, 10), sp.Rational(2, 15), -sp.Rational(1, 30))


def test_symmetric_and_zero_on_the_axial_dofs():
    assert sp.simplify(KG - KG.T) == sp.zeros(6, 6)
    for a in te.AXIAL:
        assert KG[a, :] == sp.zeros(1, 6) and KG[:, a] == sp.zeros(6, 1)


def test_rigid_translations_carry_no_geometric_force():
    """v = const has v' = 0: K_G u = 0 for the transverse (and trivially the axial) translation, for any N."""
    for mode in (sp.Matrix([0, 1, 0, 0, 1, 0]), sp.Matrix([1, 0, 0, 1, 0, 0])):
        assert sp.simplify(KG * mode) == sp.zeros(6, 1)


def test_rigid_rotation_energy_is_the_integral_of_the_axial_force():
    """v = x (unit small rotation about node 1), v' = 1: u^T K_G u = int_0^L N dx = L sum_k n_k/(k+1) — a rotated
    element under tension does store second-order energy (the pendulum stiffness of a spinning link)."""
    rot = sp.Matrix([0, 0, 1, 0, te.L, 1])
    expected = te.L * sum(nk / (k + 1) for k, nk in enumerate(gs.n))
    assert sp.simplify((rot.T * KG * rot)[0] - expected) == 0


def test_exact_energy_of_every_cubic_deflection():
    """For v(x) = c0 + c1 x + c2 x^2 + c3 x^3 (represented exactly by the Hermite functions) and nodal values
    q = (v(0), v'(0), v(L), v'(L)): q^T K_G q = int_0^L N(x) v'(x)^2 dx, with N = sum n_k (x/L)^k."""
    c = sp.symbols("c0:4", real=True)
    xx = te.x
    v = sum(ck * xx**k for k, ck in enumerate(c))
    dv = v.diff(xx)
    q = sp.Matrix([0, v.subs(xx, 0), dv.subs(xx, 0), 0, v.subs(xx, te.L), dv.subs(xx, te.L)])
    N = sum(nk * (xx / te.L) ** k for k, nk in enumerate(gs.n))
    assert sp.expand((q.T * KG * q)[0] - sp.integrate(sp.expand(N * dv**2), (xx, 0, te.L))) == 0


def test_axial_force_of_a_moving_element_is_cubic_and_in_equilibrium():
    """Eq. (1): dN/dx = rho A(x) a_x(x), N(L) = N2; the cubic term n3 = rho A1 L alpha a1x / 3 vanishes only
    for a uniform element (or a1x = 0), where N is the quadratic of the uniform beam."""
    N = gs.axial_force_from_motion()
    ax = te.a0x + te.a1x * te.s
    assert sp.simplify(N.diff(te.s) / te.L - te.rho * te.area() * ax) == 0
    assert sp.simplify(N.subs(te.s, 1) - gs.N2) == 0
    ns = gs.axial_force_coefficients()
    assert sp.expand(sum(nk * te.s**k for k, nk in enumerate(ns)) - N) == 0
    assert sp.simplify(ns[3] - te.rho * te.A1 * te.L * te.alpha * te.a1x / 3) == 0
    assert sp.Poly(N.subs(te.alpha, 0), te.s).degree() == 2


def test_spinning_uniform_link_has_the_textbook_centrifugal_force():
    """A uniform link of length L spinning at omega about node 1, free tip: N = rho A omega^2 (L^2 - x^2)/2."""
    w = sp.Symbol("omega", positive=True)
    N = gs.axial_force_from_motion().subs({te.alpha: 0, te.a0x: 0, te.a1x: -w**2 * te.L, gs.N2: 0})
    assert sp.simplify(N - te.rho * te.A1 * w**2 * (te.L**2 - (te.s * te.L) ** 2) / 2) == 0


# --------------------------------------------------------------------------------------------------------------
# the generated kernel
# --------------------------------------------------------------------------------------------------------------
def test_manifest_lists_the_kernel_with_its_signature():
    manifest = json.loads((GENERATED / "manifest.json").read_text())
    entry = next(f for f in manifest["functions"] if f["name"] == "geometric_stiffness")
    assert [(i["name"], i["shape"]) for i in entry["inputs"]] == [(nm, [1, 1]) for nm in ("L", "n0", "n1", "n2", "n3")]
    assert entry["outputs"] == [{"name": "KG", "shape": [6, 6]}]


@pytest.mark.parametrize("case", [ELEMENT, WHOLE_LINK], ids=["sy1-element", "whole-link"])
def test_kernel_matches_50_digit_reference_on_alpha_grid(case):
    worst_row = worst_entry = 0.0
    for a in ALPHAS:
        ns = _axial_force_coefficients(case, a)
        assert all(v != 0.0 for v in ns[:3]) and (ns[3] != 0.0) == (a != 0.0)
        row, entry = _errors(_evaluate(case["L"], ns), _reference(case["L"], ns))
        assert row <= TOL and entry <= TOL, (a, row, entry)
        worst_row, worst_entry = max(worst_row, row), max(worst_entry, entry)
    print(f"worst relative error: {worst_entry:.2e} per entry, {worst_row:.2e} of the row maximum")


def test_kernel_matches_50_digit_reference_at_random_inputs():
    """All four coefficients nonzero and of either sign; entries may then cancel, so the error is measured
    against the row maximum (as for the element kernels)."""
    rng = np.random.default_rng(20261211)
    for _ in range(200):
        L = 10 ** rng.uniform(-3, 0)
        ns = list(rng.choice([-1, 1], 4) * 10 ** rng.uniform(-3, 4, 4))
        row, _ = _errors(_evaluate(L, ns), _reference(L, ns))
        assert row <= TOL, (L, ns, row)


@pytest.mark.parametrize("ns", [(40.0, -25.0, -12.0, 0.0), (40.0, -25.0, -12.0, 3.5)], ids=["quadratic", "cubic"])
def test_kernel_equals_direct_quadrature(ns):
    """int_0^L N(x) phi_i'(x) phi_j'(x) dx by Gauss-Legendre quadrature, with the Hermite functions written out
    here independently of derive/ (v1, th1, v2, th2 at x = 0 and L)."""
    mp.mp.dps = 30
    L = mp.mpf("0.037")
    dphi = [lambda x: (-6 * x / L**2 + 6 * x**2 / L**3),
            lambda x: (1 - 4 * x / L + 3 * x**2 / L**2),
            lambda x: (6 * x / L**2 - 6 * x**2 / L**3),
            lambda x: (-2 * x / L + 3 * x**2 / L**2)]
    N = lambda x: sum(mp.mpf(nk) * (x / L) ** k for k, nk in enumerate(ns))  # noqa: E731
    quad = np.zeros((6, 6), dtype=object)
    for i, I in enumerate(te.BENDING):
        for j, J in enumerate(te.BENDING):
            quad[I, J] = mp.quad(lambda x: N(x) * dphi[i](x) * dphi[j](x), [0, L], method="gauss-legendre")
    row, entry = _errors(_evaluate(float(L), ns), quad)
    assert row <= TOL and entry <= TOL, (row, entry)


def test_compiled_c_agrees_with_the_serialized_function(tmp_path):
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    lib = tmp_path / "libkernels.so"
    subprocess.run([cc, "-O2", "-fPIC", "-shared", str(GENERATED / "taperarm_kernels.c"), "-o", str(lib), "-lm"],
                   check=True, capture_output=True)
    compiled = ca.external("geometric_stiffness", str(lib))
    for L, ns in [(0.0143, (2.0, -0.3, 0.01, -1e-6)), (0.575, (0.0, 4.1, -7.3, 3.2)), (1.0, (1.0, 0.0, 0.0, 0.0))]:
        serialized = np.array(_serialized("geometric_stiffness")(L, *ns))
        np.testing.assert_allclose(np.array(compiled(L, *ns)), serialized, rtol=1e-15, atol=0)
