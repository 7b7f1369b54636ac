"""``report.md`` of ``stickslip-ctrl reproduce``: the summary as Markdown."""

from __future__ import annotations

from ..units import SIGain
from .compare import comparison_markdown


def _report(summary: dict) -> str:
    import pandas as pd

    note = summary["parameters_note"]
    paper_rig = summary["paper_gains_on_this_model"] is not None
    lines = [
        "# stickslip-ctrl reproduce",
        "",
        (
            "Default parameters: `besselink2016()`, a reconstruction of the paper's lost Table I."
            if paper_rig
            else f"Parameters of the {note}; the paper's numbers belong to the paper's rig and are left out."
        ),
        "",
        "| quantity | computed | paper |" if paper_rig else "| quantity | computed |",
        "|---|---|---|" if paper_rig else "|---|---|",
    ]
    for key in (
        "alpha_open_loop",
        "alpha_state_feedback_spectral",
        "beta_observer",
        "axial_period",
        "A",
        "tau_n_crit",
        "c",
    ):
        entry = summary[key]
        computed = entry["computed"]
        if isinstance(computed, dict):
            text = ", ".join(f"{k} {v:.6g}" for k, v in computed.items())
        else:
            text = f"{computed:.6g}"
        paper = "" if entry["paper"] is None else entry["paper"]
        lines.append(f"| `{key}` | {text} | {paper} |" if paper_rig else f"| `{key}` | {text} |")
    lines += [
        "",
        "| design | converged | evaluations | stationarity (relative) | active roots | how it stopped |",
        "|---|---|---|---|---|---|",
    ]
    for name, entry in summary["convergence"].items():
        flag = "yes" if entry["converged"] else "**NO**"
        stationarity = "" if entry["stationarity"] is None else f"{entry['stationarity']:.2e}"
        lines.append(
            f"| {name} | {flag} | {entry['evaluations']} | {stationarity} | {entry['active_roots']} "
            f"| {entry['message']} |"
        )
    lines += [
        "",
        "| design | norm of F | alpha (44) | norm of G | beta (45) | full model | eliminated | peak feedback torque |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in summary["design_table"]:
        g = "" if r["G_norm"] is None else f"{r['G_norm']:.4g}"
        b = "" if r["beta"] is None else f"{r['beta']:.4f}"
        run = (
            ("", "", "")
            if r["scenario"] is None
            else (r["scenario"], r["eliminated"], f"{r['peak_feedback_torque']:.4g}")
        )
        lines.append(
            f"| {r['design']} | {r['F_norm']:.4g} | {r['alpha']:.4f} | {g} | {b} | {run[0]} | {run[1]} | {run[2]} |"
        )
    rob = summary["designs"]["robust_state_feedback"]
    lines += [
        "",
        "Robust state feedback over the benchmark box (omega0 in [3, 9], v0 in [0.5, 1.5] x nominal):",
        "",
        "| | nominal alpha | worst alpha (check grid) | peak controller torque, Fig. 8 scenario |",
        "|---|---|---|---|",
        f"| robust design | {rob['alpha_nominal']:.4f} | {rob['alpha_worst_on_check_grid']:.4f} at "
        f"{rob['worst_point']} | {rob['peak_controller_torque_fig8']:.4g} |",
        f"| nominal spectral design | {rob['alpha_nominal_of_the_nominal_design']:.4f} | | "
        f"{rob['peak_controller_torque_fig8_nominal_design']:.4g} |",
    ]
    lines += [
        "",
        "| scenario | status | torsional stick fraction (verdict window) | bit-speed range (verdict window) "
        "| eliminated |",
        "|---|---|---|---|---|",
    ]
    for name, v in summary["designs"]["scenarios"].items():
        verdict = "yes" if v["stick_slip_eliminated"] else f"no: {v['verdict_reason']}"
        lines.append(
            f"| {name} | {v['status']} | {v['torsional_stick_fraction']:.3f} | {v['bit_speed_range']:.4f} | {verdict} |"
        )
    lines += [
        "",
        "## Industrial baselines and the paper's designs (`stickslip-ctrl compare` adds robustness maps)",
        "",
        *comparison_markdown(
            pd.DataFrame.from_records(summary["comparison"]),
            summary.get("comparison_si_torque"),
            summary.get("comparison_time_scale"),
        ),
        "",
        "## What top drive does each controller need? (`stickslip-ctrl compare` runs the full frontier)",
        "",
        *summary.get("frontier_markdown", []),
    ]
    if summary.get("latency_frontier_markdown"):
        lines += ["", "## How late and how slow may the drive be?", "", *summary["latency_frontier_markdown"]]
    if summary.get("spillover_markdown"):
        lines += ["", "## Spillover: a string with more than one mode", "", *summary["spillover_markdown"]]
    lines.append("")
    lines += _si_report(summary.get("si"))
    suffix = summary.get("figure_format", "png")
    for name, caption in sorted(summary["figures"].items()):  # in the paper's order
        lines += [f"## {caption}", "", f"![{caption}]({name}.{suffix})", ""]
    return "\n".join(lines) + "\n"


def _si_report(si: dict | None) -> list[str]:
    if si is None:
        return []
    lines = ["## In SI units", "", "| design | state | scaled gain | SI gain |", "|---|---|---|---|"]
    for name, rows in si["gains"].items():
        if name != "output_feedback_G":
            lines += [f"| {name} | {SIGain.markdown_cells(r, precision=5)} |" for r in rows]
    lines += [
        "",
        "| scenario | bit-speed range (rpm) | peak feedback torque (N m) | nominal torque R0 (N m) "
        "| first torsional stick (s) |",
        "|---|---|---|---|---|",
    ]
    for name, m in si["scenarios"].items():
        stick = "" if m["first_torsional_stick_s"] is None else f"{m['first_torsional_stick_s']:.4g}"
        lines.append(
            f"| {name} | {m['bit_speed_range_rpm']:.4g} | {m['peak_controller_torque_Nm']:.4g} "
            f"| {m['nominal_torque_Nm']:.4g} | {stick} |"
        )
    return lines + [""]
