"""Benchmark: controller synthesis on the default parameters (issue targets in brackets).

Prints each design's time, abscissa, gain norm and convergence; the spread of the spectral
state feedback and of the observer over seeds 0-9 (``--seeds N`` for fewer); and the paper's
printed gains evaluated on this design model.

Run: python benchmarks/synthesis.py [--seeds N]
"""

import argparse
import time

import numpy as np

from stickslip_ctrl import besselink2016, design_output_feedback, design_state_feedback
from stickslip_ctrl.analysis import torsional_design_model
from stickslip_ctrl.dde import spectral_abscissa
from stickslip_ctrl.synthesis import DEFAULT_F_LIMIT, DEFAULT_G_LIMIT, paper_gains


def _convergence(design):
    return (
        f"converged {design.converged} (relative stationarity {design.stationarity:.1e}, "
        f"{design.evaluations} evaluations, {design.active_roots} active roots: {design.message})"
    )


def main(seeds=10):
    params = besselink2016()
    model = torsional_design_model(params)  # the averaging analysis, not timed below

    start = time.perf_counter()
    lmi = design_state_feedback(params, "lmi")
    print(
        f"LMI (Theorem 1): {time.perf_counter() - start:.2f} s [<= 1 s]; alpha* = {lmi.certificate.alpha:.4f}, "
        f"||F|| bound {lmi.certificate.objective:.1f} (||F|| = {np.linalg.norm(lmi.F):.1f}), "
        f"max eig of (37) {lmi.certificate.max_eigenvalue:.2e}, alpha(F) = {lmi.alpha:.4f}; "
        f"{_convergence(lmi)}"
    )

    alphas, betas, f_times, g_times = [], [], [], []
    for seed in range(seeds):
        start = time.perf_counter()
        sf = design_state_feedback(params, "spectral", seed=seed)
        f_times.append(time.perf_counter() - start)
        start = time.perf_counter()
        of = design_output_feedback(params, state_feedback=sf, seed=seed)
        g_times.append(time.perf_counter() - start)
        alphas.append(sf.alpha)
        betas.append(of.beta)
        print(
            f"seed {seed}: spectral F {f_times[-1]:.1f} s, alpha {sf.alpha:.4f}, "
            f"||F|| {np.linalg.norm(sf.F):.1f} (limit {DEFAULT_F_LIMIT:.1f}), {_convergence(sf)}"
        )
        print(
            f"        observer G {g_times[-1]:.1f} s, beta {of.beta:.4f}, ||G|| {np.linalg.norm(of.G):.1f} "
            f"(limit {DEFAULT_G_LIMIT:.1f}), {_convergence(of)}"
        )
    print(
        f"spectral state feedback over {seeds} seeds: alpha in [{min(alphas):.4f}, {max(alphas):.4f}], spread "
        f"{max(alphas) - min(alphas):.4f} [<= 0.02; each <= -1.93]; median time {np.median(f_times):.2f} s [<= 1.5 s]"
    )
    print(
        f"observer over {seeds} seeds: beta in [{min(betas):.4f}, {max(betas):.4f}], spread "
        f"{max(betas) - min(betas):.4f} [<= 0.02; each <= -3.5]; median time {np.median(g_times):.2f} s [<= 1.5 s]"
    )

    gains = paper_gains()
    print(f"paper's printed gains on this design model (c = {model.c:.5f}):")
    print(
        f"  -F_opt of (50): alpha = {spectral_abscissa(model.system.with_state_feedback(gains['F_spectral'])):.4f} "
        f"(paper -1.3029), ||F|| = {np.linalg.norm(gains['F_spectral']):.1f}"
    )
    print(
        f"  G_opt of (50):  beta  = {spectral_abscissa(model.system.observer_error(gains['G_spectral'])):.4f} "
        f"(paper -3.2955; sensitive to the 4th digit of c), ||G|| = {np.linalg.norm(gains['G_spectral']):.1f}"
    )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=10, help="seeds of the spread study (default 10)")
    main(parser.parse_args().seeds)
