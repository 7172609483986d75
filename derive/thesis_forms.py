"""The closed forms as printed in the thesis (§3.2-3.3), transcribed from the OCR'd text.

Each entry: equation number, the matrix entry it defines (0-based local indices, DOF order
(u1, v1, th1, u2, v2, th2)), the printed expression, and a note on the OCR reading.  The OCR is
damaged in places; where a coefficient is ambiguous the note says what was read, and the appendix A2
listing (which builds the same matrices) is quoted as a second witness.  The tests prove each
printed form equal to :mod:`derive.tapered_element`, or record it as an erratum
(:mod:`derive.errata`).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .tapered_element import A1, E, I1, L, alpha, rho

ln = sp.log(alpha + 1)
den = (alpha + 2) * ln - 2 * alpha  # the common denominator of Eqs. 3.22-3.26


@dataclass(frozen=True)
class PrintedForm:
    equation: str
    entries: tuple[tuple[int, int], ...]  # (row, col) of the 6x6 local matrix, symmetric partner implied
    matrix: str  # "stiffness" (n = 1, the thesis section law) or "mass"
    printed: sp.Expr
    reading: str  # how the OCR was read, and what the appendix code has


STIFFNESS_FORMS = [
    PrintedForm(
        "3.21", ((0, 0), (3, 3)), "stiffness", E * A1 / L * alpha / ln,
        "k11^A = k44^A = -k14^A = 1/C = (E A1/L) alpha/ln(alpha+1); A2: KM1 = (elm*area/h)*ccc/log(ccc+1)",
    ),
    PrintedForm("3.21", ((0, 3),), "stiffness", -E * A1 / L * alpha / ln, "k14^A = -1/C"),
    PrintedForm(
        "3.22", ((1, 1), (4, 4)), "stiffness", E * I1 / L**3 * 2 * alpha**2 * ln / den,
        "k11^B = A1/D1 = (E I1/L^3) 2 alpha^2 ln(alpha+1) / ((alpha+2) ln(alpha+1) - 2 alpha); A2: KM2",
    ),
    PrintedForm(
        "3.25", ((1, 2),), "stiffness", E * I1 / L**2 * 2 * alpha * (alpha - ln) / den,
        "k12^B = A2/D1 = (E I1/L^2) 2 alpha (alpha - ln(alpha+1)) / den; A2: KM3",
    ),
    PrintedForm(
        "3.26", ((2, 2),), "stiffness", E * I1 / L * (2 * ln + alpha * (alpha - 2)) / den,
        "k22^B = A3/D1 = (E I1/L) (2 ln(alpha+1) + alpha (alpha-2)) / den; A2: KM4",
    ),
]

#: Eq. 3.27 writes the remaining entries through A1/D1, A2/D1, A3/D1 (KM2, KM3, KM4 in A2).
_KM2, _KM3, _KM4 = (next(f.printed for f in STIFFNESS_FORMS if f.equation == eq) for eq in ("3.22", "3.25", "3.26"))
STIFFNESS_FORMS += [
    PrintedForm("3.27", ((1, 4),), "stiffness", -_KM2, "-A1/D1"),
    PrintedForm("3.27", ((1, 5),), "stiffness", _KM2 * L - _KM3, "(A1 L - A2)/D1"),
    PrintedForm("3.27", ((2, 4),), "stiffness", -_KM3, "-A2/D1"),
    PrintedForm("3.27", ((2, 5),), "stiffness", _KM3 * L - _KM4, "(A2 L - A3)/D1"),
    PrintedForm("3.27", ((4, 5),), "stiffness", _KM3 - _KM2 * L, "(A2 - A1 L)/D1"),
    PrintedForm("3.27", ((5, 5),), "stiffness", _KM2 * L**2 - 2 * _KM3 * L + _KM4, "(A1 L^2 - 2 A2 L + A3)/D1"),
    PrintedForm("3.23", ((0, 1), (0, 2), (0, 4), (0, 5), (3, 1), (3, 2), (3, 4), (3, 5)), "stiffness",
                sp.Integer(0), "no axial-bending coupling"),
]

_m = rho * A1 * L
MASS_FORMS = [
    PrintedForm("3.29", ((0, 0),), "mass", _m * (alpha + 4) / 12, "m11^A = rho A1 L (alpha+4)/12"),
    PrintedForm("3.30", ((0, 3),), "mass", _m * (alpha + 2) / 12, "m12^A = rho A1 L (alpha+2)/12"),
    PrintedForm(
        "3.32", ((3, 3),), "mass", _m * (3 * alpha + 2) / 12,
        "m22^A: the OCR reads 'pALB.a+2)', i.e. rho A1 L (3 alpha + 2)/12; appendix A2 has (3*ccc+4)/12",
    ),
    PrintedForm("3.39", ((1, 1),), "mass", _m * (3 * alpha + 13) / 35, "m11^B = rho A1 L (3 alpha+13)/35 (OCR 'B.a')"),
    PrintedForm("3.40", ((1, 2),), "mass", _m * L * (7 * alpha + 22) / 420, "m12^B = rho A1 L^2 (7 alpha+22)/420"),
    PrintedForm("3.41", ((1, 4),), "mass", _m * 9 * (alpha + 2) / 140, "m13^B = 9 rho A1 L (alpha+2)/140"),
    PrintedForm("3.42", ((1, 5),), "mass", -_m * L * (6 * alpha + 13) / 420, "m14^B = -rho A1 L^2 (6 alpha+13)/420"),
    PrintedForm("3.43", ((2, 2),), "mass", _m * L**2 * (3 * alpha + 8) / 840, "m22^B = rho A1 L^3 (3 alpha+8)/840"),
    PrintedForm("3.44", ((2, 4),), "mass", _m * L * (7 * alpha + 13) / 420, "m23^B = rho A1 L^2 (7 alpha+13)/420"),
    PrintedForm("3.45", ((2, 5),), "mass", -_m * L**2 * (alpha + 2) / 280, "m24^B = -rho A1 L^3 (alpha+2)/280"),
    PrintedForm("3.46", ((4, 4),), "mass", _m * (10 * alpha + 13) / 35, "m33^B = rho A1 L (10 alpha+13)/35"),
    PrintedForm(
        "3.47", ((4, 5),), "mass", -_m * L * (5 * alpha + 22) / 420,
        "m34^B: the OCR reads '(5.0 +22)', i.e. -rho A1 L^2 (5 alpha + 22)/420; appendix A2 has -h*(15*ccc+22)/420",
    ),
    PrintedForm("3.48", ((5, 5),), "mass", _m * L**2 * (5 * alpha + 8) / 840, "m44^B = rho A1 L^3 (5 alpha+8)/840"),
    PrintedForm("3.38", ((0, 1), (0, 2), (0, 4), (0, 5), (3, 1), (3, 2), (3, 4), (3, 5)), "mass",
                sp.Integer(0), "no axial-bending coupling"),
]

ALL_FORMS = STIFFNESS_FORMS + MASS_FORMS
