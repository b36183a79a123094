"""The display-free figure factory used by every plot function (private)."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError


def new_figure(
    nrows: int = 1, ncols: int = 1, *, sharex=False, sharey=False, gridspec_kw=None, **kw
):
    """A matplotlib figure and a 2-D array of axes that do not depend on a display.

    ``gridspec_kw`` goes to :meth:`matplotlib.figure.Figure.subplots`, every other keyword
    to :class:`matplotlib.figure.Figure`.
    """
    from matplotlib.figure import Figure

    fig = Figure(**kw)
    axes = fig.subplots(
        nrows, ncols, squeeze=False, sharex=sharex, sharey=sharey, gridspec_kw=gridspec_kw
    )
    return fig, axes


def figure_axes(
    axes,
    nrows: int = 1,
    ncols: int = 1,
    *,
    figsize=(7.0, 3.2),
    sharex=False,
    sharey=False,
    gridspec_kw=None,
    name: str = "ax",
):
    """``(figure, list of axes)`` for a plot of ``nrows`` x ``ncols`` panels.

    If ``axes`` is None: a new constrained-layout figure with that grid (the list in row
    order). Else the given axes (one, a sequence or an array: one per panel) and the
    figure of the first. ``name`` is the argument named in the error for bad
    axes (``"ax"`` for single-panel plots, ``"axes"`` for multi-panel ones).
    """
    if axes is None:
        fig, ax = new_figure(
            nrows,
            ncols,
            figsize=figsize,
            sharex=sharex,
            sharey=sharey,
            gridspec_kw=gridspec_kw,
            layout="constrained",
        )
        return fig, list(ax.ravel())
    from matplotlib.axes import Axes

    axs = list(np.ravel(np.asarray(axes, dtype=object)))
    need = nrows * ncols
    if len(axs) != need or not all(isinstance(a, Axes) for a in axs):
        what = "a matplotlib Axes" if need == 1 else f"{need} matplotlib Axes"
        raise ParameterError(name, axes, what)
    return axs[0].figure, axs


def finish_axes(ax, *, legend: bool, title: str | None) -> None:
    """The common last touches: light grid, optional legend and title."""
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(fontsize="small")
    if title:
        ax.set_title(title, fontsize="medium")
