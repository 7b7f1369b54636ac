"""Where a figure function draws: on the caller's axes or figure when given, else on a new figure.

Figures are built on ``matplotlib.figure.Figure`` objects directly (no pyplot state), so they work
in scripts, notebooks and headless CI alike.
"""

from __future__ import annotations

from matplotlib.figure import Figure


def axes_for(ax, figsize):
    """``(figure, axes)``: those of ``ax`` when given, else a new figure of ``figsize`` with one axes."""
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=figsize)
    return fig, fig.add_subplot()


def panels_for(fig, rows: int, figsize, **subplots):
    """``(figure, axes)``: ``rows`` stacked panels drawn into ``fig`` when given, else into a new figure."""
    fig = Figure(figsize=figsize) if fig is None else fig
    return fig, fig.subplots(rows, 1, **subplots)
