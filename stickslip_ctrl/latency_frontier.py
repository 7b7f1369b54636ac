"""How late and how slow may the drive be? The fraction of the operating box a law keeps free of
stick-slip, against the drive's latency and its control rate.

:func:`latency_frontier` sweeps every law over a grid of the benchmark box
(:func:`~stickslip_ctrl.robustness.benchmark_box`) from one start (the Fig. 3 state by default),
once per latency at a fixed control rate (100 Hz; :data:`DEFAULT_LATENCIES_MS`) and once per control
rate without latency (1 kHz, 100, 20 and 10 Hz), each under a sampled
:class:`~stickslip_ctrl.simulate.TopDrive` (a zero-order hold; the torque limits of ``top_drive``
kept). A rig's time scale turns milliseconds and hertz into the model's time. Every run is judged
by :func:`~stickslip_ctrl.verdict.judge_run`, as the top-drive frontier's
(:mod:`stickslip_ctrl.frontier`) are.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from .errors import ArgumentError
from .params import DrillingParameters, besselink2016
from .simulate import SCENARIOS, TopDrive

__all__ = [
    "LatencyFrontier",
    "latency_frontier",
    "DEFAULT_LATENCIES_MS",
    "DEFAULT_RATES_HZ",
    "LATENCY_RATE_HZ",
    "QUICK_LATENCIES_MS",
    "QUICK_RATES_HZ",
    "SamplePeriodLimit",
    "largest_sample_period",
]

#: the latencies of the first sweep, in ms, at :data:`LATENCY_RATE_HZ`
DEFAULT_LATENCIES_MS = (0.0, 10.0, 20.0, 50.0, 100.0)
#: the control rates of the second sweep, in Hz, without latency
DEFAULT_RATES_HZ = (1000.0, 100.0, 20.0, 10.0)
#: the control rate of the latency sweep
LATENCY_RATE_HZ = 100.0
#: the few drives of a quick run (``reproduce --quick``, ``compare --quick``)
QUICK_LATENCIES_MS, QUICK_RATES_HZ = (0.0, 20.0, 100.0), (100.0, 10.0)


@dataclass(frozen=True)
class LatencyFrontier:
    """The outcome of :func:`latency_frontier`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per law and drive: ``sweep`` (``"latency"`` or ``"rate"``), ``latency_ms``,
        ``rate_hz``, ``points``, ``eliminated`` (the fraction of the grid where stick-slip is
        eliminated) and a count per verdict reason.
    sweeps : dict
        ``(sweep, latency_ms, rate_hz) -> SweepResult``.
    params : DrillingParameters
        The nominal point.
    """

    table: object
    sweeps: dict = field(repr=False)
    params: DrillingParameters

    def figure(self):
        """The fraction eliminated against the latency (left) and the control rate (right), a line per law.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from matplotlib.figure import Figure

        fig = Figure(figsize=(11.0, 4.0))
        left, right = fig.subplots(1, 2, sharey=True)
        for ax, sweep, column, label in (
            (left, "latency", "latency_ms", f"latency [ms] at {LATENCY_RATE_HZ:g} Hz"),
            (right, "rate", "rate_hz", "control rate [Hz], no latency"),
        ):
            rows = self.table[self.table["sweep"] == sweep]
            for law, group in rows.groupby("law", sort=False):
                ax.plot(group[column], group["eliminated"], marker="o", label=law)
            ax.set_xlabel(label)
            ax.set_ylim(-0.02, 1.02)
        right.set_xscale("log")
        left.set_ylabel("fraction of the box without stick-slip")
        right.legend(fontsize=7)
        fig.suptitle("How late and how slow may the drive be?")
        fig.tight_layout()
        return fig

    def markdown(self) -> list[str]:
        """The two sweeps as Markdown tables (a column per latency, per rate).

        Returns
        -------
        list of str
        """
        lines = []
        for sweep, column, unit, title in (
            ("latency", "latency_ms", "ms", f"against the latency at {LATENCY_RATE_HZ:g} Hz"),
            ("rate", "rate_hz", "Hz", "against the control rate, no latency"),
        ):
            rows = self.table[self.table["sweep"] == sweep]
            if rows.empty:
                continue
            values = list(dict.fromkeys(rows[column]))
            lines += [f"Fraction of {int(rows['points'].iloc[0])} points without stick-slip, {title}:", ""]
            lines += ["| law | " + " | ".join(f"{v:g} {unit}" for v in values) + " |", "|---|" + "---|" * len(values)]
            for law, group in rows.groupby("law", sort=False):
                lines.append(f"| {law} | " + " | ".join(f"{v:.0%}" for v in group["eliminated"]) + " |")
            lines.append("")
        return lines


def latency_frontier(
    params: DrillingParameters | None = None,
    laws: dict | None = None,
    *,
    time_scale: float,
    latencies_ms=None,
    rates_hz=None,
    quick: bool = False,
    top_drive: TopDrive | None = None,
    grid: dict | None = None,
    start: str = "fig3",
    t_end: float = 200.0,
    out=None,
    workers: int | None = None,
    progress: bool = False,
) -> LatencyFrontier:
    """The latency and control-rate frontier of every law over the benchmark box (module docstring).

    Parameters
    ----------
    params : DrillingParameters, optional
        The nominal point (default :func:`~stickslip_ctrl.params.besselink2016`).
    laws : dict, optional
        Name -> anything :func:`~stickslip_ctrl.robustness.sweep` takes (default the baselines and
        the paper's designs, as the top-drive frontier's).
    time_scale : float
        ``t*`` in s (a rig's :attr:`~stickslip_ctrl.params.PhysicalDrillingSystem.time_scale`).
    latencies_ms : sequence of float, optional
        Whole multiples of the period of :data:`LATENCY_RATE_HZ` (default
        :data:`DEFAULT_LATENCIES_MS`, or :data:`QUICK_LATENCIES_MS` with ``quick``).
    rates_hz : sequence of float, optional
        Control rates (> 0; default :data:`DEFAULT_RATES_HZ`, or :data:`QUICK_RATES_HZ` with ``quick``).
    quick : bool
        The few drives of a quick run where ``latencies_ms`` or ``rates_hz`` is not given.
    top_drive : TopDrive, optional
        Its torque range and rate limit are kept in every run (default none).
    grid : dict, optional
        Field -> values (default the benchmark box at 7 x 7 points).
    start : {"fig3", "nominal"}
        The start.
    t_end : float
        The horizon of every run.
    out : str or path, optional
        A folder for the sweeps' resumable chunks.
    workers : int, optional
    progress : bool

    Returns
    -------
    LatencyFrontier

    Raises
    ------
    ArgumentError
        A time scale or rate that is not positive, a latency that is not a whole number of periods,
        an unknown start.
    """
    import pandas as pd

    from .frontier import _default_laws, box_sweeps

    params = besselink2016() if params is None else params
    if not (isinstance(time_scale, (int, float)) and time_scale > 0 and math.isfinite(time_scale)):
        raise ArgumentError(f"time_scale must be t* in s (> 0), got {time_scale!r}")
    if start not in ("fig3", "nominal"):
        raise ArgumentError(f"start must be 'fig3' or 'nominal', got {start!r}")
    if latencies_ms is None:
        latencies_ms = QUICK_LATENCIES_MS if quick else DEFAULT_LATENCIES_MS
    if rates_hz is None:
        rates_hz = QUICK_RATES_HZ if quick else DEFAULT_RATES_HZ
    drives = _drives(top_drive, time_scale, latencies_ms, rates_hz)
    laws = _default_laws(params) if laws is None else laws
    cases = {
        key: (f"{key[0]}-{key[1]:g}ms-{key[2]:g}Hz", dataclasses.replace(SCENARIOS[start], top_drive=drive))
        for key, drive in drives.items()
    }
    sweeps = box_sweeps(params, laws, cases, grid=grid, t_end=t_end, out=out, workers=workers, progress=progress)
    rows = [row for key, result in sweeps.items() for row in _rows(result, *key)]
    return LatencyFrontier(table=pd.DataFrame.from_records(rows), sweeps=sweeps, params=params)


def _drives(top_drive, time_scale: float, latencies_ms, rates_hz) -> dict:
    """``(sweep, latency_ms, rate_hz) -> TopDrive``, the limits of ``top_drive`` kept."""
    limits = {} if top_drive is None else {"torque_range": top_drive.torque_range, "rate_limit": top_drive.rate_limit}
    power = None if top_drive is None else top_drive.power_limit
    cases = [("latency", float(ms), LATENCY_RATE_HZ) for ms in latencies_ms]
    cases += [("rate", 0.0, float(hz)) for hz in rates_hz]
    drives = {}
    for sweep, ms, hz in cases:
        if not hz > 0:
            raise ArgumentError(f"rates_hz must be > 0, got {hz!r}")
        period = 1.0 / hz / time_scale
        name = f"{hz:g} Hz, {ms:g} ms"
        drives[(sweep, ms, hz)] = TopDrive(
            **limits, power_limit=power, sample_period=period, latency=ms * 1e-3 / time_scale, name=name
        )
    return drives


def _rows(result, sweep: str, latency_ms: float, rate_hz: float) -> list[dict]:
    from .frontier import verdict_counts

    return [
        {"law": law, "sweep": sweep, "latency_ms": latency_ms, "rate_hz": rate_hz, **verdict_counts(group)}
        for law, group in result.table.groupby("design", sort=False)
    ]


@dataclass(frozen=True)
class SamplePeriodLimit:
    """The outcome of :func:`largest_sample_period`.

    Attributes
    ----------
    period : float
        The largest control period found at which the run still ends stick-slip (scaled time; 0:
        not even the continuous law does).
    failed_period : float
        The shortest period tried at which it does not (``inf``: none up to ``max_period``); the
        limit lies between the two, to ``rel_tol``.
    linear_estimate : float
        Twice the loop's latency margin (:func:`~stickslip_ctrl.drive_loop.latency_margin`): the
        period whose zero-order hold's mean delay ``h / 2`` the linear loop just bears (NaN for a
        law whose loop is not stable).
    runs : int
        Full-model runs made.
    scenario : str
        The scenario judged.
    """

    period: float
    failed_period: float
    linear_estimate: float
    runs: int
    scenario: str


def largest_sample_period(
    params,
    design,
    *,
    scenario="fig8",
    top_drive: TopDrive | None = None,
    max_period: float = 2.0,
    min_period: float = 1e-3,
    rel_tol: float = 0.02,
    t_end: float | None = None,
    margin=None,
) -> SamplePeriodLimit:
    """The largest control period of a zero-order-hold drive at which ``design`` still ends stick-slip.

    Each trial runs ``scenario`` on the full model (:func:`~stickslip_ctrl.validation.validate`)
    under ``top_drive`` sampled at the trial period, without latency, noise or encoder (its torque
    range, rate and power limits and torque lag kept), and asks its verdict; the first run is the
    continuous one (no period). The search starts at the
    linear estimate (twice the latency margin), doubles or halves to bracket the change of verdict,
    then bisects in ``log h`` until the bracket is ``rel_tol`` wide. A verdict need not change only
    once with ``h``; the result is the bracket the search found.

    Parameters
    ----------
    params : DrillingParameters or PhysicalDrillingSystem
        The plant.
    design : object
        A design (with ``law(model)``) or a law.
    scenario : Scenario or str
        The scenario of the runs (default the state-feedback check, ``"fig8"``).
    top_drive : TopDrive, optional
        The drive's limits (default: unlimited).
    max_period : float
        The longest period tried (scaled time, > 0).
    min_period : float
        The shortest period tried (scaled time, in (0, max_period)): a law that fails even there
        gets ``period = 0`` and ``failed_period = min_period`` (a drive's steps divide its period,
        so much shorter periods cost many steps).
    rel_tol : float
        The bracket's relative width (in (0, 1)).
    t_end : float, optional
        The runs' horizon (default the scenario's, as :func:`~stickslip_ctrl.validation.validate`).
    margin : LatencyMargin, optional
        The law's own :func:`~stickslip_ctrl.drive_loop.latency_margin` (without a drive), where the
        caller has it already (default: computed here).

    Returns
    -------
    SamplePeriodLimit

    Raises
    ------
    ArgumentError
        ``max_period``, ``min_period`` or ``rel_tol`` out of range.
    """
    from .analysis import torsional_design_model
    from .drive_loop import latency_margin
    from .params import split_physical
    from .simulate import as_law, as_scenario
    from .validation import validate

    if not (math.isfinite(max_period) and max_period > 0):
        raise ArgumentError(f"max_period must be a finite positive time, got {max_period!r}")
    if not (math.isfinite(min_period) and 0 < min_period < max_period):
        raise ArgumentError(f"min_period must be in (0, max_period = {max_period!r}), got {min_period!r}")
    if not 0 < rel_tol < 1:
        raise ArgumentError(f"rel_tol must be in (0, 1), got {rel_tol!r}")
    scenario = as_scenario(scenario)
    base = top_drive if top_drive is not None else TopDrive()
    base = dataclasses.replace(base, sample_period=None, latency=0.0, noise=None, encoder_resolution=0.0)
    if margin is None:
        model = torsional_design_model(split_physical(params)[0])
        margin = latency_margin(model, as_law(design, model))
    estimate = 2.0 * margin.margin if margin.abscissa < 0 and math.isfinite(margin.margin) else math.nan
    runs = 0

    def ends(period):
        nonlocal runs
        runs += 1
        drive = base if period is None else dataclasses.replace(base, sample_period=period)
        return bool(validate(params, design, scenario.with_top_drive(drive), t_end=t_end).stick_slip_eliminated)

    if not ends(None):
        return SamplePeriodLimit(0.0, 0.0, estimate, runs, scenario.name)
    start = min(max(estimate if estimate > 0 else 0.05, min_period), max_period)
    low, high = _bracket(ends, start, max_period, min_period)
    while math.isfinite(high) and low > 0 and high / low - 1.0 > rel_tol:
        mid = math.sqrt(low * high)
        low, high = (mid, high) if ends(mid) else (low, mid)
    return SamplePeriodLimit(low, high, estimate, runs, scenario.name)


def _bracket(ends, start: float, max_period: float, shortest: float) -> tuple[float, float]:
    """``(ends, fails)``: periods on either side of the change of verdict, by doubling or halving
    from ``start`` (``(max_period, inf)`` if it ends at ``max_period``; ``(0, shortest)`` if it fails
    even there)."""
    if ends(start):
        low = start
        while low < max_period:
            trial = min(2.0 * low, max_period)
            if not ends(trial):
                return low, trial
            low = trial
        return max_period, math.inf
    high = start
    while high > shortest:
        trial = max(0.5 * high, shortest)
        if ends(trial):
            return trial, high
        high = trial
    return 0.0, high
