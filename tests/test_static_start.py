"""One static start for every time integration and exact transient.

``delta_s = eps_mean + (N + f_mean) / k_mean``: the equilibrium of the cycle-averaged DTE
equation (eq. 7 averaged over a mesh cycle with the mean stiffness). References:

* the paper's Table 1 and Table 2 (Vaishya & Singh 2001): T_p = 226 N m, the base radius
  from the centre distance 88.9 mm, Z = 25/31 and the pressure angle 25 deg; k_0 = 556.7
  MN/m, eps_0 = 0 and the mean friction term f_0 = -12.9 N (as printed);
* the exact Fourier integral of the friction term (``mesh_fourier(method="closed_form")``,
  eqs. 14-15), a code path independent of the Gauss quadrature of the start.
"""

import math

import pytest

import geardyn
from geardyn.solvers import DoPri5, Record
from test_table2 import TABLE2


def test_static_start_against_tables_1_and_2(baseline):
    """The start of simulate and ltv_response is eps_0 + (T_p / R_b - 12.9 N) / k_0 to the
    rounding of Table 2 (2e-4); leaving out f_0, as ltv_response once did, misses by 2e-3."""
    r_base = 0.0889 * 25 / 56 * math.cos(math.radians(25.0))
    n_load = 226.0 / r_base
    k0 = TABLE2["stiffness"][0][0] * 1e6
    f0 = TABLE2["friction"][0][0]
    expected = TABLE2["static_te"][0][0] * 1e-6 + (n_load + f0) / k0
    start = geardyn.mesh_cycle(baseline).static_deflection()
    assert start == pytest.approx(expected, rel=2e-4)
    assert abs(n_load / k0 / expected - 1) > 1.5e-3  # the check can tell the two apart


def test_static_start_against_the_exact_friction_mean(baseline):
    """f_mean by Gauss quadrature equals the closed-form Fourier mean (eqs. 14-15)."""
    for fr in (geardyn.friction.Coulomb(0.1), geardyn.friction.NoFriction()):
        pair = baseline.replace(friction=fr, speed_rpm=3000.0)
        mf = geardyn.mesh_fourier(pair, harmonics=0, method="closed_form")
        cyc = geardyn.mesh_cycle(pair)
        assert cyc.mean_friction_term() == pytest.approx(mf.friction[0][0], rel=1e-12, abs=1e-12)
        expected = (
            pair.static_te.mean + (cyc.mean_load_term() + mf.friction[0][0]) / (mf.stiffness[0][0])
        )
        assert cyc.static_deflection() == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("model", ["ltv", "nltv"])
def test_simulate_and_ltv_response_start_at_the_same_state(baseline, model):
    pair = baseline.replace(speed_rpm=3000.0)
    start = geardyn.mesh_cycle(pair).static_deflection()
    r = geardyn.ltv_response(pair, cycles=1)
    t = geardyn.simulate(pair, model=model, cycles=1, solver=DoPri5(),
                         record=Record(cycles=None))  # fmt: skip
    assert r.delta[0] == start
    assert t.delta[0] == pytest.approx(start, rel=1e-14)
