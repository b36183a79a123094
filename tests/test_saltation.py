"""Saltation matrices against finite differences of exact piecewise flows.

Each case is a piecewise-smooth system whose flow is known in closed form on both sides of
the switching surface; the crossing time is found by root finding on the exact solution.
The Jacobian of the map "start -> state at time T" is then (Leine & Nijmeijer 2004,
section 7.2)

    dP/dx0 = Phi_+(T - t_s) S Phi_-(t_s),

with Phi_+- the flow Jacobians of the smooth pieces, and is compared with central
differences of the exact map. The systems:

* the Coulomb-damped oscillator x'' + x = -mu sgn(x') (Den Hartog 1931): each half cycle a
  rotation about x = -+mu; the switch v = 0 at a turning point (no sticking for |x| > mu);
* the same oscillator with a moving threshold v = beta t (the time-dependent surface of a
  sliding-velocity reversal, V_kin(t) - w delta' = 0);
* the impact oscillator x'' + x = 0 for x > 0 with the restitution law v+ = -e v- at
  x = 0 (a state jump);
* constant vector fields in three dimensions and a plane, where the map is affine in x0
  apart from the crossing time and its Jacobian is I + (f+ - f-) c^T / (c^T f-) exactly.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

import geardyn
from geardyn._orbits.saltation import saltation_matrix


def _rot(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, s], [-s, c]])


def _flow(z, t, centre):
    """x'' + x = centre: a rotation about (centre, 0) (clockwise in the (x, v) plane)."""
    off = np.array([centre, 0.0])
    return off + _rot(t) @ (np.asarray(z) - off)


def _fd(fun, z0, h=1e-6):
    z0 = np.asarray(z0, dtype=float)
    cols = []
    for i in range(z0.size):
        e = np.zeros_like(z0)
        e[i] = h
        cols.append((fun(z0 + e) - fun(z0 - e)) / (2 * h))
    return np.column_stack(cols)


MU = 0.2


def _coulomb(threshold_rate=0.0):
    """Map over time T of x'' + x = -mu sgn(v - beta t), started with v - beta t > 0."""
    T = 2.5

    def crossing(z0):
        return brentq(lambda t: _flow(z0, t, -MU)[1] - threshold_rate * t, 1e-9, T, xtol=1e-15)

    def exact(z0):
        ts = crossing(z0)
        return _flow(_flow(z0, ts, -MU), T - ts, +MU)

    return T, crossing, exact


@pytest.mark.parametrize("beta", [0.0, 0.3])
def test_coulomb_reversal_against_the_exact_map(beta):
    T, crossing, exact = _coulomb(beta)
    z0 = np.array([0.3, 1.0])
    ts = crossing(z0)
    zs = _flow(z0, ts, -MU)
    f_minus = np.array([zs[1], -zs[0] - MU])  # v > beta t: friction force -mu
    f_plus = np.array([zs[1], -zs[0] + MU])
    s = saltation_matrix(f_minus, f_plus, normal=[0.0, 1.0], dh_dt=-beta)
    jac = _rot(T - ts) @ s @ _rot(ts)
    np.testing.assert_allclose(jac, _fd(exact, z0), rtol=1e-7, atol=1e-8)
    # leaving out the switch (or the moving surface's dh/dt) is visibly wrong
    assert np.max(np.abs(_rot(T) - _fd(exact, z0))) > 1e-2
    if beta:
        wrong = _rot(T - ts) @ saltation_matrix(f_minus, f_plus, [0.0, 1.0]) @ _rot(ts)
        assert np.max(np.abs(wrong - _fd(exact, z0))) > 1e-2


def test_coulomb_reversal_conserves_the_phase_volume_jump():
    """det S = (n^T f+ + dh/dt) / (n^T f- + dh/dt): the volume change across the switch."""
    f_minus, f_plus, n = np.array([0.0, -1.1]), np.array([0.0, -0.7]), np.array([0.0, 1.0])
    s = saltation_matrix(f_minus, f_plus, n, dh_dt=-0.3)
    assert np.linalg.det(s) == pytest.approx((n @ f_plus - 0.3) / (n @ f_minus - 0.3), rel=1e-14)


def test_impact_with_restitution_against_the_exact_map():
    """x'' + x = 0 for x > 0, v+ = -e v- at x = 0: S = G + (f+ - G f-) n^T / (n^T f-)."""
    e, T = 0.7, 2.0

    def exact(z0):
        ts = brentq(lambda t: _flow(z0, t, 0.0)[0], 1e-9, T, xtol=1e-15)
        zs = _flow(z0, ts, 0.0)
        return _flow(np.array([0.0, -e * zs[1]]), T - ts, 0.0)

    z0 = np.array([0.5, -0.4])
    ts = brentq(lambda t: _flow(z0, t, 0.0)[0], 1e-9, T, xtol=1e-15)
    zs = _flow(z0, ts, 0.0)
    g = np.diag([1.0, -e])
    after = g @ zs
    s = saltation_matrix([zs[1], -zs[0]], [after[1], -after[0]], normal=[1.0, 0.0], jump=g)
    jac = _rot(T - ts) @ s @ _rot(ts)
    np.testing.assert_allclose(jac, _fd(exact, z0), rtol=1e-7, atol=1e-8)


def test_n_dimensional_constant_fields_against_the_exact_jacobian():
    rng = np.random.default_rng(3)
    f_minus, f_plus, c = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    c *= np.sign(c @ f_minus)  # the flow f- moves towards c.x = d
    d, T = 1.0, 10.0
    x0 = rng.normal(size=3)
    x0 -= (c @ x0 - d + 0.5 * (c @ f_minus)) / (c @ c) * c  # reaches the plane at t = 0.5

    def exact(x):
        ts = (d - c @ x) / (c @ f_minus)
        return x + f_minus * ts + f_plus * (T - ts)

    s = saltation_matrix(f_minus, f_plus, c)
    np.testing.assert_allclose(s, np.eye(3) + np.outer(f_plus - f_minus, c) / (c @ f_minus),
                               rtol=1e-14)  # fmt: skip
    np.testing.assert_allclose(s, _fd(exact, x0), rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize(
    ("args", "pattern"),
    [
        (([1.0, 0.0], [1.0, 1.0], [0.0, 1.0]), "grazes"),  # n . f- = 0
        (([1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0]), "one length"),
        (([1.0, np.nan], [1.0, 1.0], [0.0, 1.0]), "finite"),
    ],
)
def test_bad_switches_are_refused(args, pattern):
    with pytest.raises(geardyn.ParameterError, match=pattern):
        saltation_matrix(*args)


def test_a_jump_of_the_wrong_shape_is_refused():
    with pytest.raises(geardyn.ParameterError, match="jump"):
        saltation_matrix([1.0, 1.0], [1.0, 0.0], [0.0, 1.0], jump=np.eye(3))
