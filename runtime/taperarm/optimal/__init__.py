"""Optimal motion profiles (CasADi/IPOPT), one module per concept: the reduced model of the OCP
(:mod:`.reduced`), its transcription (:mod:`.shooting`), the problem with its limits and settings
(:mod:`.problem`), the baselines (:mod:`.baselines`), the studies on one move (:mod:`.studies`: optimum
against baselines, minimum time) and the gradients of the residual energy and of the sensor's residual RMS in
the motion parameters
(:mod:`.gradients`).  Imports :mod:`taperarm.transient`."""
from .baselines import baseline_motions, default_limits, mode1_damping_ratio
from .problem import (CANDIDATES, Limits, OcpSettings, OcpSolution, check_feasible, reduced_energy_of, rigid_min_time,
                      solve_ocp)
from .gradients import jerk_energy_gradient, jerk_rms_gradient, trapezoid_energy_gradient, trapezoid_rms_gradient
from .studies import Candidate, CaseResult, minimum_time, optimize_case

__all__ = ["CANDIDATES", "Limits", "OcpSettings", "OcpSolution", "solve_ocp", "check_feasible", "reduced_energy_of",
           "baseline_motions", "default_limits", "mode1_damping_ratio", "Candidate", "CaseResult", "optimize_case",
           "minimum_time", "rigid_min_time", "jerk_energy_gradient", "trapezoid_energy_gradient", "jerk_rms_gradient",
           "trapezoid_rms_gradient"]
