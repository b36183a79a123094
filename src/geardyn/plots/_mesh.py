"""Plotting functions: each takes a model or a result object and returns a figure.

matplotlib is imported lazily, so ``import geardyn`` stays light. Solvers never plot.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ._figure import figure_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from .. import GearPair

__all__ = ["mesh_plot"]

_PAIR_STYLE = (
    {"ls": "-", "color": "C0", "label": "tooth pair 1"},
    {"ls": "--", "color": "C3", "label": "tooth pair 2"},
)


def mesh_plot(pair: GearPair, *, samples: int = 2001, axes=None) -> Figure:
    """Mesh parameters over one cycle (the paper's Figure 2).

    Panels: (a) normal load per tooth pair N_i, (b) total mesh stiffness k, (c)
    friction coefficient mu_i, (d) friction torque on the pinion mu_i N_i xi_p,i, for
    both tracked tooth pairs, against time in ms. Breakpoints t_a, t_b are marked.

    Parameters
    ----------
    pair : GearPair
    samples : int
        Time samples over the cycle (the breakpoints are added).
    axes : sequence of 4 matplotlib Axes, optional
        Draw the four panels into these instead of a new figure; the title then goes on
        the first of them rather than on the figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .. import MeshCycle

    cyc = MeshCycle(pair)
    t = np.linspace(0.0, cyc.t_c, samples)
    # evaluate just inside each side of the breakpoints so that jumps are vertical
    extra = []
    for b in cyc.breakpoints + (1.0,):
        extra += [b * cyc.t_c - 1e-12 * cyc.t_c, b * cyc.t_c]
    t = np.unique(np.clip(np.r_[t, extra], 0.0, cyc.t_c * (1 - 1e-12)))
    c = cyc.contact(t)
    mu = cyc.friction_coefficients(t)
    tf = mu * c.load * c.xi_p
    k = cyc.stiffness(t)
    ms = t * 1e3
    given = axes is not None
    fig, ax = figure_axes(axes, 4, figsize=(7.0, 8.5), sharex=True, name="axes")
    for i in range(2):
        on = c.in_contact[:, i]
        ax[0].plot(ms, np.where(on, c.load[:, i], np.nan), **_PAIR_STYLE[i])
        ax[2].plot(ms, np.where(on, mu[:, i], np.nan), **_PAIR_STYLE[i])
        ax[3].plot(ms, np.where(on, tf[:, i], np.nan), **_PAIR_STYLE[i])
    ax[1].plot(ms, k * 1e-6, color="k")
    ax[0].set_ylabel("load $N_i$ (N)")
    ax[1].set_ylabel("stiffness $k$ (MN/m)")
    ax[2].set_ylabel(r"friction coeff. $\mu_i$")
    ax[3].set_ylabel(r"$\mu_i N_i \xi_{p,i}$ (N m)")
    ax[3].set_xlabel("time in mesh cycle (ms)")
    for a in ax:
        for tb in (cyc.t_a, cyc.t_b):
            a.axvline(tb * 1e3, color="0.7", lw=0.8, zorder=0)
        a.grid(True, alpha=0.3)
    for tb, name in ((cyc.t_a, "$t_a$"), (cyc.t_b, "$t_b$"), (cyc.t_c, "$t_c$")):
        ax[0].annotate(
            name, (tb * 1e3, 1.0), xycoords=("data", "axes fraction"), ha="center", va="bottom"
        )
    ax[0].legend(loc="center right", fontsize="small")
    ax[0].set_ylim(bottom=0)
    title = (
        f"Mesh cycle: $Z$={pair.teeth_pinion}/{pair.teeth_gear}, "
        f"$\\Gamma$={pair.contact_ratio:.4g}, {pair.speed_rpm:g} rpm, "
        f"{type(pair.friction).__name__} friction"
    )
    if given:
        ax[0].set_title(title, fontsize="medium")
    else:
        fig.suptitle(title, fontsize="medium")
    return fig
