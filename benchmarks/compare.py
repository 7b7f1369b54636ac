"""Benchmark: ``stickslip-ctrl compare`` (issue target in brackets).

(a) the whole job on 2 cores: designs, the default scenario with and without the torque range,
    the 7 x 5 robustness maps                                                   [<= 5 min]
(b) the default-scenario part alone (what ``reproduce`` adds), with the designs given
Then the comparison table itself.

Run: python benchmarks/compare.py [--quick]
"""

import argparse
import tempfile
import time

import pandas as pd

from stickslip_ctrl import besselink2016
from stickslip_ctrl.jobs.compare import compare, default_designs, write_comparison


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="the 4 x 3 map grid")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        result = write_comparison(out, quick=args.quick, workers=2, log=lambda message: None)
        whole = time.perf_counter() - started
    print(f"(a) stickslip-ctrl compare{' --quick' if args.quick else ''}: {whole:.1f} s  [<= 300 s]")
    designs = default_designs(besselink2016())
    started = time.perf_counter()
    compare(besselink2016(), designs=designs)
    print(f"(b) the default scenario alone, designs given: {time.perf_counter() - started:.1f} s")
    with pd.option_context("display.width", 250, "display.max_columns", 20):
        print(result.table.drop(columns=["kind", "window_start"]).round(4).to_string(index=False))


if __name__ == "__main__":
    main()
