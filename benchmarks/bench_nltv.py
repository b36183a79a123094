"""Benchmark of the NLTV engine on its reference workload (400 points x 300 cycles).

Workload: 400 baseline points (Vaishya & Singh 2001 pair), NLTV model,
rigid_body="project", Arctan(mu0=0.1, v0=0.01 m/s), zeta = 0.05, mesh frequency
1-12 kHz, 300 mesh cycles per point, static start. Prints

* the median wall time per point of ``geardyn.simulate_many`` on all cores (each solver
  setting), the p2p error against a tight-tolerance reference (DoPri5 rtol 1e-11 on 16
  points), and the cost per step;
* the same work done by a plain ``scipy.integrate.solve_ivp`` loop (Python right-hand side,
  RK45, whole 300 cycles in one call), timed on a few points in the same run and
  extrapolated per point, with its own p2p error; the speed-up ratio;
* the cost per step of a plain compiled fixed-step RK4 of the same equation (no
  breakpoint logic, no bookkeeping, every stage evaluated in full), against geardyn's
  RK4 with and without the tabulated phase-only coefficients (``RK4(tabulate=...)``);
* a separately labelled steady-state-detection variant (stops when periodic).

Run: ``.venv/bin/python benchmarks/bench_nltv.py [--quick]``.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time

import numba
import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

import geardyn as gd
from geardyn.solvers import RK4, DoPri5, Record, SteadyState

CYCLES = 300


def workload(n):
    base = gd.GearPair.vaishya_singh_2001().replace(
        damping_ratio=0.05, friction=gd.friction.Arctan(0.1, 0.01)
    )
    fm = np.linspace(1000.0, 12000.0, n)
    return fm, [base.replace(speed_rpm=base.speed_for_mesh_frequency(f)) for f in fm]


# --------------------------------------------------------------------------- solve_ivp
def scipy_rhs_factory(p):
    """A plain Python right-hand side of the NLTV/"project" equation (scalar math)."""
    tc = p.mesh_period
    me = p.equivalent_mass
    load = p.normal_load
    zeta = p.damping_ratio
    wp, wg = p.omega_pinion, p.omega_gear
    xia, pb, big = p.xi_start, p.base_pitch, p.line_of_action_length
    jb = p.inertia_sum
    ap = p.inertia_gear * p.base_radius_pinion / jb
    ag = p.inertia_pinion * p.base_radius_gear / jb
    kmax = p.stiffness.k_max
    kmin = p.stiffness.k_min
    ga1 = p.contact_ratio - 1.0
    mu0, v0 = p.friction.mu0, p.friction.v0
    te = p.static_te
    ea, eb = list(te.a), list(te.b)
    w = 2 * math.pi / tc

    def rhs(t, y):
        d, v = y
        tau = (t / tc) % 1.0
        two = tau < ga1
        k = kmax if two else kmin
        c = 2 * zeta * math.sqrt(k * me)
        e = de = 0.0
        for i in range(len(ea)):
            ci, si = math.cos((i + 1) * w * t), math.sin((i + 1) * w * t)
            e += ea[i] * ci + eb[i] * si
            de += (i + 1) * w * (eb[i] * ci - ea[i] * si)
        f = 0.0
        for i in (0, 1):
            if i == 0 and not two:
                continue
            ni = load / 2 if two else load
            xp = xia + (tau + 1 - i) * pb
            xg = big - xp
            wi = ap * xp + ag * xg
            vs = xg * wg - xp * wp - wi * v
            f += mu0 * (2 / math.pi) * math.atan(vs / v0) * ni * wi
        return [v, (load + f - k * (d - e) - c * (v - de)) / me]

    return rhs


def scipy_point(p, rtol=1e-6):
    d0 = gd.mesh_cycle(p).static_deflection()  # the engine's static start
    tc = p.mesh_period
    wn = 2 * math.pi * p.natural_frequency_hz
    t_eval = np.linspace((CYCLES - 1) * tc, CYCLES * tc, 2001)
    sol = solve_ivp(
        scipy_rhs_factory(p),
        (0.0, CYCLES * tc),
        [d0, 0.0],
        method="RK45",
        rtol=rtol,
        atol=[1e-13, 1e-13 * wn],
        t_eval=t_eval,
    )
    return float(np.ptp(sol.y[0])), sol.nfev


# ------------------------------------------------------------------ plain compiled RK4
@njit(cache=True)
def plain_rk4(par, ea, eb, x0, nsteps, h):
    """Fixed-step RK4 of the same NLTV/"project" equation: no breakpoints, no events,
    no recording -- only the per-step peak-to-peak."""
    tc, me, load, cz, wp, wg, xia, pb, big, ap, ag, kmax, kmin, ga1, mu0, v0 = par[:16]
    w = 2.0 * math.pi / tc
    d = x0[0]
    v = x0[1]
    pmax = -1e300
    pmin = 1e300
    t = 0.0
    for _ in range(nsteps):
        kd = 0.0
        kv = 0.0
        sd = 0.0
        sv = 0.0
        for stage in range(4):
            cf = 0.0 if stage == 0 else (1.0 if stage == 3 else 0.5)
            tt = t + cf * h
            yd = d + cf * h * kd
            yv = v + cf * h * kv
            tau = tt / tc
            tau = tau - math.floor(tau)
            two = tau < ga1
            k = kmax if two else kmin
            c = cz * math.sqrt(k)
            e = 0.0
            de = 0.0
            th = w * tt
            c1 = math.cos(th)
            s1 = math.sin(th)
            ck = c1
            sk = s1
            for i in range(ea.size):
                e += ea[i] * ck + eb[i] * sk
                de += (i + 1) * w * (eb[i] * ck - ea[i] * sk)
                cn = ck * c1 - sk * s1
                sk = sk * c1 + ck * s1
                ck = cn
            f = 0.0
            for i in range(2):
                if i == 0 and not two:
                    continue
                ni = load / 2.0 if two else load
                xip = xia + (tau + 1.0 - i) * pb
                xig = big - xip
                wi = ap * xip + ag * xig
                vs = xig * wg - xip * wp - wi * yv
                f += mu0 * (2.0 / math.pi) * math.atan(vs / v0) * ni * wi
            kd = yv
            kv = (load + f - k * (yd - e) - c * (yv - de)) / me
            wgt = 1.0 if (stage == 0 or stage == 3) else 2.0
            sd += wgt * kd
            sv += wgt * kv
        d += h / 6.0 * sd
        v += h / 6.0 * sv
        t += h
        pmax = max(pmax, d)
        pmin = min(pmin, d)
    return pmax - pmin


def plain_par(p):
    jb = p.inertia_sum
    return np.array(
        [
            p.mesh_period,
            p.equivalent_mass,
            p.normal_load,
            2 * p.damping_ratio * math.sqrt(p.equivalent_mass),
            p.omega_pinion,
            p.omega_gear,
            p.xi_start,
            p.base_pitch,
            p.line_of_action_length,
            p.inertia_gear * p.base_radius_pinion / jb,
            p.inertia_pinion * p.base_radius_gear / jb,
            p.stiffness.k_max,
            p.stiffness.k_min,
            p.contact_ratio - 1.0,
            p.friction.mu0,
            p.friction.v0,
        ]
    )


# --------------------------------------------------------------------------------- main
def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="100 points, 2 scipy points")
    args = ap.parse_args()
    npts = 100 if args.quick else 400
    nscipy = 2 if args.quick else 4

    print("geardyn NLTV engine benchmark (400 points x 300 cycles, Arctan friction)")
    print(f"  python {sys.version.split()[0]}, numpy {np.__version__}, numba {numba.__version__}")
    print(
        f"  machine: {platform.machine()} {platform.processor() or ''}, "
        f"{os.cpu_count()} logical CPUs, numba threads {numba.get_num_threads()}"
    )
    try:
        print(f"  load average: {os.getloadavg()}")
    except OSError:  # pragma: no cover
        pass
    fm, pairs = workload(npts)
    print(
        f"  workload: {npts} points, f_mesh {fm[0]:.0f}-{fm[-1]:.0f} Hz, {CYCLES} cycles each, "
        "NLTV/project, Arctan(0.1, 0.01 m/s), zeta 0.05"
    )

    rec = Record(samples_per_cycle=0)
    kw = dict(model="nltv", rigid_body="project", cycles=CYCLES, record=rec)
    t0 = time.perf_counter()
    gd.simulate_many(pairs[:2], solver=RK4(), **{**kw, "cycles": 2})
    gd.simulate_many(pairs[:2], solver=DoPri5(), **{**kw, "cycles": 2})
    print(f"  first call (numba compile or cache load): {time.perf_counter() - t0:.2f} s")

    # tight reference on a subset
    sub = np.linspace(0, npts - 1, 16).astype(int)
    t0 = time.perf_counter()
    ref = gd.simulate_many([pairs[i] for i in sub], solver=DoPri5(rtol=1e-11, atol=1e-20), **kw)
    pref = np.array([r.peak_to_peak(1) for r in ref])
    # accuracy only where the reference is ok and stationary: near the parametric
    # instability zones a fixed 300-cycle result is still growing and meaningless
    good = np.array(
        [
            r.status == "ok"
            and abs(r.peak_to_peak(1) / (r.cycle_max[-10] - r.cycle_min[-10]) - 1) < 1e-4
            for r in ref
        ]
    )
    print(
        f"  reference: DoPri5(rtol=1e-11, atol=1e-20) on {sub.size} points "
        f"({time.perf_counter() - t0:.1f} s); {good.sum()} of them ok and stationary "
        f"(others: f_mesh {', '.join(f'{fm[i]:.0f}' for i in sub[~good])} Hz)"
    )

    print("\n  geardyn.simulate_many, all threads, 300 cycles per point:")
    print(
        f"  {'solver':32s} {'ms/point':>9s} {'CPU ms/pt':>9s} {'steps/pt':>9s} "
        f"{'CPU ns/step':>11s} {'max p2p err':>11s} {'median':>9s}"
    )
    results = {}
    for name, solver in [
        ("RK4(alpha=0.5)", RK4(alpha=0.5)),
        ("RK4(alpha=0.4)", RK4(alpha=0.4)),
        ("RK4(alpha=0.35)", RK4(alpha=0.35)),
        ("RK4(alpha=0.25) [default]", RK4()),
        ("RK4(pitch_grading=False)", RK4(pitch_grading=False)),
        ("RK4(tabulate=False)", RK4(tabulate=False)),
        ("DoPri5(rtol=1e-6, atol=1e-13)", DoPri5(rtol=1e-6, atol=1e-13)),
        ("DoPri5(rtol=3e-7, atol=1e-13)", DoPri5(rtol=3e-7, atol=1e-13)),
        ("DoPri5(rtol=1e-7, atol=1e-13)", DoPri5(rtol=1e-7, atol=1e-13)),
    ]:
        sub_runs = gd.simulate_many([pairs[i] for i in sub], solver=solver, **kw)
        err = (np.array([r.peak_to_peak(1) for r in sub_runs]) / pref - 1)[good]
        reps = []
        cpus = []
        for _ in range(3):
            t0, c0 = time.perf_counter(), time.process_time()
            out = gd.simulate_many(pairs, solver=solver, **kw)
            reps.append((time.perf_counter() - t0) / npts)
            cpus.append((time.process_time() - c0) / npts)
        per_point = float(np.median(reps))
        cpu_point = float(np.median(cpus))
        steps = float(np.mean([o.steps for o in out]))
        ndiv = sum(o.status != "ok" for o in out)
        results[name] = (per_point, cpu_point, float(np.max(np.abs(err))))
        print(
            f"  {name:32s} {per_point * 1e3:9.3f} {cpu_point * 1e3:9.3f} {steps:9.0f} "
            f"{cpu_point / steps * 1e9:11.0f} "
            f"{np.max(np.abs(err)):11.2e} {np.median(np.abs(err)):9.2e}  ({ndiv} not ok)"
        )
    print(
        "  (ms/point = median over 3 repetitions of batch wall time / points, packing included;"
        " CPU = process time of all threads:\n   CPU ~ wall x threads if the threads ran in"
        " parallel, CPU ~ wall if they did not (cores busy);\n   'not ok': points that"
        " diverged -- the band around f_mesh = 2 f_n = 11.2 kHz is the principal parametric"
        " instability\n   of the LTV system, not removed by the friction non-linearity at"
        " zeta = 0.05)"
    )

    # steady-state variant (labelled separately: not the same work)
    t0 = time.perf_counter()
    ss = gd.simulate_many(
        pairs, solver=DoPri5(rtol=1e-7, atol=1e-13), steady_state=SteadyState(rtol=1e-6), **kw
    )
    dt = (time.perf_counter() - t0) / npts
    ncyc = np.array([o.cycles for o in ss])
    statuses = {str(s): sum(o.status == s for o in ss) for s in {o.status for o in ss}}
    print(
        f"\n  steady-state variant (DoPri5 rtol 1e-7, SteadyState(rtol=1e-6), budget 300): "
        f"{dt * 1e3:.3f} ms/point, cycles run median {np.median(ncyc):.0f} "
        f"(min {ncyc.min()}, max {ncyc.max()}), statuses {statuses}"
    )

    # solve_ivp loop on a few points
    print(
        f"\n  plain scipy.integrate.solve_ivp loop (RK45, rtol 1e-6, Python rhs, one call over "
        f"{CYCLES} cycles), {nscipy} points:"
    )
    goodidx = np.flatnonzero(good)
    pick = goodidx[np.linspace(0, goodidx.size - 1, nscipy).astype(int)]
    times = []
    errs = []
    # interleaved: before each solve_ivp point, one timed batch of each headline solver, so
    # that both sides of the headline ratio sample the same spells of a shared machine
    headline = {  # name -> (solver, its row in the table above)
        "RK4() [default]": (RK4(), "RK4(alpha=0.25) [default]"),
        "RK4(alpha=0.4)": (RK4(alpha=0.4), "RK4(alpha=0.4)"),
        "RK4(tabulate=False)": (RK4(tabulate=False), "RK4(tabulate=False)"),
    }
    paired: dict[str, list[float]] = {k: [] for k in headline}
    for q in pick:
        for name, (solver, _) in headline.items():
            t0 = time.perf_counter()
            gd.simulate_many(pairs, solver=solver, **kw)
            paired[name].append((time.perf_counter() - t0) / npts)
        p = pairs[sub[q]]
        t0 = time.perf_counter()
        p2p, nfev = scipy_point(p)
        dt = time.perf_counter() - t0
        times.append(dt)
        errs.append(p2p / pref[q] - 1)
        print(
            f"    f_mesh {fm[sub[q]]:7.0f} Hz: {dt:6.2f} s, {nfev} rhs evaluations, "
            f"p2p error {p2p / pref[q] - 1:+.2e}"
        )
    t_scipy = float(np.mean(times))
    print(
        f"  solve_ivp: {t_scipy:.2f} s per point (mean; extrapolated to {npts} points: "
        f"{t_scipy * npts / 60:.1f} min)"
    )
    for name, (per_point, cpu_point, err) in results.items():
        print(
            f"  speed-up {name:32s} {t_scipy / per_point:6.0f} x wall, "
            f"{t_scipy / cpu_point:6.0f} x per CPU core   (p2p error {err:.1e})"
        )
    print("  headline, interleaved with the solve_ivp points (mean of both sides):")
    for name, ts in paired.items():
        err = results[headline[name][1]][2]
        print(
            f"  speed-up {name:32s} {t_scipy / np.mean(ts):6.0f} x wall "
            f"(batch {np.mean(ts) * 1e3:.2f} ms/point, range {min(ts) * 1e3:.2f}-"
            f"{max(ts) * 1e3:.2f}; p2p error {err:.1e})"
        )

    # plain compiled RK4: cost per step
    p = pairs[npts // 2]
    par = plain_par(p)
    ea = np.asarray(p.static_te.a)
    eb = np.asarray(p.static_te.b)
    x0 = np.array([p.normal_load / p.mean_stiffness, 0.0])
    plain_rk4(par, ea, eb, x0, 10, 1e-6)
    nst = 2_000_000
    plain = []
    for _ in range(3):  # best of 3: the VM is shared, the minimum is the machine's cost
        t0 = time.perf_counter()
        plain_rk4(par, ea, eb, x0, nst, p.mesh_period / 64)
        plain.append((time.perf_counter() - t0) / nst * 1e9)
    plain_ns = min(plain)
    # one long run, so that the per-call Python work (validation, packing) is negligible
    long = {**kw, "cycles": 30_000, "record": Record(samples_per_cycle=0)}
    print(
        f"\n  cost per RK4 step, one thread, best of 3: plain compiled RK4 (no breakpoints, no "
        f"bookkeeping, every stage evaluated in full)\n    {plain_ns:.0f} ns "
        f"(runs {', '.join(f'{v:.0f}' for v in plain)})"
    )
    for name, solver in [("RK4() [default]", RK4()), ("RK4(tabulate=False)", RK4(tabulate=False))]:
        eng = []
        for _ in range(3):
            t0 = time.perf_counter()
            one = gd.simulate(p, solver=solver, threads=1, **long)
            eng.append((time.perf_counter() - t0) / one.steps * 1e9)
        eng_ns = min(eng)
        print(
            f"  geardyn {name:20s} {eng_ns:4.0f} ns over {one.steps} steps (runs "
            f"{', '.join(f'{v:.0f}' for v in eng)}); ratio to plain {eng_ns / plain_ns:.2f}"
        )


if __name__ == "__main__":
    main()
