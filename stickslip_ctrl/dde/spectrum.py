"""Characteristic roots, spectral abscissa and its gradients for a :class:`LinearDDE`.

The roots of ``det Delta(s) = 0``, ``Delta(s) = s I - A0 - sum_k A_k exp(-s tau_k)``,
are approximated by the eigenvalues of a Chebyshev collocation of the
infinitesimal generator of the solution semigroup (Breda, Maset & Vermiglio,
SIAM J. Sci. Comput. 27, 2005; DDE-BIFTOOL's ``dde_stst_eig_cheb``), then each
is refined by Newton's method on the bordered system
``[Delta(s) v; c^H v - 1] = 0`` and kept only if the relative residual
``sigma_min(Delta(s)) / (|s| + ||A0||_F + sum_k ||A_k||_F |exp(-s tau_k)|)`` is below
``tol``. The number of collocation nodes grows until the requested roots stop
changing. Roots far up the imaginary axis come from collocations of the frequency-shifted
equation (``_Prepared.shifted_eigenvalues``), in windows.

Only the history of ``z = V^T x`` is collocated, where the columns of ``V`` span
the row spaces of the delayed matrices: a rank-``r`` delay term needs ``r``
history components instead of ``d``, which makes the design model of the
paper (one delayed entry) a ``(4 + N)``-sized eigenvalue problem.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from .._checks import check_count, check_real
from ..errors import ArgumentError, ArgumentTypeError, NumericalError
from . import _newton, counting
from .chebyshev import barycentric_row, differentiation_matrix
from .system import LinearDDE

__all__ = [
    "CharacteristicRoots",
    "SpectrumConvergenceError",
    "AbscissaGradient",
    "characteristic_roots",
    "spectral_abscissa",
    "state_feedback_abscissa",
    "observer_abscissa",
]

_DEFAULT_INITIAL_NODES = 12
_NODE_GROWTH = 1.5
_MAX_GROWTH = 4.0  # largest jump in degree when aiming at a counted number of roots
_NEWTON_MAX_ITER = 30
# A Newton iterate whose step shrinks by less than this factor is converging linearly: it sits on
# a cluster (a near-multiple root). Once such a step is below _STAGNATION_STEP (relative), more
# iterations only creep: the root is as resolved as one member of a cluster can be.
_LINEAR_RATE = 0.3
_STAGNATION_STEP = 1e-11
# A Newton iterate that moves farther than this (relative) from its collocation eigenvalue
# is abandoned: the eigenvalue was spurious, or the root it found belongs to another one.
_NEWTON_REACH = 0.25
# A selected root counts as resolved once its collocation eigenvalue lies this close
# (relative) to the Newton-refined root: the collocation has stopped moving it.
_MOVE_TOL = 1e-6
# A refined root with a relative residual below this is exact to rounding.
_EXACT_RESIDUAL = 1e-13
# Refined roots closer than this (relative) are one root, counted with multiplicity.
_MERGE_TOL = 1e-6
# Roots this close (relative) form a cluster: a near-multiple root, which Newton resolves only to
# about sqrt(tol) one by one while the cluster's mean is as accurate as a simple root.
_CLUSTER_RADIUS = 1e-4
# Points on the circle around a cluster for its contour moments (the trapezoidal rule converges
# geometrically, with ratio sqrt(cluster size / distance to the nearest other root)); a moment of
# order zero farther than _COUNT_SLACK from an integer means a root sits too close to the circle.
_CLUSTER_POINTS = 32
_COUNT_SLACK = 1e-3
# Frequency windows. When the counted region holds many roots at high frequencies, a plain
# collocation must grow until its reach covers them all, and its eigenproblem's cost grows like
# the cube of its size. Past _PLAIN_SIZE_LIMIT rows the missing roots are found instead from the
# frequency-shifted equation (_Prepared.shifted_eigenvalues), in windows of about
# _WINDOW_MATRIX_SIZE rows stacked up the imaginary axis: several small eigenproblems in place of
# one large one. A plain collocation at degree N resolves the roots with |Im s| up to about
# 1.9 N / tau_max, a shifted one those within about 1.55 N / tau_max of its centre (both measured
# on the random systems of benchmarks/spectrum.py); a window trusts _WINDOW_REACH N / tau_max either
# side. After _EMPTY_WINDOWS windows in a row without a new root the search stops, and the plain
# collocation grows instead: the count, not the windows, decides when the roots are complete.
_PLAIN_SIZE_LIMIT = 128
_WINDOW_MATRIX_SIZE = 72
_WINDOW_REACH = 1.2
_EMPTY_WINDOWS = 3
# The windows start where the plain collocation's eigenvalues lie farther than this (relative) from
# their refined roots: past that its errors grow quickly, and a root near the left edge is missed.
_WINDOW_START_ERROR = 1e-4
# A window also refines its eigenvalues up to this far (relative) left of the region's edge, and
# those up to this many reaches from its centre (the next window starts two reaches up).
_WINDOW_EDGE_SLACK = 1e-2
_WINDOW_OVERLAP = 1.15
# For a count= query the argument principle counts the roots right of an edge this far (relative)
# left of the leftmost root returned, or halfway to the next root if that is nearer.
_EDGE_GAP = 1e-2


class SpectrumConvergenceError(NumericalError):
    """The collocation did not converge within ``max_nodes``; ``.partial`` holds the last result."""

    def __init__(self, message: str, partial: CharacteristicRoots | None):
        super().__init__(message)
        self.partial = partial


@dataclass(frozen=True)
class CharacteristicRoots:
    """Characteristic roots of a linear DDE, rightmost first.

    Attributes
    ----------
    roots : complex array
        Newton-refined roots, sorted by decreasing real part (then decreasing imaginary part).
    residuals : float array
        Relative residual of each root (see the module docstring).
    multiplicities : int array
        How many collocation eigenvalues refined onto each root (the algebraic
        multiplicity for a well-resolved root).
    nodes : int
        Chebyshev degree ``N`` of the final collocation (``N + 1`` nodes; 0 for an ODE).
    discarded : complex array
        Collocation eigenvalues that were not confirmed as roots (Newton did not converge to
        a small residual near them): spurious eigenvalues of the discretisation.
    right_vectors, left_vectors : complex arrays, shape (len(roots), d)
        Unit null vectors: ``Delta(s) v = 0`` and ``w^H Delta(s) = 0``.
    collocation_errors : float array
        Relative distance from each root to its collocation eigenvalue before refinement:
        how far the discretisation was from converged for that root.
    resolved : bool array
        True where Newton converged quadratically or the root was resolved from its cluster's
        contour moments; False where Newton stopped on rounding noise (an ill-conditioned root:
        accurate only to about its residual times its condition number).
    count_certificate : RootCount or None
        The independent count that certifies the roots complete (``complete=True``): how many roots
        lie right of its ``real_min``, found by the argument principle. ``None`` when not counted.
    frequency_windows : int
        How many collocations of the frequency-shifted equation completed the roots at high
        frequencies (0: the plain collocation of degree ``nodes`` found them all).
    """

    roots: np.ndarray
    residuals: np.ndarray
    multiplicities: np.ndarray
    nodes: int
    discarded: np.ndarray
    right_vectors: np.ndarray
    left_vectors: np.ndarray
    collocation_errors: np.ndarray
    resolved: np.ndarray
    count_certificate: counting.RootCount | None = None
    frequency_windows: int = 0

    @property
    def abscissa(self) -> float:
        """Real part of the rightmost root."""
        return float(self.roots[0].real)


#: the fields of :class:`CharacteristicRoots` with one entry per root
_ROOT_FIELDS = ("roots", "residuals", "multiplicities", "right_vectors", "left_vectors", "collocation_errors",
                "resolved")


@dataclass(frozen=True)
class AbscissaGradient:
    """Spectral abscissa of a closed loop and its gradient with respect to the gain.

    ``gradient[i, j]`` is ``d abscissa / d gain[i, j]``, valid where the rightmost root
    (or conjugate pair) is simple; ``root`` is that root (the one with ``Im >= 0``).
    """

    abscissa: float
    gradient: np.ndarray
    root: complex
    nodes: int


class _DelayPart:
    """What depends on the delayed terms only: shared by all systems with the same delays."""

    def __init__(self, delays, d: int):
        terms = [(Ak, tau) for Ak, tau in delays if tau > 0.0 and np.any(Ak)]
        self.instant = sum((Ak for Ak, tau in delays if tau == 0.0), np.zeros((d, d)))
        self.terms = terms
        self.taus = np.array([tau for _, tau in terms])
        self.mats = np.array([Ak for Ak, _ in terms]) if terms else np.zeros((0, d, d))
        self.tau_max = float(self.taus.max()) if terms else 0.0
        self.norms = np.array([np.linalg.norm(Ak) for Ak, _ in terms])  # Frobenius >= 2-norm
        self.magnitude = sum((np.abs(Ak) for Ak, _ in terms), np.zeros((d, d)))
        if terms:
            _, sv, vh = np.linalg.svd(np.vstack([Ak for Ak, _ in terms]))
            rank = int(np.sum(sv > sv[0] * d * np.finfo(float).eps * 10))
            self.V = vh[:rank].T  # d x r, orthonormal, spans the row spaces of all A_k
        else:
            self.V = np.zeros((d, 0))
        self._blocks: dict[int, tuple] = {}
        self._term_blocks: dict[int, list] = {}
        self._history_rows: dict[int, np.ndarray] = {}

    def blocks(self, N: int):
        """The A0-independent parts of the collocation matrix at degree N (cached)."""
        if N not in self._blocks:
            d, r = self.V.shape
            corner, top_right = np.zeros((d, d)), np.zeros((d, r * N))
            for term_corner, term_top_right in self.term_blocks(N):
                corner += term_corner
                top_right += term_top_right
            self._blocks[N] = (corner, top_right, self.history_rows(N))
        return self._blocks[N]

    def term_blocks(self, N: int) -> list[tuple[np.ndarray, np.ndarray]]:
        """Each delayed term's (corner, top-right) contribution to the first block row at degree N:
        ``A_k x(-tau_k)`` interpolated from the nodes (the value at ``theta_0 = 0`` is ``x``). Cached."""
        if N not in self._term_blocks:
            V = self.V
            out = []
            for Ak, tau in self.terms:
                ell = barycentric_row(N, -self.tau_max, 0.0, -tau)
                U = Ak @ V  # d x r
                out.append((ell[0] * (U @ V.T), np.kron(ell[1:], U)))
            self._term_blocks[N] = out
        return self._term_blocks[N]

    def history_rows(self, N: int) -> np.ndarray:
        """The block rows ``z'(theta_j) = (D z)(theta_j)``, j = 1..N, of the collocation matrix. Cached."""
        if N not in self._history_rows:
            r = self.V.shape[1]
            D = differentiation_matrix(N, -self.tau_max, 0.0)
            self._history_rows[N] = np.hstack([np.kron(D[1:, :1], self.V.T), np.kron(D[1:, 1:], np.eye(r))])
        return self._history_rows[N]


_DELAY_PARTS: dict = {}
_DELAY_PARTS_KEPT = 32


def _delay_part(sys: LinearDDE) -> _DelayPart:
    """The delayed terms' part, shared by every system with the same delayed terms (an optimiser's
    closed loops differ only in ``A0``): cached on the system and in a small module-level table."""
    part = sys._cache.get("delay_part")
    if part is None:
        key = (sys.dimension, tuple((tau, Ak.tobytes()) for Ak, tau in sys.delays))
        part = _DELAY_PARTS.get(key)
        if part is None:
            if len(_DELAY_PARTS) >= _DELAY_PARTS_KEPT:
                _DELAY_PARTS.pop(next(iter(_DELAY_PARTS)))
            part = _DELAY_PARTS[key] = _DelayPart(sys.delays, sys.dimension)
        sys._cache["delay_part"] = part
    return part


def _among(values: np.ndarray, pool: np.ndarray) -> np.ndarray:
    """``np.isin`` for the few complex values here, without its overhead."""
    return np.any(values[:, None] == pool[None, :], axis=1) if pool.size else np.zeros(values.size, bool)


class _Prepared:
    """A LinearDDE split into what the collocation and the Newton step need."""

    def __init__(self, sys: LinearDDE):
        part = _delay_part(sys)
        self.part = part
        self.d = sys.dimension
        self.A0 = A0 = sys.A0 + part.instant
        self.terms, self.taus, self.mats = part.terms, part.taus, part.mats
        self.tau_max, self.norms, self.V = part.tau_max, part.norms, part.V
        self.norm_A0 = float(np.linalg.norm(A0))

    @functools.cached_property
    def _balanced_norms(self) -> tuple[float, np.ndarray]:
        """Frobenius norms of A0 and of each A_k in a diagonally balanced basis.

        The root bounds hold in any basis (a similarity leaves the roots unchanged); balancing
        makes them much tighter.
        """
        scaling = _newton.balancing_scaling(np.abs(self.A0) + self.part.magnitude)
        T, Tinv = scaling[None, :], 1.0 / scaling[:, None]
        return (float(np.linalg.norm(Tinv * self.A0 * T)),
                np.array([np.linalg.norm(Tinv * Ak * T) for Ak, _ in self.terms]))

    # ---- collocation -------------------------------------------------------------------
    def generator(self, N: int) -> np.ndarray:
        """Collocation matrix of the generator on the state (x, z(theta_1..theta_N))."""
        corner, top_right, bottom = self.part.blocks(N)
        return np.vstack([np.hstack([self.A0 + corner, top_right]), bottom])

    def collocation_size(self, N: int) -> int:
        """Rows of the collocation matrix at degree N."""
        return self.d + self.V.shape[1] * N

    def eigenvalues(self, N: int) -> tuple[np.ndarray, float]:
        """Collocation eigenvalues and the 1-norm of the collocation matrix."""
        M = self.generator(N) if self.terms else self.A0
        return np.linalg.eigvals(M), float(np.abs(M).sum(axis=0).max())

    def shifted_eigenvalues(self, N: int, omega: float) -> np.ndarray:
        """Collocation eigenvalues, at degree N, of the frequency-shifted equation, shifted back.

        With ``x(t) = exp(i omega t) y(t)``, ``y' = (A0 - i omega I) y + sum_k A_k exp(-i omega tau_k)
        y(t - tau_k)``, whose roots are ``s - i omega``: its collocation resolves the roots near
        ``Im s = omega`` as the plain one resolves those near the real axis, with a complex matrix
        no larger than the plain one at the same degree.
        """
        d = self.d
        corner = (self.A0 - 1j * omega * np.eye(d)).astype(complex)
        top_right = np.zeros((d, self.V.shape[1] * N), complex)
        for (term_corner, term_top_right), tau in zip(self.part.term_blocks(N), self.taus, strict=True):
            phase = np.exp(-1j * omega * tau)
            corner += phase * term_corner
            top_right += phase * term_top_right
        M = np.vstack([np.hstack([corner, top_right]), self.part.history_rows(N)])
        return np.linalg.eigvals(M) + 1j * omega

    # ---- refinement (compiled in ._newton) -------------------------------------------------
    def scale(self, s: np.ndarray) -> np.ndarray:
        scale = np.abs(s) + self.norm_A0
        if self.terms:
            scale = scale + np.exp(np.minimum(-np.outer(s.real, self.taus), 600.0)) @ self.norms
        return scale

    def refine(self, s0: np.ndarray):
        """Newton on the bordered system from each ``s0``; returns (s, residual, v, w, status).

        ``status`` holds the codes of :mod:`._newton`. A root whose iterate diverged (left its ball,
        or met a singular bordered system) gets an infinite residual; one that stagnated on a
        cluster or hit the iteration cap keeps its residual, which decides whether it is kept.
        """
        starts = np.ascontiguousarray(s0, dtype=complex)
        s, status, smallest, v, w = _newton.refine(
            starts, self.A0, self.mats, self.taus, _NEWTON_MAX_ITER, _LINEAR_RATE, _STAGNATION_STEP,
            _NEWTON_REACH)
        residual = self._relative(s, smallest)
        residual[status == _newton.DIVERGED] = np.inf
        return s, residual, v, w, status

    def vectors(self, s: np.ndarray):
        """(relative residual, right and left unit null vectors) at given points."""
        s = np.ascontiguousarray(s, dtype=complex)
        smallest, v, w = _newton.null_vectors(s, self.A0, self.mats, self.taus)
        return self._relative(s, smallest), v, w

    def _relative(self, s: np.ndarray, smallest: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            residual = smallest / self.scale(s)
        return np.where(np.isfinite(residual), residual, np.inf)

    def log_derivative(self, s: np.ndarray) -> np.ndarray:
        """``d/ds log det Delta(s) = trace(Delta(s)^-1 Delta'(s))`` at each point of ``s``."""
        return _newton.log_derivatives(np.ascontiguousarray(s, dtype=complex), self.A0, self.mats, self.taus)

    def modulus_bound(self, real_min: float) -> float:
        """Every root with ``Re s >= real_min`` has ``|s|`` at most this (from ``Delta(s) v = 0``)."""
        bound, norms = self._balanced_norms
        if self.terms:
            with np.errstate(over="ignore"):
                bound += float(np.exp(-real_min * self.taus) @ norms)
        return bound



def _just_left_of(edge: float) -> float:
    """``edge`` less a rounding slack: collocation eigenvalues right of this are refined for a region
    whose left edge is ``edge`` (a root on the edge may have its eigenvalue just left of it)."""
    return edge - 1e-6 * (1.0 + abs(edge))


def _candidates(eigs: np.ndarray, real_min: float | None, count: int | None) -> np.ndarray:
    """The collocation eigenvalues worth refining for the requested selection."""
    eigs = eigs[np.argsort(-eigs.real, kind="stable")]
    if real_min is not None:
        window = eigs[eigs.real >= _just_left_of(real_min)]
        if count is None:
            return window
        eigs = window
    return eigs[: count + 4]


def _circle_weights(prep: _Prepared, center: complex, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit-circle nodes ``w_j`` and trapezoidal weights of ``(1 / 2 pi i) \\oint f h ds`` on
    ``|s - center| = radius`` (``h`` the log-derivative of det Delta): the integral is ``sum_j f_j weights_j``."""
    w = np.exp(2j * np.pi * (np.arange(_CLUSTER_POINTS) + 0.5) / _CLUSTER_POINTS)
    with np.errstate(all="ignore"):
        weights = prep.log_derivative(center + radius * w) * radius * w / _CLUSTER_POINTS
    return w, weights


def _moment_roots(prep: _Prepared, center: complex, radius: float, expected: int) -> np.ndarray | None:
    """The roots inside ``|s - center| = radius`` from contour moments, or None if not ``expected`` many.

    With ``h = (det Delta)'/det Delta`` the power sums of ``w_i = (s_i - center) / radius`` over
    the roots inside are ``(1 / 2 pi i) \\oint w^p h ds`` (the argument principle; Delves & Lyness,
    Math. Comp. 21, 1967), computed by the trapezoidal rule; Newton's identities turn them into a
    polynomial whose roots are the ``w_i``. This resolves a near-multiple root (where Newton
    converges only linearly and each member to about the square root of the rounding level)
    to nearly full precision, and an exact multiple root with its multiplicity.
    """
    w, weights = _circle_weights(prep, center, radius)
    if not np.all(np.isfinite(weights)):
        return None
    sums = [np.sum(weights * w**p) for p in range(expected + 1)]
    if abs(sums[0] - expected) > _COUNT_SLACK:
        return None
    elementary = [1.0 + 0j]
    for m in range(1, expected + 1):  # Newton's identities
        elementary.append(sum((-1) ** (i - 1) * elementary[m - i] * sums[i] for i in range(1, m + 1)) / m)
    coefficients = [(-1) ** m * e for m, e in enumerate(elementary)]
    roots = center + radius * np.roots(coefficients)
    if center.imag == 0.0:  # a cluster on the real axis of a real system: exactly conjugate-symmetric
        roots = _conjugate_symmetric(roots)
    return roots


def _conjugate_symmetric(roots: np.ndarray) -> np.ndarray:
    """``roots`` made closed under conjugation: nearly real ones real, the others as exact pairs.

    The moment polynomial's roots come in conjugate pairs up to rounding, and an odd number of them
    is real; the real ones are paired with themselves, the others upper with lower by real part.
    """
    n = roots.size
    order = np.argsort(np.abs(roots.imag))
    real = order[: n % 2] if n % 2 else order[:0]
    rest = order[n % 2:]
    # among the rest, a pair whose imaginary parts are both rounding-small is a real pair
    tiny = 1e-10 * (1.0 + np.abs(roots[rest]))
    real = np.concatenate([real, rest[np.abs(roots[rest].imag) <= tiny]])
    complex_ = rest[np.abs(roots[rest].imag) > tiny]
    upper = complex_[roots[complex_].imag > 0]
    lower = complex_[roots[complex_].imag < 0]
    if upper.size != lower.size:  # not conjugate-symmetric even roughly: leave it
        return roots
    upper = upper[np.argsort(roots[upper].real)]
    lower = lower[np.argsort(roots[lower].real)]
    pairs = 0.5 * (roots[upper] + roots[lower].conj())
    return np.concatenate([roots[real].real + 0j, pairs, pairs.conj()])


def _checked_multiples(prep: _Prepared, result: CharacteristicRoots) -> CharacteristicRoots:
    """Merged roots (multiplicity > 1) checked by the argument principle on circles around them.

    Several collocation eigenvalues can refine onto one point of a near-multiple root: onto one
    member (whose partner is then counted twice), or, from real starts, onto the real centre of a
    close complex pair (where ``det Delta`` is tiny but not zero). The number of roots inside a
    circle of radius ten times the merge tolerance (at most half the distance to the nearest other
    root) is the true multiplicity; if it is zero, the point is no root, and the circle is widened
    (tenfold, up to a hundred times the cluster radius) until
    it holds the merged number of roots, which its contour moments then resolve.
    """
    roots, mult = list(result.roots), list(result.multiplicities)
    changed = False
    for i in np.flatnonzero(result.multiplicities > 1):
        others = np.abs(np.delete(result.roots, i) - result.roots[i])
        limit = _CLUSTER_RADIUS * (1.0 + abs(result.roots[i]))
        start = 10.0 * _MERGE_TOL * (1.0 + abs(result.roots[i]))  # ten times the merge tolerance
        radius = min(start, 0.5 * float(others.min())) if others.size else start
        counted = _count_inside(prep, result.roots[i], radius)
        if counted is not None and 1 <= counted < mult[i]:
            mult[i], changed = counted, True
        elif counted == 0:
            while counted == 0 and radius < limit * 100.0:
                radius *= 10.0
                counted = _count_inside(prep, result.roots[i], radius)
            split = _moment_roots(prep, complex(result.roots[i]), radius, mult[i]) if counted == mult[i] else None
            if split is not None:
                roots[i], mult[i], changed = list(split), [1] * len(split), True
    if not changed:
        return result
    return _replace_roots(prep, result, roots, mult)


def _count_inside(prep: _Prepared, center: complex, radius: float) -> int | None:
    """Roots inside ``|s - center| = radius`` (argument principle, trapezoidal rule), or None if unclear."""
    inside = complex(np.sum(_circle_weights(prep, center, radius)[1]))
    counted = round(inside.real) if np.isfinite(inside) else None
    return counted if counted is not None and abs(inside - counted) <= 10 * _COUNT_SLACK else None


def _replace_roots(prep: _Prepared, result: CharacteristicRoots, roots: list, mult: list) -> CharacteristicRoots:
    """``result`` with entries replaced (an entry may have become a list of roots), re-sorted."""
    s, m, error = [], [], []
    for entry, k, e in zip(roots, mult, result.collocation_errors, strict=True):
        entries = entry if isinstance(entry, list) else [entry]
        counts = k if isinstance(k, list) else [k]
        s += entries
        m += counts
        error += [e] * len(entries)
    s = np.array(s, dtype=complex)
    order = np.lexsort((-s.imag, -s.real))
    residuals, v, w = prep.vectors(s[order])
    resolved = np.ones(s.size, bool)
    return dataclasses.replace(result, roots=s[order], residuals=residuals, multiplicities=np.array(m)[order],
                               right_vectors=v, left_vectors=w, collocation_errors=np.array(error)[order],
                               resolved=resolved)


def _refine_clusters(prep: _Prepared, eigs: np.ndarray, s: np.ndarray, status: np.ndarray,
                     collocation: np.ndarray) -> np.ndarray:
    """Replace the Newton values of roots that converged only linearly by their cluster's moment roots.

    ``eigs`` are the refined collocation eigenvalues (closed under conjugation, conjugates exact),
    ``s`` and ``status`` their Newton results, ``collocation`` every collocation eigenvalue (to keep
    the circle clear of other roots). Returns the indices whose roots were replaced.
    """
    slow = np.flatnonzero(((status == _newton.STAGNATED) | (status == _newton.UNFINISHED)) & (eigs.imag >= 0.0))
    if slow.size == 0:
        return slow
    done = np.zeros(eigs.size, bool)
    replaced = np.zeros(eigs.size, bool)
    for i in slow:
        if done[i]:
            continue
        # collocation eigenvalues of a cluster carry errors near the square root of the collocation
        # error; their Newton values lie closer together
        # (and on an ill-conditioned cluster Newton stops wherever rounding noise leaves it): how far
        # Newton moved the eigenvalue measures how far the members may lie apart
        reach = _CLUSTER_RADIUS * (1.0 + abs(eigs[i])) + 4.0 * abs(s[i] - eigs[i])
        near = (np.abs(eigs - eigs[i]) <= reach) | (np.abs(s - s[i]) <= reach)
        if np.count_nonzero(near) < 2:  # an isolated root: Newton's value is as good as it gets
            continue
        near |= _among(eigs, eigs[near].conj())  # a cluster on the real axis holds its conjugates
        members = np.flatnonzero(near)
        center = complex(np.mean(eigs[members]))
        if np.all(_among(eigs[members].conj(), eigs[members])):
            center = complex(center.real, 0.0)  # closed under conjugation: on the real axis exactly
        spread = max(float(np.max(np.abs(eigs[members] - center))), float(np.max(np.abs(s[members] - center))),
                     1e-12 * (1.0 + abs(center)))
        outside = np.abs(collocation - center)
        outside = outside[outside > reach * 2.0]
        distance = float(outside.min()) if outside.size else 1.0 + abs(center)
        radius = math.sqrt(spread * distance)
        done[members] = True
        if not 3.0 * spread <= radius <= distance / 3.0:
            continue
        roots = _moment_roots(prep, center, radius, members.size)
        if roots is None:
            continue
        # members and moment roots are paired in order of imaginary part (then real part)
        order = np.argsort(eigs[members].imag + 1e-3 * eigs[members].real)
        s[members[order]] = roots[np.argsort(roots.imag + 1e-3 * roots.real)]
        replaced[members] = True
        if center.imag > reach:  # the conjugate cluster gets the conjugate roots
            mates = np.flatnonzero(_among(eigs, eigs[members].conj()))
            mates = mates[np.argsort(eigs[mates].imag - 1e-3 * eigs[mates].real)[::-1]]
            s[mates] = s[members[order]].conj()
            done[mates] = replaced[mates] = True
    return np.flatnonzero(replaced)


def _confirmed(prep: _Prepared, eigs: np.ndarray, tol: float, N: int,
               collocation: np.ndarray | None = None) -> CharacteristicRoots:
    """Refine collocation eigenvalues, keep those that reach the residual, merge duplicates.

    The system is real, so its roots and the collocation eigenvalues come in conjugate pairs:
    only those with ``Im >= 0`` are refined by Newton, and each refined root off the real axis
    brings its conjugate (with conjugate null vectors). Roots on which Newton converged only
    linearly (clusters) are then replaced by their cluster's contour-moment roots.
    """
    upper = eigs[eigs.imag >= 0.0]
    s, res, v, w, status = prep.refine(upper)
    mirror = upper.imag > 0.0
    eigs = np.concatenate([upper, upper[mirror].conj()])
    s, res, status = np.concatenate([s, s[mirror].conj()]), np.concatenate([res, res[mirror]]), \
        np.concatenate([status, status[mirror]])
    v, w = np.concatenate([v, v[mirror].conj()]), np.concatenate([w, w[mirror].conj()])
    replaced = _refine_clusters(prep, eigs, s, status, eigs if collocation is None else collocation)
    resolved = status == _newton.CONVERGED
    if replaced.size:
        res[replaced], v[replaced], w[replaced] = prep.vectors(s[replaced])
        resolved[replaced] = True
    ok = (res <= tol) & np.isfinite(s)
    discarded = eigs[~ok]
    moved = np.abs(s - eigs) / (1.0 + np.abs(s))
    s, res, v, w, moved, resolved = s[ok], res[ok], v[ok], w[ok], moved[ok], resolved[ok]
    # tiny imaginary parts left by round-off on real roots become exactly zero
    s = np.where(np.abs(s.imag) <= 1e-13 * (1.0 + np.abs(s)), s.real + 0j, s)
    order = np.lexsort((-s.imag, -s.real))
    s, res, v, w, moved, resolved = s[order], res[order], v[order], w[order], moved[order], resolved[order]
    keep: list[int] = []
    mult: list[int] = []
    error: list[float] = []
    for i in range(s.size):
        for j, kept in enumerate(keep):
            if abs(s[i] - s[kept]) <= _MERGE_TOL * (1.0 + abs(s[kept])):
                mult[j] += 1
                error[j] = min(error[j], moved[i])
                if res[i] < res[kept]:
                    keep[j] = i
                resolved[kept] |= resolved[i]
                break
        else:
            keep.append(i)
            mult.append(1)
            error.append(moved[i])
    idx = np.array(keep, dtype=int)
    merged = CharacteristicRoots(roots=s[idx], residuals=res[idx], multiplicities=np.array(mult, dtype=int),
                                 nodes=N, discarded=discarded, right_vectors=v[idx], left_vectors=w[idx],
                                 collocation_errors=np.array(error, dtype=float), resolved=resolved[idx])
    return _checked_multiples(prep, merged)


def _restrict(result: CharacteristicRoots, real_min: float | None, count: int | None) -> CharacteristicRoots:
    """The roots of ``result`` that the caller asked for."""
    keep = np.ones(result.roots.size, bool)
    if real_min is not None:
        keep &= result.roots.real >= real_min
    idx = np.flatnonzero(keep)
    if count is not None:
        idx = idx[:count]
    return dataclasses.replace(result, **{name: getattr(result, name)[idx] for name in _ROOT_FIELDS})


def _same_roots(a: np.ndarray, b: np.ndarray, rel: float) -> bool:
    """Same number of roots, each of ``b`` within ``rel`` (relative) of one of ``a`` and vice versa."""
    if a.size != b.size or a.size == 0:
        return False
    dist = np.abs(a[:, None] - b[None, :]) / (1.0 + np.abs(a)[:, None])
    return bool(np.all(dist.min(axis=0) <= rel) and np.all(dist.min(axis=1) <= rel))


def _cluster_means(roots: np.ndarray, multiplicities: np.ndarray) -> list[tuple[complex, int]]:
    """(multiplicity-weighted mean, total multiplicity) of each cluster of ``roots`` (``_CLUSTER_RADIUS``)."""
    clusters: list[list[int]] = []
    for i, r in enumerate(roots):
        for members in clusters:
            if abs(r - roots[members[0]]) <= _CLUSTER_RADIUS * (1.0 + abs(roots[members[0]])):
                members.append(i)
                break
        else:
            clusters.append([i])
    out = []
    for members in clusters:
        weights = multiplicities[members].astype(float)
        out.append((complex(np.sum(roots[members] * weights) / weights.sum()), int(weights.sum())))
    return out


def _with_cluster_mates(confirmed: CharacteristicRoots, selected: CharacteristicRoots,
                        ) -> tuple[np.ndarray, np.ndarray]:
    """(roots, multiplicities) of the confirmed roots that are selected or share a cluster with one.

    A selection by count can cut a cluster (a near-double root) in two; the cluster test needs it whole.
    """
    if selected.roots.size == 0:
        return selected.roots, selected.multiplicities
    dist = np.abs(confirmed.roots[:, None] - selected.roots[None, :])
    keep = np.any(dist <= _CLUSTER_RADIUS * (1.0 + np.abs(selected.roots))[None, :], axis=1)
    return confirmed.roots[keep], confirmed.multiplicities[keep]


def _same_clusters(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray], rel: float) -> bool:
    """The same clusters (mean within ``rel``, same total multiplicity) in both ``(roots, multiplicities)``.

    The test of convergence for near-multiple roots: their members move from one degree to the
    next by about sqrt(tol), their mean does not.
    """
    ca, cb = _cluster_means(*a), _cluster_means(*b)
    if len(ca) != len(cb) or not ca:
        return False
    for mean, mult in ca:
        if not any(m == mult and abs(mean - other) <= rel * (1.0 + abs(mean)) for other, m in cb):
            return False
    return True


def _check_options(real_min, count, tol, max_nodes, initial_nodes):
    if real_min is not None:
        real_min = check_real("real_min", real_min)
    if count is not None:
        count = check_count("count", count)
    tol = check_real("tol", tol, positive=True)
    if not tol < 1.0:
        raise ArgumentError(f"tol must be in (0, 1), got {tol!r}")
    if initial_nodes is not None:
        initial_nodes = check_count("initial_nodes", initial_nodes, minimum=2)
    start = initial_nodes or _DEFAULT_INITIAL_NODES
    max_nodes = check_count("max_nodes", max_nodes, minimum=start)  # at least the degree it starts from
    return real_min, count, tol, max_nodes, initial_nodes


@functools.cache
def _blas_controller():
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()  # inspecting the loaded libraries costs ~0.2 ms: do it once


def _single_threaded_blas():
    """A context in which BLAS and LAPACK run on one thread: the eigenproblems here are small, and
    threads only add their start-up cost and noise. Scoped to one call; the setting is restored after."""
    return _blas_controller().limit(limits=1, user_api="blas")


def characteristic_roots(sys: LinearDDE, *, real_min: float | None = None, count: int | None = None,
                         tol: float = 1e-10, max_nodes: int = 600,
                         initial_nodes: int | None = None, complete: bool = True) -> CharacteristicRoots:
    """Characteristic roots of ``sys``, rightmost first.

    Parameters
    ----------
    sys : LinearDDE
    real_min : float, optional
        Return every root with ``Re s >= real_min``.
    count : int, optional
        Return the ``count`` rightmost roots (with ``real_min`` too: at most ``count`` of them).
        With neither given, ``count = d`` (the state dimension).
    tol : float
        Relative residual a refined root must reach to be kept; also the tolerance of the
        convergence test on the node count.
    max_nodes : int
        Largest Chebyshev degree tried before :class:`SpectrumConvergenceError` is raised; at least
        the initial degree (12).
    initial_nodes : int, optional
        Chebyshev degree to start from.
    complete : bool
        With ``True`` (default) the roots are certified complete: the argument principle
        (:func:`~stickslip_ctrl.dde.counting.count_roots_right_of`) counts the roots right of a
        left edge, and the degree grows until the collocation has found that many. The edge is
        ``real_min`` when given; for a ``count`` query it lies just left of the leftmost root returned,
        so no root right of those returned is missed. The result's ``count_certificate`` says how.
        ``False`` skips the count (the optimisers' fast path; their final gains are re-checked).

    Returns
    -------
    CharacteristicRoots

    Raises
    ------
    SpectrumConvergenceError
        The collocation did not converge, or did not find the counted roots, within ``max_nodes``
        (``.partial`` holds the last result).
    ComplexCoefficientError
        A coefficient matrix is complex.

    Examples
    --------
    ``x' = -x(t - 1)``: the roots are ``W_k(-1)`` (Lambert W), ``-0.31813 +- 1.33724i`` the rightmost.

    >>> import numpy as np
    >>> from stickslip_ctrl.dde import LinearDDE, characteristic_roots
    >>> result = characteristic_roots(LinearDDE(np.zeros((1, 1)), [(-np.eye(1), 1.0)]), count=2)
    >>> np.round(result.roots, 5)
    array([-0.31813+1.33724j, -0.31813-1.33724j])

    Notes
    -----
    The Chebyshev degree grows (by 1.5, or faster when aiming at a counted number of roots) until:

    * ``complete=True``: every requested root is confirmed (Newton reached the residual ``tol``)
      and the confirmed roots right of the count's edge, with multiplicity, are exactly as many as
      the argument principle counts there. Each is then a root, and none is missing;
    * ``complete=False``: every selected root has stopped moving: its collocation eigenvalue lies
      within 1e-6 (relative) of the refined root, or (for strongly non-normal problems, where
      rounding dominates the collocation error) the refined roots, or the means of their
      clusters, are the same at two successive degrees.

    When the counted region holds more roots than a plain collocation of about 128 rows finds
    (roots far up the imaginary axis), the rest come from collocations of the frequency-shifted
    equation ``y' = (A0 - i omega I) y + sum_k A_k exp(-i omega tau_k) y(t - tau_k)``, whose roots are
    ``s - i omega``, in windows stacked up the imaginary axis: several small eigenproblems instead of
    one large one (``frequency_windows`` says how many). The count still decides completeness; if the
    windows stop short, the plain collocation grows as before.

    Roots on which Newton converges only linearly (near-multiple roots) are resolved as a cluster
    from contour moments (:func:`_moment_roots`); small eigenproblems run on one BLAS thread.
    """
    if not isinstance(sys, LinearDDE):
        raise ArgumentTypeError(f"sys must be a LinearDDE, got {type(sys).__name__}")
    real_min, count, tol, max_nodes, initial_nodes = _check_options(real_min, count, tol, max_nodes,
                                                                    initial_nodes)
    if real_min is None and count is None:
        count = sys.dimension
    with _single_threaded_blas():
        return _characteristic_roots(_Prepared(sys), real_min, count, tol, max_nodes, initial_nodes, complete)


def _characteristic_roots(prep: _Prepared, real_min, count, tol, max_nodes, initial_nodes, complete):
    if not prep.terms:
        eigs = _candidates(prep.eigenvalues(0)[0], real_min, count)
        return _restrict(_confirmed(prep, eigs, tol, 0), real_min, count)
    # with real_min the region does not depend on the degree: count once, before collocating
    region = _count(prep, real_min, None) if (complete and real_min is not None) else None
    window = region.real_min if region is not None else real_min
    N = initial_nodes or _DEFAULT_INITIAL_NODES
    previous, why, windows_tried = None, [], False
    while True:
        eigs, size = prep.eigenvalues(N)
        confirmed = _confirmed(prep, _candidates(eigs, window, count), tol, N, eigs)
        result = _restrict(confirmed, real_min, count)
        near = _with_cluster_mates(confirmed, result)
        growth = _NODE_GROWTH
        if complete:
            # Every confirmed root is a root (Newton reached the residual); if there are as many
            # as the argument principle counts, none is missing: that is convergence, whatever
            # the collocation error of the eigenvalues they were refined from.
            why = _too_few(result, count)
            if not why:
                certificate = region or _count(prep, _edge_left_of(result, confirmed), result)
                found = _found(confirmed, certificate)
                # a root that Newton left on rounding noise is trusted only once the degree has
                # stopped moving it (the convergence test of complete=False)
                noisy = [] if np.all(result.resolved) else _unconverged(result, near, previous, size)
                if found == certificate.count and not noisy:
                    return dataclasses.replace(result, count_certificate=certificate)
                why = noisy if found == certificate.count else [
                    f"the argument principle counts {certificate.count} roots with Re s >= {certificate.real_min:.6g}, "
                    f"the collocation found {found}"]
                # the roots found grow about linearly with the degree: aim at the count
                growth = min(_MAX_GROWTH, max(_NODE_GROWTH, 1.1 * certificate.count / max(found, 1)))
                if (region is not None and found < region.count and not windows_tried
                        and prep.collocation_size(int(math.ceil(N * growth))) > _PLAIN_SIZE_LIMIT):
                    windows_tried = True  # once: if they stop short, the plain collocation grows
                    windowed = _completed_by_windows(prep, confirmed, region, tol)
                    if windowed is not None:
                        return dataclasses.replace(_restrict(windowed, real_min, count), count_certificate=region)
        else:
            why = _too_few(result, count) or _unconverged(result, near, previous, size)
            if not why:
                return result
        previous = (result, near)
        next_N = int(math.ceil(N * growth))
        if next_N > max_nodes:
            raise SpectrumConvergenceError(
                f"characteristic roots did not converge within max_nodes={max_nodes} "
                f"(last degree {N}): " + "; ".join(why) + ". The partial result is in .partial.", result)
        N = next_N


def _completed_by_windows(prep: _Prepared, confirmed: CharacteristicRoots, region: counting.RootCount,
                          tol: float) -> CharacteristicRoots | None:
    """``confirmed`` completed by frequency windows (see ``_PLAIN_SIZE_LIMIT``) up the imaginary axis
    until it holds the ``region.count`` roots counted right of ``region.real_min``.

    The windows start where the plain collocation stops being trusted (:func:`_plain_reach`) and
    are stacked two reaches apart; each refines the eigenvalues it trusts (within
    ``_WINDOW_OVERLAP`` reaches of its centre, in the region or just left of it) and adds the roots
    not found before. Returns None when the windows stop first (past the count's bound, after
    ``_EMPTY_WINDOWS`` empty windows in a row) or leave a root that Newton did not resolve and a
    local count does not confirm (:func:`_unresolved_counted`).
    """
    nodes = max(_DEFAULT_INITIAL_NODES, (_WINDOW_MATRIX_SIZE - prep.d) // prep.V.shape[1])
    reach = _WINDOW_REACH * nodes / prep.tau_max
    edge = _just_left_of(region.real_min)
    lower = _plain_reach(confirmed, edge)
    result, found, empty, windows = confirmed, _found(confirmed, region), 0, 0
    while found < region.count:
        if lower > region.bound or empty >= _EMPTY_WINDOWS:
            return None
        center = lower + reach
        eigs = prep.shifted_eigenvalues(nodes, center)
        # an eigenvalue a little left of the edge may belong to a root right of it
        slack = _WINDOW_EDGE_SLACK * (1.0 + np.abs(eigs))
        # neighbouring windows overlap, so that an eigenvalue just outside both still has a window
        near = eigs[(np.abs(eigs.imag - center) <= _WINDOW_OVERLAP * reach) & (eigs.imag > 0.0)
                    & (eigs.real >= edge - slack)]
        window = _confirmed(prep, np.concatenate([near, near.conj()]), tol, nodes,
                            np.concatenate([eigs, eigs.conj()]))
        result, before = _united(result, window), found
        found = _found(result, region)
        empty = 0 if found > before else empty + 1
        lower, windows = center + reach, windows + 1
    if not _unresolved_counted(prep, result, region):
        return None
    return dataclasses.replace(result, frequency_windows=windows)


def _unresolved_counted(prep: _Prepared, result: CharacteristicRoots, region: counting.RootCount) -> bool:
    """Whether each root in the region that Newton left on rounding noise is confirmed by a local count.

    Such a root has a tiny residual but may be ill-conditioned, so two points found near one root
    could pass for two roots while another is missing, the total still matching the count. A circle
    around it, halfway to the nearest other root found (and at most ``_CLUSTER_RADIUS`` times a
    hundred, relative), must hold exactly its multiplicity (the argument principle).
    """
    for i in np.flatnonzero(~result.resolved & (result.roots.real >= region.real_min)):
        root = complex(result.roots[i])
        others = np.abs(np.delete(result.roots, i) - root)
        radius = 100.0 * _CLUSTER_RADIUS * (1.0 + abs(root))
        if others.size:
            radius = min(radius, 0.5 * float(others.min()))
        if _count_inside(prep, root, radius) != result.multiplicities[i]:
            return False
    return True


def _plain_reach(confirmed: CharacteristicRoots, edge: float) -> float:
    """Where the plain collocation stops being trusted: the lowest ``|Im s|`` in the region of a root
    whose collocation eigenvalue was off by more than ``_WINDOW_START_ERROR`` (relative) or of a
    spurious eigenvalue, and at most the highest root found (there its eigenvalues lose accuracy;
    a root whose eigenvalue fell left of the edge is missed there)."""
    inside = confirmed.roots.real >= edge
    heights = np.abs(confirmed.roots.imag[inside])
    poor = heights[confirmed.collocation_errors[inside] > _WINDOW_START_ERROR]
    spurious = np.abs(confirmed.discarded.imag[confirmed.discarded.real >= edge])
    return float(min(heights.max(initial=0.0), poor.min(initial=np.inf), spurious.min(initial=np.inf)))


def _found(result: CharacteristicRoots, region: counting.RootCount) -> int:
    """Roots of ``result`` (with multiplicity) in the counted region."""
    return int(result.multiplicities[result.roots.real >= region.real_min].sum())


def _united(a: CharacteristicRoots, b: CharacteristicRoots) -> CharacteristicRoots:
    """The roots of ``a`` and those of ``b`` not already among them (within ``_MERGE_TOL``), sorted."""
    new = np.array([not np.any(np.abs(a.roots - s) <= _MERGE_TOL * (1.0 + abs(s))) for s in b.roots], bool)
    joined = {name: np.concatenate([getattr(a, name), getattr(b, name)[new]]) for name in _ROOT_FIELDS}
    order = np.lexsort((-joined["roots"].imag, -joined["roots"].real))
    return dataclasses.replace(a, discarded=np.concatenate([a.discarded, b.discarded]),
                               **{name: value[order] for name, value in joined.items()})


def _count(prep: _Prepared, edge: float, partial: CharacteristicRoots | None) -> counting.RootCount:
    try:
        return counting.count_roots_right_of(prep, edge)
    except counting.RootCountError as exc:
        raise SpectrumConvergenceError(f"the roots could not be certified complete: {exc}", partial) from exc


def _too_few(result: CharacteristicRoots, count: int | None) -> list[str]:
    if count is not None and result.roots.size < count:
        return [f"only {result.roots.size} of the {count} requested roots were confirmed"]
    return []


def _unconverged(result: CharacteristicRoots, near, previous, size: float) -> list[str]:
    """Why the collocation at this degree has not yet converged (empty when it has)."""
    roots = result.roots
    # Rounding alone moves eigenvalues by about eps ||M||: that much movement cannot be
    # removed by more nodes (it grows with them) and is left to the Newton refinement.
    rounding = 1e3 * np.finfo(float).eps * size / (1.0 + np.abs(roots))
    if np.all(result.collocation_errors <= np.maximum(_MOVE_TOL, rounding)):
        return []
    # For strongly non-normal problems the collocation eigenvalues carry large rounding errors at
    # any degree; then "stopped moving" is judged on the refined roots instead: the same roots
    # at this degree and at the previous one (for near-multiple roots, the same cluster means).
    if previous is not None and (_same_roots(previous[0].roots, roots, 1e-8)
                                 or _same_clusters(previous[1], near, 1e-8)):
        return []
    # Roots that Newton made exact to rounding but that still move between degrees are
    # ill-conditioned: a near-multiple root just outside _CLUSTER_RADIUS (a real double root split
    # into a pair with an imaginary part of 1e-4, found at a spectral optimum), whose refined
    # position wobbles by about 1e-7 whatever the degree. Two degrees agreeing to _MOVE_TOL is then
    # all the convergence there is (without this the degree grew to max_nodes, about 0.1 s a call).
    if (previous is not None and np.all(result.residuals <= _EXACT_RESIDUAL)
            and _same_roots(previous[0].roots, roots, _MOVE_TOL)):
        return []
    return [f"the collocation still moves the roots by up to {result.collocation_errors.max():.2e}"]


def _edge_left_of(result: CharacteristicRoots, confirmed: CharacteristicRoots) -> float:
    """A left edge for the count just left of the roots returned: halfway to the next confirmed
    root (not in the same place), at most ``_EDGE_GAP`` (relative) away."""
    if result.roots.size == 0:
        return float(confirmed.roots.real.max()) if confirmed.roots.size else 0.0
    leftmost = float(result.roots.real.min())
    gap = _EDGE_GAP * (1.0 + abs(leftmost))
    # roots within rounding noise of the leftmost one (members of its cluster) count as the same place
    others = confirmed.roots.real[confirmed.roots.real < leftmost - 1e-7 * (1.0 + abs(leftmost))]
    if others.size:
        gap = min(gap, 0.5 * (leftmost - float(others.max())))
    return leftmost - gap


def spectral_abscissa(sys: LinearDDE, *, tol: float = 1e-10, complete: bool = True) -> float:
    """Largest real part of the characteristic roots of ``sys``: ``alpha`` of (46), ``beta`` of (47).

    Parameters
    ----------
    sys : LinearDDE
        The delay equation ``x' = A0 x + sum_k A_k x(t - tau_k)``.
    tol : float
        Relative residual the rightmost root must reach.
    complete : bool
        With ``True`` (default) no root right of the one returned is missed: the argument
        principle counts the roots right of a left edge just left of it
        (:func:`characteristic_roots`). ``False`` skips the count (the optimisers' fast path).

    Returns
    -------
    float
        ``max Re s`` over the roots of ``det(s I - A0 - sum_k A_k exp(-s tau_k)) = 0``.

    Raises
    ------
    SpectrumConvergenceError
        The rightmost root could not be found and certified (``.partial`` holds the last result).

    Examples
    --------
    ``x' = -x(t - 1)``: the roots solve ``s + exp(-s) = 0``, ``s = W_k(-1)`` (Lambert W); the
    rightmost pair is ``-0.31813 +- 1.33724i``.

    >>> import numpy as np
    >>> from stickslip_ctrl.dde import LinearDDE, spectral_abscissa
    >>> round(spectral_abscissa(LinearDDE(np.zeros((1, 1)), [(-np.eye(1), 1.0)])), 5)
    -0.31813
    """
    return characteristic_roots(sys, count=1, tol=tol, complete=complete).abscissa


def _rightmost(sys: LinearDDE, tol: float, complete: bool,
               ) -> tuple[CharacteristicRoots, complex, np.ndarray, np.ndarray, complex]:
    result = characteristic_roots(sys, count=2, tol=tol, complete=complete)
    s, v, w = result.roots[0], result.right_vectors[0], result.left_vectors[0]
    denominator = w.conj() @ sys.characteristic_matrix_derivative(s) @ v
    return result, s, v, w, denominator


def state_feedback_abscissa(sys: LinearDDE, F, *, tol: float = 1e-10, complete: bool = True) -> AbscissaGradient:
    """Spectral abscissa of ``A0 + B F`` (with the delayed terms) and its gradient in ``F``.

    From ``w^H Delta(s) v = 0``: ``ds = w^H B dF v / (w^H Delta'(s) v)``.
    """
    closed = sys.with_state_feedback(F)
    result, s, v, w, den = _rightmost(closed, tol, complete)
    grad = np.real(np.outer(w.conj() @ closed.B, v) / den)
    return AbscissaGradient(abscissa=float(s.real), gradient=grad, root=complex(s), nodes=result.nodes)


def observer_abscissa(sys: LinearDDE, G, *, tol: float = 1e-10, complete: bool = True) -> AbscissaGradient:
    """Spectral abscissa of ``A0 - G C`` (with the delayed terms) and its gradient in ``G``.

    From ``w^H Delta(s) v = 0``: ``ds = -w^H dG C v / (w^H Delta'(s) v)``.
    """
    error = sys.observer_error(G)
    result, s, v, w, den = _rightmost(error, tol, complete)
    grad = np.real(-np.outer(w.conj(), error.C @ v) / den)
    return AbscissaGradient(abscissa=float(s.real), gradient=grad, root=complex(s), nodes=result.nodes)
