"""Figures 4-7 of the paper. Each function returns a :class:`matplotlib.figure.Figure`.

The figures are built on ``Figure`` objects directly (no pyplot state), so they work in
scripts, notebooks and headless CI alike. A one-panel figure draws on ``ax=`` when given (an
axes of the caller's figure, as matplotlib-based libraries do), a several-panel one into
``fig=``. The data behind each figure comes from the public analysis functions; tests check
those, not the pixels.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from .._figures import axes_for, panels_for
from ..params import DrillingParameters, besselink2016
from .averaging import fast_time_averaged_coefficients
from .axial import axial_limit_cycle, axial_stability_chart
from .torsional import averaged_torques

__all__ = ["fig4_stability_chart", "fig5_axial_limit_cycle", "fig6_averaged_contact", "fig7_averaged_torques"]


def stability_mask(chart, taus: np.ndarray) -> np.ndarray:
    """``mask[i, j]`` is True where ``(taus[j], chart.eta_bar2[i])`` is stable."""
    mask = np.zeros((chart.eta_bar2.size, taus.size), bool)
    for i, intervals in enumerate(chart.stable_intervals):
        for lo, hi in intervals:
            mask[i] |= (taus > lo) & (taus < hi)
    return mask


def fig4_stability_chart(
    gamma_bars=(0.0, 0.2, 0.4, 0.6), *, tau_max: float = 40.0, eta_bar2_max: float = 2.0, points: int = 300, ax=None
) -> Figure:
    """Fig. 4: stability of the axial equilibrium (22) in the ``(taub_n, etab^2)`` plane.

    Parameters
    ----------
    gamma_bars : sequence of float
        The dampings to chart, one curve each.
    tau_max, eta_bar2_max : float
        The chart's extent.
    points : int
        Grid points in ``etab^2``.
    ax : matplotlib Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = axes_for(ax, (8, 4.5))
    taus = np.linspace(0.0, tau_max, 800)
    for k, gamma_bar in enumerate(gamma_bars):
        chart = axial_stability_chart(gamma_bar, tau_max=tau_max, eta_bar2_max=eta_bar2_max, points=points)
        mask = stability_mask(chart, taus)
        if k == 0:
            ax.contourf(taus, chart.eta_bar2, mask.astype(float), levels=[0.5, 1.5], colors=["0.8"])
        ax.contour(taus, chart.eta_bar2, mask.astype(float), levels=[0.5], colors=[f"C{k}"], linewidths=1.2)
        ax.plot([], [], color=f"C{k}", label=rf"$\bar\gamma = {gamma_bar:g}$")
    ax.set_xlabel(r"delay $\bar\tau_n$")
    ax.set_ylabel(r"stiffness $\bar\eta^2$")
    ax.set_title("Fig. 4: axial stability (grey: stable for the first damping)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)  # beside the chart, off the data
    return fig


def fig5_axial_limit_cycle(
    params: DrillingParameters | None = None,
    *,
    eta_bar2: float = 0.1,
    gamma_bar: float = 0.05,
    tau_bar_n: float = 10.0,
    fig=None,
) -> Figure:
    """Fig. 5: one period of the axial stick-slip limit cycle: ``u~``, ``delta`` and ``g``.

    Parameters
    ----------
    params : DrillingParameters, optional
        Its ``lambda/v0b`` saturates the contact (default: none).
    eta_bar2, gamma_bar, tau_bar_n : float
        The fast-time parameters of the cycle.
    fig : matplotlib Figure, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    params = params or besselink2016()
    cycle = axial_limit_cycle(eta_bar2, gamma_bar, tau_bar_n, lam_over_v0_bar=params.lam / params.v0_bar)
    fig, axes = panels_for(fig, 3, (7, 6), sharex=True)
    axes[0].plot(cycle.t, cycle.u)
    axes[0].set_ylabel(r"$\tilde u$")
    axes[1].plot(cycle.t, cycle.delta)
    axes[1].set_ylabel(r"$\delta$")
    axes[2].plot(cycle.t, cycle.g)
    axes[2].set_ylabel(r"$g$")
    axes[2].set_xlabel(r"fast time $\bar\tau$ from the start of the stick phase")
    axes[0].set_title(f"Fig. 5: axial limit cycle, period {cycle.period:.4g} (paper 11.95)")
    return fig


def fig6_averaged_contact(eta_bar2: float = 0.1, gamma_bars=(0.05, 0.2, 0.4), *, delays=None, ax=None) -> Figure:
    """Fig. 6: the average of ``(lambda/v0b) g`` over the limit cycle against the delay, with the fitted lines.

    Parameters
    ----------
    eta_bar2 : float
        The fast-time ``etab^2``.
    gamma_bars : sequence of float
        The dampings, one curve each.
    delays : array_like, optional
        The fast-time delays (default: a grid over each curve's unstable range).
    ax : matplotlib Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = axes_for(ax, (7, 4.5))
    eta_bar = math.sqrt(eta_bar2)
    for k, gamma_bar in enumerate(gamma_bars):
        coefficients = fast_time_averaged_coefficients(gamma_bar, eta_bar, delays=delays)
        x = np.asarray(coefficients.delays)
        ax.plot(
            x,
            coefficients.mean_contact,
            "o",
            color=f"C{k}",
            label=rf"$\bar\gamma = {gamma_bar:g}$, "
            rf"$A = {coefficients.A:.4f}$",
        )
        line = np.linspace(coefficients.tau_bar_crit, x.max(), 50)
        ax.plot(line, coefficients.A * (line - coefficients.fit_zero), "-", color=f"C{k}", linewidth=0.8)
        ax.axvline(coefficients.tau_bar_crit, color=f"C{k}", linestyle=":", linewidth=0.8)
    ax.set_xlabel(r"delay $\bar\tau_n$")
    ax.set_ylabel(r"$\langle(\lambda/\bar v_0)\, g\rangle_a$")
    ax.set_title(rf"Fig. 6: averaged contact, $\bar\eta^2 = {eta_bar2:g}$ (dotted: critical delay)")
    ax.legend()
    return fig


def fig7_averaged_torques(params: DrillingParameters | None = None, *, speed_range=(0.3, 2.0), ax=None) -> Figure:
    """Fig. 7: averaged cutting, contact and total torque-on-bit against the bit speed (27), (28).

    Parameters
    ----------
    params : DrillingParameters, optional
        The parameters (default :func:`~stickslip_ctrl.params.besselink2016`).
    speed_range : (float, float)
        The bit speeds drawn, as multiples of ``omega0``.
    ax : matplotlib Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
    """
    params = params or besselink2016()
    speeds = np.linspace(speed_range[0] * params.omega0, speed_range[1] * params.omega0, 300)
    torques = averaged_torques(params, speeds)
    fig, ax = axes_for(ax, (7, 4.5))
    ax.plot(speeds, torques.cutting, label=r"cutting $n v_0 (\tau_n - \tau_{n0})$")
    ax.plot(speeds, torques.contact, label=r"contact $-n\beta v_0 A(\tau_n - \tau_n^{crit})$")
    ax.plot(speeds, torques.total, "k", label="total")
    ax.axvline(params.omega0, color="0.6", linestyle=":")
    ax.set_xlabel(r"bit speed $\omega_0 + \dot\varphi$")
    ax.set_ylabel("torque perturbation (scaled)")
    ax.set_title("Fig. 7: apparent velocity weakening of the total torque-on-bit")
    ax.legend()
    return fig
