"""Benchmark: cost of LTV (and NLTV) time integration per mesh cycle.

Cost per mesh cycle is the figure users compare solvers by. Prints, for the baseline pair at a few
speeds (Coulomb friction, zeta = 0.05, static TE of Table 2): wall and CPU time per mesh
cycle of ``geardyn.simulate`` for one trajectory (one thread) with RK4 and DoPri5, the steps
per cycle, and the peak-to-peak error against the exact periodic solution
(``geardyn.periodic_response``) after the run reached steady state; and the batch throughput
(cycles per second on all threads) for 200 points.

Run: ``.venv/bin/python benchmarks/bench_integration.py``.
"""

from __future__ import annotations

import os
import platform
import sys
import time

import numba
import numpy as np

import geardyn as gd
from geardyn.solvers import RK4, DoPri5, Record, SteadyState


def main() -> None:
    print("geardyn time integration per mesh cycle (LTV model; NLTV for comparison)")
    print(
        f"  python {sys.version.split()[0]}, numba {numba.__version__}, "
        f"{os.cpu_count()} logical CPUs, numba threads {numba.get_num_threads()}, "
        f"{platform.machine()}, load {os.getloadavg()}"
    )
    base = gd.GearPair.vaishya_singh_2001().replace(damping_ratio=0.05)
    rec = Record(samples_per_cycle=0)
    gd.simulate(base, model="ltv", cycles=2, solver=RK4(), record=rec)  # compile / load
    cycles = 400
    print(f"\n  one trajectory, one thread, {cycles} cycles (steady state test for the error):")
    print(
        f"  {'rpm':>6s} {'model':>5s} {'solver':>8s} {'us/cycle':>9s} {'cpu us/cyc':>10s} "
        f"{'steps/cyc':>9s} {'p2p err vs exact':>17s}"
    )
    for rpm in (500.0, 1500.0, 6000.0, 12000.0):
        pair = base.replace(speed_rpm=rpm)
        exact = gd.periodic_response(pair).peak_to_peak
        for model in ("ltv", "nltv"):
            for name, solver in ((s.name, s) for s in (RK4(), DoPri5())):
                kw = dict(model=model, solver=solver, record=rec, threads=1)
                t0, c0 = time.perf_counter(), time.process_time()
                tr = gd.simulate(pair, cycles=cycles, **kw)
                wall = (time.perf_counter() - t0) / cycles
                cpu = (time.process_time() - c0) / cycles
                err = ""
                if model == "ltv":
                    ss = gd.simulate(pair, cycles=2000, steady_state=SteadyState(rtol=1e-9), **kw)
                    err = f"{ss.peak_to_peak() / exact - 1:+.1e}"
                print(
                    f"  {rpm:6.0f} {model:>5s} {name:>8s} {wall * 1e6:9.1f} {cpu * 1e6:10.1f} "
                    f"{tr.steps / cycles:9.1f} {err:>17s}"
                )
    npts = 200
    pairs = [base.replace(speed_rpm=float(r)) for r in np.linspace(500, 14000, npts)]
    for name, solver in ((s.name, s) for s in (RK4(), DoPri5())):
        t0, c0 = time.perf_counter(), time.process_time()
        out = gd.simulate_many(pairs, model="ltv", cycles=300, solver=solver, record=rec)
        wall = time.perf_counter() - t0
        cpu = time.process_time() - c0
        ncyc = sum(o.cycles for o in out)
        print(
            f"\n  batch: {npts} LTV points x 300 cycles ({name}): {wall:.2f} s wall, "
            f"{cpu:.2f} s CPU, {ncyc / wall:,.0f} cycles/s, {wall / ncyc * 1e6:.1f} us per "
            f"cycle; statuses {sorted({str(o.status) for o in out})}"
        )


if __name__ == "__main__":
    main()
