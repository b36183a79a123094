"""Benchmark of run-up / run-down frequency responses (``geardyn.frequency_response``).

The workload: the baseline pair (Vaishya & Singh 2001, zeta = 0.01, Coulomb mu0 = 0.1),
NLTV model ("project"), 1000 speeds from 6000 to 16000 rpm (mesh frequency 2.5-6.7 kHz:
the period-doubling zone near 2 f_n / 3 and the primary resonance at f_n = 5.6 kHz),
200 mesh cycles per speed, both directions (2 x 1000 runs, each from the end state of the
previous speed), with the default solver (DoPri5, rtol 1e-8) and with RK4.

* With contact loss: the same work with ``backlash = 100e-6`` m, against the linear mesh
  (``backlash = None``) as the baseline in the same run; target under 10 s on 2 cores.
  The last lines say which solver meets the target and how far RK4's backlash response
  is from DoPri5's (peak-to-peak and separated fraction, point by point; a point where
  the two follow different coexisting branches is counted, not compared).
* Until the engine integrates contact loss (it refuses a pair with a backlash), the
  script says so and times the linear mesh only.

Also printed: the same linear-mesh run on one thread (``threads=1``: both directions as
one batch per step), to show what the two cores give. Wall times are of one call each,
after a warm-up call that loads (or compiles) the kernels, with the CPU time of the
process (about twice the wall time when both cores ran it; the VM is shared, so a CPU time
well below that says the other core was busy elsewhere).

Run: ``.venv/bin/python benchmarks/bench_frf.py [--quick]`` (quick: 100 speeds).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numba
import numpy as np

import geardyn as gd
from geardyn import datasets
from geardyn.solvers import RK4, DoPri5

BACKLASH = 100e-6  # m


def contact_available(pair: gd.GearPair) -> tuple[bool, str]:
    """(True, "") if the engine runs a pair with a backlash, else (False, its refusal)."""
    try:
        gd.simulate(pair.replace(backlash=BACKLASH), cycles=1)
    except gd.ParameterError as exc:
        if exc.field.startswith("GearPair.backlash"):
            return False, str(exc)
        raise
    return True, ""


def timed(pair: gd.GearPair, speeds: np.ndarray, cycles: int, solver, threads=None):
    """(wall time s, CPU time s of the process, dataset) of one frequency response."""
    t, c = time.perf_counter(), time.process_time()
    ds = gd.frequency_response(pair, speed_rpm=speeds, cycles=cycles, solver=solver,
                               threads=threads)  # fmt: skip
    return time.perf_counter() - t, time.process_time() - c, ds


def summary(ds) -> str:
    parts = []
    for d in ds["direction"].values.astype(str):
        st = datasets.decode(ds["status"].sel(direction=d))
        names, counts = np.unique(st, return_counts=True)
        jumps = int(ds["jump"].sel(direction=d).sum())
        parts.append(f"{d}: " + ", ".join(f"{a} {b}" for a, b in zip(names, counts, strict=True))
                     + f", {jumps} jumps")  # fmt: skip
    steps = float(ds["steps"].mean())
    return "; ".join(parts) + f"; {steps:.0f} steps per point"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 speeds instead of 1000")
    args = ap.parse_args()
    n, cycles = (100 if args.quick else 1000), 200
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"numba {numba.__version__} threads {numba.get_num_threads()}")  # fmt: skip
    pair = gd.GearPair.vaishya_singh_2001()
    speeds = np.linspace(6000.0, 16000.0, n)
    print(f"frequency response: {n} speeds 6000-16000 rpm x 2 directions, {cycles} cycles "
          f"per speed, NLTV/project, baseline pair (zeta {pair.damping_ratio:g})")  # fmt: skip
    for solver in (DoPri5(), RK4()):  # warm-up: load or compile the kernels
        gd.frequency_response(pair, speed_rpm=speeds[:2], cycles=2, solver=solver)
    contact, why = contact_available(pair)
    if not contact:
        print("contact model: NOT AVAILABLE in this version -- the engine refuses a pair with "
              "a backlash:")  # fmt: skip
        print(f"   {why}")
        print(f"   so only the linear mesh (backlash None) is timed; the backlash = "
              f"{BACKLASH * 1e6:g} um run and its target (< 10 s on 2 cores) wait for "
              "it")  # fmt: skip
    backlash_runs = {}
    for solver in (DoPri5(), RK4()):
        t_lin, c_lin, ds = timed(pair, speeds, cycles, solver)
        print(f"{solver.name:>7}: linear mesh       {t_lin:7.2f} s  (CPU {c_lin:.2f} s; "
              f"{t_lin / (2 * n) * 1e3:.2f} ms per point)  {summary(ds)}")  # fmt: skip
        if contact:
            t_bl, c_bl, dsb = timed(pair.replace(backlash=BACKLASH), speeds, cycles, solver)
            print(f"{'':>7}  backlash {BACKLASH * 1e6:g} um    {t_bl:7.2f} s  (CPU {c_bl:.2f} "
                  f"s; {t_bl / t_lin:.2f} x the linear mesh; target < 10 s)  "
                  f"{summary(dsb)}")  # fmt: skip
            backlash_runs[solver.name] = (t_bl, dsb)
        t_one, c_one, _ = timed(pair, speeds, cycles, solver, threads=1)
        print(f"{'':>7}  linear, 1 thread  {t_one:7.2f} s  (CPU {c_one:.2f} s; "
              f"{t_one / t_lin:.2f} x the two-core run)")  # fmt: skip
    if backlash_runs:
        verdict(backlash_runs, n)


def verdict(runs: dict, n: int, target: float = 10.0) -> None:
    """Which solver meets the target with the backlash, and RK4 against DoPri5."""
    for name, (t, _) in runs.items():
        if n != 1000:
            print(f"{name}: {t:.2f} s for {2 * n} runs (the target, < {target:g} s, is for the "
                  "full run of 2 x 1000 speeds)")  # fmt: skip
            continue
        print(f"target (2 x 1000 speeds with backlash < {target:g} s): {name} "
              f"{'MEETS' if t < target else 'MISSES'} it ({t:.2f} s)")  # fmt: skip
    if {"dopri5", "rk4"} <= set(runs):
        ref, rk = runs["dopri5"][1], runs["rk4"][1]
        a, b = ref["peak_to_peak"].values, rk["peak_to_peak"].values
        ok = np.isfinite(a) & np.isfinite(b)
        rel = np.abs(b[ok] / a[ok] - 1.0)
        same = rel < 0.02  # the same branch
        sep = np.abs(rk["separated_fraction"].values[ok] - ref["separated_fraction"].values[ok])
        print(f"rk4 against dopri5 with backlash: {int(same.sum())} of {int(ok.sum())} points "
              f"on the same branch (p2p within 2 %), there max |p2p rk4 / dopri5 - 1| = "
              f"{rel[same].max():.2e} (median {np.median(rel[same]):.1e}), max |separated "
              f"fraction difference| = {sep[same].max():.2e}; {int((~same).sum())} points on "
              "other coexisting branches")  # fmt: skip


if __name__ == "__main__":
    main()
