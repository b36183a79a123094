"""Does friction stabilise the LTV-unstable zones? Orbit verdicts over the Figure 16 map.

For every point of the Figure 16 grid (contact ratio 1.1-1.9 x pinion speed 500-14000 rpm,
the baseline pair, zeta = 0.01) where the exact Floquet analysis of the LTV model is
unstable (spectral radius > 1), ask whether the NLTV model has a stable periodic orbit
(:class:`geardyn.analyses.Orbit`: Newton from the LTV periodic state, and where that orbit
is not stable a plain run from rest of up to 3000 cycles and a Newton search for period 1,
then 2, from its end). Counted per friction law (Coulomb mu0 = 0.1; Arctan mu0 = 0.1 with
v0 = 0.001, 0.01, 0.1 m/s) and rigid-body treatment ("project", "ground", "filter"):

* LTV-unstable points (period doubling / saddle node / complex);
* among them: a stable NLTV orbit of period 1, of period 2; an unstable orbit only; no
  orbit found;
* the range of the LTV spectral radius rho over the points friction stabilises.

Usage::

    python benchmarks/study_orbit_verdicts.py              # 100 x 200 for every combination
    python benchmarks/study_orbit_verdicts.py --quick      # 20 x 50 for every combination
    python benchmarks/study_orbit_verdicts.py --full-only coulomb/project   # that one full,
                                                           # the others on the quick grid

The grid used for each row is printed with it.
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import geardyn  # noqa: E402
from geardyn import analyses  # noqa: E402
from geardyn.friction import Arctan, Coulomb  # noqa: E402

GAMMA = (1.1, 1.9)
RPM = (500.0, 14000.0)
FULL = (100, 200)
QUICK = (20, 50)
LAWS = {
    "coulomb": Coulomb(0.1),
    "arctan_v0.001": Arctan(0.1, 0.001),
    "arctan_v0.01": Arctan(0.1, 0.01),
    "arctan_v0.1": Arctan(0.1, 0.1),
}
RIGID = ("project", "ground", "filter")
CHUNK = 512


def ltv_unstable(pair: geardyn.GearPair, shape: tuple[int, int]):
    """Pairs, rho and kinds of the LTV-unstable points of the map grid of ``shape``."""
    g = np.linspace(*GAMMA, shape[0])
    r = np.linspace(*RPM, shape[1])
    fl = geardyn.sweep(
        pair, ["floquet"], contact_ratio=g, speed_rpm=r, progress=False, chunk_size=4096
    )
    rho = fl.spectral_radius.values
    kind = fl.kind.values.astype(str)
    idx = np.argwhere(rho > 1.0)
    pairs = [pair.replace(contact_ratio=float(g[i]), speed_rpm=float(r[j])) for i, j in idx]
    return pairs, rho[tuple(idx.T)], kind[tuple(idx.T)]


def verdicts(pairs, rigid_body: str) -> dict[str, np.ndarray]:
    """analyses.Orbit over ``pairs`` (in chunks), its variables concatenated."""
    orbit = analyses.Orbit(rigid_body=rigid_body)
    parts = [orbit.compute(pairs[k : k + CHUNK]) for k in range(0, len(pairs), CHUNK)]
    keys = ("orbit_verdict", "orbit_period", "orbit_spectral_radius", "orbit_p2p")
    return {k: np.concatenate([p[k] for p in parts]) for k in keys}


def count(rho, kind, out) -> dict[str, object]:
    v = out["orbit_verdict"].astype(str)
    per = out["orbit_period"]
    st = v == "stable_orbit"
    return {
        "n": int(rho.size),
        "pd": int((kind == "period_doubling").sum()),
        "sn": int((kind == "saddle_node").sum()),
        "cx": int((kind == "complex").sum()),
        "stable_p1": int((st & (per == 1)).sum()),
        "stable_p2": int((st & (per == 2)).sum()),
        "stable_pd": int((st & (kind == "period_doubling")).sum()),
        "stable_sn": int((st & (kind == "saddle_node")).sum()),
        "unstable": int((v == "unstable_orbit").sum()),
        "none": int((v == "no_orbit").sum()),
        "rho_min": float(rho[st].min()) if st.any() else float("nan"),
        "rho_max": float(rho[st].max()) if st.any() else float("nan"),
    }


HEADER = (
    f"{'friction':<14} {'rigid body':<8} {'grid':>7} {'LTV-unst.':>9} {'PD/SN/cx':>11} "
    f"{'stable p1':>9} {'stable p2':>9} {'(PD/SN)':>9} {'unstable':>8} {'no orbit':>8} "
    f"{'rho min':>8} {'rho max':>8} {'time s':>7}"
)


def row(law: str, rb: str, shape, c, seconds: float) -> str:
    grid = f"{shape[0]}x{shape[1]}"
    kinds = f"{c['pd']}/{c['sn']}/{c['cx']}"
    stab = f"{c['stable_pd']}/{c['stable_sn']}"
    rng = (
        f"{c['rho_min']:>8.4f} {c['rho_max']:>8.4f}"
        if np.isfinite(c["rho_min"])
        else f"{'-':>8} {'-':>8}"
    )
    return (
        f"{law:<14} {rb:<8} {grid:>7} {c['n']:>9} {kinds:>11} {c['stable_p1']:>9} "
        f"{c['stable_p2']:>9} {stab:>9} {c['unstable']:>8} {c['none']:>8} {rng} {seconds:>7.0f}"
    )


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help=f"the {QUICK[0]} x {QUICK[1]} grid")
    ap.add_argument(
        "--full-only",
        metavar="LAW/RIGID",
        help="only this combination on the full grid, the others on the quick grid",
    )
    ap.add_argument("--laws", default=",".join(LAWS), help="comma-separated subset of laws")
    ap.add_argument("--rigid", default=",".join(RIGID), help="comma-separated rigid bodies")
    args = ap.parse_args(argv)
    base = geardyn.GearPair.vaishya_singh_2001()
    print(
        f"Orbit verdicts at the LTV-unstable points of the Figure 16 map (contact ratio "
        f"{GAMMA[0]}-{GAMMA[1]}, {RPM[0]:g}-{RPM[1]:g} rpm, zeta = {base.damping_ratio:g}); "
        "analyses.Orbit defaults (Newton from the LTV state, else a 3000-cycle run from rest "
        "and a search for period 1 then 2)."
    )
    if args.full_only:
        print(
            f"Full {FULL[0]} x {FULL[1]} grid for {args.full_only} only; every other "
            f"combination on the quick {QUICK[0]} x {QUICK[1]} grid (see the grid column)."
        )
    elif args.quick:
        print(f"Quick grid {QUICK[0]} x {QUICK[1]} for every combination.")
    print("PD/SN/cx: LTV kinds (period doubling, saddle node, complex); (PD/SN): stable orbits")
    print("at PD and at SN points; rho min/max: LTV spectral radius over the stabilised points.")
    print(HEADER, flush=True)
    for law in args.laws.split(","):
        pair = base.replace(friction=LAWS[law])
        cache = {}
        for rb in args.rigid.split(","):
            if args.full_only:
                shape = FULL if args.full_only == f"{law}/{rb}" else QUICK
            else:
                shape = QUICK if args.quick else FULL
            t0 = time.perf_counter()
            if shape not in cache:
                cache[shape] = ltv_unstable(pair, shape)
            pairs, rho, kind = cache[shape]
            out = verdicts(pairs, rb) if pairs else {"orbit_verdict": np.array([]),
                                                      "orbit_period": np.array([])}  # fmt: skip
            c = count(rho, kind, out)
            print(row(law, rb, shape, c, time.perf_counter() - t0), flush=True)


if __name__ == "__main__":
    main()
