"""The baseline pair against the paper's Table 1 and Table 2 and its stated frequencies.

Reference: Vaishya & Singh, J. Sound Vib. (2001), Table 1 (design values and the critical
instants of one mesh cycle), Table 2 (Fourier coefficients of the mesh parameters), section
5.2 (natural frequency 5.6 kHz). Table 2's printed values come from its one copy in
geardyn, :mod:`geardyn.paper.table2`, which restores the minus sign the print lost (a_k2 is
printed 34.1: the closed form eq. 13b gives sin(4 pi 0.433) < 0).
"""

import numpy as np
import pytest

import geardyn
from geardyn.paper.table2 import PRINTED as TABLE2
from geardyn.paper.table2 import SCALE


def _close(computed: float, printed: float) -> bool:
    """Acceptance rule: within 1 %, or within 0.5 unit where the printed value is below 5."""
    if abs(printed) < 5:
        return abs(computed - printed) <= 0.5
    return abs(computed - printed) <= 0.01 * abs(printed)


@pytest.mark.parametrize("quantity", ["stiffness", "static_te", "friction"])
def test_table2_coefficients(baseline, quantity):
    """Harmonics 0-3 of k, eps and the friction term match Table 2 within 1 %."""
    mf = geardyn.mesh_fourier(baseline, harmonics=3)
    a, b = getattr(mf, quantity)
    s = SCALE[quantity]
    for i, (pa, pb) in enumerate(TABLE2[quantity]):
        assert _close(a[i] * s, pa), (quantity, i, "a", a[i] * s, pa)
        if i:
            assert _close(b[i] * s, pb), (quantity, i, "b", b[i] * s, pb)


def test_table2_damping_column_is_for_a_different_zeta(baseline):
    """Table 2's damping column does not correspond to the text's zeta = 0.01.

    With c(t) = 2 zeta sqrt(k(t) m_e) (eq. 9) and zeta = 0.01 the mean is ~314 N s/m, not
    518.2. One scale factor (zeta ~ 0.0165) reproduces the whole column, which shows that
    the disagreement is the damping ratio alone (documented in docs/conventions.md §7 and the
    README).
    """
    mf = geardyn.mesh_fourier(baseline, harmonics=3)
    a, b = mf.damping
    assert a[0] == pytest.approx(313.8, rel=2e-3)  # zeta = 0.01: far from 518.2
    assert not _close(a[0], 518.2)
    zeta_table = 0.01 * 518.2 / a[0]
    assert zeta_table == pytest.approx(0.0165, abs=2e-4)
    scaled = geardyn.mesh_fourier(baseline.replace(damping_ratio=zeta_table), harmonics=3)
    sa, sb = scaled.damping
    for i, (pa, pb) in enumerate(TABLE2["damping"]):
        assert _close(sa[i], pa), (i, sa[i], pa)
        if i:
            assert _close(sb[i], pb), (i, sb[i], pb)


def test_table2_damping_ratio_max_min(baseline):
    """c_max/c_min = sqrt(k_max/k_min) = sqrt(1.667) = 1.29 (docs/conventions.md §4: eq. 9 read
    pointwise)."""
    cyc = geardyn.mesh_cycle(baseline)
    c = cyc.damping(np.linspace(0, cyc.t_c, 1000, endpoint=False))
    assert c.max() / c.min() == pytest.approx(np.sqrt(1.667), rel=1e-12)


def test_natural_frequency(baseline):
    """sqrt(k_mean/m_e)/2pi = 5.6 kHz +/- 1 % (section 5.2; Omega_p ~ 13 400 rpm in 7.2)."""
    assert baseline.natural_frequency_hz == pytest.approx(5600.0, rel=0.01)
    # section 7.2: the natural frequency is reached at a pinion speed of about 13 400 rpm
    rpm = baseline.speed_for_mesh_frequency(baseline.natural_frequency_hz)
    assert rpm == pytest.approx(13400, rel=0.01)


def test_mean_stiffness_eq21(baseline):
    """k_mean = k_max (Gamma - 1) + k_min (2 - Gamma) (eq. 21)."""
    k_max, k_min = 7.2e8, 7.2e8 / 1.667
    expected = k_max * (1.433 - 1) + k_min * (2 - 1.433)
    assert baseline.mean_stiffness == pytest.approx(expected, rel=1e-14)


def test_table1_instants(baseline):
    """t_a, t_b, t_c of Table 1 at 1500 rpm, to 1 us."""
    cyc = geardyn.mesh_cycle(baseline)
    assert abs(cyc.t_a - 0.693e-3) < 1e-6
    assert abs(cyc.t_b - 1.148e-3) < 1e-6
    assert abs(cyc.t_c - 1.600e-3) < 1e-6


def test_table1_geometry(baseline):
    """Centre distance 88.9 mm, module 3.175 mm (docs/conventions.md §7), m_e ~ 0.450 kg."""
    assert baseline.centre_distance == pytest.approx(0.0889)
    assert baseline.module == pytest.approx(3.175e-3, rel=1e-12)
    assert baseline.equivalent_mass == pytest.approx(0.450, rel=0.005)
    assert baseline.inertia_gear / baseline.inertia_pinion == pytest.approx((31 / 25) ** 4)


def test_mean_friction_term_from_eq14a(baseline):
    """The mean friction term by the paper's own eqs. 14a and 15 (D_1..D_5), written out here.

    D_1: two pairs in contact on opposite sides of the pitch point; D_2, D_3: single pair
    before the pitch point at t_a and t_b; D_4 = -D_3, D_5: after the pitch point at t_b, t_c.
    The roll angle alpha gives xi_p = R_p alpha, and L_c - R_p alpha = xi_g.
    """
    p = baseline
    jp, jg, rp, rg = p.inertia_pinion, p.inertia_gear, p.base_radius_pinion, p.base_radius_gear
    jb = jg * rp**2 + jp * rg**2
    mu0, n = 0.1, p.torque / rp
    lc = (rp + rg) * np.tan(np.radians(25.0))
    tc = 60 / (1500 * 25)  # mesh period at 1500 rpm
    ta, tb = (1.433 - 1) * tc, 0.7175 * tc
    pb = 2 * np.pi * rp / 25
    xi_a = rp * np.tan(np.radians(25.0)) - 0.7175 * pb  # start of contact
    speed = pb / tc  # contact point speed along the line of action

    def alpha(t):
        return (xi_a + speed * t) / rp

    def d(al):
        return mu0 * n / jb * (jg * rp**2 * al + jp * rg * (lc - rp * al))

    d1 = (jp * rg - jg * rp) * mu0 * n * (2 * np.pi / 25) * rp / (2 * jb)
    d2, d3 = d(alpha(ta)), d(alpha(tb))
    d4, d5 = -d3, -d(alpha(tc))
    af0 = (d1 * ta + (d2 + d3) * (tb - ta) / 2 + (d4 + d5) * (tc - tb) / 2) / tc
    mf = geardyn.mesh_fourier(p, harmonics=0)
    assert mf.friction[0][0] == pytest.approx(af0, rel=1e-9)
    assert af0 == pytest.approx(-12.9, abs=0.05)
    # and D_1 is the friction term during double contact
    cyc = geardyn.mesh_cycle(p)
    f = cyc.friction_term(np.array([0.1, 0.5]) * ta)
    np.testing.assert_allclose(f, d1, rtol=1e-12)
