"""Timings and accuracy of geardyn's exact LTV analyses and harmonic balance.

Run:  .venv/bin/python benchmarks/bench_ltv.py [--quick] [--single]

Prints, each with a baseline timed in the same process:
  1. periodic_response + floquet for one pair (target < 1 ms), warm (median of interleaved
     rounds), by the compiled kernels (geardyn._ltv.kernel)
     baseline: the numpy segment solvers (the path before the kernels, still the general
     one); the compile / first-call time in fresh processes; and the same exact solution by
     scipy.linalg.expm of the augmented system (harmonics by FFT of 4096 exact samples), and
     the monodromy by solve_ivp (DOP853, rtol 1e-12)
  2. harmonic_balance over 10 000 frequencies (target < 1 s)
     baseline: one call per frequency
  3. floquet_many over 20 000 pairs (100 contact ratios x 200 speeds; target << 2 s)
     baseline: a loop of floquet(pair), timed on a subset and scaled
  4. periodic_many (peak-to-peak) over the same 20 000 pairs
     baseline: a loop of periodic_response, timed on a subset and scaled
  5. error of the paper's 3-harmonic balance (and of H = 25) against the exact solution,
     per harmonic, at 1.9, 2.8, 5.6 and 8 kHz
  6. period-doubling zones at zeta = 0.01: exact Floquet against det K_u (2 and 4 terms)
"""

from __future__ import annotations

import argparse
import importlib
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from threadpoolctl import threadpool_limits

import geardyn


def best(fn, repeat: int, number: int = 1) -> float:
    """Best of ``repeat`` timings of ``number`` calls, seconds per call."""
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        out.append((time.perf_counter() - t0) / number)
    return min(out)


def at(pair, f):
    return pair.replace(speed_rpm=pair.speed_for_mesh_frequency(f))


_FLO = importlib.import_module("geardyn._ltv.floquet")


def numpy_periodic(pair):
    """periodic_response(pair) by the numpy segment solvers (the path before the kernels)."""
    cyc, meth = _FLO._resolve("periodic_response", pair, "auto")
    return _FLO._periodic_numpy(cyc, meth, 512, 25)


def numpy_floquet(pair):
    """floquet(pair) by the numpy segment solvers (the path before the kernels)."""
    cyc, meth = _FLO._resolve("floquet", pair, "auto", forcing=False)
    return _FLO._floquet_numpy(cyc, meth)


def paired_medians(pair, rounds: int, number: int = 20) -> dict[str, float]:
    """Median over ``rounds`` of the mean time per call (``number`` calls) of each variant,
    the variants interleaved within every round so that they share the machine's load."""
    from geardyn._ltv import kernel as _ltv_kernel
    from geardyn._ltv import periodic as _periodic
    from geardyn._ltv.cycle import build_cycle

    cyc = build_cycle(pair)
    wv = _periodic.velocity_scale(cyc)
    refine = _FLO._refinement(cyc, 512)
    fns = {
        "pr": lambda: geardyn.periodic_response(pair),
        "fl": lambda: geardyn.floquet(pair),
        "pr_np": lambda: numpy_periodic(pair),
        "fl_np": lambda: numpy_floquet(pair),
        "kernel": lambda: _ltv_kernel.cycle_periodic(cyc, wv, 512, refine, 25),
        "build": lambda: build_cycle(pair),
    }
    for fn in fns.values():
        fn()
    out: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            out[k].append((time.perf_counter() - t0) / number)
    return {k: float(np.median(v)) for k, v in out.items()}


_FIRST_CALL = """
import time
t0 = time.perf_counter()
import geardyn
t1 = time.perf_counter()
p = geardyn.GearPair.vaishya_singh_2001()
geardyn.periodic_response(p)
geardyn.floquet(p)
print(t1 - t0, time.perf_counter() - t1)
"""


def first_call_times() -> dict[str, tuple[float, float]]:
    """(import geardyn, first periodic_response + floquet) in fresh processes, s: with an empty
    numba cache (the kernels are compiled) and then with the cache it left."""
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for key in ("cold", "warm"):
            res = subprocess.run(
                [sys.executable, "-c", _FIRST_CALL], env=env, capture_output=True, text=True
            )
            if res.returncode:
                raise RuntimeError(res.stderr)
            t_import, t_first = (float(x) for x in res.stdout.split())
            out[key] = (t_import, t_first)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--single", action="store_true", help="section 1 (one pair) only")
    args = ap.parse_args()
    rep = 3 if args.quick else 7
    print(f"geardyn {geardyn.__version__}, {os.cpu_count()} CPUs, numpy {np.__version__}")
    base = geardyn.GearPair.vaishya_singh_2001()
    pair = at(base, 2800.0)

    # 1 ---------------------------------------------------------------- one pair
    print("\n1. One pair: periodic_response (512 samples, H = 25) + floquet")
    print(f"   load average at start {os.getloadavg()[0]:.2f} (1 min)")
    first = first_call_times()
    for key, what in (("cold", "empty numba cache (compiles the 2 kernels)"),
                      ("warm", "kernels cached on disk")):  # fmt: skip
        t_imp, t_first = first[key]
        print(f"   fresh process, {what}: first periodic_response + floquet {t_first:6.2f} s "
              f"(import geardyn {t_imp:.2f} s)")  # fmt: skip
    n_rounds = 15 if args.quick else 41
    for label, p in (
        ("baseline pair, 1500 rpm (625 Hz)", base),
        ("baseline pair at 2.8 kHz", pair),
    ):
        t = {k: v * 1e3 for k, v in paired_medians(p, n_rounds).items()}  # ms
        fast, slow = t["pr"] + t["fl"], t["pr_np"] + t["fl_np"]
        print(f"   {label}: median of {n_rounds} rounds x 20 calls, warm")
        print(f"     compiled:   periodic_response {t['pr']:6.3f} ms + floquet {t['fl']:6.3f} ms "
              f"= {fast:6.3f} ms (target < 1 ms)")  # fmt: skip
        print(f"     numpy path: periodic_response {t['pr_np']:6.3f} ms + floquet "
              f"{t['fl_np']:6.3f} ms = {slow:6.3f} ms -> ratio {slow / fast:.1f}x "
              f"(periodic_response {t['pr_np'] / t['pr']:.1f}x, "
              f"floquet {t['fl_np'] / t['fl']:.1f}x)")  # fmt: skip
        print(f"     inside the compiled periodic_response: kernel {t['kernel']:6.3f} ms, "
              f"mesh-cycle model (build_cycle) {t['build']:6.3f} ms")  # fmt: skip
    t_pr = paired_medians(pair, 5)["pr"]
    t_pr_lean = best(lambda: geardyn.periodic_response(pair, samples=64, harmonics=3), rep, 20)
    t_fl = best(lambda: geardyn.floquet(pair), rep, 50)
    # scipy's expm of the small augmented matrices is 20-50x slower with OpenBLAS's threads
    # on a loaded 2-core machine (they spin); the baselines get the faster single thread
    with threadpool_limits(limits=1):
        t_expm = best(lambda: geardyn.periodic_response(pair, samples=64, method="expm"), 1, 1)
        t_fl_expm = best(lambda: geardyn.floquet(pair, method="expm"), rep, 5)
        t_fl_ivp = best(lambda: geardyn.floquet(pair, method="integrate"), 2, 1)
    print(f"   periodic_response (64 samples, H = 3), best of {rep}   {t_pr_lean * 1e3:8.3f} ms")
    print(f"   baseline: periodic_response by augmented expm (harmonics from a 4096-sample FFT) "
          f"{t_expm * 1e3:8.1f} ms "
          f"-> ratio {t_expm / t_pr:.0f}x")  # fmt: skip
    print(f"   baseline: floquet by augmented expm         {t_fl_expm * 1e3:8.3f} ms "
          f"-> ratio {t_fl_expm / t_fl:.1f}x")  # fmt: skip
    print(f"   baseline: floquet by solve_ivp DOP853       {t_fl_ivp * 1e3:8.1f} ms "
          f"-> ratio {t_fl_ivp / t_fl:.0f}x")  # fmt: skip
    print(f"   load average after section 1 {os.getloadavg()[0]:.2f} (1 min)")
    if args.single:
        return

    # 2 ---------------------------------------------------------------- HBM
    print("\n2. harmonic_balance over 10 000 mesh frequencies (0.5-12 kHz)")
    f = np.linspace(500.0, 12000.0, 10_000)
    for label, kw in (("paper (H = P = 3)", {"method": "paper"}),
                      ("hill H = 25, P = 50", {"harmonics": 25})):  # fmt: skip
        t = best(
            lambda kw=kw: geardyn.harmonic_balance(base, mesh_freq_hz=f, **kw), max(2, rep // 2)
        )
        sub = f[:100]
        t1 = best(lambda kw=kw, sub=sub: [geardyn.harmonic_balance(base, mesh_freq_hz=[x], **kw)
                                          for x in sub], 1) / sub.size  # fmt: skip
        print(f"   {label:22s} {t:7.3f} s (target < 1 s); baseline one call per frequency "
              f"{t1 * 1e4:7.2f} s -> ratio {t1 * 1e4 / t:.0f}x")  # fmt: skip

    # 3/4 -------------------------------------------------------------- batches
    print("\n3./4. Batches: 100 contact ratios (1.1-1.9) x 200 speeds (500-14 000 rpm)")
    gam = np.linspace(1.1, 1.9, 100)
    rpm = np.linspace(500.0, 14000.0, 200)
    t0 = time.perf_counter()
    pairs = [base.replace(contact_ratio=g, speed_rpm=r) for g in gam for r in rpm]
    t_build = time.perf_counter() - t0
    print(f"   building the 20 000 GearPair objects: {t_build:.2f} s (not part of the analyses)")
    t_many = best(lambda: geardyn.floquet_many(pairs), max(2, rep // 2))
    sub = pairs[::40]
    t_loop = best(lambda: [geardyn.floquet(p) for p in sub], 1) / len(sub)
    fb = geardyn.floquet_many(pairs)
    kinds, counts = np.unique(fb.kind, return_counts=True)
    print(f"   floquet_many:   {t_many:7.3f} s (target << 2 s); loop of floquet "
          f"{t_loop * 1e3:.3f} ms/pair -> {t_loop * len(pairs):.1f} s, ratio "
          f"{t_loop * len(pairs) / t_many:.0f}x")  # fmt: skip
    print("   kinds: " + ", ".join(f"{k} {c}" for k, c in zip(kinds, counts, strict=True)))
    t_pm = best(lambda: geardyn.periodic_many(pairs), 1)
    sub = pairs[::200]
    t_ploop = best(lambda: [geardyn.periodic_response(p, samples=64, harmonics=3) for p in sub],
                   1) / len(sub)  # fmt: skip
    pm = geardyn.periodic_many(pairs)
    ref = np.array([geardyn.periodic_response(p).peak_to_peak for p in sub])
    dev = np.nanmax(np.abs(pm.peak_to_peak[::200] / ref - 1))
    print(f"   periodic_many (p2p): {t_pm:7.3f} s; loop of periodic_response {t_ploop * 1e3:.2f} "
          f"ms/pair -> {t_ploop * len(pairs):.1f} s, ratio {t_ploop * len(pairs) / t_pm:.0f}x; "
          f"max deviation from the loop {dev:.1e}")  # fmt: skip

    # 5 ---------------------------------------------------------------- accuracy
    print("\n5. Harmonic amplitudes against the exact periodic solution (baseline, zeta = 0.01)")
    fr = np.array([1900.0, 2800.0, 5600.0, 8000.0])
    exact = np.array([geardyn.periodic_response(at(base, x)).amplitudes[:4] for x in fr])
    pa = geardyn.harmonic_balance(base, mesh_freq_hz=fr, method="paper").amplitudes
    h25 = geardyn.harmonic_balance(base, mesh_freq_hz=fr, harmonics=25).amplitudes[:, :4]
    print("   f0 (kHz)  exact |d1| |d2| |d3| (um)      paper 3-harmonic error     H=25 error")
    for i, x in enumerate(fr):
        e3 = pa[i, 1:4] / exact[i, 1:4] - 1
        e25 = h25[i, 1:4] / exact[i, 1:4] - 1
        print(f"   {x / 1e3:6.2f}   {exact[i, 1] * 1e6:7.3f} {exact[i, 2] * 1e6:7.3f} "
              f"{exact[i, 3] * 1e6:7.3f}    " + " ".join(f"{v:+8.1%}" for v in e3)
              + "   " + " ".join(f"{v:+.1e}" for v in e25))  # fmt: skip

    # 6 ---------------------------------------------------------------- zones
    print("\n6. Period-doubling zones at zeta = 0.01 (kHz): exact Floquet vs det K_u")
    grid = np.linspace(1000.0, 14000.0, 5201)
    flo = [z for z in geardyn.floquet_zones(base, mesh_freq_hz=grid) if z.kind == "period_doubling"]
    dets = {n: geardyn.subharmonic_determinant(base, mesh_freq_hz=grid, terms=n).zones()
            for n in (2, 4)}  # fmt: skip
    for z in flo:
        row = f"   Floquet {z.lo / 1e3:7.4f}-{z.hi / 1e3:7.4f}"
        for n, zs in dets.items():
            near = [q for q in zs if q[0] < z.hi and q[1] > z.lo]
            if near:
                lo, hi = near[0]
                row += (f" | {n} terms {lo / 1e3:7.4f}-{hi / 1e3:7.4f} "
                        f"({lo / z.lo - 1:+.2%}, {hi / z.hi - 1:+.2%})")  # fmt: skip
            else:
                row += f" | {n} terms: not found"
        print(row)


if __name__ == "__main__":
    main()
