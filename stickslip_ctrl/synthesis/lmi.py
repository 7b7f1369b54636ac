"""Razumikhin state-feedback synthesis, Theorem 1 (37), posed in cvxpy and solved by Clarabel.

For ``x' = A0 x + A1 x(t - tau(t)) + B u`` with any bounded delay, ``u = F x`` with
``F = X S^-1`` is stabilising (Lemma 1, (36)) when ``S = S^T > 0``, ``X`` and ``alpha > 0`` satisfy

    M(S, X; alpha) = [[A0 S + S A0^T + B X + X^T B^T + alpha S,  A1 S],
                      [S A1^T,                                  -alpha S]]  < 0.          (37)

For fixed ``alpha`` this is an LMI. It is homogeneous in ``(S, X)``, so we normalise ``S >= I``
and keep the gain moderate by minimising ``mu`` subject to ``[[mu I, X], [X^T, S]] >= 0``, which
gives ``X S^-1 X^T <= mu I`` and, with ``S >= I``, ``||F||_2^2 <= mu``. A small gain keeps the
closed loop slow, as Remark 2 asks (the averaging behind the design model needs the torsional
dynamics slower than the axial limit cycle). ``alpha`` is line-searched: a coarse logarithmic
grid brackets the best objective, then a bounded Brent search (``scipy.optimize.minimize_scalar``)
refines it. Any solver status
other than optimal, or a solver exception, counts as infeasible at that ``alpha``; the returned
gain is re-verified from the matrices alone.

Generic control mathematics: nothing here knows about drilling.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from scipy.optimize import minimize_scalar

from .._checks import check_count
from ..dde import LinearDDE
from ..errors import ArgumentError, ArgumentTypeError, NumericalError

__all__ = [
    "RazumikhinCertificate",
    "LMIInfeasibleError",
    "LMITrial",
    "LineSearch",
    "razumikhin_matrix",
    "solve_razumikhin_lmi",
    "RazumikhinProblem",
    "razumikhin_state_feedback",
]

_MARGIN = 1e-6  # strictness of the LMIs, relative to the scale of the data


class LMIInfeasibleError(NumericalError):
    """No ``alpha`` tried made (37) feasible; ``tried`` lists ``(alpha, status)`` pairs."""

    def __init__(self, message: str, tried: list[tuple[float, str]]):
        super().__init__(message)
        self.tried = tried


class LMITrial(NamedTuple):
    """One LMI solve of the line search: ``alpha``, the input scaling, the solver status and the
    objective (the bound on ``||F||_2``, or ``d^T S d`` for the domain objective; +inf if infeasible)."""

    alpha: float
    input_scale: float
    status: str
    objective: float


@dataclass(frozen=True, repr=False)
class LineSearch:
    """The line search over ``alpha`` of :func:`razumikhin_state_feedback`.

    ``trials``: every solve, in order; ``best_alpha``: that of the returned certificate;
    ``bracket``: an interval of ``alpha`` holding the line search's minimiser; ``converged``: the
    search closed to ``alpha_tol`` (relative) around a minimum inside the grid; ``message``: how
    it ended; ``seconds``: its wall time.

    Attributes
    ----------
    trials : tuple of LMITrial
    seconds, best_alpha : float
    bracket : (float, float)
    converged : bool
    message : str
        As above.
    """

    trials: tuple[LMITrial, ...]
    seconds: float
    best_alpha: float
    bracket: tuple[float, float]
    converged: bool
    message: str

    _OLD_KEYS = {
        "tried": "trials",
        "seconds": "seconds",
        "best_alpha": "best_alpha",
        "bracket": "bracket",
        "converged": "converged",
        "message": "message",
    }

    def __getitem__(self, key: str):
        """Deprecated dictionary access (``record["tried"]``), kept for one release."""
        if key not in self._OLD_KEYS:
            raise KeyError(key)
        warnings.warn(
            f"record[{key!r}] is deprecated; use record.{self._OLD_KEYS[key]}", DeprecationWarning, stacklevel=2
        )
        return getattr(self, self._OLD_KEYS[key])

    def __repr__(self) -> str:
        return (
            f"LineSearch({len(self.trials)} trials, best_alpha={self.best_alpha:.6g}, "
            f"converged={self.converged}, seconds={self.seconds:.3g})"
        )


def razumikhin_matrix(A0, A1, B, S, X, alpha) -> np.ndarray:
    """The matrix of (37), computed with numpy from the data.

    Parameters
    ----------
    A0, A1, B : ndarray
        The design model.
    S, X : ndarray
        The LMI's variables.
    alpha : float
        The Razumikhin rate.

    Returns
    -------
    ndarray
        The symmetric matrix that (37) requires negative definite.
    """
    top_left = A0 @ S + S @ A0.T + B @ X + X.T @ B.T + alpha * S
    return np.block([[top_left, A1 @ S], [S @ A1.T, -alpha * S]])


@dataclass(frozen=True)
class RazumikhinCertificate:
    """A solution of (37): ``S``, ``X``, ``alpha``, the gain ``F = X S^-1`` and the check.

    ``max_eigenvalue`` is the largest eigenvalue of the (37) matrix recomputed with numpy
    (negative for a valid certificate); ``min_eigenvalue_S`` that of ``S`` (positive).

    Attributes
    ----------
    S, X : ndarray
        The solution.
    alpha : float
        Its rate.
    F : ndarray, shape (1, 4)
        The gain ``X S^-1``.
    objective : float
        The bound on ``||F||_2`` (or the domain objective).
    max_eigenvalue, min_eigenvalue_S : float
        The checks above.
    A0, A1, B : ndarray
        The model it certifies.
    vertices : tuple
        Further models it certifies.
    """

    S: np.ndarray
    X: np.ndarray
    alpha: float
    F: np.ndarray
    objective: float
    max_eigenvalue: float
    min_eigenvalue_S: float
    A0: np.ndarray = field(repr=False)
    A1: np.ndarray = field(repr=False)
    B: np.ndarray = field(repr=False)
    #: for a polytopic certificate, the ``(A0, A1, B)`` of every vertex (37) holds at
    vertices: tuple = field(default=(), repr=False)

    def max_eigenvalue_at(self, A0, A1, B) -> float:
        """The largest eigenvalue of the (37) matrix of these ``(S, X, alpha)`` for another system."""
        M = razumikhin_matrix(np.asarray(A0), np.asarray(A1), np.asarray(B), self.S, self.X, self.alpha)
        return float(np.max(np.linalg.eigvalsh(0.5 * (M + M.T))))

    def certified_interval(self, dA0, dA1, dB) -> tuple[float, float]:
        """The ``t`` interval where (37) holds, with these ``(S, X, alpha)``, at ``(A0 + t dA0, A1 + t dA1, B + t dB)``.

        The matrix of (37) is affine in ``t``: ``M(t) = M0 + t M1`` with ``M0 < 0``. With
        ``-M0 = L L^T``, ``M(t) < 0`` exactly when ``t lambda < 1`` for every eigenvalue ``lambda``
        of ``K = L^-1 M1 L^-T``; so the interval is ``(1 / lambda_min, 1 / lambda_max)`` (infinite
        where no eigenvalue has that sign). Computed from the stored matrices with numpy.
        """
        M0 = razumikhin_matrix(self.A0, self.A1, self.B, self.S, self.X, self.alpha)
        M1 = razumikhin_matrix(
            np.asarray(dA0, float), np.asarray(dA1, float), np.asarray(dB, float), self.S, self.X, 0.0
        )
        L = np.linalg.cholesky(-0.5 * (M0 + M0.T))
        Linv = np.linalg.inv(L)
        eigenvalues = np.linalg.eigvalsh(Linv @ (0.5 * (M1 + M1.T)) @ Linv.T)
        low = 1.0 / eigenvalues.min() if eigenvalues.min() < 0 else -math.inf
        high = 1.0 / eigenvalues.max() if eigenvalues.max() > 0 else math.inf
        return float(low), float(high)

    def verify(self, tol: float = 0.0) -> bool:
        """Recompute (37) (at every vertex, for a polytopic certificate) and ``S > 0``; True if all hold strictly."""
        systems = [(self.A0, self.A1, self.B), *self.vertices]
        F_again = np.linalg.solve(self.S.T, self.X.T).T
        return (
            all(self.max_eigenvalue_at(*system) < -tol for system in systems)
            and bool(np.min(np.linalg.eigvalsh(0.5 * (self.S + self.S.T))) > tol)
            and bool(np.allclose(F_again, self.F, rtol=1e-9, atol=1e-12))
        )

    def domain_level(self, direction, bound: float) -> float:
        """Largest ``c`` with ``{x : x^T S^-1 x <= c}`` inside ``{x : direction^T x > -bound}``.

        The maximum of ``|direction^T x|`` on that ellipsoid is ``sqrt(c direction^T S direction)``.
        """
        d = np.asarray(direction, dtype=float)
        return float(bound**2 / (d @ self.S @ d))

    def domain_radius(self, direction, bound: float) -> float:
        """Radius of the largest ball about 0 inside the certified sublevel set of :meth:`domain_level`."""
        level = self.domain_level(direction, bound)
        return float(math.sqrt(level * np.min(np.linalg.eigvalsh(self.S))))


def _single_delay(sys: LinearDDE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if not isinstance(sys, LinearDDE):
        raise ArgumentTypeError(f"the design model must be a LinearDDE, got {type(sys).__name__}")
    if sys.B is None:
        raise ArgumentError("the design model needs an input matrix B")
    if len(sys.delays) != 1:
        raise ArgumentError(f"Theorem 1 is for one delayed term; the model has {len(sys.delays)}")
    return sys.A0, sys.delays[0][0], sys.B


def solve_razumikhin_lmi(
    sys: LinearDDE,
    alpha: float,
    *,
    input_scale: float = 1.0,
    vertices=(),
    domain_direction=None,
    gain_bound: float | None = None,
) -> tuple[RazumikhinCertificate | None, str]:
    """Solve (37) with the gain bound for one ``alpha``; returns ``(certificate or None, status)``.

    ``input_scale`` ``k`` poses the problem for the scaled input ``u/k`` (``B -> k B``), which keeps
    the numbers of order one when the gain is large; the certificate is returned unscaled.
    ``vertices``: further single-delay ``LinearDDE`` systems at which the same ``(S, X)`` must satisfy
    (37) (a polytopic certificate, see :func:`razumikhin_state_feedback`).

    With ``domain_direction`` ``d`` (and ``gain_bound``), the objective is the certified domain
    instead of the gain: minimise ``d^T S d`` subject to ``||F||_2 <= gain_bound``. The certified
    set ``x^T S^-1 x <= b^2 / (d^T S d)`` (the largest sublevel set clear of ``d^T x = -b``) does not
    change when ``S`` is scaled, and with ``S >= I`` its inscribed ball has radius at least
    ``b / sqrt(d^T S d)``: the objective maximises that bound.

    Parameters
    ----------
    sys : LinearDDE
        A single-delay design model with ``B``.
    alpha : float
        The Razumikhin rate (> 0).
    input_scale : float
        ``k`` above.
    vertices : sequence of LinearDDE
        Further systems.
    domain_direction : array_like, optional
        ``d`` above.
    gain_bound : float, optional
        The bound with ``domain_direction``.

    Returns
    -------
    (RazumikhinCertificate or None, str)
        The certificate and the solver's status.
    """
    return RazumikhinProblem(sys, vertices=vertices, domain_direction=domain_direction).solve(
        alpha, input_scale=input_scale, gain_bound=gain_bound
    )


class RazumikhinProblem:
    """The cvxpy problem of (37) for one system (and its vertices), built once and solved for any
    ``alpha`` and input scaling: both enter as ``cvxpy.Parameter`` (the problem is DPP), so a line
    search re-solves it without posing and canonicalising it again.

    Parameters
    ----------
    sys : LinearDDE
        A single-delay design model with ``B``.
    vertices : sequence of LinearDDE
        Further systems at which the same ``(S, X)`` must satisfy (37).
    domain_direction : array_like, optional
        Minimise ``d^T S d`` under a gain bound instead of the gain bound itself
        (:func:`solve_razumikhin_lmi`).
    """

    def __init__(self, sys: LinearDDE, *, vertices=(), domain_direction=None):
        import cvxpy as cp

        A0, A1, B_true = _single_delay(sys)
        self.systems = [(A0, A1, B_true)] + [_single_delay(v) for v in vertices]
        d, m = A0.shape[0], B_true.shape[1]
        self._S = S = cp.Variable((d, d), symmetric=True)
        self._X = X = cp.Variable((m, d))
        self._mu = mu = cp.Variable()
        self._alpha = alpha = cp.Parameter(nonneg=True)
        self._scale = scale = cp.Parameter(nonneg=True)
        bound = cp.bmat([[mu * np.eye(m), X], [X.T, S]])
        constraints = [S >> np.eye(d), 0.5 * (bound + bound.T) >> 0]
        for Ai0, Ai1, Bi in self.systems:
            size = max(1.0, float(np.linalg.norm(Ai0)), float(np.linalg.norm(Ai1)))
            BX = (scale * Bi) @ X
            top_left = Ai0 @ S + S @ Ai0.T + BX + BX.T + alpha * S
            M = cp.bmat([[top_left, Ai1 @ S], [S @ Ai1.T, -alpha * S]])
            constraints.append(0.5 * (M + M.T) << -_MARGIN * size * np.eye(2 * d))
        self._mu_cap = None
        if domain_direction is None:
            self._problem = cp.Problem(cp.Minimize(mu), constraints)
        else:
            direction = np.asarray(domain_direction, float)
            self._mu_cap = cp.Parameter(nonneg=True)
            constraints.append(mu <= self._mu_cap)
            self._problem = cp.Problem(cp.Minimize(direction @ S @ direction), constraints)

    def solve(
        self, alpha: float, *, input_scale: float = 1.0, gain_bound: float | None = None
    ) -> tuple[RazumikhinCertificate | None, str]:
        """Solve at ``alpha`` for the input ``u / input_scale``; ``(certificate or None, status)``.

        Parameters
        ----------
        alpha : float
            The Razumikhin rate (> 0).
        input_scale : float
            ``k`` of :func:`solve_razumikhin_lmi`.
        gain_bound : float, optional
            The bound on ``||F||_2`` when the problem minimises the certified domain.

        Returns
        -------
        (RazumikhinCertificate or None, str)
            The certificate and the solver's status.

        Raises
        ------
        ArgumentError
            ``gain_bound`` missing for a domain problem.
        """
        import cvxpy as cp

        self._alpha.value = float(alpha)
        self._scale.value = float(input_scale)
        if self._mu_cap is not None:
            if gain_bound is None:
                raise ArgumentError("gain_bound is needed with domain_direction")
            self._mu_cap.value = (float(gain_bound) / input_scale) ** 2
        failure = _solved_with_clarabel(self._problem)
        if failure:
            return None, failure
        if self._problem.status != cp.OPTIMAL or self._S.value is None:
            return None, str(self._problem.status)
        return self._certificate(float(alpha), input_scale)

    def _certificate(self, alpha, input_scale):
        S_val = 0.5 * (self._S.value + self._S.value.T)
        X_val = np.array(self._X.value) * input_scale
        F = np.linalg.solve(S_val.T, X_val.T).T
        max_eig = max(
            float(np.max(np.linalg.eigvalsh(0.5 * (M + M.T))))
            for M in (razumikhin_matrix(Ai0, Ai1, Bi, S_val, X_val, alpha) for Ai0, Ai1, Bi in self.systems)
        )
        min_s = float(np.min(np.linalg.eigvalsh(S_val)))
        if not (max_eig < 0 and min_s > 0):
            return None, f"optimal, but the recomputed (37) fails (max eigenvalue {max_eig:.3e})"
        A0, A1, B_true = self.systems[0]
        cert = RazumikhinCertificate(
            S=S_val,
            X=X_val,
            alpha=alpha,
            F=F,
            objective=float(math.sqrt(max(self._mu.value, 0.0)) * input_scale),
            max_eigenvalue=max_eig,
            min_eigenvalue_S=min_s,
            A0=A0,
            A1=A1,
            B=B_true,
            vertices=tuple(self.systems[1:]),
        )
        return cert, "optimal"


def _alpha_grid(alpha_range, grid) -> tuple[tuple[float, float], np.ndarray]:
    """``((low, high), log-spaced grid of log(alpha))`` of a line search, the arguments checked."""
    grid = check_count("grid", grid, minimum=2)
    lo, hi = (float(a) for a in alpha_range)
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ArgumentError(f"alpha_range must be 0 < low < high < inf, got {alpha_range!r}")
    return (lo, hi), np.linspace(math.log(lo), math.log(hi), grid)


def _refined_in_bracket(evaluate, logs, values, iterations: int, alpha_tol: float):
    """The bounded Brent search (golden section with parabolic steps) of ``evaluate`` on ``log(alpha)``
    between the grid's neighbours of its best value; an infeasible ``alpha`` (+inf) counts as worse
    than every feasible one seen on the grid. Returns scipy's result."""
    k = int(np.argmin(values))
    worse = 10.0 * max(abs(v) for v in values if math.isfinite(v)) + 1.0

    def finite(log_alpha: float) -> float:
        value = evaluate(float(log_alpha))
        return value if math.isfinite(value) else worse

    return minimize_scalar(
        finite,
        bounds=(logs[max(k - 1, 0)], logs[min(k + 1, len(logs) - 1)]),
        method="bounded",
        options={"xatol": 0.25 * math.log1p(float(alpha_tol)), "maxiter": max(int(iterations), 1)},
    )


def _solved_with_clarabel(problem) -> str:
    """Solve a cvxpy problem with Clarabel, its warnings silenced; ``""``, or the solver's error as text.

    Any solver exception counts as a failed solve (the caller reports it as the status), so a line
    search treats that point as infeasible instead of stopping.
    """
    import cvxpy as cp

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            problem.solve(solver=cp.CLARABEL)
    except (cp.error.SolverError, ValueError, ArithmeticError) as exc:
        return f"solver error: {type(exc).__name__}: {exc}"
    return ""


def razumikhin_state_feedback(
    sys: LinearDDE,
    *,
    alpha_range=(1e-3, 20.0),
    grid: int = 12,
    golden_iterations: int = 14,
    alpha_tol: float = 1e-2,
    vertices=(),
    domain_direction=None,
    gain_bound: float | None = None,
) -> tuple[RazumikhinCertificate, LineSearch]:
    """Line search over ``alpha`` for the smallest gain bound; returns the best certificate and a record.

    ``vertices``: single-delay systems (beside ``sys``) at which the same ``(S, X)`` must satisfy
    (37). For fixed ``(S, X, alpha)`` the matrix of (37) is affine in ``(A0, A1, B)`` and the
    negative definite matrices form a convex cone, so (37) at every vertex of a polytope of
    ``(A0, A1, B)`` gives (37) at every point of it: one ``F`` certified for the whole set. The
    certificate holds for any bounded delay (Lemma 1), so the vertices' delays do not matter.

    ``domain_direction`` and ``gain_bound``: line-search the domain objective of
    :func:`solve_razumikhin_lmi` instead (the smallest ``d^T S d``, the largest certified domain
    along ``d``, with ``||F||_2 <= gain_bound``).

    The objective of a certificate is its bound on ``||F||_2``. A first pass with ``k = 1``, then
    ``k = 10, 100, ...`` until some ``alpha`` is feasible, sets the input scaling to the bound it
    finds; the line search then runs with that scaling: the best of ``grid`` log-spaced values and
    its neighbours bracket the minimum, and at most ``golden_iterations`` steps of a bounded Brent
    search on ``log(alpha)`` (golden section with parabolic steps, ``scipy.optimize.minimize_scalar``)
    refine it to ``alpha_tol`` (relative). The record (:class:`LineSearch`) holds every solve as a
    named row, the wall time, the final bracket and ``converged``: the search closed to
    ``alpha_tol`` around a minimum that lies inside the grid (a minimum at the grid's edge may lie
    outside ``alpha_range``).

    Parameters
    ----------
    sys : LinearDDE
        A single-delay design model with ``B``.
    alpha_range : (float, float)
        The grid's range.
    grid : int
        Log-spaced grid points.
    golden_iterations : int
        The refinement's budget.
    alpha_tol : float
        Its relative tolerance.
    vertices, domain_direction, gain_bound
        As above.

    Returns
    -------
    (RazumikhinCertificate, LineSearch)

    Raises
    ------
    LMIInfeasibleError
        No ``alpha`` of the grid is feasible (the record is attached).
    """
    if (domain_direction is None) != (gain_bound is None):
        raise ArgumentError("the domain objective needs both domain_direction and gain_bound")
    if gain_bound is not None and not (math.isfinite(gain_bound) and gain_bound > 0):
        raise ArgumentError(f"gain_bound must be finite and > 0, got {gain_bound!r}")
    (lo, hi), logs = _alpha_grid(alpha_range, grid)
    golden_iterations = check_count("golden_iterations", golden_iterations, minimum=0)
    started = time.perf_counter()
    tried: list[tuple[float, float, str, float]] = []
    cache: dict[float, RazumikhinCertificate | None] = {}
    scale = {"k": 1.0}
    problem = RazumikhinProblem(sys, vertices=vertices, domain_direction=domain_direction)

    def evaluate(log_alpha: float) -> float:
        alpha = math.exp(log_alpha)
        cert, status = problem.solve(alpha, input_scale=scale["k"], gain_bound=gain_bound)
        cache[log_alpha] = cert
        value = score(cert)
        tried.append((alpha, scale["k"], status, value))
        return value

    def score(cert):  # what the line search minimises
        if cert is None:
            return math.inf
        if domain_direction is None:
            return cert.objective
        d = np.asarray(domain_direction, float)
        return float(d @ cert.S @ d)

    values = [math.inf]
    for k in (1.0, 10.0, 100.0, 1e3, 1e4, 1e5):
        scale["k"] = k
        values = [evaluate(v) for v in logs]
        if np.any(np.isfinite(values)):
            break
    else:
        raise LMIInfeasibleError(
            f"the LMI (37) is infeasible for every alpha tried on [{lo:g}, {hi:g}] ({grid} log-spaced values, "
            f"input scalings 1 to 1e5): statuses {sorted({s for _, _, s, _ in tried})}",
            [(a, s) for a, _, s, _ in tried],
        )
    # rescale to the gain found and search again, with numbers of order one
    scale["k"] = float(min(c.objective for c in cache.values() if c is not None))
    cache.clear()
    values = [evaluate(v) for v in logs]
    if not np.any(np.isfinite(values)):
        raise LMIInfeasibleError(
            "the LMI (37) lost feasibility after rescaling the input", [(a, s) for a, _, s, _ in tried]
        )
    search = _refined_in_bracket(evaluate, logs, values, golden_iterations, alpha_tol)
    best_log = min((v for v in cache if cache[v] is not None), key=lambda v: score(cache[v]))
    # the bracket is read off the solves themselves: the nearest alphas tried on either side of the
    # best one (each with a larger objective), which hold the minimiser of a unimodal objective
    below = [v for v in cache if v < best_log]
    above = [v for v in cache if v > best_log]
    interior = bool(below and above)
    low, high = (max(below) if below else best_log), (min(above) if above else best_log)
    bracket = (math.exp(low), math.exp(high))
    closed = interior and (high - low) <= math.log1p(float(alpha_tol))
    if closed and interior:
        message = f"alpha bracket [{bracket[0]:.6g}, {bracket[1]:.6g}] closed to {alpha_tol:g} (relative)"
    elif not interior:
        message = f"the smallest bound lies at the edge of alpha_range {alpha_range!r}: widen it"
    else:
        message = (
            f"alpha bracket [{bracket[0]:.6g}, {bracket[1]:.6g}] still wider than {alpha_tol:g} after "
            f"{golden_iterations} iterations ({search.message})"
        )
    record = LineSearch(
        trials=tuple(LMITrial(*row) for row in tried),
        seconds=time.perf_counter() - started,
        best_alpha=math.exp(best_log),
        bracket=bracket,
        converged=bool(closed and interior),
        message=message,
    )
    return cache[best_log], record
