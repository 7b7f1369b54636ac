"""Benchmark: the analysis of Sections III-IV (issue targets in brackets).

Run: python benchmarks/analysis.py
"""

import statistics
import sys
import time
from pathlib import Path

import numpy as np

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
    print(
        f"averaged_coefficients, cold: {cold:.2f} s [<= 30 s]   "
        f"A = {coefficients.A:.5f}, taub_crit = {coefficients.tau_bar_crit:.5f}, "
        f"fit zero = {coefficients.fit_zero:.5f} ({len(coefficients.delays)} limit cycles)"
    )
    print(f"averaged_coefficients, cached: {warm_ms:.4f} ms [<= 1 ms]")
    print(
        f"design model: c = {model.c:.5f} (the reconstruction's target: -2.625), "
        f"alpha(F = 0) = {spectral_abscissa(model.system):.5f} (paper 0.2814)"
    )

    new_pairs(params)

    start = time.perf_counter()
    cycle = axial_limit_cycle(0.1, 0.05, 10.0)
    print(
        f"axial limit cycle (Fig. 5): period {cycle.period:.6f} (paper 11.95), "
        f"{cycle.cycles} cycles simulated, {time.perf_counter() - start:.2f} s"
    )

    start = time.perf_counter()
    fig4_stability_chart()
    print(f"Fig. 4 stability chart, 4 dampings: {time.perf_counter() - start:.2f} s [<= 10 s]")


def new_pairs(params, count: int = 40):
    """Wall time of the averaging for (gamma_bar, eta_bar) pairs not seen before: +-20 % on psi, eta
    and gamma (seeded); and, on three of them, the agreement with the earlier pure-Python analysis."""
    from stickslip_ctrl.analysis.averaging import default_fit_delays, fast_time_averaged_coefficients

    rng = np.random.default_rng(2026)
    pairs = []
    for _ in range(count):
        p = params.replace(**{f: getattr(params, f) * rng.uniform(0.8, 1.2) for f in ("psi", "eta", "gamma")})
        pairs.append((p.gamma_bar, p.eta_bar))
    from stickslip_ctrl.analysis.averaging import averaged_contact

    times, best = [], []
    for g, e in pairs:
        start = time.perf_counter()
        fast_time_averaged_coefficients(g, e)  # new to the cache: the whole analysis of a new pair
        times.append((time.perf_counter() - start) * 1e3)
        delays = default_fit_delays(g, e)
        repeats = []
        for _ in range(3):  # the nine limit cycles again (uncached), for timeit's best of three
            start = time.perf_counter()
            averaged_contact(e * e, g, delays)
            repeats.append((time.perf_counter() - start) * 1e3)
        best.append(min(repeats))
    slowest = sorted(range(count), key=times.__getitem__)[-3:][::-1]
    print(
        f"averaging, new (gamma_bar, eta_bar) pair, {count} pairs (+-20 % on psi, eta, gamma), first call: median "
        f"{statistics.median(times):.1f} ms, max {max(times):.1f} ms [<= 50 ms]; slowest: "
        + ", ".join(f"#{i} {times[i]:.1f} ms (best of 3 repeats {best[i]:.1f} ms)" for i in slowest)
    )
    print(
        f"  the same pairs, best of 3 repeats of the limit cycles (noise on a shared machine only adds): median "
        f"{statistics.median(best):.1f} ms, max {max(best):.1f} ms [<= 50 ms]"
    )
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from reference_axial import reference_limit_cycle

    start = time.perf_counter()
    worst = 0.0
    for g, e in pairs[:3]:
        delays = default_fit_delays(g, e)
        reference = np.polyfit(delays, [reference_limit_cycle(e * e, g, tau, step=0.02)[1] for tau in delays], 1)[0]
        worst = max(worst, abs(fast_time_averaged_coefficients(g, e).A / reference - 1.0))
    per_pair = (time.perf_counter() - start) / 3
    print(
        f"  the earlier pure-Python analysis on 3 of them: {per_pair:.2f} s per pair; largest relative "
        f"difference in A {worst:.1e} [<= 1e-4]"
    )


if __name__ == "__main__":
    main()
