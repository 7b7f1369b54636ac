"""``stickslip-ctrl reproduce``: the paper's computations end to end, written to a folder.

Runs, on the default parameters, every step this version of the package has, writes one PNG
per figure, ``summary.json`` (each reproduced number as ``{"computed": ..., "paper": ...}``)
and ``report.md``. Steps not available yet are listed under ``"skipped"`` with the reason.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Callable

import numpy as np

from .analysis import axial_limit_cycle, torsional_design_model
from .analysis.figures import (
    fig4_stability_chart,
    fig5_axial_limit_cycle,
    fig6_averaged_contact,
    fig7_averaged_torques,
)
from .dde import characteristic_roots
from .params import besselink2016
from .simulate import fig3_initial_conditions, open_loop, simulate
from .simulate.figures import velocity_figure

__all__ = ["reproduce", "PAPER_VALUES"]

#: Values the paper reports (Besselink et al. 2016, Sections III-V).
PAPER_VALUES = {
    "alpha_open_loop": 0.2814,
    "alpha_state_feedback_spectral": -1.3029,
    "beta_observer": -3.2955,
    "axial_period": 11.95,
}

_NOT_YET = "not implemented in this version of stickslip-ctrl"
_SKIPPED = {
    "state-feedback designs (LMI and spectral) and the output-feedback design": _NOT_YET,
    "closed-loop simulations (Figs. 8-12)": _NOT_YET,
}


def _complex_list(values) -> list[list[float]]:
    return [[float(z.real), float(z.imag)] for z in values]


def _pair(computed, paper=None) -> dict:
    return {"computed": computed, "paper": paper}


def reproduce(out: str | Path, *, quick: bool = False, log: Callable[[str], None] = print) -> dict:
    """Run what the package can reproduce; write figures, ``summary.json`` and ``report.md`` into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    params = besselink2016()
    started = time.perf_counter()
    figures: dict[str, str] = {}

    def save(name: str, fig, caption: str) -> None:
        path = out / f"{name}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        figures[name] = caption
        log(f"  wrote {path}")

    log("axial analysis (Section III): stability chart, limit cycle, averaging")
    cycle = axial_limit_cycle(params.eta_bar ** 2, params.gamma_bar, params.tau_n0_bar)
    save("fig04", fig4_stability_chart(points=120 if quick else 300), "Fig. 4: axial stability chart (22)")
    save("fig05", fig5_axial_limit_cycle(params), "Fig. 5: axial stick-slip limit cycle")
    gamma_bars = (params.gamma_bar,) if quick else (params.gamma_bar, 0.2, 0.4)
    save("fig06", fig6_averaged_contact(params.eta_bar ** 2, gamma_bars), "Fig. 6: averaged contact (24)")

    log("averaged torsional model (Section IV) and its open-loop spectrum")
    model = torsional_design_model(params)
    spectrum = characteristic_roots(model.system, count=6)
    rigid = spectrum.roots[np.argmin(np.abs(spectrum.roots))]
    save("fig07", fig7_averaged_torques(params), "Fig. 7: averaged torque-on-bit")
    log(f"  A = {model.A:.5f}, tau_n^crit = {model.tau_crit:.5f}, c = {model.c:.5f}, "
        f"alpha(F = 0) = {spectrum.abscissa:.5f} (paper {PAPER_VALUES['alpha_open_loop']})")

    log("full model, open loop from the Fig. 3 initial conditions")
    horizon = 40.0 if quick else 100.0
    open_run = simulate(params, t_end=horizon, controller=open_loop(model),
                        initial=fig3_initial_conditions(params, model))
    save("fig03", velocity_figure(open_run, "Fig. 3: open loop (R - R0 = R_ff)"), "Fig. 3: open loop, full model")
    events = open_run.events[0]
    fig3 = {
        "status": open_run.status[0],
        "t_end": horizon,
        "first_torsional_stick": float(events.torsional_stick[0, 0]) if len(events.torsional_stick) else None,
        "torsional_stick_phases": int(len(events.torsional_stick)),
        "axial_stick_phases": int(len(events.axial_stick)),
        "max_bit_speed": float(np.nanmax(open_run.phi_dot) + params.omega0),
        "min_depth_of_cut": float(np.nanmin(open_run.depth_of_cut)),
        "torsional_stick_fraction_last_quarter": float(open_run.torsional_stick_fraction()),
    }
    log(f"  first torsional stick at {fig3['first_torsional_stick']}, max bit speed {fig3['max_bit_speed']:.3f}, "
        f"stick fraction over the last quarter {fig3['torsional_stick_fraction_last_quarter']:.3f}")

    summary = {
        "parameters": params.as_dict(),
        "parameters_note": "besselink2016(): a reconstruction of the paper's lost Table I",
        "alpha_open_loop": _pair(spectrum.abscissa, PAPER_VALUES["alpha_open_loop"]),
        "axial_period": _pair(cycle.period, PAPER_VALUES["axial_period"]),
        "A": _pair(model.A),
        "tau_n_crit": _pair({"slow": model.tau_crit, "fast": model.tau_crit * params.sqrt_npsi}),
        "c": _pair(model.c, None),
        "open_loop_roots": _complex_list(spectrum.roots),
        "rigid_body_root": [float(rigid.real), float(rigid.imag)],
        "feedforward_torque": model.feedforward,
        "scenarios": {"fig3": fig3},
        "quick": bool(quick),
        "figures": figures,
        "skipped": dict(_SKIPPED),
        "wall_time_s": time.perf_counter() - started,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "report.md").write_text(_report(summary))
    log(f"wrote {out / 'summary.json'} and {out / 'report.md'}")
    for step, why in _SKIPPED.items():
        log(f"skipped: {step} ({why})")
    return summary


def _report(summary: dict) -> str:
    lines = ["# stickslip-ctrl reproduce", "",
             "Default parameters: `besselink2016()`, a reconstruction of the paper's lost Table I.", "",
             "| quantity | computed | paper |", "|---|---|---|"]
    for key in ("alpha_open_loop", "axial_period", "A", "tau_n_crit", "c"):
        entry = summary[key]
        computed = entry["computed"]
        if isinstance(computed, dict):
            text = ", ".join(f"{k} {v:.6g}" for k, v in computed.items())
        else:
            text = f"{computed:.6g}"
        paper = "" if entry["paper"] is None else entry["paper"]
        lines.append(f"| `{key}` | {text} | {paper} |")
    lines.append("")
    for name, caption in summary["figures"].items():
        lines += [f"## {caption}", "", f"![{caption}]({name}.png)", ""]
    if summary["skipped"]:
        lines += ["## Not run by this version", ""] + [f"- {step}: {why}" for step, why in summary["skipped"].items()]
    return "\n".join(lines) + "\n"
