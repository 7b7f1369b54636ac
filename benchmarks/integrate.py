"""Benchmark: solve_linear_dde against jitcdde on the 4-state closed loop, at equal accuracy
(issue target in brackets).

The design model (34) with the paper's state feedback (-F_opt of (50), alpha = -1.30), t in
[0, 100], a smooth history that is C1 at 0 (the same cubic Hermite curve for both solvers).
Accuracy: the largest absolute error on the output grid (every 0.1) against an independent
reference, the method of steps with scipy's DOP853 at rtol 1e-13 (each delay interval integrated
with the previous interval's dense output as its delayed term; its own convergence, against rtol
1e-12, is printed). For each jitcdde tolerance (rtol = atol = 1e-6 and 1e-9) our step is the
largest in a ladder whose error is no larger than jitcdde's, and the times are the best of five
runs timed in turn: one trajectory against one, and ours per trajectory in a batch of histories.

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


def method_of_steps(sys, history, rtol):
    """The solution on T_OUT by the method of steps with DOP853: on ``[k tau, (k + 1) tau]`` the
    delayed term is the dense output of the interval before (the history for the first)."""
    from scipy.integrate import solve_ivp

    ((A1, tau),) = sys.delays
    previous, start, pieces = history, 0.0, []
    while start < T_END:
        stop = min(start + tau, T_END)
        delayed = previous

        def rhs(t, x, delayed=delayed):
            return sys.A0 @ x + A1 @ delayed(t - tau)

        x0 = history(0.0) if not pieces else pieces[-1][2](start)
        run = solve_ivp(rhs, (start, stop), x0, method="DOP853", rtol=rtol, atol=rtol, dense_output=True)
        pieces.append((start, stop, run.sol))
        previous, start = run.sol, stop
    out = np.empty((T_OUT.size, sys.dimension))
    for i, t in enumerate(T_OUT):
        k = min(int(t // tau), len(pieces) - 1)
        out[i] = pieces[k][2](t)
    return out


STEP_LADDER = (5, 8, 10, 15, 20, 30, 40, 50, 60, 65, 70, 75, 80, 90, 100, 120, 160, 200, 320, 640)


def compare_at(sys, theirs_model, reference, rtol):
    """jitcdde at ``rtol`` against our largest step no less accurate; prints both errors and times."""
    tau = sys.delays[0][1]
    history = history_of(sys)
    past = list(zip(*past_points(sys), strict=True))  # C1 at 0 by construction
    theirs, _ = theirs_model.run(past, T_OUT, rtol=rtol)
    jit_error = np.max(np.abs(theirs - reference))
    for n in STEP_LADDER:
        ours_error = np.max(np.abs(solve_linear_dde(sys, T_END, history, step=tau / n)(T_OUT) - reference))
        if ours_error <= jit_error:
            break
    else:
        print(f"rtol {rtol:g}: no step down to tau/{n} is as accurate as jitcdde ({jit_error:.1e})")
        return
    batch = 256
    histories = [history_of(sys, 1.0 + k / batch) for k in range(batch)]
    jit_times = []
    batch_wall, single, _ = interleaved_best(
        5,
        lambda: solve_linear_dde(sys, T_END, histories, step=tau / n),
        lambda: solve_linear_dde(sys, T_END, history, step=tau / n),
        lambda: jit_times.append(theirs_model.run(past, T_OUT, rtol=rtol)[1]),
    )
    jit_wall, ours_per = min(jit_times), batch_wall / batch
    print(
        f"jitcdde rtol {rtol:g}: error {jit_error:.1e}, {jit_wall * 1e3:.1f} ms; ours step tau/{n}: error "
        f"{ours_error:.1e}, {single * 1e3:.1f} ms alone ({jit_wall / single:.1f}x), {ours_per * 1e3:.2f} ms per "
        f"trajectory in a batch of {batch} ({jit_wall / ours_per:.1f}x) [>= 5x]"
    )


def main():
    model = design_model_from_coefficients(-2.625, 10.0, 2 * math.pi / 24)
    sys = model.with_state_feedback(paper_gains()["F_spectral"])
    history = history_of(sys)
    reference = method_of_steps(sys, history, 1e-13)
    coarser = method_of_steps(sys, history, 1e-12)
    ours_fine = solve_linear_dde(sys, T_END, history, step=sys.delays[0][1] / 640)(T_OUT)
    print(
        f"reference: DOP853 method of steps at rtol 1e-13; against rtol 1e-12 "
        f"{np.max(np.abs(reference - coarser)):.1e}; our solver at step tau/640 against it "
        f"{np.max(np.abs(ours_fine - reference)):.1e}"
    )
    try:
        import jitcdde  # noqa: F401
    except ImportError:
        print("jitcdde comparison skipped: jitcdde is not installed (pip install -e '.[bench]')")
        return
    print(f"4-state closed loop, t in [0, {T_END:g}], errors against the reference, best of 5 interleaved:")
    with jitcdde_model(sys) as theirs_model:
        for rtol in (1e-6, 1e-9):
            compare_at(sys, theirs_model, reference, rtol)


if __name__ == "__main__":
    main()
