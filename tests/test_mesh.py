"""Mesh-cycle kinematics: contact positions, load sharing, sliding velocity, friction signs.

References: involute geometry (contact moves along the line of action at R_p Omega_p; pure
rolling at the pitch point, where xi_p / xi_g = R_p / R_g), the conventions of
docs/conventions.md §2-3, and the energy argument that friction can only dissipate (sum of
friction power <= 0).
"""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import geardyn
from geardyn import friction as fr


def test_contact_moves_at_base_speed(baseline):
    """d xi_p / dt = R_p Omega_p for each pair in contact; xi_p + xi_g = L."""
    cyc = geardyn.mesh_cycle(baseline)
    t = np.linspace(0.05, 0.6, 7) * cyc.t_a
    c = cyc.contact(t)
    slope = np.diff(c.xi_p, axis=0) / np.diff(t)[:, None]
    np.testing.assert_allclose(
        slope, baseline.base_radius_pinion * baseline.omega_pinion, rtol=1e-9
    )
    np.testing.assert_allclose(c.xi_p + c.xi_g, baseline.line_of_action_length, rtol=1e-14)


def test_load_sharing_and_contact_windows(baseline):
    """N/2 each in double contact [0, t_a), N on the single pair afterwards."""
    cyc = geardyn.mesh_cycle(baseline)
    n = baseline.torque / baseline.base_radius_pinion
    c = cyc.contact(np.array([0.2 * cyc.t_a, 0.9 * cyc.t_a, 1.01 * cyc.t_a, 0.99 * cyc.t_c]))
    np.testing.assert_allclose(c.load[:2], n / 2)
    np.testing.assert_allclose(c.load[2:, 1], n)
    np.testing.assert_allclose(c.load[2:, 0], 0.0)
    assert c.in_contact[:2].all() and not c.in_contact[2:, 0].any()
    # the older pair sits a base pitch ahead of the new one, and leaves at B
    np.testing.assert_allclose(c.xi_p[:2, 0] - c.xi_p[:2, 1], baseline.base_pitch, rtol=1e-12)
    cb = cyc.contact(np.array([cyc.t_a]))
    assert cb.xi_p[0, 0] == pytest.approx(baseline.xi_end, rel=1e-12)


def test_pure_rolling_at_pitch_point(baseline):
    """V_s vanishes where the contact passes the pitch point, at t_b, and reverses there."""
    cyc = geardyn.mesh_cycle(baseline)
    c = cyc.contact(np.array([cyc.t_b]))
    i = cyc.pitch_pair
    assert c.xi_p[0, i] == pytest.approx(
        baseline.base_radius_pinion * np.tan(np.radians(25)), rel=1e-12
    )
    assert abs(c.sliding_velocity[0, i]) < 1e-12
    before, after = cyc.contact(np.array([cyc.t_b * 0.99, cyc.t_b * 1.01])).sliding_velocity[:, i]
    assert before > 0 > after


@pytest.mark.parametrize(
    ("gamma", "pitch_point", "pitch_pair"),
    [(1.433, 0.7175 / 1.433, 1), (1.6, 0.2, 1), (1.5, 0.8, 0)],
)
def test_t_a_t_b_in_either_order(baseline, gamma, pitch_point, pitch_pair):
    """The pitch passage may come before or after t_a, by either tracked pair
    (docs/conventions.md §2)."""
    pair = baseline.replace(contact_ratio=gamma, pitch_point=pitch_point)
    cyc = geardyn.mesh_cycle(pair)
    assert cyc.pitch_pair == pitch_pair
    s = pitch_point * gamma  # base pitches from A to the pitch point
    expected_tb = (s if s < 1 else s - 1) * cyc.t_c
    assert cyc.t_b == pytest.approx(expected_tb, rel=1e-12)
    assert cyc.t_a == pytest.approx((gamma - 1) * cyc.t_c, rel=1e-12)
    v = cyc.contact(np.array([cyc.t_b])).sliding_velocity[0, pitch_pair]
    assert abs(v) < 1e-9
    assert (cyc.t_b < cyc.t_a) == (pitch_pair == 0 or s < gamma - 1)
    assert set(np.round([cyc.phase_a, cyc.phase_b], 12)) <= set(np.round(cyc.breakpoints, 12))


def test_kinematics_are_vectorised(baseline):
    """Any array shape of t is accepted; per-pair results get a trailing axis of 2."""
    cyc = geardyn.mesh_cycle(baseline)
    t = np.linspace(0, 3 * cyc.t_c, 24).reshape(2, 3, 4)
    assert cyc.contact(t).xi_p.shape == (2, 3, 4, 2)
    assert cyc.stiffness(t).shape == (2, 3, 4)
    assert cyc.friction_term(t).shape == (2, 3, 4)
    tp, tg = cyc.friction_torques(t)
    assert tp.shape == tg.shape == (2, 3, 4)
    # periodic in t_c
    np.testing.assert_allclose(
        cyc.friction_term(t[0, 0, :1] + 2 * cyc.t_c), cyc.friction_term(t[0, 0, :1]), rtol=1e-9
    )


def test_friction_torque_signs(baseline):
    """Before the pitch point (V_s > 0) friction torque is +mu N xi_p on the pinion (eq. 4)."""
    cyc = geardyn.mesh_cycle(baseline)
    t = np.array([0.8 * cyc.t_b])  # single contact, new pair before pitch point
    c = cyc.contact(t)
    tp, tg = cyc.friction_torques(t)
    n = baseline.normal_load
    assert tp[0] == pytest.approx(0.1 * n * c.xi_p[0, 1])
    assert tg[0] == pytest.approx(-0.1 * n * c.xi_g[0, 1])


_laws = st.one_of(
    st.just(fr.NoFriction()),
    st.builds(fr.Coulomb, st.floats(0.0, 0.5)),
    st.builds(fr.Arctan, st.floats(0.0, 0.5), st.floats(1e-4, 10.0)),
    st.builds(fr.KelleyLemanski, viscosity=st.floats(1e-3, 0.5), roughness=st.floats(0.0, 1.0e-6)),
)


@settings(max_examples=150, deadline=None)
@given(
    law=_laws,
    zp=st.integers(15, 40),
    ratio=st.floats(1.0, 3.0),
    gamma=st.floats(1.0, 2.0),
    pitch=st.floats(0.0, 1.0),
    rpm=st.floats(10.0, 20000.0),
    vib=st.floats(-50.0, 50.0),
    t=st.floats(0.0, 5.0),
)
def test_friction_power_never_positive(law, zp, ratio, gamma, pitch, rpm, vib, t):
    """Friction only dissipates: sum mu_i N_i (xi_p,i w_p - xi_g,i w_g) <= 0 at every instant.

    Holds for every law because mu has the sign of V_s and the power equals
    -sum mu_i N_i V_s,i (docs/conventions.md §3). Checked with vibratory speeds too (NLTV).
    """
    zg = max(5, int(round(zp * ratio)))
    try:
        pair = geardyn.GearPair(
            teeth_pinion=zp,
            teeth_gear=zg,
            module=3e-3,
            pressure_angle_deg=25.0,
            contact_ratio=gamma,
            pitch_point=pitch,
            inertia_pinion=1e-3,
            inertia_gear=2e-3,
            face_width=0.02,
            friction=law,
            torque=100.0,
            speed_rpm=rpm,
        )
    except geardyn.ParameterError:
        assume(False)  # path of contact off the line of action: not a gear pair
    cyc = geardyn.mesh_cycle(pair)
    times = np.array([t, t + 0.37, t + 0.81]) * cyc.t_c
    for dp, dg in ((0.0, 0.0), (vib, -0.5 * vib), (-vib, 0.3 * vib)):
        power = cyc.friction_power(times, dp, dg)
        assert np.all(power <= 1e-12 * pair.normal_load), power
        c = cyc.contact(times, dp, dg)
        expected = -np.sum(
            cyc.friction_coefficients(times, dp, dg) * c.load * c.sliding_velocity, axis=-1
        )
        np.testing.assert_allclose(power, expected, rtol=1e-9, atol=1e-9)
