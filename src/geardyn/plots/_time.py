"""Plots of time-integration results (:class:`geardyn.Trajectory`): each returns a figure.

matplotlib is imported lazily (through :func:`geardyn.plots.new_figure`); solvers never
plot. Every function accepts ``ax=`` to draw into an existing axes (then the figure of
that axes is returned), so that paper figures can combine panels.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ._figure import figure_axes, finish_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from .. import Trajectory

__all__ = ["time_plot", "spectrum_plot", "sliding_velocity_plot"]

_UNIT = {
    "delta": (1e6, r"$\delta$ ($\mu$m)"),
    "delta_dot": (1.0, r"$\dot\delta$ (m/s)"),
    "mesh_force": (1e-3, "dynamic mesh force (kN)"),
    "friction_term": (1.0, "friction term $f$ (N)"),
    "rigid_velocity": (1.0, "rigid-body velocity (m/s)"),
    "friction_torque_pinion": (1.0, "friction torque on the pinion (N m)"),
    "friction_torque_gear": (1.0, "friction torque on the gear (N m)"),
}
_TIME = {"s": 1.0, "ms": 1e3}
_PAIR_STYLE = (
    {"ls": "-", "color": "C0", "label": "tooth pair 1"},
    {"ls": "--", "color": "C3", "label": "tooth pair 2"},
)


def _as_list(trajectories) -> list[Trajectory]:
    from .. import Trajectory

    if isinstance(trajectories, Trajectory):
        return [trajectories]
    out = list(trajectories)
    for i, t in enumerate(out):
        if not isinstance(t, Trajectory):
            raise ParameterError(f"trajectories[{i}]", t, "a geardyn.Trajectory")
    return out


def _window(tr: Trajectory, cycles: int | None) -> slice:
    s = tr.samples_per_cycle
    n = tr.time.size
    if cycles is None or s == 0:
        return slice(0, n)
    return slice(max(0, n - cycles * s), n)


def _quantity(tr: Trajectory, name: str):
    if name.startswith("friction_torque_"):
        return tr.friction_torques[0 if name.endswith("pinion") else 1]
    return getattr(tr, name)


def time_plot(
    trajectories: Trajectory | Sequence[Trajectory],
    *,
    quantity: str = "delta",
    cycles: int | None = None,
    labels: Sequence[str] | None = None,
    time_unit: str = "ms",
    ax=None,
    title: str | None = None,
) -> Figure:
    """Time history of one quantity of one or more trajectories.

    Parameters
    ----------
    trajectories : Trajectory or sequence of Trajectory
    quantity : str
        "delta" (um), "delta_dot" (m/s), "mesh_force" (kN), "friction_term" (N),
        "rigid_velocity" (m/s), "friction_torque_pinion" or "friction_torque_gear" (N m).
    cycles : int, optional
        Show only the last ``cycles`` recorded mesh cycles (default: everything recorded).
    labels : sequence of str, optional
        Legend entries (default: the model labels).
    time_unit : {"ms", "s"}
    ax : matplotlib Axes, optional
        Draw into this instead of a new figure.
    title : str, optional
    """
    trs = _as_list(trajectories)
    if quantity not in _UNIT:
        raise ParameterError("time_plot(quantity)", quantity, f"one of {sorted(_UNIT)}")
    if time_unit not in _TIME:
        raise ParameterError("time_plot(time_unit)", time_unit, "'ms' or 's'")
    scale, ylabel = _UNIT[quantity]
    fig, (ax,) = figure_axes(ax)
    for i, tr in enumerate(trs):
        w = _window(tr, cycles)
        y = np.asarray(_quantity(tr, quantity))[w] * scale
        lab = labels[i] if labels is not None else tr.model.label
        ls = ("-", "--", ":", "-.")[i % 4]
        ax.plot(tr.time[w] * _TIME[time_unit], y, ls, lw=0.9, label=lab, color=f"C{i}")
    ax.set_xlabel(f"time ({time_unit})")
    ax.set_ylabel(ylabel)
    finish_axes(ax, legend=len(trs) > 1 or labels is not None, title=title)
    return fig


def spectrum_plot(
    trajectories: Trajectory | Sequence[Trajectory],
    *,
    cycles: int | None = None,
    quantity: str = "delta",
    x: str = "order",
    max_order: float = 12.0,
    labels: Sequence[str] | None = None,
    styles: Sequence[str] | None = None,
    skip_mean: bool = True,
    ax=None,
    title: str | None = None,
) -> Figure:
    """Amplitude spectra over the last ``cycles`` recorded cycles.

    Parameters
    ----------
    trajectories : Trajectory or sequence of Trajectory
    cycles : int, optional
        Whole cycles analysed (default: every complete recorded cycle).
    quantity : {"delta", "delta_dot", "mesh_force", "friction_term"}
    x : {"order", "hz"}
        Horizontal axis: orders of the mesh frequency, or Hz.
    max_order : float
        Highest order shown.
    labels : sequence of str, optional
    styles : sequence of {"line", "circles", "stems"}, optional
        One per trajectory (default "stems" for the first, "circles" for the others):
        "circles" overlays the values as open circles (as the paper's Figure 12).
    skip_mean : bool
        Leave out the mean (order 0).
    ax : matplotlib Axes, optional
        Draw into this instead of a new figure.
    title : str, optional
    """
    trs = _as_list(trajectories)
    if x not in ("order", "hz"):
        raise ParameterError("spectrum_plot(x)", x, "'order' or 'hz'")
    fig, (ax,) = figure_axes(ax)
    scale = 1e6 if quantity == "delta" else 1.0
    for i, tr in enumerate(trs):
        sp = tr.spectrum(cycles=cycles, quantity=quantity)
        keep = sp.order <= max_order
        if skip_mean:
            keep &= sp.order > 0
        xv = sp.order[keep] if x == "order" else sp.frequency_hz[keep] * 1e-3
        yv = sp.amplitude[keep] * scale
        lab = labels[i] if labels is not None else tr.model.label
        style = styles[i] if styles is not None else ("stems" if i == 0 else "circles")
        if style == "circles":
            shown = yv > 1e-3 * np.max(yv)  # the lines, not the empty bins between them
            ax.plot(xv[shown], yv[shown], "o", mfc="none", ms=6, label=lab, color=f"C{i}")
        elif style == "line":
            ax.plot(xv, yv, "-", lw=0.9, label=lab, color=f"C{i}")
        elif style == "stems":
            ax.vlines(xv, 0, yv, lw=1.6, color=f"C{i}", label=lab)
        else:
            raise ParameterError("spectrum_plot(styles)", style, "'line', 'circles' or 'stems'")
    ax.set_xlabel("order of the mesh frequency" if x == "order" else "frequency (kHz)")
    ax.set_ylabel(r"amplitude ($\mu$m)" if quantity == "delta" else f"amplitude of {quantity}")
    ax.set_ylim(bottom=0)
    finish_axes(ax, legend=len(trs) > 1 or labels is not None, title=title)
    return fig


def sliding_velocity_plot(
    trajectory: Trajectory,
    *,
    cycles: int | None = 1,
    which: str = "model",
    time_unit: str = "ms",
    ax=None,
    title: str | None = None,
) -> Figure:
    """Sliding velocity of both tooth pairs over the last ``cycles`` recorded cycles.

    Parameters
    ----------
    trajectory : Trajectory
    cycles : int or None
        Cycles shown (default 1; None: everything recorded).
    which : {"model", "kinematic", "vibratory"}
        "model": the V_s the model feeds into friction (kinematic for LTV, including the
        vibratory velocities for NLTV); "kinematic": mean speeds only; "vibratory": mean
        plus the vibratory velocities along the response (for an LTV run: what eq. 22 gives
        along the LTV response).
    time_unit : {"ms", "s"}
    ax : matplotlib Axes, optional
        Draw into this instead of a new figure.
    title : str, optional
    """
    from .. import Trajectory

    if not isinstance(trajectory, Trajectory):
        raise ParameterError("trajectory", trajectory, "a geardyn.Trajectory")
    getters = {
        "model": lambda: trajectory.sliding_velocity,
        "kinematic": trajectory.kinematic_sliding_velocity,
        "vibratory": trajectory.vibratory_sliding_velocity,
    }
    if which not in getters:
        raise ParameterError("sliding_velocity_plot(which)", which, f"one of {sorted(getters)}")
    if time_unit not in _TIME:
        raise ParameterError("sliding_velocity_plot(time_unit)", time_unit, "'ms' or 's'")
    vs = getters[which]()
    w = _window(trajectory, cycles)
    t = trajectory.time[w] * _TIME[time_unit]
    fig, (ax,) = figure_axes(ax)
    for i in range(2):
        ax.plot(t, vs[w, i], lw=0.9, **_PAIR_STYLE[i])
    ax.axhline(0.0, color="0.5", lw=0.7)
    ax.set_xlabel(f"time ({time_unit})")
    ax.set_ylabel("sliding velocity $V_s$ (m/s)")
    finish_axes(ax, legend=True, title=title)
    return fig
