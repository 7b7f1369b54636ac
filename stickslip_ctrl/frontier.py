"""What top drive does a controller need? The fraction of the operating box a law keeps free of
stick-slip, against the top drive's torque capacity.

:func:`top_drive_frontier` sweeps every law over a grid of the benchmark box (``omega0`` in
[3, 9], ``v0`` in [0.5, 1.5] x nominal; :func:`~stickslip_ctrl.robustness.benchmark_box`) under a
top drive ``0 <= R <= capacity R0`` (``R0`` the nominal point's torque on bit: a machine's
capacity does not change with the operating point; an infinite capacity has no range at all) for
each capacity, from two starts: the Fig. 3
state (does the law *end* stick-slip?) and the averaged equilibrium without its kick (does it *keep
it away*?). Every run is judged by :func:`~stickslip_ctrl.verdict.judge_run`; a point that fails
says how (its ``verdict_reason``: ``stick`` for a recurring stick-slip, ``stall`` for a bit stuck
for good or creeping, ``bounce``, ...), and a stall names the torque that would restart the bit
(:meth:`~stickslip_ctrl.simulate.SimulationResult.restart_torque`) against the capacity.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .params import DrillingParameters, besselink2016
from .simulate import SCENARIOS, Scenario, TopDrive
from .verdict import VERDICT_REASONS

__all__ = [
    "Frontier",
    "top_drive_frontier",
    "box_grid",
    "box_sweeps",
    "DEFAULT_CAPACITIES",
    "FRONTIER_T_END",
    "FRONTIER_STARTS",
]

#: the capacities of the frontier, in units of the nominal torque on bit ``R0`` (inf: unlimited)
DEFAULT_CAPACITIES = (1.5, 2.0, 3.0, 5.0, 10.0, math.inf)
#: the horizon of every run: long enough for a stuck bit's stall to show (its depth of cut grows)
FRONTIER_T_END = 200.0
#: the two starts: ending stick-slip from the Fig. 3 state, keeping it away from the equilibrium
FRONTIER_STARTS = ("fig3", "nominal")


@dataclass(frozen=True)
class Frontier:
    """The outcome of :func:`top_drive_frontier`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per law, start and capacity: ``points``, ``eliminated`` (the fraction of the grid
        where stick-slip is eliminated), a count per verdict reason, ``stalls_beyond_capacity``
        (stalls whose restart torque exceeds the capacity), ``peak_torque_over_R0`` (the largest
        ``|R|`` of any run) and ``capacity_kNm`` for an SI rig.
    sweeps : dict
        ``(start, capacity) -> SweepResult``: the runs the table was read from.
    params : DrillingParameters
        The nominal point.
    capacities : tuple of float
        In units of ``R0``.
    """

    table: object
    sweeps: dict = field(repr=False)
    params: DrillingParameters
    capacities: tuple

    def figure(self):
        """The fraction eliminated against the capacity, a line per law, a panel per start.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from matplotlib.figure import Figure

        starts = list(dict.fromkeys(self.table["start"]))
        fig = Figure(figsize=(5.5 * len(starts), 4.0))
        axes = np.atleast_1d(fig.subplots(1, len(starts), sharey=True, squeeze=False)).ravel()
        finite = [c for c in self.capacities if math.isfinite(c)]
        unlimited = 2.0 * max(finite) if finite else 1.0  # where the unlimited drive is drawn
        for ax, start in zip(axes, starts, strict=True):
            rows = self.table[self.table["start"] == start]
            for law, group in rows.groupby("law", sort=False):
                x = [c if math.isfinite(c) else unlimited for c in group["capacity"]]
                ax.plot(x, group["eliminated"], marker="o", label=law)
            ax.set_xscale("log")
            ticks = [c if math.isfinite(c) else unlimited for c in self.capacities]
            ax.set_xticks(ticks, [f"{c:g}" if math.isfinite(c) else "no limit" for c in self.capacities])
            ax.minorticks_off()
            ax.set_xlabel("top-drive capacity R_max / R0")
            ax.set_title(f"from the {start} start")
            ax.set_ylim(-0.02, 1.02)
        axes[0].set_ylabel("fraction of the box without stick-slip")
        axes[-1].legend(fontsize=7)
        fig.suptitle("What top drive does this controller need?")
        fig.tight_layout()
        return fig

    def markdown(self) -> list[str]:
        """The table as Markdown lines (a column per capacity, per start).

        Returns
        -------
        list of str
        """
        lines = []
        for start in dict.fromkeys(self.table["start"]):
            rows = self.table[self.table["start"] == start]
            labels = [_capacity_label(c, self.table) for c in self.capacities]
            lines += [
                f"From the {start} start (fraction of {int(rows['points'].iloc[0])} points without stick-slip):",
                "",
            ]
            lines += ["| law | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
            for law, group in rows.groupby("law", sort=False):
                cells = [f"{v:.0%}" for v in group.sort_values("capacity")["eliminated"]]
                lines.append(f"| {law} | " + " | ".join(cells) + " |")
            lines.append("")
        return lines


def _capacity_label(capacity: float, table) -> str:
    if not math.isfinite(capacity):
        return "no torque limit"
    row = table[table["capacity"] == capacity].iloc[0]
    si = row.get("capacity_kNm", math.nan)
    return f"{capacity:g} R0" + ("" if not np.isfinite(si) else f" ({si:.3g} kN m)")


def top_drive_frontier(
    params: DrillingParameters | None = None,
    laws: dict | None = None,
    *,
    capacities=DEFAULT_CAPACITIES,
    grid: dict | None = None,
    starts=FRONTIER_STARTS,
    rate_limit: float | None = None,
    t_end: float = FRONTIER_T_END,
    out=None,
    workers: int | None = None,
    progress: bool = False,
    si_torque: float | None = None,
    stuck_bit: str = "settling",
) -> Frontier:
    """The frontier of every law over the benchmark box (module docstring).

    Parameters
    ----------
    params : DrillingParameters, optional
        The nominal point (default :func:`~stickslip_ctrl.params.besselink2016`).
    laws : dict, optional
        Name -> anything :func:`~stickslip_ctrl.robustness.sweep` takes (a design, a baseline, a
        law, ``None`` for the open loop). Default: the industrial baselines and the paper's designs
        (:func:`~stickslip_ctrl.jobs.compare.default_designs`, without the robust one).
    capacities : sequence of float
        ``R_max`` in units of ``R0`` (``inf``: no torque range); every finite one has ``R_min = 0``.
    grid : dict, optional
        Field -> values (default the benchmark box at 7 x 7 points).
    starts : sequence of {"fig3", "nominal"}
        The starts (:data:`~stickslip_ctrl.simulate.SCENARIOS`).
    rate_limit : float, optional
        The top drive's rate limit (scaled), the same at every capacity.
    t_end : float
        The horizon of every run.
    out : str or path, optional
        A folder for the sweeps' resumable chunks (a subfolder per start and capacity).
    workers : int, optional
        Worker processes.
    progress : bool
        Progress bars.
    si_torque : float, optional
        ``R0`` in N m, for the capacities in kN m.
    stuck_bit : {"settling", "held"}
        The stuck-bit rule of every run (:func:`~stickslip_ctrl.simulate.simulate`).

    Returns
    -------
    Frontier

    Raises
    ------
    ArgumentError
        A capacity that is not positive, an unknown start, or what :func:`~stickslip_ctrl.robustness.sweep` refuses.
    """
    import pandas as pd

    params = besselink2016() if params is None else params
    capacities = tuple(sorted(float(c) for c in capacities))
    drives = {c: _drive(params, c, rate_limit) for c in capacities}
    scenarios = {start: dataclasses.replace(_start(start), stuck_bit=stuck_bit) for start in starts}
    if laws is None:
        laws = _default_laws(params)
    cases = {
        (start, capacity): (f"{start}-{capacity:g}", scenario.with_top_drive(drives[capacity]))
        for start, scenario in scenarios.items()
        for capacity in capacities
    }
    sweeps = box_sweeps(params, laws, cases, grid=grid, t_end=t_end, out=out, workers=workers, progress=progress)
    rows = [row for key, result in sweeps.items() for row in _rows(result, *key, params, si_torque)]
    return Frontier(table=pd.DataFrame.from_records(rows), sweeps=sweeps, params=params, capacities=capacities)


def box_grid(params: DrillingParameters, points: int = 7, v0_points: int | None = None) -> dict:
    """The benchmark box (:func:`~stickslip_ctrl.robustness.benchmark_box`) as a grid.

    Parameters
    ----------
    params : DrillingParameters
    points : int
        Values of ``omega0`` (and of ``v0`` unless ``v0_points`` is given).
    v0_points : int, optional

    Returns
    -------
    dict
        ``{"omega0": values, "v0": values}``.
    """
    from .robustness import benchmark_box

    box = benchmark_box(params)
    return {"omega0": np.linspace(*box["omega0"], points), "v0": np.linspace(*box["v0"], v0_points or points)}


def box_sweeps(params, laws: dict, cases: dict, *, grid=None, t_end=200.0, out=None, workers=None, progress=False):
    """Every law over ``grid`` once per case: the sweeps of the frontiers (top drive, latency, string).

    Parameters
    ----------
    params : DrillingParameters
    laws : dict
        Name -> anything :func:`~stickslip_ctrl.robustness.sweep` takes.
    cases : dict
        Key -> ``(folder name, Scenario)``.
    grid : dict, optional
        Default :func:`box_grid` at 7 x 7 points.
    t_end : float
    out : str or path, optional
        A folder for each case's resumable chunks (``out / folder name``).
    workers : int, optional
    progress : bool

    Returns
    -------
    dict
        Key -> ``SweepResult``.
    """
    from .robustness import sweep

    grid = box_grid(params) if grid is None else grid
    # several chunks per worker: every worker busy, and an interrupted frontier resumes from its last chunk
    samples = math.prod(len(np.atleast_1d(v)) for v in grid.values())
    chunk_size = max(1, math.ceil(samples / (4 * (workers or os.cpu_count() or 1))))
    sweeps = {}
    for key, (name, scenario) in cases.items():
        sweeps[key] = sweep(
            dict(laws),
            params=params,
            grid=grid,
            t_end=t_end,
            out=None if out is None else Path(out) / name,
            workers=workers,
            progress=progress,
            chunk_size=chunk_size,
            scenario=scenario,
        )
    return sweeps


def _drive(params: DrillingParameters, capacity: float, rate_limit) -> TopDrive:
    """``0 <= R <= capacity R0``; an infinite capacity is a top drive without any torque range (the
    rate limit, where given, still applies: the column is "no torque limit", not "unlimited")."""
    if capacity == math.inf:
        return TopDrive(rate_limit=rate_limit, name="no torque limit")
    return TopDrive.with_capacity(params, capacity, rate_limit=rate_limit)  # refuses capacity <= 0


def _start(name: str) -> Scenario:
    from .errors import ArgumentError

    if name not in FRONTIER_STARTS:
        raise ArgumentError(f"starts must be among {FRONTIER_STARTS}, got {name!r}")
    return SCENARIOS[name]


def _default_laws(params: DrillingParameters) -> dict:
    from .analysis import torsional_design_model
    from .baselines import industrial_baselines
    from .jobs.compare import default_designs

    model = torsional_design_model(params)
    laws = {name: baseline for name, baseline in industrial_baselines(model).items()}
    laws.update(default_designs(params, robust=False))
    return laws


def verdict_counts(group) -> dict:
    """A law's sweep rows summed up: ``points``, ``eliminated`` (the fraction) and a count per verdict reason.

    Parameters
    ----------
    group : pandas.DataFrame
        Rows of a :class:`~stickslip_ctrl.robustness.SweepResult` table.

    Returns
    -------
    dict
    """
    return {
        "points": len(group),
        "eliminated": float(group["stick_slip_eliminated"].mean()),
        **{reason: int((group["verdict_reason"] == reason).sum()) for reason in VERDICT_REASONS},
    }


def _rows(result, start: str, capacity: float, params: DrillingParameters, si_torque) -> list[dict]:
    """The frontier rows of one sweep: per law, the fraction eliminated and how the rest failed."""
    R0 = params.nominal_torque
    rows = []
    for law, group in result.table.groupby("design", sort=False):
        stalls = group[group["verdict_reason"] == "stall"]
        beyond = int((stalls["restart_torque"] > capacity * R0).sum()) if math.isfinite(capacity) else 0
        rows.append(
            {
                "law": law,
                "start": start,
                "capacity": capacity,
                "capacity_kNm": capacity * si_torque / 1e3 if si_torque and math.isfinite(capacity) else math.nan,
                **verdict_counts(group),
                "stalls_beyond_capacity": beyond,
                "peak_torque_over_R0": float(np.nanmax(group["peak_torque"])) / R0
                if np.isfinite(group["peak_torque"]).any()
                else math.nan,
            }
        )
    return rows
