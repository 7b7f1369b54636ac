"""The paper's designs against the controllers rigs run, side by side, with and without a torque range.

:func:`compare` runs every controller (the industrial baselines of :mod:`stickslip_ctrl.baselines`
and the paper's designs: the Theorem 1 LMI gain, the spectral state feedback, the observer-based
output feedback and, where given, the robust state feedback) on one scenario, the full model
(12)-(15), (18) from the Fig. 3 initial conditions over ``tau`` in [0, 300], once with an unlimited
top drive and once with the torque range ``0 <= R <= 2 R0`` (:data:`TORQUE_RANGE_FACTOR`). Every
number of its table is read off the trajectories:

* ``eliminated``: the verdict of :mod:`stickslip_ctrl.verdict` on the controller's own verdict
  window (after its linear transient; ``None`` where 300 is too short for one; ``False`` for a
  run that stopped, a bit bounce, before the window ended, whose window columns are NaN);
* ``stick_fraction``, ``bit_speed_min``, ``bit_speed_max``, ``mean_bit_speed`` (the bit speed
  ``omega0 + phi'``) and ``rms_torque_over_R0`` (of ``R - R0 - R_ff``, the controller's work) on
  that window;
* ``peak_torque_over_R0``: the largest top-drive torque ``|R|`` of the whole run over ``R0``, and
  ``saturated_time``: the time the command lay outside the range (the applied torque held at a
  bound), over the whole run;
* ``linear_abscissa``: the spectral abscissa of the controller's linear loop on the design model
  (:func:`~stickslip_ctrl.verdict.controller_abscissa`; the neutral rotation mode left out where
  ``neutral_rotation``). It does not see the torque range.

Nothing is tuned here: the baselines follow their published rules, the designs the package's defaults.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .analysis import torsional_design_model
from .baselines import industrial_baselines
from .errors import ArgumentError
from .params import DrillingParameters, besselink2016
from .simulate import fig3_initial_conditions, observer_feedback, simulate, state_feedback, with_torque_range
from .verdict import (
    controller_abscissa,
    minimum_t_end,
    stick_slip_eliminated,
    torsional_period,
    transient_end,
    verdict_window,
)

__all__ = ["compare", "Comparison", "comparison_controllers", "comparison_figure", "comparison_markdown",
           "robustness_maps", "default_designs", "write_comparison",
           "COMPARE_T_END", "TORQUE_RANGE_FACTOR", "COLUMNS"]

#: the horizon of the comparison scenario
COMPARE_T_END = 300.0
#: the limited top drive delivers ``0 <= R <= TORQUE_RANGE_FACTOR * R0``
TORQUE_RANGE_FACTOR = 2.0
#: the columns of :attr:`Comparison.table`, in order
COLUMNS = ("controller", "kind", "torque_range", "status", "eliminated", "window_start", "stick_fraction",
           "bit_speed_min", "bit_speed_max", "mean_bit_speed", "peak_torque_over_R0", "rms_torque_over_R0",
           "saturated_time", "linear_abscissa", "neutral_rotation")


@dataclass(frozen=True)
class Comparison:
    """The outcome of :func:`compare`: the table, the runs it was read from and the scenario.

    ``runs[k]`` is the batch :class:`~stickslip_ctrl.simulate.SimulationResult` and
    ``table.iloc[k]`` its row ``k``; ``controllers`` maps a name to its simulator law (unlimited).
    """

    table: object
    runs: object = field(repr=False)
    controllers: dict = field(repr=False)
    params: DrillingParameters
    t_end: float


def comparison_controllers(params: DrillingParameters, designs: dict | None = None) -> dict:
    """Name -> ``(kind, law)``: the baselines (kind ``"baseline"``) and the paper's designs (``"design"``).

    ``designs``: name -> a :class:`~stickslip_ctrl.synthesis.StateFeedbackDesign` or
    :class:`~stickslip_ctrl.synthesis.OutputFeedbackDesign` (default: the LMI, spectral and
    observer-based designs of the package's defaults on ``params``).
    """
    from .synthesis import OutputFeedbackDesign, StateFeedbackDesign

    model = torsional_design_model(params)
    laws = {name: ("baseline", b.controller) for name, b in industrial_baselines(model).items()}
    if designs is None:
        designs = default_designs(params, robust=False)
    for name, design in designs.items():
        if isinstance(design, OutputFeedbackDesign):
            laws[name] = ("design", observer_feedback(model, design.F, design.G))
        elif isinstance(design, StateFeedbackDesign):
            laws[name] = ("design", state_feedback(model, design.F))
        else:
            raise ArgumentError(f"design {name!r} must be a StateFeedbackDesign or OutputFeedbackDesign, got "
                                f"{type(design).__name__}")
    return laws


def _window(period: float, abscissa: float, t_end: float):
    """The controller's verdict window, or None where ``t_end`` is too short for one."""
    try:
        return verdict_window(t_end, period=period, transient=transient_end(abscissa))
    except ValueError:
        return None


def _row(run, k, p, law, window, linear) -> dict:
    """The table row of trajectory ``k`` of ``run`` (module docstring)."""
    R0 = p.nominal_torque
    torque = run.torque[k]
    row = {"status": run.status[k], "peak_torque_over_R0": float(np.nanmax(np.abs(R0 + torque)) / R0),
           "saturated_time": float(run.saturated_time[k]), "linear_abscissa": linear.abscissa,
           "neutral_rotation": linear.neutral_rotation}
    if window is None or run.stop_time[k] < window.end:  # no window, or the run stopped (bounced) before its end
        return {**row, "eliminated": None if window is None else False, "window_start": math.nan,
                "stick_fraction": math.nan,
                "bit_speed_min": math.nan, "bit_speed_max": math.nan, "mean_bit_speed": math.nan,
                "rms_torque_over_R0": math.nan}
    a, b = window.bounds
    inside = (run.t >= a) & (run.t <= b)
    speed = p.omega0 + run.phi_dot[k][inside]
    stick = float(run.torsional_stick_fraction(window.bounds)[k])
    work = torque[inside] - law.feedforward
    return {**row, "eliminated": stick_slip_eliminated(run.status[k], stick, run.events[k].bit_bounce),
            "window_start": a, "stick_fraction": stick, "bit_speed_min": float(speed.min()),
            "bit_speed_max": float(speed.max()), "mean_bit_speed": float(speed.mean()),
            "rms_torque_over_R0": float(np.sqrt(np.mean(work ** 2)) / R0)}


def compare(params: DrillingParameters | None = None, *, designs: dict | None = None,
            t_end: float = COMPARE_T_END, log: Callable[[str], None] = lambda message: None) -> Comparison:
    """Every baseline and design on the default scenario, without and with the torque range (module docstring).

    Parameters
    ----------
    params : DrillingParameters, optional
        The rig (default :func:`~stickslip_ctrl.params.besselink2016`).
    designs : dict, optional
        Name -> design, as :func:`comparison_controllers` takes them (default: the package's own).
    t_end : float
        The horizon (default 300).

    Returns
    -------
    Comparison
        ``table`` a pandas DataFrame with :data:`COLUMNS`, one row per controller and torque range.
    """
    import pandas as pd

    params = besselink2016() if params is None else params
    model = torsional_design_model(params)
    laws = comparison_controllers(params, designs)
    limited = (0.0, TORQUE_RANGE_FACTOR * params.nominal_torque)
    cases = [(name, kind, law, label, rng) for name, (kind, law) in laws.items()
             for label, rng in (("none", None), (f"0 <= R <= {TORQUE_RANGE_FACTOR:g} R0", limited))]
    log(f"compare: {len(laws)} controllers x 2 torque ranges on tau in [0, {t_end:g}]")
    controllers = [with_torque_range(law, rng) for _, _, law, _, rng in cases]
    run = simulate([params] * len(cases), t_end=t_end, controller=controllers,
                   initial=fig3_initial_conditions(params, model))
    linear = {name: controller_abscissa(model, law) for name, (_, law) in laws.items()}
    period = torsional_period(model)
    rows = []
    for k, (name, kind, law, label, _) in enumerate(cases):
        window = _window(period, linear[name].abscissa, t_end)
        rows.append({"controller": name, "kind": kind, "torque_range": label,
                     **_row(run, k, params, law, window, linear[name])})
    table = pd.DataFrame.from_records(rows, columns=list(COLUMNS))
    return Comparison(table=table, runs=run, controllers={name: law for name, (_, law) in laws.items()},
                      params=params, t_end=t_end)


def comparison_figure(result: Comparison):
    """Bit speed and top-drive torque of every controller, unlimited (left) and in the torque range (right)."""
    from matplotlib.figure import Figure

    names = list(result.controllers)
    fig = Figure(figsize=(12, 1.9 * len(names) + 0.6))
    axes = fig.subplots(len(names), 2, sharex=True, squeeze=False)
    p, run = result.params, result.runs
    R0 = p.nominal_torque
    for i, name in enumerate(names):
        for j in range(2):
            k = 2 * i + j
            ax = axes[i, j]
            ax.plot(run.t, p.omega0 + run.phi_dot[k], linewidth=0.6, color="C0")
            ax.set_ylabel(f"{name}\nbit speed", fontsize=7, color="C0")
            ax.axhline(0.0, color="0.5", linestyle=":", linewidth=0.7)
            twin = ax.twinx()
            twin.plot(run.t, (R0 + run.torque[k]) / R0, linewidth=0.6, color="C2")
            twin.set_ylabel("R / R0", fontsize=7, color="C2")
            if j == 1:
                twin.axhline(TORQUE_RANGE_FACTOR, color="C3", linestyle="--", linewidth=0.7)
                twin.axhline(0.0, color="C3", linestyle="--", linewidth=0.7)
            row = result.table.iloc[k]
            verdict = (row["status"] if row["status"] != "ok"
                       else {True: "eliminated", False: "stick-slip", None: "no verdict"}[row["eliminated"]])
            ax.set_title(f"{row['torque_range']}: {verdict}, peak R/R0 {row['peak_torque_over_R0']:.3g}",
                         fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel(r"time $\tau$")
    fig.suptitle("bit speed $\\omega_0 + \\dot\\varphi$ (blue) and top-drive torque $R/R_0$ (green); "
                 f"left: unlimited top drive, right: $0 \\leq R \\leq {TORQUE_RANGE_FACTOR:g} R_0$")
    fig.tight_layout()
    return fig


def robustness_maps(result: Comparison, out, *, omega0_points: int = 7, v0_points: int = 5,
                    workers: int | None = None, progress: bool = False):
    """Every controller of ``result`` (unlimited top drive) over the benchmark grid (a sweep).

    The grid is ``omega0`` in [3, 9] by ``v0`` in [0.5, 1.5] x nominal (the benchmark box of
    :func:`~stickslip_ctrl.robustness.benchmark_box`); each controller runs as built on the
    nominal point. The horizon is the shortest (rounded up to 10) whose verdict window follows every
    controller's nominal transient. The resumable chunks go to ``out``; returns the ``SweepResult``.
    """
    from .robustness import benchmark_box, sweep

    p = result.params
    period = torsional_period(torsional_design_model(p))
    needed = max(minimum_t_end(period, transient_end(abscissa)) for abscissa in result.table.linear_abscissa)
    t_end = max(60.0, 10.0 * math.ceil(needed / 10.0))
    box = benchmark_box(p)
    grid = {"omega0": np.linspace(*box["omega0"], omega0_points), "v0": np.linspace(*box["v0"], v0_points)}
    # several chunks per worker: every worker busy, and an interrupted map resumes from its last chunk
    samples, pool = omega0_points * v0_points, workers or os.cpu_count() or 1
    return sweep(dict(result.controllers), params=p, grid=grid, t_end=t_end, out=out, workers=workers,
                 progress=progress, chunk_size=max(1, math.ceil(samples / (4 * pool))))


def comparison_markdown(table, si_torque: float | None = None) -> list[str]:
    """:attr:`Comparison.table` (a DataFrame with :data:`COLUMNS`) as Markdown lines (``si_torque``:
    ``R0`` in N m, to add the peak torque in kN m)."""
    head = ("| controller | torque range | eliminated | stick fraction | bit speed (min - max) | mean bit speed "
            "| peak R/R0 | RMS feedback /R0 | time saturated | linear abscissa |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for row in table.itertuples():
        verdict = row.status if row.status != "ok" else {True: "yes", False: "no", None: "no verdict"}[row.eliminated]
        peak = f"{row.peak_torque_over_R0:.3g}" + (f" ({row.peak_torque_over_R0 * si_torque / 1e3:.3g} kN m)"
                                                   if si_torque else "")
        neutral = " (rotation mode left out)" if row.neutral_rotation else ""
        low, high = (round(v, 9) + 0.0 for v in (row.bit_speed_min, row.bit_speed_max))  # no -8.9e-16
        lines.append(f"| {row.controller} | {row.torque_range} | {verdict} | {row.stick_fraction:.3f} "
                     f"| {low:.3g} - {high:.3g} | {row.mean_bit_speed:.4g} | {peak} "
                     f"| {row.rms_torque_over_R0:.3g} | {row.saturated_time:.4g} "
                     f"| {row.linear_abscissa:+.4f}{neutral} |")
    return lines


def default_designs(target, log: Callable[[str], None] = lambda message: None, *, robust: bool = True) -> dict:
    """The paper's designs at the package's defaults on ``target``: the LMI, spectral, observer-based and
    (with ``robust``) robust (worst case over the benchmark box) designs, by name."""
    from .params import split_physical
    from .robustness import benchmark_box
    from .synthesis import design_output_feedback, design_state_feedback

    params = split_physical(target)[0]
    log("designing the Theorem 1 (LMI), spectral, observer-based" + (" and robust" if robust else "")
        + " controllers ...")
    spectral = design_state_feedback(target, "spectral")
    designs = {"Theorem 1 (LMI)": design_state_feedback(target, "lmi"), "spectral state feedback": spectral,
               "observer-based output feedback": design_output_feedback(target, state_feedback=spectral)}
    if robust:
        designs["robust state feedback"] = design_state_feedback(target, "spectral", uncertainty=benchmark_box(params))
    return designs


def write_comparison(out, *, rig=None, quick: bool = False, maps: bool = True, workers: int | None = None,
                     log: Callable[[str], None] = print) -> Comparison:
    """``stickslip-ctrl compare``: :func:`compare` on the default parameters or ``rig``, written to ``out``.

    Writes ``compare.csv`` (the table), ``compare.md`` (the table and the scenario), ``compare.png``
    (every bit-speed and torque trace) and, with ``maps``, ``maps.png`` and ``maps.csv`` (the
    robustness over the benchmark grid, 7 x 5 points, 4 x 3 with ``quick``; its resumable chunks
    in ``out/maps``).
    """
    from pathlib import Path

    if not str(out).strip():
        raise ArgumentError("out must name a folder for the results, got an empty path")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    params = besselink2016() if rig is None else rig.params
    target = params if rig is None else rig.design_target
    si_torque = rig.physical.nominal_torque if rig is not None and rig.physical is not None else None
    result = compare(params, designs=default_designs(target, log), log=log)
    result.table.to_csv(out / "compare.csv", index=False)
    comparison_figure(result).savefig(out / "compare.png", dpi=110)
    lines = ["# Stick-slip controllers side by side", "",
             f"Full model (12)-(15), (18) from the Fig. 3 initial conditions, tau in [0, {result.t_end:g}]; "
             f"nominal torque R0 = {params.nominal_torque:.4g} (scaled)"
             + (f" = {si_torque:.4g} N m" if si_torque else "") + ". Each controller runs with an unlimited top "
             f"drive and with 0 <= R <= {TORQUE_RANGE_FACTOR:g} R0. Window metrics on each controller's verdict "
             "window (its last quarter here); peak torque and time saturated over the whole run.", "",
             *comparison_markdown(result.table, si_torque)]
    if maps:
        log("robustness maps over omega0 in [3, 9], v0 in [0.5, 1.5] x nominal ...")
        sweep_result = robustness_maps(result, out / "maps", omega0_points=4 if quick else 7,
                                       v0_points=3 if quick else 5, workers=workers)
        summary = sweep_result.robustness()
        summary.to_csv(out / "maps.csv")
        sweep_result.map_figure("omega0", "v0").savefig(out / "maps.png", dpi=90)
        lines += ["", f"## Robustness over the benchmark grid ({len(sweep_result.table) // len(result.controllers)} "
                      f"points, unlimited top drive, verdict window {sweep_result.window})", "",
                  "| controller | stick-slip eliminated | linearly stable | bit bounce |", "|---|---|---|---|"]
        lines += [f"| {name} | {row.eliminated:.0%} | {row.linearly_stable:.0%} | {row.bit_bounce:.0%} |"
                  for name, row in summary.iterrows()]
    (out / "compare.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    log(f"wrote {out / 'compare.csv'}, compare.md, compare.png" + (", maps.csv, maps.png" if maps else ""))
    return result
