"""Symbolic derivation of the linearly tapered frame element (thesis §2.2, §3.2-3.4).

Local DOF order (u1, v1, th1, u2, v2, th2); x runs from node 1 (x = 0) to node 2 (x = L), s = x/L.

Section laws (Eqs. 3.3-3.5, 3.15, 3.16)::

    A(x) = A1 (1 + alpha s)            axial
    I(x) = I1 (1 + alpha s)**n         bending; n = 1: the height tapers in the plane of motion and
                                       bending is across the constant thickness (the thesis arms);
                                       n = 3: the taper is in the bending depth.

Everything is expressed through the dimensionless *flexibility integrals*::

    g_k(alpha; n) = int_0^1 s**k (1 + alpha s)**(-n) ds        k = 0, 1, 2

so that the thesis' A_i = int x**(i-1)/EI dx = L**i/(E I1) g_{i-1} (Eq. 3.11, 3.17) and
C = int dx/EA = L/(E A1) g_0(alpha; 1) (Eq. 3.19).  The element matrices are rational in the g_k and
well conditioned; the closed forms of the g_k (logarithms) are not, near alpha = 0, which is why the
generated code switches to their exact Taylor series there (see :func:`g_series_coefficients`).
"""
from __future__ import annotations

from functools import lru_cache

import sympy as sp

s, x = sp.symbols("s x", real=True)
alpha = sp.Symbol("alpha", real=True)
E, rho, A1, I1, L = sp.symbols("E rho A1 I1 L", positive=True)
#: flexibility-integral symbols g0, g1, g2 (bending) and c0 (axial)
g = sp.symbols("g0 g1 g2", positive=True)
c0 = sp.Symbol("c0", positive=True)

DOFS = ("u1", "v1", "th1", "u2", "v2", "th2")
AXIAL = (0, 3)
BENDING = (1, 2, 4, 5)


# --------------------------------------------------------------------------------------------
# shape functions (Eqs. 2.1, 2.5, 2.6, 3.37)
# --------------------------------------------------------------------------------------------
def shape_functions() -> sp.Matrix:
    """2x6 matrix N(s): rows (axial u, transverse v), linear axial and cubic Hermite bending."""
    H1 = 1 - 3 * s**2 + 2 * s**3
    H2 = L * (s - 2 * s**2 + s**3)
    H3 = 3 * s**2 - 2 * s**3
    H4 = L * (-(s**2) + s**3)
    return sp.Matrix([[1 - s, 0, 0, s, 0, 0], [0, H1, H2, 0, H3, H4]])


def area(sv=s):
    return A1 * (1 + alpha * sv)


def inertia(n: int, sv=s):
    return I1 * (1 + alpha * sv) ** n


# --------------------------------------------------------------------------------------------
# stiffness by the flexibility method (§3.2)
# --------------------------------------------------------------------------------------------
def bending_stiffness_from_flexibility() -> sp.Matrix:
    """4x4 bending stiffness on (v1, th1, v2, th2) in terms of the thesis' A1, A2, A3 (Eq. 3.27).

    The element is clamped at node 2 and loaded at node 1 by a shear Q1 (along +v) and a moment M1
    (along +th).  The bending moment is M(x) = Q1 x - M1 (Eq. 3.7 ff.); Castigliano's theorem on the
    complementary energy U = int M**2/(2 E I) dx (Eq. 3.6) gives the node-1 flexibility
        v1 = A3 Q1 - A2 M1,   th1 = -A2 Q1 + A1 M1,        A_i = int_0^L x**(i-1)/(E I) dx.
    Its inverse is the node-1 stiffness (1/D1) [[A1, A2], [A2, A3]], D1 = A1 A3 - A2**2 (Eq. 3.18);
    the node-2 end forces follow from equilibrium, Q2 = -Q1 and M2 = Q1 L - M1.
    """
    a1, a2, a3 = sp.symbols("A_1 A_2 A_3", positive=True)
    Q1, M1 = sp.symbols("Q1 M1")
    Mx = Q1 * x - M1
    # complementary energy: each power x**k of M(x)**2 integrates against 1/EI to A_(k+1)
    A = (a1, a2, a3)
    U = sp.Rational(1, 2) * sum(coef * A[k] for (k,), coef in sp.Poly(sp.expand(Mx**2), x).terms())
    flex = sp.Matrix([[sp.diff(U, Q1, Q1), sp.diff(U, Q1, M1)], [sp.diff(U, M1, Q1), sp.diff(U, M1, M1)]])
    k11 = flex.inv()
    H = sp.Matrix([[-1, 0], [L, -1]])  # (Q2, M2) = H (Q1, M1)
    kb = sp.BlockMatrix([[k11, k11 * H.T], [H * k11, H * k11 * H.T]]).as_explicit()
    return sp.simplify(kb), (a1, a2, a3)


@lru_cache(maxsize=None)
def stiffness_in_g() -> sp.Matrix:
    """6x6 exact stiffness in terms of E, A1, I1, L and the symbols g0, g1, g2 (bending) and c0
    (axial).  Valid for any n: n only enters through the values of the g_k."""
    kb, (a1, a2, a3) = bending_stiffness_from_flexibility()
    flex_A = {a1: L / (E * I1) * g[0], a2: L**2 / (E * I1) * g[1], a3: L**3 / (E * I1) * g[2]}
    kb = sp.simplify(kb.subs(flex_A))
    C = L / (E * A1) * c0  # Eq. 3.19
    K = sp.zeros(6, 6)
    ka = 1 / C
    for i, I in enumerate(AXIAL):
        for j, J in enumerate(AXIAL):
            K[I, J] = ka if i == j else -ka
    for i, I in enumerate(BENDING):
        for j, J in enumerate(BENDING):
            K[I, J] = sp.factor(kb[i, j])
    return K


# --------------------------------------------------------------------------------------------
# flexibility integrals: closed forms and series
# --------------------------------------------------------------------------------------------
@lru_cache(maxsize=None)
def g_closed_forms(n: int) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Closed forms of g_k(alpha; n), k = 0, 1, 2, for alpha > -1, alpha != 0."""
    ap = sp.Symbol("alpha_p", positive=True)  # integrate for alpha > 0, continue analytically
    out = []
    for k in range(3):
        val = sp.integrate(s**k / (1 + ap * s) ** n, (s, 0, 1))
        out.append(sp.simplify(val.subs(ap, alpha)))
    return tuple(out)


def axial_closed_form() -> sp.Expr:
    """c0 = int_0^1 ds/(1 + alpha s) = ln(1 + alpha)/alpha (Eq. 3.19)."""
    return g_closed_forms(1)[0]


def g_series_coefficients(n: int, k: int, order: int) -> list[sp.Rational]:
    """Exact Taylor coefficients of g_k(alpha; n) about alpha = 0:
    (1 + alpha s)**(-n) = sum_j binomial(-n, j) alpha**j s**j, integrated term by term."""
    return [sp.binomial(-n, j) / sp.Integer(k + j + 1) for j in range(order + 1)]


def stiffness_closed_form(n: int) -> sp.Matrix:
    """The exact stiffness with the closed-form g_k substituted (the form the thesis prints)."""
    sub = dict(zip(g, g_closed_forms(n)))
    sub[c0] = axial_closed_form()
    return stiffness_in_g().subs(sub)


def stiffness_uniform() -> sp.Matrix:
    """Eq. 2.10: the uniform frame element (the alpha -> 0 limit)."""
    EA, EI = E * A1 / L, E * I1
    K = sp.Matrix(
        [
            [EA, 0, 0, -EA, 0, 0],
            [0, 12 * EI / L**3, 6 * EI / L**2, 0, -12 * EI / L**3, 6 * EI / L**2],
            [0, 6 * EI / L**2, 4 * EI / L, 0, -6 * EI / L**2, 2 * EI / L],
            [-EA, 0, 0, EA, 0, 0],
            [0, -12 * EI / L**3, -6 * EI / L**2, 0, 12 * EI / L**3, -6 * EI / L**2],
            [0, 6 * EI / L**2, 2 * EI / L, 0, -6 * EI / L**2, 4 * EI / L],
        ]
    )
    return K


# --------------------------------------------------------------------------------------------
# consistent mass (§3.3, Eqs. 3.28, 3.35) and inertia load (§3.4)
# --------------------------------------------------------------------------------------------
@lru_cache(maxsize=None)
def mass_consistent() -> sp.Matrix:
    """6x6 consistent mass  int_0^L N^T rho A(x) N dx  (Eqs. 3.28, 3.35); polynomial in alpha."""
    N = shape_functions()
    integrand = (N.T * N) * rho * area() * L
    return integrand.applyfunc(lambda e: sp.factor(sp.integrate(sp.expand(e), (s, 0, 1))))


def mass_uniform() -> sp.Matrix:
    """Eq. 2.11: the uniform element's consistent mass."""
    m = rho * A1 * L / 420
    return m * sp.Matrix(
        [
            [140, 0, 0, 70, 0, 0],
            [0, 156, 22 * L, 0, 54, -13 * L],
            [0, 22 * L, 4 * L**2, 0, 13 * L, -3 * L**2],
            [70, 0, 0, 140, 0, 0],
            [0, 54, 13 * L, 0, 156, -22 * L],
            [0, -13 * L, -3 * L**2, 0, -22 * L, 4 * L**2],
        ]
    )


#: local acceleration field a(s) = a0 + a1 s, components (axial x, transverse y)
a0x, a0y, a1x, a1y = sp.symbols("a0x a0y a1x a1y", real=True)


@lru_cache(maxsize=None)
def inertia_load_consistent() -> sp.Matrix:
    """6-vector  int_0^L N^T rho A(x) (a0 + a1 x/L) dx  for a linear acceleration field.

    The rigid-body acceleration of a point of a rotating link is linear in its distance from the
    joint (Eq. 2.17), so this consistent load is exact for it; the d'Alembert inertia load is its
    negative.  Moments included (rows th1, th2)."""
    N = shape_functions()
    acc = sp.Matrix([a0x + a1x * s, a0y + a1y * s])
    integrand = (N.T * acc) * rho * area() * L
    return integrand.applyfunc(lambda e: sp.factor(sp.integrate(sp.expand(e), (s, 0, 1))))


# --------------------------------------------------------------------------------------------
# rotation to global coordinates (Eqs. 2.12-2.14): trigonometric structure
# --------------------------------------------------------------------------------------------
theta = sp.Symbol("theta", real=True)
TRIG_BASIS = ("1", "cos", "sin", "cos2", "sin2")


def rotation_matrix(th=theta, nodes=(1, 2)) -> sp.Matrix:
    """Eq. 2.12: local = T * global.  ``nodes`` selects which nodes' translations are rotated:
    (1, 2) is the thesis' T; (1,) rotates node 1 only — the first element of link 2 when the elbow's
    translations are kept in link 1's axes (then th is the relative angle of link 2)."""
    c, sn = sp.cos(th), sp.sin(th)
    T = sp.eye(6)
    for node in nodes:
        b = 3 * (node - 1)
        T[b : b + 2, b : b + 2] = sp.Matrix([[c, sn], [-sn, c]])
    return T


@lru_cache(maxsize=None)
def rotation_components_symbolic(nodes=(1, 2)) -> tuple[sp.Matrix, ...]:
    """Tᵀ(θ) k T(θ) = k0 + k_c cosθ + k_s sinθ + k_c2 cos2θ + k_s2 sin2θ for a symmetric 6x6 k.

    Translation-translation blocks are quadratic in (cos θ, sin θ), hence in {1, cos2θ, sin2θ};
    translation-rotation blocks are linear, hence in {cosθ, sinθ}; rotation-rotation entries are
    constant.  Returns the five 6x6 coefficient matrices as linear expressions in the entries of a
    generic symmetric k (symbols k_ij, i <= j).  ``nodes`` as in :func:`rotation_matrix`."""
    ksym = sp.Matrix(6, 6, lambda i, j: sp.Symbol(f"k_{min(i, j)}{max(i, j)}"))
    T = rotation_matrix(nodes=nodes)
    full = (T.T * ksym * T).applyfunc(lambda e: sp.expand(sp.expand_trig(e)))
    c, sn = sp.cos(theta), sp.sin(theta)
    parts = [sp.zeros(6, 6) for _ in TRIG_BASIS]
    for i in range(6):
        for j in range(6):
            e = sp.expand(full[i, j].subs({c**2: (1 + sp.Symbol("C2")) / 2, sn**2: (1 - sp.Symbol("C2")) / 2}))
            e = sp.expand(e.subs(c * sn, sp.Symbol("S2") / 2))
            poly = sp.Poly(e, c, sn, sp.Symbol("C2"), sp.Symbol("S2"))
            for monom, coeff in poly.terms():
                key = {(0, 0, 0, 0): 0, (1, 0, 0, 0): 1, (0, 1, 0, 0): 2, (0, 0, 1, 0): 3, (0, 0, 0, 1): 4}[monom]
                parts[key][i, j] += coeff
    return tuple(parts), ksym
