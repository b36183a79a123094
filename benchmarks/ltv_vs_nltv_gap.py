"""Where the LTV model is adequate: the LTV-NLTV peak-to-peak gap around the Figure 11/12 point.

With Coulomb friction the LTV and NLTV models differ only in *when* friction reverses on the
tooth pair passing the pitch point: LTV at the kinematic pitch point t_b, NLTV where eq. 22
(mean speeds plus vibratory velocities) is zero. For speeds around the paper's Figure 11/12
case (Gamma = 1.532, zeta = 0.05, mu0 = 0.1, eps = 0) this script prints, per speed,

* f_n / f_mesh (with geardyn's baseline the 1490 rpm point has 9.25);
* the steady-state p2p of both models and their gap p2p_LTV / p2p_NLTV - 1;
* the shift of the NLTV friction reversal from t_b, and the same shift predicted to first
  order from the LTV response alone (``Trajectory.reversal_shift`` of each run);
* the same gap for Arctan friction at a few v0 (at 1490 rpm).

It is a study, not a speed benchmark; the wall time is printed for reference.
Run: ``.venv/bin/python benchmarks/ltv_vs_nltv_gap.py [--quick]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import geardyn as gd
from geardyn.friction import Arctan
from geardyn.paper._nltv_common import fig11_pair
from geardyn.solvers import Record, SteadyState

KW = dict(
    cycles=1500,
    steady_state=SteadyState(rtol=1e-7),
    record=Record(samples_per_cycle=4096, cycles=1),
)


def fig11(rpm: float = 1490.0) -> gd.GearPair:
    """The Figure 11/12 pair (the one geardyn's paper figures use) at another speed."""
    return fig11_pair().replace(speed_rpm=rpm)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="five speeds only")
    args = ap.parse_args()
    speeds = [1300, 1400, 1490, 1525, 3000] if args.quick else list(range(1300, 1725, 25))
    speeds = sorted({*map(float, speeds), 1490.0, 3000.0})
    t0 = time.perf_counter()
    fn = fig11().natural_frequency_hz
    print(f"Figure 11/12 family: Gamma 1.532, zeta 0.05, Coulomb mu0 0.1; f_n = {fn:.1f} Hz")
    print(
        f"{'rpm':>7} {'fn/fmesh':>8} {'LTV um':>9} {'NLTV um':>9} {'gap %':>7} "
        f"{'shift us':>9} {'pred us':>8}"
    )
    rows = []
    for rpm in speeds:
        pair = fig11(rpm)
        a = gd.simulate(pair, model="ltv", **KW)
        b = gd.simulate(pair, model="nltv", **KW)
        if not (a.ok and b.ok):
            print(f"{rpm:7.0f}  status LTV {a.status}, NLTV {b.status}")
            continue
        gap = a.peak_to_peak() / b.peak_to_peak() - 1
        s, sp = b.reversal_shift(), a.reversal_shift()
        rows.append((abs(s), gap))
        print(
            f"{rpm:7.0f} {fn / pair.mesh_frequency_hz:8.3f} {a.peak_to_peak() * 1e6:9.4f} "
            f"{b.peak_to_peak() * 1e6:9.4f} {gap * 100:7.2f} {s * 1e6:9.1f} {sp * 1e6:8.1f}"
        )
    r = np.array(rows)
    big = r[:, 0] > 5e-6
    print(
        f"gap per us of |shift| where |shift| > 5 us: median "
        f"{np.median(r[big, 1] / (r[big, 0] * 1e6)) * 100:.3f} %/us; "
        f"|gap| < 1 % at {np.sum(np.abs(r[:, 1]) < 0.01)} of {len(r)} speeds"
    )
    print("\nArctan friction at 1490 rpm (both models use the same law):")
    for v0 in (0.001, 0.01, 0.1, 1.0):
        law = Arctan(0.1, v0)
        a = gd.simulate(fig11().replace(friction=law), model="ltv", **KW).peak_to_peak()
        b = gd.simulate(fig11().replace(friction=law), model="nltv", **KW).peak_to_peak()
        print(f"  v0 = {v0:6.3f} m/s: gap {100 * (a / b - 1):6.2f} %")
    print(f"\nwall time {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
