"""Benchmark: LMI, spectral and output-feedback designs and the open loop over a 20 x 20
operating-point grid (omega0, v0), default backend (target: <= 15 minutes on 2 cores).

Run: python benchmarks/robustness.py [--size N]
"""

import argparse
import time

import numpy as np

from stickslip_ctrl import besselink2016, design_output_feedback, design_state_feedback
from stickslip_ctrl.robustness import sweep


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", type=int, default=20, help="grid points per axis (default 20)")
    size = parser.parse_args().size
    params = besselink2016()
    start = time.perf_counter()
    lmi = design_state_feedback(params, "lmi")
    output = design_output_feedback(params)
    designs = {"open": None, "lmi": lmi, "spectral": output.state_feedback, "output": output}
    design_time = time.perf_counter() - start
    grid = {"omega0": np.linspace(3.0, 9.0, size), "v0": np.linspace(0.5, 1.5, size) * params.v0}
    start = time.perf_counter()
    result = sweep(designs, params=params, grid=grid, t_end=60.0, progress=False)
    wall = time.perf_counter() - start
    print(f"designs: {design_time:.1f} s; sweep of {size}x{size} operating points x {len(designs)} designs "
          f"({len(result.table)} full-model runs, t_end = 60): {wall:.1f} s [<= 900 s]")
    print(result.robustness().to_string())


if __name__ == "__main__":
    main()
