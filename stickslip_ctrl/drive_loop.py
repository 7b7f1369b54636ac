"""The linear loop of a law as a top drive runs it, and the latency it can bear.

A sampled drive (:class:`~stickslip_ctrl.simulate.TopDrive`) reads the measurements at the
instants ``k h``, computes the command from the sample ``latency`` back and holds it; its torque
follows through a first-order lag. :func:`drive_loop` writes that loop on the design model
(32)-(34) as a delay equation: the measurements delayed by ``d = latency + h / 2`` (the
zero-order hold's mean delay, the standard continuous approximation of sampling; exact for the
latency alone) and the lag as a state ``r`` of its own,

``x' = A0 x + A1 x(t - tau) + B r``, ``r' = (u - r) / T`` (``r = u`` without a lag),

with ``u = F x(t - d)`` for a state feedback, and for a law on the surface measurements
``m = M x`` (:meth:`~stickslip_ctrl.simulate.MeasurementLaw.as_linear`: the observer (42), the
baselines, any :class:`~stickslip_ctrl.simulate.LinearController`)
``x_c' = A_c x_c + A_c1 x_c(t - tau_c) + B_c M x(t - d) + E_c r`` and
``u = C_c x_c + D_c M x(t - d)``: the controller runs on delayed measurements and is fed the torque
the drive applies. :func:`latency_margin` is the largest further measurement delay the loop
stays stable under (its spectral abscissa below zero, a rotation-neutral law's root at ``s = 0``
left out), the limit the simulator's latency meets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .analysis.torsional import TorsionalDesignModel
from .dde import LinearDDE
from .errors import ArgumentError, ArgumentTypeError
from .simulate import MEASUREMENT_OUTPUTS, MeasurementLaw, StateFeedback, TopDrive, TorqueLaw

__all__ = ["drive_loop", "latency_margin", "LatencyMargin", "measurement_delay"]

#: delays scanned per unit of :func:`latency_margin`'s ``max_delay`` before the bisection
SCAN_POINTS = 48


def measurement_delay(top_drive: TopDrive | None) -> float:
    """``latency + h / 2`` of a sampled drive (0 for a continuous one or none): the delay of :func:`drive_loop`.

    Parameters
    ----------
    top_drive : TopDrive or None

    Returns
    -------
    float
    """
    if top_drive is None or top_drive.sample_period is None:
        return 0.0
    return top_drive.latency + 0.5 * top_drive.sample_period


def drive_loop(
    model: TorsionalDesignModel,
    law: TorqueLaw,
    top_drive: TopDrive | None = None,
    *,
    extra_delay: float = 0.0,
    string=None,
) -> LinearDDE:
    """The loop of ``law`` on ``model`` as ``top_drive`` runs it (module docstring).

    Parameters
    ----------
    model : TorsionalDesignModel
    law : TorqueLaw
        A state feedback or a law on the surface measurements (a scheduled law at ``model``'s plant).
    top_drive : TopDrive, optional
        Its control period, latency and lag (default none: the law's own loop).
    extra_delay : float
        A further measurement delay (>= 0).
    string : StringChain, ScaledString or StringDesignModel, optional
        The loop on an ``N``-element string
        (:func:`~stickslip_ctrl.analysis.string_model.string_design_model`): ``x`` then has
        ``2 N + 2`` states, a state feedback reads the bit's and the top drive's, a law on the
        measurements the top drive's and the top element's torque. Default the paper's string.

    Returns
    -------
    LinearDDE
        On ``[x; x_c]`` and, with a lag, the applied torque ``r`` last.

    Raises
    ------
    ArgumentTypeError
        A law of another kind, or a top drive that is not a :class:`TopDrive`.
    ArgumentError
        A negative extra delay.
    """
    if top_drive is not None and not isinstance(top_drive, TopDrive):
        raise ArgumentTypeError(f"top_drive must be a TopDrive or None, got {type(top_drive).__name__}")
    if not (isinstance(extra_delay, (int, float)) and math.isfinite(extra_delay) and extra_delay >= 0):
        raise ArgumentError(f"extra_delay must be a finite number >= 0, got {extra_delay!r}")
    law = law.for_plant(model.params)
    delay = measurement_delay(top_drive) + float(extra_delay)
    lag = 0.0 if top_drive is None else top_drive.torque_lag
    plant, M, bit_state = _plant(model, string)
    if isinstance(law, StateFeedback):
        controller = (
            np.zeros((0, 0)),
            np.zeros((0, plant.dimension)),
            np.zeros((0, 1)),
            np.zeros((1, 0)),
            np.atleast_2d(law.F) @ bit_state,
            None,
        )
    elif isinstance(law, MeasurementLaw):
        lin = law.as_linear()
        controller = (lin.A, lin.B @ M, lin.E[:, None], lin.C, lin.D @ M, (lin.A_delayed, lin.delay))
    else:
        raise ArgumentTypeError(
            f"drive_loop knows state feedback and laws on the measurements, got {type(law).__name__}"
        )
    return _assembled(plant, controller, delay, lag)


def _plant(model: TorsionalDesignModel, string):
    """``(plant, measurement matrix, bit-state matrix)`` of the one-mode model or of ``string``."""
    if string is None:
        return model.system, MEASUREMENT_OUTPUTS, np.eye(4)
    from .analysis.string_model import StringDesignModel, string_design_model

    on_string = string if isinstance(string, StringDesignModel) else string_design_model(model, string)
    return on_string.system, on_string.measurements, on_string.bit_state


def _assembled(plant: LinearDDE, controller, delay: float, lag: float) -> LinearDDE:
    """The loop's ``{delay: matrix}`` terms: ``controller = (A_c, B_c M, E_c, C_c, D_c M, own delayed term)``."""
    A_c, from_x, from_torque, C_c, direct, own = controller
    d, nc = plant.dimension, A_c.shape[0]
    n = d + nc + (1 if lag > 0 else 0)
    x, xc, r = slice(0, d), slice(d, d + nc), slice(d + nc, n)
    terms: dict[float, np.ndarray] = {}

    def add(tau, rows, cols, block):
        terms.setdefault(float(tau), np.zeros((n, n)))[rows, cols] += block

    add(0.0, x, x, plant.A0)
    for Ak, tau in plant.delays:
        add(tau, x, x, Ak)
    add(0.0, xc, xc, A_c)
    add(delay, xc, x, from_x)
    if own is not None and np.any(own[0]):
        add(own[1], xc, xc, own[0])
    # the applied torque: the lag's state, or the command itself
    if lag > 0:
        add(0.0, x, r, plant.B)
        add(0.0, xc, r, from_torque)
        add(0.0, r, r, -np.eye(1) / lag)
        add(delay, r, x, direct / lag)
        add(0.0, r, xc, C_c / lag)
    else:
        for rows, into in ((x, plant.B), (xc, from_torque)):
            add(delay, rows, x, into @ direct)
            add(0.0, rows, xc, into @ C_c)
    A0 = terms.pop(0.0)
    return LinearDDE(A0, [(Ak, tau) for tau, Ak in sorted(terms.items()) if np.any(Ak)])


@dataclass(frozen=True)
class LatencyMargin:
    """The outcome of :func:`latency_margin`.

    Attributes
    ----------
    margin : float
        The largest further measurement delay with a stable loop (``inf``: none up to
        ``max_delay``; 0: the loop is not stable without one).
    abscissa : float
        The loop's abscissa without a further delay.
    max_delay : float
        How far the scan went.
    """

    margin: float
    abscissa: float
    max_delay: float


def latency_margin(
    model: TorsionalDesignModel,
    law: TorqueLaw,
    top_drive: TopDrive | None = None,
    *,
    max_delay: float = 2.0,
    tol: float = 1e-6,
) -> LatencyMargin:
    """The largest further measurement delay under which :func:`drive_loop` stays stable.

    A scan of ``SCAN_POINTS`` delays on ``[0, max_delay]`` finds the first at which the abscissa
    is not negative (a root crossing the imaginary axis), and bisection refines it to ``tol``.

    Parameters
    ----------
    model : TorsionalDesignModel
    law : TorqueLaw
    top_drive : TopDrive, optional
        The drive whose own delay and lag the loop already has.
    max_delay : float
        The scan's end (> 0, scaled time).
    tol : float
        The bisection's tolerance (> 0).

    Returns
    -------
    LatencyMargin

    Raises
    ------
    ArgumentError
        A non-positive ``max_delay`` or ``tol``.
    """
    if not (max_delay > 0 and tol > 0):
        raise ArgumentError(f"max_delay and tol must be > 0, got {max_delay!r} and {tol!r}")

    from .verdict import neutral_free_abscissa

    def abscissa(extra):  # without a rotation-neutral law's root at s = 0
        loop = drive_loop(model, law, top_drive, extra_delay=extra)
        return neutral_free_abscissa(_in_error_coordinates(loop, law, model.system.dimension)).abscissa

    start = abscissa(0.0)
    if not start < 0:
        return LatencyMargin(0.0, start, max_delay)
    stable = 0.0
    for extra in np.linspace(0.0, max_delay, SCAN_POINTS + 1)[1:]:
        if not abscissa(float(extra)) < 0:
            low, high = stable, float(extra)
            while high - low > tol:
                mid = 0.5 * (low + high)
                low, high = (mid, high) if abscissa(mid) < 0 else (low, mid)
            return LatencyMargin(low, start, max_delay)
        stable = float(extra)
    return LatencyMargin(math.inf, start, max_delay)


def _in_error_coordinates(loop: LinearDDE, law: TorqueLaw, d: int) -> LinearDDE:
    """An observer's loop on ``[x; x - x_hat]`` instead of ``[x; x_hat]`` (further states kept).

    A similarity, so the spectrum is the same; but with large observer gains the ``[x; x_hat]``
    matrices are far from normal and the collocation of a near-multiple root of the designed loop
    does not converge there, while in the error coordinates the loop without delay is block
    triangular (the separation principle) and its roots are found.
    """
    if not law.estimates_state or loop.dimension < 2 * d:
        return loop
    T = np.eye(loop.dimension)
    T[d : 2 * d, :d] = np.eye(d)
    T[d : 2 * d, d : 2 * d] = -np.eye(d)  # T is its own inverse
    return LinearDDE(T @ loop.A0 @ T, [(T @ Ak @ T, tau) for Ak, tau in loop.delays])
