"""Benchmark: worst-case (robust) designs over the benchmark box, judged on the 20 x 20 grid.

Run: python benchmarks/robust.py [--points 20] [--workers 2]

The box: omega0 in [3, 9], v0 in [0.5, 1.5] x nominal. Prints the time of each robust design
(target <= 60 s), its nominal and worst abscissa over its own check grid, and then, on the
acceptance grid (``--points`` per axis, each point with its own averaged model), for the nominal
and the robust designs: the share of linearly stable points, the worst linear abscissa and where,
and the share where the full model ends without stick-slip (the verdict window of
:mod:`stickslip_ctrl.verdict`). Targets: the robust state feedback stable at 100 % with a worst
abscissa <= -1.0 and stick-slip eliminated at 100 %; the robust output feedback likewise on the
coupled loop.
"""

import argparse
import time

import numpy as np

from stickslip_ctrl import besselink2016
from stickslip_ctrl.robustness import sweep
from stickslip_ctrl.synthesis import design_output_feedback, design_state_feedback


def timed(label, function):
    start = time.perf_counter()
    design = function()
    seconds = time.perf_counter() - start
    report = design.robustness
    extra = ""
    if report is not None:
        extra = (
            f"; nominal {report.nominal_abscissa:.4f}, worst over its {report.check_points}-point check grid "
            f"{report.check_worst_abscissa:.4f} at {report.check_worst_point}, {report.rounds} round(s), "
            f"converged {report.converged} ({report.message})"
        )
    certificate = getattr(design, "certificate", None)
    if certificate is not None:
        extra += (
            f"; certificate verified {certificate.verify()}, gain bound {certificate.objective:.0f}, "
            f"certified c in [{design.certified_c[0]:.4f}, {design.certified_c[1]:.4f}]"
        )
    print(f"{label}: {seconds:.1f} s, ||gain|| {np.linalg.norm(getattr(design, 'G', design.F)):.0f}{extra}", flush=True)
    return design


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    params = besselink2016()
    box = {"omega0": (3.0, 9.0), "v0": (0.5 * params.v0, 1.5 * params.v0)}

    designs = {
        "nominal spectral F": timed("nominal spectral F", lambda: design_state_feedback(params, "spectral")),
        "robust F (||F|| <= 3418)": timed(
            "robust F, default bound", lambda: design_state_feedback(params, "spectral", uncertainty=box)
        ),
        "robust F (||F|| <= 1e4)": timed(
            "robust F, bound 1e4", lambda: design_state_feedback(params, "spectral", uncertainty=box, gain_limit=1e4)
        ),
    }
    designs["nominal LMI (c +-1 %)"] = timed("nominal LMI", lambda: design_state_feedback(params, "lmi"))
    designs["polytopic LMI"] = timed(
        "polytopic LMI over the box's (c, rho)", lambda: design_state_feedback(params, "lmi", uncertainty=box)
    )
    designs["nominal output"] = timed(
        "nominal output feedback", lambda: design_output_feedback(params, state_feedback=designs["nominal spectral F"])
    )
    robust_F = designs["robust F (||F|| <= 1e4)"]
    designs["robust output (||G|| <= 352)"] = timed(
        "robust output feedback (that F, default G bound)",
        lambda: design_output_feedback(params, state_feedback=robust_F, uncertainty=box),
    )
    designs["robust output (||G|| <= 2000)"] = timed(
        "robust output feedback (that F, G bound 2000)",
        lambda: design_output_feedback(params, state_feedback=robust_F, uncertainty=box, gain_limit=2000.0),
    )

    # at the default observer bound the coupled loops are barely stable (transient 5/|alpha| > 100):
    # its verdict window would need t_end >= 150, so it is reported above and not swept
    weak = designs.pop("robust output (||G|| <= 352)")
    print(f"not swept: robust output at the default G bound (nominal abscissa {weak.robustness.nominal_abscissa:.4f})")
    grid = {"omega0": np.linspace(3.0, 9.0, args.points), "v0": np.linspace(0.5, 1.5, args.points) * params.v0}
    start = time.perf_counter()
    result = sweep(designs, params=params, grid=grid, workers=args.workers, progress=False)
    print(
        f"acceptance grid {args.points} x {args.points}: swept in {time.perf_counter() - start:.0f} s "
        f"(verdict window {result.window})"
    )
    table = result.table
    for name in designs:
        rows = table[table.design == name]
        worst = rows.loc[rows.linear_abscissa.idxmax()]
        stable = float(np.mean(rows.linear_abscissa < 0)) * 100
        eliminated = float(np.mean(rows.stick_slip_eliminated.astype(bool))) * 100
        print(
            f"  {name:26s} linearly stable {stable:5.1f} %, worst abscissa {worst.linear_abscissa:+.4f} at "
            f"(omega0 {worst.omega0:.2f}, v0 {worst.v0 / params.v0:.2f} x); "
            f"stick-slip eliminated {eliminated:5.1f} %"
        )


if __name__ == "__main__":
    main()
