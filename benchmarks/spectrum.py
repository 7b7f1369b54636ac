"""Benchmark: spectral_abscissa on the 4-state torsional design model (issue target <= 2 ms/call).

Run: python benchmarks/spectrum.py
"""

import math
import statistics
import time

import numpy as np

from stickslip_ctrl import besselink2016
from stickslip_ctrl.analysis import design_model_from_coefficients, torsional_design_model
from stickslip_ctrl.dde import characteristic_roots, spectral_abscissa, state_feedback_abscissa


def median_ms(function, repeats=7, inner=200):
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(inner):
            function()
        samples.append((time.perf_counter() - start) / inner * 1e3)
    return statistics.median(samples)


def main():
    model = design_model_from_coefficients(-2.625, 10.0, 2 * math.pi / 24)
    paper_gain = -1e3 * np.array([[2.9832, 1.5919, 0.4945, 0.0720]])  # the printed signs reproduce it as R_fb = -F_opt x
    # a spectral optimum at ||F|| <= 3418 (seed 0 of design_state_feedback on besselink2016(), whose
    # averaged c = -2.6236): two nearly coincident rightmost pairs, where Newton converges only linearly
    averaged = torsional_design_model(besselink2016()).system
    clustered_gain = np.array([[-1407.04128116, -2952.88385564, -962.48334066, -161.82986131]])
    cases = {
        "open loop (F = 0)": model,
        "closed loop, F = -F_opt of (50)": model.with_state_feedback(paper_gain),
        "clustered optimum (default params)": averaged.with_state_feedback(clustered_gain),
    }
    print("spectral_abscissa at tol = 1e-10 (target <= 2 ms per call)")
    for name, sys in cases.items():
        roots = characteristic_roots(sys, count=1)
        ms = median_ms(lambda: spectral_abscissa(sys))
        print(f"  {name:34s} alpha = {roots.abscissa:+.10f}  nodes N = {roots.nodes:3d}  "
              f"residual = {roots.residuals[0]:.1e}  median {ms:.3f} ms/call")
    for name, sys, gain in (("F = -F_opt", model, paper_gain), ("the clustered optimum", averaged, clustered_gain)):
        ms = median_ms(lambda: state_feedback_abscissa(sys, gain, complete=False))
        print(f"  {'abscissa + gradient, ' + name:34s} median {ms:.3f} ms/call (complete=False, the optimisers' path)")


if __name__ == "__main__":
    main()
