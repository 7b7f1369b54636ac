"""The outputs of :func:`~stickslip_ctrl.jobs.compare.compare`: its figure and its Markdown table."""

from __future__ import annotations

import math

__all__ = ["comparison_figure", "comparison_markdown"]


def comparison_figure(result):
    """Bit speed and top-drive torque of every controller (rows) under each top drive (columns).

    Parameters
    ----------
    result : Comparison

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    names = list(result.controllers)
    drives = result.top_drives
    fig = Figure(figsize=(6 * len(drives), 1.9 * len(names) + 0.6))
    axes = fig.subplots(len(names), len(drives), sharex=True, squeeze=False)
    p, run = result.params, result.runs
    R0 = p.nominal_torque
    for i, name in enumerate(names):
        for j, drive in enumerate(drives):
            k = len(drives) * i + j
            ax = axes[i, j]
            ax.plot(run.t, p.omega0 + run.phi_dot[k], linewidth=0.6, color="C0")
            ax.set_ylabel(f"{name}\nbit speed", fontsize=7, color="C0")
            ax.axhline(0.0, color="0.5", linestyle=":", linewidth=0.7)
            twin = ax.twinx()
            twin.plot(run.t, (R0 + run.torque[k]) / R0, linewidth=0.6, color="C2")
            twin.set_ylabel("R / R0", fontsize=7, color="C2")
            for bound in drive.torque_range or ():
                if math.isfinite(bound):
                    twin.axhline(bound / R0, color="C3", linestyle="--", linewidth=0.7)
            row = result.table.iloc[k]
            verdict = "eliminated" if row["eliminated"] else row["reason"]
            ax.set_title(f"{row['torque_range']}: {verdict}, peak R/R0 {row['peak_torque_over_R0']:.3g}", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel(r"time $\tau$")
    fig.suptitle(
        "bit speed $\\omega_0 + \\dot\\varphi$ (blue) and top-drive torque $R/R_0$ (green); columns: "
        + ", ".join(drive.name for drive in drives)
    )
    fig.tight_layout()
    return fig


def comparison_markdown(table, si_torque: float | None = None, time_scale: float | None = None) -> list[str]:
    """:attr:`Comparison.table` (a DataFrame with :data:`COLUMNS`) as Markdown lines (``si_torque``:
    ``R0`` in N m, to add the peak torque in kN m).

    Parameters
    ----------
    table : pandas.DataFrame
        A :attr:`Comparison.table`.
    si_torque : float, optional
        ``R0`` in N m.
    time_scale : float, optional
        ``t*`` in s, to give the latency margin in ms.

    Returns
    -------
    list of str
    """
    head = (
        "| controller | torque range | eliminated | stick fraction | bit speed (min - max) | mean bit speed "
        "| peak R/R0 | RMS feedback /R0 | time saturated | linear abscissa | bit torque gain | noise gain "
        "| latency margin | longest control period |"
    )
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for row in table.itertuples():
        verdict = "yes" if row.eliminated else f"no: {row.reason}"
        peak = f"{row.peak_torque_over_R0:.3g}" + (
            f" ({row.peak_torque_over_R0 * si_torque / 1e3:.3g} kN m)" if si_torque else ""
        )
        neutral = " (rotation mode left out)" if row.neutral_rotation else ""
        low, high = (round(v, 9) + 0.0 for v in (row.bit_speed_min, row.bit_speed_max))  # no -8.9e-16
        lines.append(
            f"| {row.controller} | {row.torque_range} | {verdict} | {row.stick_fraction:.3f} "
            f"| {low:.3g} - {high:.3g} | {row.mean_bit_speed:.4g} | {peak} "
            f"| {row.rms_torque_over_R0:.3g} | {row.saturated_time:.4g} "
            f"| {row.linear_abscissa:+.4f}{neutral} | {row.bit_torque_gain:.3g} | {row.noise_gain:.3g} "
            f"| {_latency(row, time_scale)} | {_period(row, time_scale)} |"
        )
    return lines


def _period(row, time_scale) -> str:
    """The longest control period found, scaled (and in ms): "-" where it was not searched, "none"
    where not even the continuous law ends stick-slip, "< h" where it fails at the shortest tried."""
    period = getattr(row, "largest_sample_period", math.nan)  # a summary saved before the column existed
    failed = getattr(row, "sample_period_failed", math.nan)
    if not math.isfinite(period):
        return "-"
    if period == 0:
        return "none" if failed == 0 else f"< {_time(failed, time_scale)}"
    return (">= " if not math.isfinite(failed) else "") + _time(period, time_scale)


def _time(value: float, time_scale) -> str:
    return f"{value:.3g}" + ("" if time_scale is None else f" ({1e3 * value * time_scale:.3g} ms)")


def _latency(row, time_scale) -> str:
    margin = getattr(row, "latency_margin", math.nan)  # a summary saved before the column existed
    if time_scale is None or not math.isfinite(margin):
        return f"{margin:.3g}"
    return f"{margin:.3g} ({1e3 * margin * time_scale:.3g} ms)"
