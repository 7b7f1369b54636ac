"""Benchmark: the full-model simulator (issue targets in brackets).

(a) one open-loop Fig. 3 trajectory, tau in [0, 100]                          [<= 1 s]
(b) 1,000 trajectories, parameters varied +-20 %, tau in [0, 100]             [<= 60 s on 2 cores]
(c) the smooth averaged torsional case (30)-(31) against jitcdde at the same accuracy:
    throughput ratio of our batch to jitcdde                                    [>= 5x]

Run: python benchmarks/simulate.py [--quick]   (jitcdde comes with the `bench` extra)
"""

import argparse
import math
import os
import sys
import tempfile
import time

import numpy as np

from stickslip_ctrl import besselink2016
from stickslip_ctrl.analysis import torsional_design_model
from stickslip_ctrl.simulate import InitialConditions, OpenLoop, fig3_initial_conditions, simulate

VARIED = ("psi", "eta", "gamma", "lam", "beta", "rho", "omega0", "v0")


def varied_parameters(base, count, spread=0.2, seed=1):
    rng = np.random.default_rng(seed)
    return [base.replace(**{f: getattr(base, f) * (1 + spread * rng.uniform(-1, 1)) for f in VARIED})
            for _ in range(count)]


def smooth_initial(params, offset, speed=-0.2):
    """A history at constant bit-speed perturbation (no derivative jump at t = 0)."""
    t = np.linspace(-4 * params.tau_n0, 0.0, 65)
    return InitialConditions(history_t=t, u=np.zeros_like(t), u_dot=np.zeros_like(t), phi=offset + speed * t,
                             phi_dot=np.full_like(t, speed), u_dot0=0.0, phi_dot0=speed)


def jitcdde_run(params, model, t_out, rtol):
    from jitcdde import jitcdde, t, y

    p = params
    bit = (-p.n * p.v0 * p.beta * model.A * (p.tau_n0 - model.tau_crit)
           + p.n * p.v0 / p.omega0 * (p.beta * model.A - 1.0) * (y(0) - y(0, t - y(4))))
    # tau_n as a state: differentiating (15) gives tau_n' = 1 - (omega0 + phi'(t))/(omega0 + phi'(t - tau_n))
    f = [y(1), -(y(0) - y(2)) - bit, y(3), ((y(0) - y(2)) + model.feedforward) / p.rho,
         1 - (p.omega0 + y(1)) / (p.omega0 + y(1, t - y(4)))]
    dde = jitcdde(f, max_delay=1.0, verbose=False)
    speed = -0.2
    tau0 = 2 * math.pi / (p.n * (p.omega0 + speed))
    for s in np.linspace(-1.0, 0.0, 33):
        dde.add_past_point(s, [model.twist_offset + speed * s, speed, 0.0, 0.0, tau0], [speed, 0.0, 0.0, 0.0, 0.0])
    dde.set_integration_parameters(rtol=rtol, atol=rtol)
    here = os.getcwd()
    with tempfile.TemporaryDirectory() as build:  # its setuptools build must not read our pyproject.toml
        os.chdir(build)
        try:
            dde.compile_C(simplify=False, verbose=False)
        finally:
            os.chdir(here)
    dde.initial_discontinuities_handled = True
    start = time.perf_counter()
    out = np.array([dde.integrate(s) for s in t_out])
    return out, time.perf_counter() - start


def main(quick=False):
    params = besselink2016()
    model = torsional_design_model(params)
    simulate(params, t_end=0.5)  # compile (cached on disk after the first run)

    start = time.perf_counter()
    r = simulate(params, t_end=100.0)
    wall = time.perf_counter() - start
    ev = r.events[0]
    print(f"(a) Fig. 3 open loop, tau in [0, 100]: {wall:.3f} s [<= 1 s]; {int(r.steps[0])} RK4 steps, "
          f"{len(ev.axial_stick)} axial and {len(ev.torsional_stick)} torsional stick phases, "
          f"max bit speed {np.nanmax(r.phi_dot) + params.omega0:.3f} (nominal {params.omega0})")

    count = 100 if quick else 1000
    batch = varied_parameters(params, count)
    init, ctrl = fig3_initial_conditions(params, model), OpenLoop(model.feedforward)
    start = time.perf_counter()
    rb = simulate(batch, t_end=100.0, controller=ctrl, initial=init, output_step=0.05)
    wall = time.perf_counter() - start
    statuses = {s: rb.status.count(s) for s in set(rb.status)}
    print(f"(b) {count} trajectories, parameters +-20 %, tau in [0, 100]: {wall:.2f} s wall "
          f"[<= 60 s for 1000 on 2 cores]; statuses {statuses}")

    try:
        import jitcdde  # noqa: F401
    except ImportError:
        print("(c) skipped: jitcdde is not installed (pip install -e '.[bench]')")
        return
    t_end = 8.0
    t_out = np.linspace(0.0, t_end, 161)
    init = smooth_initial(params, model.twist_offset)
    reference = simulate(params, t_end=t_end, controller=ctrl, initial=init, model="averaged",
                         step=0.05 / params.sqrt_npsi, output_step=0.05)
    theirs, jit_wall = jitcdde_run(params, model, t_out, rtol=1e-9)
    jit_error = np.max(np.abs(theirs[:, 1] - reference.phi_dot))
    # our largest step (fast time) whose error is no larger than jitcdde's: the same accuracy
    for fast_step in (1.6, 1.2, 1.0, 0.8, 0.6, 0.4):
        ours = simulate(params, t_end=t_end, controller=ctrl, initial=init, model="averaged",
                        step=fast_step / params.sqrt_npsi, output_step=0.05)
        ours_error = np.max(np.abs(ours.phi_dot - reference.phi_dot))
        if ours_error <= jit_error:
            break
    n_batch = 64 if quick else 256
    start = time.perf_counter()
    simulate([params] * n_batch, t_end=t_end, controller=ctrl, initial=init, model="averaged",
             step=fast_step / params.sqrt_npsi, output_step=0.05)
    batch_wall = time.perf_counter() - start
    ours_rate, jit_rate = n_batch / batch_wall, 1.0 / jit_wall
    print(f"(c) averaged model, tau in [0, {t_end}]: error in phi' against a fine run: ours {ours_error:.1e} "
          f"(fast-time step {fast_step}), "
          f"jitcdde (rtol 1e-9) {jit_error:.1e}; throughput ours {ours_rate:.1f} traj/s (batch of {n_batch}), "
          f"jitcdde {jit_rate:.1f} traj/s: ratio {ours_rate / jit_rate:.1f}x [>= 5x]")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="100 trajectories instead of 1000")
    sys.exit(main(parser.parse_args().quick))
