"""Benchmark: the law as the rig runs it, sampled, late, lagged and noisy (issue targets in brackets).

The drive: the example rig's time scale, 100 Hz, 20 ms latency, a 5 ms torque lag, an encoder of
6,000 counts per turn (the angle read in whole steps) and sensor noise of 1e-3 rad on the top-drive
angle, 0.5 rpm on its speed and 0.5 kN m on the string torque. The levels are assumed, not measured
on a rig: an encoder of some 6,000 counts per turn, a speed read to half an rpm, and 1 % of a
50 kN m drive's rated torque for a torque estimated from the motor current.

(a) cost: one Fig. 3 trajectory under the paper's spectral state feedback, tau in [0, 100],
    continuous and under the drive, timed in turn, best of 7                      [<= 1.5 x]
(b) latency margins (``drive_loop.latency_margin``, the loop's measurement delay beyond the
    drive's ``latency + h / 2``) of the paper's designs and the stable baselines, in ms, and the
    limit checked by simulation: the averaged model near its equilibrium under a fine drive
    (h = 0.002) at 95 % and 105 % of the spectral limit decays and grows     [within 5 %]
(c) with ``--points N``: the recommended design (``design_for_top_drive`` scheduled on a 3 x 3
    grid, 5 R0 and the rig's rate limit) on the N x N benchmark box from the Fig. 3 state,
    continuous and under the drive: the share of the points where it ends stick-slip in
    continuous time at which it still does, and the nominal point          [>= 90 %, nominal]

Run: python benchmarks/drive_timing.py [--points 20] [--workers 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

#: the drive of the acceptance, in SI
PERIOD_S, LATENCY_S, LAG_S = 0.01, 0.02, 0.005
NOISE_SI = (1e-3, 0.5, 0.5)  # rad, rpm, kN m
ENCODER_COUNTS = 6000  # per revolution: the angle read in steps of 1.05e-3 rad


def rig_drive(capacity=None):
    """The acceptance's drive on the default parameters with the example rig's scales."""
    from stickslip_ctrl import besselink2016
    from stickslip_ctrl.rig import example_rig
    from stickslip_ctrl.simulate import TopDrive

    rig = example_rig()
    timing = TopDrive.from_si(
        rig.physical,
        sample_period=PERIOD_S,
        latency=LATENCY_S,
        torque_lag=LAG_S,
        noise=NOISE_SI,
        noise_seed=1,
        encoder_counts=ENCODER_COUNTS,
    )
    if capacity is None:
        return timing, rig
    limits = TopDrive.with_capacity(besselink2016(), capacity, rate_limit=rig.top_drive.rate_limit)
    return (
        TopDrive(
            limits.torque_range,
            limits.rate_limit,
            sample_period=timing.sample_period,
            latency=timing.latency,
            torque_lag=timing.torque_lag,
            noise=timing.noise,
            noise_seed=1,
            encoder_resolution=timing.encoder_resolution,
        ),
        rig,
    )


def cost(params, model) -> None:
    from stickslip_ctrl.simulate import StateFeedback, simulate
    from stickslip_ctrl.synthesis import paper_gains

    law = StateFeedback(F=paper_gains()["F_spectral"], feedforward=model.feedforward, twist_offset=model.twist_offset)
    drive, _ = rig_drive()
    runs = {
        "continuous": lambda: simulate(params, controller=law, t_end=100.0),
        "drive": lambda: simulate(params, controller=law, t_end=100.0, top_drive=drive),
    }
    for run in runs.values():
        run()  # compile
    walls = {name: [] for name in runs}
    for _ in range(7):
        for name, run in runs.items():
            started = time.perf_counter()
            result = run()
            walls[name].append(time.perf_counter() - started)
            steps = result.steps
    best = {name: min(w) for name, w in walls.items()}
    print(
        "(a) Fig. 3 under the paper's spectral state feedback, tau in [0, 100]: "
        f"continuous {1e3 * best['continuous']:.1f} ms, "
        f"under the drive ({drive.name}) {1e3 * best['drive']:.1f} ms: ratio "
        f"{best['drive'] / best['continuous']:.2f} [<= 1.5]; {steps} steps under the drive"
    )


def margins(params, model) -> None:
    from stickslip_ctrl.baselines import industrial_baselines
    from stickslip_ctrl.drive_loop import latency_margin
    from stickslip_ctrl.jobs.compare import default_designs

    drive, rig = rig_drive()
    t_star_ms = rig.physical.time_scale * 1e3
    laws = {name: b.law(model) for name, b in industrial_baselines(model).items()}
    laws.update({name: d.law(model) for name, d in default_designs(params, robust=False).items()})
    print(f"(b) latency margins (t* = {t_star_ms:.1f} ms): continuous loop / beyond the drive's {drive.name}")
    for name, law in laws.items():
        own, timed = latency_margin(model, law), latency_margin(model, law, drive)
        if not own.abscissa < 0:
            print(f"    {name}: loop not stable (abscissa {own.abscissa:+.4f})")
            continue
        print(
            f"    {name}: {own.margin * t_star_ms:.3g} ms / {max(timed.margin, 0.0) * t_star_ms:.3g} ms"
            + ("" if timed.abscissa < 0 else f" (unstable under the drive: abscissa {timed.abscissa:+.3f})")
            + _simulated_limit(params, model, law)
        )


#: the fine drive of the simulated latency limit (scaled period)
FINE_PERIOD = 0.002


def _simulated_limit(params, model, law) -> str:
    """The averaged model (30)-(31) near its equilibrium under a fine drive at 95 % and 105 % of the
    spectral limit (the margin less the hold's h / 2): does the oscillation decay, and at what rate
    against the delayed loop's abscissa?"""
    import dataclasses

    from stickslip_ctrl.drive_loop import drive_loop, latency_margin
    from stickslip_ctrl.simulate import TopDrive, simulate
    from stickslip_ctrl.simulate.initial import nominal_initial_conditions
    from stickslip_ctrl.verdict import neutral_free_abscissa

    margin = latency_margin(model, law, TopDrive(sample_period=FINE_PERIOD)).margin
    if not 20 * FINE_PERIOD < margin < 0.5:
        return "; simulated limit: not checked (margin outside 0.04-0.5 scaled)"
    start = dataclasses.replace(nominal_initial_conditions(params, model), phi_dot0=-0.01)
    verdicts = []
    for fraction in (0.95, 1.05):
        drive = TopDrive(sample_period=FINE_PERIOD, latency=round(fraction * margin / FINE_PERIOD) * FINE_PERIOD)
        run = simulate(params, controller=law, initial=start, dynamics="averaged", t_end=60.0, top_drive=drive)
        predicted = neutral_free_abscissa(drive_loop(model, law, drive)).abscissa
        if run.status != "ok":
            verdicts.append(f"{fraction:.0%}: grows until the bit stops (abscissa {predicted:+.3f})")
            continue
        speed = np.abs(run.phi_dot)
        early, late = (speed[(run.t > a) & (run.t < a + 10)].max() for a in (10.0, 50.0))
        verdicts.append(f"{fraction:.0%}: rate {np.log(late / early) / 40:+.3f} (abscissa {predicted:+.3f})")
    return "; simulated at " + ", ".join(verdicts)


def frontier(params, points: int, workers) -> None:
    from stickslip_ctrl.robustness import benchmark_box, sweep
    from stickslip_ctrl.simulate import Scenario, TopDrive
    from stickslip_ctrl.top_drive_design import design_for_top_drive

    drive, rig = rig_drive(capacity=5.0)
    continuous = TopDrive(drive.torque_range, drive.rate_limit)
    started = time.perf_counter()
    design = design_for_top_drive(params, continuous, workers=workers, schedule=3, gain_limits=(100.0, 300.0))
    print(f"(c) design_for_top_drive (schedule=3): {time.perf_counter() - started:.0f} s, bound {design.gain_limit:g}")
    box = benchmark_box(params)
    grid = {"omega0": np.linspace(*box["omega0"], points), "v0": np.linspace(*box["v0"], points)}
    ended = {}
    for label, machine in (("continuous", continuous), ("drive", drive)):
        started = time.perf_counter()
        table = sweep(
            {"design": design.design},
            params=params,
            grid=grid,
            t_end=200.0,
            scenario=Scenario(label, top_drive=machine),
            workers=workers,
            progress=False,
        ).table
        ended[label] = table.stick_slip_eliminated.to_numpy(dtype=bool)
        seconds = time.perf_counter() - started
        print(f"    {label}: ends stick-slip at {ended[label].mean():.1%} of {points} x {points} ({seconds:.0f} s)")
    kept = ended["drive"][ended["continuous"]].mean()
    print(
        f"    under the drive it still ends it at {kept:.1%} of the points where it does in continuous time [>= 90 %]"
    )
    nominal = sweep(
        {"design": design.design},
        params=params,
        grid={"omega0": [params.omega0], "v0": [params.v0]},
        t_end=200.0,
        scenario=Scenario("nominal", top_drive=drive),
        workers=1,
        progress=False,
    ).table
    verdict = "ends it" if bool(nominal.stick_slip_eliminated.iloc[0]) else f"not: {nominal.verdict_reason.iloc[0]}"
    print(f"    nominal point under the drive: {verdict}")


def main() -> None:
    from stickslip_ctrl import besselink2016
    from stickslip_ctrl.analysis import torsional_design_model

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=0, help="grid points per axis of (c) (default: skip it)")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    params = besselink2016()
    model = torsional_design_model(params)
    cost(params, model)
    margins(params, model)
    if args.points:
        frontier(params, args.points, args.workers)


if __name__ == "__main__":
    main()
