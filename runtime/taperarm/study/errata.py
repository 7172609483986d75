"""WHAT-IF, for the report only: the natural frequencies if the two printed closed forms that disagree with the
derivation (``generated/errata.md``) were used in the tapered element's consistent mass.

* Eq. 3.32, axial m22 (local entry (u2, u2)): printed rho A1 L (3 alpha + 2)/12, derived (3 alpha + 4)/12;
* Eq. 3.47, bending m34 (local entries (v2, th2) and (th2, v2)): printed -rho A1 L^2 (5 alpha + 22)/420,
  derived -(15 alpha + 22)/420.

The element kernels are generated code and stay untouched: the what-if copies a model's local mass matrices
(numpy), replaces those three entries by the printed expressions, after checking that the kernels hold the
derived ones, and builds a new model with them (``ArmModel(..., m_local=...)``; models are immutable).
Nothing else in taperarm ever uses the printed forms.
"""
from __future__ import annotations

import math

import numpy as np

from taperarm.modal.analysis import natural_frequencies
from taperarm.model.arm import ArmModel, build_model
from taperarm.model.discretize import ElementSet
from taperarm.model.poses import THESIS_POSES_DEG


U2, V2, TH2 = 3, 4, 5


def derived_entries(e: ElementSet) -> tuple[np.ndarray, np.ndarray]:
    """(m22^A, m34^B) of every element as derived (Eqs. 3.32, 3.47 corrected)."""
    base = e.rho * e.A1 * e.length
    return base * (3 * e.alpha + 4) / 12, -base * e.length * (15 * e.alpha + 22) / 420


def printed_entries(e: ElementSet) -> tuple[np.ndarray, np.ndarray]:
    """(m22^A, m34^B) of every element as printed in the thesis (Eqs. 3.32, 3.47)."""
    base = e.rho * e.A1 * e.length
    return base * (3 * e.alpha + 2) / 12, -base * e.length * (5 * e.alpha + 22) / 420


def with_printed_mass(arm: ArmModel) -> ArmModel:
    """A copy of ``arm`` (same system, model, elements) whose element masses use the printed entries."""
    e = arm.elements
    d22, d34 = derived_entries(e)
    m = arm.m_local
    if not (np.allclose(m[:, U2, U2], d22, rtol=1e-10, atol=0) and np.allclose(m[:, V2, TH2], d34, rtol=1e-10, atol=0)):
        raise AssertionError("the element kernels do not hold the derived m22/m34: errata what-if not applicable")
    p22, p34 = printed_entries(e)
    m = m.copy()
    m[:, U2, U2] = p22
    m[:, V2, TH2] = m[:, TH2, V2] = p34
    return ArmModel(arm.system, arm.model, arm.thesis, (arm.layout.ne2, arm.layout.ne3), m_local=m)


def errata_effect(system, model: str = "exact", thesis: bool = False,
                  poses_deg: dict[str, tuple[float, float]] | None = None,
                  n_modes: int = 2) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """[(pose, f_derived (n_modes,), f_printed (n_modes,))] at each pose (degrees); ``system`` a
    :class:`~taperarm.model.system.System` or a system name/path."""
    arm = build_model(system, model, thesis)
    alt = with_printed_mass(arm)
    out = []
    for name, deg in (poses_deg or THESIS_POSES_DEG).items():
        t2, t3 = map(math.radians, deg)
        out.append((name, natural_frequencies(arm, t2, t3, n_modes), natural_frequencies(alt, t2, t3, n_modes)))
    return out
