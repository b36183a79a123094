"""Benchmark: the Figure 16 map as a sweep, in process and on a Dask LocalCluster.

Workload (the Figure 16 map): 100 contact ratios (1.1-1.9) x 200 pinion speeds (500-14 000 rpm),
zeta = 0.01, Coulomb mu0 = 0.1 (the baseline pair).

1. LTV Floquet alone (exact multipliers), in process. Baseline in the same process: a
   loop of single-pair ``geardyn.floquet`` calls on a sample of the points.
2. LTV + NLTV peak-to-peak by time integration with steady-state detection, at most 300
   mesh cycles per point, in process, DoPri5 (rtol 1e-6), each run started at the exact
   LTV periodic state where that is Floquet-stable (LTV: ``initial="periodic"``; NLTV:
   ``initial="shooting"``, refined to its own periodic orbit), else at rest at the static
   deflection. Baselines in the same process: a loop of single-pair
   ``geardyn.simulate`` calls from the static deflection on a sample of the points, and
   the sweep itself started from the static deflection (the paper's initial condition) on
   a sub-grid, with the peak-to-peak difference between the two starts.
3. The same sweeps on a dask.distributed LocalCluster (2 single-threaded workers):
   overhead against in process.

Usage: ``python benchmarks/bench_sweep.py [--scale S]`` (S < 1 shrinks both axes of the
time-integration map, e.g. 0.25 for a 25 x 50 map; the Floquet map is always full size).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import geardyn
from geardyn import analyses


def _counts(values) -> dict[str, int]:
    u, c = np.unique(np.asarray(values).astype(str), return_counts=True)
    return {str(a): int(b) for a, b in zip(u, c, strict=True)}


def timed(fn, *args, **kwargs):
    t = time.perf_counter()
    out = fn(*args, **kwargs)
    return time.perf_counter() - t, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0, help="shrink the time-integration map")
    ap.add_argument("--no-dask", action="store_true", help="skip the LocalCluster runs")
    args = ap.parse_args()

    import numba

    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, numba {numba.__version__} "
        f"({numba.config.NUMBA_NUM_THREADS} threads), geardyn {geardyn.__version__}"
    )
    pair = geardyn.GearPair.vaishya_singh_2001()
    gam = np.linspace(1.1, 1.9, 100)
    rpm = np.linspace(500.0, 14000.0, 200)
    n = gam.size * rpm.size

    # ---------------------------------------------------------------- 1. Floquet
    geardyn.sweep(pair, ["floquet"], contact_ratio=gam[:3], speed_rpm=rpm[:3], progress=False)
    t_fl, fl = timed(
        geardyn.sweep,
        pair,
        ["floquet"],
        contact_ratio=gam,
        speed_rpm=rpm,
        progress=False,
        chunk_size=4096,
    )
    geardyn.floquet(pair)  # compile / load the single-pair kernel before timing the loop
    rng = np.random.default_rng(0)
    sample = [(float(rng.choice(gam)), float(rng.choice(rpm))) for _ in range(300)]
    t_loop, _ = timed(
        lambda: [geardyn.floquet(pair.replace(contact_ratio=g, speed_rpm=r)) for g, r in sample]
    )
    per_loop = t_loop / len(sample)
    unstable = float((fl.kind != "stable").mean())
    print(
        f"\n1. LTV Floquet map, {gam.size} x {rpm.size} = {n} points: {t_fl:.2f} s in process "
        f"(target < 2 s); {1e6 * t_fl / n:.1f} us/point; {100 * unstable:.1f} % unstable"
    )
    print(
        f"   baseline, loop of geardyn.floquet(pair): {1e6 * per_loop:.0f} us/point -> "
        f"{per_loop * n:.1f} s for the map; sweep is {per_loop * n / t_fl:.1f}x faster"
    )

    # ---------------------------------------------------------------- 2. LTV + NLTV
    m_g = max(2, int(round(gam.size * args.scale)))
    m_r = max(2, int(round(rpm.size * args.scale)))
    g2, r2 = np.linspace(1.1, 1.9, m_g), np.linspace(500.0, 14000.0, m_r)
    kinds = [
        analyses.LTV(cycles=300, initial="periodic"),
        analyses.NLTV(cycles=300, initial="shooting"),
    ]
    geardyn.sweep(pair, kinds, contact_ratio=g2[:2], speed_rpm=r2[:2], progress=False)  # compile
    t_ti, ti = timed(geardyn.sweep, pair, kinds, contact_ratio=g2, speed_rpm=r2, progress=True)
    m = m_g * m_r
    sample2 = [(float(rng.choice(g2)), float(rng.choice(r2))) for _ in range(20)]

    def loop():
        for g, r in sample2:
            p = pair.replace(contact_ratio=g, speed_rpm=r)
            for model in ("ltv", "nltv"):
                geardyn.simulate(
                    p,
                    model=model,
                    cycles=300,
                    steady_state=True,
                    record=geardyn.solvers.Record(samples_per_cycle=0),
                )

    t_loop2, _ = timed(loop)
    per2 = t_loop2 / len(sample2)
    static = [analyses.LTV(cycles=300), analyses.NLTV(cycles=300)]
    sub = {"contact_ratio": g2[::4], "speed_rpm": r2[::4]}
    t_st, st = timed(geardyn.sweep, pair, static, progress=False, **sub)
    t_pe, pe = timed(geardyn.sweep, pair, kinds, progress=False, **sub)
    both = (st.status == "ok") & (pe.status == "ok")
    dev = max(
        float(np.nanmax(np.abs(pe[v] / st[v] - 1).where(both))) for v in ("p2p_ltv", "p2p_nltv")
    )
    cyc = float(np.mean(ti.cycles_ltv + ti.cycles_nltv) / 2)
    print(
        f"\n2. LTV + NLTV peak-to-peak map, {m_g} x {m_r} = {m} points, <= 300 cycles with "
        f"steady-state detection: {t_ti:.1f} s in process ({1e3 * t_ti / m:.2f} ms/point; "
        f"extrapolated to the full {n}-point map: {t_ti / m * n:.1f} s, target < 60 s)"
    )
    print(
        f"   mean cycles per run {cyc:.0f}; statuses LTV "
        f"{_counts(ti.status_ltv.values)}, "
        f"NLTV {_counts(ti.status_nltv.values)}"
    )
    print(
        f"   baseline, loop of single geardyn.simulate calls from the static deflection "
        f"(both models): {1e3 * per2:.1f} ms/point; the batched sweep is "
        f"{per2 * m / t_ti:.2f}x faster"
    )
    ms = st.sizes["contact_ratio"] * st.sizes["speed_rpm"]
    changed: dict[str, int] = {}
    for name in ("status_ltv", "status_nltv"):
        a, b = st[name].values.astype(str), pe[name].values.astype(str)
        for x, y in zip(a[a != b], b[a != b], strict=True):
            key = f"{name[7:]}: {x} -> {y}"
            changed[key] = changed.get(key, 0) + 1
    print(
        f"   sub-grid of {ms} points: static start {1e3 * t_st / ms:.2f} ms/point, "
        f"accelerated start {1e3 * t_pe / ms:.2f} ms/point ({t_st / t_pe:.2f}x); largest p2p "
        f"difference where both ok: {dev:.1e} (steady-state tolerance 1e-6); statuses that "
        f"differ (static -> accelerated): {changed or 'none'}"
    )

    # ---------------------------------------------------------------- 3. Dask
    if args.no_dask:
        return
    from dask.distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    client = Client(cluster)
    t_start = time.perf_counter() - t0
    try:
        geardyn.sweep(
            pair,
            ["floquet", *kinds],
            contact_ratio=g2[:2],
            speed_rpm=r2[:2],
            scheduler=client,
            progress=False,
        )  # warm the workers (numba cache)
        t_fl_d, fl_d = timed(
            geardyn.sweep,
            pair,
            ["floquet"],
            contact_ratio=gam,
            speed_rpm=rpm,
            scheduler=client,
            progress=False,
            chunk_size=4096,
        )
        t_ti_d, ti_d = timed(
            geardyn.sweep,
            pair,
            kinds,
            contact_ratio=g2,
            speed_rpm=r2,
            scheduler=client,
            progress=False,
        )
    finally:
        client.close()
        cluster.close()
    same = fl_d.drop_attrs().identical(fl.drop_attrs()) and ti_d.drop_attrs().identical(
        ti.drop_attrs()
    )
    print(f"\n3. Dask LocalCluster (2 workers x 1 thread), start-up {t_start:.1f} s (not counted)")
    print(f"   Floquet map: {t_fl_d:.2f} s vs {t_fl:.2f} s in process (ratio {t_fl_d / t_fl:.2f})")
    print(
        f"   LTV + NLTV map: {t_ti_d:.1f} s vs {t_ti:.1f} s in process (ratio {t_ti_d / t_ti:.2f})"
    )
    print(f"   identical datasets: {same}")


if __name__ == "__main__":
    main()
