"""Closed-loop validation: any gain on the full nonlinear model (12)-(15), (18) (Section V's figures).

``validate(params, design, scenario=...)`` runs a design's law (``design.law(model)``, a
simulator law, a bare gain or ``None`` for the open loop) in a
:class:`~stickslip_ctrl.simulate.Scenario` and returns the metrics that decide whether torsional
stick-slip is gone. The paper's scenarios (:data:`~stickslip_ctrl.simulate.SCENARIOS`) start from
the Fig. 3 initial conditions: ``"fig3"`` (the open loop, ``design=None``), ``"fig8"`` (state
feedback on from the start), ``"fig9"`` (switched on at ``tau = 25``, during the open-loop
stick-slip) and ``"fig10"`` (observer-based output feedback, 10 % initial observer error in the
downhole variables and none in the surface ones; Figs. 11-12 are its observer errors). A scenario
does not choose the law: the design does.

The open loop (``baseline``) is the rig without stick-slip control. By default
(``"speed_loop"``) that is ``R - R0 = R_ff - k theta'``, the feedforward of (35) with the rig's
top-drive speed loop (:data:`~stickslip_ctrl.simulate.RIG_SPEED_GAIN`); it shows the recurring
torsional stick-slip cycle. ``"constant_torque"`` (``R - R0 = R_ff``) and ``"nominal_torque"``
(``R = R0``) are the constant-torque readings, which have no stable mean speed (see
:mod:`stickslip_ctrl.simulate.controllers`): the first stalls, the second spins up.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .analysis import axial_limit_cycle, torsional_design_model
from .errors import ArgumentError
from .params import DrillingParameters, PhysicalDrillingSystem, split_physical
from .simulate import RIG_SPEED_GAIN, SCENARIOS, OpenLoop, Scenario, SimulationResult, as_scenario
from .units import RAD_PER_S_TO_RPM
from .verdict import controller_abscissa, judge_run, torsional_period, transient_end, verdict_window

__all__ = ["SCENARIOS", "BASELINES", "ValidationResult", "validate"]


#: open-loop readings accepted by ``validate(..., baseline=...)``
BASELINES = ("speed_loop", "constant_torque", "nominal_torque")


@dataclass(frozen=True)
class ValidationResult:
    """Metrics of one closed-loop (or open-loop) run on the full model.

    Windows: ``final_window`` is the verdict window of :mod:`stickslip_ctrl.verdict`,
    ``[t_end - W, t_end]`` with ``W = max(3 T, t_end/4)`` (``T`` the torsional period), which begins
    after the loop's transient ``switch_on + 5/|loop_abscissa|``. ``stick_slip_eliminated`` means the
    run reached its end without bit bounce or divergence, spent no time in torsional stick in that
    window, and its bit speed settled there (its range and mean within the bands of
    :func:`~stickslip_ctrl.verdict.judge_run`); ``verdict_reason`` says which condition failed.
    ``loop_abscissa``: the spectral abscissa of the simulated loop's linear model
    (:func:`~stickslip_ctrl.verdict.loop_system`).
    ``bit_speed_range_after_first_stick``: the bit-speed range from the first torsional stick to
    the end. ``peak_controller_torque``: the largest ``|R_fb|`` of the design from its switch-on.
    ``time_scale_ratio`` is the axial limit-cycle frequency over
    the closed-loop torsional decay rate ``-alpha`` of (44) (large: the time scales stay separated,
    Remark 2). ``observer_error_envelope``: the largest ``|xhat - x|`` per state over the final window.

    For a Theorem 1 design (an LMI certificate with a domain estimate): ``history_level`` is the
    supremum of the Lyapunov-Razumikhin function ``x^T S^-1 x`` over the state's history segment
    ``[switch_on - tau_n0, switch_on]`` at the switch-on (the state at ``t = 0`` and, for a later
    switch-on, the simulated samples of that segment), ``certified_level`` the design's
    ``domain_level``, and ``inside_certified_domain`` whether the first is at most the second: only
    then does the certificate vouch for this run. ``None`` for other designs.

    Attributes
    ----------
    scenario, status : str
        The scenario's name and how the run ended.
    t_end : float
    final_window : (float, float)
    torsional_stick_fraction, bit_speed_range : float
        On the verdict window.
    bit_speed_range_after_first_stick : float
    first_torsional_stick : float or None
    axial_amplitude : float
        The range of ``u'`` on the verdict window.
    peak_controller_torque : float
    time_scale_ratio : float or None
    observer_error_envelope : ndarray or None
    bit_bounce : float or None
    stick_slip_eliminated : bool
        The verdict (:func:`~stickslip_ctrl.verdict.judge_run`).
    loop_abscissa : float
    verdict_reason : str or None
        Why stick-slip is not eliminated (:data:`~stickslip_ctrl.verdict.VERDICT_REASONS`).
    mean_bit_speed : float
        The mean bit speed on the verdict window.
    top_drive : str
        The name of the scenario's top drive that held the run.
    simulation : SimulationResult
        The run.
    history_level, certified_level : float or None
    inside_certified_domain : bool or None
    physical : PhysicalDrillingSystem or None
        The SI system, for :meth:`si`.
    """

    scenario: str
    status: str
    t_end: float
    final_window: tuple[float, float]
    torsional_stick_fraction: float
    bit_speed_range: float
    bit_speed_range_after_first_stick: float
    first_torsional_stick: float | None
    axial_amplitude: float
    peak_controller_torque: float
    time_scale_ratio: float | None
    observer_error_envelope: np.ndarray | None
    bit_bounce: float | None
    stick_slip_eliminated: bool
    loop_abscissa: float
    simulation: SimulationResult = field(repr=False)
    verdict_reason: str | None = None
    mean_bit_speed: float = math.nan
    top_drive: str = "unlimited"
    history_level: float | None = None
    certified_level: float | None = None
    inside_certified_domain: bool | None = None
    physical: PhysicalDrillingSystem | None = field(default=None, repr=False)

    def si(self) -> dict:
        """The metrics in an engineer's units (needs a run of a :class:`PhysicalDrillingSystem`):
        times [s], bit speeds [rpm], the axial velocity range [m/s] and torques [N m]."""
        system = self.physical
        if system is None:
            raise ArgumentError(
                "this validation ran on scaled parameters; pass a PhysicalDrillingSystem to "
                "validate() for metrics in SI units"
            )
        t_star, rpm = system.time_scale, RAD_PER_S_TO_RPM / system.time_scale

        def seconds(value):
            return None if value is None else float(value) * t_star

        return {
            "t_end_s": seconds(self.t_end),
            "final_window_s": [seconds(v) for v in self.final_window],
            "first_torsional_stick_s": seconds(self.first_torsional_stick),
            "nominal_speed_rpm": system.Omega0 * RAD_PER_S_TO_RPM,
            "bit_speed_range_rpm": self.bit_speed_range * rpm,
            "bit_speed_range_after_first_stick_rpm": self.bit_speed_range_after_first_stick * rpm,
            "axial_velocity_range_m_per_s": self.axial_amplitude * system.length_scale / t_star,
            "nominal_torque_Nm": system.nominal_torque,
            "peak_controller_torque_Nm": self.peak_controller_torque * system.C,
            "torsional_stick_fraction": self.torsional_stick_fraction,
            "stick_slip_eliminated": self.stick_slip_eliminated,
            "verdict_reason": self.verdict_reason,
            "top_drive": self.top_drive,
        }

    def as_dict(self) -> dict:
        """JSON-ready metrics."""
        return {
            "status": self.status,
            "t_end": self.t_end,
            "final_window": list(self.final_window),
            "torsional_stick_fraction": self.torsional_stick_fraction,
            "bit_speed_range": self.bit_speed_range,
            "bit_speed_range_after_first_stick": self.bit_speed_range_after_first_stick,
            "first_torsional_stick": self.first_torsional_stick,
            "axial_amplitude": self.axial_amplitude,
            "peak_controller_torque": self.peak_controller_torque,
            "time_scale_ratio": self.time_scale_ratio,
            "observer_error_envelope": (
                None if self.observer_error_envelope is None else [float(v) for v in self.observer_error_envelope]
            ),
            "bit_bounce": self.bit_bounce,
            "history_level": self.history_level,
            "certified_level": self.certified_level,
            "inside_certified_domain": self.inside_certified_domain,
            "stick_slip_eliminated": self.stick_slip_eliminated,
            "verdict_reason": self.verdict_reason,
            "top_drive": self.top_drive,
            "loop_abscissa": self.loop_abscissa,
        }


@lru_cache(maxsize=64)
def _axial_period(eta_bar2: float, gamma_bar: float, tau_bar_n: float) -> float:
    """Fast-time period of the axial limit cycle (cached: validations of one design point share it)."""
    return axial_limit_cycle(eta_bar2, gamma_bar, tau_bar_n).period


def validate(
    params: DrillingParameters,
    design=None,
    scenario: Scenario | str = "fig8",
    *,
    t_end: float | None = None,
    switch_on: float | None = None,
    output_step: float = 0.01,
    baseline: str = "speed_loop",
    speed_gain: float = RIG_SPEED_GAIN,
) -> ValidationResult:
    """Run ``design`` (``None`` for the open loop) in ``scenario`` on the full model and measure it.

    Parameters
    ----------
    params : DrillingParameters or PhysicalDrillingSystem
        The plant (an SI system is scaled by (16)-(17), and :meth:`ValidationResult.si` then gives
        the metrics in rpm, N m and seconds).
    design : design result, baseline, TorqueLaw, array or None
        The controller: anything with ``law(model, ...)`` (the package's designs and baselines),
        a simulator law as built, or a bare gain ``F`` of shape (1, 4) (state feedback);
        ``None`` runs the rig's open loop.
    scenario : Scenario or {"fig3", "fig8", "fig9", "fig10"}
        The start, switch-on, horizon, observer error and top drive of the run
        (:class:`~stickslip_ctrl.simulate.Scenario`; the names are the paper's, module docstring).
    t_end : float, optional
        Horizon (default the scenario's, else 100); it must hold the verdict window after the
        loop's transient.
    switch_on : float, optional
        When the controller takes over (default: the scenario's).
    output_step : float
        Spacing of the recorded trajectories.
    baseline : {"speed_loop", "constant_torque", "nominal_torque"}
        The open loop (``design=None``) and the torque law before the switch-on of the others:
        ``R - R0 = R_ff - speed_gain theta'``, ``R - R0 = R_ff``, or (open loop only) ``R = R0``.
    speed_gain : float
        The rig's top-drive speed-loop gain.

    Returns
    -------
    ValidationResult
        The verdict ``stick_slip_eliminated`` with its evidence (window, stick fraction, bit-speed
        range, bit bounce), torque, time-scale and observer-error metrics, and the run itself.

    Raises
    ------
    ArgumentError
        ``t_end`` too short for the verdict window (:mod:`stickslip_ctrl.verdict`; the message
        names the minimum ``t_end``), or an unknown scenario or baseline.
    ArgumentTypeError
        A design that is none of the above.

    Examples
    --------
    >>> from stickslip_ctrl import besselink2016, design_state_feedback
    >>> from stickslip_ctrl.validation import validate
    >>> params = besselink2016()
    >>> validate(params, None, "fig3").stick_slip_eliminated
    False
    >>> validate(params, design_state_feedback(params, "lmi"), "fig8").stick_slip_eliminated
    True
    """
    params, physical = split_physical(params)
    scenario = as_scenario(scenario)
    if switch_on is not None:
        scenario = dataclasses.replace(scenario, switch_on=switch_on)
    if baseline not in BASELINES:
        raise ArgumentError(f"baseline must be one of {BASELINES}, got {baseline!r}")
    if baseline == "nominal_torque" and design is not None:
        raise ArgumentError("baseline 'nominal_torque' is an open loop: it takes design=None")
    k = 0.0 if baseline != "speed_loop" else speed_gain
    model = torsional_design_model(params)
    law = OpenLoop(0.0) if baseline == "nominal_torque" else scenario.law(design, model, baseline_speed_gain=k)
    on = 0.0 if design is None else scenario.switch_on
    t_end = _horizon(t_end, scenario, on)
    alpha = controller_abscissa(model, law).abscissa
    window = verdict_window(
        t_end, period=torsional_period(model, speed_gain), transient=transient_end(alpha, on)
    ).bounds
    run = scenario.simulate(params, law, model=model, t_end=t_end, output_step=output_step)
    metrics = _run_metrics(run, params, window)
    verdict = judge_run(run, window)
    feedback_torque = np.abs(run.torque - law.feedforward)[run.t >= on]  # the design's R_fb
    peak = _largest(feedback_torque) if design is not None else 0.0
    envelope = None
    if law.estimates_state:
        x = model.state(run.phi, run.phi_dot, run.theta, run.theta_dot)
        inside = (run.t >= window[0]) & (run.t <= window[1])
        envelope = np.array([_largest(row) for row in np.abs(run.xhat - x)[:, inside]])
    return ValidationResult(
        scenario=scenario.name,
        status=run.status,
        t_end=float(t_end),
        final_window=window,
        **metrics,
        peak_controller_torque=peak,
        time_scale_ratio=_time_scale_ratio(params, alpha) if design is not None else None,
        observer_error_envelope=envelope,
        stick_slip_eliminated=verdict.eliminated,
        verdict_reason=verdict.reason,
        mean_bit_speed=verdict.mean_speed,
        top_drive=scenario.top_drive.name,
        loop_abscissa=float(alpha),
        simulation=run,
        physical=physical,
        **_certified_domain(design, model, run, on),
    )


#: the horizon of :func:`validate` when neither the call nor the scenario gives one
DEFAULT_T_END = 100.0


def _horizon(t_end, scenario: Scenario, on: float) -> float:
    t_end = t_end if t_end is not None else (scenario.t_end if scenario.t_end is not None else DEFAULT_T_END)
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > max(on, 0.0)):
        raise ArgumentError(f"t_end must be finite and after the switch-on time {on}, got {t_end!r}")
    return float(t_end)


def _run_metrics(run, params: DrillingParameters, window) -> dict:
    """The stick, bit-speed, axial and bounce metrics of one run on its verdict window."""
    events = run.events
    first_stick = float(events.torsional_stick[0, 0]) if len(events.torsional_stick) else None
    speed = run.phi_dot + params.omega0
    inside = (run.t >= window[0]) & (run.t <= window[1])
    after = run.t >= (first_stick if first_stick is not None else window[0])
    return {
        "torsional_stick_fraction": float(run.torsional_stick_fraction(window)),
        "bit_speed_range": float(run.bit_speed_range(window)),
        "bit_speed_range_after_first_stick": _spread(speed[after]),
        "first_torsional_stick": first_stick,
        "axial_amplitude": _spread(run.u_dot[inside]),
        "bit_bounce": events.bit_bounce,
    }


def _spread(values: np.ndarray) -> float:
    """``max - min`` of the finite values (NaN where none is: the run stopped before them)."""
    finite = values[np.isfinite(values)]
    return float(finite.max() - finite.min()) if finite.size else math.nan


def _largest(values: np.ndarray) -> float:
    """The largest finite value (NaN where none is)."""
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else math.nan


def _time_scale_ratio(params: DrillingParameters, alpha: float) -> float | None:
    """The axial limit cycle's frequency over the loop's decay rate ``-alpha`` (None for a loop that does not decay)."""
    period = _axial_period(params.eta_bar**2, params.gamma_bar, params.tau_n0_bar)
    axial_frequency = 2.0 * math.pi / (period / params.sqrt_npsi)
    return axial_frequency / -alpha if alpha < 0 else None


def _certified_domain(design, model, run, switch_on: float) -> dict:
    """The history's Lyapunov-Razumikhin level against the certified one (ValidationResult docstring)."""
    cert = getattr(design, "certificate", None)
    level = getattr(design, "domain_level", None)
    if cert is None or level is None:
        return {}
    segment = (run.t >= max(0.0, switch_on - model.tau_n0)) & (run.t <= switch_on)
    x = model.state(run.phi, run.phi_dot, run.theta, run.theta_dot)[:, segment]  # (4, samples)
    values = np.einsum("is,ij,js->s", x, np.linalg.inv(cert.S), x)
    history = float(np.max(values))
    return {"history_level": history, "certified_level": float(level), "inside_certified_domain": history <= level}
