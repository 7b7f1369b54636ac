"""Benchmark: solve_linear_dde against jitcdde on the 4-state closed loop (issue target in brackets).

The design model (34) with the paper's state feedback (-F_opt of (50), alpha = -1.30), t in
[0, 100], a smooth history that is C1 at 0 (the same cubic Hermite curve for both solvers).
Accuracy: the largest absolute error on the output grid (every 0.1) against a reference run of
our solver at a much smaller step (its own convergence is printed). jitcdde runs at rtol = atol
= 1e-9; our step is the largest in a ladder whose error is no larger than jitcdde's, and our time
per trajectory is that of a batch of histories, the best of five runs timed in turn with jitcdde's
[>= 5x faster].

Run: python benchmarks/integrate.py   (jitcdde comes with the `bench` extra)
"""

import math

import numpy as np
from simulate import CompiledJitcdde, interleaved_best

from stickslip_ctrl.analysis import design_model_from_coefficients
from stickslip_ctrl.integrate import solve_linear_dde
from stickslip_ctrl.synthesis import paper_gains

T_END = 100.0
T_OUT = np.linspace(0.0, T_END, 1001)


def past_points(sys, scale=1.0):
    """33 history points on [-tau, 0] with slopes: a smooth curve whose slope at 0 is the equation's,
    so that the solution is C1 at 0 (jitcdde needs that, or a discontinuity treatment)."""
    ((A1, tau),) = sys.delays
    s = np.linspace(-tau, 0.0, 33)
    values = scale * np.array([[0.5 * math.cos(v), -0.5 * math.sin(v), 0.2, 0.0] for v in s])
    slopes = scale * np.array([[-0.5 * math.sin(v), -0.5 * math.cos(v), 0.0, 0.0] for v in s])
    slopes[-1] = sys.A0 @ values[-1] + A1 @ values[0]
    return s, values, slopes


def history_of(sys, scale=1.0):
    """The cubic Hermite curve through :func:`past_points`: the history both solvers read."""
    from scipy.interpolate import CubicHermiteSpline

    return CubicHermiteSpline(*past_points(sys, scale))  # a scipy PPoly: read in one vectorised call


def jitcdde_model(sys):
    """The closed loop's right-hand side for jitcdde, compiled once."""
    from jitcdde import t, y

    ((A1, tau),) = sys.delays
    n = sys.dimension
    f = [sum(sys.A0[i, j] * y(j) + A1[i, j] * y(j, t - tau) for j in range(n)) for i in range(n)]
    return CompiledJitcdde(f, max_delay=tau)


def main():
    model = design_model_from_coefficients(-2.625, 10.0, 2 * math.pi / 24)
    sys = model.with_state_feedback(paper_gains()["F_spectral"])
    tau = sys.delays[0][1]
    history = history_of(sys)
    fine, finer = (solve_linear_dde(sys, T_END, history, step=tau / n) for n in (640, 1280))
    reference = fine(T_OUT)
    print(f"reference (step tau/640) against tau/1280: {np.max(np.abs(reference - finer(T_OUT))):.1e}")
    try:
        import jitcdde  # noqa: F401
    except ImportError:
        print("jitcdde comparison skipped: jitcdde is not installed (pip install -e '.[bench]')")
        return
    past = list(zip(*past_points(sys), strict=True))  # C1 at 0 by construction
    with jitcdde_model(sys) as theirs_model:
        theirs, _ = theirs_model.run(past, T_OUT, rtol=1e-9)
        jit_error = np.max(np.abs(theirs - reference))
        for n in (10, 15, 20, 30, 40, 50, 60, 65, 70, 75, 80, 90, 100):
            ours = solve_linear_dde(sys, T_END, history, step=tau / n)
            ours_error = np.max(np.abs(ours(T_OUT) - reference))
            if ours_error <= jit_error:
                break
        batch = 256
        histories = [history_of(sys, 1.0 + k / batch) for k in range(batch)]
        # the batch, one trajectory and jitcdde's trajectory, timed in turn (jitcdde's integration alone)
        jit_times = []
        batch_wall, single, _ = interleaved_best(
            5,
            lambda: solve_linear_dde(sys, T_END, histories, step=tau / n),
            lambda: solve_linear_dde(sys, T_END, history, step=tau / n),
            lambda: jit_times.append(theirs_model.run(past, T_OUT, rtol=1e-9)[1]),
        )
    jit_wall = min(jit_times)
    ours_per = batch_wall / batch
    print(
        f"4-state closed loop, t in [0, {T_END:g}]: error ours {ours_error:.1e} (step tau/{n}), jitcdde (rtol 1e-9) "
        f"{jit_error:.1e}; jitcdde {jit_wall * 1e3:.1f} ms per trajectory, ours {ours_per * 1e3:.2f} ms per "
        f"trajectory in a batch of {batch} ({single * 1e3:.0f} ms alone): {jit_wall / ours_per:.1f}x [>= 5x]"
    )


if __name__ == "__main__":
    main()
