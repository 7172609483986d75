"""The package list, which pyproject.toml cannot express: setuptools' discovery finds every package under
runtime/ (so a new sub-package cannot be left out), and generated/ joins as taperarm._generated (mapped in
pyproject.toml's package-dir).  Everything else is in pyproject.toml."""
from setuptools import find_packages, setup

setup(packages=[*find_packages("runtime", include=["taperarm", "taperarm.*"]), "taperarm._generated"])
