"""Benchmark: characteristic roots (issue "Characteristic roots for any LinearDDE").

Run: python benchmarks/spectrum.py [--systems N] [--seed S]

Prints, for the issue's targets:
  (a) random systems (seeded): 2-10 states, 1-3 delays in (0, 2], N(0, 1) entries; per system the
      leftmost real_min in [-5, -0.5] (steps of 0.5) whose region holds at most 100 roots, counted by
      the argument principle; every root re-checked by numpy's SVD of Delta(s) (a second evaluation,
      independent of the compiled Newton), the number found against the count; time per call
      (target <= 50 ms for up to 5 states);
  (b) the 4-state design model: spectral_abscissa (target <= 0.2 ms) and all roots with Re s >= -25
      (target <= 0.5 ms);
  (c) the optimisers' path (complete=False) and a clustered optimum.
"""

import argparse
import dataclasses
import math
import statistics
import time

import numpy as np

from stickslip_ctrl import besselink2016
from stickslip_ctrl.analysis import design_model_from_coefficients, torsional_design_model
from stickslip_ctrl.dde import (
    LinearDDE,
    characteristic_roots,
    count_roots_right_of,
    spectral_abscissa,
    state_feedback_abscissa,
)
from stickslip_ctrl.dde.spectrum import _Prepared
from stickslip_ctrl.synthesis import paper_gains


def median_ms(function, repeats=7, inner=50):
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(inner):
            function()
        samples.append((time.perf_counter() - start) / inner * 1e3)
    return statistics.median(samples)


def random_system(rng):
    d = int(rng.integers(2, 11))
    delays = [(rng.normal(size=(d, d)), float(rng.uniform(0.0, 2.0)) or 1.0) for _ in range(rng.integers(1, 4))]
    return LinearDDE(rng.normal(size=(d, d)), delays)


def region_edge(sys, most=100):
    """The leftmost real_min in [-5, -0.5] (steps 0.5) whose region holds at most ``most`` roots."""
    prep = _Prepared(sys)
    chosen, count = None, None
    for edge in np.arange(-0.5, -5.01, -0.5):
        counted = count_roots_right_of(prep, float(edge)).count
        if counted > most:
            break
        chosen, count = float(edge), counted
    return chosen, count


def relative_sigma_min(sys, s):
    M = s * np.eye(sys.dimension) - sys.A0 - sum(Ak * np.exp(-s * tau) for Ak, tau in sys.delays)
    scale = (
        abs(s) + np.linalg.norm(sys.A0) + sum(np.linalg.norm(Ak) * math.exp(-s.real * tau) for Ak, tau in sys.delays)
    )
    return np.linalg.svd(M, compute_uv=False)[-1] / scale


@dataclasses.dataclass(frozen=True)
class SystemRow:
    dimension: int
    delays: int
    real_min: float | None  # None: even the region right of -0.5 holds more than 100 roots
    counted: int | None = None
    found: int | None = None
    windows: int | None = None
    worst_sigma: float | None = None
    ms: float | None = None


def random_systems(n_systems, seed):
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n_systems):
        sys = random_system(rng)
        edge, counted = region_edge(sys)
        if edge is None:
            rows.append(SystemRow(sys.dimension, len(sys.delays), None))
            continue
        seconds = []
        for _ in range(3):  # the machine is shared: the median of three calls
            start = time.perf_counter()
            result = characteristic_roots(sys, real_min=edge)
            seconds.append(time.perf_counter() - start)
        worst = max((relative_sigma_min(sys, s) for s in result.roots), default=0.0)
        rows.append(
            SystemRow(
                sys.dimension,
                len(sys.delays),
                edge,
                counted,
                int(result.multiplicities.sum()),
                result.frequency_windows,
                worst,
                statistics.median(seconds) * 1e3,
            )
        )
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", type=int, default=40)
    parser.add_argument("--seed", type=int, default=20261216)
    args = parser.parse_args()

    print(f"(a) {args.systems} random systems (seed {args.seed}), all roots with Re s >= real_min, complete=True")
    rows = random_systems(args.systems, args.seed)
    print("    d  K  real_min  counted  found  windows  max rel. sigma_min  ms/call")
    for row in rows:
        if row.real_min is None:
            print(f"  {row.dimension:3d} {row.delays:2d}  (more than 100 roots right of -0.5: skipped)")
            continue
        print(
            f"  {row.dimension:3d} {row.delays:2d}  {row.real_min:8.1f}  {row.counted:7d}  {row.found:5d}  "
            f"{row.windows:7d}  {row.worst_sigma:18.1e}  {row.ms:7.1f}"
        )
    done = [row for row in rows if row.real_min is not None]
    small = [row.ms for row in done if row.dimension <= 5]
    large = [row.ms for row in done if row.dimension > 5]
    print(
        f"  every system found its counted roots: {all(row.counted == row.found for row in done)}; "
        f"largest relative sigma_min {max(row.worst_sigma for row in done):.1e}"
    )
    print(
        f"  up to 5 states: max {max(small):.1f} ms, median {statistics.median(small):.1f} ms per call "
        f"(target <= 50 ms); 6-10 states: max {max(large):.1f} ms"
    )

    model = design_model_from_coefficients(-2.625, 10.0, 2 * math.pi / 24)
    paper_gain = paper_gains()["F_spectral"]  # -F_opt of (50), the package's convention R_fb = +F x
    print("(b) the 4-state design model (c = -2.625, the reconstruction)")
    for name, sys in (("open loop (F = 0)", model), ("F = -F_opt of (50)", model.with_state_feedback(paper_gain))):
        roots = characteristic_roots(sys, count=1)
        print(
            f"  spectral_abscissa, {name:20s} alpha = {roots.abscissa:+.10f}  N = {roots.nodes:3d}  "
            f"certified: {roots.count_certificate.count} roots right of {roots.count_certificate.real_min:.4f}  "
            f"median {median_ms(lambda sys=sys: spectral_abscissa(sys), inner=200):.3f} ms/call "
            "(target <= 0.2 ms)"
        )
    left = characteristic_roots(model, real_min=-25.0)
    print(
        f"  all roots with Re s >= -25: {left.roots.size} roots, N = {left.nodes}, "
        f"median {median_ms(lambda: characteristic_roots(model, real_min=-25.0)):.2f} ms/call (target <= 0.5 ms)"
    )

    averaged = torsional_design_model(besselink2016()).system
    clustered_gain = np.array([[-1407.04128116, -2952.88385564, -962.48334066, -161.82986131]])
    clustered = averaged.with_state_feedback(clustered_gain)
    print("(c) a clustered optimum (two nearly coincident rightmost pairs) and the optimisers' path")
    print(
        f"  spectral_abscissa, clustered optimum          median "
        f"{median_ms(lambda: spectral_abscissa(clustered), inner=200):.3f} ms/call"
    )
    for name, sys, gain in (("F = -F_opt", model, paper_gain), ("the clustered optimum", averaged, clustered_gain)):
        ms = median_ms(lambda sys=sys, gain=gain: state_feedback_abscissa(sys, gain, complete=False), inner=200)
        print(f"  abscissa + gradient, {name:24s} median {ms:.3f} ms/call (complete=False)")


if __name__ == "__main__":
    main()
