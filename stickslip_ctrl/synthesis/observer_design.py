"""Observer-based output feedback (42), (47), (49): :func:`design_output_feedback` and its starts.

Accepts what :func:`~stickslip_ctrl.synthesis.design_state_feedback` accepts; the state feedback
``F`` comes from a given design or is designed first, and the observer gain ``G`` of (45) minimises
the abscissa of the error system under ``||G||_F <= gain_limit``.
"""

from __future__ import annotations

import time

import numpy as np

from .._checks import check_count, check_options, keyword_parameters
from ..dde import LinearDDE, spectral_abscissa
from ..errors import ArgumentError, ArgumentTypeError
from ..params import split_physical
from ._starts import _into_ball
from .assignment import assigned_observer_gain
from .design import (
    _SEARCH_KEYWORDS,
    DEFAULT_G_LIMIT,
    DEFAULT_ROBUST_STARTS,
    DEFAULT_STARTS,
    _active_roots,
    _design_model,
    _for_system,
    _rightmost_union,
    _search_arguments,
    design_state_feedback,
)
from .results import OutputFeedbackDesign, StateFeedbackDesign
from .robust import as_uncertainty, worst_case_observer
from .spectral import NoStabilizingGainError, minimize_observer_abscissa, random_starts, search_options

__all__ = ["design_output_feedback", "placed_observer_gain", "state_and_error_loop"]


def placed_observer_gain(model: LinearDDE, poles=(-2.0, -2.5, -3.0, -3.5)) -> np.ndarray:
    """A starting observer gain: pole placement (python-control) for the delay-free limit ``A0 + A1``.

    Parameters
    ----------
    model : LinearDDE
        The design model.
    poles : sequence of float
        The delay-free limit's poles.

    Returns
    -------
    ndarray, shape (4, 2)
    """
    import control

    A = model.A0 + sum(Ak for Ak, _ in model.delays)
    return np.asarray(control.place(A.T, model.C.T, list(poles))).T


def state_and_error_loop(model: LinearDDE, F, G) -> LinearDDE:
    """The closed loop (43) of observer-based feedback in the state and the estimation error ``(x, e)``:
    ``[[A0 + B F, B F], [0, A0 - G C]]`` and ``diag(A1, A1)``.

    Parameters
    ----------
    model : LinearDDE
        The design model.
    F : array_like, shape (1, 4)
    G : array_like, shape (4, 2)

    Returns
    -------
    LinearDDE
    """
    F, G = np.asarray(F, float), np.asarray(G, float)
    A1, tau = model.delays[0]
    Z = np.zeros((4, 4))
    A0 = np.block([[model.A0 + model.B @ F, model.B @ F], [Z, model.A0 - G @ model.C]])
    return LinearDDE(A0, [(np.block([[A1, Z], [Z, A1]]), tau)])


_ROBUST_OBSERVER = keyword_parameters(worst_case_observer) - set(_SEARCH_KEYWORDS)


def design_output_feedback(
    params,
    *,
    state_feedback: StateFeedbackDesign | None = None,
    state_feedback_method: str | None = None,
    state_feedback_options: dict | None = None,
    uncertainty=None,
    gain_limit: float | None = None,
    starts=None,
    n_starts: int | None = None,
    seed: int | None = None,
    time_limit: float | None = None,
    max_evaluations: int | None = None,
    **observer_options,
) -> OutputFeedbackDesign:
    """Observer-based output feedback (42): ``F`` and ``G`` minimising ``beta(G)`` of (47), (49).

    Parameters
    ----------
    params : DrillingParameters, PhysicalDrillingSystem or LinearDDE
        As for :func:`design_state_feedback` (an SI system gives ``F_si`` and ``G_si``); a design
        model needs the output matrix ``C`` of (38).
    state_feedback : StateFeedbackDesign, optional
        A design whose ``F`` is used unchanged (not with ``state_feedback_method`` or
        ``state_feedback_options``). Without it, :func:`design_state_feedback` is called with
        ``state_feedback_method`` (default ``"spectral"``) and ``state_feedback_options``.
    uncertainty : dict or list, optional
        As for :func:`design_state_feedback`: ``G`` minimises the worst abscissa of the coupled
        8-state loops of each scenario's plant with the observer built on the nominal model (the
        separation principle does not hold off the nominal point); without ``state_feedback`` the
        state feedback is designed robust over the same set. Options ``check_points``,
        ``check_tol``, ``max_rounds``.
    gain_limit : float, optional
        The bound on ``||G||_F``, default :data:`DEFAULT_G_LIMIT` (the paper's observer gain norm).
    starts, n_starts, seed, time_limit, max_evaluations
        Of the observer search, as for :func:`design_state_feedback`. The default starts
        (:data:`DEFAULT_STARTS` in all, in this order) are the least-norm gain that puts four
        roots of (45) on one vertical line as far left as the bound allows
        (:func:`~stickslip_ctrl.synthesis.assignment.assigned_observer_gain`; only for a design
        model with the structure of (34), (38), which every parameter set gives), then
        :func:`placed_observer_gain` (poles placed for the delay-free limit), then seeded random
        gains. The first makes the default design independent of ``seed``: on the default
        parameters it is the best end point (beta = -8.388 for seeds 0-9, where the best of 200
        random starts reached -8.355).
    **observer_options
        Further options of :func:`~stickslip_ctrl.synthesis.spectral.minimize_observer_abscissa`.

    Returns
    -------
    OutputFeedbackDesign
        ``F``, ``G``, ``alpha``, ``beta``, the rightmost roots of (43) and the observer's model.

    Raises
    ------
    ArgumentError
        A bad value or contradicting options.
    NoStabilizingGainError
        No observer gain found makes ``beta`` (or the worst coupled abscissa) negative.

    Examples
    --------
    >>> from stickslip_ctrl import besselink2016, design_output_feedback, design_state_feedback
    >>> params = besselink2016()
    >>> lmi = design_state_feedback(params, "lmi")
    >>> design = design_output_feedback(params, state_feedback=lmi, n_starts=2, max_evaluations=300)
    >>> bool(design.beta < 0), design.G.shape, design.F is lmi.F
    (True, (4, 2), True)
    """
    started = time.perf_counter()
    params, physical = split_physical(params)
    model, _ = _design_model(params)
    if model.C is None:
        raise ArgumentError("the design model needs an output matrix C (the surface measurements of (38))")
    accepted = search_options(minimize_observer_abscissa) - set(_SEARCH_KEYWORDS)
    check_options(
        observer_options, accepted | (_ROBUST_OBSERVER if uncertainty is not None else set()), "design_output_feedback"
    )
    search = _search_arguments(
        gain_limit=gain_limit,
        starts=starts,
        n_starts=n_starts,
        seed=seed,
        time_limit=time_limit,
        max_evaluations=max_evaluations,
    )
    if "starts" in search and "n_starts" in search:
        raise ArgumentError("give starts (the starting gains) or n_starts (the default starts), not both")
    sf = _given_or_designed(params, uncertainty, state_feedback, state_feedback_method, state_feedback_options)
    options = {**search, **observer_options}
    options.setdefault("gain_limit", DEFAULT_G_LIMIT)
    n_starts = options.pop("n_starts", DEFAULT_STARTS if uncertainty is None else DEFAULT_ROBUST_STARTS)
    if "starts" not in options:
        options["starts"] = _observer_starts(model, float(options["gain_limit"]), n_starts, int(options.get("seed", 0)))
    observer, report = _observer_search(params, model, sf, uncertainty, options)
    error = model.observer_error(observer.gain)
    beta = spectral_abscissa(error)
    if not beta < 0:
        raise NoStabilizingGainError(
            f"no observer gain with ||G|| <= {observer.gain_limit:g} found that makes (45) stable: the best has "
            f"beta = {beta:.4g}",
            gain=observer.gain,
            abscissa=beta,
            design=observer,
        )
    return _for_system(
        OutputFeedbackDesign(
            F=sf.F,
            G=observer.gain,
            alpha=sf.alpha,
            beta=beta,
            roots=_rightmost_union(model.with_state_feedback(sf.F), error, count=4),
            observer=LinearDDE(model.A0, model.delays, B=model.B, C=model.C),
            state_feedback=sf,
            optimizer=observer,
            seconds=time.perf_counter() - started,
            converged=observer.converged if report is None else report.converged,
            stationarity=observer.stationarity,
            evaluations=observer.evaluations,
            message=observer.message if report is None else report.message,
            active_roots=_active_roots(error),
            robustness=report,
        ),
        params,
        physical,
    )


def _given_or_designed(params, uncertainty, state_feedback, method, options) -> StateFeedbackDesign:
    """The state feedback of an output-feedback design: the one given, or one designed now."""
    if state_feedback is None:
        return design_state_feedback(params, method or "spectral", uncertainty=uncertainty, **(options or {}))
    if not isinstance(state_feedback, StateFeedbackDesign):
        raise ArgumentTypeError(f"state_feedback must be a StateFeedbackDesign, got {type(state_feedback).__name__}")
    if options is not None or method is not None:
        raise ArgumentError(
            "give state_feedback (a design used as it is) or state_feedback_method / "
            "state_feedback_options (to design one), not both"
        )
    return state_feedback


def _observer_search(params, model, sf, uncertainty, options):
    """The observer search at the nominal point, or over the uncertainty set (with its report)."""
    if uncertainty is None:
        return minimize_observer_abscissa(model, **options), None
    observer, report = worst_case_observer(as_uncertainty(params, uncertainty), sf.F, options.pop("starts"), **options)
    if not report.check_worst_abscissa < 0:
        raise NoStabilizingGainError(
            f"no observer gain with ||G|| <= {observer.gain_limit:g} found that stabilises every scenario's loop: "
            f"the best has a worst abscissa {report.check_worst_abscissa:.4g} at {report.check_worst_point}",
            gain=observer.gain,
            abscissa=report.check_worst_abscissa,
            design=observer,
        )
    return observer, report


def _observer_starts(model: LinearDDE, limit: float, n_starts: int, seed: int) -> list[np.ndarray]:
    """The default observer starts, ``n_starts`` in all: the four-root assignment
    (:func:`~stickslip_ctrl.synthesis.assignment.assigned_observer_gain`, when ``model`` has the
    structure of (34), (38)), :func:`placed_observer_gain`, then seeded random gains."""
    count = check_count("n_starts", n_starts)
    assigned = assigned_observer_gain(model, limit)
    structured = [] if assigned is None else [_into_ball(assigned.gain, limit)]
    structured = (structured + [_into_ball(placed_observer_gain(model), limit)])[:count]
    return structured + random_starts((model.dimension, model.C.shape[0]), count - len(structured), limit, seed)
