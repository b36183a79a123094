"""Helpers shared by the map figures 10, 15 and 16 (private)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .. import analyses, datasets

#: time-integration settings of the map figures: at most 300 mesh cycles per point,
#: stopping at steady state (successive cycles agree to 1e-6)
CYCLES = 300

#: how the map figures start their runs (see geardyn.analyses): LTV at the exact periodic
#: state where it is stable, NLTV there too, refined by shooting; elsewhere from rest
STARTS = (
    "Runs start at the exact LTV periodic state where that is Floquet-stable (the NLTV runs "
    "refined to their own periodic orbit by shooting, kept only if stable), elsewhere at "
    "rest at the static deflection as in the paper; the steady state is then confirmed by "
    "integration."
)


def time_analyses(cycles: int = CYCLES) -> list[analyses.Analysis]:
    """The LTV and NLTV peak-to-peak analyses used by the maps."""
    return [
        analyses.LTV(cycles=cycles, initial="periodic"),
        analyses.NLTV(cycles=cycles, initial="shooting"),
    ]


def for_netcdf(ds: xr.Dataset) -> xr.Dataset:
    """A sweep dataset ready for NetCDF3 (no strings): its categorical variables back to
    the codes of :mod:`geardyn.datasets` ("pending" points missing), attributes as text."""
    out = datasets.encode_dataset(ds, missing="pending")
    for k, v in list(out.attrs.items()):
        if not isinstance(v, str | int | float):
            out.attrs[k] = str(v)
    return out


def counts(values: np.ndarray) -> str:
    """ "ok: 180, diverged: 20" for an array of status strings."""
    u, c = np.unique(np.asarray(values).astype(str), return_counts=True)
    return ", ".join(f"{a}: {b}" for a, b in zip(u, c, strict=True))
