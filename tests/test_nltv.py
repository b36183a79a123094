"""NLTV model: Coulomb events and Filippov sliding against an exact piecewise solution,
no chattering, arctan -> Coulomb, rigid-body treatments, LTV vs NLTV (paper section 7)."""

from __future__ import annotations

import numpy as np
import pytest

import geardyn as gd
from geardyn.friction import Arctan, Coulomb, NoFriction
from geardyn.models import NLTV, Filter, Ground
from geardyn.solvers import RK4, DoPri5, Record, SteadyState
from reference.exact_coulomb import ExactCoulombProject
from reference.exact_ltv import ExactLTV

BASE = gd.GearPair.vaishya_singh_2001()
TIGHT = DoPri5(rtol=1e-12, atol=1e-22)


@pytest.mark.parametrize("rpm", [200.0, 1500.0])
def test_coulomb_events_located_to_1e12_s(rpm):
    """Every sign change of V_s and every end of a sliding mode (V_s held at zero) matches
    the exact piecewise solution of tests/reference/exact_coulomb.py (matrix exponentials while
    slipping, closed form while stuck, Filippov's convention for the friction inside
    [-mu0, mu0]) to 1e-12 s; at 200 rpm the sequence includes a stick phase."""
    pair = BASE.replace(speed_rpm=rpm, damping_ratio=0.05, static_te=gd.StaticTE())
    d0 = 1.02 * pair.normal_load / pair.mean_stiffness
    ref_events, (ref_d, _) = ExactCoulombProject(pair).run(d0, 0.0, 3)
    tr = gd.simulate(
        pair,
        model="nltv",
        cycles=3,
        solver=TIGHT,
        initial=(d0, 0.0),
        record=Record(samples_per_cycle=0),
    )
    assert tr.events.shape == ref_events.shape and len(ref_events) >= 3
    np.testing.assert_array_equal(tr.events[:, 1:], ref_events[:, 1:])
    assert np.max(np.abs(tr.events[:, 0] - ref_events[:, 0])) < 1e-12
    if rpm == 200.0:
        assert 0 in ref_events[:, 3]  # a sliding mode (stick) occurred
    assert abs(tr.final_state[0] / ref_d - 1) < 1e-10


def test_sliding_velocity_held_at_zero_while_stuck():
    """During a Filippov sliding mode the recorded V_s of the stuck pair stays at zero and
    its friction coefficient inside [-mu0, mu0]; the friction power is never positive
    (friction only dissipates)."""
    pair = BASE.replace(speed_rpm=200.0, damping_ratio=0.05)
    tr = gd.simulate(
        pair,
        model="nltv",
        cycles=4,
        solver=DoPri5(rtol=1e-10),
        record=Record(samples_per_cycle=4000, cycles=1),
    )
    ev = tr.events
    starts = ev[ev[:, 3] == 0]
    ends = ev[ev[:, 2] == 0]
    assert len(starts) == len(ends) >= 1
    t0, t1 = starts[-1, 0], ends[-1, 0]
    i = int(starts[-1, 1])
    inside = (tr.time > t0 + 1e-7) & (tr.time < t1 - 1e-7)
    assert inside.sum() > 10
    vs = tr.sliding_velocity[inside, i]
    assert np.max(np.abs(vs)) < 1e-8
    assert np.all(np.abs(tr.mu[inside, i]) <= 0.1 * (1 + 1e-9))
    assert np.any(np.abs(tr.mu[inside, i]) < 0.099)  # really inside the bounds
    cyc = gd.mesh_cycle(pair)
    jb = pair.inertia_sum
    wp = pair.inertia_gear * pair.base_radius_pinion / jb * tr.delta_dot
    wg = -pair.inertia_pinion * pair.base_radius_gear / jb * tr.delta_dot
    c = cyc.contact(tr.phase * cyc.t_c, wp, wg)
    power = np.sum(
        tr.mu
        * c.load
        * (c.xi_p * (pair.omega_pinion + wp[:, None]) - c.xi_g * (pair.omega_gear + wg[:, None])),
        axis=-1,
    )
    assert np.max(power) <= 1e-9 * np.max(np.abs(power))


def test_no_chattering_steps_bounded_as_tolerance_tightens():
    """With events and the sliding mode, tightening the tolerance by 1e6 leaves the number
    of friction events unchanged and the step count that of a frictionless run times at
    most 1.5 (a chattering scheme would need ever more steps near V_s = 0)."""
    pair = BASE.replace(speed_rpm=200.0, damping_ratio=0.05)
    nofric = pair.replace(friction=NoFriction())
    counts = []
    for tol in (1e-6, 1e-8, 1e-10, 1e-12):
        s = DoPri5(rtol=tol, atol=tol * 1e-6)
        kw = dict(model="nltv", cycles=5, solver=s, record=Record(samples_per_cycle=0))
        a = gd.simulate(pair, **kw)
        b = gd.simulate(nofric, **kw)
        counts.append((a.n_events, a.steps, b.steps))
    events = {c[0] for c in counts}
    assert len(events) == 1 and events.pop() >= 5
    for _, steps, smooth in counts:
        assert steps <= 1.5 * smooth, counts


def test_arctan_converges_to_coulomb_with_observed_rate():
    """Arctan friction (paper eq. 3) tends to Coulomb friction (eq. 2, with the Filippov
    sliding mode) as v0 -> 0. Observed: the waveform error at 1500 rpm and the
    peak-to-peak error at 200 rpm (with sticking) both fall like v0^p with p ~ 1."""
    v0s = np.array([0.01, 0.003, 0.001, 0.0003])
    rates = {}
    for rpm, metric in ((1500.0, "wave"), (200.0, "p2p")):
        pair = BASE.replace(speed_rpm=rpm, damping_ratio=0.05)
        kw = dict(
            model="nltv",
            cycles=6,
            solver=DoPri5(rtol=1e-10, atol=1e-18),
            record=Record(samples_per_cycle=512, cycles=1),
        )
        c = gd.simulate(pair, **kw)
        errs = []
        for v0 in v0s:
            a = gd.simulate(pair.replace(friction=Arctan(0.1, v0)), **kw)
            if metric == "wave":
                errs.append(np.max(np.abs(a.delta - c.delta)) / c.peak_to_peak())
            else:
                errs.append(abs(a.peak_to_peak() / c.peak_to_peak() - 1))
        errs = np.array(errs)
        assert np.all(np.diff(errs) < 0), errs
        rates[rpm] = np.polyfit(np.log(v0s), np.log(errs), 1)[0]
    assert 0.8 < rates[1500.0] < 1.3, rates
    assert 0.8 < rates[200.0] < 1.3, rates


def _fig11(law=None):
    p = BASE.replace(
        contact_ratio=1.532, damping_ratio=0.05, speed_rpm=1490.0, static_te=gd.StaticTE()
    )
    return p if law is None else p.replace(friction=law)


STEADY = dict(cycles=1500, steady_state=SteadyState(rtol=1e-7), record=Record(samples_per_cycle=0))


def test_rigid_body_treatments_agree_away_from_resonance():
    """Figure 11/12 case (Gamma = 1.532, 1490 rpm, zeta = 0.05, mu0 = 0.1, eps = 0): the
    three rigid-body treatments give peak-to-peak values within 1 %. Measured:
    filter - project ~ 4e-6 (the rigid-body velocity enters V_s with the factor
    r_i = -V_kin,i / (R_p Omega_p), which vanishes at the pitch point where Coulomb friction
    reverses); ground - project ~ -0.6 % (the spring carries the mean friction torque, so
    the mean mesh force is lower by about the friction losses)."""
    pair = _fig11()
    out = {
        rb: gd.simulate(pair, model="nltv", rigid_body=rb, **STEADY).peak_to_peak(2)
        for rb in ("project", "filter", "ground")
    }
    assert abs(out["filter"] / out["project"] - 1) < 1e-4
    assert abs(out["ground"] / out["project"] - 1) < 1e-2


def test_ltv_and_nltv_agree_away_from_resonance():
    """Paper section 7.1: away from resonance LTV and NLTV give nearly the same response.
    At 3000 rpm (f_n/f_mesh = 4.6, between super-harmonics) they agree within 1 %. At the
    Figure 11/12 point itself geardyn's baseline has f_n / f_mesh = 9.25, inside the 9th
    super-harmonic band at zeta = 0.05: there friction damping shows and NLTV is 1.9 %
    below LTV (checked here as 1-2.5 %; reported in docs/nltv.md)."""
    far = _fig11().replace(speed_rpm=3000.0)
    a = gd.simulate(far, model="ltv", **STEADY).peak_to_peak(2)
    b = gd.simulate(far, model="nltv", **STEADY).peak_to_peak(2)
    assert abs(a / b - 1) < 1e-2
    a = gd.simulate(_fig11(), model="ltv", **STEADY).peak_to_peak(2)
    b = gd.simulate(_fig11(), model="nltv", **STEADY).peak_to_peak(2)
    assert 0.01 < a / b - 1 < 0.025


def test_figure11_gap_is_a_property_of_the_equations_not_of_the_integrator():
    """The 1.9 % LTV-NLTV gap at the Figure 11/12 point holds for the exact solutions.
    LTV: the exact periodic solution by matrix exponentials (tests/reference/exact_ltv.py).
    NLTV with Coulomb friction: the exact piecewise solution (tests/reference/exact_coulomb.py:
    matrix exponentials between the located sign changes of eq. 22, Filippov sliding while stuck),
    run from the LTV periodic state for 12 cycles (the transient decays by
    exp(-zeta omega_n t_c) = 0.06 per cycle) and sampled 20 000 times over the last one.
    Neither uses geardyn's engine. geardyn's runs match both to 1e-5 and give the same gap:
    measured exact 1.936 %, geardyn 1.936 %."""
    pair = _fig11()
    ex = ExactLTV(pair)
    x0 = ex.periodic()
    p_ltv = ex.peak_to_peak(x0)
    p_nltv = ExactCoulombProject(pair).peak_to_peak(x0[0], x0[1], 12)
    a = gd.simulate(pair, model="ltv", **STEADY).peak_to_peak(2)
    b = gd.simulate(pair, model="nltv", **STEADY).peak_to_peak(2)
    assert abs(a / p_ltv - 1) < 1e-5
    assert abs(b / p_nltv - 1) < 1e-5
    assert 0.015 < p_ltv / p_nltv - 1 < 0.025
    assert abs((a / b - 1) - (p_ltv / p_nltv - 1)) < 2e-5


def test_ltv_nltv_gap_comes_from_the_shifted_friction_reversal():
    """Why the Figure 11/12 point misses 1 %: with Coulomb friction the NLTV and LTV forcing
    differ only in *when* friction reverses. LTV reverses at the kinematic pitch point t_b;
    NLTV where eq. 22 with the vibratory velocities is zero. The vibratory sliding velocity
    at t_b (about 0.05 m/s at 1490 rpm) moves that instant by ~15 us (1 % of the mesh
    period). Checked here:

    * the NLTV reversal (a located event) is predicted to first order by the zero of
      eq. 22 along the LTV response (Trajectory.reversal_shift of the LTV run);
    * the sampled zero crossing of a nearly-Coulomb smooth law (Arctan, v0 = 1e-4 m/s)
      lands on the located Coulomb event (two independent computations of one instant);
    * the p2p gap grows with the shift. Measured (also printed by
      benchmarks/ltv_vs_nltv_gap.py): 1400 rpm -0.6 us / -0.01 %, 1490 rpm 14.9 us / 1.9 %,
      1525 rpm 21.2 us / 2.8 %."""
    kw = dict(STEADY, record=Record(samples_per_cycle=4096, cycles=1))
    out = {}
    for rpm in (1400.0, 1490.0, 1525.0):
        pair = _fig11().replace(speed_rpm=rpm)
        a = gd.simulate(pair, model="ltv", **kw)
        b = gd.simulate(pair, model="nltv", **kw)
        c = gd.simulate(pair.replace(friction=Arctan(0.1, 1e-4)), model="nltv", **kw)
        assert a.status == b.status == c.status == "ok"
        shift, pred = b.reversal_shift(), a.reversal_shift()
        assert abs(shift - pred) <= 0.25 * abs(pred) + 1e-6, (rpm, shift, pred)
        assert abs(c.reversal_shift() - shift) < 0.1e-6, (rpm, c.reversal_shift(), shift)
        out[rpm] = (shift, a.peak_to_peak() / b.peak_to_peak() - 1)
    assert abs(out[1400.0][0]) < 2e-6 and abs(out[1400.0][1]) < 2e-3
    assert 10e-6 < out[1490.0][0] < out[1525.0][0]
    assert 0.01 < out[1490.0][1] < out[1525.0][1]


def test_reversal_shift_needs_a_single_recorded_reversal():
    """With sticking (200 rpm) there is no single reversal, and without samples there is
    nothing to locate: both are reported with a ParameterError naming the method."""
    pair = BASE.replace(speed_rpm=200.0, damping_ratio=0.05)
    with pytest.raises(gd.ParameterError, match="reversal_shift"):
        gd.simulate(pair, model="nltv", cycles=10).reversal_shift()
    run = gd.simulate(pair, model="ltv", cycles=3, record=Record(samples_per_cycle=0))
    with pytest.raises(gd.ParameterError, match="samples_per_cycle"):
        run.reversal_shift()


def test_rigid_body_treatments_differ_at_low_speed():
    """Where they do not agree: the mesh-frequency rigid-body velocity driven by friction
    scales like 1 / f_mesh while the sliding velocity scales like the speed, so at 100 rpm
    it is comparable with V_s. "project" drops it; "filter" and "ground" keep it and agree
    with each other within 1 % but differ from "project" by about 2-3 % (Coulomb,
    zeta = 0.05; measured -2.3 % and -2.8 %)."""
    pair = BASE.replace(speed_rpm=100.0, damping_ratio=0.05)
    out = {
        rb: gd.simulate(pair, model="nltv", rigid_body=rb, **STEADY).peak_to_peak(2)
        for rb in ("project", "filter", "ground")
    }
    assert out["filter"] / out["project"] - 1 < -0.01
    assert out["ground"] / out["project"] - 1 < -0.01
    assert abs(out["ground"] / out["filter"] - 1) < 0.01


def test_filter_removes_the_rigid_body_drift():
    """Friction losses decelerate the free rigid-body mode (M_r s'' = sum mu N r < 0 on
    average): the raw rigid-body velocity drifts without bound while the high-pass filtered
    velocity used in eq. 22 stays bounded and has zero mean in steady state."""
    pair = _fig11(Coulomb(0.1))
    tr = gd.simulate(
        pair,
        model=NLTV(Filter(order=4, cutoff=0.05)),
        cycles=200,
        record=Record(samples_per_cycle=64, cycles=200),
    )
    raw = tr.rigid_extra
    n = 64
    assert raw[-1] < raw[n * 10] < 0  # monotone deceleration
    late = tr.rigid_velocity[-20 * n :]
    assert abs(late.mean()) < 1e-3 * np.max(np.abs(late))
    assert np.max(np.abs(late)) < 1e-2 * abs(raw[-1])


def test_ground_spring_mode_frequency_and_stiffness_option():
    """Ground(stiffness=k_t) is used as given; Ground() places the ground mode at
    frequency_ratio * f_mesh (k_t = (2 pi 0.05 f_mesh)^2 M_r R_g^2)."""
    pair = _fig11()
    jr = (
        pair.inertia_pinion / pair.base_radius_pinion**2
        + pair.inertia_gear / pair.base_radius_gear**2
    ) * pair.base_radius_gear**2
    kt, ct, cr = Ground().spring(
        pair.mesh_frequency_hz, jr / pair.base_radius_gear**2, pair.base_radius_gear
    )
    assert np.isclose(np.sqrt(kt / jr) / (2 * np.pi), 0.05 * pair.mesh_frequency_hz)
    assert ct == 0.0 and cr > 0
    assert Ground(stiffness=123.0).spring(600.0, 1.0, 0.05)[0] == 123.0
    tr = gd.simulate(
        pair, model=NLTV(Ground(stiffness=2000.0)), cycles=40, record=Record(samples_per_cycle=0)
    )
    assert tr.status == "ok"


def test_friction_stabilises_a_saddle_node_point_near_the_zone_edge():
    """Paper Figures 13/14: with zeta = 0.001 at 1490 rpm the LTV model is unstable
    (exact Floquet multiplier 1.05 at Gamma = 1.4705, inside the upper edge of the
    saddle-node zone; geardyn's baseline puts the paper's 1.473 just outside it) and
    diverges, while the NLTV model with Coulomb friction settles to a bounded periodic
    response."""
    pair = BASE.replace(
        contact_ratio=1.4705, damping_ratio=0.001, speed_rpm=1490.0, static_te=gd.StaticTE()
    )
    ev = np.linalg.eigvals(ExactLTV(pair).monodromy())
    assert 1.02 < np.max(np.abs(ev)) and np.all(np.isreal(ev))
    ltv = gd.simulate(
        pair, model="ltv", cycles=1000, solver=RK4(), record=Record(samples_per_cycle=0)
    )
    nltv = gd.simulate(
        pair,
        model="nltv",
        cycles=1000,
        solver=RK4(),
        steady_state=SteadyState(rtol=1e-6),
        record=Record(samples_per_cycle=0),
    )
    assert ltv.status == "diverged"
    assert nltv.status == "ok" and nltv.peak_to_peak() < 50 * pair.normal_load / pair.mean_stiffness
    # the LTV response has no finite peak-to-peak: L_delta is +inf, as in a sweep
    assert np.isnan(ltv.peak_to_peak()) and gd.l_delta(ltv, nltv) == np.inf
    with pytest.raises(gd.ParameterError, match=r"l_delta\(nltv\)\.status"):
        gd.l_delta(nltv, ltv)


def test_l_delta():
    """L_delta = 20 log10(p2p_LTV / p2p_NLTV) (paper section 7.2), from numbers and from
    trajectories."""
    assert gd.l_delta(2.0, 1.0) == pytest.approx(20 * np.log10(2.0))
    pair = _fig11()
    a = gd.simulate(pair, model="ltv", **STEADY)
    b = gd.simulate(pair, model="nltv", **STEADY)
    assert gd.l_delta(a, b, cycles=2) == pytest.approx(
        20 * np.log10(a.peak_to_peak(2) / b.peak_to_peak(2))
    )
    with pytest.raises(gd.ParameterError):
        gd.l_delta(-1.0, 1.0)
