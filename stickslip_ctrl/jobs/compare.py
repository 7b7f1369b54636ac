"""The paper's designs against the controllers rigs run, side by side, with and without a torque range.

:func:`compare` runs every controller (the industrial baselines of :mod:`stickslip_ctrl.baselines`
and the paper's designs: the Theorem 1 LMI gain, the spectral state feedback, the observer-based
output feedback and, where given, the robust state feedback) on one scenario, the full model
(12)-(15), (18) from the Fig. 3 initial conditions over ``tau`` in [0, 300], once with an unlimited
top drive and once with the torque range ``0 <= R <= 2 R0`` (:data:`TORQUE_RANGE_FACTOR`). Every
number of its table is read off the trajectories:

* ``eliminated`` and ``reason``: the verdict of :func:`~stickslip_ctrl.verdict.judge_run` on the
  controller's own verdict window (after its linear transient; ``None`` and ``"too short"`` where
  300 is too short for one; ``False`` for a run that stopped (a bounce, a divergence) before the
  window ended, whose window columns are NaN) and the condition that failed;
* ``stick_fraction``, ``bit_speed_min``, ``bit_speed_max``, ``mean_bit_speed`` (the bit speed
  ``omega0 + phi'``) and ``rms_torque_over_R0`` (of ``R - R0 - R_ff``, the controller's work) on that window;
* ``peak_torque_over_R0``: the largest top-drive torque ``|R|`` of the whole run over ``R0``, and
  ``saturated_time``: the time the command lay outside the range (the applied torque held at a
  bound), over the whole run;
* ``linear_abscissa``: the spectral abscissa of the controller's linear loop on the design model
  (:func:`~stickslip_ctrl.verdict.controller_abscissa`; the neutral rotation mode left out where
  ``neutral_rotation``). It does not see the torque range.
* ``bit_torque_gain``, ``noise_gain``: that loop's H-infinity norms from a torque at the bit and
  from the noise on what the controller reads to its feedback torque
  (:func:`~stickslip_ctrl.loop_gains.loop_gains`); NaN where not computed, why in ``gains_status``.
* ``latency_margin``: the measurement latency that loop bears
  (:func:`~stickslip_ctrl.drive_loop.latency_margin`; scaled time, 0 for an unstable loop).
* ``largest_sample_period``, ``sample_period_failed`` (with ``compare(..., sample_periods=True)``,
  as ``stickslip-ctrl compare`` runs it; NaN otherwise): the bracket of the longest control period
  of a zero-order-hold drive at which the controller still ends stick-slip in the same scenario
  under that row's top drive (:func:`~stickslip_ctrl.latency_frontier.largest_sample_period`,
  which judges by :func:`~stickslip_ctrl.validation.validate`; 0 where even the continuous run
  does not end it).

Nothing is tuned here: the baselines follow their published rules, the designs the package's defaults.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..analysis import torsional_design_model
from ..baselines import industrial_baselines
from ..drive_loop import latency_margin
from ..errors import ArgumentError
from ..frontier import box_grid
from ..loop_gains import loop_gains
from ..params import DrillingParameters, besselink2016
from ..simulate import Scenario, TopDrive, as_scenario
from ..verdict import controller_abscissa, judge_run, minimum_t_end, torsional_period, transient_end, verdict_window
from .compare_output import comparison_figure, comparison_markdown

__all__ = [
    "compare",
    "Comparison",
    "comparison_controllers",
    "comparison_figure",
    "comparison_markdown",
    "robustness_maps",
    "default_designs",
    "write_comparison",
    "default_top_drives",
    "COMPARE_SCENARIO",
    "COMPARE_T_END",
    "TORQUE_RANGE_FACTOR",
    "COLUMNS",
]

#: the horizon of the comparison scenario
COMPARE_T_END = 300.0
#: the limited top drive delivers ``0 <= R <= TORQUE_RANGE_FACTOR * R0``
TORQUE_RANGE_FACTOR = 2.0
#: the comparison's scenario: the Fig. 3 initial conditions, every law on from the start, 300 time units
COMPARE_SCENARIO = Scenario("compare", t_end=COMPARE_T_END)
#: the columns of :attr:`Comparison.table`, in order
COLUMNS = (
    "controller",
    "kind",
    "torque_range",
    "status",
    "eliminated",
    "reason",
    "window_start",
    "stick_fraction",
    "bit_speed_min",
    "bit_speed_max",
    "mean_bit_speed",
    "peak_torque_over_R0",
    "rms_torque_over_R0",
    "saturated_time",
    "linear_abscissa",
    "neutral_rotation",
    "bit_torque_gain",
    "noise_gain",
    "gains_status",
    "latency_margin",
    "largest_sample_period",
    "sample_period_failed",
)


@dataclass(frozen=True)
class Comparison:
    """The outcome of :func:`compare`: the table, the runs it was read from and the scenario.

    ``runs[k]`` is the batch :class:`~stickslip_ctrl.simulate.SimulationResult` and
    ``table.iloc[k]`` its row ``k`` (controller by controller, each under every top drive of
    ``top_drives`` in turn); ``controllers`` maps a name to its simulator law (as built, before a
    top drive holds it).

    Attributes
    ----------
    table : pandas.DataFrame
        :data:`COLUMNS`, one row per controller and top drive.
    runs : SimulationResult
        The batch the table was read from.
    controllers : dict
        Name -> law.
    params : DrillingParameters
        The rig.
    t_end : float
        The horizon.
    scenario : Scenario
        The scenario of every run.
    top_drives : tuple of TopDrive
        The columns of the comparison.
    """

    table: object
    runs: object = field(repr=False)
    controllers: dict = field(repr=False)
    params: DrillingParameters
    t_end: float
    scenario: Scenario = COMPARE_SCENARIO
    top_drives: tuple = ()


def default_top_drives(params: DrillingParameters) -> tuple[TopDrive, TopDrive]:
    """The comparison's two top drives: unlimited (``"none"``) and ``0 <= R <= 2 R0``.

    Parameters
    ----------
    params : DrillingParameters

    Returns
    -------
    tuple of TopDrive
    """
    return (TopDrive(name="none"), TopDrive.with_capacity(params, TORQUE_RANGE_FACTOR))


def comparison_controllers(
    params: DrillingParameters, designs: dict | None = None, *, scenario: Scenario | str | None = None
) -> dict:
    """Name -> ``(kind, law)``: the baselines (kind ``"baseline"``) and the designs (``"design"``).

    Parameters
    ----------
    params : DrillingParameters
        The rig.
    designs : dict, optional
        Name -> anything :meth:`~stickslip_ctrl.simulate.Scenario.law` takes (a design result, a
        simulator law, a bare gain; default: the LMI, spectral and observer-based designs of the
        package's defaults on ``params``).
    scenario : Scenario or str, optional
        Whose switch-on and observer error the designs' laws get (default :data:`COMPARE_SCENARIO`).

    Returns
    -------
    dict

    Raises
    ------
    ArgumentTypeError, ArgumentError
        A design that is no law, design, baseline or gain (named).
    """
    scenario = as_scenario(COMPARE_SCENARIO if scenario is None else scenario)
    model = torsional_design_model(params)
    laws = {name: ("baseline", b.law(model)) for name, b in industrial_baselines(model).items()}
    if designs is None:
        designs = default_designs(params, robust=False)
    for name, design in designs.items():
        try:
            laws[name] = ("design", scenario.law(design, model))
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"design {name!r}: {exc}") from None
    return laws


def _window(period: float, abscissa: float, switch_on: float, t_end: float):
    """The controller's verdict window, or None where ``t_end`` is too short for one."""
    try:
        return verdict_window(t_end, period=period, transient=transient_end(abscissa, switch_on))
    except ValueError:
        return None


def _row(run, k, p, law, window, linear, peak: float, gains, latency: float) -> dict:
    """The table row of trajectory ``k`` of ``run`` (module docstring)."""
    R0 = p.nominal_torque
    torque = run.torque[k]
    row = {
        "status": run.status[k],
        "peak_torque_over_R0": float(peak / R0),
        "saturated_time": float(run.saturated_time[k]),
        "linear_abscissa": linear.abscissa,
        "neutral_rotation": linear.neutral_rotation,
        "bit_torque_gain": gains.bit_torque,
        "noise_gain": gains.noise,
        "gains_status": gains.status,
        "latency_margin": latency,
    }
    if window is None:  # the horizon holds no verdict window for this controller
        return {**row, "eliminated": None, "reason": "too short", **_NO_WINDOW}
    verdict = judge_run(run, window.bounds, k)
    if math.isnan(verdict.stick_fraction):  # the run stopped (bounced, diverged) before the window's end
        return {**row, "eliminated": False, "reason": verdict.reason, **_NO_WINDOW}
    a, b = window.bounds
    work = torque[(run.t >= a) & (run.t <= b)] - law.feedforward
    return {
        **row,
        "eliminated": verdict.eliminated,
        "reason": verdict.reason,
        "window_start": a,
        "stick_fraction": verdict.stick_fraction,
        "bit_speed_min": verdict.speed_min,
        "bit_speed_max": verdict.speed_max,
        "mean_bit_speed": verdict.mean_speed,
        "rms_torque_over_R0": float(np.sqrt(np.mean(work**2)) / R0),
    }


def _sample_period(params, law, scenario, drive, t_end, wanted: bool, log, margin) -> dict:
    """The row's ``largest_sample_period`` and ``sample_period_failed`` (NaN unless ``wanted``);
    ``margin``: the law's latency margin, which the search starts from."""
    if not wanted:
        return {"largest_sample_period": math.nan, "sample_period_failed": math.nan}
    from ..latency_frontier import largest_sample_period

    limit = largest_sample_period(params, law, scenario=scenario, top_drive=drive, t_end=t_end, margin=margin)
    log(f"  {drive.name}: longest control period {limit.period:.4g} ({limit.runs} runs)")
    return {"largest_sample_period": limit.period, "sample_period_failed": limit.failed_period}


#: the window columns of a row without a verdict window
_NO_WINDOW = dict.fromkeys(
    ("window_start", "stick_fraction", "bit_speed_min", "bit_speed_max", "mean_bit_speed", "rms_torque_over_R0"),
    math.nan,
)


def compare(
    params: DrillingParameters | None = None,
    *,
    designs: dict | None = None,
    t_end: float | None = None,
    scenario: Scenario | str | None = None,
    top_drives=None,
    sample_periods: bool = False,
    log: Callable[[str], None] = lambda message: None,
) -> Comparison:
    """Every baseline and design in one scenario, under each of several top drives (module docstring).

    Parameters
    ----------
    params : DrillingParameters, optional
        The rig (default :func:`~stickslip_ctrl.params.besselink2016`).
    designs : dict, optional
        Name -> design, as :func:`comparison_controllers` takes them (default: the package's own).
    t_end : float, optional
        The horizon (default the scenario's, 300 for :data:`COMPARE_SCENARIO`).
    scenario : Scenario or str, optional
        The start, switch-on and observer error (default :data:`COMPARE_SCENARIO`); its own top
        drive holds every run besides each of ``top_drives``.
    top_drives : sequence of TopDrive, optional
        The machines each controller runs under (default :func:`default_top_drives`).
    sample_periods : bool
        Also find each row's longest control period (about ten more runs per controller and top
        drive under which it ends stick-slip; module docstring).
    log : callable
        Progress messages.

    Returns
    -------
    Comparison
        ``table`` a pandas DataFrame with :data:`COLUMNS`, one row per controller and top drive
        (``torque_range`` the top drive's name).
    """
    import pandas as pd

    params = besselink2016() if params is None else params
    scenario = as_scenario(COMPARE_SCENARIO if scenario is None else scenario)
    t_end = t_end if t_end is not None else (scenario.t_end if scenario.t_end is not None else COMPARE_T_END)
    drives = default_top_drives(params) if top_drives is None else tuple(top_drives)
    model = torsional_design_model(params)
    laws = comparison_controllers(params, designs, scenario=scenario)
    cases = [(name, kind, law, drive) for name, (kind, law) in laws.items() for drive in drives]
    log(f"compare: {len(laws)} controllers x {len(drives)} top drives on tau in [0, {t_end:g}]")
    controllers = [law.with_top_drive(drive) for _, _, law, drive in cases]
    run = scenario.simulate([params] * len(cases), controllers, model=model, start=params, t_end=t_end)
    linear = {name: controller_abscissa(model, law) for name, (_, law) in laws.items()}
    gains = {name: loop_gains(model, law) for name, (_, law) in laws.items()}
    latency = {name: latency_margin(model, law) for name, (_, law) in laws.items()}
    period = torsional_period(model)
    peaks = run.peak_torque()
    rows = []
    for k, (name, kind, law, drive) in enumerate(cases):
        window = _window(period, linear[name].abscissa, law.switch_on, t_end)
        rows.append(
            {
                "controller": name,
                "kind": kind,
                "torque_range": drive.name,
                **_row(run, k, params, law, window, linear[name], peaks[k], gains[name], latency[name].margin),
                **_sample_period(params, law, scenario, drive, t_end, sample_periods, log, latency[name]),
            }
        )
    table = pd.DataFrame.from_records(rows, columns=list(COLUMNS))
    return Comparison(
        table=table,
        runs=run,
        controllers={name: law for name, (_, law) in laws.items()},
        params=params,
        t_end=t_end,
        scenario=scenario,
        top_drives=drives,
    )


def robustness_maps(
    result: Comparison,
    out,
    *,
    omega0_points: int = 7,
    v0_points: int = 5,
    workers: int | None = None,
    progress: bool = False,
):
    """Every controller of ``result`` (unlimited top drive) over the benchmark grid (a sweep).

    The grid is ``omega0`` in [3, 9] by ``v0`` in [0.5, 1.5] x nominal (the benchmark box of
    :func:`~stickslip_ctrl.robustness.benchmark_box`); each controller runs as built on the
    nominal point. The horizon is the shortest (rounded up to 10) whose verdict window follows every
    controller's nominal transient. The resumable chunks go to ``out``; returns the ``SweepResult``.

    Parameters
    ----------
    result : Comparison
        Its controllers and rig.
    out : str or path
        The folder of the resumable chunks.
    omega0_points, v0_points : int
        The grid.
    workers : int, optional
        Worker processes.
    progress : bool
        Show a progress bar.

    Returns
    -------
    SweepResult
    """
    from ..robustness import sweep

    p = result.params
    period = torsional_period(torsional_design_model(p))
    on = result.scenario.switch_on  # the latest any controller takes over
    needed = max(minimum_t_end(period, transient_end(abscissa, on)) for abscissa in result.table.linear_abscissa)
    t_end = max(60.0, 10.0 * math.ceil(needed / 10.0))
    grid = box_grid(p, omega0_points, v0_points)
    # several chunks per worker: every worker busy, and an interrupted map resumes from its last chunk
    samples, pool = omega0_points * v0_points, workers or os.cpu_count() or 1
    return sweep(
        dict(result.controllers),
        params=p,
        grid=grid,
        t_end=t_end,
        out=out,
        workers=workers,
        progress=progress,
        chunk_size=max(1, math.ceil(samples / (4 * pool))),
        scenario=result.scenario,
    )


def default_designs(target, log: Callable[[str], None] = lambda message: None, *, robust: bool = True) -> dict:
    """The paper's designs at the package's defaults on ``target``: the LMI, spectral, observer-based and
    (with ``robust``) robust (worst case over the benchmark box) designs, by name.

    Parameters
    ----------
    target : DrillingParameters or PhysicalDrillingSystem
        The plant.
    log : callable
        Progress messages.
    robust : bool
        Include the robust design.

    Returns
    -------
    dict
        Name -> design.
    """
    from ..params import split_physical
    from ..robustness import benchmark_box
    from ..synthesis import design_output_feedback, design_state_feedback

    params = split_physical(target)[0]
    log(
        "designing the Theorem 1 (LMI), spectral, observer-based"
        + (" and robust" if robust else "")
        + " controllers ..."
    )
    spectral = design_state_feedback(target, "spectral")
    designs = {
        "Theorem 1 (LMI)": design_state_feedback(target, "lmi"),
        "spectral state feedback": spectral,
        "observer-based output feedback": design_output_feedback(target, state_feedback=spectral),
    }
    if robust:
        designs["robust state feedback"] = design_state_feedback(target, "spectral", uncertainty=benchmark_box(params))
    return designs


def write_comparison(
    out,
    *,
    rig=None,
    quick: bool = False,
    maps: bool = True,
    workers: int | None = None,
    log: Callable[[str], None] = print,
) -> Comparison:
    """``stickslip-ctrl compare``: :func:`compare` on the default parameters or ``rig``, written to ``out``.

    Writes ``compare.csv`` (the table), ``compare.md`` (the table and the scenario), ``compare.png``
    (every bit-speed and torque trace) and, with ``maps``, ``maps.png`` and ``maps.csv`` (the
    robustness over the benchmark grid, 7 x 5 points, 4 x 3 with ``quick``; its resumable chunks
    in ``out/maps``), the top-drive frontier on that grid and, for an SI rig, the latency frontier
    (``latency_frontier.csv``, ``latency_frontier.png``).

    Parameters
    ----------
    out : str or path
        The folder (created).
    rig : Rig, optional
        The rig (default the paper's parameters).
    quick : bool
        The small map grid.
    maps : bool
        Run the robustness maps.
    workers : int, optional
        Worker processes of the maps.
    log : callable
        Progress messages.

    Returns
    -------
    Comparison

    Raises
    ------
    ArgumentError
        An empty ``out``.
    """
    from pathlib import Path

    if not str(out).strip():
        raise ArgumentError("out must name a folder for the results, got an empty path")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    params = besselink2016() if rig is None else rig.params
    target = params if rig is None else rig.design_target
    si_torque = rig.physical.nominal_torque if rig is not None and rig.physical is not None else None
    drives = default_top_drives(params) + (() if rig is None or rig.top_drive is None else (rig.top_drive,))
    result = compare(params, designs=default_designs(target, log), top_drives=drives, sample_periods=True, log=log)
    result.table.to_csv(out / "compare.csv", index=False)
    comparison_figure(result).savefig(out / "compare.png", dpi=110)
    lines = [
        "# Stick-slip controllers side by side",
        "",
        f"Full model (12)-(15), (18) from the Fig. 3 initial conditions, tau in [0, {result.t_end:g}]; "
        f"nominal torque R0 = {params.nominal_torque:.4g} (scaled)"
        + (f" = {si_torque:.4g} N m" if si_torque else "")
        + ". Each controller runs under each top drive: "
        + "; ".join(drive.name for drive in result.top_drives)
        + ". Window metrics on each controller's verdict window (its last quarter here); peak torque and time "
        "saturated over the whole run.",
        "",
        *comparison_markdown(
            result.table, si_torque, None if rig is None or rig.physical is None else rig.physical.time_scale
        ),
    ]
    if maps:
        log("robustness maps over omega0 in [3, 9], v0 in [0.5, 1.5] x nominal ...")
        sweep_result = robustness_maps(
            result, out / "maps", omega0_points=4 if quick else 7, v0_points=3 if quick else 5, workers=workers
        )
        summary = sweep_result.robustness()
        summary.to_csv(out / "maps.csv")
        sweep_result.map_figure("omega0", "v0").savefig(out / "maps.png", dpi=90)
        lines += [
            "",
            f"## Robustness over the benchmark grid ({len(sweep_result.table) // len(result.controllers)} "
            f"points, unlimited top drive, verdict window {sweep_result.window})",
            "",
            "| controller | stick-slip eliminated | linearly stable | bit bounce |",
            "|---|---|---|---|",
        ]
        lines += [
            f"| {name} | {row.eliminated:.0%} | {row.linearly_stable:.0%} | {row.bit_bounce:.0%} |"
            for name, row in summary.iterrows()
        ]
        lines += _frontier_section(result, rig, out, 4 if quick else 7, 3 if quick else 5, workers, si_torque, log)
        lines += _latency_section(result, rig, out, 4 if quick else 7, 3 if quick else 5, workers, log, quick)
        lines += _spillover_section(result, rig, out, 4 if quick else 7, 3 if quick else 5, workers, log, quick)
    (out / "compare.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    written = ", maps.csv, maps.png, frontier.csv, frontier.png" if maps else ""
    log(f"wrote {out / 'compare.csv'}, compare.md, compare.png{written}")
    return result


def _latency_section(result, rig, out, omega0_points, v0_points, workers, log, quick=False) -> list[str]:
    """With an SI rig: the latency frontier of every controller over the maps' grid
    (:mod:`stickslip_ctrl.latency_frontier`, under the rig's torque limits): ``latency_frontier.csv``,
    ``latency_frontier.png`` and the Markdown lines of ``compare.md``."""
    from ..latency_frontier import latency_frontier

    if rig is None or rig.physical is None:
        return []
    grid = box_grid(result.params, omega0_points, v0_points)
    log("latency frontier: every controller against the drive's latency (at 100 Hz) and its control rate ...")
    frontier = latency_frontier(
        result.params,
        dict(result.controllers),
        time_scale=rig.physical.time_scale,
        top_drive=rig.top_drive,
        grid=grid,
        out=out / "latency_frontier",
        workers=workers,
        quick=quick,
    )
    frontier.table.to_csv(out / "latency_frontier.csv", index=False)
    frontier.figure().savefig(out / "latency_frontier.png", dpi=90)
    return ["", "## How late and how slow may the drive be? (the rig's torque limits)", "", *frontier.markdown()]


def _spillover_section(result, rig, out, omega0_points, v0_points, workers, log, quick=False) -> list[str]:
    """With a rig that describes its string: every controller and the string design on the
    ``N``-element strings beside the one-mode model over the maps' grid
    (:mod:`stickslip_ctrl.spillover`): ``spillover.csv``, ``spillover.png`` and the lines of ``compare.md``."""
    from ..spillover import spillover, string_design

    if rig is None or rig.string is None:
        return []
    log("spillover: every controller on the rig's multi-element strings ...")
    name, design = string_design(rig)
    laws = {**dict(result.controllers), name: design}
    grid = box_grid(result.params, omega0_points, v0_points)
    checked = spillover(
        rig, laws, grid=grid, out=out / "spillover", workers=workers, quick=quick, top_drive=rig.top_drive
    )
    checked.table.to_csv(out / "spillover.csv", index=False)
    checked.figure().savefig(out / "spillover.png", dpi=90)
    return [
        "",
        "## Spillover: the controllers on a string with more than one mode (the rig's top drive)",
        "",
        *checked.markdown(),
    ]


def _frontier_section(result, rig, out, omega0_points, v0_points, workers, si_torque, log) -> list[str]:
    """The top-drive frontier of every controller over the maps' grid (:mod:`stickslip_ctrl.frontier`):
    ``frontier.csv``, ``frontier.png`` and the Markdown lines of ``compare.md``."""
    from ..frontier import top_drive_frontier

    p = result.params
    grid = box_grid(p, omega0_points, v0_points)
    drive = None if rig is None else rig.top_drive
    rate = None if drive is None else drive.rate_limit
    log("top-drive frontier: every controller under top drives of 1.5-10 R0 and unlimited ...")
    frontier = top_drive_frontier(
        p,
        dict(result.controllers),
        grid=grid,
        rate_limit=rate,
        out=out / "frontier",
        workers=workers,
        si_torque=si_torque,
    )
    frontier.table.to_csv(out / "frontier.csv", index=False)
    frontier.figure().savefig(out / "frontier.png", dpi=90)
    rate_text = "no rate limit" if rate is None else f"the rig's rate limit ({drive.name})"
    return [
        "",
        f"## What top drive does each controller need? (0 <= R <= capacity R0, {rate_text})",
        "",
        *frontier.markdown(),
    ]
