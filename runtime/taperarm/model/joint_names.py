"""The names of an arm's joints in files, columns and messages: the thesis's for two links, numbered otherwise.

The thesis numbers its members from the ground: member 1 the base, member 2 link 1 (shoulder O to elbow A,
angle θ2), member 3 link 2 (elbow A to tip B, angle θ3 relative to link 1), so a two-link arm's joints are
numbered 2 and 3 and called the shoulder and the elbow.  An arm of N links has no such names: its joints are
1..N and its pose q1..qN (q1 absolute, each further one relative to the previous link).  Every column header,
output key and message that names a joint takes its names from here.
"""
from __future__ import annotations

#: the two joints of the thesis's arm, link 1's first
THESIS_JOINT_NAMES = ("shoulder", "elbow")


def joint_numbers(joints: int) -> tuple[int, ...]:
    """The joints' numbers: the thesis's members 2, 3 for two (θ2, θ3), 1..N otherwise (q1..qN)."""
    first = 2 if joints == 2 else 1
    return tuple(range(first, first + joints))


def joint_names(joints: int) -> tuple[str, ...]:
    """The joints' names: :data:`THESIS_JOINT_NAMES` for two, ``joint1`` ... ``jointN`` otherwise."""
    return THESIS_JOINT_NAMES if joints == 2 else tuple(f"joint{i}" for i in joint_numbers(joints))


def pose_names(joints: int) -> tuple[str, ...]:
    """The pose angles' names: ``theta2``, ``theta3`` for two joints, ``q1`` ... ``qN`` otherwise."""
    return ("theta2", "theta3") if joints == 2 else tuple(f"q{i}" for i in joint_numbers(joints))
