"""Averaging of the axial limit cycle into an apparent velocity-weakening torque, (23)-(24).

Over one period of the axial limit cycle the contact term ``(lambda/v0b) g`` has the mean

    <(lambda/v0b) g>_a  ~=  A(gammab, etab) (taub_n - taub_n^crit)            (23)-(24)

(fast time; ``v0 tau_n = v0b taub_n`` makes ``A`` the same in slow time). The slope ``A`` is
fitted to the means computed on a range of delays; the fitted line's zero crossing must fall
near the critical delay of (22), the paper's own observation, which this module reports.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .._checks import check_real
from ..errors import ArgumentError, ArgumentTypeError, NoAxialLimitCycleError
from ..params import DrillingParameters
from ._axial_kernel import EXTRAPOLATED, SETTLED, batch_mean_contact
from .axial import (
    EXTRAPOLATION_PERIODS,
    EXTRAPOLATION_TOL,
    KICK,
    MAX_CYCLES,
    PERIOD_TOL,
    _capacities,
    _check_cycle_arguments,
    axial_critical_delay,
    axial_limit_cycle,
)

__all__ = [
    "AveragedCoefficients",
    "averaged_contact",
    "averaged_coefficients",
    "fast_time_averaged_coefficients",
    "default_fit_delays",
]

#: Delays of the fit: from 2 to 18 fast-time units above the critical delay, 9 points. The
#: onset region just above the critical delay bends away from the line (see Fig. 6).
_FIT_OFFSETS = np.linspace(2.0, 18.0, 9)


@dataclass(frozen=True)
class AveragedCoefficients:
    """The averaged contact law (24) for one ``(gammab, etab)``.

    Attributes
    ----------
    A : slope of the averaged ``(lambda/v0b) g`` against the delay (same in both time scales).
    tau_bar_crit : critical fast-time delay of (22) (``axial_critical_delay``).
    tau_crit : the same in slow time, ``tau_bar_crit/sqrt(n psi)``; ``nan`` when unknown.
    fit_zero : where the fitted line crosses zero (fast time): agrees with ``tau_bar_crit``
        within a few per cent.
    delays, mean_contact : the fast-time delays of the fit and the averages found there.
    periods : the limit-cycle periods at those delays (extrapolated, see :func:`averaged_contact`).
    fit_rms : root-mean-square residual of the linear fit.
    """

    gamma_bar: float
    eta_bar: float
    A: float
    tau_bar_crit: float
    fit_zero: float
    fit_rms: float
    delays: np.ndarray = field(repr=False)
    mean_contact: np.ndarray = field(repr=False)
    periods: np.ndarray = field(repr=False)
    sqrt_npsi: float = math.nan

    @property
    def tau_crit(self) -> float:
        """Critical delay in slow time (needs ``sqrt_npsi``)."""
        return self.tau_bar_crit / self.sqrt_npsi

    def with_time_scale(self, sqrt_npsi: float) -> AveragedCoefficients:
        """The same coefficients with the slow/fast time ratio ``sqrt(n psi)`` attached."""
        return dataclasses.replace(self, sqrt_npsi=float(sqrt_npsi))


@lru_cache(maxsize=256)
def _fit_delays(gamma_bar: float, eta_bar: float) -> tuple[float, ...]:
    return tuple(float(d) for d in axial_critical_delay(gamma_bar, eta_bar) + _FIT_OFFSETS)


def default_fit_delays(gamma_bar: float, eta_bar: float) -> np.ndarray:
    """The fast-time delays on which :func:`averaged_coefficients` fits its line.

    Parameters
    ----------
    gamma_bar, eta_bar : float
        The fast-time damping and stiffness of (19).

    Returns
    -------
    ndarray
        Fast-time delays, increasing, all above the axial critical delay of (22).
    """
    return np.array(_fit_delays(float(gamma_bar), float(eta_bar)))


def averaged_contact(eta_bar2: float, gamma_bar: float, delays, *, step: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
    """Mean of ``(lambda/v0b) g`` over the limit cycle at each fast-time delay (Fig. 6), and the periods.

    The limit cycles are those of :func:`~stickslip_ctrl.analysis.axial.axial_limit_cycle` (its
    defaults, with the RK4 ``step``), computed by the compiled integrator for all delays at once
    and in parallel. The approach to the cycle is geometric (one real Floquet multiplier, about
    0.89 per cycle here), so each run stops as soon as the Aitken extrapolations of its periods and
    mean contacts settle to 1e-8 (relative), in about half the cycles the period tolerance alone
    needs; the values returned are those limits, within 1e-7 of runs settled to a period tolerance
    of 1e-13 on the tested grid (+-20 % on psi, eta, gamma) (``benchmarks/analysis.py`` prints the
    cost of a new ``(gammab, etab)``). A delay whose run fails is run again through :func:`axial_limit_cycle`,
    which raises the named error with its evidence.

    Parameters
    ----------
    eta_bar2, gamma_bar : float
        The fast-time ``etab^2 > 0`` and ``gammab >= 0`` of (19).
    delays : array_like
        Fast-time delays ``taub_n > 0``.
    step : float
        The RK4 step in fast time.

    Returns
    -------
    mean_contact, periods : ndarray
        The cycle average of ``(lambda/v0b) g`` and the cycle's period at each delay.

    Raises
    ------
    ArgumentError
        ``delays`` empty or not finite.
    NumericalError
        A limit cycle that does not settle, or a bit bounce (the named errors of
        :func:`~stickslip_ctrl.analysis.axial.axial_limit_cycle`).
    """
    delays = np.atleast_1d(np.asarray(delays, dtype=float))
    if delays.ndim != 1 or delays.size == 0 or not np.all(np.isfinite(delays)):
        raise ArgumentError("delays must be a non-empty 1-D array of finite fast-time delays")
    eta_bar2, gamma_bar, step = float(eta_bar2), float(gamma_bar), float(step)
    for tau in delays:  # the argument checks of a single cycle (step, critical delay), before any run
        _check_cycle_arguments(eta_bar2, gamma_bar, float(tau), math.inf, step, MAX_CYCLES)
    periods, means, statuses, _ = _limit_cycle_runs(eta_bar2, gamma_bar, delays, step)
    for tau, status in zip(delays, statuses, strict=True):
        if status not in (SETTLED, EXTRAPOLATED):
            axial_limit_cycle(eta_bar2, gamma_bar, float(tau), step=step)  # raises with the evidence
    return means, periods


def _limit_cycle_runs(
    eta_bar2: float,
    gamma_bar: float,
    delays: np.ndarray,
    step: float,
    *,
    period_tol: float = PERIOD_TOL,
    extrapolation_tol: float = EXTRAPOLATION_TOL,
):
    """The compiled runs of :func:`averaged_contact` (arrays sized by ``_capacities``, the history
    keeping the cycles the extrapolation reads): ``(periods, means, statuses, cycles)`` per delay.
    ``extrapolation_tol = 0`` runs to ``period_tol`` alone."""
    sizes = [_capacities(float(tau), eta_bar2, step, MAX_CYCLES, EXTRAPOLATION_PERIODS) for tau in delays]
    t_end, keep, size, log = (np.array(column) for column in zip(*sizes, strict=True))
    return batch_mean_contact(
        eta_bar2 + 1.0,
        gamma_bar,
        np.asarray(delays, dtype=float),
        math.inf,
        step,
        t_end,
        KICK,
        period_tol,
        keep,
        size.astype(np.int64),
        int(log[0]),
        extrapolation_tol,
    )


@lru_cache(maxsize=64)
def _coefficients(gamma_bar: float, eta_bar: float, delays: tuple[float, ...], step: float) -> AveragedCoefficients:
    critical = axial_critical_delay(gamma_bar, eta_bar)
    x = np.array(delays)
    means, periods = averaged_contact(eta_bar**2, gamma_bar, x, step=step)
    slope, intercept = np.polyfit(x, means, 1)
    rms = float(np.sqrt(np.mean((means - (slope * x + intercept)) ** 2)))
    for arr in (x, means, periods):
        arr.setflags(write=False)
    return AveragedCoefficients(
        gamma_bar=gamma_bar,
        eta_bar=eta_bar,
        A=float(slope),
        tau_bar_crit=critical,
        fit_zero=float(-intercept / slope),
        fit_rms=rms,
        delays=x,
        mean_contact=means,
        periods=periods,
    )


def fast_time_averaged_coefficients(
    gamma_bar: float, eta_bar: float, *, delays=None, step: float = 0.02
) -> AveragedCoefficients:
    """``A`` and the critical delay of (24) from the fast-time ``gammab >= 0``, ``etab > 0`` (cached).

    The slope ``A`` is the least-squares line through the limit-cycle averages at ``delays``
    (fast time; default :func:`default_fit_delays`), each limit cycle computed with the RK4
    step ``step``. The slow-time ``tau_crit`` needs :meth:`AveragedCoefficients.with_time_scale`.

    Parameters
    ----------
    gamma_bar, eta_bar : float
        The fast-time damping (``>= 0``) and stiffness (``> 0``) of (19).
    delays : array_like, optional
        The fast-time delays of the fit.
    step : float
        The RK4 step in fast time.

    Returns
    -------
    AveragedCoefficients
        ``A`` and the fast-time critical delay, with the fit's residual.

    Raises
    ------
    NoAxialLimitCycleError
        The axial equilibrium is stable at the fit's delays: no limit cycle to average.
    """
    gamma_bar = check_real("gamma_bar", gamma_bar, nonnegative=True)
    eta_bar = check_real("eta_bar", eta_bar, positive=True)
    step = check_real("step", step, positive=True)
    if delays is None:
        if math.isinf(axial_critical_delay(gamma_bar, eta_bar)):
            raise NoAxialLimitCycleError(
                f"no axial stick-slip limit cycle at gamma_bar = {gamma_bar:.4g}, eta_bar = {eta_bar:.4g}: the axial "
                "equilibrium (22) is stable at every delay (the axial damping is too strong for the bit to vibrate "
                "axially at any rotation speed), so the averaging of Section III has nothing to average and the "
                "design model (32)-(35) is undefined here",
                gamma_bar=gamma_bar,
                eta_bar=eta_bar,
            )
        delays = _fit_delays(float(gamma_bar), float(eta_bar))
    else:
        delays = tuple(float(d) for d in np.atleast_1d(np.asarray(delays, dtype=float)))
    if len(delays) < 2:
        raise ArgumentError("delays must hold at least two fast-time delays to fit a line")
    return _coefficients(float(gamma_bar), float(eta_bar), delays, float(step))


def averaged_coefficients(params: DrillingParameters, *, delays=None, step: float = 0.02) -> AveragedCoefficients:
    """``A`` and ``tau_n^crit`` of (24) for ``params`` (cached per ``(gammab, etab)``).

    See :func:`fast_time_averaged_coefficients`; the result carries ``sqrt(n psi)`` so that
    ``tau_crit`` is in slow time.

    Parameters
    ----------
    params : DrillingParameters
        The scaled parameters.
    delays : array_like, optional
        The fast-time delays of the fit.
    step : float
        The RK4 step in fast time.

    Returns
    -------
    AveragedCoefficients
        ``A`` and ``tau_crit`` in slow time.

    Raises
    ------
    NoAxialLimitCycleError
        No axial limit cycle for these parameters.
    """
    if not isinstance(params, DrillingParameters):
        raise ArgumentTypeError(f"params must be DrillingParameters, got {type(params).__name__}")
    coefficients = fast_time_averaged_coefficients(params.gamma_bar, params.eta_bar, delays=delays, step=step)
    return coefficients.with_time_scale(params.sqrt_npsi)
