"""Controller synthesis for the torsional design model: Theorem 1 (LMI) and the spectral design (46)-(50).

``design_state_feedback(params, method="lmi" | "spectral")`` and ``design_output_feedback(params)``
accept a :class:`~stickslip_ctrl.params.DrillingParameters` (the design model then comes from the
averaging analysis) or a 4-state :class:`~stickslip_ctrl.dde.LinearDDE` design model.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..dde import LinearDDE, characteristic_roots, spectral_abscissa
from ..params import DrillingParameters
from .lmi import LMIInfeasibleError, RazumikhinCertificate, razumikhin_state_feedback
from .spectral import SpectralDesign, minimize_feedback_abscissa, minimize_observer_abscissa

__all__ = [
    "StateFeedbackDesign",
    "OutputFeedbackDesign",
    "design_state_feedback",
    "design_output_feedback",
    "paper_gains",
    "LMIInfeasibleError",
    "RazumikhinCertificate",
]

_LMI_OPTIONS = {"alpha_range", "grid", "golden_iterations"}
_SPECTRAL_OPTIONS = {"starts", "n_starts", "start_scale", "seed", "tol", "time_limit", "max_evaluations", "gain_limit",
                     "start_from_lmi",
                     "bfgs_max_iter", "radii", "samples", "stationarity_tol", "sampling_max_iter"}


def paper_gains() -> dict[str, np.ndarray]:
    """The gains printed in the paper, with the sign convention of ``conventions.md``.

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


def _design_model(target) -> tuple[LinearDDE, float | None]:
    """The LinearDDE design model and, for a parameter set, omega0 (for the domain estimate)."""
    if isinstance(target, DrillingParameters):
        from ..analysis.torsional import torsional_design_model

        return torsional_design_model(target).system, target.omega0
    if isinstance(target, LinearDDE):
        if target.dimension != 4 or target.B is None or len(target.delays) != 1:
            raise ValueError("a LinearDDE design model must have 4 states, an input matrix B and one delay")
        return target, None
    raise TypeError(f"expected DrillingParameters or a LinearDDE design model, got {type(target).__name__}")


def _check_options(options: dict, allowed: set, method: str) -> None:
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise TypeError(f"unknown option(s) {unknown} for method {method!r}; accepted: {sorted(allowed)}")


@dataclass(frozen=True)
class StateFeedbackDesign:
    """A state-feedback gain ``R_fb = F x`` for the design model.

    ``spectral_abscissa`` is that of the linearised closed loop (44) (complete root search).
    ``certificate`` (LMI): the Razumikhin certificate of (37); ``domain_level`` the largest level
    ``c`` of ``x^T S^-1 x <= c`` clear of ``phi' = -omega0`` (needs ``omega0``). ``record``: the
    alpha line search (LMI) or the optimiser runs (spectral).
    """

    F: np.ndarray
    method: str
    spectral_abscissa: float
    seconds: float
    certificate: RazumikhinCertificate | None = None
    domain_level: float | None = None
    domain_radius: float | None = None
    optimizer: SpectralDesign | None = field(default=None, repr=False)
    record: dict = field(default_factory=dict, repr=False)


def design_state_feedback(params, method: str = "lmi", **options) -> StateFeedbackDesign:
    """A state-feedback gain ``F`` (shape (1, 4)) for the torsional design model.

    ``method="lmi"``: Theorem 1, (37), with the smallest certified bound on ``||F||`` over a line
    search on ``alpha`` (options ``alpha_range``, ``grid``, ``golden_iterations``).
    ``method="spectral"``: minimise ``alpha(F)`` of (46) by BFGS and gradient sampling from several
    starts (options ``starts``, ``n_starts``, ``seed``, ``time_limit``, ...; by default the LMI gain is
    one of the starts, ``start_from_lmi=False`` turns that off).
    """
    started = time.perf_counter()
    model, omega0 = _design_model(params)
    if method == "lmi":
        _check_options(options, _LMI_OPTIONS, method)
        cert, record = razumikhin_state_feedback(model, **options)
        alpha = spectral_abscissa(model.with_state_feedback(cert.F))
        e2 = np.array([0.0, 1.0, 0.0, 0.0])
        level = cert.domain_level(e2, omega0) if omega0 is not None else None
        radius = cert.domain_radius(e2, omega0) if omega0 is not None else None
        return StateFeedbackDesign(F=cert.F, method="lmi", spectral_abscissa=alpha,
                                   seconds=time.perf_counter() - started, certificate=cert, domain_level=level,
                                   domain_radius=radius, record=record)
    if method == "spectral":
        _check_options(options, _SPECTRAL_OPTIONS, method)
        start_from_lmi = options.pop("start_from_lmi", True)
        if "starts" not in options:
            starts = [np.zeros((1, 4))]
            if start_from_lmi:
                try:
                    starts.append(razumikhin_state_feedback(model)[0].F)
                except LMIInfeasibleError:
                    pass
            options["starts"] = starts
        result = minimize_feedback_abscissa(model, **options)
        alpha = spectral_abscissa(model.with_state_feedback(result.gain))
        return StateFeedbackDesign(F=result.gain, method="spectral", spectral_abscissa=alpha,
                                   seconds=time.perf_counter() - started, optimizer=result)
    raise ValueError(f"method must be 'lmi' or 'spectral', got {method!r}")


@dataclass(frozen=True)
class OutputFeedbackDesign:
    """Observer-based output feedback (42): ``R_fb = F xhat``, observer gain ``G`` (shape (4, 2)).

    ``alpha`` and ``beta`` are the spectral abscissae of (44) and (45); ``roots`` the rightmost
    roots of the block-triangular error system (43), which by the separation principle are the
    union of those of (44) and (45) (the four rightmost here). ``observer`` holds ``A0, A1, B, C, G, tau`` of (42).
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


def design_output_feedback(params, *, state_feedback_method: str = "spectral", state_feedback_options=None,
                           **observer_options) -> OutputFeedbackDesign:
    """``F`` by :func:`design_state_feedback` and ``G`` minimising ``beta(G)`` of (47), (49).

    The observer search starts, unless ``starts`` or ``n_starts`` is given, from
    :func:`placed_observer_gain` (poles placed for the delay-free limit).
    """
    started = time.perf_counter()
    model, _ = _design_model(params)
    if model.C is None:
        raise ValueError("the design model needs an output matrix C (the surface measurements of (38))")
    _check_options(observer_options, _SPECTRAL_OPTIONS - {"start_from_lmi"}, "observer")
    sf = design_state_feedback(params, state_feedback_method, **(state_feedback_options or {}))
    if "starts" not in observer_options and "n_starts" not in observer_options:
        observer_options["starts"] = [placed_observer_gain(model)]
    observer = minimize_observer_abscissa(model, **observer_options)
    beta = spectral_abscissa(model.observer_error(observer.gain))
    roots = characteristic_roots(closed_loop_43(model, sf.F, observer.gain), count=4).roots
    A1, tau = model.delays[0]
    return OutputFeedbackDesign(
        F=sf.F, G=observer.gain, alpha=sf.spectral_abscissa, beta=beta, roots=roots,
        observer={"A0": model.A0, "A1": A1, "B": model.B, "C": model.C, "G": observer.gain, "tau": tau},
        state_feedback=sf, optimizer=observer, seconds=time.perf_counter() - started)
