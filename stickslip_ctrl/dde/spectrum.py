"""Characteristic roots, spectral abscissa and its gradients for a :class:`LinearDDE`.

The roots of ``det Delta(s) = 0``, ``Delta(s) = s I - A0 - sum_k A_k exp(-s tau_k)``,
are approximated by the eigenvalues of a Chebyshev collocation of the
infinitesimal generator of the solution semigroup (Breda, Maset & Vermiglio,
SIAM J. Sci. Comput. 27, 2005; DDE-BIFTOOL's ``dde_stst_eig_cheb``), then each
is refined by Newton's method on the bordered system
``[Delta(s) v; c^H v - 1] = 0`` and kept only if the relative residual
``sigma_min(Delta(s)) / (|s| + ||A0||_F + sum_k ||A_k||_F |exp(-s tau_k)|)`` is below
``tol``. The number of collocation nodes grows until the requested roots stop
changing.

Only the history of ``z = V^T x`` is collocated, where the columns of ``V`` span
the row spaces of the delayed matrices: a rank-``r`` delay term needs ``r``
history components instead of ``d``, which makes the design model of the
paper (one delayed entry) a ``(4 + N)``-sized eigenvalue problem.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import matrix_balance

from .._validation import check_count, check_real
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
# Refined roots closer than this (relative) are one root, counted with multiplicity.
_MERGE_TOL = 1e-6
# Roots this close (relative) form a cluster: a near-multiple root, which Newton resolves only to
# about sqrt(tol) one by one while the cluster's mean is as accurate as a simple root.
_CLUSTER_RADIUS = 1e-4
# Chebyshev collocation resolves exp(s theta) on [-tau, 0] once N exceeds about |s| tau / 2;
# we ask for a margin over that before trusting that no root of modulus |s| is missed.
_RESOLUTION_FACTOR = 0.75
_RESOLUTION_MARGIN = 8


class SpectrumConvergenceError(RuntimeError):
    """The collocation did not converge within ``max_nodes``; ``.partial`` holds the last result."""

    def __init__(self, message: str, partial: "CharacteristicRoots | None"):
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
    """

    roots: np.ndarray
    residuals: np.ndarray
    multiplicities: np.ndarray
    nodes: int
    discarded: np.ndarray
    right_vectors: np.ndarray
    left_vectors: np.ndarray
    collocation_errors: np.ndarray

    @property
    def abscissa(self) -> float:
        """Real part of the rightmost root."""
        return float(self.roots[0].real)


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

    def blocks(self, N: int):
        """The A0-independent parts of the collocation matrix at degree N (cached)."""
        if N not in self._blocks:
            d, V = self.V.shape[0], self.V
            r = V.shape[1]
            D = differentiation_matrix(N, -self.tau_max, 0.0)
            corner = np.zeros((d, d))
            top_right = np.zeros((d, r * N))
            for Ak, tau in self.terms:
                ell = barycentric_row(N, -self.tau_max, 0.0, -tau)
                U = Ak @ V  # d x r
                corner += ell[0] * (U @ V.T)
                top_right += np.kron(ell[1:], U)
            bottom = np.hstack([np.kron(D[1:, :1], V.T), np.kron(D[1:, 1:], np.eye(r))])
            self._blocks[N] = (corner, top_right, bottom)
        return self._blocks[N]


def _delay_part(sys: LinearDDE) -> _DelayPart:
    part = sys._cache.get("delay_part")
    if part is None:
        part = sys._cache["delay_part"] = _DelayPart(sys.delays, sys.dimension)
    return part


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
        # The modulus bound holds in any basis: a diagonal balancing makes it much tighter.
        _, (scaling, _) = matrix_balance(np.abs(A0) + part.magnitude, permute=False, separate=True)
        T, Tinv = scaling[None, :], 1.0 / scaling[:, None]
        self.bound_A0 = float(np.linalg.norm(Tinv * A0 * T))
        self.bound_norms = np.array([np.linalg.norm(Tinv * Ak * T) for Ak, _ in self.terms])

    # ---- collocation -------------------------------------------------------------------
    def generator(self, N: int) -> np.ndarray:
        """Collocation matrix of the generator on the state (x, z(theta_1..theta_N))."""
        corner, top_right, bottom = self.part.blocks(N)
        return np.vstack([np.hstack([self.A0 + corner, top_right]), bottom])

    def eigenvalues(self, N: int) -> tuple[np.ndarray, float]:
        """Collocation eigenvalues and the 1-norm of the collocation matrix."""
        M = self.generator(N) if self.terms else self.A0
        return np.linalg.eigvals(M), float(np.abs(M).sum(axis=0).max())

    # ---- characteristic matrix ------------------------------------------------------------
    def delta(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``Delta(s)`` and ``Delta'(s)`` for a vector of ``s`` (shape (m, d, d) each).

        The exponent is clipped so that far-left trial points give huge but finite entries.
        """
        eye = np.eye(self.d)
        Delta = s[:, None, None] * eye - self.A0
        dDelta = np.broadcast_to(eye.astype(complex), Delta.shape).copy()
        if self.terms:
            exponent = -np.outer(s, self.taus)  # (m, K)
            exponent = np.minimum(exponent.real, 600.0) + 1j * exponent.imag
            E = np.exp(exponent)
            flat = self.mats.reshape(len(self.taus), -1)  # (K, d*d): one product instead of a tensordot
            Delta = Delta - (E @ flat).reshape(Delta.shape)
            dDelta = dDelta + ((E * self.taus) @ flat).reshape(Delta.shape)
        return Delta, dDelta

    def scale(self, s: np.ndarray) -> np.ndarray:
        scale = np.abs(s) + self.norm_A0
        if self.terms:
            scale = scale + np.exp(np.minimum(-np.outer(s.real, self.taus), 600.0)) @ self.norms
        return scale

    def refine(self, s0: np.ndarray):
        """Newton on the bordered system from each ``s0``; returns (s, residual, v, w)."""
        s_start = np.asarray(s0, dtype=complex)
        s = s_start.copy()
        m, d = s.size, self.d
        if m == 0:
            empty = np.zeros((0, d), complex)
            return s, np.zeros(0), empty, empty
        Delta, _ = self.delta(s)
        _, _, vh = np.linalg.svd(Delta)
        v = vh[:, -1, :].conj()
        c = v.conj()  # border row: c v = 1 with c = conj(v0)
        diverged = np.zeros(m, bool)
        active = np.arange(m)
        last_step = np.full(m, np.inf)
        for _ in range(_NEWTON_MAX_ITER):
            sa, va = s[active], v[active]
            Delta, dDelta = self.delta(sa)
            J = np.zeros((active.size, d + 1, d + 1), complex)
            J[:, :d, :d] = Delta
            J[:, :d, d] = np.matmul(dDelta, va[:, :, None])[:, :, 0]
            J[:, d, :d] = c[active]
            rhs = np.empty((active.size, d + 1), complex)
            rhs[:, :d] = np.matmul(Delta, va[:, :, None])[:, :, 0]
            rhs[:, d] = np.sum(c[active] * va, axis=1) - 1.0
            with np.errstate(all="ignore"):
                try:
                    step = np.linalg.solve(J, rhs[..., None])[..., 0]
                except np.linalg.LinAlgError:
                    step = np.stack([np.linalg.lstsq(Ji, ri, rcond=None)[0] for Ji, ri in zip(J, rhs)])
            failed = ~np.all(np.isfinite(step), axis=1)
            step[failed] = 0.0
            v[active] = va - step[:, :d]
            s[active] = sa - step[:, d]
            size = np.abs(step[:, d])
            scale = 1.0 + np.abs(s[active])
            small = size <= 4 * np.finfo(float).eps * scale
            creeping = (size >= _LINEAR_RATE * last_step[active]) & (size <= _STAGNATION_STEP * scale)
            last_step[active] = size
            wandered = np.abs(s[active] - s_start[active]) > _NEWTON_REACH * (1.0 + np.abs(s_start[active]))
            diverged[active] |= failed | wandered
            active = active[~(small | creeping | wandered | failed)]
            if active.size == 0:
                break
        Delta, _ = self.delta(s)
        u, sv, vh = np.linalg.svd(Delta)
        with np.errstate(all="ignore"):
            residual = sv[:, -1] / self.scale(s)
        residual = np.where(np.isfinite(residual) & ~diverged, residual, np.inf)
        return s, residual, vh[:, -1, :].conj(), u[:, :, -1]

    def modulus_bound(self, real_min: float) -> float:
        """Every root with ``Re s >= real_min`` has ``|s|`` at most this (from ``Delta(s) v = 0``)."""
        bound = self.bound_A0
        if self.terms:
            with np.errstate(over="ignore"):
                bound += float(np.exp(-real_min * self.taus) @ self.bound_norms)
        return bound

    def nodes_to_resolve(self, modulus: float) -> int:
        return int(math.ceil(_RESOLUTION_FACTOR * modulus * self.tau_max)) + _RESOLUTION_MARGIN


def _candidates(eigs: np.ndarray, real_min: float | None, count: int | None) -> np.ndarray:
    """The collocation eigenvalues worth refining for the requested selection."""
    eigs = eigs[np.argsort(-eigs.real, kind="stable")]
    if real_min is not None:
        window = eigs[eigs.real >= real_min - 1e-6 * (1.0 + abs(real_min))]
        if count is None:
            return window
        eigs = window
    return eigs[: count + 4]


def _confirmed(prep: _Prepared, eigs: np.ndarray, tol: float, N: int) -> CharacteristicRoots:
    """Refine collocation eigenvalues, keep those that reach the residual, merge duplicates."""
    s, res, v, w = prep.refine(eigs)
    ok = (res <= tol) & np.isfinite(s)
    discarded = eigs[~ok]
    moved = np.abs(s - eigs) / (1.0 + np.abs(s))
    s, res, v, w, moved = s[ok], res[ok], v[ok], w[ok], moved[ok]
    # tiny imaginary parts left by round-off on real roots become exactly zero
    s = np.where(np.abs(s.imag) <= 1e-13 * (1.0 + np.abs(s)), s.real + 0j, s)
    order = np.lexsort((-s.imag, -s.real))
    s, res, v, w, moved = s[order], res[order], v[order], w[order], moved[order]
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
                break
        else:
            keep.append(i)
            mult.append(1)
            error.append(moved[i])
    idx = np.array(keep, dtype=int)
    return CharacteristicRoots(roots=s[idx], residuals=res[idx], multiplicities=np.array(mult, dtype=int),
                               nodes=N, discarded=discarded, right_vectors=v[idx], left_vectors=w[idx],
                               collocation_errors=np.array(error, dtype=float))


def _restrict(result: CharacteristicRoots, real_min: float | None, count: int | None) -> CharacteristicRoots:
    """The roots of ``result`` that the caller asked for."""
    keep = np.ones(result.roots.size, bool)
    if real_min is not None:
        keep &= result.roots.real >= real_min
    idx = np.flatnonzero(keep)
    if count is not None:
        idx = idx[:count]
    return dataclasses.replace(
        result, roots=result.roots[idx], residuals=result.residuals[idx],
        multiplicities=result.multiplicities[idx], right_vectors=result.right_vectors[idx],
        left_vectors=result.left_vectors[idx], collocation_errors=result.collocation_errors[idx])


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
        raise ValueError(f"tol must be in (0, 1), got {tol!r}")
    max_nodes = check_count("max_nodes", max_nodes, minimum=4)
    if initial_nodes is not None:
        initial_nodes = check_count("initial_nodes", initial_nodes, minimum=2)
        if initial_nodes > max_nodes:
            raise ValueError(f"initial_nodes must be at most max_nodes = {max_nodes}, got {initial_nodes!r}")
    return real_min, count, tol, max_nodes, initial_nodes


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
        Largest Chebyshev degree tried before :class:`SpectrumConvergenceError` is raised.
    initial_nodes : int, optional
        Chebyshev degree to start from.
    complete : bool
        With ``True`` (default) the degree is raised until the a-priori modulus bound below
        guarantees that no root right of those returned is missed. ``False`` skips that floor and
        relies on the convergence test alone: much faster for large coefficients, for use inside
        optimisers whose result is re-checked with ``complete=True``.

    The Chebyshev degree grows by a factor 1.5 until every selected root has stopped
    moving: its collocation eigenvalue lies within 1e-6 (relative) of the Newton-refined
    root, or (for strongly non-normal problems, where rounding dominates the collocation error)
    the refined roots are the same at two successive degrees. The degree is also never below
    the one that resolves every root of modulus up to the a-priori bound
    ``||A0|| + sum_k ||A_k|| exp(-r tau_k)`` (in a balanced basis), which holds for all roots with
    ``Re s >= r``, ``r`` the smallest real part asked for; so no root
    to the right of those returned is missed for lack of resolution.
    """
    if not isinstance(sys, LinearDDE):
        raise TypeError(f"sys must be a LinearDDE, got {type(sys).__name__}")
    real_min, count, tol, max_nodes, initial_nodes = _check_options(real_min, count, tol, max_nodes,
                                                                    initial_nodes)
    if real_min is None and count is None:
        count = sys.dimension
    prep = _Prepared(sys)
    if not prep.terms:
        eigs = _candidates(prep.eigenvalues(0)[0], real_min, count)
        return _restrict(_confirmed(prep, eigs, tol, 0), real_min, count)

    N = initial_nodes or _DEFAULT_INITIAL_NODES
    previous = None
    while True:
        eigs, size = prep.eigenvalues(N)
        confirmed = _confirmed(prep, _candidates(eigs, real_min, count), tol, N)
        result = _restrict(confirmed, real_min, count)
        near = _with_cluster_mates(confirmed, result)
        roots = result.roots
        enough = count is None or roots.size == count
        # Every root right of the leftmost one asked for must be resolvable at this degree.
        floor = real_min if real_min is not None else (roots.real.min() if roots.size else None)
        needed = prep.nodes_to_resolve(prep.modulus_bound(floor)) if (floor is not None and complete) else N
        # Rounding alone moves eigenvalues by about eps ||M||: that much movement cannot be
        # removed by more nodes (it grows with them) and is left to the Newton refinement.
        rounding = 1e3 * np.finfo(float).eps * size / (1.0 + np.abs(roots))
        settled = bool(np.all(result.collocation_errors <= np.maximum(_MOVE_TOL, rounding)))
        # For strongly non-normal problems the collocation eigenvalues carry large rounding
        # errors at any degree; then "stopped moving" is judged on the refined roots instead:
        # the same roots at this degree and at the previous one (for near-multiple roots, the
        # same cluster means).
        same = previous is not None and (_same_roots(previous[0].roots, roots, 1e-8)
                                         or _same_clusters(previous[1], near, 1e-8))
        if enough and N >= needed and (settled or same):
            return result
        previous = (result, near)
        next_N = max(int(math.ceil(N * _NODE_GROWTH)), needed)
        if next_N > max_nodes:
            why = []
            if needed > max_nodes:
                why.append(f"resolving every root with Re s >= {floor:.6g} needs about {needed} nodes")
            if not enough:
                why.append(f"only {roots.size} of the {count} requested roots were confirmed")
            if not settled:
                why.append(f"the collocation still moves the roots by up to {result.collocation_errors.max():.2e}")
            raise SpectrumConvergenceError(
                f"characteristic roots did not converge within max_nodes={max_nodes} "
                f"(last degree {N}): " + "; ".join(why) + ". The partial result is in .partial.",
                result)
        N = next_N


def spectral_abscissa(sys: LinearDDE, *, tol: float = 1e-10, complete: bool = True) -> float:
    """Largest real part of the characteristic roots of ``sys`` (the paper's (46)-(47))."""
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
