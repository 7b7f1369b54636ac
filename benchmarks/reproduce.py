"""Benchmark: wall time of `stickslip-ctrl reproduce` (targets: full <= 30 s warm, --quick <= 2 min).

Run: python benchmarks/reproduce.py
"""

import subprocess
import sys
import tempfile
import time


def run(args):
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        result = subprocess.run(
            [sys.executable, "-m", "stickslip_ctrl.jobs.cli", "reproduce", "--out", out, *args],
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - start
    if result.returncode != 0:
        raise SystemExit(f"reproduce {' '.join(args)} failed:\n{result.stderr}")
    return wall


def main():
    quick = run(["--quick"])
    print(f"stickslip-ctrl reproduce --quick: {quick:.1f} s [<= 120 s]")
    full = run([])
    print(f"stickslip-ctrl reproduce:         {full:.1f} s [<= 30 s, warm: the kernels compiled by the --quick run]")


if __name__ == "__main__":
    main()
