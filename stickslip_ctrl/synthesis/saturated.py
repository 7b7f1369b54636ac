"""Theorem 1 for a saturated input: the Razumikhin LMI (37) with a generalized sector condition.

For ``x' = A0 x + A1 x(t - tau(t)) + B sat(F x)`` with any bounded delay and ``sat`` the symmetric
saturation of each input at ``u0_i``, write ``sat(F x) = F x - psi(F x)`` with the dead zone
``psi(v) = v - sat(v)``. The generalized sector condition (Gomes da Silva and Tarbouriech, IEEE
TAC 50(1), 2005) states that on the polyhedron ``S(u0) = {x : |(F - G)_i x| <= u0_i}``, for any
``G`` and any diagonal ``T > 0``, ``psi^T T (psi - G x) <= 0``. With ``V = x^T S^-1 x``,
``X = F S``, ``Z = G S`` and ``W = T^-1``, the congruence by ``diag(S, S, W)`` of
``V' + alpha (V(x) - V(x(t - tau))) - 2 psi^T T (psi - G x) < 0`` is the LMI

    [[A0 S + S A0^T + B X + X^T B^T + alpha S,  A1 S,      Z^T - B W],
     [S A1^T,                                  -alpha S,  0        ],
     [Z - W B^T,                               0,         -2 W     ]]  <  0,                (S1)

the matrix of (37) bordered by the dead zone; and the ellipsoid ``E = {x : x^T S^-1 x <= 1}`` lies in
``S(u0)`` when, for every input ``i``,

    [[S, (X - Z)_i^T], [(X - Z)_i, u0_i^2]]  >=  0.                                         (S2)

Razumikhin's argument of Lemma 1 then holds inside ``E``: while the state's recent history stays in
the sublevel set of its present value, ``V`` decreases, so no trajectory whose initial function
lies in ``E`` leaves it, the sector condition holds all along, and the saturated loop is
asymptotically stable from every such initial function, for any bounded delay. ``E`` is a
certified domain of attraction. (S1) is strict; we impose ``M <= -eps diag(S, S, W)``, a margin
that does not depend on the size of ``E``.

The design maximises the multiple ``beta`` of a given initial state ``d`` that ``E`` contains:
``[[1, beta d^T], [beta d, S]] >= 0`` (S3). For fixed ``alpha`` (S1)-(S3) are LMIs in
``(S, X, Z, W, beta)``; ``alpha`` is line-searched as for Theorem 1. A bound ``overdrive = k``
adds ``[[S, X_i^T], [X_i, k^2 u0_i^2]] >= 0``: the unsaturated command ``F x`` stays within ``k u0``
on ``E`` (``k = 1``: no saturation inside the certified domain).

The returned certificate is re-verified from its matrices with numpy, and its domain is the largest
sublevel set of ``x^T S^-1 x`` that those recomputed matrices place inside ``S(u0)`` (at most 1):
the solver's tolerance never enlarges it.

Generic control mathematics: nothing here knows about drilling.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._checks import check_count, check_real
from ..dde import LinearDDE
from ..errors import ArgumentError
from .lmi import (
    LineSearch,
    LMIInfeasibleError,
    LMITrial,
    _alpha_grid,
    _refined_in_bracket,
    _single_delay,
    _solved_with_clarabel,
)

__all__ = [
    "SaturatedCertificate",
    "SaturatedRazumikhinProblem",
    "saturated_razumikhin_feedback",
    "saturated_domain",
    "saturated_razumikhin_matrix",
]

#: the margin ``eps`` of (S1), relative to ``diag(S, S, W)``
_MARGIN = 1e-3


def saturated_razumikhin_matrix(A0, A1, B, S, X, Z, W, alpha) -> np.ndarray:
    """The matrix of (S1), computed with numpy from the data.

    Parameters
    ----------
    A0, A1, B : ndarray
        The system (``B`` already scaled to inputs of unit bound, or not: (S1) is linear in it).
    S, X, Z : ndarray
        The LMI's variables, ``X = F S`` and ``Z = G S``.
    W : ndarray, shape (m,)
        The diagonal of ``T^-1``.
    alpha : float
        The Razumikhin rate.

    Returns
    -------
    ndarray
        The symmetric matrix that (S1) requires negative definite.
    """
    d, m = A0.shape[0], B.shape[1]
    BW = B * np.asarray(W, float)[None, :]
    top_left = A0 @ S + S @ A0.T + B @ X + X.T @ B.T + alpha * S
    matrix = np.block(
        [
            [top_left, A1 @ S, Z.T - BW],
            [S @ A1.T, -alpha * S, np.zeros((d, m))],
            [Z - BW.T, np.zeros((m, d)), -2.0 * np.diag(W)],
        ]
    )
    return 0.5 * (matrix + matrix.T)


@dataclass(frozen=True)
class SaturatedCertificate:
    """A solution of (S1)-(S3): the gain, the certified domain and its checks.

    Attributes
    ----------
    F, G : ndarray, shape (m, n)
        The state feedback (in the user's input units) and the sector condition's ``G``.
    S : ndarray
        The shape of the certified domain ``{x : x^T S^-1 x <= level}``.
    sector_weights : ndarray, shape (m,)
        ``W``, the diagonal of ``T^-1`` for inputs scaled to unit bounds.
    alpha : float
        Its Razumikhin rate.
    level : float
        The certified sublevel (at most 1; below 1 where the recomputed (S2) needed it).
    fraction : float
        ``beta``: the largest multiple of ``direction`` inside the certified domain, from ``S``
        and ``level`` with numpy (``>= 1``: ``direction`` itself is certified).
    direction : ndarray
        The initial state the domain was maximised along.
    input_bound : ndarray, shape (m,)
        ``u0``.
    max_eigenvalue : float
        The largest eigenvalue of the (S1) matrix after the congruence by ``diag(S, S, W)^-1/2``
        (scale-free; negative for a valid certificate), over the system and its vertices.
    overdrive : float or None
        The bound on ``|F x| / u0`` over the domain it was designed under.
    A0, A1, B : ndarray
        The system it certifies.
    vertices : tuple
        Further ``(A0, A1, B)`` it certifies (a polytope's vertices).
    """

    F: np.ndarray
    G: np.ndarray
    S: np.ndarray
    sector_weights: np.ndarray
    alpha: float
    level: float
    fraction: float
    direction: np.ndarray
    input_bound: np.ndarray
    max_eigenvalue: float
    overdrive: float | None
    A0: np.ndarray = field(repr=False)
    A1: np.ndarray = field(repr=False)
    B: np.ndarray = field(repr=False)
    vertices: tuple = field(default=(), repr=False)

    def domain_value(self, x) -> np.ndarray:
        """``x^T S^-1 x / level`` for each row of ``x`` (at most 1: inside the certified domain).

        Parameters
        ----------
        x : array_like, shape (n,) or (k, n)

        Returns
        -------
        ndarray
            One value per row.
        """
        points = np.atleast_2d(np.asarray(x, float))
        return np.einsum("ij,ij->i", points, np.linalg.solve(self.S, points.T).T) / self.level

    def verify(self) -> bool:
        """Recompute (S1) at every system, ``S > 0`` and the domain inside ``S(u0)`` with numpy.

        Returns
        -------
        bool
            True when (S1) holds strictly and the recomputed level is the stored one.
        """
        systems = [(self.A0, self.A1, self.B), *self.vertices]
        worst, level = _checked(self.S, self.F, self.G, self.sector_weights, self.alpha, systems, self.input_bound)
        return bool(worst < 0 and math.isclose(level, self.level, rel_tol=1e-9))


def _checked(S, F, G, W, alpha, systems, input_bound) -> tuple[float, float]:
    """``(largest eigenvalue of the congruent (S1), level)`` from the matrices alone.

    ``F``, ``G`` and the systems' ``B`` are in user units; (S1) is posed for inputs scaled to unit
    bounds. The level is the largest ``c <= 1`` whose sublevel set of ``x^T S^-1 x`` lies in
    ``S(u0)`` (``max of |(F - G)_i x|^2 on the ellipsoid = (F - G)_i S (F - G)_i^T``)."""
    S = 0.5 * (S + S.T)
    if np.min(np.linalg.eigvalsh(S)) <= 0 or np.min(W) <= 0:
        return math.inf, 0.0
    u0 = np.asarray(input_bound, float)
    X, Z = (F / u0[:, None]) @ S, (G / u0[:, None]) @ S
    n = S.shape[0]
    weights = np.zeros((2 * n + W.size, 2 * n + W.size))
    weights[:n, :n] = weights[n : 2 * n, n : 2 * n] = S
    weights[2 * n :, 2 * n :] = np.diag(W)
    L_inv = np.linalg.inv(np.linalg.cholesky(weights))
    worst = max(
        float(
            np.max(np.linalg.eigvalsh(L_inv @ saturated_razumikhin_matrix(A0, A1, B * u0, S, X, Z, W, alpha) @ L_inv.T))
        )
        for A0, A1, B in systems
    )
    reach = np.einsum("ij,jk,ik->i", X - Z, np.linalg.inv(S), X - Z)
    level = min([1.0] + [1.0 / r for r in reach if r > 0])
    return worst, float(level)


class SaturatedRazumikhinProblem:
    """The cvxpy problem (S1)-(S3) for one system (and its vertices), built once and solved for any
    ``alpha`` (a ``cvxpy.Parameter``; the problem is DPP).

    Parameters
    ----------
    sys : LinearDDE
        A single-delay system with ``B`` (``m`` inputs).
    input_bound : float or array_like, shape (m,)
        ``u0 > 0``, each input's saturation level.
    direction : array_like, shape (n,)
        ``d``: the initial state along which the certified domain is maximised (not zero).
    vertices : sequence of LinearDDE
        Further systems at which the same certificate must hold.
    overdrive : float, optional
        ``k >= 1``: ``|F x|_i <= k u0_i`` on the domain.
    gain : array_like, shape (m, n), optional
        A given ``F``: the problem then finds the largest certified domain of that saturated law
        (``X = F S / u0``) instead of designing one.

    Raises
    ------
    ArgumentError
        A bound that is not positive, a direction of the wrong size or zero, ``overdrive < 1``, a
        gain of the wrong shape or not finite.
    """

    def __init__(self, sys: LinearDDE, input_bound, direction, *, vertices=(), overdrive=None, gain=None):
        import cvxpy as cp

        A0, A1, B = _single_delay(sys)
        n, m = A0.shape[0], B.shape[1]
        self.input_bound = _bounds(input_bound, m)
        self.direction = _direction(direction, n)
        self.overdrive = None if overdrive is None else check_real("overdrive", overdrive, positive=True)
        if self.overdrive is not None and self.overdrive < 1:
            raise ArgumentError(f"overdrive must be >= 1 (1: no saturation inside the domain), got {overdrive!r}")
        self.systems = [(A0, A1, B)] + [_single_delay(v) for v in vertices]
        self._S = S = cp.Variable((n, n), symmetric=True)
        self.gain = None if gain is None else _gain(gain, m, n)
        self._X = X = cp.Variable((m, n)) if self.gain is None else (self.gain / self.input_bound[:, None]) @ S
        self._Z = Z = cp.Variable((m, n))
        self._W = W = cp.Variable(m)
        self._beta = beta = cp.Variable()
        self._alpha = alpha = cp.Parameter(nonneg=True)
        constraints = [W >= 0]
        for Ai0, Ai1, Bi in self.systems:
            constraints.append(_s1(Ai0, Ai1, Bi * self.input_bound[None, :], S, X, Z, W, alpha) << 0)
        for i in range(m):
            constraints.append(_sym(cp.bmat([[S, (X[i] - Z[i])[:, None]], [(X[i] - Z[i])[None, :], np.eye(1)]])) >> 0)
            if self.overdrive is not None:
                cap = np.array([[self.overdrive**2]])
                constraints.append(_sym(cp.bmat([[S, X[i][:, None]], [X[i][None, :], cap]])) >> 0)
        d = self.direction[:, None]
        constraints.append(_sym(cp.bmat([[np.eye(1), beta * d.T], [beta * d, S]])) >> 0)
        self._problem = cp.Problem(cp.Maximize(beta), constraints)

    def solve(self, alpha: float) -> tuple[SaturatedCertificate | None, str]:
        """Solve at ``alpha``; ``(certificate or None, status)``.

        Parameters
        ----------
        alpha : float
            The Razumikhin rate (> 0).

        Returns
        -------
        (SaturatedCertificate or None, str)
            The certificate and the solver's status. A solution the solver calls optimal, or
            optimal to reduced accuracy, is kept only when its matrices pass the check with numpy
            (:meth:`SaturatedCertificate.verify`); otherwise ``None`` and the reason.
        """
        import cvxpy as cp

        self._alpha.value = float(alpha)
        failure = _solved_with_clarabel(self._problem)
        if failure:
            return None, failure
        status = str(self._problem.status)
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or self._S.value is None:
            return None, status
        certificate, verdict = self._certificate(float(alpha))
        return certificate, status if certificate is not None else f"{status}, but {verdict}"

    def _certificate(self, alpha):
        S = 0.5 * (self._S.value + self._S.value.T)
        W = np.maximum(np.asarray(self._W.value, float).reshape(-1), 0.0)
        u0 = self.input_bound
        F = u0[:, None] * np.linalg.solve(S.T, np.asarray(self._X.value).T).T if self.gain is None else self.gain
        G = u0[:, None] * np.linalg.solve(S.T, np.asarray(self._Z.value).T).T
        worst, level = _checked(S, F, G, W, alpha, self.systems, u0)
        if not (worst < 0 and level > 0):
            return None, f"the recomputed (S1) fails (largest eigenvalue {worst:.3e})"
        d = self.direction
        fraction = math.sqrt(level / float(d @ np.linalg.solve(S, d)))
        A0, A1, B = self.systems[0]
        certificate = SaturatedCertificate(
            F=F,
            G=G,
            S=S,
            sector_weights=W,
            alpha=alpha,
            level=level,
            fraction=fraction,
            direction=d,
            input_bound=u0,
            max_eigenvalue=worst,
            overdrive=self.overdrive,
            A0=A0,
            A1=A1,
            B=B,
            vertices=tuple(self.systems[1:]),
        )
        return certificate, ""


def _sym(matrix):
    return 0.5 * (matrix + matrix.T)


def _s1(A0, A1, B, S, X, Z, W, alpha):
    """(S1) with its margin, as a cvxpy expression (``B`` for unit input bounds)."""
    import cvxpy as cp

    n, m = A0.shape[0], B.shape[1]
    BW = B @ cp.diag(W)
    top_left = A0 @ S + S @ A0.T + B @ X + X.T @ B.T + (alpha + _MARGIN) * S
    matrix = cp.bmat(
        [
            [top_left, A1 @ S, Z.T - BW],
            [S @ A1.T, -(alpha - _MARGIN) * S, np.zeros((n, m))],
            [Z - BW.T, np.zeros((m, n)), (_MARGIN - 2.0) * cp.diag(W)],
        ]
    )
    return _sym(matrix)


def _bounds(input_bound, m: int) -> np.ndarray:
    bounds = np.atleast_1d(np.asarray(input_bound, dtype=float)).reshape(-1)
    if bounds.size == 1:
        bounds = np.repeat(bounds, m)
    if bounds.size != m or not np.all(np.isfinite(bounds)) or not np.all(bounds > 0):
        raise ArgumentError(f"input_bound must be {m} finite positive saturation level(s), got {input_bound!r}")
    return bounds


def _gain(gain, m: int, n: int) -> np.ndarray:
    F = np.asarray(gain, dtype=float)
    if F.ndim == 1 and m == 1:
        F = F[None, :]
    if F.shape != (m, n) or not np.all(np.isfinite(F)):
        raise ArgumentError(f"gain must be a finite {m} x {n} matrix, got {gain!r}")
    return F


def _direction(direction, n: int) -> np.ndarray:
    d = np.asarray(direction, dtype=float).reshape(-1)
    if d.size != n or not np.all(np.isfinite(d)) or not np.any(d != 0):
        raise ArgumentError(f"direction must be a nonzero finite state of size {n}, got {direction!r}")
    return d


def saturated_razumikhin_feedback(
    sys: LinearDDE,
    input_bound,
    direction,
    *,
    alpha_range=(1e-3, 20.0),
    grid: int = 12,
    iterations: int = 14,
    alpha_tol: float = 1e-2,
    vertices=(),
    overdrive: float | None = None,
) -> tuple[SaturatedCertificate, LineSearch]:
    """The saturated state feedback with the largest certified domain along ``direction``.

    Line search over ``alpha`` (as :func:`~stickslip_ctrl.synthesis.lmi.razumikhin_state_feedback`:
    ``grid`` log-spaced values, then a bounded Brent search on ``log(alpha)`` in the best one's
    bracket) of the largest ``beta`` of (S1)-(S3) (module docstring). The record's trials carry
    ``1 / beta`` as their objective (what the search minimises; +inf where infeasible).

    For one input the best domain this can certify is reached by a gain that does not saturate
    inside it: an ellipsoid that some saturated linear feedback makes contractively invariant is
    made so by an unsaturated one too (Hu and Lin, Systems & Control Letters 39, 2000). The sector
    condition then certifies more than the linear region only for a given gain
    (:func:`saturated_domain`).

    Parameters
    ----------
    sys : LinearDDE
        A single-delay system ``x' = A0 x + A1 x(t - tau) + B u``.
    input_bound : float or array_like
        ``u0``: the input is ``sat(F x)``, each entry clipped to ``[-u0_i, u0_i]``.
    direction : array_like
        The initial state whose multiple the domain should hold.
    alpha_range : (float, float)
        The grid's range.
    grid : int
        Log-spaced grid points (>= 2).
    iterations : int
        The refinement's budget.
    alpha_tol : float
        Its relative tolerance.
    vertices : sequence of LinearDDE
        Further systems the certificate must hold at (a polytope's vertices; any bounded delay).
    overdrive : float, optional
        ``k >= 1``: the unsaturated command stays within ``k u0`` on the domain.

    Returns
    -------
    (SaturatedCertificate, LineSearch)

    Raises
    ------
    ArgumentError
        Bad bounds, direction, range or overdrive.
    LMIInfeasibleError
        No ``alpha`` of the grid gave a verified certificate (the statuses are attached).
    """
    problem = SaturatedRazumikhinProblem(sys, input_bound, direction, vertices=vertices, overdrive=overdrive)
    return _largest_domain(problem, alpha_range, grid, iterations, alpha_tol)


def saturated_domain(
    sys: LinearDDE,
    gain,
    input_bound,
    direction,
    *,
    alpha_range=(1e-3, 20.0),
    grid: int = 12,
    iterations: int = 14,
    alpha_tol: float = 1e-2,
    vertices=(),
) -> tuple[SaturatedCertificate, LineSearch]:
    """The largest certified domain along ``direction`` of the given saturated law ``u = sat(F x)``.

    The analysis counterpart of :func:`saturated_razumikhin_feedback`: ``F`` is fixed, and
    (S1)-(S3) are LMIs in ``(S, Z, W, beta)``. Where ``F`` is large the linear region
    ``|F x| <= u0`` is small, and the sector condition certifies a domain on which the law
    saturates.

    Parameters
    ----------
    sys : LinearDDE
        A single-delay system with ``B``.
    gain : array_like, shape (m, n)
        ``F``.
    input_bound, direction, alpha_range, grid, iterations, alpha_tol, vertices
        As for :func:`saturated_razumikhin_feedback`.

    Returns
    -------
    (SaturatedCertificate, LineSearch)

    Raises
    ------
    ArgumentError
        Bad bounds, direction, gain or range.
    LMIInfeasibleError
        No ``alpha`` of the grid certified any domain (for example, ``F`` does not stabilise the
        unsaturated loop for every bounded delay).
    """
    problem = SaturatedRazumikhinProblem(sys, input_bound, direction, vertices=vertices, gain=gain)
    return _largest_domain(problem, alpha_range, grid, iterations, alpha_tol)


def _largest_domain(problem, alpha_range, grid, iterations, alpha_tol):
    """The line search over ``alpha`` of the largest ``beta`` (see :func:`saturated_razumikhin_feedback`)."""
    (lo, hi), logs = _alpha_grid(alpha_range, grid)
    iterations = check_count("iterations", iterations, minimum=0)
    started = time.perf_counter()
    tried: list[LMITrial] = []
    found: dict[float, SaturatedCertificate] = {}

    def evaluate(log_alpha: float) -> float:
        certificate, status = problem.solve(math.exp(log_alpha))
        value = math.inf if certificate is None else 1.0 / certificate.fraction
        tried.append(LMITrial(math.exp(log_alpha), 1.0, status, value))
        if certificate is not None:
            found[log_alpha] = certificate
        return value

    values = [evaluate(v) for v in logs]
    if not found:
        raise LMIInfeasibleError(
            f"the saturated LMI (S1)-(S3) gave no verified certificate for any alpha on [{lo:g}, {hi:g}] "
            f"({logs.size} log-spaced values): statuses {sorted({t.status for t in tried})}",
            [(t.alpha, t.status) for t in tried],
        )
    if iterations:
        _refined_in_bracket(evaluate, logs, values, iterations, alpha_tol)
    best = max(found, key=lambda v: found[v].fraction)
    tolerance = math.log1p(float(alpha_tol))
    logs_tried = [math.log(t.alpha) for t in tried]
    below, above = [v for v in logs_tried if v < best], [v for v in logs_tried if v > best]
    low, high = (max(below) if below else best), (min(above) if above else best)
    at_edge = best - logs[0] < tolerance or logs[-1] - best < tolerance
    closed = bool(below and above) and (high - low) <= tolerance and not at_edge
    bracket = f"alpha bracket [{math.exp(low):.6g}, {math.exp(high):.6g}]"
    if at_edge:
        message = f"the best alpha {math.exp(best):.6g} lies at the edge of alpha_range {alpha_range!r}: widen it"
    elif closed:
        message = f"{bracket} closed to {alpha_tol:g} (relative)"
    else:
        message = f"{bracket} still wider than {alpha_tol:g} after {iterations} iterations"
    record = LineSearch(
        trials=tuple(tried),
        seconds=time.perf_counter() - started,
        best_alpha=math.exp(best),
        bracket=(math.exp(low), math.exp(high)),
        converged=closed,
        message=message,
    )
    return found[best], record
