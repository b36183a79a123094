"""Maps of sweep results (finished or partial stores)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ._figure import figure_axes

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = ["sweep_plot"]

_LOG_VARS = ("p2p_ltv", "p2p_nltv", "spectral_radius")


def sweep_plot(
    ds: xr.Dataset,
    variable: str,
    *,
    x: str | None = None,
    log: bool | None = None,
    ax=None,
    **select: float,
) -> Figure:
    """Draw one variable of a sweep dataset.

    Two sweep dimensions give a map (colour for numbers, discrete colours for
    categorical variables such as ``status`` or ``kind``); one gives a curve. Other
    dimensions must be fixed with ``select`` (``damping_ratio=0.01``; nearest value),
    else their first value is taken. Points not computed yet are left blank.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`geardyn.sweep` or :func:`geardyn.open_sweep`.
    variable : str
        Data variable to draw.
    x : str, optional
        Dimension on the horizontal axis (default: the last sweep dimension).
    log : bool, optional
        Logarithmic colour/value scale (default for peak-to-peak and spectral radius).
    ax : matplotlib Axes, optional
        Draw into this instead of a new figure (a map's colour bar is added to the figure
        of ``ax``, next to it).
    **select : float
        Values of the other sweep dimensions.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if variable not in ds.data_vars:
        raise ParameterError("sweep_plot(variable)", variable, f"one of {list(ds.data_vars)}")
    da = ds[variable]
    for dim, val in select.items():
        if dim not in da.dims:
            raise ParameterError(f"sweep_plot({dim}=...)", val, f"a dimension of {list(da.dims)}")
        da = da.sel({dim: val}, method="nearest")
    if da.ndim > 2:
        xd = x or da.dims[-1]
        others = [d for d in da.dims if d != xd]
        da = da.isel({d: 0 for d in others[1:]})
    if log is None:
        log = variable in _LOG_VARS
    fig, (ax,) = figure_axes(ax, figsize=(7.0, 4.8))
    categorical = da.dtype.kind in "US" or da.dtype == object
    title = da.attrs.get("long_name") or variable
    units = da.attrs.get("units", "")
    done = ds.attrs.get("completed_points")
    if da.ndim == 1:
        xd = da.dims[0]
        if categorical:
            cats = sorted(set(np.asarray(da.values).tolist()))
            codes = np.array([cats.index(v) for v in da.values])
            ax.plot(da[xd].values, codes, "o")
            ax.set_yticks(range(len(cats)), cats)
        else:
            ax.plot(da[xd].values, da.values, "-")
            if log:
                ax.set_yscale("log")
            ax.set_ylabel(f"{variable} ({units})" if units else variable)
        ax.set_xlabel(_label(ds, xd))
    else:
        xd = x or da.dims[-1]
        if xd not in da.dims:
            raise ParameterError("sweep_plot(x)", x, f"one of {list(da.dims)}")
        yd = [d for d in da.dims if d != xd][0]
        da = da.transpose(yd, xd)
        X, Y = da[xd].values, da[yd].values
        if categorical:
            from matplotlib.colors import BoundaryNorm, ListedColormap
            from matplotlib.patches import Patch

            vals = np.asarray(da.values).astype(str)
            cats = [c for c in sorted(set(vals.ravel().tolist())) if c != "pending"]
            codes = np.full(vals.shape, np.nan)
            for i, c in enumerate(cats):
                codes[vals == c] = i
            colors = [f"C{i}" for i in range(len(cats))]
            cmap = ListedColormap(colors or ["C0"])
            norm = BoundaryNorm(np.arange(len(cats) + 1) - 0.5, max(len(cats), 1))
            ax.pcolormesh(X, Y, codes, cmap=cmap, norm=norm, shading="nearest")
            ax.legend(
                handles=[Patch(color=c, label=n) for c, n in zip(colors, cats, strict=True)],
                loc="upper left",
                fontsize="small",
                framealpha=0.8,
            )
        else:
            from matplotlib.colors import LogNorm

            z = np.asarray(da.values, dtype=float)
            norm = None
            if log:
                pos = z[np.isfinite(z) & (z > 0)]
                if pos.size:
                    norm = LogNorm(vmin=pos.min(), vmax=pos.max())
                z = np.where(z > 0, z, np.nan)
            mesh = ax.pcolormesh(X, Y, z, shading="nearest", norm=norm, cmap="viridis")
            fig.colorbar(mesh, ax=ax, label=f"{variable} ({units})" if units else variable)
        ax.set_xlabel(_label(ds, xd))
        ax.set_ylabel(_label(ds, yd))
    if done is not None:
        total = int(np.prod([ds.sizes[d] for d in _sweep_dims(ds)]))
        if done < total:
            title += f"  [partial: {done}/{total} points]"
    ax.set_title(title, fontsize="medium")
    return fig


def _sweep_dims(ds: xr.Dataset) -> list[str]:
    import json

    return json.loads(ds.attrs.get("sweep_axes", "[]")) or list(ds.dims)


def _label(ds: xr.Dataset, dim: str) -> str:
    units = ds[dim].attrs.get("units", "")
    return f"{dim} ({units})" if units and units != "1" else dim
