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


#: the categories of the orbit-verdict maps (Figures 15, 16): name -> (colour, legend)
ORBIT_CATEGORIES = {
    "stable_p1": ("C2", "stable NLTV orbit, period 1"),
    "stable_p2": ("C1", "stable NLTV orbit, period 2"),
    "unstable_orbit": ("C3", "unstable NLTV orbit only"),
    "no_orbit": ("0.35", "no NLTV orbit found"),
}

ORBIT_METHOD = (
    "geardyn.analyses.Orbit: Newton on the period map with its exact Jacobian (variational "
    "equations and saltation matrices) from the exact LTV periodic state; where that orbit "
    "is not stable, a plain run from rest of up to 3000 cycles and a search for a stable "
    "orbit of period 1, then 2, from its end"
)


def orbit_category(verdict: np.ndarray, period: np.ndarray) -> np.ndarray:
    """Verdict names and periods to the keys of :data:`ORBIT_CATEGORIES` ("" elsewhere)."""
    v = np.asarray(verdict).astype(str)
    out = np.full(v.shape, "", dtype=object)
    stable = v == "stable_orbit"
    out[stable & (period == 1)] = "stable_p1"
    out[stable & (period == 2)] = "stable_p2"
    out[v == "unstable_orbit"] = "unstable_orbit"
    out[v == "no_orbit"] = "no_orbit"
    return out


def orbit_counts(cat: np.ndarray) -> dict[str, int]:
    """Number of points of each orbit category."""
    return {k: int((np.asarray(cat) == k).sum()) for k in ORBIT_CATEGORIES}


def unstable_orbit_map(pair, gamma: np.ndarray, rpm: np.ndarray) -> xr.Dataset:
    """Exact LTV Floquet stability over ``gamma`` x ``rpm`` and, at its unstable points
    only, the NLTV orbit verdict of :class:`geardyn.analyses.Orbit` (defaults).

    Variables: ``spectral_radius``, ``kind`` (names), ``orbit_verdict`` (names, "" at the
    LTV-stable points), ``orbit_period``, ``orbit_spectral_radius``, ``orbit_p2p`` (NaN
    there).
    """
    from .. import sweep

    fl = sweep(
        pair, ["floquet"], contact_ratio=gamma, speed_rpm=rpm, progress=False, chunk_size=4096
    )
    rho = fl.spectral_radius.values
    idx = np.argwhere(rho > 1.0)
    pairs = [pair.replace(contact_ratio=float(gamma[i]), speed_rpm=float(rpm[j])) for i, j in idx]
    shape = rho.shape
    verdict = np.full(shape, "", dtype=object)
    num = {k: np.full(shape, np.nan) for k in ("orbit_period", "orbit_spectral_radius",
                                               "orbit_p2p")}  # fmt: skip
    if pairs:
        out = analyses.Orbit().compute(pairs)
        at = tuple(idx.T)
        verdict[at] = out["orbit_verdict"]
        for k in num:
            num[k][at] = out[k]
    dims = ("contact_ratio", "speed_rpm")
    return xr.Dataset(
        {
            "spectral_radius": (dims, rho),
            "kind": (dims, fl.kind.values.astype(str)),
            "orbit_verdict": (dims, verdict),
            **{k: (dims, v) for k, v in num.items()},
        },
        coords={"contact_ratio": np.asarray(gamma), "speed_rpm": np.asarray(rpm)},
        attrs={
            "analyses_floquet": fl.attrs["analyses"],
            "analyses_orbit": str(analyses.Orbit().settings()),
        },  # fmt: skip
    )


def orbit_map_for_netcdf(ds: xr.Dataset, suffix: str = "") -> xr.Dataset:
    """:func:`unstable_orbit_map`'s dataset with its names as codes, units and long names."""
    from ._data import kind_var, var, verdict_var

    dims = tuple(f"{d}{suffix}" for d in ("contact_ratio", "speed_rpm"))
    return xr.Dataset(
        {
            "spectral_radius": var(
                dims, ds.spectral_radius.values, "1", "LTV Floquet spectral radius"
            ),
            "kind": kind_var(dims, ds.kind.values, "LTV Floquet kind"),
            "orbit_verdict": verdict_var(
                dims, ds.orbit_verdict.values, "NLTV orbit verdict (missing: LTV stable, not asked)"
            ),
            "orbit_period": var(
                dims, ds.orbit_period.values, "1", "period of the NLTV orbit, mesh cycles"
            ),
            "orbit_spectral_radius": var(
                dims, ds.orbit_spectral_radius.values, "1", "largest |multiplier| of the NLTV orbit"
            ),
            "orbit_p2p": var(dims, ds.orbit_p2p.values, "m", "peak-to-peak DTE of the NLTV orbit"),
        },  # fmt: skip
        coords={
            dims[0]: var(dims[0], ds.contact_ratio.values, "1", "contact ratio"),
            dims[1]: var(dims[1], ds.speed_rpm.values, "rpm", "pinion speed"),
        },
    )
