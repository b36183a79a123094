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

#: the cells of a numeric variable without a number, by why: (label, neutral colour), in
#: legend order. A cell's reason is its status ("pending": not computed yet), or +inf.
_NO_VALUE = {
    "+inf": ("+inf", "black"),
    "-inf": ("-inf", "0.15"),
    "diverged": ("diverged", "0.3"),
    "not_converged": ("not converged", "0.45"),
    "failed": ("failed", "0.6"),
    "unstable": ("unstable", "0.7"),
    "pending": ("not computed", "0.88"),
    "": ("no value", "white"),
}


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
    else their first value is taken.

    Points without a number are never coloured as values: on a map of a numeric
    variable they are drawn in neutral colours, one per reason, each with a legend
    entry -- "diverged", "failed", "not converged", "not computed" (a partial store),
    "+inf" (with the variable's ``positive_infinity`` attribute, e.g. ``L_delta`` where
    the LTV run diverged and the NLTV run stayed bounded) or "no value". The reason is
    the status the variable names in its ``ancillary_variables`` attribute (else
    ``status_<suffix>``, else ``status``). A curve marks them along its bottom edge. On
    a categorical map, points not computed are shown as "not computed".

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
    first: dict[str, int] = {}
    if da.ndim > 2:
        xd = x or da.dims[-1]
        others = [d for d in da.dims if d != xd]
        first = {d: 0 for d in others[1:]}
        da = da.isel(first)
    why = _why_no_value(ds, variable, da, select, first)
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
            z = np.where(np.isfinite(da.values), da.values, np.nan)
            ax.plot(da[xd].values, z, "-")
            if log:
                ax.set_yscale("log")
            ax.set_ylabel(f"{variable} ({units})" if units else variable)
            handles = []
            for key, (label, color) in _present(why, da.attrs):
                sel = why == key
                handles += ax.plot(da[xd].values[sel], np.full(int(sel.sum()), 0.02), "s",
                                   color=color, mec="0.2", mew=0.5, label=label,
                                   transform=ax.get_xaxis_transform())  # fmt: skip
            if handles:
                ax.legend(handles=handles, loc="upper left", fontsize="small", framealpha=0.8)
        ax.set_xlabel(_label(ds, xd))
    else:
        xd = x or da.dims[-1]
        if xd not in da.dims:
            raise ParameterError("sweep_plot(x)", x, f"one of {list(da.dims)}")
        yd = [d for d in da.dims if d != xd][0]
        order = [da.dims.index(yd), da.dims.index(xd)]
        da = da.transpose(yd, xd)
        why = np.transpose(why, order)
        X, Y = da[xd].values, da[yd].values
        if categorical:
            vals = np.asarray(da.values).astype(str)
            cats = [c for c in sorted(set(vals.ravel().tolist())) if c != "pending"]
            colors = [f"C{i}" for i in range(len(cats))]
            entries = list(zip(cats, zip(cats, colors, strict=True), strict=True))
            if (vals == "pending").any():
                entries.append(("pending", _NO_VALUE["pending"]))
            _category_cells(ax, X, Y, vals, entries)
        else:
            from matplotlib.colors import LogNorm

            z = np.asarray(da.values, dtype=float)
            z = np.where(np.isfinite(z), z, np.nan)
            norm = None
            if log:
                pos = z[np.isfinite(z) & (z > 0)]
                if pos.size:
                    norm = LogNorm(vmin=pos.min(), vmax=pos.max())
                z = np.where(z > 0, z, np.nan)
            mesh = ax.pcolormesh(X, Y, z, shading="nearest", norm=norm, cmap="viridis")
            fig.colorbar(mesh, ax=ax, label=f"{variable} ({units})" if units else variable)
            _category_cells(ax, X, Y, why, _present(why, da.attrs))
        ax.set_xlabel(_label(ds, xd))
        ax.set_ylabel(_label(ds, yd))
    if done is not None:
        total = int(np.prod([ds.sizes[d] for d in _sweep_dims(ds) if d in ds.sizes]))
        if done < total:
            title += f"  [partial: {done}/{total} points]"
    import textwrap

    ax.set_title("\n".join(textwrap.wrap(title, 80)), fontsize="medium")
    return fig


def _why_no_value(ds: xr.Dataset, variable: str, da: xr.DataArray,
                  select: dict[str, float], first: dict[str, int]) -> np.ndarray:  # fmt: skip
    """Per cell of ``da``: None where it holds a finite number (or is categorical), else a
    key of :data:`_NO_VALUE`: "+inf", "-inf", or the status of the point."""
    out = np.full(da.shape, None, dtype=object)
    if da.dtype.kind in "USO":
        return out
    z = np.asarray(da.values, dtype=float)
    out[np.isnan(z)] = ""
    out[z == np.inf] = "+inf"
    out[z == -np.inf] = "-inf"
    name = _status_name(ds, variable)
    if name is None:
        return out
    st = ds[name]
    for dim, val in select.items():
        if dim in st.dims:
            st = st.sel({dim: val}, method="nearest")
    st = st.isel({d: i for d, i in first.items() if d in st.dims})
    st = np.asarray(st.broadcast_like(da).transpose(*da.dims).values).astype(str)
    nan = np.isnan(z)
    known = np.isin(st, [k for k in _NO_VALUE if k not in ("", "+inf", "-inf")])
    out[nan & known] = st[nan & known]
    return out


def _status_name(ds: xr.Dataset, variable: str) -> str | None:
    """The status variable that says why ``variable`` has no value at a point."""
    names = str(ds[variable].attrs.get("ancillary_variables", "")).split()
    names += [f"status_{variable.rsplit('_', 1)[-1]}", "status"]
    for n in names:
        if n in ds.data_vars and (n == "status" or n.startswith("status_")):
            return n
    return None


def _present(why: np.ndarray, attrs) -> list[tuple[str, tuple[str, str]]]:
    """The (key, (legend label, colour)) of the reasons present in ``why``, in legend
    order; +inf and -inf labelled with the variable's own explanation, if it has one."""
    out = []
    for key, (label, color) in _NO_VALUE.items():
        if (why == key).any():
            meaning = attrs.get({"+inf": "positive_infinity", "-inf": "negative_infinity"}
                                .get(key, ""), "")  # fmt: skip
            out.append((key, (f"{label}: {meaning}" if meaning else label, color)))
    return out


def _category_cells(ax, X, Y, values: np.ndarray, entries) -> None:
    """Draw the cells whose ``values`` equal an entry's key in its colour, with a legend
    entry each; entries: (key, (label, colour))."""
    if not entries:
        return
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    codes = np.full(values.shape, np.nan)
    for i, (key, _) in enumerate(entries):
        codes[values == key] = i
    colors = [c for _, (_, c) in entries]
    norm = BoundaryNorm(np.arange(len(entries) + 1) - 0.5, len(entries))
    ax.pcolormesh(X, Y, codes, cmap=ListedColormap(colors), norm=norm, shading="nearest")
    ax.legend(
        handles=[Patch(facecolor=c, edgecolor="0.4", label=lab) for _, (lab, c) in entries],
        loc="upper left",
        fontsize="small",
        framealpha=0.8,
    )


def _sweep_dims(ds: xr.Dataset) -> list[str]:
    import json

    return json.loads(ds.attrs.get("sweep_axes", "[]")) or list(ds.dims)


def _label(ds: xr.Dataset, dim: str) -> str:
    units = ds[dim].attrs.get("units", "")
    return f"{dim} ({units})" if units and units != "1" else dim
