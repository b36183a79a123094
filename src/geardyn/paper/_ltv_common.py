"""Helpers shared by the LTV figures 3-6 (private)."""

from __future__ import annotations

import numpy as np

from .._ltv.floquet import Zone, ltv_response
from .._model.pair import GearPair
from ..codes import FloquetKind
from ..status import Status

#: integer codes for statuses stored in the NetCDF files (numeric variables only)
STATUS_CODES = {s.value: int(s.code) for s in Status}
STATUS_ATTR = ", ".join(f"{i}: {s}" for s, i in STATUS_CODES.items())
KIND_ATTR = ", ".join(f"{int(k)}: {k.label}" for k in FloquetKind)


def at(pair: GearPair, f_mesh: float, **changes) -> GearPair:
    """``pair`` at the speed giving mesh frequency ``f_mesh`` (Hz)."""
    return pair.replace(speed_rpm=pair.speed_for_mesh_frequency(float(f_mesh)), **changes)


def settle(
    pair: GearPair,
    *,
    samples_per_cycle: int = 1024,
    tol: float = 1e-9,
    chunk: int = 200,
    max_cycles: int = 6000,
):
    """Exact transient from the static deflection, run until two successive cycles agree.

    Returns ``(last_cycle_delta, cycles_run, status)``; ``last_cycle_delta`` has
    ``samples_per_cycle`` samples, NaN if the run diverged or did not settle.
    """
    state: str | tuple[float, float] = "static"
    total = 0
    spc = samples_per_cycle
    while total < max_cycles:
        r = ltv_response(pair, cycles=chunk, samples_per_cycle=spc, initial=state)
        total += r.cycles
        if r.status is Status.DIVERGED or r.cycles < 2:
            return np.full(spc, np.nan), total, Status.DIVERGED
        last = r.delta[(r.cycles - 1) * spc : r.cycles * spc]
        prev = r.delta[(r.cycles - 2) * spc : (r.cycles - 1) * spc]
        ptp = float(np.ptp(last))
        if np.max(np.abs(last - prev)) <= tol * max(ptp, 1e-30):
            return last, total, Status.OK
        state = (float(r.delta[-1]), float(r.delta_dot[-1]))
    return np.full(spc, np.nan), total, Status.NOT_CONVERGED


def harmonic_amplitudes(samples: np.ndarray, harmonics: int) -> np.ndarray:
    """Mean and magnitudes of harmonics 1..H from one cycle of uniform samples."""
    c = np.fft.rfft(samples) / samples.size
    amp = 2.0 * np.abs(c[: harmonics + 1])
    amp[0] = c[0].real
    return amp


def zones_arrays(zones: list[Zone]) -> dict[str, tuple]:
    """Zones as numeric NetCDF variables."""
    lo = np.array([z.lo for z in zones], dtype=float)
    hi = np.array([z.hi for z in zones], dtype=float)
    kind = np.array([FloquetKind[z.kind.upper()] for z in zones], dtype=np.int32)
    return {
        "zone_lo": (("zone",), lo, {"units": "Hz"}),
        "zone_hi": (("zone",), hi, {"units": "Hz"}),
        "zone_kind": (("zone",), kind, {"codes": KIND_ATTR}),
    }


def peak(freqs: np.ndarray, values: np.ndarray, lo: float, hi: float) -> tuple[float, float]:
    """(frequency, value) of the largest ``values`` with ``lo <= freqs <= hi``."""
    sel = (freqs >= lo) & (freqs <= hi) & np.isfinite(values)
    i = np.argmax(np.where(sel, values, -np.inf))
    return float(freqs[i]), float(values[i])
