"""Figures of full-model simulations (Figs. 3, 8-10): bit axial and angular velocities."""

from __future__ import annotations

from matplotlib.figure import Figure

from .._figures import panels_for
from .core import SimulationResult

__all__ = ["velocity_figure", "observer_error_figures"]


def velocity_figure(result: SimulationResult, title: str, *, index: int = 0, fig: Figure | None = None) -> Figure:
    """The bit's axial velocity ``u'`` and angular velocity ``phi'`` against time (as in Figs. 3, 8-10).

    Both are deviations from the nominal motion (``v0``, ``omega0``): the dotted lines mark the bit
    standing still. Draws into ``fig`` when given.
    """
    p = result.params[index]
    u_dot = result.u_dot if not result.batched else result.u_dot[index]
    phi_dot = result.phi_dot if not result.batched else result.phi_dot[index]
    fig, axes = panels_for(fig, 2, (8, 5.5), sharex=True)
    axes[0].plot(result.t, u_dot, linewidth=0.3)
    axes[0].axhline(-p.v0, color="0.5", linestyle=":", linewidth=0.8)
    axes[0].set_ylabel(r"$\dot u$: axial speed $-\,v_0$" "\n(dotted: axial stick)")
    axes[1].plot(result.t, phi_dot, linewidth=0.8)
    axes[1].axhline(-p.omega0, color="0.5", linestyle=":", linewidth=0.8)
    axes[1].set_ylabel(r"$\dot\varphi$: bit speed $-\,\omega_0$" "\n(dotted: torsional stick)")
    axes[1].set_xlabel(r"time $\tau$")
    axes[0].set_title(title)
    return fig


def observer_error_figures(result: SimulationResult, model, *, index: int = 0) -> tuple[Figure, Figure]:
    """Figs. 11 and 12: observer errors ``xhat - x`` in the surface (theta, theta') and downhole (phi, phi') states."""
    phi, phi_dot, theta, theta_dot = (getattr(result, name) if not result.batched else getattr(result, name)[index]
                                      for name in ("phi", "phi_dot", "theta", "theta_dot"))
    xhat = result.xhat if not result.batched else result.xhat[index]
    error = xhat - model.state(phi, phi_dot, theta, theta_dot)
    figures = []
    for rows, labels, title in (((2, 3), (r"$\hat\theta - \theta$", r"$\hat{\dot\theta} - \dot\theta$"),
                                 "Fig. 11: observer errors, surface"),
                                ((0, 1), (r"$\hat\varphi - \varphi$", r"$\hat{\dot\varphi} - \dot\varphi$"),
                                 "Fig. 12: observer errors, downhole")):
        fig = Figure(figsize=(8, 5))
        axes = fig.subplots(2, 1, sharex=True)
        for ax, row, label in zip(axes, rows, labels, strict=False):
            ax.plot(result.t, error[row], linewidth=0.6)
            ax.set_ylabel(label)
        axes[1].set_xlabel(r"time $\tau$")
        axes[0].set_title(title)
        figures.append(fig)
    return figures[0], figures[1]
