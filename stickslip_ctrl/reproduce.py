"""``stickslip-ctrl reproduce``: the paper's computations end to end, written to a folder.

What runs today: the open-loop spectral analysis of the torsional design model (34)
with the default parameters. Steps that later parts of the package will supply are
listed in the summary under ``"skipped"`` with the reason.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Callable

import numpy as np

from .analysis import design_model_from_coefficients
from .dde import characteristic_roots
from .params import besselink2016

__all__ = ["reproduce", "PAPER_VALUES"]

#: Values the paper reports (Besselink et al. 2016, Sections III-V).
PAPER_VALUES = {
    "alpha_open_loop": 0.2814,
    "alpha_state_feedback_spectral": -1.3029,
    "beta_observer": -3.2955,
    "axial_period": 11.95,
}

#: The design-model coefficient of table1.md, used until the averaging analysis computes it.
RECONSTRUCTED_C = -2.625

_NOT_YET = "not implemented in this version of stickslip-ctrl"
_SKIPPED = {
    "axial stability chart (Fig. 4), limit cycle (Fig. 5), averaging (Fig. 6), Fig. 7": _NOT_YET,
    "state-feedback designs (LMI and spectral) and the output-feedback design": _NOT_YET,
    "full-model simulations (Figs. 3, 8-12)": _NOT_YET,
}


def _complex_list(values) -> list[list[float]]:
    return [[float(z.real), float(z.imag)] for z in values]


def reproduce(out: str | Path, *, quick: bool = False, log: Callable[[str], None] = print) -> dict:
    """Run what the package can reproduce, write ``summary.json`` into ``out`` and return it."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    params = besselink2016()
    started = time.perf_counter()

    log(f"open-loop spectrum of the design model (34) at the reconstructed c = {RECONSTRUCTED_C} "
        "(table1.md; the averaging analysis that computes c is not available yet)")
    model = design_model_from_coefficients(RECONSTRUCTED_C, params.rho, params.tau_n0)
    spectrum = characteristic_roots(model, count=6)
    rigid = spectrum.roots[np.argmin(np.abs(spectrum.roots))]
    log(f"  alpha(F = 0) = {spectrum.abscissa:.6f} (paper {PAPER_VALUES['alpha_open_loop']}), "
        f"rigid-body root {abs(rigid):.1e}, {spectrum.nodes} Chebyshev nodes")

    summary = {
        "parameters": params.as_dict(),
        "parameters_note": "besselink2016(): a reconstruction of the paper's lost Table I",
        "design_model": {"c": RECONSTRUCTED_C, "c_source": "explicit value of table1.md, not computed",
                         "rho": params.rho, "tau_n0": params.tau_n0},
        "alpha_open_loop": {"computed": spectrum.abscissa, "paper": PAPER_VALUES["alpha_open_loop"]},
        "open_loop_roots": _complex_list(spectrum.roots),
        "open_loop_residuals": [float(r) for r in spectrum.residuals],
        "rigid_body_root": [float(rigid.real), float(rigid.imag)],
        "chebyshev_nodes": spectrum.nodes,
        "quick": bool(quick),
        "skipped": dict(_SKIPPED),
        "wall_time_s": time.perf_counter() - started,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    log(f"wrote {out / 'summary.json'}")
    for step, why in _SKIPPED.items():
        log(f"skipped: {step} ({why})")
    return summary
