"""The growth test: a run never ends "ok" while its response is still growing.

A run without a stop (a fixed window, or a steady-state test that passed) whose per-cycle
peak-to-peak grows by more than a factor 1.001 per cycle at every one of its last 8 cycles
(cycles two apart compared) ends "not_converged", its message naming the growth (the
geometric mean over those cycles, ``Trajectory.growth_per_cycle(8)``). Reference: the exact
largest |Floquet multiplier| of the LTV model (``geardyn.floquet``, segment-wise closed
form, tests/test_floquet.py) and the exact LTV periodic response
(``geardyn.periodic_response``).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import geardyn as gd
from geardyn import analyses
from geardyn._engine.trajectory import GROWTH_CYCLES, GROWTH_TOL, still_growing
from geardyn.codes import FailureCode
from geardyn.solvers import Record, SteadyState

BASE = gd.GearPair.vaishya_singh_2001()
GROWING = re.compile(
    r"still growing by a factor (\d+\.\d+) per cycle over the last (\d+) cycles "
    r"after (\d+) cycles"
)


def _at(f_mesh: float, **changes) -> gd.GearPair:
    return BASE.replace(speed_rpm=BASE.speed_for_mesh_frequency(f_mesh), **changes)


#: inside the period-doubling zone near 2 f_n / 7: exact multiplier -1.0323 (zeta = 0.01)
UNSTABLE = _at(1590.0)
#: just above that zone: stable, exact spectral radius 0.9635
STABLE = _at(1600.0)


def test_ltv_run_inside_an_instability_zone_is_not_converged_with_the_floquet_growth():
    """1590 Hz, zeta = 0.01 (baseline pair): the exact Floquet analysis gives a
    period-doubling instability, spectral radius 1.03231. An LTV run of 300 cycles from
    rest has not reached the divergence guard yet (its peak-to-peak is 25 mm), and before
    this test it ended "ok". Now it is "not_converged", and the growth it measured over its
    last 8 cycles (in the message and as growth_per_cycle(8)) is the exact multiplier
    (measured 1.03230 against 1.03231: cycles two apart are compared, so the alternation
    of a multiplier near -1 does not disturb it). A longer run diverges."""
    rho = gd.floquet(UNSTABLE).spectral_radius
    assert gd.floquet(UNSTABLE).kind == "period_doubling" and 1.03 < rho < 1.035
    tr = gd.simulate(UNSTABLE, model="ltv", cycles=300)
    assert tr.status == "not_converged" and tr.cycles == 300
    assert tr.failure is FailureCode.NONE and tr.period == 0
    g = tr.growth_per_cycle(GROWTH_CYCLES)
    assert abs(g - rho) < 1e-3, (g, rho)
    m = GROWING.search(tr.message)
    assert m, tr.message
    assert (m[2], m[3]) == ("8", "300")
    assert abs(float(m[1]) - rho) < 1e-3
    assert f"{g:.4g}" == m[1]  # the message quotes the same number
    assert tr.message.endswith(gd.Status.NOT_CONVERGED.hint)
    assert "geardyn.floquet" in tr.message
    assert np.isfinite(tr.peak_to_peak())  # bounded so far: its last cycles are kept
    assert f"growth={g:.4g} per cycle" in repr(tr)
    assert gd.simulate(UNSTABLE, model="ltv", cycles=3000).status == "diverged"


def test_steady_state_runs_report_the_growth_too():
    """With a steady-state test the same point never settles ("not_converged" as before),
    and the message now says it is still growing, and how fast. A tolerance loose enough to
    accept a growing response (NLTV, growing 0.3 % per cycle, rtol 5 %) no longer ends
    "ok": the growth test overrides the steady-state test's period."""
    tr = gd.simulate(UNSTABLE, model="ltv", cycles=300, steady_state=True)
    assert tr.status == "not_converged"
    assert tr.message.startswith("no steady state within 300 cycles: still growing")
    loose = SteadyState(rtol=0.05, max_period=2, min_cycles=300)
    tr = gd.simulate(UNSTABLE, model="nltv", cycles=1000, steady_state=loose)
    assert tr.status == "not_converged" and tr.period == 0 and tr.cycles < 310
    assert GROWING.search(tr.message)


def test_nltv_growth_at_the_unstable_point_is_measured_and_a_long_run_settles():
    """NLTV ('project') at the 1590 Hz point: friction slows the LTV growth, 1.003 per
    cycle at 300 cycles ("not_converged": still growing, not settled), and the response
    then settles to a bounded state (peak-to-peak about 0.25 mm, 15 times the static
    deflection scale) that a 3000-cycle run reports "ok": a response still building up is
    flagged while it grows, not afterwards."""
    short = gd.simulate(UNSTABLE, model="nltv", cycles=300)
    assert short.status == "not_converged"
    g = float(GROWING.search(short.message)[1])
    assert 1 + GROWTH_TOL < g < gd.floquet(UNSTABLE).spectral_radius
    long = gd.simulate(UNSTABLE, model="nltv", cycles=3000, record=Record(samples_per_cycle=0))
    assert long.status == "ok" and long.message == "3000 cycles integrated"
    assert long.peak_to_peak(2) > 5 * short.peak_to_peak(2)


def test_stable_point_run_long_enough_ends_ok():
    """1600 Hz, zeta = 0.01: stable (exact spectral radius 0.9635). 300 cycles from rest
    end "ok" with the exact periodic peak-to-peak (within 1e-5; measured 3e-6)."""
    assert gd.floquet(STABLE).spectral_radius < 0.97
    tr = gd.simulate(STABLE, model="ltv", cycles=300)
    assert tr.status == "ok" and tr.message == "300 cycles integrated"
    exact = gd.periodic_response(STABLE).peak_to_peak
    assert abs(tr.peak_to_peak(2) / exact - 1) < 1e-5


def test_a_decaying_response_is_not_flagged_though_not_settled():
    """The rule is about growth only. At the stable 1600 Hz point the response from rest
    overshoots and decays: after 20 cycles its peak-to-peak is still 12 % above the exact
    periodic one and falling, and the run is "ok" (a fixed window does not claim a steady
    state; SteadyState does). The same from a start far off the orbit."""
    exact = gd.periodic_response(STABLE).peak_to_peak
    for initial in ("static", (2e-4, 0.0)):
        tr = gd.simulate(STABLE, model="ltv", cycles=20, initial=initial)
        p2p = tr.cycle_max - tr.cycle_min
        assert tr.peak_to_peak(2) / exact - 1 > 0.05  # not settled
        assert p2p[-1] < p2p[-3]  # decaying
        assert tr.status == "ok", tr.message


def test_a_response_building_up_from_rest_is_flagged_until_it_settles():
    """Near resonance (5600 Hz = f_n, zeta = 0.005; stable, exact multipliers
    0.968 +- 0.049i) the response from rest builds up over about 50 cycles. A 30-cycle run
    is still growing (by about 1.4 % per cycle) and ends "not_converged", with a message
    that names the growth and both possible causes; a 300-cycle run ends "ok" with the exact
    periodic peak-to-peak (within 1e-3)."""
    pair = _at(5600.0, damping_ratio=0.005)
    assert gd.floquet(pair).spectral_radius < 0.98
    short = gd.simulate(pair, model="ltv", cycles=30)
    assert short.status == "not_converged"
    assert 1.005 < float(GROWING.search(short.message)[1]) < 1.03
    assert "transient still building up" in short.message
    long = gd.simulate(pair, model="ltv", cycles=300)
    assert long.status == "ok"
    assert abs(long.peak_to_peak(2) / gd.periodic_response(pair).peak_to_peak - 1) < 1e-3


def test_a_steady_state_reached_after_a_fast_start_is_ok():
    """A well-damped point (zeta = 0.05, 1525 rpm) settles within 9 cycles; its first cycle
    from rest has a third less peak-to-peak than the next, so the mean growth over the
    window is large (1.04 per cycle) but the growth at its end is nil: "ok" (a mean-based
    rule got this wrong)."""
    pair = BASE.replace(contact_ratio=1.532, damping_ratio=0.05, speed_rpm=1525.0,
                        static_te=gd.StaticTE())  # fmt: skip
    tr = gd.simulate(pair, model="ltv", cycles=1500, steady_state=SteadyState(rtol=1e-7))
    assert tr.status == "ok" and tr.period == 1 and tr.cycles <= GROWTH_CYCLES + 1
    assert tr.growth_per_cycle(GROWTH_CYCLES) > 1.01


def test_sweep_maps_the_growing_point_to_not_converged():
    """A sweep with a fixed window (steady_state=False) over the unstable and the stable
    point: "not_converged" (its p2p kept, finite) and "ok"; L_delta is NaN at the first."""
    speeds = [UNSTABLE.speed_rpm, STABLE.speed_rpm]
    ds = gd.sweep(
        BASE,
        [
            analyses.LTV(cycles=300, steady_state=False),
            analyses.NLTV(cycles=300, steady_state=False),
        ],
        speed_rpm=speeds,
        progress=False,
    )
    assert list(ds.status_ltv.values) == ["not_converged", "ok"]
    assert list(ds.status_nltv.values) == ["not_converged", "ok"]
    assert np.all(np.isfinite(ds.p2p_ltv.values))
    assert np.isnan(ds.L_delta.values[0]) and np.isfinite(ds.L_delta.values[1])


def _extrema(p2p):
    p2p = np.asarray(p2p, dtype=float)
    return p2p / 2, -p2p / 2


@pytest.mark.parametrize(
    "p2p, growing",
    [
        (1.03 ** np.arange(20), True),  # geometric growth
        (1.03 ** np.arange(20) * np.where(np.arange(20) % 2, 1.5, 1.0), True),  # alternating
        (np.where(np.arange(20) % 2, 1.5, 1.0), False),  # period 2, not growing
        (1.0005 ** np.arange(20), False),  # below the tolerance
        (1.03 ** -np.arange(20), False),  # decaying
        (np.r_[0.7, np.ones(8)], False),  # fast start, then settled (mean growth 1.045)
        (np.r_[1.03 ** np.arange(19), 1.03**17], False),  # the last cycle not above
        (1.03 ** np.arange(3), True),  # three cycles: one comparison
        (1.03 ** np.arange(2), False),  # too few cycles to test
        (np.r_[0.0, 1.03 ** np.arange(19)][:9], False),  # a zero p2p in the window
    ],
)
def test_rule_on_synthetic_extrema(p2p, growing):
    """The rule of trajectory.still_growing on made-up per-cycle peak-to-peak sequences."""
    hi, lo = _extrema(p2p)
    out = still_growing(hi, lo, len(p2p))
    assert (out is not None) == growing
    if growing:
        g, k = out
        assert k == min(GROWTH_CYCLES, len(p2p) - 1 - (len(p2p) - 1) % 2)
        assert abs(g - 1.03) < 1e-12
