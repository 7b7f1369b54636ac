"""Controller synthesis for the torsional design model: Theorem 1 (LMI) and the spectral design (46)-(50).

``design_state_feedback(params, method="lmi" | "spectral")`` and ``design_output_feedback(params)``
accept a :class:`~stickslip_ctrl.params.DrillingParameters` (the design model then comes from the
averaging analysis) or a 4-state :class:`~stickslip_ctrl.dde.LinearDDE` design model.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._validation import check_count, check_real
from ..dde import LinearDDE, SpectrumConvergenceError, characteristic_roots, spectral_abscissa
from ..errors import ArgumentError, ArgumentTypeError
from ..params import DrillingParameters
from .lmi import LMIInfeasibleError, RazumikhinCertificate, razumikhin_state_feedback
from .robust import (
    DEFAULT_CHECK_POINTS,
    RobustReport,
    as_uncertainty,
    check_over,
    coefficient_polytope,
    worst_case_observer,
    worst_case_state_feedback,
)
from .spectral import (
    NoStabilizingGainError,
    SpectralDesign,
    minimize_feedback_abscissa,
    minimize_observer_abscissa,
    random_starts,
)

__all__ = [
    "StateFeedbackDesign",
    "OutputFeedbackDesign",
    "design_state_feedback",
    "design_output_feedback",
    "paper_gains",
    "LMIInfeasibleError",
    "NoStabilizingGainError",
    "RazumikhinCertificate",
    "RobustReport",
    "DEFAULT_F_LIMIT",
    "DEFAULT_G_LIMIT",
    "DEFAULT_STARTS",
    "tradeoff",
]

_LMI_OPTIONS = {"alpha_range", "grid", "golden_iterations", "alpha_tol"}
_SPECTRAL_OPTIONS = {"starts", "n_starts", "seed", "tol", "time_limit", "max_evaluations", "gain_limit",
                     "start_from_lmi", "polish", "penalty",
                     "bfgs_max_iter", "radii", "samples", "stationarity_tol", "sampling_max_iter"}
_ROBUST_OPTIONS = {"check_points", "check_tol", "max_rounds"}
#: default number of starts of a worst-case design (each evaluation costs one root search per scenario)
DEFAULT_ROBUST_STARTS = 3


def paper_gains() -> dict[str, np.ndarray]:
    """The gains printed in the paper, in the package's sign convention ``R_fb = +F x``.

    ``F_spectral`` is ``-F_opt`` of (50) (the printed signs reproduce the paper's abscissa only as
    ``R_fb = -F_opt x``); ``G_spectral`` is ``G_opt`` of (50); ``F_theorem1`` the printed Theorem 1
    gain, which cannot satisfy (37) for this model (kept for comparison only).
    """
    return {
        "F_spectral": -1e3 * np.array([[2.9832, 1.5919, 0.4945, 0.0720]]),
        "G_spectral": np.array([[-166.4527, 255.1837], [-124.9688, -10.9861], [8.0638, 112.3690],
                                [-0.9717, 52.3055]]),
        "F_theorem1": 1e3 * np.array([[-3.4485, -1.5747, 0.4818, -0.0890]]),
    }


#: Default bound on ``||F||_2`` of the spectral state feedback: the norm of the paper's own F_opt of
#: (50), 3,418, so that the default design is compared with the paper's at no larger gain. Larger
#: bounds buy faster decay at the price of the time-scale separation of Remark 2 and of torque
#: (:func:`tradeoff` draws the front).
DEFAULT_F_LIMIT = float(np.linalg.norm(paper_gains()["F_spectral"]))
#: Default bound on ``||G||_F`` of the observer: the norm of the paper's G_opt of (50), 352, for
#: the same reason as :data:`DEFAULT_F_LIMIT`. It also keeps the observer error slower than the
#: axial vibration (frequency 20 on the defaults), which the averaged model the observer runs on
#: does not contain: at a bound of 1e4 the search reaches beta = -11.6 to -14.6 (seeds 0 and 1).
DEFAULT_G_LIMIT = float(np.linalg.norm(paper_gains()["G_spectral"]))
#: Default relative margin in ``c`` of the Theorem 1 design: (37) is imposed at ``c (1 -+ margin)``,
#: so that the certificate survives a 1 % error in the averaged coefficient (a certificate on the
#: nominal ``c`` alone, pushed onto the boundary of (37) by minimising the gain, breaks at a
#: relative change of about 3e-7). It costs about 2 % more gain bound on the defaults.
DEFAULT_C_MARGIN = 0.01
#: Default number of starts of a spectral design (state feedback: the LMI gain and random gains)
DEFAULT_STARTS = 6


def _design_model(target) -> tuple[LinearDDE, float | None]:
    """The LinearDDE design model and, for a parameter set, omega0 (for the domain estimate)."""
    if isinstance(target, DrillingParameters):
        from ..analysis.torsional import torsional_design_model

        return torsional_design_model(target).system, target.omega0
    if isinstance(target, LinearDDE):
        if target.dimension != 4 or target.B is None or len(target.delays) != 1:
            raise ArgumentError("a LinearDDE design model must have 4 states, an input matrix B and one delay")
        return target, None
    raise ArgumentTypeError(f"expected DrillingParameters or a LinearDDE design model, got {type(target).__name__}")


def _check_options(options: dict, allowed: set, method: str) -> None:
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise ArgumentTypeError(f"unknown option(s) {unknown} for method {method!r}; accepted: {sorted(allowed)}")


@dataclass(frozen=True)
class StateFeedbackDesign:
    """A state-feedback gain ``R_fb = F x`` for the design model.

    ``spectral_abscissa`` is that of the linearised closed loop (44) (complete root search).
    ``certificate`` (LMI): the Razumikhin certificate of (37); ``domain_level`` the largest level
    ``c`` of ``x^T S^-1 x <= c`` clear of ``phi' = -omega0`` (needs ``omega0``). ``record``: the
    alpha line search (LMI) or the optimiser runs (spectral).

    ``converged``: for a spectral design, the polishing run that gave ``F`` was stationary at its
    smallest sampling radius (``stationarity``, relative, below its tolerance; ``message`` says
    otherwise why it stopped, a budget included); for an LMI design, the golden-section bracket on
    ``alpha`` closed to its tolerance around a minimum inside the grid. ``evaluations``: abscissa
    evaluations (spectral) or LMI solves. ``active_roots``: how many roots (conjugates counted)
    lie within 1e-4 of the rightmost real part.

    ``certified_c``, ``certified_inverse_rho`` (LMI): the intervals of the design model's ``c`` and
    ``1/rho`` over which the certificate's own ``(S, X)`` still satisfy (37)
    (:func:`certified_ranges`). ``robustness``: for a design over an uncertainty set, its
    :class:`~stickslip_ctrl.synthesis.robust.RobustReport`.
    """

    F: np.ndarray
    method: str
    spectral_abscissa: float
    seconds: float
    converged: bool = False
    stationarity: float = math.nan
    evaluations: int = 0
    message: str = ""
    active_roots: int = 0
    certificate: RazumikhinCertificate | None = None
    domain_level: float | None = None
    domain_radius: float | None = None
    optimizer: SpectralDesign | None = field(default=None, repr=False)
    record: dict = field(default_factory=dict, repr=False)
    robustness: RobustReport | None = None
    certified_c: tuple[float, float] | None = None
    certified_inverse_rho: tuple[float, float] | None = None


def _best_roots(sys: LinearDDE, count: int, *, complete: bool = True) -> np.ndarray:
    """The ``count`` rightmost roots, or, where a near-multiple cluster leaves the collocation
    unconverged, the best ones it found (used only for reports; the abscissae are certified apart)."""
    try:
        return characteristic_roots(sys, count=count, complete=complete).roots
    except SpectrumConvergenceError as exc:
        return exc.partial.roots[:count]


def _rightmost_union(first: LinearDDE, second: LinearDDE, count: int) -> np.ndarray:
    """The ``count`` rightmost roots of two systems together: those of (43) by the separation principle.

    Computed on the 4-state systems (44) and (45), which resolve the clustered roots of spectral
    optima where the 8-state (43) does not.
    """
    roots = np.concatenate([_best_roots(sys, count) for sys in (first, second)])
    return roots[np.lexsort((-roots.imag, -roots.real))][:count]


def _active_roots(sys: LinearDDE, tol: float = 1e-4) -> int:
    """How many roots (conjugates counted) lie within ``tol`` of the rightmost real part (of the 6 rightmost)."""
    roots = _best_roots(sys, 6, complete=False)
    return int(np.sum(roots.real >= roots[0].real - tol))


def _into_ball(gain: np.ndarray, limit: float) -> np.ndarray:
    """``gain`` scaled down, if needed, to the admissible norm ``limit`` (a start must lie inside)."""
    return gain * min(1.0, limit / float(np.linalg.norm(gain)))


def design_state_feedback(params, method: str = "lmi", *, uncertainty=None, **options) -> StateFeedbackDesign:
    """A state-feedback gain ``F`` (shape (1, 4)) for the torsional design model.

    ``method="lmi"``: Theorem 1, (37), with the smallest certified bound on ``||F||`` over a line
    search on ``alpha`` (options ``alpha_range``, ``grid``, ``golden_iterations``; ``c_margin``, default
    :data:`DEFAULT_C_MARGIN`). ``objective="domain"`` with ``gain_bound=B`` instead maximises the
    certified domain along ``phi'`` (the stick boundary ``phi' = -omega0``) under ``||F||_2 <= B``
    (:func:`~stickslip_ctrl.synthesis.lmi.solve_razumikhin_lmi`).
    ``method="spectral"``: minimise ``alpha(F)`` of (46) under ``||F||_2 <= gain_limit`` (default
    :data:`DEFAULT_F_LIMIT`, the paper's gain norm) by BFGS and gradient sampling from ``n_starts``
    starts (default :data:`DEFAULT_STARTS`: the LMI gain, unless ``start_from_lmi=False``, and seeded
    random gains; ``starts`` gives them explicitly). Raises :class:`NoStabilizingGainError` when no
    gain found has a negative abscissa.

    ``uncertainty``: a box ``{field: (low, high)}`` over ``DrillingParameters`` fields
    or a list of parameter sets; then ``F`` minimises the worst ``alpha`` over scenarios chosen
    adaptively (:mod:`stickslip_ctrl.synthesis.robust`; options ``check_points``, ``check_tol``,
    ``max_rounds``; default :data:`DEFAULT_ROBUST_STARTS` starts), ``spectral_abscissa`` is the
    nominal one and ``robustness`` reports the worst case. The controller's feedforward and twist
    offset stay those of the nominal point. Raises :class:`NoStabilizingGainError` when the worst
    abscissa found is not negative. With ``method="lmi"`` it is the polytopic Theorem 1: one
    ``(S, X)`` satisfying (37) at every vertex of the scenarios' ``(c, rho)`` box
    (:func:`~stickslip_ctrl.synthesis.robust.coefficient_polytope`), so one certificate covers the
    whole set; ``robustness`` then reports the vertices and the spectral check.
    """
    started = time.perf_counter()
    model, omega0 = _design_model(params)
    if uncertainty is not None and method == "lmi":
        return _polytopic_lmi(params, model, omega0, uncertainty, options, started)
    if uncertainty is not None and method == "spectral":
        return _robust_state_feedback(params, model, uncertainty, options, started)
    if method == "lmi":
        _check_options(options, _LMI_OPTIONS | {"c_margin", "objective", "gain_bound"}, method)
        options = dict(options)
        objective = options.pop("objective", "gain")
        if objective not in ("gain", "domain"):
            raise ArgumentError(f"objective must be 'gain' or 'domain', got {objective!r}")
        if objective == "domain":
            if "gain_bound" not in options:
                raise ArgumentError("objective='domain' needs gain_bound (the largest ||F||_2 allowed)")
            options["gain_bound"] = check_real("gain_bound", options["gain_bound"], positive=True)
            options["domain_direction"] = np.array([0.0, 1.0, 0.0, 0.0])  # phi': the stick boundary
        elif "gain_bound" in options:
            raise ArgumentError("gain_bound applies to objective='domain' only")
        margin = options.pop("c_margin", None)
        if margin is None:  # the default applies to design models of the form (34)
            margin = DEFAULT_C_MARGIN if _coefficients(model, strict=False) is not None else 0.0
        margin = check_real("c_margin", margin, nonnegative=True)
        cert, record = razumikhin_state_feedback(model, vertices=_margin_vertices(model, margin), **options)
        alpha = spectral_abscissa(model.with_state_feedback(cert.F))
        e2 = np.array([0.0, 1.0, 0.0, 0.0])
        level = cert.domain_level(e2, omega0) if omega0 is not None else None
        radius = cert.domain_radius(e2, omega0) if omega0 is not None else None
        return StateFeedbackDesign(F=cert.F, method="lmi", spectral_abscissa=alpha,
                                   seconds=time.perf_counter() - started, certificate=cert, domain_level=level,
                                   domain_radius=radius, record=record, converged=record["converged"],
                                   evaluations=len(record["tried"]), message=record["message"],
                                   active_roots=_active_roots(model.with_state_feedback(cert.F)),
                                   **(certified_ranges(cert) if _coefficients(model, strict=False) else {}))
    if method == "spectral":
        _check_options(options, _SPECTRAL_OPTIONS, method)
        result = minimize_feedback_abscissa(model, **_spectral_starts(model, options))
        closed = model.with_state_feedback(result.gain)
        alpha = spectral_abscissa(closed)
        if not alpha < 0:
            raise NoStabilizingGainError(
                f"no state feedback with ||F|| <= {result.gain_limit:g} found that stabilises the design model: "
                f"the best has alpha = {alpha:.4g} (F = {np.array2string(result.gain[0], precision=4)})",
                gain=result.gain, abscissa=alpha, design=result)
        return StateFeedbackDesign(F=result.gain, method="spectral", spectral_abscissa=alpha,
                                   seconds=time.perf_counter() - started, optimizer=result, converged=result.converged,
                                   stationarity=result.stationarity, evaluations=result.evaluations,
                                   message=result.message, active_roots=_active_roots(closed))
    raise ArgumentError(f"method must be 'lmi' or 'spectral', got {method!r}")


def _coefficients(model: LinearDDE, strict: bool = True) -> tuple[float, float, float] | None:
    """``(c, rho, tau_n0)`` of a design model (34); if ``model`` is not of that form, ValueError
    (``strict``) or None."""
    from ..analysis.torsional import design_model_from_coefficients

    same = False
    if model.B is not None and model.B.shape == (4, 1) and model.B[3, 0] > 0 and len(model.delays) == 1:
        c, rho, tau = float(model.delays[0][0][1, 0]), 1.0 / float(model.B[3, 0]), float(model.delays[0][1])
        again = design_model_from_coefficients(c, rho, tau)
        same = (np.array_equal(again.A0, model.A0) and np.array_equal(again.delays[0][0], model.delays[0][0])
                and np.array_equal(again.B, model.B))
    if same:
        return c, rho, tau
    if strict:
        raise ArgumentError("c_margin needs a design model of the form (34) (c and 1/rho in A0, A1 and B); "
                         "pass c_margin=0 for another model")
    return None


def _margin_vertices(model: LinearDDE, margin: float) -> list[LinearDDE]:
    """The design models at ``c (1 - margin)`` and ``c (1 + margin)``: (37) at both covers the interval."""
    from ..analysis.torsional import design_model_from_coefficients

    if margin == 0.0:
        return []
    c, rho, tau = _coefficients(model)
    return [design_model_from_coefficients(c * (1.0 + s * margin), rho, tau) for s in (-1.0, 1.0)]


def certified_ranges(cert: RazumikhinCertificate) -> dict:
    """The intervals of ``c`` and of ``1/rho`` over which the certificate's own ``(S, X)`` satisfy (37).

    Each is the exact interval along that coefficient with the other held
    (:meth:`RazumikhinCertificate.certified_interval`): ``c`` enters (34) as ``A0[1, 0] = -(1 + c)``,
    ``A1[1, 0] = c``; ``1/rho`` as ``A0[3, 0] = -A0[3, 2] = B[3, 0] = 1/rho``.
    """
    E = np.zeros((4, 4))
    d_c = (-_unit(1, 0), _unit(1, 0), np.zeros((4, 1)))
    d_r = (_unit(3, 0) - _unit(3, 2), E, _unit(3, 0)[:, :1])
    c, inverse_rho = float(cert.A1[1, 0]), float(cert.B[3, 0])
    lo_c, hi_c = cert.certified_interval(*d_c)
    lo_r, hi_r = cert.certified_interval(*d_r)
    return {"certified_c": (c + lo_c, c + hi_c), "certified_inverse_rho": (inverse_rho + lo_r, inverse_rho + hi_r)}


def _unit(i: int, j: int) -> np.ndarray:
    E = np.zeros((4, 4))
    E[i, j] = 1.0
    return E


def _polytopic_lmi(params, model, omega0, uncertainty, options, started) -> StateFeedbackDesign:
    """Theorem 1 with one ``(S, X)`` at every vertex of the scenarios' coefficient polytope."""
    _check_options(options, _LMI_OPTIONS | {"check_points"}, "lmi")
    options = dict(options)
    points = options.pop("check_points", DEFAULT_CHECK_POINTS)
    box = as_uncertainty(params, uncertainty)
    vertices, ranges = coefficient_polytope(box, points)
    cert, record = razumikhin_state_feedback(model, vertices=vertices, **options)
    worst, where, nominal = check_over(box, cert.F, points)
    if not cert.verify():
        raise LMIInfeasibleError("the polytopic certificate failed its re-verification at a vertex", [])
    report = RobustReport(objective=worst, nominal_abscissa=nominal, check_worst_abscissa=worst,
                          check_worst_point=where,
                          scenarios=tuple(dict(zip(("c", "rho"), _coefficients(v)[:2], strict=True))
                                          for v in vertices), rounds=1, converged=record["converged"],
                          message=f"(37) at the {len(vertices)} vertices of c in [{ranges['c'][0]:.5g}, "
                                  f"{ranges['c'][1]:.5g}], rho in [{ranges['rho'][0]:.5g}, {ranges['rho'][1]:.5g}]; "
                                  + record["message"], check_points=points)
    e2 = np.array([0.0, 1.0, 0.0, 0.0])
    return StateFeedbackDesign(F=cert.F, method="lmi", spectral_abscissa=nominal, seconds=time.perf_counter() - started,
                               certificate=cert, domain_level=cert.domain_level(e2, omega0),
                               domain_radius=cert.domain_radius(e2, omega0), record=record,
                               converged=record["converged"], evaluations=len(record["tried"]),
                               message=report.message, active_roots=_active_roots(model.with_state_feedback(cert.F)),
                               robustness=report, **certified_ranges(cert))


def _robust_state_feedback(params, model, uncertainty, options, started) -> StateFeedbackDesign:
    _check_options(options, _SPECTRAL_OPTIONS | _ROBUST_OPTIONS, "spectral")
    options = dict(options)
    options.setdefault("n_starts", DEFAULT_ROBUST_STARTS)
    spectral = _spectral_starts(model, options)
    result, report = worst_case_state_feedback(as_uncertainty(params, uncertainty), spectral.pop("starts"),
                                               **spectral)
    if not report.check_worst_abscissa < 0:
        raise NoStabilizingGainError(
            f"no state feedback with ||F|| <= {result.gain_limit:g} found that stabilises every scenario: the best has "
            f"a worst abscissa {report.check_worst_abscissa:.4g} at {report.check_worst_point}",
            gain=result.gain, abscissa=report.check_worst_abscissa, design=result)
    ratio = _time_scale_ratio(params)
    report = dataclasses.replace(report, time_scale_ratio=ratio(report.nominal_abscissa) if ratio else None)
    closed = model.with_state_feedback(result.gain)
    return StateFeedbackDesign(F=result.gain, method="spectral", spectral_abscissa=report.nominal_abscissa,
                               seconds=time.perf_counter() - started, optimizer=result, converged=report.converged,
                               stationarity=result.stationarity, evaluations=result.evaluations,
                               message=report.message, active_roots=_active_roots(closed), robustness=report)


def _spectral_starts(model: LinearDDE, options: dict) -> dict:
    """The options of :func:`minimize_feedback_abscissa` with the default bound and starts filled in."""
    options = dict(options)
    start_from_lmi = options.pop("start_from_lmi", True)
    options.setdefault("gain_limit", DEFAULT_F_LIMIT)
    n_starts = check_count("n_starts", options.pop("n_starts", DEFAULT_STARTS))
    if "starts" in options:
        return options
    limit, seed = float(options["gain_limit"]), int(options.get("seed", 0))
    starts = []
    if start_from_lmi:
        try:
            F = razumikhin_state_feedback(model)[0].F
            starts.append(_into_ball(F, limit))
        except LMIInfeasibleError:
            pass
    starts += random_starts((1, model.dimension), n_starts - len(starts), limit, seed)
    options["starts"] = starts
    return options


@dataclass(frozen=True)
class OutputFeedbackDesign:
    """Observer-based output feedback (42): ``R_fb = F xhat``, observer gain ``G`` (shape (4, 2)).

    ``alpha`` and ``beta`` are the spectral abscissae of (44) and (45); ``roots`` the four rightmost
    roots of the block-triangular error system (43), computed as the union of those of (44) and
    (45) (the separation principle; ``tests/test_synthesis.py`` checks it on (43) itself). Where a
    near-multiple cluster leaves the collocation unconverged, these are its best roots (the
    abscissae ``alpha`` and ``beta`` are certified on their own). ``observer`` holds ``A0, A1, B, C, G, tau`` of (42).
    ``converged``, ``stationarity``, ``evaluations``, ``message``: the observer search's (the state
    feedback's are in ``state_feedback``); ``active_roots``: how many roots of (45) (conjugates
    counted) lie within 1e-4 of ``beta``.
    """

    F: np.ndarray
    G: np.ndarray
    alpha: float
    beta: float
    roots: np.ndarray
    observer: dict
    state_feedback: StateFeedbackDesign = field(repr=False)
    optimizer: SpectralDesign = field(repr=False)
    seconds: float = math.nan
    converged: bool = False
    stationarity: float = math.nan
    evaluations: int = 0
    message: str = ""
    active_roots: int = 0
    robustness: RobustReport | None = None


def placed_observer_gain(model: LinearDDE, poles=(-2.0, -2.5, -3.0, -3.5)) -> np.ndarray:
    """A starting observer gain: pole placement (python-control) for the delay-free limit ``A0 + A1``."""
    import control

    A = model.A0 + sum(Ak for Ak, _ in model.delays)
    return np.asarray(control.place(A.T, model.C.T, list(poles))).T


def closed_loop_43(model: LinearDDE, F, G) -> LinearDDE:
    """The error system (43) in ``(x, e)``: ``[[A0 + B F, B F], [0, A0 - G C]]`` and ``diag(A1, A1)``."""
    F, G = np.asarray(F, float), np.asarray(G, float)
    A1, tau = model.delays[0]
    Z = np.zeros((4, 4))
    A0 = np.block([[model.A0 + model.B @ F, model.B @ F], [Z, model.A0 - G @ model.C]])
    return LinearDDE(A0, [(np.block([[A1, Z], [Z, A1]]), tau)])


def design_output_feedback(params, *, state_feedback: StateFeedbackDesign | None = None,
                           state_feedback_method: str = "spectral", state_feedback_options=None,
                           uncertainty=None, **observer_options) -> OutputFeedbackDesign:
    """``F`` and ``G`` minimising ``beta(G)`` of (47), (49) under ``||G||_F <= gain_limit``.

    ``state_feedback``: a :class:`StateFeedbackDesign` whose ``F`` is used unchanged (then
    ``state_feedback_method`` and ``state_feedback_options`` do not apply); without it,
    :func:`design_state_feedback` with those. The observer search starts, unless ``starts`` is
    given, from :func:`placed_observer_gain` (poles placed for the delay-free limit) and
    ``n_starts - 1`` seeded random gains (default :data:`DEFAULT_STARTS` starts in all); its bound
    defaults to :data:`DEFAULT_G_LIMIT`. Raises :class:`NoStabilizingGainError` when no observer
    gain found has a negative ``beta``.

    ``uncertainty`` (as for :func:`design_state_feedback`): ``G`` minimises the worst abscissa of the
    coupled 8-state loops of each scenario's plant with the observer built on the nominal model
    (the separation principle does not hold off the nominal point); without ``state_feedback`` the
    state feedback is designed robust over the same set. ``robustness`` reports the worst case of
    the whole loop; ``beta`` is still that of (45) at the nominal point.
    """
    started = time.perf_counter()
    model, _ = _design_model(params)
    if model.C is None:
        raise ArgumentError("the design model needs an output matrix C (the surface measurements of (38))")
    _check_options(observer_options, _SPECTRAL_OPTIONS - {"start_from_lmi"} | (
        _ROBUST_OPTIONS if uncertainty is not None else set()), "observer")
    if state_feedback is not None:
        if not isinstance(state_feedback, StateFeedbackDesign):
            raise ArgumentTypeError("state_feedback must be a StateFeedbackDesign, got "
                                    f"{type(state_feedback).__name__}")
        if state_feedback_options is not None:
            raise ArgumentError("give state_feedback (a design used as it is) or state_feedback_options (to design "
                                "one), not both")
        sf = state_feedback
    else:
        sf = design_state_feedback(params, state_feedback_method, uncertainty=uncertainty,
                                   **(state_feedback_options or {}))
    options = dict(observer_options)
    options.setdefault("gain_limit", DEFAULT_G_LIMIT)
    n_starts = options.pop("n_starts", DEFAULT_STARTS if uncertainty is None else DEFAULT_ROBUST_STARTS)
    if "starts" not in options:
        options["starts"] = _observer_starts(model, float(options["gain_limit"]), n_starts, int(options.get("seed", 0)))
    report = None
    if uncertainty is None:
        observer = minimize_observer_abscissa(model, **options)
    else:
        observer, report = worst_case_observer(as_uncertainty(params, uncertainty), sf.F, options.pop("starts"),
                                               **options)
        if not report.check_worst_abscissa < 0:
            raise NoStabilizingGainError(
                f"no observer gain with ||G|| <= {observer.gain_limit:g} found that stabilises every scenario's loop: "
                f"the best has a worst abscissa {report.check_worst_abscissa:.4g} at {report.check_worst_point}",
                gain=observer.gain, abscissa=report.check_worst_abscissa, design=observer)
    error = model.observer_error(observer.gain)
    beta = spectral_abscissa(error)
    if not beta < 0:
        raise NoStabilizingGainError(
            f"no observer gain with ||G|| <= {observer.gain_limit:g} found that makes (45) stable: the best has "
            f"beta = {beta:.4g}", gain=observer.gain, abscissa=beta, design=observer)
    roots = _rightmost_union(model.with_state_feedback(sf.F), error, count=4)
    A1, tau = model.delays[0]
    return OutputFeedbackDesign(
        F=sf.F, G=observer.gain, alpha=sf.spectral_abscissa, beta=beta, roots=roots,
        observer={"A0": model.A0, "A1": A1, "B": model.B, "C": model.C, "G": observer.gain, "tau": tau},
        state_feedback=sf, optimizer=observer, seconds=time.perf_counter() - started,
        converged=observer.converged if report is None else report.converged, stationarity=observer.stationarity,
        evaluations=observer.evaluations, message=observer.message if report is None else report.message,
        active_roots=_active_roots(error), robustness=report)


def tradeoff(params, gain_limits, *, kind: str = "state", **options):
    """The decay-rate/gain front: the optimal abscissa at each gain limit, as a pandas DataFrame.

    One row per limit (in increasing order): ``gain_limit``, ``abscissa`` (``alpha`` of (46) for
    ``kind="state"``, ``beta`` of (47) for ``kind="observer"``), ``gain_norm``, ``converged``,
    ``stabilizing`` and, for state feedback on a parameter set, ``time_scale_ratio``: the axial
    limit-cycle frequency over ``-alpha`` (Remark 2 asks it to stay large). A limit too small to
    stabilise is a row with ``stabilizing=False`` and the best abscissa found, not an error. Each
    limit is warm-started from the previous optimum (feasible for the larger limit), so the
    abscissa never gets worse as the limit grows. ``options`` go to the spectral design.
    """
    import pandas as pd

    if kind not in ("state", "observer"):
        raise ArgumentError(f"kind must be 'state' or 'observer', got {kind!r}")
    limits = sorted(float(v) for v in np.atleast_1d(np.asarray(gain_limits, dtype=float)))
    if not limits or not all(math.isfinite(v) and v > 0 for v in limits):
        raise ArgumentError(f"gain_limits must be positive finite numbers, got {gain_limits!r}")
    if "starts" in options:
        raise ArgumentTypeError("tradeoff chooses its own starts (the defaults and the previous optimum); "
                                "drop 'starts'")
    model, _ = _design_model(params)
    ratio_of = _time_scale_ratio(params) if kind == "state" else None
    rows, previous = [], None
    for limit in limits:
        opts = dict(options, gain_limit=limit)
        if kind == "state":
            opts = _spectral_starts(model, opts)
        else:
            opts.pop("n_starts", None)
            opts["starts"] = _observer_starts(model, limit, options.get("n_starts", DEFAULT_STARTS),
                                              int(options.get("seed", 0)))
        if previous is not None:
            opts["starts"] = [previous] + list(opts["starts"])
        search = minimize_feedback_abscissa if kind == "state" else minimize_observer_abscissa
        result = search(model, **opts)
        closed = model.with_state_feedback(result.gain) if kind == "state" else model.observer_error(result.gain)
        abscissa = spectral_abscissa(closed)
        previous = result.gain
        rows.append({"gain_limit": limit, "abscissa": abscissa, "gain_norm": float(np.linalg.norm(result.gain)),
                     "converged": result.converged, "stabilizing": bool(abscissa < 0),
                     **({"time_scale_ratio": ratio_of(abscissa)} if ratio_of else {})})
    return pd.DataFrame(rows)


def _observer_starts(model: LinearDDE, limit: float, n_starts: int, seed: int) -> list[np.ndarray]:
    shape, count = (model.dimension, model.C.shape[0]), check_count("n_starts", n_starts) - 1
    return [_into_ball(placed_observer_gain(model), limit)] + random_starts(shape, count, limit, seed)


def _time_scale_ratio(params):
    """abscissa -> axial limit-cycle frequency / (-abscissa) (Remark 2), or None without parameters."""
    if not isinstance(params, DrillingParameters):
        return None
    from ..analysis import axial_limit_cycle

    period = axial_limit_cycle(params.eta_bar ** 2, params.gamma_bar, params.tau_n0_bar).period / params.sqrt_npsi
    frequency = 2.0 * math.pi / period
    return lambda abscissa: frequency / -abscissa if abscissa < 0 else math.nan
