"""Undamped natural frequencies and mode shapes at a pose (thesis §2.8: det(K - w^2 M) = 0).

Only the modes asked for are computed, on the banded M and K in the links' own axes
(:func:`taperarm.model.link_axes.banded_pencil`: the same eigenvalues, θ2 not entering) by the compiled subspace
iteration of :mod:`taperarm.modal.subspace` (:mod:`taperarm.modal.banded_eig`); a workspace map continues each
pose from its neighbours (:mod:`taperarm.modal.continuation`).  Angles in radians; frequencies in Hz.

:func:`rotating_modes` (``natural_modes(..., speeds=(w2, w3))``, or one speed per joint of N links): the
instantaneous frequencies of the arm spinning at constant joint speeds, with the centrifugal stiffening of
:mod:`taperarm.model.geometric`.
"""
from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from taperarm.core.errors import TaperarmError, counted, numbered
from taperarm.core.limits import check_angles, check_cap
from taperarm.model.arm import ArmModel
from taperarm.model.axes import global_to_link_axes, link_axes_matrix, link_axes_to_global
from taperarm.core.grid_counts import snapped_integer
from taperarm.model.geometric import link_axial_forces, local_geometric_stiffness
from taperarm.model.link_axes import banded_pencil, banded_pencils
from .banded_eig import ROUND_OFF, EigenError, RoundOffError, banded_generalized_eigh, block_size, subspace_block
from .continuation import Continuation, continuation_block, continued_map

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


if TYPE_CHECKING:
    from taperarm.core.progress import Progress


@dataclass(frozen=True, eq=False)
class ModalResult:
    theta2: float  #: rad, link 1's angle (q1)
    theta3: float  #: rad, link 2's angle relative to link 1 (q2; 0 for a one-link arm)
    frequencies_hz: np.ndarray  #: (n_modes,) ascending
    shapes: np.ndarray | None  #: (n_dofs, n_modes), M-orthonormal (phi^T M phi = I), or None
    pose: tuple[float, ...] = ()  #: rad, the N joint angles (q1, ..., qN); () means (theta2, theta3)

    @property
    def joint_angles(self) -> tuple[float, ...]:
        """The pose (q1, ..., qN), rad."""
        return self.pose or (self.theta2, self.theta3)

    @property
    def angular_frequencies(self) -> np.ndarray:
        return 2.0 * np.pi * self.frequencies_hz


def _check_count(model: ArmModel, n_modes) -> int:
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or not 1 <= n_modes <= model.n_dofs:
        raise TaperarmError(f"number of modes must be an integer in 1..{model.n_dofs}, got {n_modes!r}")
    return int(n_modes)


#: the eigen solvers of :func:`natural_modes` (:func:`taperarm.modal.banded_eig.banded_generalized_eigh`)
METHODS = ("auto", "subspace", "lapack", "dense")


def _check_flag(name: str, value, none: bool = False) -> None:
    """Refuse a flag that is not True or False (or None, with ``none``): "no" is truthy."""
    if not (isinstance(value, (bool, np.bool_)) or none and value is None):
        raise TaperarmError(f"{name} must be True{', False or None' if none else ' or False'}, got {value!r}")


def _checked_start(model: ArmModel, start) -> np.ndarray:
    """The start block of the iterative solver: (n_dofs, k) finite numbers, k >= 1 (global axes)."""
    try:
        block = np.asarray(start, dtype=float)
    except (TypeError, ValueError):
        block = np.empty(0)
    n = model.n_dofs
    if block.ndim != 2 or block.shape[0] != n or block.shape[1] < 1:
        got = f"shape {block.shape}" if block.size else repr(start)[:60]
        raise TaperarmError(f"start must be a block of modes (n_dofs = {n}, k >= 1) in global axes, got {got}")
    if not np.all(np.isfinite(block)):
        raise TaperarmError("start must be finite: a block of modes of a nearby pose")
    return block


def _to_hz(eigenvalues: np.ndarray) -> np.ndarray:
    return np.sqrt(eigenvalues) / (2.0 * np.pi)


def frequency_text(f_hz: float, decimals: int = 6) -> str:
    """A frequency (Hz) as the text outputs print it: ``decimals`` decimals, and as many significant digits
    below 0.1 Hz (where the decimals would keep fewer: a soft joint's 1.5e-05 Hz printed as 0.000015)."""
    return f"{f_hz:.{decimals}f}" if abs(f_hz) >= 0.1 else f"{f_hz:.{decimals}g}"


def joint_spring_energies(model: ArmModel, x: np.ndarray) -> np.ndarray:
    """(N,) twice the strain energy of each joint spring in the displacement ``x`` (global or link axes: the
    rotations are the same in both): k1 x_shoulder² and, for joint i >= 2, k_i (end rotation of link i-1 -
    root rotation of link i)²."""
    layout, links = model.layout, model.system.links
    turns = [x[layout.shoulder_rotation]] + [x[layout.link_end(i - 1)[2]] - x[layout.joint_rotation(i)]
                                             for i in range(2, layout.n_links + 1)]
    return np.array([link.joint_stiffness * t * t for link, t in zip(links, turns)])


def _joint_spring_key(model: ArmModel, joint: int) -> str:
    """The system parameter of joint ``joint``'s spring, as calibrate and sweep name it."""
    return f"kmot{joint + 1}" if model.layout.n_links == 2 else f"links[{joint}].joint_stiffness"


def joint_bending_stiffness(model: ArmModel) -> np.ndarray:
    """(N,) the bending stiffness of the links beside each joint (N m/rad), the scale its spring is rounded
    against in K: 4 E I / le, the rotation entry of the element end the joint holds (link 1's root for the
    shoulder; for joint i >= 2 the smaller of link i-1's end and link i's root)."""
    E, links, counts = model.system.E, model.system.links, model.layout.counts

    def end(i: int, x: float) -> float:  # link i (1-based) at x along it
        link = links[i - 1]
        return 4.0 * E * float(link.second_moment(x)) / (link.length / counts[i - 1])

    return np.array([end(1, 0.0)] + [min(end(i - 1, links[i - 2].length), end(i, 0.0))
                                      for i in range(2, len(links) + 1)])


#: the largest ratio of a joint spring between two links to the bending stiffness beside it
#: (:func:`joint_bending_stiffness`): eliminating one of the joint's rotations in the factorisation of K leaves
#: the other with the rounding of k - k² / k, an error of eps k, which is :data:`ROUND_OFF` of the links'
#: stiffness s there at k / s = ROUND_OFF / eps (4.5e13).  Beyond it the joint is solved as clamped, not as
#: the spring (sy1 with kmot3 = 1e100 N m/rad gave f1 = 7.02 Hz; the stiff-joint limit is 2.85 Hz).  A stiff
#: spring to the ground only adds to one diagonal entry of K: that is a clamp, exactly, and is not capped.
MAX_JOINT_RATIO = ROUND_OFF / np.finfo(float).eps
#: a joint spring between links this many times the bending stiffness beside it keeps less than half the digits
#: of double precision in its joint's Schur complement: named when a frequency is lost in the round-off of K
STIFF_JOINT_RATIO = 1e8
#: a joint spring this small a fraction of the bending stiffness beside it is named when K is no longer positive
#: definite in double precision (the round-off of the links' terms exceeds the spring)
SOFT_JOINT_RATIO = 1e-6


def _spring_text(model: ArmModel, joint: int, ratio: float, scale: float) -> str:
    k = model.system.links[joint - 1].joint_stiffness
    return (f"{_joint_spring_key(model, joint)} = {k:g} N m/rad is {ratio:.2g} times the bending stiffness of the "
            f"links beside it (4 E I / le = {scale:.3g} N m/rad)")


def joint_spring_ratios(model: ArmModel) -> tuple[np.ndarray, np.ndarray]:
    """(k / s, s) per joint: each joint spring k over the bending stiffness s of the links beside it
    (:func:`joint_bending_stiffness`), the ratio the limits of double precision are stated in."""
    scale = joint_bending_stiffness(model)
    return np.array(model.system.joint_stiffnesses) / scale, scale


def check_joint_springs(model: ArmModel) -> None:
    """Refuse, in one line naming the spring and its value, a joint spring between two links more than
    :data:`MAX_JOINT_RATIO` times stiffer than the links beside it: K's factorisation would round it into a
    clamp and every frequency would be that of another arm."""
    ratios, scale = joint_spring_ratios(model)
    for joint in range(2, len(ratios) + 1):
        if not ratios[joint - 1] <= MAX_JOINT_RATIO:
            spring = _spring_text(model, joint, ratios[joint - 1], scale[joint - 1])
            raise TaperarmError(f"{model.system.name}: {spring}: too stiff for double precision (at most "
                                f"{MAX_JOINT_RATIO:.2g} times; a rigid joint is one link)")


def point_mass_entries(model: ArmModel) -> list[tuple[str, float, str, tuple[int, ...]]]:
    """(parameter name, value, unit, DOFs) of every point mass and rotary inertia of the arm: each joint's motor
    on the previous link's end (its mass on the u, v there, its inertia on the rotation) and the payload on the
    tip, named as calibrate and sweep name them (the thesis's m2, ig2, m3, ig3 on a two-link arm)."""
    layout, system = model.layout, model.system
    two = layout.n_links == 2
    out = []
    for i in range(2, layout.n_links + 1):
        u, v, th = layout.link_end(i - 1)
        link = system.links[i - 1]
        out.append(("m2" if two else f"links[{i}].motor_mass", link.motor_mass, "kg", (u, v)))
        out.append(("ig2" if two else f"links[{i}].motor_inertia", link.motor_inertia, "kg m^2", (th,)))
    u, v, th = layout.tip
    out.append(("m3" if two else "tip.mass", system.tip.mass, "kg", (u, v)))
    out.append(("ig3" if two else "tip.inertia", system.tip.inertia, "kg m^2", (th,)))
    return out


def point_mass_ratios(model: ArmModel) -> np.ndarray:
    """(len(:func:`point_mass_entries`),) each point mass over the mass of the links it joins (a motor: the links
    on either side of its joint; the payload: the last link), each rotary inertia over their rotary inertia about
    that point: how many times heavier than the links beside it (independent of the mesh)."""
    e, layout = model.elements, model.layout
    mass = e.element_mass
    centre = e.x_start + 0.5 * e.length
    lengths = [link.length for link in model.system.links]

    def links_at(i: int) -> tuple[float, float]:  # (mass, rotary inertia) of the links at link i's end
        on = [(e.link == i, lengths[i - 1] - centre)] + ([(e.link == i + 1, centre)] if i < layout.n_links else [])
        return (sum(float(mass[sel].sum()) for sel, _ in on),
                sum(float((mass[sel] * r[sel] ** 2).sum()) for sel, r in on))

    out = []
    for i in list(range(1, layout.n_links)) + [layout.n_links]:
        m, j = links_at(i)
        out += [m, j]
    values = np.array([value for _, value, _, _ in point_mass_entries(model)])
    return values / np.array(out)


#: a point mass this many times the links' mass beside it (:func:`point_mass_ratios`) is named when the eigen
#: solver fails in double precision (its mode is then as many times slower as the fast modes it must resolve)
HEAVY_MASS_RATIO = 1e8


#: a link whose elements' largest stiffness entry is this many times the other links' is named when K is
#: rounded beyond use (a link of a micrometre in 50 elements: 12 E I / le^3 ~ 1e29 beside 1e9)
STIFF_LINK_RATIO = 1e6


def _stiffest_link_text(model: ArmModel) -> str | None:
    """The link whose elements are far stiffer than every other link's (:data:`STIFF_LINK_RATIO`: the largest
    diagonal entry of its element stiffness against the largest of the others), named with its length and
    element length; None for one link or when no link stands out."""
    if model.layout.n_links < 2:
        return None
    diag = np.abs(np.diagonal(model.k_local, axis1=1, axis2=2)).max(axis=1)
    per_link = np.array([diag[model.elements.link == i].max() for i in range(1, model.layout.n_links + 1)])
    order = np.argsort(per_link)
    stiff, other = int(order[-1]), int(order[-2])
    ratio = per_link[stiff] / per_link[other]
    if not ratio >= STIFF_LINK_RATIO:
        return None
    i, n = stiff + 1, model.layout.counts[stiff]
    length = model.system.links[stiff].length
    key = f"link{i}.length" if model.layout.n_links == 2 else f"links[{i}].length"
    return (f"{key} = {length:g} m in {counted(n, 'element')} of {length / n:.3g} m makes its stiffness entries "
            f"{ratio:.2g} times the other links', too short for double precision")


def _mass_text(model: ArmModel, index: int, share: float | None = None) -> str:
    name, value, unit, _ = point_mass_entries(model)[index]
    held = "" if share is None else f", which holds {min(share, 1.0):.0%} of the kinetic energy of mode 1,"
    own = "mass of the links beside it" if unit == "kg" else "rotary inertia of the links beside it about that point"
    return (f"{name} = {value:g} {unit}{held} is {point_mass_ratios(model)[index]:.2g} times the {own}, too heavy "
            "for double precision")


def _heaviest_text(model: ArmModel) -> str | None:
    """The heaviest point mass against the links beside it, named, when it is beyond :data:`HEAVY_MASS_RATIO`."""
    ratios = point_mass_ratios(model)
    heaviest = int(np.argmax(ratios))
    return _mass_text(model, heaviest) if ratios[heaviest] >= HEAVY_MASS_RATIO else None


def _spread_message(model: ArmModel, exc: RoundOffError) -> str:
    """The refusal of a mode whose digits the solver's arithmetic loses beside a far slower one
    (:func:`taperarm.modal.banded_eig.spread_bounds`): it names the point mass that holds most of the slow mode's
    kinetic energy, or the joint spring that holds most of its strain energy, else asks for fewer modes."""
    f, f1 = (math.sqrt(max(x, 0.0)) / (2.0 * np.pi) for x in (exc.eigenvalue, exc.slowest))
    head = (f"{model.system.name}: f{exc.mode} = {f:.3g} Hz is {f / f1:.2g} times f1 = {f1:.3g} Hz, more than "
            f"double precision resolves in one solve (its relative error may reach {exc.bound:.2g})")
    x = exc.slowest_vector
    kinetic = np.array([value * sum(x[d] ** 2 for d in where) for _, value, _, where in point_mass_entries(model)])
    heavy = int(np.argmax(kinetic))
    if kinetic[heavy] >= 0.5:
        return head + ": " + _mass_text(model, heavy, float(kinetic[heavy]))
    strain = joint_spring_energies(model, x) / exc.slowest
    joint = int(np.argmax(strain)) + 1
    if strain[joint - 1] >= 0.5:
        k = model.system.links[joint - 1].joint_stiffness
        return (head + f": {_joint_spring_key(model, joint)} = {k:g} N m/rad, which holds "
                f"{min(strain[joint - 1], 1.0):.0%} of the strain energy of mode 1, is too soft beside the links "
                "for double precision")
    return head + ": ask for fewer modes"


def round_off_message(model: ArmModel, exc: RoundOffError) -> str:
    """The refusal of a frequency lost in the round-off of K, naming the joint spring that holds most of the
    mode's strain energy (the soft spring beside stiff links that such a mode turns), or else the stiffest spring
    between links (:data:`STIFF_JOINT_RATIO`), whose joint the mode turns rigidly; a frequency lost beside a far
    slower mode by :func:`_spread_message`; one that is not even a number names the heaviest point mass
    (:data:`HEAVY_MASS_RATIO`), if any, and prints no number."""
    if not (math.isfinite(exc.eigenvalue) and math.isfinite(exc.bound) and exc.eigenvalue > 0):
        cause = _heaviest_text(model)
        return (f"{model.system.name}: f{exc.mode} cannot be computed in double precision: "
                + (cause or "the system's stiffnesses and masses span too many orders of magnitude"))
    if exc.spread >= 0.5 * exc.bound and exc.slowest_vector is not None:
        return _spread_message(model, exc)
    f = math.sqrt(max(exc.eigenvalue, 0.0)) / (2.0 * np.pi)
    head = (f"{model.system.name}: f{exc.mode} = {f:.3g} Hz is within the round-off of the stiffness matrix (its "
            f"relative error may reach {exc.bound:.2g})")
    shares = joint_spring_energies(model, exc.vector) / exc.eigenvalue
    joint = int(np.argmax(shares)) + 1
    if not shares[joint - 1] >= 0.5:
        ratios, scale = joint_spring_ratios(model)
        stiff = int(np.argmax(ratios[1:])) + 2 if len(ratios) > 1 else 0
        if stiff and ratios[stiff - 1] >= STIFF_JOINT_RATIO:
            return (head + f": {_spring_text(model, stiff, ratios[stiff - 1], scale[stiff - 1])}, too stiff for "
                    "double precision")
        short = _stiffest_link_text(model)
        return head + ": " + (short or "the system's stiffnesses span too many orders of magnitude for double "
                              "precision")
    k = model.system.links[joint - 1].joint_stiffness
    return (head + f": {_joint_spring_key(model, joint)} = {k:g} N m/rad, which holds "
            f"{min(shares[joint - 1], 1.0):.0%} of the mode's strain energy, is too soft beside the links' "
            "stiffness for double precision")


def not_definite_message(model: ArmModel, exc: EigenError | None = None) -> str | None:
    """The refusal of a pencil the eigen solver cannot factor in double precision (the banded Cholesky of K or
    LAPACK failed, ``exc``): it names the softest joint spring when it is below :data:`SOFT_JOINT_RATIO` of the
    links beside it (the rounding of the links' terms exceeds it), else the heaviest point mass beyond
    :data:`HEAVY_MASS_RATIO` of the links' mass beside it, else a link far stiffer than the others
    (:data:`STIFF_LINK_RATIO`: too short for its elements), else the arm's mesh (the round-off of K grows with the
    elements of the chain); None when ``exc`` is not given and no spring, mass or link explains it."""
    ratios, scale = joint_spring_ratios(model)
    joint = int(np.argmin(ratios)) + 1
    head = f"{model.system.name}: the eigen solver failed in double precision ({exc or 'K is not positive definite'})"
    if ratios[joint - 1] < SOFT_JOINT_RATIO:
        return (f"{model.system.name}: the stiffness matrix is not positive definite in double precision (its "
                f"Cholesky factorisation failed): "
                f"{_spring_text(model, joint, ratios[joint - 1], scale[joint - 1])}, too soft for double precision")
    named = _heaviest_text(model) or _stiffest_link_text(model)
    if named is not None:
        return f"{head}: {named}"
    if exc is None:
        return None
    counts = model.layout.counts
    mesh = f"{counts[0]} per link" if len(set(counts)) == 1 else ",".join(str(n) for n in counts)
    return (f"{head}: the system's stiffnesses and masses span too many orders of magnitude for double precision "
            f"with {counted(sum(counts), 'element')} on {counted(len(counts), 'link')} (elements {mesh}; fewer "
            "elements per link round K less)")


@contextmanager
def named_round_off(model: ArmModel):
    """Refuse in one line, naming the joint spring and its value, what double precision cannot solve: a spring
    between links too stiff for it (:func:`check_joint_springs`, before the solve), and turn the eigen solver's
    :class:`RoundOffError` (a frequency lost in the round-off of K, or beside a far slower mode) or a failure of the
    eigen solver (K no longer positive definite: a spring too soft; a point mass too heavy; a mesh too fine for
    the chain) into a :class:`TaperarmError` (:func:`round_off_message`, :func:`not_definite_message`)."""
    check_joint_springs(model)
    try:
        yield
    except RoundOffError as exc:
        raise TaperarmError(round_off_message(model, exc)) from None
    except EigenError as exc:
        raise TaperarmError(not_definite_message(model, exc)) from None


def natural_modes(model: ArmModel, theta2, theta3=None, n_modes: int = 5, shapes: bool = True,
                  method: str = "auto", start: np.ndarray | None = None, speeds: tuple[float, float] | None = None,
                  stiffening: bool | None = None) -> ModalResult:
    """The ``n_modes`` lowest natural frequencies (and M-orthonormal mode shapes) at pose (theta2, theta3), or
    at the pose ``theta2`` = (q1, ..., qN) of an arm of N links (theta3 None; the other arguments by keyword).

    Solved in the links' own axes (:func:`taperarm.model.link_axes.banded_pencil`: the same eigenvalues, θ2
    not entering), the shapes rotated back to global axes.  ``start`` optionally seeds the iterative solver
    with modes of a nearby pose (same model, global axes); without it the solver starts from the modes of the
    stretched pose (:func:`stretched_block`).  ``speeds`` = (w2, w3), constant joint speeds (rad/s; w3
    relative; one per joint on N links): the frequencies of the spinning arm, :func:`rotating_modes` (no
    shapes), with the geometric stiffening unless ``stiffening=False`` (default None: on, except for a
    ``thesis`` model, whose formulation has none).  At rest (no speeds, or both zero) the axial forces are zero and ``stiffening``
    changes nothing.  ``method``: one of :data:`METHODS` ("auto": the subspace iteration for a few modes);
    ``start`` seeds the iteration ("auto" or "subspace") and is refused with the direct solvers and with
    ``speeds``, which take none.  The pose is capped as the command line's
    (:func:`taperarm.core.limits.check_angles`).
    """
    n_modes = _check_count(model, n_modes)
    if not isinstance(method, str) or method not in METHODS:
        raise TaperarmError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    _check_flag("shapes", shapes)
    _check_flag("stiffening", stiffening, none=True)
    if speeds is not None and any(w != 0.0 for w in _speeds(speeds, model.layout.n_links)):
        if method != "auto" or start is not None:
            raise TaperarmError("the modes of the spinning arm come from the dense quadratic eigenproblem: "
                                f"no {'method choice' if method != 'auto' else 'start block'}")
        on = (not model.thesis) if stiffening is None else bool(stiffening)
        return rotating_modes(model, theta2, theta3, speeds, n_modes, stiffening=on)
    angles = model.checked_link_angles(theta2, theta3)
    pose = tuple(float(q) for q in model.pose(theta2, theta3))
    check_angles("pose (deg)", np.rad2deg(pose))
    if start is not None and method not in ("auto", "subspace"):
        raise TaperarmError(f"start seeds the subspace iteration; method {method!r} is direct and takes none")
    Mb, Kb = banded_pencil(model, pose[1:])
    with named_round_off(model):
        if start is not None:
            start = global_to_link_axes(model.layout, _checked_start(model, start).T, *angles).T
        elif method == "auto":
            start = stretched_block(model, n_modes)
        w, X = banded_generalized_eigh(Kb, Mb, n_modes, vectors=shapes, method=method, start=start)
    if X is not None:
        X = link_axes_to_global(model.layout, X.T, *angles).T
    return ModalResult(angles[0], pose[1] if len(pose) > 1 else 0.0, _to_hz(w), X,
                       pose if len(pose) != 2 else ())


def _speeds(speeds, n_links: int) -> tuple[float, ...]:
    """The joint speeds (rad/s) of an arm of ``n_links`` links: one finite number per joint."""
    names = "(w2, w3)" if n_links == 2 else f"({numbered('w', n_links, ', ')})"
    try:
        values = tuple(float(w) for w in speeds)
    except (TypeError, ValueError):
        values = ()
    if len(values) != n_links:
        raise TaperarmError(f"speeds must be {counted(n_links, 'joint speed')} {names} in rad/s, got {speeds!r}")
    if not all(np.isfinite(values)):
        raise TaperarmError(f"joint speeds must be finite (rad/s), got {speeds!r}")
    return values


def _speeds_text(speeds: tuple[float, ...]) -> str:
    """The joint speeds (rad/s) as the messages name them, in rad/s and in the command line's deg/s."""
    names = "(w2, w3)" if len(speeds) == 2 else f"({numbered('w', len(speeds), ', ')})"
    return (f"joint speeds {names} = ({', '.join(f'{w:g}' for w in speeds)}) rad/s "
            f"({', '.join(f'{w:g}' for w in np.rad2deg(speeds))} deg/s)")


def check_link_rates(f1: float, rates, named: str) -> None:
    """Refuse link rates (rad/s, absolute) too fast for the vibration of the arm to mean anything: a link turning
    by more than :data:`taperarm.core.limits.MAX_ANGLE_DEG` during one period of the first mode (``f1``, Hz at
    rest); ``named``: the rates as the message names them.  The one bound of the spinning arm's modes
    (:func:`rotating_modes`) and of a move (:func:`taperarm.transient.simulation.simulate_motion`)."""
    # The cap of every rotation (ten turns) within one period 1/f1: |w| <= 10 x 2π f1, ten times the first
    # natural frequency.  Beyond it the pose the equations are frozen at is gone long before one vibration (with
    # a relative speed they hold at this pose only), and the centrifugal terms (~ w²) are a hundred times the
    # elastic stiffness of the first mode (~ (2π f1)²): the arm is no longer a vibrating arm but a spinning
    # string.  Physical spinning beams stay well inside it (rotor blades run at a few times their first
    # frequency; the Southwell check of the stiffening is at twice it).  A move that fast (10 degrees in 2 ns) has
    # no residual the models can integrate: the reduced engine gives 3.6e7 m/s² and the full one without the
    # stiffening 1e4 m/s², each with an error estimate of the size of the answer.
    for i, rate in enumerate(np.abs(np.asarray(rates, float)), start=1):
        check_cap("ANGLE_DEG", float(np.rad2deg(rate)) / f1,
                  f"{named}: the turn of link {i} during one period of the first mode at rest (1/f1 = "
                  f"{1.0 / f1:.3g} s), in degrees")


def _check_spin(model: ArmModel, pose: tuple[float, ...], rates: np.ndarray, named: str) -> None:
    """Refuse a spin too fast for the modes of the arm spinning through a pose to mean anything
    (:func:`check_link_rates` with f1 at rest at this pose: one banded solve).  ``rates``: the links' absolute
    rates (rad/s); ``named``: the speeds as the message names them."""
    f1 = float(natural_modes(model, pose, n_modes=1, shapes=False).frequencies_hz[0])
    check_link_rates(f1, rates, named)


def rotating_modes(model: ArmModel, theta2, theta3, speeds, n_modes: int = 5,
                   stiffening: bool = True) -> ModalResult:
    """The lowest ``n_modes`` instantaneous natural frequencies (Hz) of the arm spinning at the constant
    joint speeds ``speeds`` through the pose (theta2, theta3), or the pose ``theta2`` = (q1, ..., qN) of an arm
    of N links (theta3 None): (w2, w3), or (w1, ..., wN), rad/s, each joint's speed relative to the previous
    link as its angle is; no joint accelerations.

    The equations are the thesis's (M(θ) ü + K(θ) u = 0 in global axes, undamped) written exactly in the links'
    own axes (:mod:`taperarm.model.link_axes`), with Ω = Σ_i ω_i J_i (ω_i = w1 + ... + wi, link i's absolute
    rate; two links: ω2 J1 + ω3 J2, ω3 = w2 + w3)::

        M_h q̈ + 2 M_h Ω q̇ + (K_h + K_G + M_h Ω²) q = 0,           Ω² = -Σ_i ω_i² E_i,

    i.e. the spin softening M_h Ω² and the Coriolis (gyroscopic) term 2 M_h Ω that the thesis's model already
    has, plus (``stiffening``) the geometric stiffness K_G of the centrifugal axial forces
    (:func:`taperarm.model.geometric.link_axial_forces`, with zero accelerations).  When a relative speed is
    nonzero the pose turns in time (M_h and K_h depend on the relative angles): these are the frequencies of the
    equations frozen at this pose.  Solved in the inverse form (the eigenvalues 1/λ of the first-order system,
    largest first, so the lowest modes keep their accuracy; dense, O(n³)); λ = ±iω, with a small real part
    when the links turn at different rates (the frozen equations are not conservative then).  A real λ among
    the lowest modes, or K_h + K_G + M_h Ω² not positive definite (a speed beyond the divergence of the
    spin-softened arm), is an error, and so is a link turning more than ten turns (the cap ``ANGLE_DEG`` of
    :mod:`taperarm.core.limits`) during one period of the first mode at rest (:func:`_check_spin`).
    ``stiffening=False`` is the thesis formulation: the softening only.
    """
    n_modes = _check_count(model, n_modes)
    _check_flag("stiffening", stiffening)
    model.checked_link_angles(theta2, theta3)
    pose = tuple(float(q) for q in model.pose(theta2, theta3))
    check_angles("pose (deg)", np.rad2deg(pose))
    speeds = _speeds(speeds, len(pose))
    named = _speeds_text(speeds)
    rates = np.cumsum(speeds)
    _check_spin(model, pose, rates, named)
    M = model.mass(pose)
    K = model.stiffness(pose)
    if stiffening:
        coef = link_axial_forces(model, pose[1:], rates, np.zeros_like(rates))
        K = K + model.assemble(local_geometric_stiffness(model, coef), pose)
    P = link_axes_matrix(model.layout, *model.link_angles(pose))
    Mh, Kh = P @ M @ P.T, P @ K @ P.T
    n = model.n_dofs
    Omega = np.zeros((n, n))
    for pairs, rate in zip(model.layout.node_pairs(), rates):
        for u, v in pairs:
            Omega[u, v], Omega[v, u] = -rate, rate
    G = 2.0 * Mh @ Omega
    Keff = Kh + Mh @ (Omega @ Omega)
    if not (np.all(np.isfinite(Keff)) and np.all(np.isfinite(G))):
        raise TaperarmError(f"{named} are beyond any spinning arm: their centrifugal stiffness overflows")
    # K_h + K_G + M_h Ω² indefinite: the spin softening beats the stiffness.  With the arm's Rayleigh damping
    # (complete: a M + b K is positive definite when a or b > 0) that is unstable whatever the gyroscopic terms
    # (the Kelvin-Tait-Chetaev theorem: damping destroys gyroscopic stabilisation); an undamped arm may be
    # stabilised by them, and is left to the eigenvalues' test below
    damped = model.system.rayleigh_alpha > 0 or model.system.rayleigh_beta > 0
    try:
        if damped:
            scipy.linalg.cholesky(0.5 * (Keff + Keff.T), lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        raise TaperarmError(f"the arm spinning at {named} is unstable at this pose: the spin softening of the "
                            "centrifugal forces exceeds its stiffness (K + K_G + M Ω² is not positive definite), "
                            "so it has no modes") from None
    lu = scipy.linalg.lu_factor(Keff)
    C = np.zeros((2 * n, 2 * n))  # z = (q, λ q): C z = z / λ
    C[:n, :n] = -scipy.linalg.lu_solve(lu, G)
    C[:n, n:] = -scipy.linalg.lu_solve(lu, Mh)
    C[n:, :n] = np.eye(n)
    mu = scipy.linalg.eigvals(C)
    mu = mu[np.argsort(-np.abs(mu))][:2 * n_modes]  # the lowest |λ| (conjugate pairs)
    lam = 1.0 / mu
    lowest = lam[np.argsort(np.abs(lam))]
    # a non-oscillating pair (λ real: the spin softening beyond the stiffness) is a divergence; a small real part
    # of an oscillating pair is not (with the links turning at different rates, 2 M_h Ω is not skew-symmetric,
    # so the frozen equations are not conservative: sy1 at 0.5, -0.8 rad/s has λ = -3.2e-4 ± 19.8i 1/s)
    real = np.abs(lowest.imag) <= 1e-6 * np.abs(lowest)
    if np.any(real):
        raise TaperarmError(f"the arm spinning at {named} is unstable at this pose (a real eigenvalue "
                            f"{lowest[real][0].real:.4g} 1/s among the lowest modes)")
    omega = np.sort(np.abs(lowest.imag[lowest.imag > 0]))[:n_modes]
    return ModalResult(pose[0], pose[1] if len(pose) > 1 else 0.0, omega / (2.0 * np.pi), None,
                       pose if len(pose) != 2 else ())


def stretched_block(model: ArmModel, n_modes: int) -> np.ndarray | None:
    """The iterative solver's start block for ``n_modes`` modes: the block of the stretched pose φ = 0, in
    link axes, computed once per model and block size.  The shapes in link axes change little over the
    workspace, so this halves the iterations of a cold start.  None when the solver is direct."""
    p = block_size(n_modes)
    if p >= model.n_dofs // 2:
        return None
    return model.derived(("modal_stretched_block", p), lambda: _stretched_block(model, n_modes))


def _stretched_block(model: ArmModel, n_modes: int) -> np.ndarray:
    joints = model.layout.n_links - 1
    Mb, Kb = banded_pencil(model, 0.0 if joints == 1 else np.zeros(joints))
    return subspace_block(Kb, Mb, n_modes).X


def natural_frequencies(model: ArmModel, theta2, theta3=None, n_modes: int = 5) -> np.ndarray:
    """The ``n_modes`` lowest natural frequencies (Hz) at the pose ((theta2, theta3), or (q1, ..., qN) as
    ``theta2``)."""
    return natural_modes(model, theta2, theta3, n_modes, shapes=False).frequencies_hz


def first_natural_frequency(model: ArmModel, theta2, theta3=None) -> float:
    """f1 (Hz) at the pose."""
    return float(natural_frequencies(model, theta2, theta3, 1)[0])


def natural_frequencies_dense(model: ArmModel, theta2, theta3=None, n_modes: int = 5) -> np.ndarray:
    """Reference: all eigenvalues of the dense pencil by ``scipy.linalg.eigh``, the lowest ``n_modes`` (Hz).

    Solved as the inverse pencil (M x = mu K x) like the banded path, so both agree to round-off.
    """
    n_modes = _check_count(model, n_modes)
    M = model.mass(theta2, theta3)
    K = model.stiffness(theta2, theta3)
    mu = scipy.linalg.eigh(M, K, eigvals_only=True)
    return _to_hz(1.0 / mu[::-1][:n_modes])


def map_grid_deg(step: float) -> np.ndarray:
    """The angles of a frequency map, -180 to 180 degrees every ``step`` degrees (which must divide 360: the map
    holds both 0 and ±180, the stretched and folded arm), within the ``POSES`` cap."""
    try:
        step = float(step)
    except (TypeError, ValueError):
        step = math.nan
    if not (math.isfinite(step) and 0 < step <= 360):
        raise TaperarmError(f"step must be in (0, 360] degrees, got {step!r}")
    count = 360.0 / step
    check_cap("POSES", count + 1, f"poses of the map (360 / step + 1, step = {step:g} deg)")
    poses = snapped_integer(count)  # 360 / step within round-off of an integer (grid_counts)
    if poses is None:
        raise TaperarmError(f"step must divide 360 degrees, got {step!r}")
    return np.linspace(-180.0, 180.0, poses + 1)


def frequency_map(model: ArmModel, theta3_values: ArrayLike, theta2: float = 0.0, n_modes: int = 2,
                  progress: "Progress | None" = None, pose: "ArrayLike | None" = None, joint: int = 2) -> np.ndarray:
    """Lowest ``n_modes`` frequencies (Hz) at each theta3 (rad) of ``theta3_values``: (n_poses, n_modes).

    θ2 does not change them (the pencil in link axes does not contain it; it is only checked).  On an arm of N
    links the values are those of joint ``joint`` (1..N; q1 changes nothing) with the other angles of ``pose``
    (q1, ..., qN, rad; default all zero) held.  A continuation along the poses
    (:mod:`taperarm.modal.continuation`): each pose starts the subspace iteration from the previous poses'
    blocks, so that it usually passes its convergence test after one iteration; every pose is still solved to
    the same bound, and checked by the same Sturm count, as an independent one.  ``progress`` (a
    :class:`taperarm.core.progress.Progress`, optional) advances by the poses solved.  The poses are capped as
    the ``map`` command's (``POSES``, ``POSE_DOFS``).
    """
    count = np.size(theta3_values)
    check_cap("POSES", count, "poses of the frequency map")
    check_cap("POSE_DOFS", count * model.n_dofs, f"poses x DOFs of the frequency map = {count} x {model.n_dofs}")
    return continued_frequency_map(model, theta3_values, theta2, n_modes, progress, pose, joint)[0]


def map_poses(model: ArmModel, values: ArrayLike, theta2: float = 0.0, pose: "ArrayLike | None" = None,
              joint: int = 2) -> np.ndarray:
    """(len(values), N) poses (rad) of a map: ``pose`` (default: θ2 then zeros) with joint ``joint`` at each value."""
    n = model.layout.n_links
    if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)) or not 1 <= joint <= n:
        raise TaperarmError(f"the joint of a map must be one of 1..{n}, got {joint!r}")
    base = np.zeros(n) if pose is None else np.array(model.pose(pose), dtype=float)
    if pose is None:
        base[0] = theta2
    values = np.asarray(values, float).ravel()
    poses = np.repeat(base[None, :], values.size, axis=0)
    poses[:, joint - 1] = values
    return poses


def continued_frequency_map(model: ArmModel, theta3_values: ArrayLike, theta2: float = 0.0, n_modes: int = 2,
                            progress: "Progress | None" = None, pose: "ArrayLike | None" = None,
                            joint: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """:func:`frequency_map` and the iterations of each pose (0: solved by the direct solver)."""
    n_modes = _check_count(model, n_modes)
    values = np.asarray(theta3_values, float).ravel()
    poses = map_poses(model, values, theta2, pose, joint)
    out = np.empty((values.size, n_modes))
    iterations = np.zeros(values.size, dtype=np.int64)
    for q in poses:
        model.checked_link_angles(tuple(q))
    relative = poses[:, 1:]
    if relative.shape[1] == 1:
        relative = relative[:, 0]
    with named_round_off(model):
        initial = stretched_block(model, n_modes)
    if initial is None:  # a model too small for the iteration: the direct solver pose by pose
        f = np.array([natural_frequencies(model, tuple(q), n_modes=n_modes) for q in poses]).reshape(-1, n_modes)
        return f, iterations
    p = continuation_block(n_modes)
    continuation = Continuation(model.n_dofs, p)
    for first in range(0, values.size, _MAP_CHUNK):
        chunk = values[first:first + _MAP_CHUNK]
        part = slice(first, first + chunk.size)
        with named_round_off(model):
            out[part], iterations[part] = continued_map(banded_pencils(model, relative[part]), chunk, n_modes,
                                                        initial[:, :p], continuation)
        if progress is not None:
            progress.advance(count=chunk.size)
    return _to_hz(out), iterations


_MAP_CHUNK = 64  #: poses whose pencils a map assembles at once
