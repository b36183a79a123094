"""Helpers shared by the backlash figures 18-21 (private).

The contact model is that of docs/conventions.md §9.1: x = delta - eps(t), the drive flank
in contact for x > 0, the teeth apart for -b <= x <= 0, the back flank in contact for
x < -b.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .. import GearPair, MeshCycle, Trajectory, frequency_response, periodic_many, simulate_many
from ..solvers import Record

__all__ = [
    "BACKLASH",
    "baseline",
    "ratio_grid",
    "sweeps",
    "linear_reference",
    "band_edges",
    "agree",
    "contact_coordinate",
]

#: the backlash of the figures, m along the line of action
BACKLASH = 100e-6
#: mesh cycles run at each speed of a frequency response (from the previous speed's end)
CYCLES = 200
#: samples per cycle of the one-cycle runs that give the linear mesh's contact coordinate
_SPC_LINEAR = 256


def baseline(zeta: float = 0.01, torque: float | None = None,
             backlash: float | None = BACKLASH) -> GearPair:  # fmt: skip
    """The baseline (Coulomb mu0 = 0.1) with damping ratio ``zeta``, the input torque
    (default the baseline's 226 N m) and the backlash (default :data:`BACKLASH`)."""
    base = GearPair.vaishya_singh_2001()
    kw = {"damping_ratio": zeta, "backlash": backlash}
    if torque is not None:
        kw["torque"] = torque
    return base.replace(**kw)


def ratio_grid(lo: float, hi: float, step: float) -> np.ndarray:
    """Mesh frequencies as multiples of f_n, from ``lo`` to ``hi`` in steps ``step``."""
    n = int(round((hi - lo) / step)) + 1
    return np.round(lo + step * np.arange(n), 10)


def speeds(pair: GearPair, ratios: np.ndarray) -> list[float]:
    """Pinion speeds (rpm) of the mesh frequencies ``ratios`` x f_n of ``pair``."""
    fn = pair.natural_frequency_hz
    return [pair.speed_for_mesh_frequency(float(r) * fn) for r in ratios]


@lru_cache(maxsize=16)
def sweeps(pair: GearPair, ratios: tuple[float, ...], cycles: int = CYCLES):
    """Run-up and run-down frequency response (NLTV, default solver) of ``pair`` over the
    mesh frequencies ``ratios`` x f_n."""
    return frequency_response(pair, speed_rpm=speeds(pair, np.array(ratios)), cycles=cycles,
                              direction="both")  # fmt: skip


def contact_coordinate(tr: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(x, x') = (delta - eps, delta' - eps') at the recorded samples, m and m/s."""
    cyc = MeshCycle(tr.pair)
    t = tr.phase * cyc.t_c
    return tr.delta - cyc.static_te(t), tr.delta_dot - cyc.static_te_rate(t)


@lru_cache(maxsize=16)
def linear_reference(pair: GearPair, ratios: tuple[float, ...]):
    """The exact periodic response of the linear mesh (``backlash=None``) at the mesh
    frequencies ``ratios`` x f_n, and the extremes of its contact coordinate x over one
    cycle: (PeriodicBatch, x_min, x_max), m. Where x_min < 0 the linear mesh would pull
    the teeth together: with a backlash, they separate."""
    lin = pair.replace(backlash=None)
    pairs = [lin.replace(speed_rpm=s) for s in speeds(lin, np.array(ratios))]
    pb = periodic_many(pairs)
    ok = np.asarray(pb.status) == "ok"
    starts = [
        (float(s[0]), float(s[1])) if good else (MeshCycle(q).static_deflection(), 0.0)
        for q, s, good in zip(pairs, pb.initial_state, ok, strict=True)
    ]
    runs = simulate_many(pairs, model="ltv", cycles=1, initial=starts,
                         record=Record(samples_per_cycle=_SPC_LINEAR, cycles=1))  # fmt: skip
    xmin = np.full(len(pairs), np.nan)
    xmax = np.full(len(pairs), np.nan)
    for i, tr in enumerate(runs):
        if ok[i] and tr.ok:
            x, _ = contact_coordinate(tr)
            xmin[i], xmax[i] = float(x.min()), float(x.max())
    return pb, xmin, xmax


#: two sweeps are on the same branch at a speed where their peak-to-peak values agree to this
AGREE = 0.02


def agree(ds) -> np.ndarray:
    """Per speed: the run-up and the run-down have the same peak-to-peak (to :data:`AGREE`,
    relative), i.e. are on the same branch."""
    up = np.asarray(ds["peak_to_peak"].sel(direction="up").values, dtype=float)
    dn = np.asarray(ds["peak_to_peak"].sel(direction="down").values, dtype=float)
    with np.errstate(invalid="ignore"):
        return np.abs(up - dn) <= AGREE * np.maximum(up, dn)


def band_edges(ds, centre: int) -> tuple[int, int] | None:
    """Indices (k_low, k_high) of the hysteresis band of a frequency response below the
    resonance at index ``centre`` (along ``speed_rpm``): the stretch of speeds, next below
    the one around ``centre`` where both sweeps agree, at which the run-up and the run-down
    are on different branches (peak-to-peak values apart by more than :data:`AGREE`).

    The run-down leaves its branch between ``k_low`` and ``k_low - 1`` (the jump down), the
    run-up reaches the run-down's branch between ``k_high`` and ``k_high + 1`` (the jump
    up). None if the sweeps agree all the way down from ``centre`` (no band)."""
    same = agree(ds)
    a = centre
    while a > 0 and same[a - 1]:
        a -= 1
    if a == 0:
        return None
    c = a - 1
    while c > 0 and not same[c - 1]:
        c -= 1
    return c, a - 1


def resonance_index(pb, ratios: np.ndarray, lo: float = 0.8, hi: float = 1.2) -> int:
    """Index of the largest exact linear-mesh peak-to-peak with ``lo`` <= f/f_n <= ``hi``
    (the primary resonance)."""
    p2p = np.where(np.asarray(pb.status) == "ok", pb.peak_to_peak, np.nan)
    sel = (ratios >= lo) & (ratios <= hi)
    return int(np.nanargmax(np.where(sel, p2p, np.nan)))
