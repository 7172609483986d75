"""Transient analysis of a move (thesis §2.5-2.9, §5): joint profiles and motions, the rigid kinematics, the
inertia loads, the time schemes (the converged default and the thesis's Newmark), the compiled step loop, the
closed-form free vibration, the residual measures and the profile export.  Imports :mod:`taperarm.modal`."""
from .simulation import (MotionCase, TransientResult, make_case, residual_results, residual_table, simulate,
                         simulate_motion)

__all__ = ["MotionCase", "TransientResult", "make_case", "simulate", "simulate_motion", "residual_results",
           "residual_table"]
