"""Helpers shared by the NLTV figures 7-9 and 11-14 (private)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .. import GearPair, PeriodicOrbit, StaticTE, Trajectory, periodic_orbit, simulate
from ..friction import Coulomb
from ..solvers import DoPri5, Record, SteadyState
from ._data import kind_var, status_var, var, verdict_var

__all__ = [
    "BASE",
    "fig11_pair",
    "fig13_pair",
    "fig11_runs",
    "fig13_runs",
    "crossings",
    "line_ratios",
    "trajectory_vars",
    "orbits",
    "orbit_vars",
    "SEARCH_CYCLES",
]

BASE = GearPair.vaishya_singh_2001()
#: Gamma of the Figure 13/14 case: the paper's 1.473 lies just outside the saddle-node zone
#: of geardyn's baseline (upper edge near 1.4705); 1.4705 is the closest point inside it
GAMMA_13 = 1.4705


def fig11_pair() -> GearPair:
    """Figures 11/12: Gamma = 1.532, 1490 rpm, zeta = 0.05, mu0 = 0.1 (Coulomb), eps = 0."""
    return BASE.replace(
        contact_ratio=1.532,
        speed_rpm=1490.0,
        damping_ratio=0.05,
        friction=Coulomb(0.1),
        static_te=StaticTE(),
    )


def fig13_pair() -> GearPair:
    """Figures 13/14: Gamma = 1.4705, 1490 rpm, zeta = 0.001, mu0 = 0.1 (Coulomb), eps = 0."""
    return fig11_pair().replace(contact_ratio=GAMMA_13, damping_ratio=0.001)


@lru_cache(maxsize=4)
def fig11_runs(quick: bool) -> tuple[Trajectory, Trajectory, int]:
    """(LTV, NLTV) runs of Figures 11/12 from the static deflection, every cycle recorded."""
    pair = fig11_pair()
    cycles = 40 if quick else 80
    spc = 128 if quick else 256
    kw = dict(cycles=cycles, solver=DoPri5(), record=Record(samples_per_cycle=spc, cycles=None))
    return simulate(pair, model="ltv", **kw), simulate(pair, model="nltv", **kw), cycles


@lru_cache(maxsize=4)
def fig13_runs(quick: bool) -> tuple[Trajectory, Trajectory]:
    """(LTV, NLTV) runs of Figures 13/14: LTV until it diverges (100 x the static
    deflection scale), NLTV to its steady state."""
    pair = fig13_pair()
    spc = 64 if quick else 128
    rec = Record(samples_per_cycle=spc, cycles=None)
    div = 100.0 * pair.deflection_scale
    ltv = simulate(pair, model="ltv", cycles=2000, solver=DoPri5(), record=rec, divergence=div)
    nltv = simulate(
        pair,
        model="nltv",
        cycles=3000,
        solver=DoPri5(),
        steady_state=SteadyState(rtol=1e-6),
        record=Record(samples_per_cycle=spc, cycles=None),
    )
    return ltv, nltv


def crossings(vs: np.ndarray, tol: float = 1e-6) -> list[int]:
    """Sign reversals of each column of ``vs`` (m/s); NaN (out of contact) is skipped and
    values within ``tol`` of zero (V_s held at zero in a sliding mode) count as zero."""
    out = []
    for i in range(vs.shape[1]):
        x = vs[:, i]
        x = x[np.isfinite(x)]
        s = np.where(np.abs(x) <= tol, 0.0, np.sign(x))
        s = s[s != 0]
        out.append(int(np.sum(s[1:] != s[:-1])))
    return out


def line_ratios(tr: Trajectory, cycles: int, orders: int = 12) -> np.ndarray:
    """Amplitudes of mesh orders 1..orders over the last ``cycles`` recorded cycles,
    divided by the largest of them."""
    sp = tr.spectrum(cycles=cycles)
    amp = sp.at_orders(np.arange(1, orders + 1))
    return amp / np.max(amp)


def trajectory_vars(tr: Trajectory, tag: str, dim: str) -> dict[str, tuple]:
    """Numeric NetCDF variables of one recorded trajectory."""
    model = tag.upper()
    return {
        f"time_{tag}": var((dim,), tr.time, "s", f"sample time, {model} run"),
        f"delta_{tag}": var((dim,), tr.delta, "m", f"dynamic transmission error, {model} run"),
        f"delta_dot_{tag}": var((dim,), tr.delta_dot, "m/s", f"rate of the DTE, {model} run"),
        f"mu_{tag}": var((dim, "tooth_pair"), tr.mu, "1", f"friction coefficient, {model} run"),
        f"status_{tag}": status_var((), tr.status, f"status of the {model} run"),
        f"cycles_{tag}": var((), tr.cycles, "1", f"mesh cycles integrated, {model} run"),
    }


#: budget of the plain run from rest that looks for a stable orbit (as analyses.Orbit)
SEARCH_CYCLES = 3000


@lru_cache(maxsize=8)
def orbits(pair: GearPair) -> tuple[PeriodicOrbit, PeriodicOrbit]:
    """(the period-1 NLTV orbit next to the exact LTV periodic state, the orbit that decides
    boundedness): the second is the first where that is stable, else the stable orbit of
    period 1 or 2 found from the end of a plain run from rest of up to
    :data:`SEARCH_CYCLES` cycles, else again the first (see geardyn.periodic_orbit)."""
    near = periodic_orbit(pair)
    if near.stable:
        return near, near
    return near, periodic_orbit(pair, search_cycles=SEARCH_CYCLES)


def orbit_vars(orbit: PeriodicOrbit, tag: str, what: str) -> dict[str, tuple]:
    """Numeric NetCDF variables of one periodic orbit (multipliers as real and imaginary
    parts along the dimension ``multiplier``)."""
    mu = orbit.multipliers
    return {
        f"verdict_{tag}": verdict_var((), orbit.verdict, f"verdict of {what}"),
        f"status_{tag}": status_var((), orbit.status, f"status of {what}"),
        f"kind_{tag}": kind_var((), orbit.kind, f"kind of the largest multiplier of {what}"),
        f"multiplier_re_{tag}": var(("multiplier",), mu.real, "1", f"Re multipliers, {what}"),
        f"multiplier_im_{tag}": var(("multiplier",), mu.imag, "1", f"Im multipliers, {what}"),
        f"spectral_radius_{tag}": var(
            (), orbit.spectral_radius, "1", f"largest |multiplier| of {what}"
        ),  # fmt: skip
        f"period_{tag}": var((), orbit.period, "1", f"period of {what}, mesh cycles"),
        f"p2p_{tag}": var((), orbit.peak_to_peak, "m", f"peak-to-peak DTE of {what}"),
    }


def multipliers_text(orbit: PeriodicOrbit) -> str:
    """ "-1.0069, -0.6099" (real) or "0.95 +/- 0.12i" for a caption."""
    out = []
    for m in orbit.multipliers:
        if abs(m.imag) > 1e-9 * abs(m):
            if m.imag > 0:
                out.append(f"{m.real:.4f} +/- {m.imag:.4f}i")
        else:
            out.append(f"{m.real:.4f}")
    return ", ".join(out)
