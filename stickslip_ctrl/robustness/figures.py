"""Robustness maps of a sweep."""

from __future__ import annotations

import numpy as np

__all__ = ["map_figure"]

#: robustness maps (:func:`map_figure`) have at most this many panels per row
MAP_COLUMNS = 4


def map_figure(result, x: str, y: str):
    """Robustness maps over two swept fields, one panel per design: stable / stick-slip / bit bounce.

    Parameters
    ----------
    result : SweepResult
    x, y : str
        Two swept fields.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure

    columns = min(len(result.designs), MAP_COLUMNS)
    rows = -(-len(result.designs) // columns)
    fig = Figure(figsize=(4 * columns, 3.6 * rows))
    axes = np.atleast_1d(fig.subplots(rows, columns, sharey=True, squeeze=False)).ravel()
    for ax in axes[len(result.designs) :]:
        ax.set_visible(False)
    cmap = ListedColormap(["tab:green", "tab:orange", "tab:red"])
    for ax, name in zip(axes, result.designs, strict=False):
        d = result.table[result.table.design == name]
        code = np.where(d.bit_bounce, 2, np.where(d.stick_slip_eliminated, 0, 1))
        ax.scatter(d[x], d[y], c=code, cmap=cmap, vmin=0, vmax=2, s=30, marker="s")
        ax.set_title(name)
        ax.set_xlabel(x)
    for ax in axes[::columns]:
        ax.set_ylabel(y)
    fig.suptitle("green: stick-slip eliminated, orange: stick-slip, red: bit bounce")
    return fig
