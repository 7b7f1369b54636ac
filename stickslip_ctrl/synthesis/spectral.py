"""Spectral-abscissa design (46)-(49): minimise the rightmost root of the closed loop.

``alpha(F)`` is the spectral abscissa of ``x' = (A0 + B F) x + A1 x(t - tau)`` (44) and ``beta(G)``
that of the observer error ``e' = (A0 - G C) e + A1 e(t - tau)`` (45). Both are nonsmooth at
their minimisers (several roots share the largest real part, often as a near-multiple root
where the gradient is unbounded), so they are minimised by BFGS followed by gradient sampling
(:mod:`stickslip_ctrl.optimize`), with the exact gradients of
:func:`~stickslip_ctrl.dde.state_feedback_abscissa` / :func:`~stickslip_ctrl.dde.observer_abscissa`.

How the search is set up:

* the variable is ``z = gain / gain_limit``, so that the admissible gains ``||gain||_F <= gain_limit``
  are the unit ball whatever the limit;
* the bound is an exact penalty, ``abscissa + penalty * max(0, ||z|| - 1)``, not a wall: a wall
  (an infinite value outside) stops the line searches at the first contact with the bound. Where
  a polished end point lies outside the ball (the penalty is below the bound's multiplier), the
  penalty is raised tenfold and the polish repeated from the bound (up to three times); a gain
  still outside is put back on the bound radially, and the run says so (not converged);
* BFGS runs from every start; gradient sampling then polishes the ``polish`` best of those ends;
* stationarity is measured relative to the sampled gradients' size (``relative_stationarity``):
  ``converged`` means the minimum-norm convex combination of the gradients sampled within the
  smallest radius is below ``stationarity_tol`` of the largest of them;
* everything is seeded, so without ``time_limit`` a call returns the same gain bit for bit on one
  machine and thread count.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._checks import check_count, check_options, check_real, keyword_parameters
from ..dde import LinearDDE, SpectrumConvergenceError, observer_abscissa, state_feedback_abscissa
from ..dde.spectrum import single_threaded_blas
from ..errors import ArgumentError, NumericalError
from ..optimize import NonsmoothResult, minimize_nonsmooth

__all__ = [
    "SpectralDesign",
    "NoStabilizingGainError",
    "minimize_feedback_abscissa",
    "minimize_observer_abscissa",
    "DEFAULT_PENALTY",
    "DEFAULT_STATIONARITY_TOL",
    "DEFAULT_RADII",
    "search_options",
]

#: weight of the exact penalty on ``||z|| - 1`` (abscissa units per unit of relative gain norm)
DEFAULT_PENALTY = 10.0
#: relative stationarity that counts as converged
DEFAULT_STATIONARITY_TOL = 1e-3
#: gradient-sampling radii, relative to ``max(1, ||z||)``
DEFAULT_RADII = (1e-2, 1e-3, 1e-4, 1e-5)
#: an end point this far outside the unit ball (relative) counts as outside the bound
_OUTSIDE_TOL = 1e-6
#: how often the penalty is raised tenfold when the polished end point lies outside the bound
_PENALTY_RAISES = 3


class NoStabilizingGainError(NumericalError):
    """No gain found within the bound makes the abscissa negative; ``gain`` and ``abscissa`` are the best found."""

    def __init__(self, message: str, *, gain: np.ndarray, abscissa: float, design: SpectralDesign):
        super().__init__(message)
        self.gain = gain
        self.abscissa = abscissa
        self.design = design


@dataclass(frozen=True)
class SpectralDesign:
    """The best gain found, its abscissa, whether the search converged, and every run.

    ``converged``, ``stationarity`` (relative, see the module docstring), ``message``: those of the
    polishing run that gave ``gain``. ``evaluations``: abscissa evaluations of the whole search.
    ``runs``: the BFGS run from each start, then the polishing runs, in that order.

    Attributes
    ----------
    gain : ndarray
    abscissa : float
    converged : bool
    stationarity : float
    evaluations : int
    message : str
    gain_limit : float
        The bound the search held.
    runs : tuple of NonsmoothResult
    starts : ndarray
        The starting gains.
    seconds : float
        Wall time.
    """

    gain: np.ndarray
    abscissa: float
    converged: bool
    stationarity: float
    evaluations: int
    message: str
    gain_limit: float
    runs: tuple[NonsmoothResult, ...] = field(repr=False)
    starts: np.ndarray = field(repr=False)
    seconds: float


def _objective(evaluate, shape, tol, gain_limit, penalty):
    def f(z):
        norm = float(np.linalg.norm(z))
        try:
            result = evaluate(gain_limit * z.reshape(shape), tol)
        except SpectrumConvergenceError:
            return math.inf, np.zeros(z.size)
        value, grad = result.abscissa, gain_limit * result.gradient.ravel()
        if norm > 1.0:
            value, grad = value + penalty * (norm - 1.0), grad + penalty * z / norm
        return value, grad

    return f


def _minimize(*args, **kwargs) -> SpectralDesign:
    """:func:`_search` with BLAS held to one thread once for the whole search (not per evaluation)."""
    with single_threaded_blas():
        return _search(*args, **kwargs)


def _search(
    evaluate,
    shape,
    starts,
    *,
    seed,
    tol,
    time_limit,
    max_evaluations,
    gain_limit,
    polish=2,
    penalty=DEFAULT_PENALTY,
    stationarity_tol=DEFAULT_STATIONARITY_TOL,
    radii=DEFAULT_RADII,
    **options,
) -> SpectralDesign:
    started = time.perf_counter()
    gain_limit = check_real("gain_limit", gain_limit, positive=True)
    penalty = check_real("penalty", penalty, positive=True)
    polish = check_count("polish", polish)
    if time_limit is not None:
        time_limit = check_real("time_limit", time_limit, positive=True)
    if max_evaluations is not None:
        max_evaluations = check_count("max_evaluations", max_evaluations)
    check_options(options, keyword_parameters(minimize_nonsmooth) - _SET_PER_RUN, "the spectral search")
    if not starts:
        raise ArgumentError("starts must hold at least one gain")
    for k, start in enumerate(starts):
        if np.linalg.norm(start) > gain_limit * (1.0 + 1e-12):
            raise ArgumentError(f"start {k} has norm {np.linalg.norm(start):.4g}, above gain_limit = {gain_limit:g}")
    used = {"evaluations": 0}

    def budget():
        left = {}
        if max_evaluations is not None:
            left["max_evaluations"] = max(1, max_evaluations - used["evaluations"])
        if time_limit is not None:
            left["time_limit"] = max(1e-3, time_limit - (time.perf_counter() - started))
        return left

    def run(f, x0, run_seed, **kwargs):
        result = minimize_nonsmooth(f, np.asarray(x0, float).ravel(), seed=run_seed, **budget(), **kwargs)
        used["evaluations"] += result.evaluations
        return result

    f = _objective(evaluate, shape, tol, gain_limit, penalty)
    descents = [run(f, np.asarray(s, float) / gain_limit, seed + k, radii=(), **options) for k, s in enumerate(starts)]
    ranked = sorted(range(len(descents)), key=lambda k: descents[k].value)[:polish]
    polished = []
    for j, k in enumerate(ranked):
        x, weight = descents[k].x, penalty
        for _ in range(_PENALTY_RAISES + 1):
            result = run(
                _objective(evaluate, shape, tol, gain_limit, weight),
                x,
                seed + len(starts) + j,
                radii=radii,
                stationarity_tol=stationarity_tol,
                relative_stationarity=True,
                **options,
            )
            polished.append(result)
            if np.linalg.norm(result.x) <= 1.0 + _OUTSIDE_TOL or result.message.startswith("evaluation or time"):
                break
            # the penalty is below the bound's multiplier: raise it and polish again from the bound
            x, weight = result.x / np.linalg.norm(result.x), 10.0 * weight
    # every polished end point, put back on the bound where it lies outside, at its true abscissa
    candidates = []
    for result in polished:
        norm = float(np.linalg.norm(result.x))
        outside = norm > 1.0 + _OUTSIDE_TOL  # more than rounding: the penalty did not hold the bound
        z = result.x / norm if norm > 1.0 else result.x  # the returned gain never exceeds the limit
        value = evaluate(gain_limit * z.reshape(shape), tol).abscissa if norm > 1.0 else result.value
        candidates.append((value, outside, z, result))
    abscissa, outside, z, best = min(candidates, key=lambda c: c[0])
    message = best.message + ("; the end point lay outside the gain bound and was put back on it" if outside else "")
    gain = gain_limit * z.reshape(shape)
    return SpectralDesign(
        gain=gain,
        abscissa=float(abscissa),
        converged=bool(best.converged and not outside),
        stationarity=float(best.stationarity),
        evaluations=used["evaluations"],
        message=message,
        gain_limit=gain_limit,
        runs=tuple(descents + polished),
        starts=np.array([np.asarray(s, float).reshape(shape) for s in starts]),
        seconds=time.perf_counter() - started,
    )


def _shaped_starts(starts, shape) -> list[np.ndarray]:
    """The starting gains as arrays of ``shape``; a start of another shape is an error (not reshaped)."""
    out = []
    for k, start in enumerate(starts):
        array = np.asarray(start, float)
        if array.shape != shape and array.shape != (int(np.prod(shape)),):
            raise ArgumentError(f"starts[{k}] must have the gain's shape {shape}, got {array.shape}")
        out.append(array.reshape(shape))
    return out


def random_starts(shape, count: int, gain_limit: float, seed: int) -> list[np.ndarray]:
    """``count`` seeded gains: uniform directions, norms uniform in ``[0.3, 1] gain_limit``."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        direction = rng.normal(size=shape)
        out.append(gain_limit * rng.uniform(0.3, 1.0) * direction / np.linalg.norm(direction))
    return out


def _feedback_evaluator(sys: LinearDDE, picked=None, input_delay: float = 0.0):
    """``(F, tol) -> AbscissaGradient`` of the loop ``u = F P x`` acting ``input_delay`` late, for the
    searches: without ``picked`` (``P``) the full state feedback; with it the gradient in ``F`` is the
    full one times ``P^T``.

    Parameters
    ----------
    sys : LinearDDE
        A system with ``B``.
    picked : numpy.ndarray, optional
        ``P`` (``k x d``).
    input_delay : float

    Returns
    -------
    callable
    """
    if picked is None:
        return lambda F, t: state_feedback_abscissa(sys, F, tol=t, complete=False, input_delay=input_delay)

    def evaluate(F, t):
        result = state_feedback_abscissa(sys, F @ picked, tol=t, complete=False, input_delay=input_delay)
        return dataclasses.replace(result, gradient=result.gradient @ picked.T)

    return evaluate


def minimize_feedback_abscissa(
    sys: LinearDDE,
    *,
    starts=None,
    n_starts: int = 3,
    seed: int = 0,
    tol: float = 1e-10,
    max_evaluations: int | None = None,
    time_limit: float | None = None,
    gain_limit: float = 1e4,
    input_delay: float = 0.0,
    feedback_states=None,
    **options,
) -> SpectralDesign:
    """Minimise ``alpha(F)`` of (46) over ``F`` (shape ``(m, d)``) with ``||F||_F <= gain_limit``; (48).

    ``starts``: the starting gains (default ``n_starts`` seeded :func:`random_starts`). Without a
    bound the search drifts along flat directions to gains of 1e8 and more, where the closed loop is
    far too fast for the averaged model (Remark 2) and its spectrum is costly to certify.

    Parameters
    ----------
    sys : LinearDDE
        A system with ``B``.
    starts : sequence of array_like, optional
    n_starts : int
    seed : int
    tol : float
    max_evaluations : int, optional
    time_limit : float, optional
    gain_limit : float
    input_delay : float
        The feedback acts through this delay (a drive's latency): ``alpha`` of ``A0 + B F e^{-s h}``
        (:func:`~stickslip_ctrl.dde.spectrum.delayed_state_feedback`).
    feedback_states : array_like, optional
        ``P`` (``k x d``): the gain reads ``P x`` only (``u = F P x``, ``F`` of shape ``(m, k)``;
        the gradient in ``F`` is the full one times ``P^T``): a state feedback on some of the
        states, such as the bit's and the top drive's of a longer string. Default all states.
    **options
        Passed to :func:`~stickslip_ctrl.optimize.minimize_nonsmooth`.

    Returns
    -------
    SpectralDesign

    Raises
    ------
    ArgumentError
        ``sys`` has no input matrix.
    """
    if sys.B is None:
        raise ArgumentError("the design model needs an input matrix B")
    picked = np.eye(sys.dimension) if feedback_states is None else np.asarray(feedback_states, dtype=float)
    if picked.ndim != 2 or picked.shape[1] != sys.dimension:
        raise ArgumentError(f"feedback_states must be a matrix with {sys.dimension} columns, got shape {picked.shape}")
    shape = (sys.B.shape[1], picked.shape[0])
    if starts is None:
        starts = random_starts(shape, check_count("n_starts", n_starts), gain_limit, seed)

    return _minimize(
        _feedback_evaluator(sys, None if feedback_states is None else picked, input_delay),
        shape,
        _shaped_starts(starts, shape),
        seed=seed,
        tol=tol,
        time_limit=time_limit,
        max_evaluations=max_evaluations,
        gain_limit=gain_limit,
        **options,
    )


def minimize_observer_abscissa(
    sys: LinearDDE,
    *,
    starts=None,
    n_starts: int = 3,
    seed: int = 0,
    tol: float = 1e-10,
    max_evaluations: int | None = None,
    time_limit: float | None = None,
    gain_limit: float = 1e4,
    **options,
) -> SpectralDesign:
    """Minimise ``beta(G)`` of (47) over ``G`` (shape ``(d, p)``) with ``||G||_F <= gain_limit``; (49).

    Parameters
    ----------
    sys : LinearDDE
        A system with ``C``.
    starts : sequence of array_like, optional
    n_starts : int
    seed : int
    tol : float
    max_evaluations : int, optional
    time_limit : float, optional
    gain_limit : float
    **options
        Passed to :func:`~stickslip_ctrl.optimize.minimize_nonsmooth`.

    Returns
    -------
    SpectralDesign

    Raises
    ------
    ArgumentError
        ``sys`` has no output matrix.
    """
    if sys.C is None:
        raise ArgumentError("the design model needs an output matrix C")
    shape = (sys.dimension, sys.C.shape[0])
    if starts is None:
        starts = random_starts(shape, check_count("n_starts", n_starts), gain_limit, seed)
    return _minimize(
        lambda G, t: observer_abscissa(sys, G, tol=t, complete=False),
        shape,
        _shaped_starts(starts, shape),
        seed=seed,
        tol=tol,
        time_limit=time_limit,
        max_evaluations=max_evaluations,
        gain_limit=gain_limit,
        **options,
    )


#: keywords of :func:`~stickslip_ctrl.optimize.minimize_nonsmooth` that the search sets itself per run
_SET_PER_RUN = frozenset(
    {"seed", "radii", "stationarity_tol", "relative_stationarity", "max_evaluations", "time_limit"}
)


def search_options(search=minimize_feedback_abscissa) -> frozenset[str]:
    """The keyword options ``search`` (:func:`minimize_feedback_abscissa` or
    :func:`minimize_observer_abscissa`) accepts: its own, the multi-start descent's, and those it
    passes through to :func:`~stickslip_ctrl.optimize.minimize_nonsmooth` (read from the signatures).

    Parameters
    ----------
    search : callable

    Returns
    -------
    frozenset of str
    """
    return keyword_parameters(search, _search) | (keyword_parameters(minimize_nonsmooth) - _SET_PER_RUN)
