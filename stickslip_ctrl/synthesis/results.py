"""The results of the design functions: small frozen records with named fields and short reprs.

Names used throughout the package: ``alpha`` is the spectral abscissa of the state-feedback loop
(44), ``beta`` that of the observer error (45) (the paper's symbols), and ``abscissa`` that of
whatever a generic search minimised (:class:`~stickslip_ctrl.synthesis.spectral.SpectralDesign`,
the trade-off table).
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..dde import LinearDDE
from ..errors import ArgumentError
from ..params import DrillingParameters, PhysicalDrillingSystem
from ..simulate.builders import observer_feedback, state_feedback
from ..simulate.controllers import RIG_SPEED_GAIN
from .lmi import LineSearch, RazumikhinCertificate
from .robust import RobustReport
from .spectral import SpectralDesign

__all__ = ["StateFeedbackDesign", "OutputFeedbackDesign"]


def _gain_text(gain: np.ndarray) -> str:
    return np.array2string(np.asarray(gain), precision=5, separator=", ", max_line_width=10_000)


def _physical(design) -> PhysicalDrillingSystem:
    if design.physical is None:
        raise ArgumentError(
            f"this {type(design).__name__} was designed from scaled parameters (or a model), so it "
            "has no SI units: design from a PhysicalDrillingSystem, or convert with "
            "stickslip_ctrl.units.state_feedback_in_si(design.F, system)"
        )
    return design.physical


@dataclass(frozen=True, repr=False)
class StateFeedbackDesign:
    """A state-feedback gain ``R_fb = F x`` for the design model (34).

    Attributes
    ----------
    F : ndarray, shape (1, 4)
        The gain on the design state ``x = [phi - n v0 beta A (tau_n0 - tau_n^crit), phi', theta, theta']``
        of (34) (bit angle and speed relative to the nominal motion, top-drive angle and speed), in the
        package's sign convention ``R_fb = +F x``: the torque added to the feedforward. The paper
        prints its (50) gain as ``-F`` of this convention (:func:`paper_gains`).
    method : str
        ``"lmi"`` (Theorem 1) or ``"spectral"`` ((46), (48)).
    alpha : float
        The spectral abscissa of the linearised closed loop (44), from a complete (counted) root
        search; for a robust design, that at the nominal point.
    seconds : float
        Wall time of the design.
    converged : bool
        Spectral: the polishing run that gave ``F`` was stationary at its smallest sampling radius
        (``stationarity``, relative, below its tolerance). LMI: the line search on ``alpha`` closed
        to its tolerance around a minimum inside the grid. ``message`` says why a run stopped, a
        budget included.
    stationarity : float
        Spectral: the relative stationarity measure at ``F`` (NaN for LMI designs).
    evaluations : int
        Abscissa evaluations (spectral) or LMI solves.
    message : str
        How the search ended.
    active_roots : int
        How many roots (conjugates counted) lie within 1e-4 of the rightmost real part.
    certificate : RazumikhinCertificate or None
        LMI: the certificate of (37).
    domain_level, domain_radius : float or None
        LMI with parameters: the largest level ``c`` of ``x^T S^-1 x <= c`` clear of the stick
        boundary ``phi' = -omega0``, and its radius along ``phi'``.
    optimizer : SpectralDesign or None
        Spectral: the search with every run.
    record : LineSearch or None
        LMI: the line search over ``alpha`` (every trial as a named row).
    robustness : RobustReport or None
        For a design over an uncertainty set, the worst case.
    certified_c, certified_inverse_rho : (float, float) or None
        LMI on a design model of the form (34): the intervals of ``c`` and ``1/rho`` over which
        the certificate's own ``(S, X)`` still satisfy (37).
    parameters : DrillingParameters or None
        The scaled parameters designed for (``None`` for a design from a model).
    physical : PhysicalDrillingSystem or None
        The SI system designed for, when the design was given one; then :attr:`F_si` holds the
        gain in SI units.
    latency : float
        The delay through which the design assumed its feedback acts (a drive's latency; 0: none);
        ``alpha`` is then the abscissa of that delayed loop.
    string_elements : int
        The string the design was made on (1: the paper's; more: ``alpha`` is the loop's on that
        :func:`~stickslip_ctrl.string.string_chain`).
    """

    F: np.ndarray
    method: str
    alpha: float
    seconds: float
    converged: bool = False
    stationarity: float = math.nan
    evaluations: int = 0
    message: str = ""
    active_roots: int = 0
    certificate: RazumikhinCertificate | None = None
    domain_level: float | None = None
    domain_radius: float | None = None
    optimizer: SpectralDesign | None = None
    record: LineSearch | None = None
    robustness: RobustReport | None = None
    certified_c: tuple[float, float] | None = None
    certified_inverse_rho: tuple[float, float] | None = None
    parameters: DrillingParameters | None = None
    physical: PhysicalDrillingSystem | None = None
    latency: float = 0.0
    string_elements: int = 1

    def law(self, model, *, switch_on: float = 0.0, baseline_speed_gain: float = RIG_SPEED_GAIN):
        """The simulator law of this gain on ``model``: ``R - R0 = R_ff + F x`` (44) from ``switch_on``.

        Parameters
        ----------
        model : TorsionalDesignModel
            The design model whose feedforward (35) and twist offset the law uses.
        switch_on : float
            When the feedback takes over from the rig's speed loop.
        baseline_speed_gain : float
            That speed loop's gain ``k`` (``R_ff - k theta'`` before the switch-on).

        Returns
        -------
        StateFeedback
        """
        return state_feedback(model, self.F, switch_on=switch_on, baseline_speed_gain=baseline_speed_gain)

    @property
    def F_si(self):
        """``F`` in SI units (:class:`~stickslip_ctrl.units.SIGain`: torque [N m] per rad and per
        rad/s of each state); needs a design from a :class:`~stickslip_ctrl.params.PhysicalDrillingSystem`."""
        from ..units import state_feedback_in_si

        return state_feedback_in_si(self.F, _physical(self))

    @property
    def spectral_abscissa(self) -> float:
        """Deprecated name of :attr:`alpha`."""
        warnings.warn(
            "StateFeedbackDesign.spectral_abscissa is deprecated; use .alpha", DeprecationWarning, stacklevel=2
        )
        return self.alpha

    def to_json(self) -> str:
        """This design as JSON (:mod:`stickslip_ctrl.synthesis._serial`: gains, abscissa, convergence,
        certificate; not the optimiser's runs, the line search or the robustness report)."""
        from ._serial import state_feedback_dict

        return json.dumps(state_feedback_dict(self), indent=1)

    @classmethod
    def from_json(cls, text: str) -> StateFeedbackDesign:
        """A design saved by :meth:`to_json` (``optimizer``, ``record`` and ``robustness`` are ``None``)."""
        from ._serial import load_state_feedback

        return load_state_feedback(text)

    def __repr__(self) -> str:
        robust = ", robust" if self.robustness is not None else ""
        return (
            f"StateFeedbackDesign(method={self.method!r}{robust}, F={_gain_text(self.F)}, alpha={self.alpha:.6g}, "
            f"converged={self.converged}, seconds={self.seconds:.3g})"
        )


@dataclass(frozen=True, repr=False)
class OutputFeedbackDesign:
    """Observer-based output feedback (42): ``R_fb = F xhat``, observer gain ``G`` (shape (4, 2)).

    Attributes
    ----------
    F : ndarray, shape (1, 4)
        The state feedback applied to the estimate (that of ``state_feedback``).
    G : ndarray, shape (4, 2)
        The observer gain on the surface measurements ``y = [theta, theta']`` of (38).
    alpha, beta : float
        The spectral abscissae of (44) and of the observer error (45).
    roots : ndarray
        The four rightmost roots of the error system (43), computed as the union of those of
        (44) and (45) (the separation principle); where a near-multiple cluster leaves the
        collocation unconverged, its best roots (``alpha`` and ``beta`` are certified on their own).
    observer : LinearDDE
        The model the observer (42) runs on (``A0``, one delay ``(A1, tau)``, ``B``, ``C``): with ``G``,
        ``xhat' = A0 xhat + A1 xhat(t - tau) + B R_fb + G (y - C xhat)``.
    state_feedback : StateFeedbackDesign
        The design ``F`` comes from.
    optimizer : SpectralDesign
        The observer search with every run.
    seconds : float
        Wall time, the state feedback included when it was designed here.
    converged, stationarity, evaluations, message : bool, float, int, str
        The observer search's (the state feedback's are in ``state_feedback``).
    active_roots : int
        How many roots of (45) (conjugates counted) lie within 1e-4 of ``beta``.
    robustness : RobustReport or None
        For a design over an uncertainty set, the worst case of the whole loop.
    parameters, physical : DrillingParameters, PhysicalDrillingSystem or None
        As for :class:`StateFeedbackDesign`; with ``physical``, :attr:`F_si` and :attr:`G_si`.
    """

    F: np.ndarray
    G: np.ndarray
    alpha: float
    beta: float
    roots: np.ndarray
    observer: LinearDDE
    state_feedback: StateFeedbackDesign
    optimizer: SpectralDesign | None
    seconds: float = math.nan
    converged: bool = False
    stationarity: float = math.nan
    evaluations: int = 0
    message: str = ""
    active_roots: int = 0
    robustness: RobustReport | None = field(default=None)
    parameters: DrillingParameters | None = None
    physical: PhysicalDrillingSystem | None = None

    def law(self, model, *, switch_on: float = 0.0, baseline_speed_gain: float = RIG_SPEED_GAIN):
        """The simulator law of this design on ``model``: the observer (42) on ``model``'s design
        model, ``R_fb = F xhat`` from ``switch_on``.

        Parameters
        ----------
        model : TorsionalDesignModel
            The design model the observer runs on (its feedforward and twist offset too).
        switch_on : float
            When the feedback takes over from the rig's speed loop.
        baseline_speed_gain : float
            That speed loop's gain ``k``.

        Returns
        -------
        ObserverFeedback
        """
        return observer_feedback(model, self.F, self.G, switch_on=switch_on, baseline_speed_gain=baseline_speed_gain)

    @property
    def F_si(self):
        """``F`` in SI units (see :attr:`StateFeedbackDesign.F_si`)."""
        from ..units import state_feedback_in_si

        return state_feedback_in_si(self.F, _physical(self))

    @property
    def G_si(self):
        """``G`` in SI units (:class:`~stickslip_ctrl.units.SIObserverGain`)."""
        from ..units import observer_gain_in_si

        return observer_gain_in_si(self.G, _physical(self))

    def to_json(self) -> str:
        """This design as JSON (with its state feedback; not the optimisers' runs)."""
        from ._serial import output_feedback_dict

        return json.dumps(output_feedback_dict(self), indent=1)

    @classmethod
    def from_json(cls, text: str) -> OutputFeedbackDesign:
        """A design saved by :meth:`to_json` (``optimizer`` and ``robustness`` are ``None``)."""
        from ._serial import load_output_feedback

        return load_output_feedback(text)

    def __repr__(self) -> str:
        robust = ", robust" if self.robustness is not None else ""
        return (
            f"OutputFeedbackDesign(F={_gain_text(self.F)}, G=<4x2, norm {np.linalg.norm(self.G):.4g}>{robust}, "
            f"alpha={self.alpha:.6g}, beta={self.beta:.6g}, converged={self.converged}, "
            f"seconds={self.seconds:.3g})"
        )
