"""``stickslip-ctrl reproduce``: the paper's computations end to end, written to a folder.

Runs, on the default parameters, every step this version of the package has, writes one PNG
per figure, ``summary.json`` (each reproduced number as ``{"computed": ..., "paper": ...}``)
and ``report.md``.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from .._pool import kept_pool, stop_pool
from ..analysis import axial_limit_cycle, torsional_design_model
from ..analysis.figures import (
    fig4_stability_chart,
    fig5_axial_limit_cycle,
    fig6_averaged_contact,
    fig7_averaged_torques,
)
from ..dde import characteristic_roots, spectral_abscissa
from ..dde.bridge import margins_figure, stability_margins
from ..errors import ArgumentError, ArgumentTypeError
from ..params import besselink2016
from ..rig import Rig
from ..robustness import benchmark_box
from ..simulate import RIG_SPEED_GAIN
from ..simulate.figures import observer_error_figures, velocity_figure
from ..synthesis import DEFAULT_F_LIMIT, design_output_feedback, design_state_feedback, paper_gains, tradeoff
from ..synthesis.figures import tradeoff_figure
from ..validation import SCENARIOS, validate
from ._frontier_stages import frontier_stage, latency_stage, spillover_stage
from ._report import _report
from .compare import compare, comparison_figure, default_top_drives

__all__ = ["reproduce", "PAPER_VALUES"]

#: Values the paper reports (Besselink et al. 2016, Sections III-V).
PAPER_VALUES = {
    "alpha_open_loop": 0.2814,
    "alpha_state_feedback_spectral": -1.3029,
    "beta_observer": -3.2955,
    "axial_period": 11.95,
}


def _complex_list(values) -> list[list[float]]:
    return [[float(z.real), float(z.imag)] for z in values]


def _pair(computed, paper=None) -> dict:
    return {"computed": computed, "paper": paper}


#: the figure formats :func:`reproduce` writes, and their resolution (raster formats)
FORMATS, DPI = ("png", "pdf", "svg"), 150


def reproduce(
    out: str | Path,
    *,
    quick: bool = False,
    log: Callable[[str], None] = print,
    format: str = "png",
    rig: Rig | None = None,
) -> dict:
    """Run what the package can reproduce; write figures, ``summary.json`` and ``report.md`` into ``out``.

    ``format``: ``"png"`` (at 150 dpi), ``"pdf"`` or ``"svg"``.

    ``rig``: run the same analysis, designs and scenarios on a rig file's system
    (:func:`~stickslip_ctrl.rig.load_rig`) instead of the default parameters; the paper's numbers
    and printed gains, which belong to the paper's rig, are then left out, and an SI rig's gains and
    closed-loop metrics are also reported in SI units.

    ``out`` must name a folder (an empty string is refused rather than taken as the working directory).

    Parameters
    ----------
    out : str or path
        The folder (created).
    quick : bool
        Smaller grids and budgets.
    log : callable
        Progress messages.
    format : {"png", "pdf", "svg"}
        The figures' format.
    rig : Rig, optional
        A rig instead of the paper's parameters.

    Returns
    -------
    dict
        The summary written to ``summary.json``.

    Raises
    ------
    ArgumentError
        An empty ``out`` or an unknown format.
    ArgumentTypeError
        ``rig`` is not a :class:`~stickslip_ctrl.rig.Rig`.
    """
    job = _Job.of(out, quick, log, format, rig)
    pending_front = _start_front(job)
    try:
        cycle = _axial_stage(job)
        analysis = _model_stage(job)
        designs = _design_stage(job, analysis.model)
        robust = _robust_stage(job, designs)
        runs = _scenario_stage(job, analysis.model, designs, robust, cycle)
        comparison = _compare_stage(job, designs, robust)
        front = _front_stage(job, analysis.model, designs, pending_front)  # computed meanwhile
        frontier = frontier_stage(job, comparison)
        latency = latency_stage(job, comparison)
        spill = spillover_stage(job, comparison)
    except BaseException:  # Ctrl-C or a failure: the front's worker stops too
        if pending_front is not None:
            stop_pool(_FRONT_WORKERS)
        raise
    params, rig, paper, gains = job.params, job.rig, job.paper, designs.gains
    lmi, spectral, output, convergence = designs.lmi, designs.spectral, designs.output, designs.convergence
    model, spectrum, rigid, drift = analysis.model, analysis.spectrum, analysis.rigid, analysis.drift
    alpha_speed_loop, paper_alpha, paper_beta = analysis.alpha_speed_loop, designs.paper_alpha, designs.paper_beta
    paper_theorem1_alpha, box, report = designs.paper_theorem1_alpha, robust.box, robust.design.robustness
    figures, out, started = job.figures, job.out, job.started
    robust = robust.design
    summary = {
        "parameters": params.as_dict(),
        "parameters_note": (
            "besselink2016(): a reconstruction of the paper's lost Table I"
            if rig is None
            else f"rig file {rig.source}: {rig.name}"
        ),
        "physical": None if rig is None or rig.physical is None else rig.physical.as_dict(),
        "alpha_open_loop": _pair(spectrum.abscissa, paper.get("alpha_open_loop")),
        "axial_period": _pair(cycle.period, paper.get("axial_period")),
        "A": _pair(model.A),
        "tau_n_crit": _pair({"slow": model.tau_crit, "fast": model.tau_crit * params.sqrt_npsi}),
        "c": _pair(model.c, None),
        "open_loop_roots": _complex_list(spectrum.roots),
        "rigid_body_root": [float(rigid.real), float(rigid.imag)],
        "constant_torque_drift_root": drift,
        "rig_speed_gain": RIG_SPEED_GAIN,
        "alpha_rig_speed_loop": alpha_speed_loop,
        "feedforward_torque": model.feedforward,
        "alpha_state_feedback_spectral": _pair(spectral.alpha, paper.get("alpha_state_feedback_spectral")),
        "beta_observer": _pair(output.beta, paper.get("beta_observer")),
        "paper_gains_on_this_model": (
            {"alpha(-F_opt)": paper_alpha, "beta(G_opt)": paper_beta} if rig is None else None
        ),
        "si": None if rig is None or rig.physical is None else _si_summary(lmi, spectral, output, runs),
        "convergence": convergence,
        "design_table": _design_table(
            lmi,
            spectral,
            output,
            robust,
            runs,
            paper=None
            if rig is not None
            else {
                "F_spectral": (gains["F_spectral"], paper_alpha),
                "F_theorem1": (gains["F_theorem1"], paper_theorem1_alpha),
                "G_spectral": (gains["G_spectral"], paper_beta),
            },
        ),
        "tradeoff": front.to_dict(orient="records"),
        "comparison": comparison.table.to_dict(orient="records"),
        "comparison_si_torque": None if rig is None or rig.physical is None else rig.physical.nominal_torque,
        "comparison_time_scale": None if rig is None or rig.physical is None else rig.physical.time_scale,
        "frontier": frontier.table.to_dict(orient="records"),
        "frontier_markdown": frontier.markdown(),
        "latency_frontier_markdown": [] if latency is None else latency.markdown(),
        "spillover_markdown": [] if spill is None else spill.markdown(),
        "designs": {
            "lmi": {
                "F": lmi.F.tolist(),
                "alpha": lmi.alpha,
                "lmi_alpha": lmi.certificate.alpha,
                "gain_bound": lmi.certificate.objective,
                "certificate_max_eigenvalue": lmi.certificate.max_eigenvalue,
                "certificate_verified": lmi.certificate.verify(),
                "domain_level": lmi.domain_level,
                "domain_radius": lmi.domain_radius,
            },
            "spectral_state_feedback": {"F": spectral.F.tolist(), "alpha": spectral.alpha},
            "output_feedback": {
                "F": output.F.tolist(),
                "G": output.G.tolist(),
                "alpha": output.alpha,
                "beta": output.beta,
            },
            "robust_state_feedback": {
                "F": robust.F.tolist(),
                "uncertainty": {k: list(v) for k, v in box.items()},
                "alpha_nominal": robust.alpha,
                "alpha_nominal_of_the_nominal_design": spectral.alpha,
                "alpha_worst_on_check_grid": report.check_worst_abscissa,
                "worst_point": report.check_worst_point,
                "check_points_per_field": report.check_points,
                "peak_controller_torque_fig8": runs["fig8_robust"].peak_controller_torque,
                "peak_controller_torque_fig8_nominal_design": runs["fig8_spectral"].peak_controller_torque,
            },
            "scenarios": {name: v.as_dict() for name, v in runs.items()},
        },
        "quick": bool(quick),
        "figures": figures,
        "figure_format": format,
        "wall_time_s": time.perf_counter() - started,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "report.md").write_text(_report(summary))
    log(f"wrote {out / 'summary.json'} and {out / 'report.md'}")
    return summary


@dataclass
class _Job:
    """What every stage of :func:`reproduce` shares: the folder, the options, the plant, the figures."""

    out: Path
    quick: bool
    log: Callable[[str], None]
    format: str
    rig: Rig | None
    params: object
    target: object
    paper: dict
    started: float
    figures: dict = field(default_factory=dict)

    @classmethod
    def of(cls, out, quick, log, format, rig) -> _Job:
        if not str(out).strip():
            raise ArgumentError("out must name a folder for the results, got an empty path")
        if format not in FORMATS:
            raise ArgumentError(f"format must be one of {FORMATS}, got {format!r}")
        if rig is not None and not isinstance(rig, Rig):
            raise ArgumentTypeError(f"rig must be a Rig (stickslip_ctrl.rig.load_rig), got {type(rig).__name__}")
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        params = besselink2016() if rig is None else rig.params
        target = params if rig is None else rig.design_target  # what the designs and scenarios run on
        paper = PAPER_VALUES if rig is None else {}
        return cls(out, quick, log, format, rig, params, target, paper, time.perf_counter())

    def save(self, name: str, fig, caption: str) -> None:
        path = self.out / f"{name}.{self.format}"
        fig.savefig(path, dpi=DPI, bbox_inches="tight")
        self.figures[name] = caption
        self.log(f"  wrote {path}")


def _axial_stage(job: _Job):
    """Section III: the stability chart, the axial limit cycle and the averaging (Figs. 4-6)."""
    params, quick, save = job.params, job.quick, job.save
    job.log("axial analysis (Section III): stability chart, limit cycle, averaging")
    cycle = axial_limit_cycle(params.eta_bar**2, params.gamma_bar, params.tau_n0_bar)
    save("fig04", fig4_stability_chart(points=120 if quick else 300), "Fig. 4: axial stability chart (22)")
    save("fig05", fig5_axial_limit_cycle(params), "Fig. 5: axial stick-slip limit cycle")
    gamma_bars = (params.gamma_bar,) if quick else (params.gamma_bar, 0.2, 0.4)
    save("fig06", fig6_averaged_contact(params.eta_bar**2, gamma_bars), "Fig. 6: averaged contact (24)")
    return cycle


def _model_stage(job: _Job) -> SimpleNamespace:
    """Section IV: the averaged torsional model, its open-loop spectrum and Fig. 7."""
    params, paper, save = job.params, job.paper, job.save
    job.log("averaged torsional model (Section IV) and its open-loop spectrum")
    model = torsional_design_model(params)
    spectrum = characteristic_roots(model.system, count=6)
    rigid = spectrum.roots[np.argmin(np.abs(spectrum.roots))]
    real_roots = spectrum.roots[np.abs(spectrum.roots.imag) <= 1e-9 * (1.0 + np.abs(spectrum.roots))]
    drift = float(np.max(real_roots.real))  # the constant-torque mean-speed mode (simulate.controllers)
    speed_loop = model.system.with_state_feedback(np.array([[0.0, 0.0, 0.0, -RIG_SPEED_GAIN]]))
    alpha_speed_loop = spectral_abscissa(speed_loop)
    save("fig07", fig7_averaged_torques(params), "Fig. 7: averaged torque-on-bit")
    job.log(
        f"  A = {model.A:.5f}, tau_n^crit = {model.tau_crit:.5f}, c = {model.c:.5f}, "
        f"alpha(F = 0) = {spectrum.abscissa:.5f} (paper {paper.get('alpha_open_loop', '-')}), "
        f"constant-torque drift root {drift:.5f}, with the rig's speed loop alpha = {alpha_speed_loop:.5f}"
    )
    return SimpleNamespace(model=model, spectrum=spectrum, rigid=rigid, drift=drift, alpha_speed_loop=alpha_speed_loop)


def _design_stage(job: _Job, model) -> SimpleNamespace:
    """Section V: the Theorem 1, spectral and observer-based designs, and the paper's printed gains."""
    target, paper, quick = job.target, job.paper, job.quick
    job.log("controller synthesis (Section V): Theorem 1 LMI, spectral state feedback, observer")
    budget = {"max_evaluations": 600} if quick else {}
    lmi = design_state_feedback(target, "lmi")
    job.log(
        f"  LMI: alpha* = {lmi.certificate.alpha:.4f}, alpha(F) = {lmi.alpha:.4f}, "
        f"certificate max eigenvalue {lmi.certificate.max_eigenvalue:.2e} ({lmi.seconds:.1f} s)"
    )
    spectral = design_state_feedback(target, "spectral", **budget)
    job.log(
        f"  spectral F: alpha(F) = {spectral.alpha:.4f} (paper {paper.get('alpha_state_feedback_spectral', '-')}) "
        f"({spectral.seconds:.1f} s)"
    )
    # one spectral F everywhere, as the paper uses one F_opt: the spectral scenario and Figs. 10-12
    output = design_output_feedback(target, state_feedback=spectral, **budget)
    job.log(
        f"  observer G: beta(G) = {output.beta:.4f} (paper {paper.get('beta_observer', '-')}) "
        f"({output.optimizer.seconds:.1f} s)"
    )
    convergence = {
        "lmi": _convergence(lmi),
        "spectral_state_feedback": _convergence(spectral),
        "observer": _convergence(output),
    }
    for name, entry in convergence.items():
        job.log(f"  {name}: {'converged' if entry['converged'] else 'NOT CONVERGED'} ({entry['message']})")
    gains = paper_gains()
    paper_alpha = spectral_abscissa(model.system.with_state_feedback(gains["F_spectral"]))
    paper_beta = spectral_abscissa(model.system.observer_error(gains["G_spectral"]))
    paper_theorem1_alpha = spectral_abscissa(model.system.with_state_feedback(gains["F_theorem1"]))
    return SimpleNamespace(
        lmi=lmi,
        spectral=spectral,
        output=output,
        convergence=convergence,
        gains=gains,
        paper_alpha=paper_alpha,
        paper_beta=paper_beta,
        paper_theorem1_alpha=paper_theorem1_alpha,
    )


#: the pool the trade-off front runs in beside the main process (the sweeps' pool, kept for them)
_FRONT_WORKERS = os.cpu_count() or 1


def _front_limits(quick: bool) -> tuple[tuple[float, ...], dict]:
    """The gain limits of the trade-off front (Fig. 13) and its search options."""
    if quick:
        return (500.0, 1500.0, DEFAULT_F_LIMIT), {"max_evaluations": 300, "n_starts": 3}
    return (250.0, 500.0, 1000.0, 2000.0, DEFAULT_F_LIMIT, 6000.0, 1e4), {}


def _start_front(job: _Job):
    """The trade-off front started in a worker process (a future), or None on one core.

    It needs the parameters alone and is the longest of the design stages, so it runs on the
    second core while this process runs the others; the same call, so the same front.
    """
    if _FRONT_WORKERS < 2:
        return None
    limits, options = _front_limits(job.quick)
    return kept_pool(_FRONT_WORKERS).submit(tradeoff, job.params, limits, **options)


def _front_stage(job: _Job, model, designs: SimpleNamespace, pending=None):
    """The decay-rate/gain front (Fig. 13; from ``pending``, the future of :func:`_start_front`, if
    given) and the spectral gain's margins (Fig. 14)."""
    params, rig, save = job.params, job.rig, job.save
    lmi, spectral, gains, paper_alpha = designs.lmi, designs.spectral, designs.gains, designs.paper_alpha
    if pending is None:
        limits, options = _front_limits(job.quick)
        front = tradeoff(params, limits, **options)
    else:
        front = pending.result()
    marks = {"Theorem 1 (LMI)": (float(np.linalg.norm(lmi.F)), lmi.alpha)}
    if rig is None:  # the paper's printed gain means something on the paper's rig only
        marks["the paper's -F_opt of (50)"] = (float(np.linalg.norm(gains["F_spectral"])), paper_alpha)
    save("fig13", tradeoff_figure(front, marks), "Fig. 13: decay rate against gain, state feedback")
    margins = stability_margins(model.system, spectral.F)
    save(
        "fig14",
        margins_figure(model.system, spectral.F, margins=margins),
        "Fig. 14: Bode and Nyquist plots of the spectral state feedback's exact loop, margins marked",
    )
    job.log(
        f"  margins of the spectral F: gain down to {margins.gain_lower:.3f}x (up to {margins.gain_upper:.3g}x), "
        f"phase {np.degrees(margins.phase_margin):.1f} deg, input delay {margins.delay_margin:.4g}"
    )
    job.log(
        "  trade-off: " + ", ".join(f"||F|| <= {r.gain_limit:.0f}: alpha {r.abscissa:.3f}" for r in front.itertuples())
    )
    return front


def _robust_stage(job: _Job, designs: SimpleNamespace) -> SimpleNamespace:
    """The worst-case spectral state feedback over the benchmark box."""
    params, target, quick, spectral, convergence = (
        job.params,
        job.target,
        job.quick,
        designs.spectral,
        designs.convergence,
    )
    box = benchmark_box(params)
    robust_budget = {"max_evaluations": 600, "check_points": 3} if quick else {}
    robust = design_state_feedback(target, "spectral", uncertainty=box, **robust_budget)
    report = robust.robustness
    convergence["robust_state_feedback"] = _convergence(robust)
    job.log(
        f"  robust F over omega0 in [3, 9], v0 in [0.5, 1.5] x nominal: nominal alpha {robust.alpha:.4f} "
        f"(nominal design {spectral.alpha:.4f}), worst alpha on its {report.check_points}-point check "
        f"grid {report.check_worst_abscissa:.4f} at {report.check_worst_point} ({robust.seconds:.1f} s)"
    )
    return SimpleNamespace(design=robust, box=box)


def _scenario_stage(job: _Job, model, designs: SimpleNamespace, robust: SimpleNamespace, cycle) -> dict:
    """The full model in the scenarios of Figs. 3 and 8-12, and those figures."""
    params, target, quick, rig, save = job.params, job.target, job.quick, job.rig, job.save
    lmi, spectral, output, gains, robust = designs.lmi, designs.spectral, designs.output, designs.gains, robust.design
    job.log("full model (12)-(15), (18): the scenarios of Figs. 3 and 8-12")
    horizon = 50.0 if quick else 100.0
    runs = {
        "fig3": validate(target, None, "fig3", t_end=horizon),
        "fig8_lmi": validate(target, lmi, "fig8", t_end=horizon),
        "fig8_spectral": validate(target, spectral, "fig8", t_end=horizon),
        "fig8_robust": validate(target, robust, "fig8", t_end=horizon),
        "fig9": validate(target, lmi, "fig9", t_end=horizon),
        "fig10": validate(target, output, "fig10", t_end=horizon),
        # the constant-torque readings of the open loop: no stable mean speed (drift root above)
        "fig3_constant_torque": validate(target, None, "fig3", t_end=horizon, baseline="constant_torque"),
        "fig3_nominal_torque": validate(target, None, "fig3", t_end=horizon, baseline="nominal_torque"),
    }
    if rig is None:  # the paper's printed gains on this model, on the full model too
        runs["fig8_paper_F_opt"] = validate(target, gains["F_spectral"], "fig8", t_end=horizon)
        runs["fig8_paper_theorem1"] = validate(target, gains["F_theorem1"], "fig8", t_end=horizon)
    for name, v in runs.items():
        job.log(
            f"  {name}: {v.status}, torsional stick fraction (window {v.final_window[0]:.1f}-{v.final_window[1]:.0f}) "
            f"{v.torsional_stick_fraction:.3f}, "
            f"bit-speed range {v.bit_speed_range:.4f}, eliminated: {v.stick_slip_eliminated}"
            + ("" if v.verdict_reason is None else f" ({v.verdict_reason})")
        )
    fig3_title = f"Fig. 3: open loop (R - R0 = R_ff - {RIG_SPEED_GAIN:g} theta')"
    axial_period = cycle.period / params.sqrt_npsi  # slow time
    zoom = (horizon - 3.0 * axial_period, horizon)
    save("fig03", velocity_figure(runs["fig3"].simulation, fig3_title, torque=True), "Fig. 3: open loop, full model")
    save(
        "fig08",
        velocity_figure(runs["fig8_lmi"].simulation, "Fig. 8: Theorem 1 state feedback", torque=True, zoom=zoom),
        "Fig. 8: state feedback (LMI gain), with the last three axial periods zoomed",
    )
    switch_on = SCENARIOS["fig9"].switch_on
    save(
        "fig09",
        velocity_figure(
            runs["fig9"].simulation,
            f"Fig. 9: state feedback switched on at {switch_on:g}",
            torque=True,
            switch_on=switch_on,
        ),
        f"Fig. 9: state feedback switched on at tau = {switch_on:g}",
    )
    save(
        "fig10",
        velocity_figure(runs["fig10"].simulation, "Fig. 10: observer-based output feedback", torque=True),
        "Fig. 10: observer-based output feedback",
    )
    fig11, fig12 = observer_error_figures(runs["fig10"].simulation, model)
    save("fig11", fig11, "Fig. 11: observer errors in theta, theta'")
    save("fig12", fig12, "Fig. 12: observer errors in phi, phi'")
    return runs


def _compare_stage(job: _Job, designs: SimpleNamespace, robust: SimpleNamespace):
    """The industrial baselines beside the designs under each top drive (Fig. 15, compare.csv)."""
    params, rig, out, save = job.params, job.rig, job.out, job.save
    lmi, spectral, output, robust = designs.lmi, designs.spectral, designs.output, robust.design
    job.log("industrial baselines against the designs, with and without the torque range 0 <= R <= 2 R0")
    comparison = compare(
        params,
        designs={
            "Theorem 1 (LMI)": lmi,
            "spectral state feedback": spectral,
            "observer-based output feedback": output,
            "robust state feedback": robust,
        },
        top_drives=default_top_drives(params) + (() if rig is None or rig.top_drive is None else (rig.top_drive,)),
    )
    (out / "compare.csv").write_text(comparison.table.to_csv(index=False))
    save(
        "fig15",
        comparison_figure(comparison),
        "Fig. 15: industrial baselines and the paper's designs under each top drive: "
        + "; ".join(drive.name for drive in comparison.top_drives),
    )
    for row in comparison.table.itertuples():
        job.log(
            f"  {row.controller} ({row.torque_range}): {row.status}, eliminated {row.eliminated} ({row.reason}), "
            f"peak R/R0 {row.peak_torque_over_R0:.3g}, linear abscissa {row.linear_abscissa:+.4f}"
        )
    return comparison


def _design_table(lmi, spectral, output, robust, runs, *, paper) -> list[dict]:
    """One row per design (the paper's printed gains on this model included, on the paper's rig):
    gain norm, abscissae, and the Fig. 8 (state) or Fig. 10 (output) run on the full model."""

    def row(name, F, alpha, run, G=None, beta=None):
        return {
            "design": name,
            "F_norm": float(np.linalg.norm(F)),
            "alpha": float(alpha),
            "G_norm": None if G is None else float(np.linalg.norm(G)),
            "beta": None if beta is None else float(beta),
            "scenario": None if run is None else run.scenario,
            "eliminated": None if run is None else bool(run.stick_slip_eliminated),
            "peak_feedback_torque": None if run is None else float(run.peak_controller_torque),
        }

    rows = [
        row("Theorem 1 (LMI)", lmi.F, lmi.alpha, runs["fig8_lmi"]),
        row("spectral state feedback", spectral.F, spectral.alpha, runs["fig8_spectral"]),
        row("robust spectral state feedback", robust.F, robust.alpha, runs["fig8_robust"]),
        row("observer-based output feedback", output.F, output.alpha, runs["fig10"], output.G, output.beta),
    ]
    if paper is not None:
        F, alpha = paper["F_spectral"]
        rows.append(row("the paper's -F_opt of (50)", F, alpha, runs["fig8_paper_F_opt"]))
        F, alpha = paper["F_theorem1"]
        rows.append(row("the paper's printed Theorem 1 gain", F, alpha, runs["fig8_paper_theorem1"]))
        G, beta = paper["G_spectral"]
        rows.append(
            row(
                "the paper's G_opt of (50), with its -F_opt",
                paper["F_spectral"][0],
                paper["F_spectral"][1],
                None,
                G,
                beta,
            )
        )
    return rows


def _si_summary(lmi, spectral, output, runs) -> dict:
    """The designs' gains per state and the scenarios' metrics in SI units (an SI rig)."""
    return {
        "gains": {
            "lmi": lmi.F_si.rows(),
            "spectral_state_feedback": spectral.F_si.rows(),
            "output_feedback_G": output.G_si.si.tolist(),
        },
        "scenarios": {name: v.si() for name, v in runs.items()},
    }


def _convergence(design) -> dict:
    """Whether a design's search converged, with its evidence (JSON-ready)."""
    stationarity = design.stationarity
    return {
        "converged": bool(design.converged),
        "message": design.message,
        "evaluations": int(design.evaluations),
        "stationarity": None if stationarity != stationarity else float(stationarity),
        "active_roots": int(design.active_roots),
    }
