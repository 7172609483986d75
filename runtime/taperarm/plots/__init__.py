"""Figures (matplotlib, imported on first use): the common figure helpers, signal and spectrum plots, mode shapes
and frequency maps."""
