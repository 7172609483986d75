"""Poses of the arm: (theta2, theta3) = absolute angle of link 1, angle of link 2 relative to link 1.

Degrees at the CLI and in files, radians in the API.  The thesis's three test locations (Table 5.1):
"""
from __future__ import annotations

import math

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_angles


#: the thesis's F (flexible), S (semi-flexible) and R (rigid) locations, degrees (Table 5.1)
THESIS_POSES_DEG: dict[str, tuple[float, float]] = {"F": (0.0, 0.0), "S": (45.0, 90.0), "R": (90.0, 170.0)}


def parse_pose_deg(text: str) -> tuple[float, float]:
    """``"theta2,theta3"`` in degrees, or a thesis location name F, S, R -> (theta2, theta3) in degrees."""
    key = text.strip()
    if key.upper() in THESIS_POSES_DEG:
        return THESIS_POSES_DEG[key.upper()]
    parts = key.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        t2, t3 = (float(p) for p in parts)
    except ValueError:
        raise TaperarmError(f"pose must be 'theta2,theta3' in degrees or one of F, S, R, got {text!r}") from None
    if not (math.isfinite(t2) and math.isfinite(t3)):
        raise TaperarmError(f"pose angles must be finite, got {text!r}")
    check_angles(f"pose {text!r}", (t2, t3))
    return t2, t3


def pose_rad(pose_deg: tuple[float, float]) -> tuple[float, float]:
    return math.radians(pose_deg[0]), math.radians(pose_deg[1])
