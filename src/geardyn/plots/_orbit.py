"""Plots of periodic orbits and their stability: each returns a figure.

matplotlib is imported lazily (through :func:`geardyn.plots.new_figure`); solvers never
plot. Single-panel plots take ``ax=`` to draw into existing axes (then the figure of those
axes is returned).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError
from ._figure import figure_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["multiplier_plot"]

_CIRCLE = "geardyn-unit-circle"


def _multipliers(obj: Any) -> np.ndarray:
    """The multipliers of a result object (anything with ``.multipliers``) or an array."""
    mu = getattr(obj, "multipliers", obj)
    try:
        out = np.asarray(mu, dtype=complex).ravel()
    except (TypeError, ValueError):
        out = None
    if out is None or out.size == 0:
        raise ParameterError(
            "orbit_or_multipliers",
            obj,
            "a geardyn.PeriodicOrbit, a geardyn.FloquetResult or an array of complex multipliers",
        )
    return out


def multiplier_plot(
    orbit_or_multipliers: Any,
    *,
    ax=None,
    label: str | None = None,
    marker: str = "o",
    color: str | None = None,
    title: str | None = None,
) -> Figure:
    """Multipliers in the complex plane, with the unit circle (the stability boundary).

    Call it once per set of multipliers on the same ``ax`` to compare orbits: the unit
    circle is drawn once.

    Parameters
    ----------
    orbit_or_multipliers : PeriodicOrbit, FloquetResult or array of complex
        From :func:`geardyn.periodic_orbit` (multipliers over the orbit's period),
        :func:`geardyn.floquet` (over one mesh cycle), or the multipliers themselves. Not
        finite multipliers (an orbit not found) are left out.
    ax : matplotlib Axes, optional
        Draw into this instead of a new figure.
    label : str, optional
        Legend entry of the markers (a legend is drawn when given).
    marker, color : str, optional
        matplotlib marker and colour of the multipliers.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    mu = _multipliers(orbit_or_multipliers)
    fig, (ax,) = figure_axes(ax, figsize=(4.5, 4.5))
    if not any(line.get_gid() == _CIRCLE for line in ax.lines):
        t = np.linspace(0.0, 2.0 * np.pi, 361)
        ax.plot(np.cos(t), np.sin(t), color="0.3", lw=0.8, gid=_CIRCLE)
        ax.axhline(0.0, color="0.7", lw=0.5)
        ax.axvline(0.0, color="0.7", lw=0.5)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("Re(multiplier)")
        ax.set_ylabel("Im(multiplier)")
        ax.grid(True, alpha=0.25)
    mu = mu[np.isfinite(mu)]
    ax.plot(mu.real, mu.imag, marker, ls="none", color=color, label=label, mfc="none", mew=1.4)
    if label is not None:
        ax.legend(fontsize="small")
    if title:
        ax.set_title(title, fontsize="medium")
    return fig
