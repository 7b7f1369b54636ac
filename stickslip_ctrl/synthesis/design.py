"""The state-feedback design :func:`design_state_feedback` and what the designs share.

:mod:`.observer_design` (:func:`design_output_feedback`) and :mod:`.tradeoff` build on it.

Each accepts a :class:`~stickslip_ctrl.params.DrillingParameters` (the design model (34) then comes
from the averaging analysis) or a 4-state :class:`~stickslip_ctrl.dde.LinearDDE` design model.

The methods sit in a registry keyed by ``(method, robust)``; each entry names the function that
builds the design and the options it accepts, read from the signatures of that function and of
the solvers it forwards to, so a new solver option is accepted without editing a list here. The
options every search shares (``gain_limit``, ``starts``, ``n_starts``, ``seed``, ``time_limit``,
``max_evaluations``) are explicit keyword parameters of the design functions; given to a method
that has no search (the LMI), they are an error, as are options that contradict each other.

Sign convention: the package applies ``R_fb = +F x`` (the torque added to the feedforward) and
``G`` as in (42). The paper prints its (50) gains so that its abscissa -1.3029 is reproduced by
``R_fb = -F_opt x``; :func:`paper_gains` returns them converted.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._checks import check_options, check_real, check_seed, keyword_parameters
from ..dde import LinearDDE, SpectrumConvergenceError, characteristic_roots, spectral_abscissa
from ..dde.spectrum import delayed_state_feedback
from ..errors import ArgumentError, ArgumentTypeError
from ..params import DrillingParameters, split_physical
from ._starts import _spectral_starts
from .lmi import LMIInfeasibleError, RazumikhinCertificate, razumikhin_state_feedback
from .results import OutputFeedbackDesign, StateFeedbackDesign
from .robust import (
    DEFAULT_CHECK_POINTS,
    DEFAULT_CHECK_TOL,
    DEFAULT_MAX_ROUNDS,
    RobustReport,
    _Models,
    as_uncertainty,
    check_over,
    coefficient_polytope,
    worst_case_state_feedback,
)
from .spectral import NoStabilizingGainError, minimize_feedback_abscissa, search_options

__all__ = [
    "design_state_feedback",
    "paper_gains",
    "certified_ranges",
    "DEFAULT_F_LIMIT",
    "DEFAULT_G_LIMIT",
    "DEFAULT_C_MARGIN",
    "DEFAULT_STARTS",
    "DEFAULT_ROBUST_STARTS",
    "METHODS",
]

#: default number of starts of a worst-case design (each evaluation costs one root search per scenario)
DEFAULT_ROBUST_STARTS = 3
#: the state-feedback methods
METHODS = ("lmi", "spectral")
#: the keyword parameters every search shares (explicit in the design functions' signatures)
_SEARCH_KEYWORDS = ("gain_limit", "starts", "n_starts", "seed", "time_limit", "max_evaluations")
_E2 = np.array([0.0, 1.0, 0.0, 0.0])  # phi', the direction of the stick boundary phi' = -omega0


def paper_gains() -> dict[str, np.ndarray]:
    """The gains printed in the paper, in the package's sign convention ``R_fb = +F x``.

    ``F_spectral`` is ``-F_opt`` of (50) (the printed signs reproduce the paper's abscissa only as
    ``R_fb = -F_opt x``); ``G_spectral`` is ``G_opt`` of (50); ``F_theorem1`` the printed Theorem 1
    gain, which cannot satisfy (37) for this model (kept for comparison only).

    Returns
    -------
    dict
        ``"F_spectral"``, ``"G_spectral"``, ``"F_theorem1"``.
    """
    return {
        "F_spectral": -1e3 * np.array([[2.9832, 1.5919, 0.4945, 0.0720]]),
        "G_spectral": np.array([[-166.4527, 255.1837], [-124.9688, -10.9861], [8.0638, 112.3690], [-0.9717, 52.3055]]),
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


@dataclass(frozen=True)
class _Problem:
    """What every method needs: the user's target, its design model, omega0 (or None), the
    uncertainty (or None) and the start time."""

    params: object
    model: LinearDDE
    omega0: float | None
    uncertainty: object
    started: float

    def elapsed(self) -> float:
        return time.perf_counter() - self.started


def _design_model(target) -> tuple[LinearDDE, float | None]:
    """The LinearDDE design model and, for a parameter set, omega0 (for the domain estimate)."""
    if isinstance(target, DrillingParameters):
        from ..analysis.torsional import torsional_design_model

        return torsional_design_model(target).system, target.omega0
    if isinstance(target, LinearDDE):
        if target.dimension != 4 or target.B is None or len(target.delays) != 1:
            raise ArgumentError("a LinearDDE design model must have 4 states, an input matrix B and one delay")
        return target, None
    raise ArgumentTypeError(
        "params must be a PhysicalDrillingSystem, DrillingParameters or a LinearDDE design model, got "
        f"{type(target).__name__}"
    )


def _search_arguments(**given) -> dict:
    """The shared search keywords the caller gave (not None), the seed checked."""
    given = {name: value for name, value in given.items() if value is not None}
    if "seed" in given:
        given["seed"] = check_seed("seed", given["seed"])
    if "gain_limit" in given:
        given["gain_limit"] = check_real("gain_limit", given["gain_limit"], positive=True)
    return given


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


# ---------------------------------------------------------------------------------------------
# The state-feedback methods
# ---------------------------------------------------------------------------------------------


def _lmi(
    problem: _Problem,
    *,
    c_margin: float | None = None,
    objective: str = "gain",
    gain_bound: float | None = None,
    **solver,
) -> StateFeedbackDesign:
    """Theorem 1 at the nominal point (with the margin in ``c``), minimising the gain bound or
    maximising the certified domain along ``phi'`` under ``||F||_2 <= gain_bound``."""
    model = problem.model
    if objective not in ("gain", "domain"):
        raise ArgumentError(f"objective must be 'gain' or 'domain', got {objective!r}")
    if objective == "domain":
        if gain_bound is None:
            raise ArgumentError("objective='domain' needs gain_bound (the largest ||F||_2 allowed)")
        solver.update(gain_bound=check_real("gain_bound", gain_bound, positive=True), domain_direction=_E2)
    elif gain_bound is not None:
        raise ArgumentError("gain_bound applies to objective='domain' only")
    if c_margin is None:  # the default applies to design models of the form (34)
        c_margin = DEFAULT_C_MARGIN if _coefficients(model, strict=False) is not None else 0.0
    c_margin = check_real("c_margin", c_margin, nonnegative=True)
    cert, record = razumikhin_state_feedback(model, vertices=_margin_vertices(model, c_margin), **solver)
    return _certified_design(
        problem, cert, record, spectral_abscissa(model.with_state_feedback(cert.F)), record.message
    )


def _certified_design(
    problem: _Problem,
    cert: RazumikhinCertificate,
    record,
    alpha: float,
    message: str,
    robustness: RobustReport | None = None,
) -> StateFeedbackDesign:
    """The design of a Theorem 1 certificate: its gain, domain estimate (with ``omega0``), line search
    and, for a design model of the form (34), the certified intervals of ``c`` and ``1/rho``."""
    omega0 = problem.omega0
    return StateFeedbackDesign(
        F=cert.F,
        method="lmi",
        alpha=alpha,
        seconds=problem.elapsed(),
        certificate=cert,
        domain_level=cert.domain_level(_E2, omega0) if omega0 is not None else None,
        domain_radius=cert.domain_radius(_E2, omega0) if omega0 is not None else None,
        record=record,
        converged=record.converged,
        evaluations=len(record.trials),
        message=message,
        active_roots=_active_roots(problem.model.with_state_feedback(cert.F)),
        robustness=robustness,
        **(certified_ranges(cert) if _coefficients(problem.model, strict=False) else {}),
    )


def _polytopic_lmi(problem: _Problem, *, check_points: int = DEFAULT_CHECK_POINTS, **solver) -> StateFeedbackDesign:
    """Theorem 1 with one ``(S, X)`` at every vertex of the scenarios' coefficient polytope."""
    box = as_uncertainty(problem.params, problem.uncertainty)
    vertices, ranges = coefficient_polytope(box, check_points)
    cert, record = razumikhin_state_feedback(problem.model, vertices=vertices, **solver)
    worst, where, nominal = check_over(box, cert.F, check_points)
    if not cert.verify():
        raise LMIInfeasibleError("the polytopic certificate failed its re-verification at a vertex", [])
    polytope = (
        f"(37) at the {len(vertices)} vertices of c in [{ranges['c'][0]:.5g}, {ranges['c'][1]:.5g}], "
        f"rho in [{ranges['rho'][0]:.5g}, {ranges['rho'][1]:.5g}]; "
    )
    report = RobustReport(
        objective=worst,
        nominal_abscissa=nominal,
        check_worst_abscissa=worst,
        check_worst_point=where,
        scenarios=tuple(dict(zip(("c", "rho"), _coefficients(v)[:2], strict=True)) for v in vertices),
        rounds=1,
        converged=record.converged,
        message=polytope + record.message,
        check_points=check_points,
    )
    return _certified_design(problem, cert, record, nominal, report.message, robustness=report)


def _spectral(
    problem: _Problem, *, start_from_lmi: bool = True, latency: float = 0.0, string=None, **search
) -> StateFeedbackDesign:
    """Minimise ``alpha(F)`` of (46) under the gain bound (48) from the default or given starts; with a
    ``latency``, of the loop whose feedback acts that much late (the drive's); with a ``string``, of
    the loop on that string (the gain on the bit's and the top drive's states, the starts the
    one-mode model's)."""
    latency = check_real("latency", latency, nonnegative=True)
    options = _spectral_starts(problem.model, search, start_from_lmi, DEFAULT_STARTS, DEFAULT_F_LIMIT)
    model, picked = _on_string(problem, string)
    result = minimize_feedback_abscissa(model, input_delay=latency, feedback_states=picked, **options)
    closed = delayed_state_feedback(model, result.gain @ picked, latency)
    alpha = spectral_abscissa(closed)
    if not alpha < 0:
        raise NoStabilizingGainError(
            f"no state feedback with ||F|| <= {result.gain_limit:g} found that stabilises the design model: "
            f"the best has alpha = {alpha:.4g} (F = {np.array2string(result.gain[0], precision=4)})",
            gain=result.gain,
            abscissa=alpha,
            design=result,
        )
    return StateFeedbackDesign(
        F=result.gain,
        method="spectral",
        alpha=alpha,
        seconds=problem.elapsed(),
        optimizer=result,
        converged=result.converged,
        stationarity=result.stationarity,
        evaluations=result.evaluations,
        message=result.message,
        active_roots=_active_roots(closed),
        latency=latency,
        string_elements=1 if string is None else string.elements,
    )


def _on_string(problem: _Problem, string) -> tuple[LinearDDE, np.ndarray]:
    """The design model on ``string`` (None: the one-mode model) and the map to the states of (32)."""
    if string is None:
        return problem.model, np.eye(4)
    if not isinstance(problem.params, DrillingParameters):
        raise ArgumentError("string= needs a parameter set (or an SI system), not a LinearDDE design model")
    models = _Models(string)
    return models(problem.params), models.picked


def _robust_spectral(
    problem: _Problem,
    *,
    start_from_lmi: bool = True,
    check_points: int = DEFAULT_CHECK_POINTS,
    check_tol: float = DEFAULT_CHECK_TOL,
    max_rounds: int = DEFAULT_MAX_ROUNDS,
    string=None,
    latency: float = 0.0,
    **search,
) -> StateFeedbackDesign:
    """Minimise the worst ``alpha`` over adaptively chosen scenarios of the uncertainty set (on
    ``string``, each scenario's loop on that string: the starts are the one-mode model's; with a
    ``latency``, each loop's feedback acting that much late)."""
    latency = check_real("latency", latency, nonnegative=True)
    model = problem.model
    spectral = _spectral_starts(model, search, start_from_lmi, DEFAULT_ROBUST_STARTS, DEFAULT_F_LIMIT)
    on_string, picked = _on_string(problem, string)
    result, report = worst_case_state_feedback(
        as_uncertainty(problem.params, problem.uncertainty),
        spectral.pop("starts"),
        check_points=check_points,
        check_tol=check_tol,
        max_rounds=max_rounds,
        string=string,
        input_delay=latency,
        **spectral,
    )
    if not report.check_worst_abscissa < 0:
        raise NoStabilizingGainError(
            f"no state feedback with ||F|| <= {result.gain_limit:g} found that stabilises every scenario: the best has "
            f"a worst abscissa {report.check_worst_abscissa:.4g} at {report.check_worst_point}",
            gain=result.gain,
            abscissa=report.check_worst_abscissa,
            design=result,
        )
    ratio = _time_scale_ratio(problem.params)
    report = dataclasses.replace(report, time_scale_ratio=ratio(report.nominal_abscissa) if ratio else None)
    return StateFeedbackDesign(
        F=result.gain,
        method="spectral",
        alpha=report.nominal_abscissa,
        seconds=problem.elapsed(),
        optimizer=result,
        converged=report.converged,
        stationarity=result.stationarity,
        evaluations=result.evaluations,
        message=report.message,
        robustness=report,
        active_roots=_active_roots(delayed_state_feedback(on_string, result.gain @ picked, latency)),
        latency=latency,
        string_elements=1 if string is None else string.elements,
    )


@dataclass(frozen=True)
class _Method:
    """A registered method: the function that builds the design, the options it accepts, and
    whether the shared search keywords apply to it."""

    build: Callable[..., StateFeedbackDesign]
    options: frozenset[str]
    searches: bool


_LMI_SOLVER = keyword_parameters(razumikhin_state_feedback) - {"vertices", "domain_direction", "gain_bound"}
_SEARCH = search_options(minimize_feedback_abscissa) - set(_SEARCH_KEYWORDS)
#: the state-feedback methods by ``(method, robust)``
_STATE_FEEDBACK: dict[tuple[str, bool], _Method] = {
    ("lmi", False): _Method(_lmi, keyword_parameters(_lmi) | _LMI_SOLVER, searches=False),
    ("lmi", True): _Method(_polytopic_lmi, keyword_parameters(_polytopic_lmi) | _LMI_SOLVER, searches=False),
    ("spectral", False): _Method(_spectral, keyword_parameters(_spectral) | _SEARCH, searches=True),
    ("spectral", True): _Method(_robust_spectral, keyword_parameters(_robust_spectral) | _SEARCH, searches=True),
}


def design_state_feedback(
    params,
    method: str = "lmi",
    *,
    uncertainty=None,
    gain_limit: float | None = None,
    starts=None,
    n_starts: int | None = None,
    seed: int | None = None,
    time_limit: float | None = None,
    max_evaluations: int | None = None,
    **options,
) -> StateFeedbackDesign:
    """A state-feedback gain ``F`` (shape (1, 4)) for the torsional design model, ``R_fb = +F x``.

    Parameters
    ----------
    params : DrillingParameters, PhysicalDrillingSystem or LinearDDE
        A parameter set (its design model (34) comes from the averaging analysis), an SI system
        (scaled by (16)-(17); the design's ``F_si`` then gives the gain in SI units), or a 4-state
        design model with an input matrix and one delay.
    method : {"lmi", "spectral"}
        ``"lmi"``: Theorem 1, (37), with the smallest certified bound on ``||F||_2`` over a line
        search on ``alpha`` (options ``alpha_range``, ``grid``, ``golden_iterations``,
        ``alpha_tol``; ``c_margin``, default :data:`DEFAULT_C_MARGIN`); ``objective="domain"``
        with ``gain_bound=B`` instead maximises the certified domain along ``phi'`` (towards the
        stick boundary ``phi' = -omega0``) under ``||F||_2 <= B``.
        ``"spectral"``: minimise ``alpha(F)`` of (46) under ``||F||_2 <= gain_limit`` (48) by BFGS
        and gradient sampling from several starts (the LMI gain, unless ``start_from_lmi=False``,
        and seeded random gains); further options (``tol``, ``polish``, ``penalty``, ``radii``,
        ``stationarity_tol``, ``bfgs_max_iter``, ``samples``, ``sampling_max_iter``) go to
        :func:`~stickslip_ctrl.synthesis.spectral.minimize_feedback_abscissa`; ``latency=h``: the
        loop with the feedback ``h`` late; ``string=`` (a
        :func:`~stickslip_ctrl.string.string_chain`): the loop on that ``N``-element string
        (:func:`~stickslip_ctrl.analysis.string_model.string_design_model`), ``F`` still on the
        bit's and the top drive's states and ``alpha`` that loop's.
    uncertainty : dict or list, optional
        A box ``{field: (low, high)}`` over ``DrillingParameters`` fields, or a list of parameter
        sets (needs ``params`` a parameter set). ``"spectral"``: ``F`` minimises the worst
        ``alpha`` over scenarios chosen adaptively (options ``check_points``, ``check_tol``,
        ``max_rounds``; default :data:`DEFAULT_ROBUST_STARTS` starts); ``"lmi"``: the polytopic
        Theorem 1, one ``(S, X)`` satisfying (37) at every vertex of the scenarios' ``(c, rho)``
        box, so one certificate covers the set. ``robustness`` reports the worst case; the
        controller's feedforward stays that of the nominal point. A robust spectral design takes
        ``string=`` and ``latency=`` too: every scenario's loop on that string, its feedback that
        much late.
    gain_limit : float, optional
        Spectral: the bound on ``||F||_2``, default :data:`DEFAULT_F_LIMIT` (the paper's gain norm).
    starts : sequence of arrays (1, 4), optional
        Spectral: the starting gains (instead of the default ones; not with ``n_starts`` or
        ``start_from_lmi``).
    n_starts : int, optional
        Spectral: the number of default starts, :data:`DEFAULT_STARTS` (robust:
        :data:`DEFAULT_ROBUST_STARTS`).
    seed : int, optional
        Spectral: the seed of the random starts and of gradient sampling (default 0). Without
        ``time_limit`` the same call returns the same gain bit for bit on one machine.
    time_limit, max_evaluations : float, int, optional
        Spectral: budgets of the whole search; a design that stops on one says so
        (``converged=False`` and ``message``).
    **options
        The method's further options, as above. An unknown one raises ``TypeError``.

    Returns
    -------
    StateFeedbackDesign
        ``F``, its abscissa ``alpha`` (complete root search), convergence, and the certificate
        (LMI) or the optimiser's runs (spectral).

    Raises
    ------
    ArgumentError
        A bad value, an option that does not apply to ``method``, or options that contradict
        each other.
    LMIInfeasibleError
        (LMI) no ``alpha`` tried makes (37) feasible.
    NoStabilizingGainError
        (spectral) no gain found has a negative (worst) abscissa; it carries the best gain.

    Examples
    --------
    >>> from stickslip_ctrl import besselink2016, design_state_feedback
    >>> design = design_state_feedback(besselink2016(), "lmi")
    >>> design.converged, design.alpha < 0, design.certificate.verify()
    (True, True, True)
    >>> design.F.shape
    (1, 4)
    """
    started = time.perf_counter()
    if method not in METHODS:
        raise ArgumentError(f"method must be one of {METHODS}, got {method!r}")
    params, physical = split_physical(params)
    model, omega0 = _design_model(params)
    entry = _STATE_FEEDBACK[(method, uncertainty is not None)]
    check_options(options, entry.options, f"design_state_feedback(method={method!r})")
    search = _search_arguments(
        gain_limit=gain_limit,
        starts=starts,
        n_starts=n_starts,
        seed=seed,
        time_limit=time_limit,
        max_evaluations=max_evaluations,
    )
    if search and not entry.searches:
        raise ArgumentError(f"{sorted(search)} apply to method='spectral' only (the LMI design has no search)")
    if "starts" in search and ("n_starts" in search or "start_from_lmi" in options):
        raise ArgumentError(
            "give starts (the starting gains) or n_starts / start_from_lmi (the default starts), not both"
        )
    design = entry.build(_Problem(params, model, omega0, uncertainty, started), **search, **options)
    return _for_system(design, params, physical)


def _for_system(design, params, physical):
    """The design with the parameter set (and SI system) it was made for attached."""
    scaled = params if isinstance(params, DrillingParameters) else None
    changes = {"parameters": scaled, "physical": physical}
    if isinstance(design, OutputFeedbackDesign):
        given = design.state_feedback
        if (given.parameters, given.physical) != (scaled, physical):  # a given design made for them stays itself
            changes["state_feedback"] = dataclasses.replace(given, **changes)
    return dataclasses.replace(design, **changes)


def _coefficients(model: LinearDDE, strict: bool = True) -> tuple[float, float, float] | None:
    """``(c, rho, tau_n0)`` of a design model (34); if ``model`` is not of that form, ValueError
    (``strict``) or None."""
    from ..analysis.torsional import design_model_from_coefficients

    same = False
    if model.B is not None and model.B.shape == (4, 1) and model.B[3, 0] > 0 and len(model.delays) == 1:
        c, rho, tau = float(model.delays[0][0][1, 0]), 1.0 / float(model.B[3, 0]), float(model.delays[0][1])
        again = design_model_from_coefficients(c, rho, tau)
        same = (
            np.array_equal(again.A0, model.A0)
            and np.array_equal(again.delays[0][0], model.delays[0][0])
            and np.array_equal(again.B, model.B)
        )
    if same:
        return c, rho, tau
    if strict:
        raise ArgumentError(
            "c_margin needs a design model of the form (34) (c and 1/rho in A0, A1 and B); "
            "pass c_margin=0 for another model"
        )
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

    Parameters
    ----------
    cert : RazumikhinCertificate

    Returns
    -------
    dict
        ``{"certified_c": (low, high), "certified_inverse_rho": (low, high)}``.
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


# ---------------------------------------------------------------------------------------------
# Output feedback
# ---------------------------------------------------------------------------------------------


# ---------------------------------------------------------------------------------------------
# The decay-rate/gain front
# ---------------------------------------------------------------------------------------------


def _time_scale_ratio(params):
    """abscissa -> axial limit-cycle frequency / (-abscissa) (Remark 2), or None without parameters."""
    if not isinstance(params, DrillingParameters):
        return None
    from ..analysis import axial_limit_cycle

    period = axial_limit_cycle(params.eta_bar**2, params.gamma_bar, params.tau_n0_bar).period / params.sqrt_npsi
    frequency = 2.0 * math.pi / period
    return lambda abscissa: frequency / -abscissa if abscissa < 0 else math.nan
