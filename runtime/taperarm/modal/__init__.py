"""Modal analysis of the arm at a pose (thesis §2.4, §5.1): the generalized eigenproblem K φ = ω² M φ, its
banded solver, mode shapes, mesh convergence and the frequency sensitivities.  Imports :mod:`taperarm.model`."""

from .analysis import ModalResult, first_natural_frequency, frequency_map, natural_frequencies, natural_modes


__all__ = ["ModalResult", "natural_modes", "natural_frequencies", "first_natural_frequency", "frequency_map"]
