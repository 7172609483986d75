"""Optimal motion profiles (CasADi/IPOPT): the reduced model of the OCP, its shooting transcription, the problem
with its limits, the baselines and the studies (minimum time).  Imports :mod:`taperarm.transient`."""

from .problem import Limits, OcpSettings, OcpSolution, minimum_time, optimize_case, solve_ocp


__all__ = ["Limits", "OcpSettings", "OcpSolution", "solve_ocp", "optimize_case", "minimum_time"]
