"""Ritz-reduced model of the arm, valid over a whole move (for optimal control and the reduced transient engine).

**Relative coordinates.**  Start from the link-axes equation of :mod:`taperarm.model.link_axes` (q: every node's
translations in its link's axes, the elbow A in link 1's).  Write each link-2 node's translation as the
elbow's, seen in link 2's axes, plus a translation relative to the elbow::

    q = T(φ) z,     q_i = R(φ) d_A + w_i  (link-2 nodes i),  q = z elsewhere,

with R(φ) the 2x2 rotation of Eq. 2.12 and d_A the elbow's translation in link 1's axes.  A translation of
link 2 as a whole strains nothing, so the stiffness in z, K_z = Tᵀ K_h(φ) T, does **not** depend on φ
(checked to 1e-16 by the tests); all of the pose dependence is in the mass, M_z(φ) = Tᵀ M_h T.
In plain link axes, by contrast, a mode shape taken at one φ stretches link 2 axially at another φ: a Ritz
basis of such shapes carries stiff directions (8-9 kHz for sy1's move FR) that made the optimal-control
problem ill-conditioned.  In z the same basis stays below 0.7 kHz.

**Equation.**  With q̇ = T ż + φ̇ T' z and q̈ = T z̈ + 2 φ̇ T' ż + (φ̈ T' + φ̇² T'') z substituted into the
link-axes equation and premultiplied by Tᵀ (exact; φ = θ3 the joint angle relative to link 1, φ̇ = ω3 - ω2
with ω3 and α3 link 2's *absolute* rate and acceleration, as in :mod:`taperarm.model.link_axes`)::

    Mr(φ) η̈ + Σ_m m D_m(φ) η̇ + Σ_m m S_m(φ) η = Σ_m m F_m(φ),     z = X η,

the sums over the monomials m of the joint rates (:data:`VELOCITY`, :data:`POSITION`, :data:`LOAD`), every
matrix a trigonometric polynomial in φ of degree <= 4 (T is of degree 1, M_h and the rigid-acceleration
patterns of degree 2 and 1), stored as its exact Fourier coefficients (:func:`fourier_components`).

**Basis** (:func:`ritz_basis`): the first ``modes`` natural modes of (K_z, M_z(φ)) at the start, middle
and target φ of the move.  f1 changes by ~50% between poses F and R, but in z only the mass depends on φ
and the span of the low modes hardly changes: for a minimum-jerk FR move the residual energy of the 3-pose
basis (6 vectors) is 1.010 x the full model's (checked by the tests) and that of the target's 3 modes
alone 1.011 (in plain link axes a one-pose basis missed it by 68%); the extra poses are kept as a margin.
The vectors are M-orthonormalised at the target, near-dependent ones dropped; the reduced coordinates η
are the modal coordinates of the reduced problem at the target.

**Geometric stiffening (the default, ``stiffening=True``; ``False``: without).**  The full model's default K_G of
the rigid motion's axial forces (:mod:`taperarm.model.geometric`, added to K in :mod:`taperarm.transient.stiffening`; the Rayleigh damping
keeps K alone) is, in link axes, K_G,h = P K_G Pᵀ, a function of φ and of the rates only.  The axial forces are
linear in (ω2², α2, ω3², α3), so K_G,h = Σ_m m K_G,m(φ) over m in :func:`geometric_units` (K_G,m: the unit rate),
and its projection Tᵀ K_G,m T is added to S_m, the η term of the same monomial (:func:`_geometric_terms`).  In
link axes K_G,m is of degree <= 3 in φ (link 2's forces carry the elbow's acceleration in link 2's axes, degree 1;
link 1's carry link 2's root force projected on link 1's axis, degree 1; link 2's first element's elbow node is
in link 1's axes, degree 2), and in z the link-2 elements see R(φ) d_A on both nodes, so Tᵀ K_G,m T is of degree
<= 3: inside :data:`HARMONICS`, its Fourier components are exact like the other terms' (checked by the tests at
random angles).  At rest K_G = 0, so the terminal energy is unchanged.

**Strain-rate damping (``strain_rate=True``; default False: the thesis's C u̇).**  The frame-indifferent form
of the stiffness-proportional damping (:mod:`taperarm.transient.strain_rate`) adds the stiffness
K_D = -β Σ_l ω_l K_l J of the link rates ω_l (K_l: link l's element stiffness, its joint element included; J the
90° rotation of every node's translations).  J commutes with each node's rotation, so in link axes
K_D,h = P K_D Pᵀ = -β Σ_l ω_l K_l,h(φ) J, and its projection -β Tᵀ K_l,h J T is added to S_(ω_l), the η term of
link l's rate (:func:`_strain_rate_terms`); the mass-proportional part αM u̇ is unchanged.  K_l,h is constant
but for the joint element, of degree 2 in φ (its root node in the previous link's axes), and in z a link's
elements see its root translation as a rigid translation, which J keeps rigid and K_l,h strains not: the
projection is inside :data:`HARMONICS` (two links) and the pair-angle basis (N links), exact like the other
terms (checked by the tests at random angles against the projected full-order K_D).  At rest K_D = 0: the
terminal energy and the residual phase are unchanged.

**N links.**  The same construction on an arm of N links (:class:`RelativeFrame`): link i's nodes in link i's
axes (absolute angle ψ_i = q1 + ... + qi), and in z each link's node translations relative to its root joint,
whose translation is the previous link's end seen in link i's axes::

    q_i = Σ_(k<i) R(ψ_i - ψ_k) w_end,k + w_i          (link i >= 2; link 1: q = z),

with w_end,k the relative translation of link k's end (:func:`relative_operators`).  T depends on the pose
through the differences ψ_i - ψ_k only, so with its derivatives T_[i] = ∂T/∂ψ_i, T_[ij] in the *absolute* angles,
q̇ = T ż + Σ_i ω_i T_[i] z and q̈ = T z̈ + 2 Σ_i ω_i T_[i] ż + (Σ_i α_i T_[i] + Σ_ij ω_i ω_j T_[ij]) z, which in the
link-axes equation (Ω = Σ_i ω_i J_i, Ω̇ = Σ_i α_i J_i, Ω² = -Σ_i ω_i² E_i) gives the terms of
:func:`_projected_terms` — for two links T_[3] = -T_[2] = T' and T_[33] = T_[22] = -T_[23] = T'', the equation
above, digit for digit.  The monomials are those of the N links' absolute rates (link i's ω and α named after
its member, "w2" ... "w{N+1}", as for two links).  Each link's elements see its root translation as a rigid
translation in its own axes (no strain, no geometric stiffness), its consistent mass is isotropic on it, and two
rotations compose, R(ψ_i - ψ_k)ᵀ R(ψ_i - ψ_l) = R(ψ_k - ψ_l): so every matrix is a trigonometric polynomial of
degree 1 in the pair angles ψ_l - ψ_k = q_(k+1) + ... + q_l (:func:`frequencies_of`: 1 + N(N-1) basis
functions), whose coefficients :func:`pose_components` fits by least squares on sampled poses and checks at
others (exact to round-off, else an error; the round-off judged against the size of each term's factors, as a
term can cancel to near zero: :func:`factor_size`).  For two links the stored basis stays φ's harmonics up to
:data:`HARMONICS` (a superset, fitted by the equispaced formula): the two-link numbers are those of the two-link
construction.
"""
from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_cap
from taperarm.model import link_axes
from taperarm.model.arm import ArmModel
from taperarm.model.assembly import banded_to_dense
from taperarm.model.axes import generator, link_axes_matrix, rotation
from taperarm.model.link_axes import LinkAxesModel, link_axes_model, rigid_coefficients


HARMONICS = 4  #: degree of the trigonometric polynomials in φ (two links)
#: the Fourier frequencies of the two-link basis (1, cos φ, sin φ, ..., sin 4φ): one relative angle
TWO_LINK_FREQUENCIES = tuple((h,) for h in range(1, HARMONICS + 1))


def rate_names(n_links: int) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(ω names, α names) of the links' absolute rates, link i named after its member i + 1 ("w2", "a2" for
    link 1, as the thesis's θ2)."""
    return tuple(f"w{i + 2}" for i in range(n_links)), tuple(f"a{i + 2}" for i in range(n_links))


def monomial_names(n_links: int) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
    """(velocity, position, load) monomials of an arm of ``n_links``: the link rates multiplying η̇, η and the
    load (module docstring)."""
    w, a = rate_names(n_links)
    squares = tuple(x + x for x in w)
    cross = tuple(w[i] + w[j] for i in range(n_links) for j in range(i + 1, n_links))
    load = tuple(m for i in range(n_links) for m in (squares[i], a[i]))
    return ("1", *w), ("1", *w, *a, *squares, *cross), load


#: the monomials of the link rates multiplying η̇, η and the load of a two-link arm (ω, α of the links,
#: absolute: "w3" is link 2's absolute rate ω3 = ω2 + φ̇)
VELOCITY, POSITION, LOAD = monomial_names(2)


def geometric_units(n_links: int) -> dict:
    """The monomials the axial forces of the geometric stiffening are linear in (each link's ω² and α), and
    the links' unit rates (ω (N,), α (N,)) that give each."""
    unit, zero = np.eye(n_links), np.zeros(n_links)
    out = {}
    for i, (w, a) in enumerate(zip(*rate_names(n_links))):
        out[w + w] = (unit[i], zero)
        out[a] = (zero, unit[i])
    return out


#: :func:`geometric_units` of a two-link arm as the rates (ω2, α2, ω3, α3)
GEOMETRIC = {m: (w[0], a[0], w[1], a[1]) for m, (w, a) in geometric_units(2).items()}


def link_monomials(omegas, alphas) -> dict:
    """Every monomial of :func:`monomial_names` from the links' absolute rates ``omegas`` and accelerations
    ``alphas`` (sequences of N numbers or arrays)."""
    n = len(omegas)
    w, a = rate_names(n)
    out = {"1": 1.0, **dict(zip(w, omegas)), **dict(zip(a, alphas))}
    for i in range(n):
        for j in range(i, n):
            out[w[i] + w[j]] = omegas[i] * omegas[j]
    return out


def monomials(w2, a2, w3, a3) -> dict:
    """The monomials of :data:`VELOCITY`, :data:`POSITION` and :data:`LOAD` from the links' absolute rates and
    accelerations (numbers or arrays)."""
    return link_monomials((w2, w3), (a2, a3))


def frequencies_of(n_links: int) -> tuple[tuple[int, ...], ...]:
    """The Fourier frequencies (one integer per relative angle q2..qN) of the reduced matrices of an arm of
    ``n_links``: two links φ's harmonics up to :data:`HARMONICS`; otherwise the pair angles ψ_l - ψ_k =
    q_(k+1) + ... + q_l (module docstring)."""
    if n_links == 2:
        return TWO_LINK_FREQUENCIES
    joints = n_links - 1
    return tuple(tuple(1 if k <= j < l else 0 for j in range(joints))
                 for k in range(joints) for l in range(k + 1, joints + 1))


@dataclass(frozen=True, eq=False)
class ReducedModel:
    basis: np.ndarray  #: X (n, r), relative coordinates z
    mass: np.ndarray  #: (B, r, r) Fourier components of Mr(φ) (B = 1 + 2 frequencies, :func:`basis_values` order)
    velocity: dict  #: monomial -> (B, r, r): D_m
    position: dict  #: monomial -> (B, r, r): S_m (S_1 = Kr, constant)
    load: dict  #: monomial -> (B, r): F_m
    phi_target: float | np.ndarray  #: the target's relative angle θ3 (two links) or angles q2..qN (rad)
    stiffening: bool = False  #: S_m include the projected geometric stiffness (module docstring)
    #: the Fourier frequencies of the components, one integer per relative angle (:func:`frequencies_of`)
    frequencies: tuple = TWO_LINK_FREQUENCIES
    links: int = 2  #: the arm's number of links
    strain_rate: bool = False  #: S_m of the link rates include the projected K_D of the strain-rate damping

    @property
    def size(self) -> int:
        return self.basis.shape[1]

    @property
    def stiffness(self) -> np.ndarray:
        """Kr = Xᵀ K_z X (r, r): the constant component of S_1 (no φ dependence)."""
        return self.position["1"][0]

    @property
    def target_mass(self) -> np.ndarray:
        """Mr(φ_target) (r, r): the reduced mass at rest at the target pose (identity for the modal basis)."""
        return combine(self.mass, basis_values(self.frequencies, self.phi_target))

    @property
    def kinematics(self) -> tuple[str, ...]:
        """The names of the joint values :func:`terms_at_joints` takes, in order (:func:`kinematics_names`)."""
        return kinematics_names(self.links)


def kinematics_names(n_links: int) -> tuple[str, ...]:
    """The joint values the reduced equation's coefficients depend on, in order: the relative angles (two links
    "phi" = θ3; N links "q2" .. "qN") and each link's absolute rate and acceleration ("w2", "a2", ...)."""
    angles = ("phi",) if n_links == 2 else tuple(f"q{i}" for i in range(2, n_links + 1))
    w, a = rate_names(n_links)
    return angles + tuple(x for pair in zip(w, a) for x in pair)


def trig(phi) -> list:
    """:func:`taperarm.model.link_axes.trig` up to :data:`HARMONICS`."""
    return link_axes.trig(phi, HARMONICS)


def basis_values(frequencies, phi) -> list:
    """(1, cos k1·φ, sin k1·φ, ...) over the Fourier ``frequencies`` at the relative angles ``phi`` (a number
    for one angle): :func:`trig` for the two-link frequencies."""
    phi = np.atleast_1d(np.asarray(phi, float))
    out = [1.0]
    for k in frequencies:
        phase = float(np.dot(np.asarray(k, float), phi))
        out += [np.cos(phase), np.sin(phase)]
    return out


def fourier_components(fn, harmonics: int = HARMONICS) -> dict:
    """Exact Fourier coefficients (in :func:`trig` order, shape (2·harmonics+1, …)) of every array of the
    dict fn(φ), each a trigonometric polynomial of degree <= ``harmonics``, from 4·harmonics equispaced
    samples (exact for degree < 2·harmonics)."""
    N = 4 * harmonics
    phis = 2 * np.pi * np.arange(N) / N
    samples = [fn(p) for p in phis]
    weights = np.stack([np.full(N, 1.0 / N)] + [2.0 / N * f(h * phis) for h in range(1, harmonics + 1)
                                                for f in (np.cos, np.sin)])
    return {k: np.tensordot(weights, np.stack([s[k] for s in samples]), axes=1) for k in samples[0]}


#: the relative misfit above which :func:`pose_components` refuses its fit (the terms are exact trigonometric
#: polynomials of its frequencies: round-off only), relative to the larger of the term's largest entry and the
#: size of the factors it is a product of (:func:`factor_size`)
FIT_TOLERANCE = 1e-9


def factor_size(L: np.ndarray, G: np.ndarray, B: np.ndarray) -> float:
    """max_i |L_:,i| · ‖G‖∞ · max_j |B_:,j| (Euclidean column norms; B a matrix or a vector): a bound of the
    entries of Lᵀ G B before any cancellation, and so the scale of its round-off (a few n ε of it).  A product
    that cancels (a reduced term near zero, e.g. the Rayleigh term (T X)ᵀ C (J_i T + T_[i]) X of a link rate in
    the basis of one pose's modes, whose K T X cancels to ω² M T X) carries the round-off of its factors, not a
    round-off relative to its own entries."""
    B = B.reshape(B.shape[0], -1)
    return float(np.sqrt((L * L).sum(axis=0).max() * (B * B).sum(axis=0).max()) * np.abs(G).sum(axis=1).max())


def pose_components(fn, frequencies, angles: int, seed: int = 0) -> dict:
    """The coefficients (in :func:`basis_values` order) of every array of the dict fn(φ), φ the ``angles``
    relative angles, as trigonometric polynomials of the Fourier ``frequencies``: least squares on
    2 (1 + 2 F) + 4 poses drawn uniformly over all the relative angles (fixed ``seed``; not along a move: the
    basis functions are independent there whatever the move), checked at 3 more.  fn may return a pair
    (arrays, sizes), sizes the :func:`factor_size` of each array's product; a misfit above :data:`FIT_TOLERANCE`
    of the larger of the array's largest entry and that size is an error (the frequencies do not hold the terms),
    a smaller one is round-off (a term that cancels to near zero is fitted to its round-off, harmlessly)."""
    size = 1 + 2 * len(frequencies)
    poses = np.random.default_rng(seed).uniform(-np.pi, np.pi, (2 * size + 7, angles))
    design = np.array([basis_values(frequencies, p) for p in poses])
    fit, check = slice(0, 2 * size + 4), slice(2 * size + 4, None)
    samples, sizes = [], []
    for p in poses:
        value = fn(p)
        arrays, factors = value if isinstance(value, tuple) else (value, {})
        samples.append(arrays)
        sizes.append(factors)
    out = {}
    for key in samples[0]:
        Y = np.stack([s[key] for s in samples])
        flat = Y.reshape(len(poses), -1)
        coef = np.linalg.lstsq(design[fit], flat[fit], rcond=None)[0]
        misfit = np.abs(design[check] @ coef - flat[check]).max()
        scale = max(np.abs(flat).max(), max(f.get(key, 0.0) for f in sizes), 1e-300)
        if misfit > FIT_TOLERANCE * scale:
            raise TaperarmError(f"the reduced term {key} is not a trigonometric polynomial of the pair angles "
                                f"(misfit {misfit / scale:.2e} of its largest entry or factors)")
        out[key] = coef.reshape((size,) + Y.shape[1:])
    return out


def combine(X: np.ndarray, basis):
    """Σ_b basis_b X_b; components that are round-off (<= 1e-13 of the largest) are skipped."""
    scale = np.abs(X).max()
    out = 0
    for b, Xb in zip(basis, X):
        if np.abs(Xb).max() <= 1e-13 * scale:
            continue
        out = out + b * Xb
    return out


def apply_relative_transform(lax: LinkAxesModel, c: np.ndarray, s: np.ndarray, z: np.ndarray,
                             derivative: int = 0) -> np.ndarray:
    """Rows T^(derivative)(φ_i) z_i of the rows z_i of ``z`` (N, n), c, s = cos φ_i, sin φ_i (N,): link-axes
    q = T z, in which only link 2's translations see the elbow's, rotated by R(φ) (Eq. 2.12)."""
    out = z.copy() if derivative == 0 else np.zeros_like(z)
    R = rotation(c, s, derivative)  # (N, 2, 2)
    e = np.einsum("nab,nb->na", R, z[:, list(lax.pairs1[-1])])
    out[:, lax.pairs2[:, 0]] += e[:, :1]
    out[:, lax.pairs2[:, 1]] += e[:, 1:]
    return out


def relative_transform(lax: LinkAxesModel, phi: float, derivative: int = 0) -> np.ndarray:
    """T(φ) (or its first/second derivative in φ): link-axes q = T z with z the relative coordinates (the
    matrix of :func:`apply_relative_transform`)."""
    n = lax.n
    rows = apply_relative_transform(lax, np.full(n, np.cos(phi)), np.full(n, np.sin(phi)), np.eye(n), derivative)
    return np.ascontiguousarray(rows.T)  # C order, as the products with it expect


@dataclass(frozen=True, eq=False)
class RelativeOperators:
    """T(φ) of the relative coordinates of an arm of N links at its relative angles, and its derivatives in the
    links' absolute angles (module docstring, *N links*), dense (n, n)."""

    T: np.ndarray
    first: tuple  #: T_[i] = ∂T/∂ψ_i, link 1 first
    second: dict  #: (i, j) -> T_[ij] = ∂²T/∂ψ_i∂ψ_j, i <= j (0-based links)


def relative_operators(model: ArmModel, phi) -> RelativeOperators:
    """:class:`RelativeOperators` at the relative angles ``phi`` (θ3 for two links, or q2..qN; rad):
    T = I + Σ_(k<i) (link i's node pairs <- link k's end pair) R(ψ_i - ψ_k), ψ_1 = 0, each term's derivatives
    R'(Δ) in ψ_i, -R'(Δ) in ψ_k (R'' = -R for the second ones)."""
    lay = model.layout
    n, links = lay.n_dofs, lay.n_links
    psi = [0.0]
    for q in np.atleast_1d(np.asarray(phi, float)):
        psi.append(psi[-1] + float(q))
    T = np.eye(n)
    first = [np.zeros((n, n)) for _ in range(links)]
    second = {(i, j): np.zeros((n, n)) for i in range(links) for j in range(i, links)}
    for i, k, rows, src, (R0, R1, R2) in relative_terms(lay, psi):
        def place(out, R, sign=1.0):
            for a in range(2):
                for b in range(2):
                    out[rows[:, a], src[b]] += sign * R[a, b]

        place(T, R0)
        place(first[i], R1)
        place(first[k], R1, -1.0)
        place(second[(i, i)], R2)
        place(second[(k, k)], R2)
        place(second[(k, i)], R2, -1.0)
    return RelativeOperators(T, tuple(first), second)


def relative_terms(layout, psi):
    """The terms of T = I + Σ_(k<i) (link i's node pairs <- link k's end pair) R(ψ_i - ψ_k) (module docstring,
    *N links*), each as (i, k, link i's node pairs (m, 2), link k's end pair (2,), (R, R', R'') at ψ_i - ψ_k):
    ``psi`` the links' angles, numbers or arrays of samples (then each R is (samples, 2, 2))."""
    pairs = layout.node_pairs()
    for i in range(1, len(pairs)):
        for k in range(i):
            delta = psi[i] - psi[k]
            c, s = np.cos(delta), np.sin(delta)
            yield i, k, pairs[i], pairs[k][-1], tuple(rotation(c, s, d) for d in range(3))


@dataclass(frozen=True, eq=False)
class RelativeFrame:
    """The link-axes data the relative coordinates of an arm need at any relative angles: M_h, K_h, the links'
    rotation generators and the rigid-acceleration patterns — for two links those of
    :class:`~taperarm.model.link_axes.LinkAxesModel` (its Fourier components), for N links the banded pencil of
    :func:`~taperarm.model.link_axes.banded_pencil` and :func:`~taperarm.model.link_axes.rigid_patterns`."""

    arm: ArmModel

    @property
    def links(self) -> int:
        return self.arm.layout.n_links

    @functools.cached_property
    def two_link(self) -> LinkAxesModel | None:
        return link_axes_model(self.arm) if self.links == 2 else None

    @property
    def rayleigh(self) -> tuple[float, float]:
        return self.arm.system.rayleigh_alpha, self.arm.system.rayleigh_beta

    def matrices(self, phi) -> tuple[np.ndarray, np.ndarray]:
        """(M_h, K_h) at the relative angles, dense."""
        if self.two_link is not None:
            return self.two_link.mass(phi), self.two_link.stiffness(phi)
        M, K = link_axes.banded_pencil(self.arm, np.atleast_1d(np.asarray(phi, float)))
        return banded_to_dense(M), banded_to_dense(K)

    @functools.cached_property
    def generators(self) -> tuple[np.ndarray, ...]:
        """J_i, the skew generator of link i's axes on its node translations (link 1 first;
        :func:`taperarm.model.axes.generator`)."""
        return tuple(generator(self.arm.n_dofs, pairs) for pairs in self.arm.layout.node_pairs())

    def translations(self, i: int) -> np.ndarray:
        """E_i = -J_i²: identity on link i's node translations (0-based)."""
        J = self.generators[i]
        return -J @ J

    def rigid(self, phi) -> dict:
        """Load monomial -> the rigid nodal accelerations (link axes) of a unit value of it at φ."""
        load = monomial_names(self.links)[2]
        if self.two_link is not None:
            return dict(zip(load, _rigid_patterns(self.two_link, phi)))
        return dict(zip(load, link_axes.rigid_patterns(self.arm, np.atleast_1d(np.asarray(phi, float)))))

    def transform(self, phi) -> np.ndarray:
        """T(φ): link-axes q = T z (:func:`relative_operators`; for two links :func:`relative_transform`, the same
        matrix)."""
        return relative_operators(self.arm, phi).T

    @functools.cached_property
    def node_rotation(self) -> np.ndarray:
        """J = Σ_i J_i: the 90° rotation of every node's translations, the same matrix in link and global axes
        (it commutes with each node's rotation)."""
        return sum(self.generators)

    def link_stiffnesses(self, phi) -> tuple[np.ndarray, ...]:
        """K_l,h(φ) (n, n) per link, link 1 first: the stiffness of link l's elements (its first element, the
        joint element of links 2..N, included; no joint springs) in link axes, P K_l Pᵀ at the relative angles
        (K_h without the springs is their sum).  Only the joint elements depend on φ."""
        relative = tuple(float(q) for q in np.atleast_1d(np.asarray(phi, float)))
        pose = (0.0, *relative)  # q1 enters no link-axes matrix
        P = link_axes_matrix(self.arm.layout, *np.cumsum(pose))
        link = self.arm.elements.link
        local = self.arm.k_local
        return tuple(P @ self.arm.assemble(np.where((link == i + 1)[:, None, None], local, 0.0), pose) @ P.T
                     for i in range(self.links))

    def relative_matrices(self, phi) -> tuple[np.ndarray, np.ndarray]:
        """(K_z, M_z(φ)) = Tᵀ (K_h, M_h) T."""
        T = self.transform(phi)
        M, K = self.matrices(phi)
        return T.T @ K @ T, T.T @ M @ T


def ritz_basis(arm: ArmModel, phis, modes: int = 3, drop: float = 1e-9, static: bool = False) -> np.ndarray:
    """X (n, r) in relative coordinates: ``modes`` natural modes (all n of an arm with fewer DOFs) at each relative
    angle (two links) or row of relative angles (N links) in ``phis`` (last: the target); with ``static`` also the
    static responses K_z⁻¹ Tᵀ M_h r_m to the rigid-acceleration loads at each φ (:func:`static_responses`)."""
    frame = RelativeFrame(arm)
    if frame.two_link is not None:
        phis = [float(p) for p in phis]
    mats = [frame.relative_matrices(p) for p in phis]
    Kz, Mt = mats[-1]  # K_z is the same at every φ
    modes = min(int(modes), Kz.shape[0])  # an arm of fewer DOFs than modes asked: all of its modes
    V = np.hstack([sla.eigh(Kz, M, subset_by_index=[0, modes - 1])[1] for _, M in mats]
                  + ([static_responses(frame, Kz, p) for p in phis] if static else []))
    V = V / np.sqrt(np.einsum("ni,nm,mi->i", V, Mt, V))  # unit M-norm: the drop test compares directions
    G = V.T @ Mt @ V
    g, U = np.linalg.eigh(G)
    keep = g > drop * g.max()
    W = V @ U[:, keep] / np.sqrt(g[keep])
    _, Z = sla.eigh(W.T @ Kz @ W, W.T @ Mt @ W)
    return W @ Z


def static_responses(frame: RelativeFrame, Kz: np.ndarray, phi) -> np.ndarray:
    """(n, 2N): the static deflections z = K_z⁻¹ T(φ)ᵀ M_h(φ) r_m(φ) under the inertia loads of a unit ω², α of
    each link (two links ω2², α2, ω3², α3) (the rigid patterns of :meth:`RelativeFrame.rigid`) — the load-dependent Ritz vectors (Wilson, Yuan
    and Dickens 1982) that a basis of natural modes lacks: the quasi-static part of the truncated modes (for
    sy1's move FF it is what a basis of 3 or 5 modes misses, 5e-4 of the RMS at k = 4)."""
    T, M, patterns = frame.transform(phi), frame.matrices(phi)[0], list(frame.rigid(phi).values())
    F = T.T @ M @ np.column_stack(patterns)
    return np.linalg.solve(Kz, F)


def _projected_terms(frame: RelativeFrame, X: np.ndarray, phi, sizes: bool = False):
    """Every matrix of the reduced equation at the relative angles φ (the substitution in the module
    docstring, *N links*; for two links, term by term, that of the first paragraphs); with ``sizes`` the pair
    (matrices, the :func:`factor_size` of each: the scale of its round-off, for :func:`pose_components`)."""
    ops = relative_operators(frame.arm, phi)
    T = ops.T @ X
    dT = [D @ X for D in ops.first]
    ddT = {key: D @ X for key, D in ops.second.items()}
    M, K = frame.matrices(phi)
    a, b = frame.rayleigh
    C = a * M + b * K
    J = frame.generators
    MT, CT = T.T @ M, T.T @ C
    n = frame.links
    w, al = rate_names(n)
    spin = [J[i] @ T + dT[i] for i in range(n)]  # T_[i] + J_i T: the rate of link i's axes
    left = {"M": MT, "C": CT, "K": T.T @ K}  # (T X)ᵀ G of the link-axes matrices G
    factors = {"mass": ("M", T), "v:1": ("C", T), "p:1": ("K", T)}  # key -> (G, B): the term is (T X)ᵀ G B
    for i in range(n):
        factors[f"v:{w[i]}"] = ("M", 2 * spin[i])
        factors[f"p:{w[i]}"] = ("C", spin[i])
        factors[f"p:{al[i]}"] = ("M", spin[i])
    for i in range(n):
        factors[f"p:{w[i]}{w[i]}"] = ("M", -frame.translations(i) @ T + 2 * J[i] @ dT[i] + ddT[(i, i)])
    for i in range(n):
        for j in range(i + 1, n):
            factors[f"p:{w[i]}{w[j]}"] = ("M", 2 * (J[i] @ dT[j] + J[j] @ dT[i]) + 2 * ddT[(i, j)])
    for m, r in frame.rigid(phi).items():
        factors[f"f:{m}"] = ("M", -r)
    out = {key: left[G] @ B for key, (G, B) in factors.items()}
    if not sizes:
        return out
    full = {"M": M, "C": C, "K": K}
    return out, {key: factor_size(T, full[G], B) for key, (G, B) in factors.items()}


def _geometric_terms(frame: RelativeFrame, X: np.ndarray, phi, sizes: bool = False):
    """(T X)ᵀ K_G,m(φ) (T X) per load monomial m ("p:m"): the projected geometric stiffness of a unit ω_i², α_i
    (link axes, :func:`taperarm.model.geometric.link_axes_geometric_stiffness_at`); with ``sizes`` also the
    :func:`factor_size` of each (:func:`_projected_terms`)."""
    # imported here: the unstiffened reduced model does not touch the geometric stiffness
    from taperarm.model.geometric import link_axes_geometric_stiffness_at

    T = frame.transform(phi) @ X
    relative = np.atleast_1d(np.asarray(phi, float))
    KG = {f"p:{m}": link_axes_geometric_stiffness_at(frame.arm, relative, *rates)
          for m, rates in geometric_units(frame.links).items()}
    out = {key: T.T @ G @ T for key, G in KG.items()}
    return (out, {key: factor_size(T, G, T) for key, G in KG.items()}) if sizes else out


def _strain_rate_terms(frame: RelativeFrame, X: np.ndarray, phi, sizes: bool = False):
    """-β (T X)ᵀ K_l,h(φ) J (T X) per link rate ω_l ("p:w2", ...): the projected K_D of the strain-rate damping
    (module docstring), link l's element stiffness in link axes (:meth:`RelativeFrame.link_stiffnesses`); with
    ``sizes`` also the :func:`factor_size` of each (:func:`_projected_terms`)."""
    T = frame.transform(phi) @ X
    JT = frame.node_rotation @ T
    beta = frame.rayleigh[1]
    w = rate_names(frame.links)[0]
    Kl = {f"p:{w[i]}": K for i, K in enumerate(frame.link_stiffnesses(phi))}
    out = {key: -beta * (T.T @ K @ JT) for key, K in Kl.items()}
    return (out, {key: abs(beta) * factor_size(T, K, JT) for key, K in Kl.items()}) if sizes else out


def _rigid_patterns(lax: LinkAxesModel, phi: float):
    """Rigid nodal accelerations (link axes) per unit ω2², α2, ω3², α3 at φ (the order of :data:`LOAD`) of a
    two-link arm: the rigid-acceleration coefficients of :mod:`taperarm.model.link_axes` are linear in those
    four."""
    return [lax.patterns.T @ rigid_coefficients(phi, *unit) for unit in np.eye(4)]


def reduce(arm: ArmModel, phi_start, phi_target, modes: int = 3, poses: int = 3,
           stiffening: bool = True, static: bool = False, strain_rate: bool = False) -> ReducedModel:
    """Reduced model for a move from the relative angle ``phi_start`` to ``phi_target`` (rad; θ3 of a two-link
    arm, or the sequences q2..qN of N links): ``modes`` modes at each of ``poses`` equispaced relative poses from
    the start to the target (1: the target alone), with ``static`` also the static responses to the rigid loads
    at those poses (:func:`static_responses`).  ``stiffening`` (default True, as the full model's default;
    False: the thesis formulation's physics): with the projected geometric stiffness of the rigid motion
    (module docstring; the basis is the same).  ``strain_rate`` (default False: the thesis's C u̇): with the
    projected K_D of the strain-rate damping in the η term of each link rate (module docstring).  An arm of more
    DOFs than the cap ``REDUCED_DOFS`` (dense eigen solves, O(n³)) is refused before any work."""
    check_cap("REDUCED_DOFS", arm.n_dofs, f"DOFs of the arm reduced to a Ritz basis ({arm.system.name})")
    frame = RelativeFrame(arm)
    links = frame.links
    if links == 2:
        phi_start, phi_target = float(phi_start), float(phi_target)
    else:
        phi_start, phi_target = (np.asarray(p, float).reshape(links - 1) for p in (phi_start, phi_target))
    phis = np.linspace(phi_start, phi_target, poses) if poses > 1 else np.array([phi_target])
    X = ritz_basis(arm, list(phis), modes, static=static)
    frequencies = frequencies_of(links)
    if links == 2:
        def components(terms):
            return fourier_components(lambda p: terms(frame, X, p))
    else:  # with the factors' sizes: a term that cancels to near zero is fitted to round-off, not refused
        def components(terms):
            return pose_components(lambda p: terms(frame, X, p, sizes=True), frequencies, links - 1)
    parts = components(_projected_terms)
    velocity, position, load = monomial_names(links)
    position = {m: parts[f"p:{m}"] for m in position}
    if stiffening:
        geo = components(_geometric_terms)
        position = {m: A + geo[f"p:{m}"] if f"p:{m}" in geo else A for m, A in position.items()}
    if strain_rate:
        kd = components(_strain_rate_terms)
        position = {m: A + kd[f"p:{m}"] if f"p:{m}" in kd else A for m, A in position.items()}
    target = float(phi_target) if links == 2 else np.array(phi_target)
    return ReducedModel(X, parts["mass"], {m: parts[f"v:{m}"] for m in velocity}, position,
                        {m: parts[f"f:{m}"] for m in load}, target, bool(stiffening), frequencies, links,
                        bool(strain_rate))


def with_frequencies_scaled(red: ReducedModel, factor: float) -> ReducedModel:
    """The same reduced model with every natural frequency times ``factor``: Kr (the η term ``position['1']``)
    times factor²; mass, gyroscopic terms, damping, loads and the geometric stiffness (if any: it comes from the
    inertia, not from E) unchanged (for robust profiles: the model's frequencies known to ±δ)."""
    return dataclasses.replace(red, position=dict(red.position, **{"1": red.position["1"] * factor**2}))


#: the joint values the two-link reduced equation's coefficients depend on, in this order: the relative angle φ
#: (θ3) and the links' absolute rates and accelerations ω2, α2, ω3, α3 (N links: :func:`kinematics_names`)
KINEMATICS = kinematics_names(2)


def link_monomial_rates(omegas, alphas) -> dict:
    """∂m/∂(ω2, α2, ω3, α3, ...) of every monomial of :func:`link_monomials` (numpy arrays: (2N, …), the rates
    of link 1 first, each link's ω before its α)."""
    n = len(omegas)
    values = np.broadcast_arrays(*(np.asarray(v, float) for v in (*omegas, *alphas)))
    om = values[:n]
    zero, one = np.zeros_like(om[0]), np.ones_like(om[0])
    w, a = rate_names(n)

    def rows(entries):  # {rate index: value} -> (2N, …)
        return np.stack([entries.get(q, zero) for q in range(2 * n)])

    out = {"1": rows({})}
    for i in range(n):
        out[w[i]] = rows({2 * i: one})
        out[a[i]] = rows({2 * i + 1: one})
    for i in range(n):
        out[w[i] + w[i]] = rows({2 * i: 2 * om[i]})
        for j in range(i + 1, n):
            out[w[i] + w[j]] = rows({2 * i: om[j], 2 * j: om[i]})
    return out


def monomial_rates(w2, a2, w3, a3) -> dict:
    """∂m/∂(ω2, α2, ω3, α3) of every monomial of :func:`monomials` (numpy arrays: (4, …))."""
    return link_monomial_rates((w2, w3), (a2, a3))


@dataclass(frozen=True, eq=False)
class PointTerms:
    """The reduced equation Mr η̈ + Dv η̇ + S η = F at P points (one joint state each), and with
    ``derivatives`` the same four terms' derivatives in the joint values (:attr:`ReducedModel.kinematics`: an axis
    of 5 after P for two links, 3N - 1 for N)."""

    mass: np.ndarray  #: (P, r, r) Mr(φ)
    damping: np.ndarray  #: (P, r, r) Dv = Σ_m m D_m(φ): Rayleigh damping and gyroscopic terms
    stiffness: np.ndarray  #: (P, r, r) S = Σ_m m S_m(φ)
    load: np.ndarray  #: (P, r) F = Σ_m m F_m(φ)


def _significant(X: np.ndarray) -> np.ndarray:
    """X (2H+1, …) with the round-off components (<= 1e-13 of the largest) zeroed: :func:`combine`'s rule."""
    keep = np.abs(X).reshape(len(X), -1).max(axis=1) > 1e-13 * np.abs(X).max()
    return X * keep.reshape((-1,) + (1,) * (X.ndim - 1))


@functools.lru_cache(maxsize=32)
def _stacked(red: ReducedModel) -> list:
    """Per term of :class:`PointTerms`: (monomial names, their Fourier components (2H+1, monomials·size))."""
    out = []
    for terms in ({"1": red.mass}, red.velocity, red.position, red.load):
        names = list(terms)
        X = np.stack([_significant(terms[m]) for m in names], axis=1)  # (2H+1, monomials, …)
        out.append((names, X.reshape(X.shape[0], -1), X.shape[2:]))
    return out


def terms_at(red: ReducedModel, phi, w2, a2, w3, a3, derivatives: bool = False):
    """The :class:`PointTerms` of a two-link reduced model at P points (arrays (P,) of φ and the links' absolute
    rates and accelerations): :func:`terms_at_joints` of the rows (φ, ω2, α2, ω3, α3)."""
    phi = np.atleast_1d(np.asarray(phi, float))
    rows = [phi] + [np.broadcast_to(np.asarray(v, float), phi.shape) for v in (w2, a2, w3, a3)]
    return terms_at_joints(red, rows, derivatives)


def terms_at_joints(red: ReducedModel, kin, derivatives: bool = False):
    """The :class:`PointTerms` at P points, ``kin`` the rows (P,) of the joint values :attr:`ReducedModel.kinematics`
    (the relative angles, then each link's absolute rate and acceleration), every matrix Σ_m m Σ_b basis_b(φ) X_m,b
    of its exact Fourier components (:func:`basis_values`); with ``derivatives`` also the :class:`PointTerms` of
    their derivatives in those joint values (shapes (P, K, …), K of them): in the angles through the basis, in the
    rates through the monomials (:func:`link_monomial_rates`)."""
    n = red.links
    angles = np.stack([np.atleast_1d(np.asarray(v, float)) for v in kin[:n - 1]]) if n > 1 else None
    rates = [np.atleast_1d(np.asarray(v, float)) for v in kin[n - 1:]]
    P = rates[0].size
    omegas, alphas = rates[0::2], rates[1::2]
    F = np.asarray(red.frequencies, float).reshape(len(red.frequencies), n - 1)
    if n - 1 == 1:
        phase = F[:, 0][None, :] * angles[0][:, None]
    elif n > 1:
        phase = angles.T @ F.T
    else:
        phase = np.zeros((P, 0))
    c, s = np.cos(phase), np.sin(phase)
    B = np.concatenate([np.ones((P, 1)), np.stack([c, s], axis=2).reshape(P, -1)], axis=1)
    mono = {m: np.broadcast_to(np.asarray(v, float), (P,)) for m, v in link_monomials(omegas, alphas).items()}
    if derivatives:
        dB = [np.concatenate([np.zeros((P, 1)), np.stack([-F[:, j] * s, F[:, j] * c], axis=2).reshape(P, -1)],
                             axis=1) for j in range(n - 1)]
        slopes_of_rates = link_monomial_rates(omegas, alphas)
    K = n - 1 + 2 * n
    values, slopes = [], []
    for names, X, shape in _stacked(red):
        nm = len(names)
        vals = (B @ X).reshape(P, nm, -1)  # every monomial's matrix at every point
        mm = np.stack([mono[m] for m in names], axis=1)[:, None, :]  # (P, 1, monomials)
        values.append((mm @ vals).reshape((P,) + shape))
        if derivatives:
            d_phi = [mm @ (d @ X).reshape(P, nm, -1) for d in dB]  # (P, 1, size) per angle
            dr = np.stack([np.broadcast_to(slopes_of_rates[m], (2 * n, P)) for m in names], axis=2).transpose(1, 0, 2)
            slopes.append(np.concatenate([*d_phi, dr @ vals], axis=1).reshape((P, K) + shape))
    value = PointTerms(*values)
    return (value, PointTerms(*slopes)) if derivatives else value


def residual_force(red: ReducedModel, phi, w2, a2, w3, a3, eta, etad, etadd):
    """The reduced equation's residual Mr η̈ + Dv η̇ + S η - F (zero along solutions) at the relative angle
    ``phi`` (θ3), the links' absolute rates and accelerations (w2, a2, w3, a3) and the reduced state."""
    t = terms_at(red, phi, w2, a2, w3, a3)
    return t.mass[0] @ etadd + t.damping[0] @ etad + t.stiffness[0] @ eta - t.load[0]


def terminal_energy(red: ReducedModel, eta, etad):
    """½ η̇ᵀ Mr η̇ + ½ ηᵀ Kr η at the target pose (links at rest: the full model's elastic energy)."""
    M, K = red.target_mass, red.stiffness
    return 0.5 * etad @ M @ etad + 0.5 * eta @ K @ eta
