"""Run-up / run-down frequency responses (from :func:`geardyn.frequency_response`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .. import datasets
from ..errors import ParameterError
from ._figure import figure_axes, finish_axes

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = ["frequency_response_plot"]

_UM = 1e6
#: per direction: (line style, colour, marker, legend name, size of the jump circle; the
#: two sizes differ so that a jump both directions make at one point shows both)
_STYLE = {
    "up": ("-", "C0", "^", "run-up", 7),
    "down": ("--", "C3", "v", "run-down", 11),
}
#: points without a number, drawn as categories along the bottom edge, by status:
#: (marker, legend text)
_MARKED = {
    "diverged": ("x", "diverged"),
    "failed": ("s", "failed"),
}
_XAXES = {
    "mesh_frequency_hz": (1e-3, "mesh frequency f_0 (kHz)"),
    "speed_rpm": (1.0, "pinion speed (rpm)"),
}
_VARIABLES = ("peak_to_peak", "rms", "mean", "delta_max", "delta_min")
#: the variables a PeriodicBatch reference has
_PERIODIC = ("peak_to_peak", "delta_max", "delta_min")


def frequency_response_plot(
    ds: xr.Dataset,
    *,
    x: str = "mesh_frequency_hz",
    variable: str = "peak_to_peak",
    reference: Any = None,
    reference_label: str | None = None,
    log: bool = False,
    ax=None,
    title: str | None = None,
) -> Figure:
    """The run-up and run-down of a frequency response, with its jumps marked.

    Each direction has its own line style, colour and marker (run-up: solid, ▲; run-down:
    dashed, ▼) and a legend entry. A jump (the ``jump`` variable: a change of the
    peak-to-peak by more than the dataset's ``jump_threshold`` from the speed the sweep
    came from) is drawn as an arrow from that speed's value to the jumped-to value, with
    an open circle at the latter. The curves join the "ok" points only: a point still
    growing at its end ("not_converged") is drawn as an open marker of its direction,
    not joined, and points without a number ("diverged", "failed") are marked along the
    bottom edge, by status, in the colour of their direction.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`geardyn.frequency_response` (or reloaded from its NetCDF file).
    x : {"mesh_frequency_hz", "speed_rpm"}
        Horizontal axis: the mesh frequency (drawn in kHz, default) or the pinion speed
        (rpm).
    variable : {"peak_to_peak", "rms", "mean", "delta_max", "delta_min"}
        What to draw, in µm (default the peak-to-peak DTE).
    reference : geardyn.PeriodicBatch or xarray.Dataset, optional
        A reference curve in black: e.g. the exact periodic response of the linear mesh
        (``geardyn.periodic_many([pair.replace(backlash=None, speed_rpm=s) for s in
        ds.speed_rpm.values])``; its points that are not "ok" -- unstable, failed -- are
        left out; ``variable`` peak_to_peak, delta_max or delta_min), or another
        frequency response dataset (its first direction, same ``variable``).
    reference_label : str, optional
        Legend entry of the reference (default: "linear mesh, exact LTV periodic
        response" for a PeriodicBatch, "reference" for a dataset).
    log : bool
        Logarithmic vertical axis.
    ax : matplotlib Axes, optional
        Draw into this instead of a new figure.
    title : str, optional
        Default: "frequency response (<model>)".

    Returns
    -------
    matplotlib.figure.Figure
    """
    _check_dataset(ds, "frequency_response_plot(ds)")
    if x not in _XAXES:
        raise ParameterError("frequency_response_plot(x)", x, f"one of {list(_XAXES)}")
    if variable not in _VARIABLES:
        raise ParameterError(
            "frequency_response_plot(variable)", variable, f"one of {list(_VARIABLES)}"
        )
    scale, xlabel = _XAXES[x]
    fig, (ax,) = figure_axes(ax, figsize=(7.0, 3.6))
    xv = np.asarray(ds[x].values, dtype=float) * scale
    edge = ax.get_xaxis_transform()
    for k, d in enumerate(np.asarray(ds["direction"].values).astype(str)):
        ls, color, marker, name, size = _STYLE.get(d, ("-", f"C{k}", "o", d, 9))
        y = np.asarray(ds[variable].sel(direction=d).values, dtype=float) * _UM
        status = datasets.decode(ds["status"].sel(direction=d), missing="")
        ok = status == "ok"
        ax.plot(xv, np.where(ok, y, np.nan), ls=ls, color=color, marker=marker, ms=3, lw=1.1,
                label=name)  # fmt: skip
        growing = (status == "not_converged") & np.isfinite(y)
        if growing.any():  # a number, but not settled: not joined to the curve
            ax.plot(xv[growing], y[growing], ls="none", marker=marker, ms=5, mfc="none",
                    mec=color, label=f"not converged ({name})")  # fmt: skip
        jump = np.asarray(ds["jump"].sel(direction=d).values, dtype=bool)
        if jump.any():
            idx = np.nonzero(jump)[0]
            for b in idx:
                a = b - 1 if d == "up" else b + 1
                ax.annotate("", xy=(xv[b], y[b]), xytext=(xv[a], y[a]),
                            arrowprops={"arrowstyle": "->", "color": color, "lw": 1.4})  # fmt: skip
            ax.plot(xv[idx], y[idx], ls="none", marker="o", ms=size, mfc="none", mec=color,
                    mew=1.2, label=f"jump ({name})")  # fmt: skip
        for st, (mk, text) in _MARKED.items():
            sel = status == st
            if sel.any():
                ax.plot(xv[sel], np.full(int(sel.sum()), 0.03 + 0.04 * k), ls="none",
                        marker=mk, ms=5, color=color, transform=edge,
                        label=f"{text} ({name})")  # fmt: skip
    if reference is not None:
        rx, ry, default = _reference(ds, reference, x, variable)
        ax.plot(rx * scale, ry * _UM, color="k", lw=0.9, alpha=0.8,
                label=reference_label or default, zorder=1)  # fmt: skip
    if log:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    long = {"peak_to_peak": "peak-to-peak DTE", "rms": "RMS DTE", "mean": "mean DTE",
            "delta_max": r"largest $\delta$", "delta_min": r"smallest $\delta$"}  # fmt: skip
    ax.set_ylabel(f"{long[variable]} ($\\mu$m)")
    finish_axes(ax, legend=True, title=title or f"frequency response ({ds.attrs.get('model')})")
    return fig


def _check_dataset(ds: Any, field: str) -> None:
    import xarray as xr

    if not isinstance(ds, xr.Dataset) or ds.attrs.get("geardyn_result") != "FrequencyResponse":
        raise ParameterError(field, type(ds).__name__,
                             "a dataset from geardyn.frequency_response")  # fmt: skip


def _reference(ds: xr.Dataset, ref: Any, x: str,
               variable: str) -> tuple[np.ndarray, np.ndarray, str]:  # fmt: skip
    """(x values in the units of ``ds[x]``, ``variable`` in m, default label) of a
    reference."""
    import xarray as xr

    from .. import PeriodicBatch

    field = "frequency_response_plot(reference)"
    if isinstance(ref, PeriodicBatch):
        if variable not in _PERIODIC:
            raise ParameterError(field, "PeriodicBatch",
                                 f"a frequency response dataset for variable={variable!r}",
                                 f"a PeriodicBatch has only {list(_PERIODIC)}")  # fmt: skip
        f = np.asarray(ref.mesh_frequency_hz, dtype=float)
        y = np.where(np.asarray(ref.status) == "ok", getattr(ref, variable), np.nan)
        if x == "speed_rpm":  # the speed is proportional to the mesh frequency
            rpm_per_hz = float(ds["speed_rpm"].values[0] / ds["mesh_frequency_hz"].values[0])
            f = f * rpm_per_hz
        order = np.argsort(f)
        return f[order], y[order], "linear mesh, exact LTV periodic response"
    if isinstance(ref, xr.Dataset):
        _check_dataset(ref, field)
        first = ref[variable].isel(direction=0)
        return np.asarray(ref[x].values, dtype=float), np.asarray(first.values), "reference"
    raise ParameterError(
        "frequency_response_plot(reference)",
        type(ref).__name__,
        "None, a geardyn.PeriodicBatch (geardyn.periodic_many) or a frequency response dataset",
    )
