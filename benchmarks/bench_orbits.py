"""Benchmark of the periodic-orbit solver against plain integration and the LTV Floquet map.

1. One periodic orbit of the baseline (Vaishya & Singh 2001 pair, NLTV "project",
   Arctan(mu0=0.1, v0=0.01 m/s), zeta = 0.05, at 1, 3 and 6 kHz mesh frequency): the wall
   time of ``geardyn.periodic_orbit`` (Newton on the one-cycle map with its variational
   equations, from the LTV start; one sampled period) against 20 mesh cycles of
   ``geardyn.simulate`` with the same solver, in the same process; the ratio must be <= 1.
   Both are timed as the median of several repetitions, after a warm-up call that compiles;
   the plain run also on one thread (``threads=1``), as the orbit solver runs one point.
2. The Figure 16 map of orbit verdicts: ``analyses.Orbit()`` (default settings: DoPri5
   rtol 1e-8, Newton, a search from a 3000-cycle run where the first orbit is not stable)
   over contact ratio 1.1-1.9 (100) x pinion speed 500-14000 rpm (200) of the baseline
   (zeta = 0.01, Coulomb mu0 = 0.1) through ``geardyn.sweep``, against the LTV Floquet map
   of the same grid (``"floquet"``) as the baseline, same process; target under 60 s on
   2 cores.

Run: ``.venv/bin/python benchmarks/bench_orbits.py [--quick]`` (quick: a 20 x 40 map).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numba
import numpy as np

import geardyn as gd
from geardyn.solvers import DoPri5, Record


def _median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def one_orbit(repeat: int) -> None:
    base = gd.GearPair.vaishya_singh_2001().replace(
        damping_ratio=0.05, friction=gd.friction.Arctan(0.1, 0.01)
    )
    solver = DoPri5(rtol=1e-11, atol=1e-17)  # the orbit verbs' default
    print("1. one periodic orbit vs 20 plain cycles (same solver, DoPri5 rtol 1e-11)")
    print(f"   {'f_mesh':>8} {'orbit':>10} {'20 cycles':>10} {'ratio':>7} {'evals':>6}  verdict")
    worst = 0.0
    for fm in (1000.0, 3000.0, 6000.0):
        pair = base.replace(speed_rpm=base.speed_for_mesh_frequency(fm))
        orb = gd.periodic_orbit(pair, solver=solver)  # warm-up (compiles once per process)
        gd.simulate(pair, cycles=20, solver=solver, record=Record(samples_per_cycle=0))
        t_orb = _median_time(lambda p=pair: gd.periodic_orbit(p, solver=solver), repeat)
        t_run = _median_time(
            lambda p=pair: gd.simulate(
                p, cycles=20, solver=solver, record=Record(samples_per_cycle=0)
            ),
            repeat,
        )
        t_one = _median_time(
            lambda p=pair: gd.simulate(
                p, cycles=20, solver=solver, record=Record(samples_per_cycle=0), threads=1
            ),
            repeat,
        )
        ratio = t_orb / t_run
        worst = max(worst, ratio, t_orb / t_one)
        print(
            f"   {fm:8.0f} {t_orb * 1e3:8.2f}ms {t_run * 1e3:8.2f}ms {ratio:7.2f} "
            f"{orb.evaluations:6d}  {orb.verdict} (rho {orb.spectral_radius:.4f}); "
            f"20 cycles on one thread {t_one * 1e3:.2f}ms, ratio {t_orb / t_one:.2f}"
        )
    print(f"   worst ratio orbit / 20 cycles (either): {worst:.2f} (target <= 1)")


def verdict_map(quick: bool) -> None:
    pair = gd.GearPair.vaishya_singh_2001()
    ng, nr = (20, 40) if quick else (100, 200)
    g = np.linspace(1.1, 1.9, ng)
    r = np.linspace(500.0, 14000.0, nr)
    print(f"2. Figure 16 map, {ng} x {nr} points, baseline (zeta 0.01, Coulomb mu0 0.1)")
    # warm-up: compile every kernel outside the timings
    gd.sweep(pair, ["floquet", gd.analyses.Orbit()], contact_ratio=g[:2], speed_rpm=r[:2],
             progress=False)  # fmt: skip
    t = time.perf_counter()
    fl = gd.sweep(pair, ["floquet"], contact_ratio=g, speed_rpm=r, progress=False)
    t_fl = time.perf_counter() - t
    t = time.perf_counter()
    ob = gd.sweep(pair, [gd.analyses.Orbit()], contact_ratio=g, speed_rpm=r, progress=False)
    t_ob = time.perf_counter() - t
    unstable = fl.kind.values.astype(str) != "stable"
    verdict = ob.orbit_verdict.values.astype(str)
    period = ob.orbit_period.values
    print(f"   LTV Floquet map (baseline):  {t_fl:8.2f} s")
    print(f"   orbit verdict map:           {t_ob:8.2f} s  ({t_ob / t_fl:.0f} x the Floquet map, "
          f"{t_ob / verdict.size * 1e3:.2f} ms per point; target < 60 s on 2 cores)")  # fmt: skip
    for name in gd.analyses.VERDICTS:
        sel = verdict == name
        print(
            f"   {name:15s} all {int(sel.sum()):6d}   LTV-unstable {int((sel & unstable).sum()):5d}"
        )
    st = (verdict == "stable_orbit") & unstable
    print(f"   LTV-unstable with a stable orbit: period 1 {int((st & (period == 1)).sum())}, "
          f"period 2 {int((st & (period == 2)).sum())}")  # fmt: skip
    names, counts = np.unique(ob.status_orbit.values.astype(str), return_counts=True)
    print("   statuses: " + ", ".join(f"{a} {b}" for a, b in zip(names, counts, strict=True)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a 20 x 40 map, fewer repetitions")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"numba {numba.__version__} threads {numba.get_num_threads()}")  # fmt: skip
    one_orbit(3 if args.quick else 7)
    verdict_map(args.quick)


if __name__ == "__main__":
    main()
