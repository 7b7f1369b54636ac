"""Minimisation of nonsmooth, locally Lipschitz functions: BFGS, then gradient sampling.

The method of HANSO (Lewis & Overton, *Nonsmooth optimization via quasi-Newton methods*,
Math. Program. 141, 2013; Burke, Lewis & Overton, *A robust gradient sampling algorithm for
nonsmooth, nonconvex optimization*, SIAM J. Optim. 15, 2005):

1. BFGS with an inexact line search satisfying the Armijo and *weak* Wolfe conditions, which
   copes with functions that are smooth almost everywhere and usually gets close to a nonsmooth
   minimiser fast;
2. gradient sampling for the end game: gradients at ``m`` random points in a ball of radius
   ``eps`` around the iterate; the minimum-norm element of their convex hull is a descent
   direction, and its norm a stationarity measure. ``eps`` shrinks when the measure is small,
   and the run stops when it is small at the smallest radius.

Nothing here knows about delay equations or drilling: the objective is any callable
``f(x) -> (value, gradient)`` on a flat vector.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import nnls

from .._checks import check_seed
from ..errors import ArgumentError

__all__ = ["NonsmoothResult", "minimize_nonsmooth", "min_norm_in_hull"]

Objective = Callable[[np.ndarray], tuple[float, np.ndarray]]


@dataclass(frozen=True)
class NonsmoothResult:
    """Outcome of :func:`minimize_nonsmooth`.

    ``history`` has one row per accepted iterate: (phase 0 = BFGS / 1 = sampling, value,
    stationarity measure or gradient norm, sampling radius or nan).

    Attributes
    ----------
    x : ndarray
        The minimiser found.
    value : float
        ``f(x)``.
    stationarity : float
        The last stationarity measure (the minimum-norm sampled gradient).
    radius : float
        The last sampling radius.
    converged : bool
        Stationary at the smallest radius within the tolerance.
    message : str
        Why the search ended (a budget, stationarity, no progress).
    evaluations, bfgs_iterations, sampling_iterations : int
        The work done.
    seconds : float
        Wall time.
    history : ndarray
        One row per accepted iterate, as above.
    """

    x: np.ndarray
    value: float
    stationarity: float
    radius: float
    converged: bool
    message: str
    evaluations: int
    bfgs_iterations: int
    sampling_iterations: int
    seconds: float
    history: np.ndarray = field(repr=False)


def min_norm_in_hull(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The minimum-norm point ``G^T lam`` of the convex hull of the rows of ``G``, and ``lam``.

    Solved as nonnegative least squares with the simplex constraint ``sum(lam) = 1`` appended as
    a heavily weighted row (exact up to about ``1/weight``).

    Parameters
    ----------
    G : ndarray, shape (m, n)
        The points (rows).

    Returns
    -------
    point : ndarray, shape (n,)
        The minimum-norm point of the hull.
    lam : ndarray, shape (m,)
        Its convex weights.
    """
    G = np.asarray(G, dtype=float)
    scale = max(1.0, float(np.max(np.abs(G))))
    weight = 1e4 * scale
    A = np.vstack([G.T, weight * np.ones((1, G.shape[0]))])
    b = np.zeros(A.shape[0])
    b[-1] = weight
    lam, _ = nnls(A, b, maxiter=50 * G.shape[0])
    lam = lam / lam.sum()
    return G.T @ lam, lam


def _weak_wolfe(f: Objective, x, value, grad, d, c1=1e-4, c2=0.9, max_steps=60):
    """Bisection-doubling line search for the Armijo and weak Wolfe conditions (Lewis-Overton)."""
    slope = float(grad @ d)
    lo, hi, t = 0.0, math.inf, 1.0
    evaluations = 0
    for _ in range(max_steps):
        xt = x + t * d
        ft, gt = f(xt)
        evaluations += 1
        if not math.isfinite(ft) or ft > value + c1 * t * slope:
            hi = t
        elif float(gt @ d) < c2 * slope:
            lo = t
        else:
            return t, xt, ft, gt, evaluations, True
        t = 0.5 * (lo + hi) if hi < math.inf else 2.0 * lo
    return 0.0, x, value, grad, evaluations, False


def minimize_nonsmooth(
    f: Objective,
    x0,
    *,
    seed: int = 0,
    bfgs_max_iter: int = 300,
    radii=(1e-2, 1e-3, 1e-4, 1e-5, 1e-6),
    samples: int | None = None,
    stationarity_tol: float = 1e-6,
    sampling_max_iter: int = 100,
    max_evaluations: int | None = None,
    time_limit: float | None = None,
    relative_stationarity: bool = False,
) -> NonsmoothResult:
    """Minimise ``f`` from ``x0``: BFGS with weak-Wolfe line search, then gradient sampling.

    Parameters
    ----------
    f : callable returning ``(value, gradient)``; ``value`` may be ``inf`` where undefined.
    seed : seeds the sampling, so runs are reproducible.
    radii : the sampling radii, relative to ``max(1, ||x||)``, tried from the first to the last.
    samples : gradients sampled per iteration (default ``2 n``, besides the iterate's own).
    stationarity_tol : stop a radius once the minimum-norm sampled gradient is below this.
    max_evaluations : budget of objective evaluations (deterministic, unlike ``time_limit``).
    time_limit : wall-clock budget in seconds (results then depend on the machine's speed).
    relative_stationarity : measure stationarity as the minimum-norm sampled gradient over the
        largest sampled gradient's norm (scale-free; 1 at a smooth non-stationary point). Use it
        where gradients are unbounded near the minimiser, as the spectral abscissa's are at a
        multiple root.

    With ``radii=()`` only the BFGS phase runs (``converged`` is then False: no stationarity is measured).

    Returns
    -------
    NonsmoothResult

    Raises
    ------
    ArgumentError
        A non-finite ``x0``, a bad ``samples``, or an objective not finite at ``x0``.
    """
    x = np.array(x0, dtype=float).ravel()
    if x.size == 0 or not np.all(np.isfinite(x)):
        raise ArgumentError("x0 must be a non-empty array of finite numbers")
    if samples is not None and (int(samples) != samples or samples < 1):
        raise ArgumentError(f"samples must be a positive integer, got {samples!r}")
    n = x.size
    m = int(samples) if samples is not None else 2 * n
    rng = np.random.default_rng(check_seed("seed", seed))
    started = time.perf_counter()
    value, grad = f(x)
    evaluations = 1
    if not math.isfinite(value):
        raise ArgumentError("the objective is not finite at x0")
    history = []

    def out_of_time():
        return (time_limit is not None and time.perf_counter() - started > time_limit) or (
            max_evaluations is not None and evaluations >= max_evaluations
        )

    # --- phase 1: BFGS --------------------------------------------------------------------------
    H = np.eye(n) / max(1.0, float(np.linalg.norm(grad)))
    bfgs_iterations = 0
    for _ in range(bfgs_max_iter):
        if out_of_time():
            break
        d = -H @ grad
        if float(grad @ d) >= 0:  # not a descent direction: restart from steepest descent
            H = np.eye(n) / max(1.0, float(np.linalg.norm(grad)))
            d = -H @ grad
        t, x_new, v_new, g_new, used, ok = _weak_wolfe(f, x, value, grad, d)
        evaluations += used
        if not ok or v_new >= value:
            break
        s, y = x_new - x, g_new - grad
        x, value, grad = x_new, v_new, g_new
        bfgs_iterations += 1
        history.append((0, value, float(np.linalg.norm(grad)), math.nan))
        sy = float(s @ y)
        if sy > 1e-12 * float(np.linalg.norm(s) * np.linalg.norm(y)):
            rho = 1.0 / sy
            V = np.eye(n) - rho * np.outer(s, y)
            H = V @ H @ V.T + rho * np.outer(s, s)
        if np.linalg.norm(s) <= 1e-14 * max(1.0, np.linalg.norm(x)):
            break

    # --- phase 2: gradient sampling ---------------------------------------------------------
    sampling_iterations = 0
    stationarity, radius, timed_out = math.inf, math.nan, False
    for relative in radii:
        radius = float(relative) * max(1.0, float(np.linalg.norm(x)))
        stationarity = math.inf
        for _ in range(sampling_max_iter):
            if out_of_time():
                timed_out = True
                break
            directions = rng.normal(size=(m, n))
            directions /= np.linalg.norm(directions, axis=1, keepdims=True)
            points = x + radius * directions * rng.uniform(size=(m, 1)) ** (1.0 / n)
            grads = [grad]
            for p in points:
                v, g = f(p)
                evaluations += 1
                if math.isfinite(v):
                    grads.append(g)
            grads = np.array(grads)
            g_min, _ = min_norm_in_hull(grads)
            stationarity = float(np.linalg.norm(g_min))
            if relative_stationarity:
                stationarity /= max(float(np.max(np.linalg.norm(grads, axis=1))), np.finfo(float).tiny)
            history.append((1, value, stationarity, radius))
            sampling_iterations += 1
            if stationarity <= stationarity_tol:
                break  # stationary at this radius: shrink it
            step, accepted = 1.0, False
            for _ in range(50):
                trial = x - step * g_min
                v_trial, g_trial = f(trial)
                evaluations += 1
                if math.isfinite(v_trial) and v_trial < value - 1e-6 * step * stationarity**2:
                    accepted = True
                    break
                step *= 0.5
            if not accepted:
                break  # no descent along the sampled direction at this radius: shrink it
            x, value, grad = trial, v_trial, g_trial
        if timed_out:
            break
    converged = not timed_out and stationarity <= stationarity_tol
    if timed_out:
        message = "evaluation or time budget reached"
    elif not len(radii):
        message = "BFGS only (no sampling phase, stationarity not measured)"
    elif converged:
        message = "stationary at the smallest sampling radius"
    else:
        message = "no further descent at the smallest sampling radius; stationarity tolerance not met"
    return NonsmoothResult(
        x=x,
        value=float(value),
        stationarity=stationarity,
        radius=radius,
        converged=converged,
        message=message,
        evaluations=evaluations,
        bfgs_iterations=bfgs_iterations,
        sampling_iterations=sampling_iterations,
        seconds=time.perf_counter() - started,
        history=np.array(history, dtype=float).reshape(-1, 4),
    )
