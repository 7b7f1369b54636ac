"""Figures of full-model simulations (Figs. 3, 8-10): bit axial and angular velocities."""

from __future__ import annotations

from matplotlib.figure import Figure

from .._figures import panels_for
from ..errors import ArgumentError
from .core import SimulationResult

__all__ = ["velocity_figure", "observer_error_figures"]


def velocity_figure(
    result: SimulationResult,
    title: str,
    *,
    index: int = 0,
    fig: Figure | None = None,
    torque: bool = False,
    switch_on: float | None = None,
    zoom: tuple[float, float] | None = None,
) -> Figure:
    """The bit's axial velocity ``u'`` and angular velocity ``phi'`` against time (as in Figs. 3, 8-10).

    Both are deviations from the nominal motion (``v0``, ``omega0``): the dotted lines mark the bit
    standing still. Draws into ``fig`` when given.

    Parameters
    ----------
    torque : bool
        Add a panel of the top-drive torque ``R - R0`` (feedforward (35) plus feedback).
    switch_on : float, optional
        Mark the time the controller takes over (a dashed line on every panel).
    zoom : (float, float), optional
        Add a panel of ``u'`` over this time window, so that single axial cycles can be read (over
        the whole run they alias into a band).

    Returns
    -------
    matplotlib.figure.Figure
    """
    p = result.params[index]

    def field(name):
        values = getattr(result, name)
        return values if not result.batched else values[index]

    t, u_dot = result.t, field("u_dot")
    count = 2 + bool(torque) + (zoom is not None)
    fig, axes = panels_for(fig, count, (8, 2.6 * count + 0.3), sharex=False)
    axes[0].plot(t, u_dot, linewidth=0.3)
    axes[0].axhline(-p.v0, color="0.5", linestyle=":", linewidth=0.8)
    axes[0].set_ylabel(r"$\dot u$: axial speed $-\,v_0$" "\n(dotted: axial stick)")
    axes[1].plot(t, field("phi_dot"), linewidth=0.8)
    axes[1].axhline(-p.omega0, color="0.5", linestyle=":", linewidth=0.8)
    axes[1].set_ylabel(r"$\dot\varphi$: bit speed $-\,\omega_0$" "\n(dotted: torsional stick)")
    time_axes = list(axes[:2])
    if torque:
        axes[2].plot(t, field("torque"), linewidth=0.8, color="C2")
        axes[2].set_ylabel("top-drive torque\n" r"$R - R_0$")
        time_axes.append(axes[2])
    for ax in time_axes[1:]:
        ax.sharex(time_axes[0])
    for ax in time_axes[:-1]:
        ax.tick_params(labelbottom=False)
    time_axes[-1].set_xlabel(r"time $\tau$")
    if switch_on is not None:
        for ax in time_axes:
            ax.axvline(switch_on, color="C3", linestyle="--", linewidth=0.9)
        time_axes[0].annotate(
            "controller on",
            (switch_on, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(3, -12),
            textcoords="offset points",
            color="C3",
            fontsize=8,
        )
    if zoom is not None:
        _zoom_panel(axes[-1], t, u_dot, p.v0, zoom)
    axes[0].set_title(title)
    return fig


def _zoom_panel(ax, t, u_dot, v0: float, window: tuple[float, float]) -> None:
    start, end = float(window[0]), float(window[1])
    if not start < end:
        raise ArgumentError(f"zoom must be a window (start, end) with start < end, got {window!r}")
    inside = (t >= start) & (t <= end)
    ax.plot(t[inside], u_dot[inside], linewidth=0.8)
    ax.axhline(-v0, color="0.5", linestyle=":", linewidth=0.8)
    ax.set_xlim(start, end)
    ax.set_ylabel(r"$\dot u$, zoomed")
    ax.set_xlabel(r"time $\tau$ (zoom: a few axial periods)")


def observer_error_figures(result: SimulationResult, model, *, index: int = 0) -> tuple[Figure, Figure]:
    """Figs. 11 and 12: observer errors ``xhat - x`` in the surface (theta, theta') and downhole (phi, phi') states.

    Parameters
    ----------
    result : SimulationResult
        A run with an observer.
    model : TorsionalDesignModel
        Its design model (the state ``x`` of (32)).
    index : int
        The trajectory of a batch.

    Returns
    -------
    (Figure, Figure)
        Fig. 11 and Fig. 12.
    """
    phi, phi_dot, theta, theta_dot = (
        getattr(result, name) if not result.batched else getattr(result, name)[index]
        for name in ("phi", "phi_dot", "theta", "theta_dot")
    )
    xhat = result.xhat if not result.batched else result.xhat[index]
    error = xhat - model.state(phi, phi_dot, theta, theta_dot)
    figures = []
    for rows, labels, title in (
        ((2, 3), (r"$\hat\theta - \theta$", r"$\hat{\dot\theta} - \dot\theta$"), "Fig. 11: observer errors, surface"),
        (
            (0, 1),
            (r"$\hat\varphi - \varphi$", r"$\hat{\dot\varphi} - \dot\varphi$"),
            "Fig. 12: observer errors, downhole",
        ),
    ):
        fig = Figure(figsize=(8, 5))
        axes = fig.subplots(2, 1, sharex=True)
        for ax, row, label in zip(axes, rows, labels, strict=False):
            ax.plot(result.t, error[row], linewidth=0.6)
            ax.set_ylabel(label)
        axes[1].set_xlabel(r"time $\tau$")
        axes[0].set_title(title)
        figures.append(fig)
    return figures[0], figures[1]
