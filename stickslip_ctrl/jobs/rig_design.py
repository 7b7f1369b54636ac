"""``stickslip-ctrl design``: a controller for a rig file, saved with its report.

:func:`design_rig` designs one controller for a :class:`~stickslip_ctrl.rig.Rig` and writes into a
folder ``design.json`` (:meth:`~stickslip_ctrl.synthesis.StateFeedbackDesign.to_json`: schema
version, package version, gains, abscissae, convergence, certificate, the rig's scaled and SI
parameters) and ``report.md``: the gain per state in scaled and SI units, the rightmost roots of
the closed loop, the stability margins (state feedback), and a check on the full nonlinear model
(:func:`~stickslip_ctrl.validation.validate`) beside the open loop, in rpm, N m and seconds for
an SI rig.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .. import __version__
from ..analysis import torsional_design_model
from ..dde import characteristic_roots
from ..dde.bridge import stability_margins
from ..errors import ArgumentTypeError
from ..rig import Rig, default_rig
from ..simulate import as_scenario
from ..synthesis import OutputFeedbackDesign, design_method
from ..units import RAD_PER_S_TO_RPM, SIGain
from ..validation import ValidationResult, validate

__all__ = ["RigDesign", "design_rig"]


@dataclass(frozen=True)
class RigDesign:
    """What :func:`design_rig` made: the design, its checks and the files written.

    Attributes
    ----------
    rig : Rig
    method : str
        The registered method used.
    design : object
        The design.
    closed_loop, open_loop : ValidationResult
        The checks on the full model.
    files : tuple of Path
        ``design.json`` and ``report.md``.
    """

    rig: Rig
    method: str
    design: object
    closed_loop: ValidationResult
    open_loop: ValidationResult
    files: tuple[Path, ...]


def design_rig(rig: Rig | None, method: str, out, *, log: Callable[[str], None] = print) -> RigDesign:
    """Design ``method`` (a registered method, :mod:`stickslip_ctrl.synthesis.methods`) for ``rig``; write
    ``out``/design.json and ``out``/report.md (the folder is created). The closed loop is checked on the
    full model in the method's ``check_scenario``, the open loop in ``"fig3"``, both under the rig's
    ``[top_drive]`` where it has one.

    Parameters
    ----------
    rig : Rig or None
        The rig (:func:`~stickslip_ctrl.rig.load_rig`); None: the default parameters
        (:func:`~stickslip_ctrl.rig.default_rig`).
    method : str
        A registered design method.
    out : str or path
        The folder to write into.
    log : callable
        Progress messages.

    Returns
    -------
    RigDesign

    Raises
    ------
    ArgumentTypeError
        ``rig`` is not a :class:`~stickslip_ctrl.rig.Rig`.
    ArgumentError
        An unknown method.
    """
    rig = default_rig() if rig is None else rig
    if not isinstance(rig, Rig):
        raise ArgumentTypeError(f"rig must be a Rig (stickslip_ctrl.rig.load_rig) or None, got {type(rig).__name__}")
    chosen = design_method(method)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    log(f"designing {method} for {rig.name} ...")
    design = chosen.build(rig.design_target, **({"top_drive": rig.top_drive} if chosen.takes_top_drive else {}))
    log(f"  {design!r}")
    target = rig.physical if rig.physical is not None else rig.params
    scenario = as_scenario(chosen.check_scenario)
    if rig.top_drive is not None:  # the rig's machine holds both checks
        scenario = scenario.with_top_drive(rig.top_drive)
    log(f"checking on the full model (scenario {scenario.name}, {scenario.top_drive.name}) and the open loop ...")
    closed = validate(target, design, scenario)
    opened = validate(target, None, as_scenario("fig3").with_top_drive(scenario.top_drive))
    log("finding the longest control period at which the check still ends stick-slip ...")
    margins = _margins(rig, design, scenario)
    (out / "design.json").write_text(_design_json(rig, design, margins) + "\n", encoding="utf-8")
    (out / "report.md").write_text(_report(rig, method, design, closed, opened, margins), encoding="utf-8")
    files = (out / "design.json", out / "report.md")
    log(
        f"  stick-slip eliminated: {closed.stick_slip_eliminated} (open loop: {opened.stick_slip_eliminated}); "
        f"wrote {', '.join(str(f) for f in files)}"
    )
    return RigDesign(rig=rig, method=method, design=design, closed_loop=closed, open_loop=opened, files=files)


def _design_json(rig: Rig, design, margins) -> str:
    """The design's JSON, with its latency margins (key ``latency_margin``, :func:`_latency_record`)
    and, where the rig has a sampled drive, that drive and the law exported for it
    (:func:`~stickslip_ctrl.simulate.export.drive_record`)."""
    import json

    data = json.loads(design.to_json())
    data["latency_margin"] = _latency_record(rig, margins)
    drive = rig.top_drive
    if drive is not None and drive.sample_period is not None and rig.physical is not None:
        from ..simulate.export import drive_record

        data["drive"] = drive_record(design.law(torsional_design_model(rig.params)), drive, rig.physical)
    return json.dumps(data, indent=1)


class _Margins(NamedTuple):
    own: object  # LatencyMargin of the design's loop alone
    timed: object  # LatencyMargin beyond the rig's sampled drive, or None
    sampled: object  # SamplePeriodLimit of the check scenario


def _margins(rig: Rig, design, scenario) -> _Margins:
    """The latency margin of the design's loop alone and beyond the rig's sampled drive (None
    without one) (:func:`~stickslip_ctrl.drive_loop.latency_margin`), and the longest control
    period at which the check ``scenario`` still ends stick-slip
    (:func:`~stickslip_ctrl.latency_frontier.largest_sample_period`, under the scenario's drive)."""
    from ..drive_loop import latency_margin
    from ..latency_frontier import largest_sample_period

    model = torsional_design_model(rig.params)
    law = design.law(model)
    own = latency_margin(model, law)
    drive = rig.top_drive
    timed = None
    if own.abscissa < 0 and drive is not None and drive.sample_period is not None:
        timed = latency_margin(model, law, drive)
    target = rig.physical if rig.physical is not None else rig.params
    sampled = largest_sample_period(target, design, scenario=scenario, top_drive=scenario.top_drive, margin=own)
    return _Margins(own, timed, sampled)


def _latency_record(rig: Rig, margins) -> dict:
    """The latency margins for ``design.json``: in scaled time, and in ms for an SI rig; ``null``
    where the loop is not stable (``abscissa`` says how far)."""
    own, timed, sampled = margins
    scale = None if rig.physical is None else 1e3 * rig.physical.time_scale

    def entry(name, value):
        stable = value is not None and math.isfinite(value)
        out = {name: value if stable else None}
        if scale is not None:
            out[f"{name}_ms"] = value * scale if stable else None
        return out

    stable = own.abscissa < 0
    record = {"abscissa": float(own.abscissa)}
    record |= entry("margin", float(own.margin) if stable else None)
    record |= entry("largest_sample_period_linear", 2.0 * float(own.margin) if stable else None)  # ZOH: h/2
    record |= entry("largest_sample_period", float(sampled.period))
    record |= entry("sample_period_failed", float(sampled.failed_period))
    record["sample_period_scenario"] = sampled.scenario
    if timed is not None:
        record["drive_abscissa"] = float(timed.abscissa)
        record |= entry("margin_beyond_drive", float(timed.margin) if timed.abscissa < 0 else None)
    return record


def _report(rig: Rig, method: str, design, closed: ValidationResult, opened: ValidationResult, margins) -> str:
    lines = [
        f"# Design `{method}` for {rig.name}",
        "",
        f"Rig file: `{rig.source}`; stickslip-ctrl {__version__}. The gain acts as `R_fb = +F x` on the "
        "design state of (32) (the torque added to the feedforward (35)).",
        "",
    ]
    lines += _parameters(rig) + _gains(design) + _spectrum(rig, design) + _latency(rig, margins)
    lines += _string(rig, design) + _checks(rig, closed, opened)
    return "\n".join(lines) + "\n"


def _parameters(rig: Rig) -> list[str]:
    p = rig.params
    lines = ["## Parameters", "", "| scaled (16)-(17) | value |", "|---|---|"]
    lines += [f"| `{k}` | {v:.6g} |" for k, v in p.as_dict().items()]
    lines += [
        f"| `tau_n0` (nominal delay) | {p.tau_n0:.6g} |",
        f"| `sqrt(n psi)` (time-scale separation) | {p.sqrt_npsi:.4g} |",
        "",
    ]
    system = rig.physical
    if system is not None:
        lines += [
            "| SI | value |",
            "|---|---|",
            f"| nominal speed `Omega0` | {system.Omega0 * RAD_PER_S_TO_RPM:.4g} rpm |",
            f"| rate of penetration `V0` | {system.V0 * 3600:.4g} m/h |",
            f"| nominal torque `R0` (8) | {system.nominal_torque:.4g} N m |",
            f"| time scale `t* = sqrt(I1/C)` | {system.time_scale:.4g} s |",
            f"| torque scale `C` | {system.C:.4g} N m/rad |",
            "",
        ]
    return lines


def _gains(design) -> list[str]:
    lines = ["## Gains", ""]
    if design.physical is not None:
        lines += ["| state | scaled gain | SI gain |", "|---|---|---|"]
        lines += [f"| {SIGain.markdown_cells(r)} |" for r in design.F_si.rows()]
    else:
        lines += [f"F = `{np.array2string(design.F, precision=6, separator=', ')}` (scaled units)"]
    if isinstance(design, OutputFeedbackDesign):
        lines += [
            "",
            f"Observer gain G (scaled, on `y = [theta, theta']`): "
            f"`{np.array2string(design.G, precision=6, separator=', ')}`",
        ]
        if design.physical is not None:
            lines += [
                f"G in SI (row: d x_i/dt per rad and per rad/s of the measurement): "
                f"`{np.array2string(design.G_si.si, precision=6, separator=', ')}`"
            ]
    return lines + [""]


def _spectrum(rig: Rig, design) -> list[str]:
    model = torsional_design_model(rig.params).system
    loop = model.with_state_feedback(design.F)
    roots = characteristic_roots(loop, count=6).roots
    lines = [
        "## Spectrum and convergence",
        "",
        f"alpha (44) = {design.alpha:.6g}"
        + (f", beta (45) = {design.beta:.6g}" if isinstance(design, OutputFeedbackDesign) else "")
        + f"; converged: {design.converged} ({design.message or 'no message'}; {design.evaluations} evaluations)",
        "",
        "Rightmost roots of the state-feedback loop (44): " + ", ".join(f"{z.real:.5g}{z.imag:+.5g}i" for z in roots),
        "",
    ]
    certificate = getattr(design, "certificate", None)
    if certificate is not None:
        lines += [
            f"Theorem 1 certificate: alpha = {certificate.alpha:.6g}, verified: {certificate.verify()}, "
            f"domain level {design.domain_level:.4g} (radius along phi' {design.domain_radius:.4g})",
            "",
        ]
    if not isinstance(design, OutputFeedbackDesign):
        margins = stability_margins(model, design.F)
        delay = f"{margins.delay_margin:.4g} (scaled time)"
        if rig.physical is not None:
            delay += f" = {margins.delay_margin * rig.physical.time_scale * 1e3:.4g} ms"
        lines += [
            f"Margins (exact delay, loop broken at the top-drive torque): gain factor in "
            f"({margins.gain_lower:.4g}, {margins.gain_upper:.4g}), phase "
            f"{math.degrees(margins.phase_margin):.4g} degrees, input delay {delay}",
            "",
        ]
    return lines


def _latency(rig: Rig, margins) -> list[str]:
    """The measurement latency the design's loop bears (:func:`~stickslip_ctrl.drive_loop.latency_margin`),
    alone and beyond the rig's sampled drive, with the largest control period its linear loop bears."""
    scale = None if rig.physical is None else rig.physical.time_scale

    def text(value: float) -> str:
        return f"{value:.4g}" + ("" if scale is None else f" ({1e3 * value * scale:.4g} ms)")

    own, timed, sampled = margins
    lines = ["## Latency", "", _sampled_text(sampled, text), ""]
    if not own.abscissa < 0:
        return lines + [f"The loop is not stable on the design model (abscissa {own.abscissa:+.4g}).", ""]
    lines += [
        f"Measurement latency the loop bears (scaled time): {text(own.margin)}; the largest control period "
        f"of a drive without latency by the linear loop, whose zero-order hold delays by h / 2: "
        f"{text(2 * own.margin)}."
    ]
    drive = rig.top_drive
    if timed is not None:
        lines.append(
            f"Beyond the rig's drive ({drive.name}): "
            + (
                text(timed.margin)
                if timed.abscissa < 0
                else f"none, its loop is unstable (abscissa {timed.abscissa:+.4g})"
            )
            + "."
        )
    return lines + [""]


def _sampled_text(sampled, text) -> str:
    """The simulated control-period limit as a sentence."""
    where = f"the {sampled.scenario} check on the full model (a zero-order-hold drive without latency)"
    if sampled.period == 0 and sampled.failed_period == 0:
        return f"Control period: {where} does not end stick-slip even in continuous time."
    if sampled.period == 0:
        return f"Control period: {where} fails already at the shortest period tried, {text(sampled.failed_period)}."
    if not math.isfinite(sampled.failed_period):
        return f"Control period: {where} still ends stick-slip at the longest period tried, {text(sampled.period)}."
    return (
        f"Control period: {where} ends stick-slip up to {text(sampled.period)} and not at "
        f"{text(sampled.failed_period)} ({sampled.runs} runs)."
    )


#: the element counts of the string section of a design report (the second and third torsional modes
#: are within 0.2 % and 0.5 % of the distributed string's at 20 elements)
REPORT_STRING_ELEMENTS = (10, 20)


def _string(rig: Rig, design) -> list[str]:
    """For a rig with a ``[string]`` table: the string's first torsional modes, and the abscissa of
    the design's loop on the multi-element strings beside the one-mode model (spillover: a design
    fast on one mode can drive the next ones, which the one-mode model cannot show)."""
    if rig.string is None:
        return []
    from ..spillover import _linear
    from ..string import string_chain, string_modes

    model = torsional_design_model(rig.params)
    law = design.law(model)
    first = string_modes(rig, max(REPORT_STRING_ELEMENTS)).torsional[:3]
    lines = [
        "## The string's modes",
        "",
        f"First torsional modes of the {max(REPORT_STRING_ELEMENTS)}-element string (`string_modes`): "
        + ", ".join(f"{w:.4g} rad/s ({w / first[0]:.3g} x the first)" for w in first),
        "",
        "| string | loop abscissa (rotation left out) |",
        "|---|---|",
    ]
    for elements in (1, *REPORT_STRING_ELEMENTS):
        abscissa, status, _ = _linear(model, law, string_chain(rig, elements), 1)
        name = "one mode (the design model)" if elements == 1 else f"{elements} elements"
        lines.append(f"| {name} | {abscissa:+.4g} |" if status == "ok" else f"| {name} | {status} |")
    return lines + [
        "",
        "A positive abscissa on a longer string: the design drives a mode the one-mode model lacks.",
        "",
    ]


def _checks(rig: Rig, closed: ValidationResult, opened: ValidationResult) -> list[str]:
    lines = ["## Check on the full model", ""]
    if rig.physical is None:
        rows = [
            ("status", "status"),
            ("stick-slip eliminated", "stick_slip_eliminated"),
            ("torsional stick fraction (verdict window)", "torsional_stick_fraction"),
            ("bit-speed range (verdict window)", "bit_speed_range"),
            ("peak feedback torque (scaled)", "peak_controller_torque"),
        ]
        lines += ["| metric | closed loop | open loop |", "|---|---|---|"]
        lines += [f"| {label} | {_text(getattr(closed, key))} | {_text(getattr(opened, key))} |" for label, key in rows]
        return lines + [""]
    c, o = closed.si(), opened.si()
    lines += ["| metric | closed loop | open loop |", "|---|---|---|"]
    lines += [f"| {key} | {_text(c[key])} | {_text(o[key])} |" for key in c]
    ratio = c["peak_controller_torque_Nm"] / o["nominal_torque_Nm"]
    lines += ["", f"The feedback asks for a peak torque of {ratio:.3g} times the nominal torque R0."]
    return lines + [""]


def _text(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    return str(value)
