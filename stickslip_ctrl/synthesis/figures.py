"""Figures of the synthesis: the decay-rate/gain front of :func:`~stickslip_ctrl.synthesis.tradeoff`."""

from __future__ import annotations

__all__ = ["tradeoff_figure"]


def tradeoff_figure(front, marks: dict | None = None, *, ax=None):
    """The spectral abscissa against the gain limit (``front`` from ``tradeoff``), with ``marks``.

    ``marks``: label -> (gain norm, abscissa) of other gains to place on the same axes (the LMI
    gain, the paper's printed gain). Draws on ``ax`` if given; returns the figure.

    Parameters
    ----------
    front : pandas.DataFrame
        From :func:`~stickslip_ctrl.synthesis.tradeoff`.
    marks : dict, optional
        Label -> ``(gain norm, abscissa)``.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .._figures import axes_for

    fig, ax = axes_for(ax, (6.0, 4.0))
    ok = front[front.stabilizing]
    ax.plot(ok.gain_limit, ok.abscissa, "o-", color="tab:blue", label="spectral optimum at the gain limit")
    unconverged = ok[~ok.converged]
    if len(unconverged):
        ax.plot(
            unconverged.gain_limit,
            unconverged.abscissa,
            "o",
            mfc="white",
            color="tab:blue",
            label="(search not converged)",
        )
    for (label, (norm, abscissa)), marker in zip((marks or {}).items(), ("s", "^", "D", "v"), strict=False):
        ax.plot([norm], [abscissa], marker, ms=8, label=f"{label} (||F|| = {norm:.0f})")
    ax.set_xscale("log")
    ax.set_xlabel("gain limit ||F||_2 (scaled)")
    ax.set_ylabel("spectral abscissa alpha of (44)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Fig. 13: decay rate against gain (Remark 2: faster decay costs gain)")
    return fig
