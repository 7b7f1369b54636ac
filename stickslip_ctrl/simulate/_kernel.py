"""Compiled time stepping of the full model (12)-(15), (18) with axial and torsional stick.

One trajectory is advanced by classical RK4 with a fixed step; the switching instants
(axial stick on/off, torsional stick on/off, bit bounce, controller switch-on) are located
inside the step by Illinois root finding on the re-integrated step and made step ends, so
no step straddles a switch. The delayed values come from a cubic Hermite history
(:mod:`stickslip_ctrl.integrate.hermite_numba`); the state-dependent delay (15) is solved at
every stage by safeguarded Newton on that history. A batch runs trajectories in parallel,
each with its own parameters, controller and initial history (``numba.prange``).

Array layouts (all float64), each named once below and used by name everywhere (``core`` and
``controllers`` import them from here):

* ``par`` (``P_*``): the scaled parameters, the model code (``MODEL_*``: the full model (12)-(15),
  the averaged torsional model (30)-(31), or the axial model (12) alone at the nominal bit speed,
  the constant delay of the fast axial model (19)), and the averaged ``A`` and ``tau_crit``;
* ``ctrl`` (``C_*``): the controller kind (``KIND_*``: open loop, state feedback, observer-based),
  the feedforward ``R_ff``, the twist offset, the switch-on time, ``F`` (4), ``G`` (4 x 2 row-major),
  the observer's ``A0`` and ``A1`` (4 x 4 row-major), ``B`` (4) and delay, and the rig's top-drive
  speed gain ``k`` (``R_fb = -k theta'`` for the open loop and before the switch-on);
* the state ``y`` (``Y_*``): u, u', phi, phi', theta, theta', xhat (4);
* the algebraic values ``aux`` (``A_*``) of the right-hand side; the event functions (``E_*``);
* history columns (``H_*``): u, phi, xhat (4); output fields: ``FIELDS`` (``O_*``).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..integrate.hermite_numba import compact, hermite_value, hermite_weights, locate

FIELDS = ("u", "u_dot", "phi", "phi_dot", "theta", "theta_dot", "g", "tau_n", "depth_of_cut", "torque",
          "torque_on_bit", "xhat1", "xhat2", "xhat3", "xhat4")
N_FIELDS = len(FIELDS)
(O_U, O_U_DOT, O_PHI, O_PHI_DOT, O_THETA, O_THETA_DOT, O_G, O_TAU_N, O_DEPTH, O_TORQUE, O_BIT_TORQUE,
 O_XHAT) = range(12)

#: ``par``
(P_N, P_PSI, P_ETA, P_GAMMA, P_LAM, P_BETA, P_RHO, P_OMEGA0, P_V0, P_TAU_N0, P_MODEL, P_A,
 P_TAU_CRIT) = range(13)
N_PAR = 13
MODEL_FULL, MODEL_AVERAGED, MODEL_AXIAL = 0.0, 1.0, 2.0

#: ``ctrl``
C_KIND, C_FEEDFORWARD, C_TWIST, C_SWITCH_ON, C_F, C_G, C_OBS_A0, C_OBS_A1, C_OBS_B = 0, 1, 2, 3, 4, 8, 16, 32, 48
C_OBS_DELAY, C_SPEED_GAIN = 52, 53
CTRL_SIZE = 54
KIND_OPEN, KIND_STATE, KIND_OBSERVER = 0, 1, 2

#: the state ``y``
Y_U, Y_U_DOT, Y_PHI, Y_PHI_DOT, Y_THETA, Y_THETA_DOT, Y_XHAT = range(7)
N_STATE = 10
#: history columns
H_U, H_PHI, H_XHAT = 0, 1, 2
N_HIST = 6
#: ``aux``: tau_n, g, depth of cut, R - R0, torque on bit, lambda g (the Filippov value at u' = -v0),
#: the slip margin (-phi'' that slip would have), d tau_n/dt
A_TAU, A_G, A_DEPTH, A_TORQUE, A_BIT_TORQUE, A_LAMBDA_G, A_SLIP_MARGIN, A_TAU_RATE = range(8)
N_AUX = 8
#: event functions (positive while nothing happens): axial, axial upper bound, torsional, bounce,
#: the delayed time reaching the history's derivative jump
E_AXIAL, E_AXIAL_UPPER, E_TORSIONAL, E_BOUNCE, E_DELAY_KINK = range(5)
N_EV = 5
#: the two history read cursors: of the delayed time t - tau_n, and of the observer's t - tau
CURSOR_DELAY, CURSOR_OBSERVER = 0, 1
N_INFO = 8

AX_SLIP, AX_STICK, AX_UP = 0, 1, 2
TO_ROLL, TO_STUCK = 0, 1

STATUS_OK, STATUS_BOUNCE, STATUS_DELAY, STATUS_STEP, STATUS_AVERAGED_STICK = 0, 1, 2, 3, 4

EV_AXIAL_STICK_START, EV_AXIAL_STICK_END = 1, 2
EV_LIFT_START, EV_LIFT_END = 3, 4
EV_TORSIONAL_STICK_START, EV_TORSIONAL_STICK_END = 5, 6
EV_BOUNCE, EV_CONTROLLER_ON = 7, 8

INFO_STATUS, INFO_T_STOP, INFO_STEPS, INFO_EVENTS, INFO_EVENT_OVERFLOW = 0, 1, 2, 3, 4
INFO_AXIAL_STICK_TIME, INFO_TORSIONAL_STICK_TIME, INFO_MAX_DELAY = 5, 6, 7

_TWO_PI = 2.0 * math.pi


@nb.njit(cache=True)
def _solve_delay(t, phi_now, T, V, DL, DR, count, cursor, guess, omega0, target):
    """tau with omega0 tau + phi(t) - phi(t - tau) = 2 pi/n (15) by safeguarded Newton on the history.

    Returns (tau, ok, phi(t - tau), interval index of t - tau, omega0 + phi'(t - tau)).
    """
    lo, hi = 0.0, math.inf
    tau = guess
    earliest = t - T[0]
    r = math.inf
    ph = 0.0
    i = cursor[CURSOR_DELAY]
    for _ in range(200):
        if tau > earliest:
            # the history does not reach back that far: is the root beyond it?
            if omega0 * earliest + phi_now - V[0, 1] - target < 0.0:
                return earliest, False, ph, i, omega0
            hi = earliest
            tau = 0.5 * (lo + hi)
            continue
        s = t - tau
        i = locate(T, count, s, cursor[CURSOR_DELAY])
        cursor[CURSOR_DELAY] = i
        t0 = T[i]
        h = T[i + 1] - t0
        q = (s - t0) / h
        q2 = q * q
        q3 = q2 * q
        x0, x1, d0, d1 = V[i, 1], V[i + 1, 1], DR[i, 1], DL[i + 1, 1]
        ph = (2.0 * q3 - 3.0 * q2 + 1.0) * x0 + (q3 - 2.0 * q2 + q) * h * d0 + (-2.0 * q3 + 3.0 * q2) * x1 \
            + (q3 - q2) * h * d1
        r = omega0 * tau + phi_now - ph - target
        if r > 0.0:
            hi = tau
        else:
            lo = tau
        slope = omega0 + (6.0 * q2 - 6.0 * q) * (x0 - x1) / h + (3.0 * q2 - 4.0 * q + 1.0) * d0 \
            + (3.0 * q2 - 2.0 * q) * d1
        if abs(r) <= 1e-14 * target:
            return tau, True, ph, i, slope
        new = tau - r / slope if slope > 1e-300 else -1.0
        if not (new > lo and new < hi):
            new = 0.5 * (lo + hi) if hi < math.inf else 2.0 * tau + 1e-300
        if hi - lo <= 4e-16 * tau:
            return tau, True, ph, i, slope
        tau = new
    return tau, abs(r) <= 1e-10 * target, ph, i, slope


@nb.njit(cache=True, inline="always")
def _feedback_torque(ctrl, t, phi, phi_dot, theta, theta_dot, xhat):
    """``R_fb`` at ``t``: the state feedback ``F x`` (32) or the observer's ``F xhat`` (42) from the
    switch-on, else the rig's speed loop ``-k theta'`` (zero gain: a constant torque). The one
    formula of both the applied (:func:`_rhs`) and the recorded (:func:`_record`) torque."""
    kind = int(ctrl[C_KIND])
    if kind == KIND_STATE and t >= ctrl[C_SWITCH_ON]:
        return (ctrl[C_F] * (phi - ctrl[C_TWIST]) + ctrl[C_F + 1] * phi_dot + ctrl[C_F + 2] * theta
                + ctrl[C_F + 3] * theta_dot)
    if kind == KIND_OBSERVER and t >= ctrl[C_SWITCH_ON]:
        return ctrl[C_F] * xhat[0] + ctrl[C_F + 1] * xhat[1] + ctrl[C_F + 2] * xhat[2] + ctrl[C_F + 3] * xhat[3]
    return -ctrl[C_SPEED_GAIN] * theta_dot


@nb.njit(cache=True)
def _rhs(t, y, ax, to, par, ctrl, T, V, DL, DR, count, cursor, tau_guess, dy, aux):
    """Right-hand side of (12)-(14) and the observer (42); fills ``dy`` and ``aux``; returns a status."""
    n, psi, eta, gamma, lam = par[P_N], par[P_PSI], par[P_ETA], par[P_GAMMA], par[P_LAM]
    beta, rho, omega0, v0, tau_n0 = par[P_BETA], par[P_RHO], par[P_OMEGA0], par[P_V0], par[P_TAU_N0]
    npsi = n * psi
    eta2 = eta * eta
    u, ud, ph, phd, th, thd = y[Y_U], y[Y_U_DOT], y[Y_PHI], y[Y_PHI_DOT], y[Y_THETA], y[Y_THETA_DOT]
    tau, ok, phi_d, i, slope_d = _solve_delay(t, ph, T, V, DL, DR, count, cursor, tau_guess, omega0, _TWO_PI / n)
    if not ok:
        return STATUS_DELAY
    s = t - tau
    if s > T[count - 1] + 1e-12 * max(1.0, abs(t)):
        return STATUS_STEP  # the delay is shorter than the step: the history cannot supply u(t - tau)
    u_d = hermite_value(T, V, DL, DR, i, 0, s)
    dd = v0 * (tau - tau_n0) + u - u_d  # depth-of-cut deviation, (12)-(13)
    depth = v0 * tau + u - u_d          # scaled depth of cut d/L*, (5)

    r_fb = _feedback_torque(ctrl, t, ph, phd, th, thd, y[Y_XHAT:])
    r_pert = ctrl[C_FEEDFORWARD] + r_fb

    lam_g = dd + (eta2 * u - gamma * v0) / npsi  # the Filippov value of lambda g at u' = -v0
    slip_margin = 0.0
    if par[P_MODEL] == MODEL_AVERAGED:
        # averaged torsional dynamics (30): the axial state is not integrated
        A, tau_crit = par[P_A], par[P_TAU_CRIT]
        dy[Y_U] = 0.0
        dy[Y_U_DOT] = 0.0
        dy[Y_PHI] = phd
        bit_torque = -n * v0 * beta * A * (tau_n0 - tau_crit) + n * v0 / omega0 * (beta * A - 1.0) * (ph - phi_d)
        dy[Y_PHI_DOT] = -(ph - th) - bit_torque
        g = 0.0
    else:
        if ax == AX_SLIP:
            g = 0.0
            udd = -gamma * ud - eta2 * u - npsi * dd
        elif ax == AX_STICK:
            g = min(max(lam_g / lam, 0.0), 1.0)
            udd = 0.0
        else:
            g = 1.0
            udd = -gamma * ud - eta2 * u + npsi * (lam - dd)
        rolling_torque = n * (dd - beta * lam * g)  # (13): the torque on the bit if it turns
        dy[Y_U] = ud
        dy[Y_U_DOT] = udd
        dy[Y_PHI] = phd
        if to == TO_STUCK:
            # the rock holds the bit (phi' = -omega0) with the reaction theta - phi; the axial
            # contact (18) goes on acting, so the stopped bit settles into the rock under its weight
            dy[Y_PHI_DOT] = 0.0
            bit_torque = th - ph
        else:
            dy[Y_PHI_DOT] = -(ph - th) - rolling_torque
            bit_torque = rolling_torque
        slip_margin = rolling_torque - (th - ph)  # -phi'' that slip would have: > 0 while the rock holds
        if par[P_MODEL] == MODEL_AXIAL:  # torsion frozen at the nominal speed: tau_n = tau_n0 exactly
            dy[Y_PHI] = 0.0
            dy[Y_PHI_DOT] = 0.0
    dy[Y_THETA] = thd
    dy[Y_THETA_DOT] = ((ph - th) + r_pert) / rho

    if int(ctrl[C_KIND]) == KIND_OBSERVER:  # (42): xhat' = A0 xhat + A1 xhat(t - tau) + B R_fb + G (y - C xhat)
        so = t - ctrl[C_OBS_DELAY]
        j = locate(T, count, so, cursor[CURSOR_OBSERVER])
        cursor[CURSOR_OBSERVER] = j
        for r in range(4):
            acc = 0.0
            for c in range(4):
                acc += ctrl[C_OBS_A0 + 4 * r + c] * y[Y_XHAT + c]
                acc += ctrl[C_OBS_A1 + 4 * r + c] * hermite_value(T, V, DL, DR, j, H_XHAT + c, so)
            acc += ctrl[C_OBS_B + r] * r_fb
            acc += (ctrl[C_G + 2 * r] * (th - y[Y_XHAT + 2])
                    + ctrl[C_G + 1 + 2 * r] * (thd - y[Y_XHAT + 3]))
            dy[Y_XHAT + r] = acc
    else:
        for r in range(4):
            dy[Y_XHAT + r] = 0.0

    aux[A_TAU] = tau
    # d tau/dt from (15): the predictor of the next stage's Newton start (0 if the bit stood still at t - tau)
    aux[A_TAU_RATE] = (slope_d - omega0 - phd) / slope_d if slope_d > 1e-12 else 0.0
    aux[A_G] = g
    aux[A_DEPTH] = depth
    aux[A_TORQUE] = r_pert
    aux[A_BIT_TORQUE] = bit_torque
    aux[A_LAMBDA_G] = lam_g
    aux[A_SLIP_MARGIN] = slip_margin
    return STATUS_OK


@nb.njit(cache=True, inline="always")
def _predict(tau, rate, dt):
    """tau + rate dt, or tau where that is not positive."""
    g = tau + rate * dt
    return g if g > 0.0 else tau


@nb.njit(cache=True)
def _rk4(t, y, f0, h, ax, to, par, ctrl, T, V, DL, DR, count, cursor, tau_guess, tau_rate, out, aux,
         work):
    """One RK4 step from (t, y) with f0 = f(t, y); the end state goes to ``out``; returns a status.

    ``tau_guess``, ``tau_rate``: tau_n and its rate at ``t``, to start the stages' Newton solves of (15).
    """
    k2 = work[0]
    k3 = work[1]
    k4 = work[2]
    tmp = work[3]
    for c in range(N_STATE):
        tmp[c] = y[c] + 0.5 * h * f0[c]
    status = _rhs(t + 0.5 * h, tmp, ax, to, par, ctrl, T, V, DL, DR, count, cursor,
                  _predict(tau_guess, tau_rate, 0.5 * h), k2, aux)
    if status != STATUS_OK:
        return status
    for c in range(N_STATE):
        tmp[c] = y[c] + 0.5 * h * k2[c]
    status = _rhs(t + 0.5 * h, tmp, ax, to, par, ctrl, T, V, DL, DR, count, cursor, aux[A_TAU], k3, aux)
    if status != STATUS_OK:
        return status
    for c in range(N_STATE):
        tmp[c] = y[c] + h * k3[c]
    status = _rhs(t + h, tmp, ax, to, par, ctrl, T, V, DL, DR, count, cursor,
                  _predict(aux[A_TAU], aux[A_TAU_RATE], 0.5 * h), k4, aux)
    if status != STATUS_OK:
        return status
    for c in range(N_STATE):
        out[c] = y[c] + h / 6.0 * (f0[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c])
    return STATUS_OK


@nb.njit(cache=True)
def _event_values(t, y, aux, ax, to, par, next_jump, e):
    """Event functions, positive while nothing happens: 0 axial, 1 axial upper bound, 2 torsional
    (rolling: the bit speed ``omega0 + phi'``; stuck: the slip margin, ``-phi''`` that slip would
    have), 3 bounce, 4 the delayed time ``t - tau_n`` reaching the next derivative jump of the history."""
    v0, omega0, lam = par[P_V0], par[P_OMEGA0], par[P_LAM]
    e[E_AXIAL] = 1.0
    e[E_AXIAL_UPPER] = 1.0
    if par[P_MODEL] == MODEL_AVERAGED:
        e[E_TORSIONAL] = y[Y_PHI_DOT] + omega0
        e[E_BOUNCE] = 1.0
        e[E_DELAY_KINK] = next_jump - (t - aux[A_TAU])
        return
    if ax == AX_SLIP:
        e[E_AXIAL] = y[Y_U_DOT] + v0
    elif ax == AX_STICK:
        e[E_AXIAL] = aux[A_LAMBDA_G]
        e[E_AXIAL_UPPER] = lam - aux[A_LAMBDA_G]
    else:
        e[E_AXIAL] = -(y[Y_U_DOT] + v0)
    e[E_TORSIONAL] = y[Y_PHI_DOT] + omega0 if to == TO_ROLL else aux[A_SLIP_MARGIN]
    e[E_BOUNCE] = aux[A_DEPTH]
    e[E_DELAY_KINK] = next_jump - (t - aux[A_TAU])


@nb.njit(cache=True)
def _event_on_step(c_, k, t, y, f0, hs, ax, to, par, ctrl, T, V, DL, DR, count, cursor, tau_guess,
                   tau_rate, next_jump, y_root, f_root, aux_tmp, work_root, e_root):
    """Event function ``k`` at ``t + c_ hs`` on the RK4 step re-integrated from ``t`` to there."""
    _rk4(t, y, f0, c_ * hs, ax, to, par, ctrl, T, V, DL, DR, count, cursor, tau_guess, tau_rate, y_root,
         aux_tmp, work_root)
    _rhs(t + c_ * hs, y_root, ax, to, par, ctrl, T, V, DL, DR, count, cursor, aux_tmp[A_TAU], f_root, aux_tmp)
    _event_values(t + c_ * hs, y_root, aux_tmp, ax, to, par, next_jump, e_root)
    return e_root[k]


@nb.njit(cache=True)
def _event_on_dense_output(c_, k, t, y, f0, y1, f1, hs, ax, to, par, ctrl, T, V, DL, DR, count, cursor,
                           tau_guess, tau_rate, next_jump, y_root, f_root, aux_tmp, e_root):
    """Event function ``k`` at ``t + c_ hs`` on the cubic Hermite interpolant of the step."""
    h00, h10, h01, h11 = hermite_weights(c_, hs)
    for q in range(N_STATE):
        y_root[q] = h00 * y[q] + h10 * f0[q] + h01 * y1[q] + h11 * f1[q]
    _rhs(t + c_ * hs, y_root, ax, to, par, ctrl, T, V, DL, DR, count, cursor,
         _predict(tau_guess, tau_rate, c_ * hs), f_root, aux_tmp)
    _event_values(t + c_ * hs, y_root, aux_tmp, ax, to, par, next_jump, e_root)
    return e_root[k]


@nb.njit(cache=True)
def _axial_mode_at_stick_speed(lam_g, lam):
    """Filippov at u' = -v0 (18): stick if lambda g in [0, lambda], else the side the field points to."""
    if lam_g < 0.0:
        return AX_SLIP
    if lam_g > lam:
        return AX_UP
    return AX_STICK


@nb.njit(cache=True)
def _log(ev_t, ev_c, info, t, code):
    """Append an event; past the log's capacity it is only counted (``INFO_EVENTS`` is the true count
    and ``INFO_EVENT_OVERFLOW`` is set), so the caller can run the trajectory again with room for all."""
    k = int(info[INFO_EVENTS])
    if k < ev_t.shape[0]:
        ev_t[k] = t
        ev_c[k] = code
    else:
        info[INFO_EVENT_OVERFLOW] = 1.0
    info[INFO_EVENTS] = k + 1


@nb.njit(cache=True)
def run_one(par, ctrl, hist_t, hist_v, hist_d, y0, ax0, to0, t_end, h, event_tol, t_out, out, ev_t, ev_c, info,
            y_end):
    """Advance one trajectory from t = 0 to ``t_end``; fills ``out`` (len(t_out) x N_FIELDS)."""
    m = hist_t.shape[0]
    cap = max(4096, 4 * m)
    T = np.empty(cap)
    V = np.empty((cap, N_HIST))
    DL = np.empty((cap, N_HIST))
    DR = np.empty((cap, N_HIST))
    for i in range(m):
        T[i] = hist_t[i]
        for c in range(N_HIST):
            V[i, c] = hist_v[i, c]
            DL[i, c] = hist_d[i, c]
            DR[i, c] = hist_d[i, c]
    count = m  # the last initial sample is t = 0 and holds the present positions
    cursor = np.zeros(2, dtype=np.int64)
    work = np.empty((4, N_STATE))
    work_root = np.empty((4, N_STATE))
    y_root = np.empty(N_STATE)
    f_root = np.empty(N_STATE)
    e_root = np.empty(5)
    y = y0.copy()
    y1 = np.empty(N_STATE)
    f0 = np.empty(N_STATE)
    f1 = np.empty(N_STATE)
    aux0 = np.empty(N_AUX)
    aux1 = np.empty(N_AUX)
    aux_tmp = np.empty(N_AUX)
    e0 = np.empty(N_EV)
    e1 = np.empty(N_EV)
    # The derivatives of the initial history may jump at t = 0 (``u_dot0``, ``phi_dot0`` against its
    # last slope); the state-dependent delay carries that kink forward as a kink of the right-hand
    # side, so the time at which t - tau_n passes 0 is made a step end (event 4). The state's
    # first derivatives are continuous after t = 0 (the torsional stick stops the bit smoothly).
    kink_passed = False
    # Fixed breakpoints: the controller switch-on and, for the observer's constant delay, the
    # times at which it carries the t = 0 and switch-on kinks forward.
    fixed = np.empty(3)
    n_fixed = 0
    if ctrl[C_KIND] != KIND_OPEN and ctrl[C_SWITCH_ON] > 0.0:
        fixed[n_fixed] = ctrl[C_SWITCH_ON]
        n_fixed += 1
    if ctrl[C_KIND] == KIND_OBSERVER:
        fixed[n_fixed] = ctrl[C_OBS_DELAY]
        n_fixed += 1
        if ctrl[C_SWITCH_ON] > 0.0:
            fixed[n_fixed] = ctrl[C_SWITCH_ON] + ctrl[C_OBS_DELAY]
            n_fixed += 1
    fixed[:n_fixed] = np.sort(fixed[:n_fixed])
    fixed_ptr = 0
    hold = 0
    ax, to = ax0, to0
    omega0, v0, lam = par[P_OMEGA0], par[P_V0], par[P_LAM]
    t = 0.0
    n_out = t_out.shape[0]
    k_out = 0
    for c in range(N_INFO):
        info[c] = 0.0
    info[INFO_STATUS] = STATUS_OK
    t_on = ctrl[C_SWITCH_ON]
    on_logged = not (ctrl[C_KIND] != KIND_OPEN and t_on > 0.0)

    status = _rhs(t, y, ax, to, par, ctrl, T, V, DL, DR, count, cursor, par[P_TAU_N0], f0, aux0)
    if status != STATUS_OK:
        info[INFO_STATUS] = status
        info[INFO_T_STOP] = t
        for c in range(N_STATE):
            y_end[c] = y[c]
        return
    # the present derivatives at t = 0 (a jump against the history is allowed)
    DR[count - 1, H_U] = y[Y_U_DOT]
    DR[count - 1, H_PHI] = y[Y_PHI_DOT]
    for c in range(4):
        DR[count - 1, H_XHAT + c] = f0[Y_XHAT + c]
    while k_out < n_out and t_out[k_out] <= 0.0:
        _record(out, k_out, y, f0, y, f0, aux0, aux0, 0.0, 0.0, 0.0, ctrl)
        k_out += 1

    steps = 0
    while t < t_end - 1e-13 * max(1.0, t_end):
        hs = min(h, t_end - t)
        while fixed_ptr < n_fixed and fixed[fixed_ptr] <= t + 1e-13 * max(1.0, t):
            fixed_ptr += 1
        if fixed_ptr < n_fixed and fixed[fixed_ptr] < t + hs:
            hs = fixed[fixed_ptr] - t
        next_jump = math.inf if kink_passed else 0.0
        status = _rk4(t, y, f0, hs, ax, to, par, ctrl, T, V, DL, DR, count, cursor, aux0[A_TAU], aux0[A_TAU_RATE],
                      y1, aux_tmp, work)
        if status == STATUS_OK:
            status = _rhs(t + hs, y1, ax, to, par, ctrl, T, V, DL, DR, count, cursor, aux_tmp[A_TAU], f1, aux1)
        if status != STATUS_OK:
            info[INFO_STATUS] = status
            info[INFO_T_STOP] = t
            break
        _event_values(t, y, aux0, ax, to, par, next_jump, e0)
        _event_values(t + hs, y1, aux1, ax, to, par, next_jump, e1)
        fired = -1
        frac = 1.0
        for k in range(N_EV):
            if k == E_TORSIONAL and e0[k] <= 0.0 and e1[k] < 0.0 and hold == 0 and par[P_MODEL] != MODEL_AVERAGED:
                # The torsional switching surface was left into the forbidden side from the very
                # start of the step (a release whose rolling field points back into stick, or a
                # stuck bit whose string torque already exceeds the bound): switch at once.
                frac = 0.0
                fired = k
                break
            if e0[k] > 0.0 and e1[k] <= 0.0:
                # Illinois: first on the step's cubic Hermite dense output (one right-hand side per
                # trial) down to a bracket of 1e-4 of the step, then, once that bracket is
                # confirmed on the re-integrated step, on the re-integrated step itself to full
                # precision (the located time is that of the RK4 solution, as without the first stage)
                a, b = 0.0, 1.0
                fa, fb = e0[k], e1[k]
                side = 0
                dense = True
                for _ in range(200):
                    if dense and b - a <= 1e-4:
                        dense = False
                        side = 0
                        ta = e0[k] if a == 0.0 else _event_on_step(
                            a, k, t, y, f0, hs, ax, to, par, ctrl, T, V, DL, DR, count, cursor, aux0[A_TAU],
                            aux0[A_TAU_RATE], next_jump, y_root, f_root, aux_tmp, work_root, e_root)
                        tb = e1[k] if b == 1.0 else _event_on_step(
                            b, k, t, y, f0, hs, ax, to, par, ctrl, T, V, DL, DR, count, cursor, aux0[A_TAU],
                            aux0[A_TAU_RATE], next_jump, y_root, f_root, aux_tmp, work_root, e_root)
                        if ta > 0.0 and tb <= 0.0:
                            fa, fb = ta, tb
                        else:  # the dense output misplaced the root: the whole step again
                            a, b, fa, fb = 0.0, 1.0, e0[k], e1[k]
                    c_ = (a * fb - b * fa) / (fb - fa)
                    if not (c_ > a and c_ < b):
                        c_ = 0.5 * (a + b)
                    if dense:
                        fc = _event_on_dense_output(c_, k, t, y, f0, y1, f1, hs, ax, to, par, ctrl, T, V,
                                                    DL, DR, count, cursor, aux0[A_TAU], aux0[A_TAU_RATE],
                                                    next_jump, y_root, f_root, aux_tmp, e_root)
                    else:
                        fc = _event_on_step(c_, k, t, y, f0, hs, ax, to, par, ctrl, T, V, DL, DR, count,
                                            cursor, aux0[A_TAU], aux0[A_TAU_RATE], next_jump, y_root, f_root,
                                            aux_tmp, work_root, e_root)
                    if fc > 0.0:
                        a, fa = c_, fc
                        if side == -1:
                            fb *= 0.5
                        side = -1
                    else:
                        b, fb = c_, fc
                        if side == 1:
                            fa *= 0.5
                        side = 1
                    if not dense and (b - a) * hs <= event_tol * max(1.0, t):
                        break
                if b < frac:
                    frac = b
                    fired = k
        if hold > 0:
            hold -= 1
        if fired == E_TORSIONAL and frac == 0.0:
            hold = 1  # a switch at the step start: stay one full step in the new mode (no switching back at a tangency)
        if fired >= 0:
            hs = frac * hs
            _rk4(t, y, f0, hs, ax, to, par, ctrl, T, V, DL, DR, count, cursor, aux0[A_TAU], aux0[A_TAU_RATE], y1,
                 aux_tmp, work)
            _rhs(t + hs, y1, ax, to, par, ctrl, T, V, DL, DR, count, cursor, aux_tmp[A_TAU], f1, aux1)
        t_new = t + hs
        # outputs inside (t, t_new]
        while k_out < n_out and t_out[k_out] <= t_new + 1e-12 * max(1.0, t_new):
            _record(out, k_out, y, f0, y1, f1, aux0, aux1, t, t_new, t_out[k_out], ctrl)
            k_out += 1
        # time spent in stick phases
        if to == TO_STUCK:
            info[INFO_TORSIONAL_STICK_TIME] += hs
        if ax == AX_STICK:
            info[INFO_AXIAL_STICK_TIME] += hs
        if aux1[A_TAU] > info[INFO_MAX_DELAY]:
            info[INFO_MAX_DELAY] = aux1[A_TAU]
        # switch modes at the located event
        jump_u = y1[Y_U_DOT]
        if fired == E_BOUNCE:
            info[INFO_STATUS] = STATUS_BOUNCE
            info[INFO_T_STOP] = t_new
            _log(ev_t, ev_c, info, t_new, EV_BOUNCE)
            for c in range(N_STATE):
                y[c] = y1[c]
            t = t_new
            break
        if fired == E_TORSIONAL and par[P_MODEL] == MODEL_AVERAGED:
            info[INFO_STATUS] = STATUS_AVERAGED_STICK
            info[INFO_T_STOP] = t_new
            for c in range(N_STATE):
                y[c] = y1[c]
            t = t_new
            break
        if fired == E_DELAY_KINK:
            kink_passed = True
        elif fired == E_TORSIONAL:
            y1[Y_PHI_DOT] = -omega0
            if to == TO_ROLL:
                if aux1[A_SLIP_MARGIN] >= 0.0:  # slip would turn the bit backwards: the rock holds it
                    to = TO_STUCK
                    _log(ev_t, ev_c, info, t_new, EV_TORSIONAL_STICK_START)
                # else the bit only touched zero speed and accelerates again at once
            else:  # slip would accelerate the bit: it turns again
                to = TO_ROLL
                _log(ev_t, ev_c, info, t_new, EV_TORSIONAL_STICK_END)
        elif fired == E_AXIAL or fired == E_AXIAL_UPPER:
            if ax == AX_SLIP:
                y1[Y_U_DOT] = -v0
                new = _axial_mode_at_stick_speed(aux1[A_LAMBDA_G], lam)
                if new == AX_STICK:
                    _log(ev_t, ev_c, info, t_new, EV_AXIAL_STICK_START)
                elif new == AX_UP:
                    _log(ev_t, ev_c, info, t_new, EV_LIFT_START)
                ax = new
            elif ax == AX_STICK:
                _log(ev_t, ev_c, info, t_new, EV_AXIAL_STICK_END)
                if fired == E_AXIAL:
                    ax = AX_SLIP
                else:
                    ax = AX_UP
                    _log(ev_t, ev_c, info, t_new, EV_LIFT_START)
            else:
                y1[Y_U_DOT] = -v0
                new = _axial_mode_at_stick_speed(aux1[A_LAMBDA_G], lam)
                if new != AX_UP:
                    _log(ev_t, ev_c, info, t_new, EV_LIFT_END)
                    if new == AX_STICK:
                        _log(ev_t, ev_c, info, t_new, EV_AXIAL_STICK_START)
                ax = new
        switched_on_now = False
        if not on_logged and t_new >= t_on:
            on_logged = True
            switched_on_now = True
            _log(ev_t, ev_c, info, t_new, EV_CONTROLLER_ON)
        # append the history sample (left derivative before any switch, right after); a zero-length
        # step (a switch at the step start) keeps the last sample, whose right derivative is reset below
        if hs > 0.0:
            if count == cap:
                s_min = t_new - aux1[A_TAU]  # the oldest time still read: the delay, and the observer's
                if ctrl[C_KIND] == KIND_OBSERVER:
                    s_min = min(s_min, t_new - ctrl[C_OBS_DELAY])
                keep = max(0, locate(T, count, s_min, 0) - 2)
                if keep > cap // 4:
                    count = compact(T, V, DL, DR, count, keep)
                    cursor[CURSOR_DELAY] = max(0, cursor[CURSOR_DELAY] - keep)
                    cursor[CURSOR_OBSERVER] = max(0, cursor[CURSOR_OBSERVER] - keep)
                else:
                    cap2 = 2 * cap
                    T2 = np.empty(cap2)
                    V2 = np.empty((cap2, N_HIST))
                    DL2 = np.empty((cap2, N_HIST))
                    DR2 = np.empty((cap2, N_HIST))
                    T2[:count] = T[:count]
                    V2[:count] = V[:count]
                    DL2[:count] = DL[:count]
                    DR2[:count] = DR[:count]
                    T, V, DL, DR, cap = T2, V2, DL2, DR2, cap2
            T[count] = t_new
            V[count, H_U] = y1[Y_U]
            V[count, H_PHI] = y1[Y_PHI]
            DL[count, H_U] = jump_u
            DL[count, H_PHI] = f1[Y_PHI]
            for c in range(4):
                V[count, H_XHAT + c] = y1[Y_XHAT + c]
                DL[count, H_XHAT + c] = f1[Y_XHAT + c]
            count += 1
        for c in range(N_STATE):
            y[c] = y1[c]
        t = t_new
        if fired < 0 and not switched_on_now:
            # no switch: the end-of-step derivative is the next step's first stage (FSAL)
            for c in range(N_STATE):
                f0[c] = f1[c]
            for c in range(N_AUX):
                aux0[c] = aux1[c]
        else:
            status = _rhs(t, y, ax, to, par, ctrl, T, V, DL, DR, count, cursor, aux1[A_TAU], f0, aux0)
            if status != STATUS_OK:
                info[INFO_STATUS] = status
                info[INFO_T_STOP] = t
                break
        DR[count - 1, H_U] = y[Y_U_DOT]
        DR[count - 1, H_PHI] = y[Y_PHI_DOT]
        for c in range(4):
            DR[count - 1, H_XHAT + c] = f0[Y_XHAT + c]
        steps += 1
    else:
        info[INFO_T_STOP] = t
    if info[INFO_STATUS] != STATUS_OK and k_out < n_out:
        # mark the rest of the output as not reached: the caller masks it using t_stop
        for k in range(k_out, n_out):
            for c in range(N_FIELDS):
                out[k, c] = 0.0
    info[INFO_STEPS] = steps
    for c in range(N_STATE):
        y_end[c] = y[c]


@nb.njit(cache=True)
def _record(out, k, ya, fa, yb, fb, auxa, auxb, ta, tb, s, ctrl):
    """Output at time s in [ta, tb] by cubic Hermite (state) and linear (algebraic) interpolation;
    the top-drive torque from the interpolated state by :func:`_feedback_torque`."""
    h = tb - ta
    if h <= 0.0:
        r = 1.0
    else:
        r = (s - ta) / h
    c0, c1, c2, c3 = hermite_weights(r, h)
    for q in range(6):
        out[k, O_U + q] = c0 * ya[Y_U + q] + c1 * fa[Y_U + q] + c2 * yb[Y_U + q] + c3 * fb[Y_U + q]
    for q in range(4):
        out[k, O_XHAT + q] = c0 * ya[Y_XHAT + q] + c1 * fa[Y_XHAT + q] + c2 * yb[Y_XHAT + q] + c3 * fb[Y_XHAT + q]
    out[k, O_G] = (1.0 - r) * auxa[A_G] + r * auxb[A_G]
    out[k, O_TAU_N] = (1.0 - r) * auxa[A_TAU] + r * auxb[A_TAU]
    out[k, O_DEPTH] = (1.0 - r) * auxa[A_DEPTH] + r * auxb[A_DEPTH]
    out[k, O_BIT_TORQUE] = (1.0 - r) * auxa[A_BIT_TORQUE] + r * auxb[A_BIT_TORQUE]
    out[k, O_TORQUE] = ctrl[C_FEEDFORWARD] + _feedback_torque(ctrl, s, out[k, O_PHI], out[k, O_PHI_DOT],
                                                              out[k, O_THETA], out[k, O_THETA_DOT],
                                                              out[k, O_XHAT:O_XHAT + 4])


@nb.njit(cache=True, parallel=True)
def run_batch(PAR, CTRL, HT, HV, HD, Y0, AX0, TO0, t_end, H, event_tol, t_out, OUT, EVT, EVC, INFO, YEND):
    """Advance every trajectory of a batch in parallel (each exactly as :func:`run_one` alone)."""
    for b in nb.prange(PAR.shape[0]):
        run_one(PAR[b], CTRL[b], HT[b], HV[b], HD[b], Y0[b], AX0[b], TO0[b], t_end, H[b], event_tol, t_out, OUT[b],
                EVT[b], EVC[b], INFO[b], YEND[b])
