"""The frame element of a link whose height and width both taper linearly (thesis §3.2-3.4, extended).

A link section h x w, with h the height in the plane of motion and w the thickness across which the link bends
(A = h w, I = h w**3 / 12), both linear along the element::

    h = h1 (1 + a s),   w = w1 (1 + b s)      =>   A(s) = A1 (1 + a s)(1 + b s),   I(s) = I1 (1 + a s)(1 + b s)**3

(s = x/L, local DOF order (u1, v1, th1, u2, v2, th2) as in :mod:`derive.tapered_element`; a is that module's
``alpha``, b is :data:`beta`).  b = 0 is the thesis arms' law (n = 1 there); a = 0 is the n = 3 law.

**Stiffness.**  The flexibility method of §3.2 is unchanged (:func:`derive.tapered_element.stiffness_in_g`): the
element matrices are rational in the flexibility integrals

    g_k(a, b) = int_0^1 s**k / ((1 + a s)(1 + b s)**3) ds  (k = 0, 1, 2),   c0(a, b) = int_0^1 ds / ((1 + a s)(1 + b s))

(A_i = L**i/(E I1) g_{i-1}, C = L/(E A1) c0; Eqs. 3.11, 3.17, 3.19).

**The flexibility integrals through one substitution.**  Their partial-fraction closed forms carry (a - b)**-3
and a**-1, b**-1 and cancel catastrophically for a ~ b and for small a, b.  The change of variable
u = s/(1 + b s) (s = u/(1 - b u), 1 + b s = 1/(1 - b u), 1 + a s = (1 + (a - b) u)/(1 - b u)) turns them into

    g_k(a, b) = int_0^U u**k (1 - b u)**(2 - k) / (1 + (a - b) u) du,        U = 1/(1 + b),           (1)

a polynomial of degree 2 - k over a single linear factor.  With t = u/U, e = (a - b)/(1 + b) and w = b/(1 + b):

    g_2 = U**3 G_2(e),   g_1 = U**2 (G_1(e) - w G_2(e)),   g_0 = U (G_0(e) - 2 w G_1(e) + w**2 G_2(e)),
    c0  = U G_0(e),                                                                                   (2)

where G_m(e) = int_0^1 t**m/(1 + e t) dt are the n = 1 flexibility integrals of the one-parameter law, which the
generated code already evaluates stably on e > -1 (series for |e| <= 0.5, log1p beyond).  e > -1 exactly when
a > -1, and a ~ b is e ~ 0, where the series holds: no (a - b) is ever divided by.  The sums in (2) are
int_0^1 t**k (1 - w t)**(2-k)/(1 + e t) dt expanded: for b <= 0 (w <= 0) their terms have one sign, and for b > 0
(0 < w < 1) the factor (1 - w t) stays >= 1 - w, so the cancellation is bounded (measured in the kernel tests).
:func:`substitution_identity` proves (1) as an identity of the integrands.

**Mass, inertia load, geometric stiffness.**  The consistent mass and the consistent load of a linear
acceleration field are int N^T rho A N and int N^T rho A a with A quadratic in s: polynomials in a, b.  The axial
force of a rigidly accelerating element is now a quartic in s (rho A is quadratic, the acceleration linear), so
the geometric stiffness needs one more component, G_4 = (1/L) int_0^1 s**4 phi_i' phi_j' ds, beside the G_0..G_3
of :mod:`derive.geometric_stiffness`.
"""
from __future__ import annotations

from functools import lru_cache

import sympy as sp

from . import geometric_stiffness as gs
from . import tapered_element as te

#: the width taper ratio b: w(s) = w1 (1 + b s)
beta = sp.Symbol("beta", real=True)
#: the substitution's parameters: U = 1/(1 + b), w = b/(1 + b), e = (a - b)/(1 + b)
U, w, e = sp.symbols("U w e", real=True)
#: the one-parameter (n = 1) flexibility integrals G_0, G_1, G_2 at e
G = sp.symbols("G0 G1 G2", real=True)
#: the coefficients n0..n4 of the quartic axial force N(s) = sum n_k s**k
n = (*gs.n, sp.Symbol("n4", real=True))


def area(sv=te.s):
    return te.A1 * (1 + te.alpha * sv) * (1 + beta * sv)


def inertia(sv=te.s):
    return te.I1 * (1 + te.alpha * sv) * (1 + beta * sv) ** 3


# --------------------------------------------------------------------------------------------
# flexibility integrals
# --------------------------------------------------------------------------------------------
def flexibility_integrand(k: int):
    """s**k I1/I(s): the integrand of g_k; k = -1 stands for the axial A1/A(s) of c0."""
    if k == -1:
        return 1 / ((1 + te.alpha * te.s) * (1 + beta * te.s))
    return te.s**k / ((1 + te.alpha * te.s) * (1 + beta * te.s) ** 3)


def substituted_integrand(k: int):
    """The integrand of Eq. (1) in u (k = -1: c0, whose substituted integrand is 1/(1 + (a - b) u))."""
    u = sp.Symbol("u", real=True)
    if k == -1:
        return u, 1 / (1 + (te.alpha - beta) * u)
    return u, u**k * (1 - beta * u) ** (2 - k) / (1 + (te.alpha - beta) * u)


def substitution_identity(k: int) -> sp.Expr:
    """integrand_s - integrand_u(u(s)) du/ds with u = s/(1 + b s): zero for the identity (1) to hold; the limits
    u(0) = 0 and u(1) = 1/(1 + b) = U are those of (1)."""
    u, f_u = substituted_integrand(k)
    u_of_s = te.s / (1 + beta * te.s)
    return sp.simplify(flexibility_integrand(k) - f_u.subs(u, u_of_s) * sp.diff(u_of_s, te.s))


@lru_cache(maxsize=None)
def flexibility_integrals_substituted() -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """(g0, g1, g2, c0) of Eq. (2) in U, w and the symbols G0, G1, G2 (the n = 1 integrals at e)."""
    out = []
    for k in range(3):
        # (1 - b u)**(2-k) u**k with u = U t: sum_i binom(2-k, i) (-b U)**i U**k t**(k+i), and du = U dt
        out.append(sp.expand(sum(sp.binomial(2 - k, i) * (-w) ** i * U ** (k + 1) * G[k + i] for i in range(3 - k))))
    out.append(U * G[0])
    return tuple(out)


def substitution_values():
    """{U, w, e}: the substitution's parameters in a and b."""
    return {U: 1 / (1 + beta), w: beta / (1 + beta), e: (te.alpha - beta) / (1 + beta)}


@lru_cache(maxsize=None)
def g_substituted_closed_forms() -> tuple[sp.Expr, ...]:
    """(g0, g1, g2, c0) of Eq. (2) with the closed forms of G_m(e) and U, w, e in a, b (for the proofs)."""
    G_of_e = [c.subs(te.alpha, e) for c in te.g_closed_forms(1)]
    sub = dict(zip(G, G_of_e))
    vals = substitution_values()
    return tuple(f.subs(sub).subs(vals) for f in flexibility_integrals_substituted())


@lru_cache(maxsize=None)
def g_partial_fraction_closed_forms(special: tuple = ()) -> tuple[sp.Expr, ...]:
    """(g0, g1, g2, c0) by partial fractions in s and termwise integration: the textbook closed forms, with
    (a - b)**-3 and a**-1, b**-1 in them.  Correct for a != b, a, b != 0, and useless in double precision near
    those lines; used only as an independent reference (evaluated with many digits).  ``special``: pairs
    (symbol, value) substituted into the integrand first (the lines a = b, a = 0, b = 0 have forms of their
    own)."""
    out = []
    for k in (0, 1, 2, -1):
        total = 0
        for term in sp.Add.make_args(sp.apart(sp.cancel(flexibility_integrand(k).subs(dict(special))), te.s)):
            if term.is_polynomial(te.s):
                total += sp.integrate(term, (te.s, 0, 1))
                continue
            const, factor = term.as_independent(te.s, as_Add=False)
            base, exponent = factor.as_base_exp()  # factor = (c + m s)**(-power)
            power, c = -exponent, base.subs(te.s, 0)
            slope = sp.diff(base, te.s) / c
            coeff = const / c**power
            if power == 1:
                total += coeff * sp.log(1 + slope) / slope
            else:
                total += coeff * (1 - (1 + slope) ** (1 - power)) / (slope * (power - 1))
        out.append(total)
    return tuple(out)


# --------------------------------------------------------------------------------------------
# element matrices
# --------------------------------------------------------------------------------------------
def stiffness_in_g() -> sp.Matrix:
    """The exact stiffness in E, A1, I1, L and g0, g1, g2, c0: the flexibility method does not depend on the
    section law (:func:`derive.tapered_element.stiffness_in_g`)."""
    return te.stiffness_in_g()


def stiffness_closed_form() -> sp.Matrix:
    """The exact stiffness with the closed forms of Eq. (2) substituted."""
    return stiffness_in_g().subs(dict(zip((*te.g, te.c0), g_substituted_closed_forms())))


@lru_cache(maxsize=None)
def mass_consistent() -> sp.Matrix:
    """6x6 consistent mass int_0^L N^T rho A(x) N dx with A = A1 (1 + a s)(1 + b s); polynomial in a, b."""
    N = te.shape_functions()
    integrand = (N.T * N) * te.rho * area() * te.L
    return integrand.applyfunc(lambda x: sp.factor(sp.integrate(sp.expand(x), (te.s, 0, 1))))


@lru_cache(maxsize=None)
def inertia_load_consistent() -> sp.Matrix:
    """6-vector int_0^L N^T rho A(x) (a0 + a1 x/L) dx (local axial/transverse components, moments included)."""
    N = te.shape_functions()
    acc = sp.Matrix([te.a0x + te.a1x * te.s, te.a0y + te.a1y * te.s])
    integrand = (N.T * acc) * te.rho * area() * te.L
    return integrand.applyfunc(lambda x: sp.factor(sp.integrate(sp.expand(x), (te.s, 0, 1))))


# --------------------------------------------------------------------------------------------
# geometric stiffness of a quartic axial force
# --------------------------------------------------------------------------------------------
def axial_force_from_motion() -> sp.Expr:
    """N(s) = N2 - rho A1 L int_s^1 (1 + a t)(1 + b t)(a0x + a1x t) dt: the axial force of a rigidly accelerating
    element (Eq. 1 of :mod:`derive.geometric_stiffness` with this module's area), a quartic in s."""
    t = sp.Symbol("t", real=True)
    load = te.rho * area(t) * te.L * (te.a0x + te.a1x * t)
    return sp.expand(gs.N2 - sp.integrate(sp.expand(load), (t, te.s, 1)))


def axial_force_coefficients() -> tuple[sp.Expr, ...]:
    """(n0, .., n4) of :func:`axial_force_from_motion` in rho, A1, L, a, b, a0x, a1x, N2."""
    poly = sp.Poly(axial_force_from_motion(), te.s)
    return tuple(sp.factor(poly.coeff_monomial(te.s**k)) for k in range(len(n)))


@lru_cache(maxsize=None)
def geometric_stiffness_quartic() -> sp.Matrix:
    """K_G = sum_k n_k G_k, k = 0..4 (G_0..G_3 of :mod:`derive.geometric_stiffness`, G_4 alike)."""
    dphi = te.shape_functions()[1, :].diff(te.s)
    G4 = (dphi.T * dphi).applyfunc(lambda x: sp.integrate(sp.expand(te.s**4 * x), (te.s, 0, 1)) / te.L)
    out = sp.zeros(6, 6)
    for nk, Gk in zip(n, (*gs.geometric_stiffness_components(), G4)):
        out += nk * Gk
    return out.applyfunc(sp.factor)
