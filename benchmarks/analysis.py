"""Benchmark: the analysis of Sections III-IV (issue targets in brackets).

Run: python benchmarks/analysis.py
"""

import time

from stickslip_ctrl import besselink2016
from stickslip_ctrl.analysis import averaged_coefficients, axial_limit_cycle, torsional_design_model
from stickslip_ctrl.analysis.figures import fig4_stability_chart
from stickslip_ctrl.dde import spectral_abscissa


def main():
    params = besselink2016()
    start = time.perf_counter()
    coefficients = averaged_coefficients(params)
    cold = time.perf_counter() - start
    repeats = 10000
    start = time.perf_counter()
    for _ in range(repeats):
        averaged_coefficients(params)
    warm_ms = (time.perf_counter() - start) / repeats * 1e3
    model = torsional_design_model(params)
    print(f"averaged_coefficients, cold: {cold:.2f} s [<= 30 s]   "
          f"A = {coefficients.A:.5f}, taub_crit = {coefficients.tau_bar_crit:.5f}, "
          f"fit zero = {coefficients.fit_zero:.5f} ({len(coefficients.delays)} limit cycles)")
    print(f"averaged_coefficients, cached: {warm_ms:.4f} ms [<= 1 ms]")
    print(f"design model: c = {model.c:.5f} (the reconstruction's target: -2.625), "
          f"alpha(F = 0) = {spectral_abscissa(model.system):.5f} (paper 0.2814)")

    start = time.perf_counter()
    cycle = axial_limit_cycle(0.1, 0.05, 10.0)
    print(f"axial limit cycle (Fig. 5): period {cycle.period:.6f} (paper 11.95), "
          f"{cycle.cycles} cycles simulated, {time.perf_counter() - start:.2f} s")

    start = time.perf_counter()
    fig4_stability_chart()
    print(f"Fig. 4 stability chart, 4 dampings: {time.perf_counter() - start:.2f} s [<= 10 s]")


if __name__ == "__main__":
    main()
