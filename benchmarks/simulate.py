"""Benchmark: the full-model simulator (issue targets in brackets).

(a) one open-loop Fig. 3 trajectory, tau in [0, 100], best of 5              [<= 0.05 s]
(b) 1,000 trajectories, parameters varied +-20 %, tau in [0, 100]             [<= 15 s on 2 cores]
(c) the smooth averaged torsional case (30)-(31) against jitcdde at the same accuracy: one
    trajectory [>= 2x faster], and the throughput ratio of our batch to jitcdde    [>= 10x]
    (jitcdde compiled once, each of its runs from a fresh integrator; ours and its timed in turn,
    the best of each, and jitcdde's best over all its runs in both ratios)
(d) what the default step costs in accuracy, against a run at a 4x smaller step: the open-loop
    cycle period and peak bit speed [<= 1e-3 relative], the axial limit-cycle period [<= 1e-6]
    (printed between (a) and (b))
(e) the release rule: stick phases per torsional cycle, and events and cycle at event_tol 1e-13 vs 1e-10;
    the same cycle under stuck_bit="held" (its stops are clusters of re-sticks)
(f) 1,000 trajectories on the example rig's 10-element string (parameters +-20 %, tau in [0, 100],
    the rig's open loop) beside the same batch on its one-element string, in turn  [<= 60 s on 2 cores]

Run: python benchmarks/simulate.py [--quick]   (jitcdde comes with the `bench` extra)
"""

import argparse
import math
import os
import sys
import tempfile
import time
import warnings

import numpy as np

from stickslip_ctrl import besselink2016
from stickslip_ctrl.analysis import torsional_design_model
from stickslip_ctrl.simulate import (
    RIG_SPEED_GAIN,
    InitialConditions,
    OpenLoop,
    fig3_initial_conditions,
    open_loop,
    simulate,
)

VARIED = ("psi", "eta", "gamma", "lam", "beta", "rho", "omega0", "v0")


def varied_parameters(base, count, spread=0.2, seed=1):
    rng = np.random.default_rng(seed)
    return [
        base.replace(**{f: getattr(base, f) * (1 + spread * rng.uniform(-1, 1)) for f in VARIED}) for _ in range(count)
    ]


#: the bit-speed perturbation of the smooth averaged-model start, for our solver and jitcdde alike
SMOOTH_SPEED = -0.2


def smooth_initial(params, offset, speed=SMOOTH_SPEED):
    """A history at constant bit-speed perturbation (no derivative jump at t = 0)."""
    t = np.linspace(-4 * params.tau_n0, 0.0, 65)
    return InitialConditions(
        history_t=t,
        u=np.zeros_like(t),
        u_dot=np.zeros_like(t),
        phi=offset + speed * t,
        phi_dot=np.full_like(t, speed),
        u_dot0=0.0,
        phi_dot0=speed,
    )


class CompiledJitcdde:
    """A jitcdde right-hand side compiled once, integrated from fresh integrators (each run the same
    work from the same start, so repeated timings compare like with like); use as a context manager."""

    def __init__(self, f, max_delay):
        from jitcdde import jitcdde

        self.n, self.max_delay = len(f), max_delay
        self._folder = tempfile.TemporaryDirectory()
        dde = jitcdde(f, max_delay=max_delay, verbose=False)
        here = os.getcwd()
        os.chdir(self._folder.name)  # the C build must not read our pyproject.toml
        try:
            dde.compile_C(simplify=False, verbose=False)
            self.module = dde.save_compiled(destination=os.path.join(self._folder.name, "rhs"), overwrite=True)
        finally:
            os.chdir(here)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._folder.cleanup()

    def run(self, past, t_out, rtol):
        """Integrate from ``past`` (rows (time, value, slope)) at rtol = atol = ``rtol``, without a
        discontinuity treatment (the past must be C1 at 0); returns (states on ``t_out``, wall time)."""
        from jitcdde import jitcdde

        dde = jitcdde(n=self.n, module_location=self.module, max_delay=self.max_delay, verbose=False)
        for time_point, value, slope in past:
            dde.add_past_point(time_point, value, slope)
        dde.set_integration_parameters(rtol=rtol, atol=rtol)
        dde.initial_discontinuities_handled = True
        with warnings.catch_warnings():  # the first sample is the start itself: nothing to integrate
            warnings.filterwarnings("ignore", message="The target time is smaller than the current time")
            start = time.perf_counter()
            out = np.array([dde.integrate(s) for s in t_out])
            return out, time.perf_counter() - start


def interleaved_best(rounds, *runs):
    """The best wall time of each of ``runs`` (callables), timed in turn ``rounds`` times: the
    machine's noise falls on all of them alike, and only adds."""
    walls = [[] for _ in runs]
    for _ in range(rounds):
        for run, wall in zip(runs, walls, strict=True):
            start = time.perf_counter()
            run()
            wall.append(time.perf_counter() - start)
    return [min(wall) for wall in walls]


def averaged_jitcdde(params, model):
    """(30)-(31) at the constant torque R_ff for jitcdde, tau_n a state (differentiating (15) gives
    tau_n' = 1 - (omega0 + phi'(t))/(omega0 + phi'(t - tau_n))), and the past of :func:`smooth_initial`."""
    from jitcdde import t, y

    p = params
    bit = -p.n * p.v0 * p.beta * model.A * (p.tau_n0 - model.tau_crit) + p.n * p.v0 / p.omega0 * (
        p.beta * model.A - 1.0
    ) * (y(0) - y(0, t - y(4)))
    f = [
        y(1),
        -(y(0) - y(2)) - bit,
        y(3),
        ((y(0) - y(2)) + model.feedforward) / p.rho,
        1 - (p.omega0 + y(1)) / (p.omega0 + y(1, t - y(4))),
    ]
    speed = SMOOTH_SPEED
    tau0 = 2 * math.pi / (p.n * (p.omega0 + speed))
    past = [
        (s, [model.twist_offset + speed * s, speed, 0.0, 0.0, tau0], [speed, 0.0, 0.0, 0.0, 0.0])
        for s in np.linspace(-1.0, 0.0, 33)
    ]
    return f, past


def main(quick=False):
    params = besselink2016()
    model = torsional_design_model(params)
    simulate(params, t_end=0.5)  # compile (cached on disk after the first run)

    walls = []
    for _ in range(5):  # the best of five (timeit's convention: noise on a shared machine only adds)
        start = time.perf_counter()
        r = simulate(params, t_end=100.0)
        walls.append(time.perf_counter() - start)
    ev = r.events
    print(
        f"(a) Fig. 3 open loop (R_ff and the rig's speed loop k = {RIG_SPEED_GAIN:g}), tau in [0, 100]: "
        f"{min(walls):.3f} s, best of 5 (median {sorted(walls)[2]:.3f} s) [<= 0.05 s]; {int(r.steps)} RK4 steps, "
        f"{len(ev.axial_stick)} axial and {len(ev.torsional_stick)} torsional stick phases, "
        f"max bit speed {np.nanmax(r.phi_dot) + params.omega0:.3f} (nominal {params.omega0})"
    )

    init = fig3_initial_conditions(params, model)
    for tol in (1e-13, 1e-10):
        run = simulate(params, t_end=300.0, event_tol=tol)
        ev = run.events
        late = ev.torsional_stick[ev.torsional_stick[:, 0] > 60.0]
        speed = (run.phi_dot + params.omega0)[run.t > 60.0]
        cycles = int(np.sum((speed[:-1] < params.omega0) & (speed[1:] >= params.omega0)))
        events = 2 * (len(ev.axial_stick) + len(ev.torsional_stick) + len(ev.lift))
        print(
            f"(e) event_tol {tol:g}, tau in [0, 300]: {events} events, {len(late)} torsional stick phases in "
            f"{cycles} cycles after tau = 60 [at most one per cycle], cycle period "
            f"{np.mean(np.diff(late[:, 0])):.5f}, peak bit speed {np.max(speed):.4f}"
        )
    held = simulate(params, t_end=300.0, stuck_bit="held")
    sticks = held.events.torsional_stick
    clusters = np.split(sticks, np.flatnonzero(sticks[1:, 0] - sticks[:-1, 1] > 1.0) + 1)
    late = [c for c in clusters if c[0, 0] > 60.0]
    print(
        f"(e) stuck_bit='held', tau in [0, 300]: {len(late)} stops after tau = 60, each a cluster of "
        f"{min(len(c) for c in late)}-{max(len(c) for c in late)} re-sticks, cycle period "
        f"{np.mean(np.diff([c[0, 0] for c in late])):.4f}, peak bit speed "
        f"{np.max(held.phi_dot[held.t > 60.0] + params.omega0):.4f}"
    )
    print(
        "    the open loop's limit cycle against the speed-loop gain k (tau in [120, 240]; k = 0 is a "
        "constant torque R_ff):"
    )
    for k in (0.0, 50.0, RIG_SPEED_GAIN, 1000.0, 5000.0):
        run = simulate(params, t_end=240.0, controller=open_loop(model, speed_gain=k), initial=init)
        late = run.t >= 120.0
        speed = run.phi_dot[late] + params.omega0
        print(
            f"    k = {k:6g}: peak bit speed {np.max(speed):7.3f}, mean {np.mean(speed):6.3f}, "
            f"torsional stick fraction {run.torsional_stick_fraction((120.0, 240.0)):.3f}"
        )

    # (d) what the default step costs: the axial limit cycle (constant delay, Fig. 5) against the
    # independent integrator of analysis.axial, and the open-loop torsional cycle against a 4x finer step
    from stickslip_ctrl.analysis import axial_limit_cycle
    from stickslip_ctrl.simulate.core import DEFAULT_FAST_STEP

    reference = axial_limit_cycle(params.eta_bar**2, params.gamma_bar, params.tau_n0_bar, step=0.005).period
    axial_init = InitialConditions.constant(
        u=0.0, phi=0.0, u_dot0=-0.5 * params.v0, phi_dot0=0.0, length=2 * params.tau_n0
    )
    cycles = {}
    for fast_step in (DEFAULT_FAST_STEP, DEFAULT_FAST_STEP / 4):
        axial = simulate(
            params,
            t_end=60.0,
            controller=OpenLoop(0.0),
            initial=axial_init,
            dynamics="axial",
            step=fast_step / params.sqrt_npsi,
        )
        period = np.mean(np.diff(axial.events.axial_stick[:, 0])[-10:]) * params.sqrt_npsi
        run = simulate(params, t_end=240.0, initial=init, step=fast_step / params.sqrt_npsi)
        sticks = np.array([(a, b) for a, b in run.events.torsional_stick if b - a > params.tau_n0])
        late = sticks[sticks[:, 0] > 120.0]
        cycles[fast_step] = (period, np.mean(np.diff(late[:, 0])), np.max(run.phi_dot[run.t > 120.0]) + params.omega0)
    (pa, ta, va), (pb, tb, vb) = cycles[DEFAULT_FAST_STEP], cycles[DEFAULT_FAST_STEP / 4]
    print(
        f"(d) default fast-time step {DEFAULT_FAST_STEP}: axial period {pa:.8f} (error {abs(pa - reference):.1e}; "
        f"step / 4: {abs(pb - reference):.1e}; relative to step / 4 {abs(pa / pb - 1):.1e} [<= 1e-6]); open-loop "
        f"torsional cycle period {ta:.5f} vs {tb:.5f} ({abs(ta / tb - 1):.1e} [<= 1e-3]), peak bit speed "
        f"{va:.4f} vs {vb:.4f} ({abs(va / vb - 1):.1e} [<= 1e-3]) at step / 4"
    )

    count = 100 if quick else 1000
    batch = varied_parameters(params, count)
    for label, ctrl in (
        ("the default open loop", open_loop(model)),
        ("the constant torque R_ff", OpenLoop(model.feedforward)),
    ):
        start = time.perf_counter()
        rb = simulate(batch, t_end=100.0, controller=ctrl, initial=init, output_step=0.05)
        wall = time.perf_counter() - start
        statuses = {s: rb.status.count(s) for s in set(rb.status)}
        torsional = sum(len(ev.torsional_stick) for ev in rb.events)
        events = 2 * sum(len(ev.torsional_stick) + len(ev.axial_stick) + len(ev.lift) for ev in rb.events)
        print(
            f"(b) {count} trajectories, parameters +-20 %, tau in [0, 100], {label}: {wall:.2f} s wall "
            f"[<= 15 s for 1000 on 2 cores]; per trajectory {events / count:.0f} events, "
            f"{torsional / count:.1f} torsional stick phases; statuses {statuses}"
        )

    string_batches(count)
    try:
        import jitcdde  # noqa: F401
    except ImportError:
        print("(c) skipped: jitcdde is not installed (pip install -e '.[bench]')")
        return
    t_end = 8.0
    t_out = np.linspace(0.0, t_end, 161)
    ctrl = OpenLoop(model.feedforward)  # the averaged model (30)-(31) at the constant torque R_ff
    init = smooth_initial(params, model.twist_offset)
    reference = simulate(
        params,
        t_end=t_end,
        controller=ctrl,
        initial=init,
        dynamics="averaged",
        step=0.05 / params.sqrt_npsi,
        output_step=0.05,
    )
    f, past = averaged_jitcdde(params, model)
    with CompiledJitcdde(f, max_delay=1.0) as theirs_model:
        theirs, _ = theirs_model.run(past, t_out, rtol=1e-9)
        jit_error = np.max(np.abs(theirs[:, 1] - reference.phi_dot))
        # our largest step (fast time) whose error is no larger than jitcdde's: the same accuracy
        for fast_step in (1.6, 1.2, 1.0, 0.8, 0.6, 0.4):
            ours = simulate(
                params,
                t_end=t_end,
                controller=ctrl,
                initial=init,
                dynamics="averaged",
                step=fast_step / params.sqrt_npsi,
                output_step=0.05,
            )
            ours_error = np.max(np.abs(ours.phi_dot - reference.phi_dot))
            if ours_error <= jit_error:
                break
        default = simulate(params, t_end=t_end, controller=ctrl, initial=init, dynamics="averaged", output_step=0.05)
        default_error = np.max(np.abs(default.phi_dot - reference.phi_dot))
        n_batch = 64 if quick else 256
        options = dict(
            t_end=t_end,
            controller=ctrl,
            initial=init,
            dynamics="averaged",
            step=fast_step / params.sqrt_npsi,
            output_step=0.05,
        )
        # our single trajectory and then our batch, each timed in turn with jitcdde's (its integration
        # alone); jitcdde's best over all its runs is the one both ratios use
        jit_times = []

        def jitcdde_trajectory():
            jit_times.append(theirs_model.run(past, t_out, rtol=1e-9)[1])

        single_wall, _ = interleaved_best(15, lambda: simulate(params, **options), jitcdde_trajectory)
        batch_wall, _ = interleaved_best(9, lambda: simulate([params] * n_batch, **options), jitcdde_trajectory)
    jit_wall = min(jit_times)
    ours_rate, jit_rate = n_batch / batch_wall, 1.0 / jit_wall
    print(
        f"(c) averaged model, tau in [0, {t_end}]: error in phi' against a fine run: ours {ours_error:.1e} "
        f"(fast-time step {fast_step}), jitcdde (rtol 1e-9) {jit_error:.1e}; the best of 15 (single) and 9 "
        f"(batch) runs, each in turn with jitcdde's: "
        f"one trajectory ours {single_wall * 1e3:.2f} ms, jitcdde {jit_wall * 1e3:.2f} ms: ratio "
        f"{jit_wall / single_wall:.1f}x [>= 2x]; throughput ours {ours_rate:.1f} traj/s (batch of {n_batch}), "
        f"jitcdde {jit_rate:.1f} traj/s: ratio {ours_rate / jit_rate:.1f}x [>= 10x]; the averaged model's own "
        f"default step (tau_n0/10, fast-time {default.step_size * params.sqrt_npsi:.2f}): error {default_error:.1e}"
    )


def string_batches(count):
    """(f): the example rig's batch on its 10-element and its one-element string, timed in turn."""
    from stickslip_ctrl.rig import example_rig
    from stickslip_ctrl.string import string_chain

    rig = example_rig()
    p = rig.params
    model = torsional_design_model(p)
    batch, init, law = varied_parameters(p, count), fig3_initial_conditions(p, model), open_loop(model)
    chains = {n: string_chain(rig, n) for n in (10, 1)}
    simulate(batch[:2], t_end=0.5, initial=init, controller=law, string=chains[10])  # compile
    walls, statuses = {}, {}
    for n, chain in chains.items():
        start = time.perf_counter()
        run = simulate(batch, t_end=100.0, controller=law, initial=init, string=chain, output_step=0.05)
        walls[n] = time.perf_counter() - start
        statuses[n] = {s: run.status.count(s) for s in set(run.status)}
    print(
        f"(f) {count} trajectories of the example rig, parameters +-20 %, tau in [0, 100]: on its 10-element "
        f"string {walls[10]:.2f} s wall [<= 60 s for 1000 on 2 cores], on its one-element string "
        f"{walls[1]:.2f} s (ratio {walls[10] / walls[1]:.2f}); statuses {statuses[10]} and {statuses[1]}"
    )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="100 trajectories instead of 1000")
    sys.exit(main(parser.parse_args().quick))
