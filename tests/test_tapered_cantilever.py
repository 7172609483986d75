"""N = 1 with a rigid joint: the clamped-free tapered beam against its own reference, independent of the
finite elements.

A link h = h1(1 + a s), w = w1(1 + b s) (s = x/L) has A = A1 (1 + a s)(1 + b s) and I = I1 (1 + a s)(1 + b s)³
(I = h w³/12: in-plane bending across the width; a height taper is the thesis arms' law A, I ∝ 1 + a s, a width
taper at constant height is A ∝ 1 + b s, I ∝ (1 + b s)³). Its free vibration (E I w'')'' = ρ A ω² w is, in s,

    (p w'')'' = λ q w,   p = (1 + a s)(1 + b s)³,  q = (1 + a s)(1 + b s),  λ = ρ A1 ω² L⁴ / (E I1),

clamped at the root (w = w' = 0), and at the tip M = p w'' = 0 with the shear carrying a point mass m:
M' = −λ μ w, μ = m / (ρ A1 L). Two references:

* the Taylor series in s about the root (a recurrence, the coefficients being polynomials; it converges up to
  the nearest zero of p, s = −1/a or −1/b, so on [0, 1] for taper ratios in (0, 2)), summed at 30 digits with
  mpmath; the roots of the 2×2 tip determinant are λ;
* for the width taper (a = 0) the classical wedge solution (Mabie & Rogers; Conway, Becker & Dubil): with ξ the
  distance from the virtual apex, A = A0 ξ, I = I0 ξ³ and κ⁴ = ρ A0 ω² / (E I0),

      w = ξ^(−1/2) [C1 J1(z) + C2 Y1(z) + C3 I1(z) + C4 K1(z)],   z = 2 κ √ξ,

  whose 4×4 clamped-free determinant is solved with mpmath.

Both agree to 30 digits (b = −0.7 with a tip mass), and the series gives the uniform beam's βL = λ^(1/4) =
1.8751040687119611664, ... The one-link arm (the exact element, a 1e12 N·m/rad joint) is checked against the
series for height and width tapers to 0.3, with and without a tip mass.
"""
import math
from dataclasses import replace
from functools import lru_cache

import mpmath as mp
import numpy as np
import pytest
import scipy.optimize

from taperarm import build_model, load_system
from taperarm.modal.analysis import natural_frequencies
from taperarm.model.system import Link, PointMass

DIGITS = 30
LENGTH, HEIGHT, WIDTH = 0.5, 0.05, 0.006  # m: the uniform cantilever of tests/test_nlink.py
ELEMENTS = 100


def _product(one, *roots):
    """Coefficients (ascending) of prod (1 + r s)."""
    out = [one]
    for r in roots:
        out = [(out[i] if i < len(out) else 0 * one) + (r * out[i - 1] if i else 0 * one) for i in range(len(out) + 1)]
    return out


def _tip_determinant(lam, a, b, mu, one, eps):
    """det [M(1), M'(1) + λ μ w(1)] over the two clamped solutions (w = s², s³ + ...), by the series
    w = Σ c_k s^k, M = p w'' = Σ m_k s^k: (k+2)(k+1) m_{k+2} = λ Σ_j q_j c_{k-j} (from M'' = λ q w) and
    m_k = Σ_j p_j (k-j+2)(k-j+1) c_{k-j+2} solved for c_{k+2}. Summed until a window of 8 terms is below
    ``eps`` of the sums."""
    p, q = _product(one, a, b, b, b), _product(one, a, b)
    columns = []
    for c2, c3 in ((one, 0 * one), (0 * one, one)):
        c = [0 * one, 0 * one, c2, c3]
        m = [2 * c2, 6 * c3 + 2 * p[1] * c2]
        w1, M1, S1 = c2 + c3, m[0] + m[1], m[1]
        small, k = 0, 0
        while small < 8:
            mk = lam * sum(q[j] * c[k - j] for j in range(3) if k >= j) / ((k + 2) * (k + 1))
            ck = (mk - sum(p[j] * (k + 4 - j) * (k + 3 - j) * c[k + 4 - j] for j in range(1, 5))) / ((k + 4) * (k + 3))
            m.append(mk)
            c.append(ck)
            w1, M1, S1 = w1 + ck, M1 + mk, S1 + (k + 2) * mk
            k += 1
            scale = abs(w1) + abs(M1) + abs(S1)
            small = small + 1 if abs(ck) * (k + 4) + abs(mk) * (k + 2) < eps * scale else 0
        columns.append((M1, S1 + lam * mu * w1))
    (Ma, Sa), (Mb, Sb) = columns
    return Ma * Sb - Mb * Sa


def _polish(f, x0):
    """A root of f near the float estimate x0, by the secant method at the working precision of mpmath."""
    return mp.findroot(f, (mp.mpf(x0), mp.mpf(x0) * (1 + mp.mpf(10) ** -9)), solver="secant")


def _bracket_roots(f, count, lo=0.5, hi=12.0, step=0.25):
    """The first ``count`` roots of a float function f(β) by a grid scan (the βL of a clamped-free beam are
    some π apart) and Brent's method."""
    grid = np.arange(lo, hi, step)
    values = [f(x) for x in grid]
    out = [scipy.optimize.brentq(f, grid[i], grid[i + 1], xtol=1e-14)
           for i in range(len(grid) - 1) if values[i] * values[i + 1] < 0]
    assert len(out) >= count
    return out[:count]


@lru_cache(maxsize=None)
def series_beta(a: float, b: float, mu: float = 0.0, count: int = 3, digits: int = DIGITS) -> tuple:
    """βL = λ^(1/4) of the first ``count`` clamped-free modes, by the series (floats to bracket, mpmath to
    ``digits`` to polish)."""
    guesses = _bracket_roots(lambda t: _tip_determinant(t**4, a, b, mu, 1.0, 1e-17), count)
    with mp.workdps(digits):
        A, B, MU = mp.mpf(a), mp.mpf(b), mp.mpf(mu)
        eps = mp.mpf(10) ** -digits
        f = lambda t: _tip_determinant(t**4, A, B, MU, mp.mpf(1), eps)  # noqa: E731
        return tuple(+_polish(f, g) for g in guesses)


def _wedge_columns(kappa, xi, mu_prime):
    """For each of J1, Y1, I1, K1: w, w_ξ, ξ³ w_ξξ and (ξ³ w_ξξ)_ξ − μ' w of w = ξ^(−1/2) Z1(z),
    z = 2κ√ξ.

    With d/dz (z^−ν Z_ν) = σ z^−ν Z_(ν+1) and d/dz (z^ν Z_ν) = τ z^ν Z_(ν−1) (J, Y: σ = −1, τ = 1;
    I: σ = τ = 1; K: σ = τ = −1): w = 2κ Z1/z, w_ξ = 4σκ³ Z2/z², ξ³ w_ξξ = z³ Z3/(8κ),
    (ξ³ w_ξξ)_ξ = τ κ z² Z2/4; Z2 and Z3 from Z0, Z1 by the difference of the two rules,
    Z_(ν+1) = σ (τ Z_(ν−1) − (2ν/z) Z_ν)."""
    z = 2 * kappa * mp.sqrt(xi)
    out = []
    rules = ((mp.besselj, -1, 1), (mp.bessely, -1, 1), (mp.besseli, 1, 1), (mp.besselk, -1, -1))
    for Z, sigma, tau in rules:
        z0, z1 = Z(0, z), Z(1, z)
        z2 = sigma * (tau * z0 - 2 / z * z1)
        z3 = sigma * (tau * z1 - 4 / z * z2)
        w = 2 * kappa * z1 / z
        out.append((w, 4 * sigma * kappa**3 * z2 / z**2, z**3 * z3 / (8 * kappa),
                    tau * kappa * z**2 * z2 / 4 - mu_prime * w))
    return out


def wedge_beta(b: float, mu: float, near, digits: int = DIGITS) -> tuple:
    """βL of the clamped-free beam A = A0 ξ, I = I0 ξ³ (width w_tip / w_root = 1 + b, constant height): the
    zeros of the Bessel solution's 4×4 determinant nearest to ``near``. Root ξ_r = −L/b, tip
    ξ_t = (1 + b) ξ_r; clamped w = w_ξ = 0 at ξ_r, free ξ³ w_ξξ = 0 and (ξ³ w_ξξ)_ξ = ω² m w / (E I0) at ξ_t. In
    units of L (I0 = I1/ξ_r³, A0 = A1/ξ_r): κ⁴ = λ ξ_r² and ω² m / (E I0) = λ μ ξ_r³ = κ⁴ μ ξ_r. I1(z) and
    K1(z) at z = 2κ√ξ_r differ by e^(2z): the determinant loses some digits to cancellation."""
    with mp.workdps(digits):
        xr = -1 / mp.mpf(b)
        xt = (1 + mp.mpf(b)) * xr

        def det(beta):
            kappa = beta * mp.sqrt(xr)
            root = _wedge_columns(kappa, xr, 0)
            tip = _wedge_columns(kappa, xt, kappa**4 * mp.mpf(mu) * xr)
            return mp.det(mp.matrix([[c[0] for c in root], [c[1] for c in root], [c[2] for c in tip],
                                     [c[3] for c in tip]]))

        return tuple(+_polish(det, g) for g in near)


def _one_link(height_ratio, width_ratio, mass_ratio, elements=ELEMENTS, joint=1e12):
    """The one-link arm: a link of the given taper ratios clamped by a joint of ``joint`` N·m/rad, a tip point
    mass of ``mass_ratio`` times ρ A1 L (no rotary inertia); and the link."""
    sy1 = load_system("sy1")
    link = Link(length=LENGTH, height_root=HEIGHT, height_tip=HEIGHT * height_ratio, width=WIDTH,
                width_tip=WIDTH * width_ratio, elements=elements, joint_stiffness=joint)
    mass = mass_ratio * sy1.rho * link.area(0.0) * LENGTH
    return replace(sy1, links=(link,), tip=PointMass(mass, 0.0), name="tapered-cantilever"), link


def _reference_hz(system, link, beta):
    """f = β² √(E I1 / (ρ A1 L⁴)) / 2π."""
    scale = math.sqrt(system.E * link.second_moment(0.0) / (system.rho * link.area(0.0) * LENGTH**4))
    return np.array([float(b) ** 2 for b in beta]) * scale / (2 * math.pi)


def test_the_series_gives_the_uniform_cantilever_with_and_without_a_tip_mass():
    """a = b = 0: the roots of 1 + cos β cosh β + μ β (cos β sinh β − sin β cosh β) = 0
    (μ = 0: 1.8751, ...)."""
    with mp.workdps(DIGITS):
        for mu in (0, mp.mpf("0.5")):
            def g(b):
                return 1 + mp.cos(b) * mp.cosh(b) + mu * b * (mp.cos(b) * mp.sinh(b) - mp.sin(b) * mp.cosh(b))
            series = series_beta(0.0, 0.0, float(mu))
            exact = [mp.findroot(g, s) for s in series]
            assert max(abs(s / e - 1) for s, e in zip(series, exact)) < mp.mpf(10) ** (3 - DIGITS)
        assert mp.nstr(series_beta(0.0, 0.0)[0], 15) == "1.87510406871196"


def test_the_series_is_the_bessel_wedge_solution():
    """Width 10 → 3 (b = −0.7) with a tip mass of half ρ A1 L: both free-end conditions; two independent
    solutions of the same problem agree to the working precision."""
    series = series_beta(0.0, -0.7, 0.5)
    wedge = wedge_beta(-0.7, 0.5, [float(s) for s in series])
    with mp.workdps(DIGITS):
        assert max(abs(w / s - 1) for w, s in zip(wedge, series)) < mp.mpf(10) ** (3 - DIGITS)


CASES = [  # h_tip / h_root, w_tip / w_root, tip mass / (ρ A1 L)
    (0.6, 1.0, 0.0), (0.3, 1.0, 0.0),  # height taper: A, I ∝ 1 + a s
    (1.0, 0.3, 0.0),  # width taper at constant height: A ∝ 1 + b s, I ∝ (1 + b s)³
    (0.6, 1.0, 0.5), (1.0, 0.3, 0.5),  # with a tip mass
]


@pytest.mark.parametrize("height_ratio, width_ratio, mass_ratio", CASES)
def test_a_one_link_arm_with_a_rigid_joint_is_the_tapered_cantilever(height_ratio, width_ratio, mass_ratio):
    """The exact element's stiffness is exact, its mass is the consistent one: the error is the mesh's,
    O(h⁴) (f3 within 2.6e-8 with 100 elements, 16 times less than with 50); a 1e12 N·m/rad joint against the
    element's E I / h ≈ 1e4 N·m also sets a round-off floor of a few 1e-9 (seen with 200 elements)."""
    beta = series_beta(height_ratio - 1, width_ratio - 1, mass_ratio)
    errors = {}
    for elements in (50, ELEMENTS):
        system, link = _one_link(height_ratio, width_ratio, mass_ratio, elements)
        f = natural_frequencies(build_model(system, "exact"), (0.3,), n_modes=3)
        errors[elements] = f / _reference_hz(system, link, beta) - 1
    assert np.max(np.abs(errors[ELEMENTS])) < 4e-8
    assert 15 < errors[50][2] / errors[ELEMENTS][2] < 17  # h⁴


def test_the_joint_at_1e12_is_rigid_to_well_below_the_tolerance():
    stiff, _ = _one_link(0.3, 1.0, 0.0, joint=1e12)
    stiffer, _ = _one_link(0.3, 1.0, 0.0, joint=1e13)
    f12 = natural_frequencies(build_model(stiff, "exact"), (0.0,), n_modes=3)
    f13 = natural_frequencies(build_model(stiffer, "exact"), (0.0,), n_modes=3)
    assert np.max(np.abs(f13 / f12 - 1)) < 1e-9
