"""Joint motions beyond the trapezoid: rest-to-rest polynomials, input-shaped commands, piecewise-jerk
profiles (from the optimiser) and sampled profiles read from a file — and their simulation.

A *joint motion* gives, for each joint, the motor rotation φ_i(t) from the start pose, its rate and its
acceleration, for t ≥ 0 (constant after the move).  Joint 3 is the elbow motor, i.e. link 2's angle
*relative* to link 1, as in the thesis (θ3_abs = θ2 + start3 + φ3).  :func:`rigid_motion_of` turns it
into the :class:`~taperarm.transient.kinematics.RigidMotion` the transient analysis uses.

Every motion also names its *breakpoints* — the switching instants where the acceleration or the jerk
jumps — and the smooth *pieces* between them, so that the time integrator of the default mode steps onto
each switching instant and evaluates the loads inside the pieces, never on a kink
(:mod:`taperarm.transient.converged`).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable
from typing import TYPE_CHECKING

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_positive, check_real, is_real_number
from taperarm.core.grid_counts import ceil_count
from taperarm.model.joint_names import joint_numbers
from .kinematics import RigidMotion
from .profiles import TrapezoidalProfile, phase_at, phase_state, profile_state, switching_times

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


#: t -> (phi, omega, alpha), each of shape (N, *t.shape): one row per joint, each relative to the previous link
#: (for two links joint 2 and joint 3)
JointSampler = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]

#: the fewest steps of the grid of :meth:`JointMotion.peaks`
PEAK_SAMPLES = 1000


def _at_rest(value: np.ndarray) -> JointSampler:
    """The sampler of joints at rest at the rotations ``value`` (N,)."""
    value = np.asarray(value, float)
    n = value.size

    def sample(t: ArrayLike):
        shape = np.shape(t)
        return (np.broadcast_to(value.reshape(n, *([1] * len(shape))), (n, *shape)).copy(),
                np.zeros((n, *shape)), np.zeros((n, *shape)))

    return sample


@dataclass(frozen=True)
class JointMotion:
    """A joint motion: ``sample`` gives (φ, ω, α) at any times; ``breakpoints`` are the switching instants
    inside (0, tm) where the motion is not smooth (a jump of the acceleration or of the jerk), increasing;
    ``piece(t)`` gives the sampler of the smooth piece holding the time ``t`` — its formulas, valid on the
    piece's closed interval, so that a time integrator whose steps land on the breakpoints evaluates the
    loads as limits from inside each piece (default: ``sample``, for a motion smooth on (0, tm))."""

    name: str
    tm: float  #: motion time: the joints are at rest from tm on
    sample: JointSampler = None  # type: ignore[assignment]
    breakpoints: tuple[float, ...] = ()
    piece: Callable[[float], JointSampler] | None = None
    by_piece: Callable[[np.ndarray, np.ndarray], tuple] | None = None  #: (t, k) -> piece k's formulas at t, vectorised
    joints: int = 2  #: the number of joints (rows of the samples)

    def __post_init__(self):
        check_positive("tm", self.tm)

    def peaks(self, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
        """(peak |speed|, peak |acceleration|) per joint on a grid of step ``dt`` (rad/s, rad/s²), at least
        :data:`PEAK_SAMPLES` steps over the motion (a short motion is sampled inside, not only at its ends)."""
        t = np.linspace(0.0, self.tm, max(ceil_count(self.tm / dt), PEAK_SAMPLES) + 1)
        _, w, a = self.sample(t)
        return np.max(np.abs(w), axis=1), np.max(np.abs(a), axis=1)

    def peak_link_speeds(self, samples: int = 200) -> np.ndarray:
        """(N,) peak |absolute rate| of each link (rad/s), link i turning at the sum of the speeds of joints 1 .. i
        (each joint's relative to the previous link), on ``samples`` equal steps and at every breakpoint: the
        speed is continuous, so the peaks at the pieces' ends are exact and those inside within the grid's
        resolution (what a bound of the move's speed needs, at a fraction of :meth:`peaks`' cost)."""
        t = np.union1d(np.linspace(0.0, self.tm, samples + 1), self.breakpoints)
        _, w, _ = self.sample(t)
        return np.max(np.abs(np.cumsum(w, axis=0)), axis=1)

    @functools.cached_property
    def final_rotation(self) -> np.ndarray:
        """(N,) the joint rotations at tm (the motion's ``sample`` there), computed once per motion."""
        out = self.sample(np.array([self.tm]))[0][:, 0]
        out.flags.writeable = False
        return out

    def pieces(self) -> list[tuple[float, float, JointSampler]]:
        """[(t_start, t_end, sampler)] of the smooth pieces covering [0, tm], in order."""
        edges = [0.0, *self.breakpoints, self.tm]
        return [(a, b, self.piece_at(0.5 * (a + b))) for a, b in zip(edges[:-1], edges[1:])]

    def evaluate_pieces(self, t: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(φ, ω, α), each (N, len(t)), of piece ``k[i]`` (0-based, in the order of :meth:`pieces`) at ``t[i]``
        — a time on the piece's closed interval gets the piece's own limit."""
        t, k = np.asarray(t, float), np.asarray(k, int)
        if self.by_piece is not None:
            return self.by_piece(t, k)
        out = tuple(np.empty((self.joints, t.size)) for _ in range(3))
        samplers = [sampler for _, _, sampler in self.pieces()]
        for piece in np.unique(k):
            hit = k == piece
            for o, part in zip(out, samplers[piece](t[hit])):
                o[:, hit] = part
        return out

    def piece_at(self, t: float) -> JointSampler:
        """The sampler of the smooth piece holding ``t``; before 0 at rest at zero, from tm on at rest at the
        final rotation (the extensions a shifted copy of the motion needs)."""
        if t < 0:
            return _at_rest(np.zeros(self.joints))
        if t >= self.tm:
            return _at_rest(self.sample(np.array([self.tm]))[0][:, 0])
        return self.sample if self.piece is None else self.piece(t)


def _interior(times, tm: float) -> tuple[float, ...]:
    """The distinct times strictly inside (0, tm), increasing; times within 1e-12 s of each other or of an
    end count as one (no piece of zero length)."""
    out: list[float] = []
    for x in sorted(float(x) for x in times):
        if 1e-12 < x < tm - 1e-12 and (not out or x - out[-1] > 1e-12):
            out.append(x)
    return tuple(out)


def rigid_motion_of(motion: JointMotion, start: tuple[float, ...], t: ArrayLike) -> RigidMotion:
    """RigidMotion (absolute link angles) of ``motion`` from the pose ``start`` = (θ2, θ3 relative), or
    (q1, ..., qN) for N links."""
    return rigid_motion_from(motion.sample, start, t)


def rigid_motion_from(sampler: JointSampler, start: tuple[float, ...], t: ArrayLike) -> RigidMotion:
    """RigidMotion of the joint sampler ``sampler`` (a motion or one of its pieces) from ``start``: link i's
    absolute angle, rate and acceleration are the sums over joints 1..i (θ2 + θ3 + φ3 for link 2).  The start
    pose and the joint rotations from it are kept on the result (:attr:`RigidMotion.rotations`)."""
    t = np.asarray(t, float)
    p, w, a = sampler(t)
    angles, omegas, alphas = (np.empty((len(start), *t.shape)) for _ in range(3))
    angles[0], omegas[0], alphas[0] = start[0] + p[0], w[0], a[0]
    for i in range(1, len(start)):
        angles[i] = angles[i - 1] + start[i] + p[i]
        omegas[i] = omegas[i - 1] + w[i]
        alphas[i] = alphas[i - 1] + a[i]
    return RigidMotion(t, angles, omegas, alphas, np.array(start, dtype=float), np.array(p, dtype=float))


# ------------------------------------------------------------------------------------------------ shapes
def _own(x, what: str, ndim: int) -> np.ndarray:
    """``x`` as a read-only float copy of ``ndim`` dimensions with finite entries: a motion keeps its own inputs
    (the caller's array, changed later, would otherwise change the motion under its cached values)."""
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError):
        raise TaperarmError(f"{what} must be numbers, got {x!r}") from None
    if a.ndim != ndim or a.size == 0:
        raise TaperarmError(f"{what} must be a non-empty array of {ndim} dimension(s), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise TaperarmError(f"{what} must be finite, got {x!r}" if a.size <= 8 else f"{what} must be finite")
    a.flags.writeable = False
    return a


def start_pose(motion: "JointMotion", start) -> tuple[float, ...]:
    """``start`` as the start pose of ``motion``: one finite joint angle (rad) per joint, refused in one line
    otherwise (a pose of the wrong length would be broadcast, a NaN written)."""
    given = start
    if isinstance(start, str) or not hasattr(start, "__iter__") or not all(is_real_number(x) for x in start):
        raise TaperarmError(f"the start pose must be {motion.joints} finite joint angles (rad), got {given!r}")
    start = tuple(float(x) for x in start)
    if len(start) != motion.joints or not all(np.isfinite(start)):
        raise TaperarmError(f"the start pose must be {motion.joints} finite joint angles (rad), got {start!r}")
    return start


def trapezoid_motion(profile: TrapezoidalProfile, move, name: str = "trapezoid") -> JointMotion:
    """Every joint on one trapezoidal profile (Table 2.2), joint i moving by ``move[i]`` rad; its phases are
    the smooth pieces."""
    move = _own(move, "the joint rotations (rad)", 1)
    breakpoints = switching_times(profile)
    edges = (0.0, *breakpoints, profile.tm)
    phases = [phase_at(profile, 0.5 * (a + b)) for a, b in zip(edges[:-1], edges[1:])]  # the pieces' phases

    def states(t: ArrayLike, phase=None):
        t = np.asarray(t, float)
        if phase is not None:  # every joint at once: (joints, len(t)), the same arithmetic per element
            return phase_state(profile, move.reshape(-1, *(1,) * t.ndim), t, phase)
        parts = [profile_state(profile, m, t) for m in move]
        return tuple(np.stack([s[i] for s in parts]) for i in range(3))

    def by_piece(t: np.ndarray, k: np.ndarray):
        out = tuple(np.empty((move.size, t.size)) for _ in range(3))
        for piece, phase in enumerate(phases):
            hit = k == piece
            if hit.any():
                for o, part in zip(out, phase_state(profile, move[:, None], t[hit], phase)):
                    o[:, hit] = part
        return out

    return JointMotion(name, profile.tm, states, breakpoints,
                       lambda t: functools.partial(states, phase=phase_at(profile, t)), by_piece, joints=move.size)


def poly7_motion(tm: float, move, name: str = "poly7") -> JointMotion:
    """Rest-to-rest 7th-order polynomial s(τ) = 35τ⁴ - 84τ⁵ + 70τ⁶ - 20τ⁷: zero speed, acceleration and
    jerk at both ends (smooth inside: no breakpoints)."""
    tm = check_positive("tm", tm)
    move = _own(move, "the joint rotations (rad)", 1)[:, None]
    peak = 7.52 * float(np.max(np.abs(move))) / tm / tm  # max |dds| tm² / |move| = 7.513
    if not np.isfinite(peak):
        raise TaperarmError(f"tm = {tm!r} s is too short for the move {move[:, 0].tolist()} rad: its acceleration "
                            "is not a finite number")

    def sample(t: ArrayLike):
        t = np.asarray(t, float)
        shape = t.shape
        tau = np.clip(t.reshape(1, -1) / tm, 0.0, 1.0)
        s = tau**4 * (35 - 84 * tau + 70 * tau**2 - 20 * tau**3)
        ds = 140 * tau**3 * (1 - tau) ** 3 / tm
        dds = 420 * tau**2 * (1 - tau) ** 2 * (1 - 2 * tau) / tm**2
        return tuple(x.reshape(move.shape[0], *shape) for x in (move * s, move * ds, move * dds))

    return JointMotion(name, tm, sample, joints=move.shape[0])


def shaped_motion(base: JointMotion, amplitudes, times, name: str) -> JointMotion:
    """The command ``base`` convolved with the impulse train (amplitudes, times) of an input shaper; its
    breakpoints are every impulse's copy of the base's start, breakpoints and end.  The impulses: one or more,
    as many amplitudes as times, the times increasing from >= 0 (the motion then ends at the last one plus the
    base's tm)."""
    amplitudes = _own(amplitudes, "shaper amplitudes", 1)
    times = _own(times, "shaper times (s)", 1)
    if amplitudes.size != times.size:
        raise TaperarmError(f"a shaper needs one time per amplitude, got {amplitudes.size} amplitudes and "
                            f"{times.size} times")
    if times[0] < 0 or np.any(np.diff(times) < 0):
        raise TaperarmError(f"shaper times must increase from t >= 0 s, got {times.tolist()}")
    tm = base.tm + float(times[-1])

    def combine(samplers, t: ArrayLike):
        t = np.asarray(t, float)
        out = [np.zeros((base.joints, *t.shape)) for _ in range(3)]
        for A, ti, sampler in zip(amplitudes, times, samplers):
            for o, part in zip(out, sampler(t - ti)):
                o += A * part
        return tuple(out)

    def shifted(tt: ArrayLike):
        parts = base.sample(np.maximum(tt, 0.0))
        return tuple(np.where(tt < 0, 0.0, p) for p in parts)

    def piece(t_mid: ArrayLike):
        return functools.partial(combine, [base.piece_at(t_mid - ti) for ti in times])

    edges = [ti + b for ti in times for b in (0.0, *base.breakpoints, base.tm)]
    return JointMotion(name, tm, functools.partial(combine, [shifted] * len(times)), _interior(edges, tm), piece,
                       joints=base.joints)


def _piece_sampler(formula, k: int, joints: int) -> JointSampler:
    """The sampler of piece ``k`` of a piecewise polynomial ``formula(t (1, m), k (m,))`` -> 3 x (joints, m)."""
    def sample(t: ArrayLike):
        t = np.asarray(t, float)
        return tuple(x.reshape(joints, *t.shape) for x in formula(t.reshape(1, -1), np.full(t.size, k)))

    return sample


def _piecewise(formula, nodes: np.ndarray, final_phi: np.ndarray) -> tuple[JointSampler, Callable, Callable | None]:
    """(sampler, piece, by_piece) of a piecewise polynomial on ``nodes``: piece k on [t_k, t_k+1], at rest at
    ``final_phi`` from the last node on; ``by_piece`` evaluates the pieces vectorised (None when two nodes are
    closer than the 1e-12 s of :func:`_interior`, which then merges breakpoints, so that pieces and node
    intervals differ)."""
    tm = float(nodes[-1])
    joints = final_phi.size

    def sample(t: ArrayLike):
        t = np.asarray(t, float)
        flat = t.reshape(1, -1)
        k = np.clip(np.searchsorted(nodes, flat[0], side="right") - 1, 0, nodes.size - 2)
        p, w, a = formula(np.clip(flat, 0.0, tm), k)
        after = flat >= tm
        out = (np.where(after, final_phi[:, None], p), np.where(after, 0.0, w), np.where(after, 0.0, a))
        return tuple(x.reshape(joints, *t.shape) for x in out)

    def piece(t_mid: ArrayLike):
        return _piece_sampler(formula, int(np.clip(np.searchsorted(nodes, t_mid, side="right") - 1, 0,
                                                   nodes.size - 2)), joints)

    def by_piece(t: ArrayLike, k: ArrayLike):
        return formula(np.asarray(t, float)[None, :], np.asarray(k, int))

    merged = nodes.size > 2 and np.min(np.diff(nodes)) <= 1e-12
    return sample, piece, None if merged else by_piece


def piecewise_jerk_motion(t_nodes, phi, omega, alpha: ArrayLike, jerk, name: str = "optimal") -> JointMotion:
    """Exact motion of a piecewise-constant jerk: on [t_k, t_k+1) with τ = t - t_k,
    α = α_k + j τ, ω = ω_k + α_k τ + j τ²/2, φ = φ_k + ω_k τ + α_k τ²/2 + j τ³/6.
    ``phi``, ``omega``, ``alpha`` (joints, N+1) at the nodes; ``jerk`` (joints, N).  The nodes are the
    breakpoints."""
    t_nodes = np.asarray(t_nodes, float)
    phi, omega, alpha, jerk = (np.asarray(x, float) for x in (phi, omega, alpha, jerk))

    def cubic(t: ArrayLike, k: ArrayLike):
        tau = t - t_nodes[k]
        return (phi[:, k] + omega[:, k] * tau + alpha[:, k] * tau**2 / 2 + jerk[:, k] * tau**3 / 6,
                omega[:, k] + alpha[:, k] * tau + jerk[:, k] * tau**2 / 2, alpha[:, k] + jerk[:, k] * tau)

    sample, piece, by_piece = _piecewise(cubic, t_nodes, phi[:, -1])
    return JointMotion(name, float(t_nodes[-1]), sample, _interior(t_nodes[1:-1], t_nodes[-1]), piece, by_piece,
                       joints=phi.shape[0])


#: the largest |∫ω dt - φ| over a sampled profile's samples, as a fraction of its largest |φ|
INTEGRATION_TOLERANCE = 1e-3


def sampled_motion(t: ArrayLike, phi, omega, name: str = "profile", speed_names=None) -> JointMotion:
    """A motion given by samples of φ and ω (e.g. a saved profile), (joints, m) each: ω linear between the
    samples, its slope the acceleration, φ its exact integral from φ(0) — a motion whose angle, speed and
    acceleration agree.  The samples of φ must match that integral to :data:`INTEGRATION_TOLERANCE` of the
    largest |φ| (speeds that contradict the poses are refused, naming the speed by ``speed_names``, default
    omega2, omega3 for two joints and omega1..omegaN otherwise).  The samples are the breakpoints."""
    t = _own(t, "profile times (s)", 1)
    phi = _own(phi, "profile angles (rad)", 2)
    omega = _own(omega, "profile speeds (rad/s)", 2)
    if phi.shape != omega.shape or phi.shape[1] != t.size:
        raise TaperarmError(f"profile angles and speeds must be (joints, {t.size}) each, got {phi.shape} and "
                            f"{omega.shape}")
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise TaperarmError("profile times must be strictly increasing (at least two samples)")
    if abs(t[0]) > 1e-12:
        raise TaperarmError(f"profile must start at t = 0, got t = {t[0]!r}")
    joints = phi.shape[0]
    if speed_names is None:
        speed_names = tuple(f"omega{j}" for j in joint_numbers(joints))
    h = np.diff(t)
    alpha = np.diff(omega, axis=1) / h  # (joints, m-1): constant on each interval
    steps = np.cumsum(0.5 * h * (omega[:, 1:] + omega[:, :-1]), axis=1)
    phi_int = phi[:, :1] + np.concatenate([np.zeros((joints, 1)), steps], axis=1)
    dev = np.abs(phi_int - phi)
    j, i = np.unravel_index(int(np.argmax(dev)), dev.shape)
    if dev[j, i] > max(INTEGRATION_TOLERANCE * float(np.max(np.abs(phi))), 1e-12):
        raise TaperarmError(
            f"profile speeds do not integrate to its poses: at t = {t[i]:g} s {speed_names[j]} integrates to "
            f"{np.rad2deg(phi_int[j, i]):.6g} deg from the start, the pose column says {np.rad2deg(phi[j, i]):.6g} deg "
            f"(tolerance {INTEGRATION_TOLERANCE:g} of the largest rotation)")

    def quadratic(tq, k: ArrayLike):
        tau = tq - t[k]
        return (phi_int[:, k] + omega[:, k] * tau + alpha[:, k] * tau**2 / 2, omega[:, k] + alpha[:, k] * tau,
                alpha[:, k] + 0.0 * tau)

    sample, piece, by_piece = _piecewise(quadratic, t, phi_int[:, -1])
    return JointMotion(name, float(t[-1]), sample, _interior(t[1:-1], t[-1]), piece, by_piece, joints=joints)


# ------------------------------------------------------------------------------------------------ input shapers
#: the input shapers of :func:`shaper_impulses`
SHAPERS = ("zv", "zvd", "ei")
#: the EI shaper's default vibration tolerance V_tol (5 %, the usual design value)
EI_V_TOL = 0.05
#: the range of the EI curve fit of Singhose et al.: V_tol in (0, 0.15], zeta in [0, 0.3].  Beyond it the fit is not
#: the EI shaper (at zeta = 0.4, V_tol = 0.25 an amplitude is negative and the middle impulse comes after the last)
EI_MAX_V_TOL, EI_MAX_ZETA = 0.15, 0.3


def shaper_impulses(kind: str, f_hz: float, zeta: float, v_tol: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(amplitudes, times) of a ZV, ZVD or EI shaper designed at f (Hz) and damping ratio ζ
    (Singer & Seering 1990; EI with the damped curve fit of Singhose et al. for V_tol).

    ``kind`` is one of :data:`SHAPERS`; f > 0 and 0 <= ζ < 1, finite.  ``v_tol``, the vibration the EI shaper
    tolerates at f (default :data:`EI_V_TOL`), belongs to the EI shaper alone and is refused with the others; it
    and ζ must lie in the range of the curve fit (:data:`EI_MAX_V_TOL`, :data:`EI_MAX_ZETA`).

    Undamped, the ZV shaper is two half impulses half a period apart:

    >>> amps, times = shaper_impulses("zv", 2.0, 0.0)
    >>> amps.tolist(), times.tolist()
    ([0.5, 0.5], [0.0, 0.25])
    >>> round(float(sum(shaper_impulses("zvd", 2.0, 0.05)[0])), 12)   # every shaper keeps the move's amplitude
    1.0
    """
    if not isinstance(kind, str) or kind not in SHAPERS:
        raise TaperarmError(f"unknown input shaper {kind!r} (choose from {', '.join(SHAPERS)})")
    f_hz = check_real("shaper frequency", f_hz)
    if not (np.isfinite(f_hz) and f_hz > 0):
        raise TaperarmError(f"shaper frequency must be > 0 Hz, got {f_hz!r}")
    zeta = check_real("shaper damping ratio", zeta)
    if not (0 <= zeta < 1):
        raise TaperarmError(f"shaper damping ratio must be in [0, 1), got {zeta!r}")
    if kind != "ei" and v_tol is not None:
        raise TaperarmError(f"v_tol is the vibration tolerance of the EI shaper; the {kind} shaper has none, got "
                            f"v_tol = {v_tol!r}")
    wd = 2 * np.pi * f_hz * np.sqrt(1 - zeta**2)
    Td = 2 * np.pi / wd
    K = np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    if kind == "zv":
        return np.array([1, K]) / (1 + K), np.array([0, Td / 2])
    if kind == "zvd":
        return np.array([1, 2 * K, K**2]) / (1 + K) ** 2, np.array([0, Td / 2, Td])
    V = EI_V_TOL if v_tol is None else check_real("EI vibration tolerance v_tol", v_tol)
    if not 0 < V <= EI_MAX_V_TOL:
        raise TaperarmError(f"EI vibration tolerance v_tol must be in (0, {EI_MAX_V_TOL:g}] (the range of the "
                            f"shaper's curve fit), got {v_tol!r}")
    if zeta > EI_MAX_ZETA:
        raise TaperarmError(f"the EI shaper's curve fit holds for damping ratios up to {EI_MAX_ZETA:g}, got "
                            f"{zeta!r}: use the zv or zvd shaper")
    a1 = 0.24968 + 0.24961 * V + (0.80008 + 1.23328 * V) * zeta + (0.49599 + 3.17316 * V) * zeta**2
    a3 = 0.25149 + 0.21474 * V + (-0.83249 + 1.41498 * V) * zeta + (0.85181 - 4.90094 * V) * zeta**2
    t2 = (0.4999 + 0.46159 * V * zeta + 8.57843 * V**2 * zeta + 4.26169 * V * zeta**2
          - 108.644 * V**2 * zeta**2 + 1.75601 * V * zeta**3 + 336.989 * V**2 * zeta**3) * Td
    return np.array([a1, 1 - a1 - a3, a3]), np.array([0, t2, Td])


# ------------------------------------------------------------------------------------------------ fixed-step sampling


def grid_rigid_motion(motion: JointMotion, start: tuple[float, float], dt: float, nt: int) -> tuple[RigidMotion, int]:
    """The rigid motion on the fixed grid t = i dt, i = 0 .. nt-1, and the number of samples before the stop.

    Each sample takes the piece it belongs to by an integer rule: the first sample of a piece is the first
    ``i`` with ``i dt >= t_b`` (``t_b`` a breakpoint or tm; a ratio ``t_b / dt`` within round-off of an
    integer counts as on it, :func:`taperarm.core.grid_counts.ceil_count`), so a sample on a switching instant
    belongs to the later piece and a sample on tm is at rest — decided by the step index, not by the last bit
    of an accumulated time or of the inputs."""
    t = np.arange(nt) * dt
    first = [0] + [min(nt, max(0, ceil_count(b / dt))) for b in (*motion.breakpoints, motion.tm)]
    samplers = [s for _, _, s in motion.pieces()] + [motion.piece_at(motion.tm)]
    parts = [sampler(t[i0:i1]) for sampler, i0, i1 in zip(samplers, first, [*first[1:], nt])]
    joined = tuple(np.concatenate([part[j] for part in parts], axis=1) for j in range(3))
    return rigid_motion_from(lambda _: joined, start, t), first[-1]


def rigid_motion(profile: TrapezoidalProfile, start: tuple[float, float], move: tuple[float, float],
                 t: ArrayLike) -> RigidMotion:
    """Both joints moving by ``move`` = (Phi2, Phi3) rad from the pose ``start`` = (theta2, theta3 relative)
    with the shared ``profile`` (appendix: ``th2 = fis2 + th``, ``th3 = th2 + fis3 + th``)."""
    return rigid_motion_of(trapezoid_motion(profile, move), start, t)
