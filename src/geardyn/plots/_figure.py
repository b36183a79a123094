"""The display-free figure factory used by every plot function (private)."""

from __future__ import annotations

import numpy as np


def new_figure(nrows: int = 1, ncols: int = 1, *, sharex=False, sharey=False, **kw):
    """A matplotlib figure and a 2-D array of axes that do not depend on a display."""
    from matplotlib.figure import Figure

    fig = Figure(**kw)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=sharex, sharey=sharey)
    return fig, axes


def figure_axes(axes, nrows: int = 1, *, figsize=(7.0, 3.2), sharex=False):
    """``(figure, list of axes)``: a new figure with ``nrows`` stacked axes if ``axes`` is
    None, else the given axes (one, a sequence or an array) and their figure."""
    if axes is None:
        fig, ax = new_figure(nrows, 1, figsize=figsize, sharex=sharex, layout="constrained")
        return fig, list(ax[:, 0])
    axs = list(np.ravel(np.asarray(axes, dtype=object)))
    return axs[0].figure, axs


def finish_axes(ax, *, legend: bool, title: str | None) -> None:
    """The common last touches: light grid, optional legend and title."""
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(fontsize="small")
    if title:
        ax.set_title(title, fontsize="medium")
