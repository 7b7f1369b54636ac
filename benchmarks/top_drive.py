"""The top-drive frontier of every law: what torque capacity does each controller need?

Prints, for the industrial baselines and the paper's designs on the default parameters, the
fraction of the benchmark box (``omega0`` in [3, 9], ``v0`` in [0.5, 1.5] x nominal) where
stick-slip ends from the Fig. 3 state and where it stays away from the averaged equilibrium, for
top drives of 1.5, 2, 3, 5 and 10 ``R0`` and unlimited, with the example rig's rate limit (scaled);
how the failing points fail; the top-drive design (one gain, and scheduled on the operating
point over a 3 x 3 grid of nodes) and its wall time; the static output feedback on the three
surface measurements tuned by ``design_fixed_order``; and the saturation-aware Theorem 1 (its
certified share of the Fig. 3 state printed).

    python benchmarks/top_drive.py              # the 20 x 20 grid of the acceptance
    python benchmarks/top_drive.py --points 7   # a 7 x 7 grid
    python benchmarks/top_drive.py --starts fig3 --capacities 2,5 \
        --only "top-drive design (5 R0);top-drive design, scheduled (5 R0);Z-Torque;soft torque"
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    from stickslip_ctrl import besselink2016
    from stickslip_ctrl.frontier import _default_laws, top_drive_frontier
    from stickslip_ctrl.rig import example_rig
    from stickslip_ctrl.robustness import benchmark_box
    from stickslip_ctrl.verdict import VERDICT_REASONS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=20, help="grid points per axis (default 20)")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument(
        "--stuck-bit", choices=("settling", "held"), default="settling", help="the stuck-bit rule of every run"
    )
    parser.add_argument("--capacities", default=None, help="comma-separated capacities in R0 (default 1.5-10 and inf)")
    parser.add_argument("--starts", default="fig3,nominal", help="comma-separated starts (default fig3,nominal)")
    parser.add_argument("--only", default=None, help="semicolon-separated law names to run (default every law)")
    args = parser.parse_args()
    options = {"starts": tuple(s.strip() for s in args.starts.split(","))}
    if args.capacities:
        try:
            options["capacities"] = tuple(float(c) for c in args.capacities.split(","))
        except ValueError:
            parser.error(f"--capacities must be comma-separated numbers, got {args.capacities!r}")
    params = besselink2016()
    rate = example_rig().top_drive.rate_limit
    box = benchmark_box(params)
    grid = {"omega0": np.linspace(*box["omega0"], args.points), "v0": np.linspace(*box["v0"], args.points)}
    from stickslip_ctrl.simulate import TopDrive

    started = time.perf_counter()
    drive = TopDrive.with_capacity(params, 5.0, rate_limit=rate)
    makers = {
        "top-drive design (5 R0)": lambda: _top_drive_design(params, drive, args),
        "top-drive design, scheduled (5 R0)": lambda: _top_drive_design(params, drive, args, schedule=3),
        "static output feedback on angle, speed, torque": lambda: _surface_law(params),
        "saturation-aware Theorem 1 (5 R0)": lambda: _saturated_design(params, drive),
    }
    laws = _default_laws(params)
    names = [*laws, *makers]
    wanted = names if not args.only else [name.strip() for name in args.only.split(";")]
    unknown = [name for name in wanted if name not in names]
    if unknown:
        parser.error(f"--only: unknown law(s) {unknown}; the laws are {names}")
    laws = {name: laws[name] if name in laws else makers[name]() for name in wanted}  # a design only if wanted
    frontier = top_drive_frontier(
        params,
        laws,
        grid=grid,
        rate_limit=rate,
        workers=args.workers,
        progress=True,
        stuck_bit=args.stuck_bit,
        **options,
    )
    seconds = time.perf_counter() - started
    print(
        f"top-drive frontier on a {args.points} x {args.points} grid, rate limit {rate:.4g} (scaled), "
        f"stuck bit {args.stuck_bit!r}, "
        f"{seconds:.0f} s wall"
    )
    print("\n".join(frontier.markdown()))
    failing = frontier.table[frontier.table.eliminated < 1.0]
    print("how the failing points fail (counts):")
    columns = ["law", "start", "capacity", *[r for r in VERDICT_REASONS if failing[r].any()], "stalls_beyond_capacity"]
    print(failing[columns].to_string(index=False))


def _top_drive_design(params, drive, args, schedule=None):
    """``design_for_top_drive`` at 5 ``R0`` (one gain, or scheduled on a 3 x 3 grid), its candidates printed."""
    from stickslip_ctrl.top_drive_design import design_for_top_drive

    options = {} if schedule is None else {"schedule": schedule, "gain_limits": (100.0, 300.0)}
    designed = design_for_top_drive(params, drive, workers=args.workers, stuck_bit=args.stuck_bit, **options)
    print(
        f"design_for_top_drive{'' if schedule is None else f' (schedule={schedule})'}: {designed.seconds:.1f} s "
        f"wall, gain bound {designed.gain_limit:g}, {designed.eliminated:.0%} of its 3 x 3 grid, worst linear "
        f"abscissa over the box {designed.worst_abscissa:+.3f}"
    )
    print(designed.candidates.drop(columns="note").to_string(index=False))
    return designed.design


def _saturated_design(params, drive):
    """Route (b): Theorem 1 with the generalized sector condition for the drive's torque range,
    its certified domain maximised along the Fig. 3 state; its certificate printed."""
    from stickslip_ctrl.saturated_design import design_saturated_theorem1

    design = design_saturated_theorem1(params, drive)
    print(
        f"saturation-aware Theorem 1: {design.seconds:.2f} s, certifies {design.fraction:.4f} x the Fig. 3 state "
        f"under u0 = {design.saturation_level:.4g} (scaled); the Fig. 3 state needs u0 = "
        f"{design.torque_to_certify / params.nominal_torque:.1f} R0; gain {design.F.round(1)}"
    )
    return design


def _surface_law(params):
    """Route (a): the static law on the three surface measurements with the best abscissa under
    ``||theta|| <= 20`` (the structure rigs run; ``design_fixed_order`` on ``surface_plant``)."""
    from stickslip_ctrl.analysis import torsional_design_model
    from stickslip_ctrl.synthesis import design_fixed_order
    from stickslip_ctrl.synthesis.surface import surface_plant

    model = torsional_design_model(params)
    design = design_fixed_order(surface_plant(model, ("angle", "speed", "torque")), 0, seed=0, gain_limit=20.0)
    print(f"static output feedback on angle, speed, torque: alpha {design.alpha:+.4f}, gains {design.params}")
    return design.law(model)


if __name__ == "__main__":
    main()
