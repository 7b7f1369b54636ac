"""Benchmark: spectral_abscissa on the 4-state torsional design model (issue target <= 2 ms/call).

Run: python benchmarks/spectrum.py
"""

import math
import statistics
import time

import numpy as np

from stickslip_ctrl.analysis import design_model_from_coefficients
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
    paper_gain = -1e3 * np.array([[2.9832, 1.5919, 0.4945, 0.0720]])  # R_fb = -F_opt x (conventions.md)
    cases = {
        "open loop (F = 0)": model,
        "closed loop, F = -F_opt of (50)": model.with_state_feedback(paper_gain),
    }
    print("spectral_abscissa at tol = 1e-10 (target <= 2 ms per call)")
    for name, sys in cases.items():
        roots = characteristic_roots(sys, count=1)
        ms = median_ms(lambda: spectral_abscissa(sys))
        print(f"  {name:34s} alpha = {roots.abscissa:+.10f}  nodes N = {roots.nodes:3d}  "
              f"residual = {roots.residuals[0]:.1e}  median {ms:.3f} ms/call")
    ms = median_ms(lambda: state_feedback_abscissa(model, paper_gain))
    print(f"  {'abscissa + gradient in F, F = -F_opt':34s} median {ms:.3f} ms/call")


if __name__ == "__main__":
    main()
