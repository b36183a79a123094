"""Sub-harmonic instability: det K_u (paper eqs. 19-20) against exact Floquet zones.

References: the exact monodromy of geardyn.floquet (tested against Meissner's closed form in
test_floquet.py); the Galerkin projection of the homogeneous operator on half-order
harmonics by trapezoidal quadrature over two mesh periods (exact for trigonometric
polynomials; Davis & Rabinowitz, *Methods of Numerical Integration*, 1984, section 2.9); the
paper's statements of section 5.3 (3.65 kHz strongly sub-harmonic, 3.8 kHz not, 11 kHz
unstable at zeta = 0.01) and its printed eq. (20). Floquet theory: a period-doubling boundary
is where a multiplier passes -1, i.e. where a 2T-periodic solution made of half-order
harmonics exists (Richards 1983, ch. 4), so the infinite half-order Hill determinant vanishes
there and its truncations converge to it.
"""

import numpy as np
import pytest

import geardyn
from geardyn._hb import hill as _hill
from geardyn._hb.subharmonic import _printed_ku, subharmonic_matrix_parts

GRID = np.linspace(1000.0, 14000.0, 2601)


def _floquet_pd(pair):
    return [
        z for z in geardyn.floquet_zones(pair, mesh_freq_hz=GRID) if z.kind == "period_doubling"
    ]


def _near(zones, centre):
    """The zone (lo, hi) whose centre is nearest to ``centre`` (Hz)."""
    zones = [(z.lo, z.hi) if hasattr(z, "lo") else tuple(z) for z in zones]
    return min(zones, key=lambda z: abs(0.5 * (z[0] + z[1]) - centre))


def test_ku_equals_quadrature_projection():
    """The derived K_u (complex Hill matrix on orders 1/2, 3/2, 5/2) equals the projection of
    m w^2 d2/dth2 + w c d/dth + k on cos/sin of the half orders by trapezoidal quadrature over
    [0, 4 pi] (random k, c with P = 3), to 1e-12."""
    rng = np.random.default_rng(11)
    ka, kb, ca, cb = (rng.normal(size=4) for _ in range(4))
    kb[0] = cb[0] = 0.0
    m, w = 0.6, 2.3
    th = np.linspace(0.0, 4 * np.pi, 8192, endpoint=False)

    def series(a, b):
        return a[0] + sum(a[q] * np.cos(q * th) + b[q] * np.sin(q * th) for q in range(1, 4))

    k, c = series(ka, kb), series(ca, cb)
    for orders in ([0.5, 1.5], [0.5, 1.5, 2.5]):
        basis = [(np.cos(o * th), -o * np.sin(o * th), -(o**2) * np.cos(o * th)) for o in orders]
        basis += [(np.sin(o * th), o * np.cos(o * th), -(o**2) * np.sin(o * th)) for o in orders]
        ref = np.empty((len(basis), len(basis)))
        for j, (f, df, ddf) in enumerate(basis):
            lf = m * w**2 * ddf + w * c * df + k * f
            for i, (g, _, _) in enumerate(basis):
                ref[i, j] = np.mean(lf * g) / np.mean(g * g)
        a_k, a_c, a_m = _hill.complex_parts(orders, (ka, kb), (ca, cb), m, 3)
        assert np.max(np.abs(a_k + w * a_c + w**2 * a_m - ref)) < 1e-12


def test_printed_eq20_discrepancies(baseline):
    """Eq. (20) as printed equals the derivation when undamped, and with damping differs in
    exactly five entries, all in its upper-right block or the (cos 1.5, c1) entry: the cosine
    balances against the sine unknowns repeat the transpose of the lower-left block."""
    w = np.array([2 * np.pi * 3700.0])
    for zeta, expect in ((0.0, set()), (0.02, {(0, 2), (0, 3), (1, 0), (1, 2), (1, 3)})):
        pair = baseline.replace(damping_ratio=zeta)
        a_k, a_c, a_m = subharmonic_matrix_parts(pair, 2, 3)
        derived = a_k + w[0] * a_c + w[0] ** 2 * a_m
        printed = _printed_ku(geardyn.mesh_fourier(pair, harmonics=3), pair.equivalent_mass, w)[0]
        scale = np.max(np.abs(derived))
        diff = {
            (i, j)
            for i in range(4)
            for j in range(4)
            if abs(derived[i, j] - printed[i, j]) > 1e-12 * scale
        }
        assert diff == expect


def test_zones_agree_with_floquet_within_2_percent(baseline):
    """Acceptance: for zeta = 0.01 the period-doubling zones near 2 f_n/3 and 2 f_n from the
    paper's 2-term det(K_u) and from the exact Floquet multipliers agree within 2 % in
    frequency at both boundaries (measured: 0.7 % and 0.9 % at 2 f_n/3, 0.02 % at 2 f_n)."""
    fn = baseline.natural_frequency_hz
    flo = _floquet_pd(baseline)
    det = geardyn.subharmonic_determinant(baseline, mesh_freq_hz=GRID, terms=2).zones()
    for centre in (2 * fn / 3, 2 * fn):
        zf = _near(flo, centre)
        zd = _near(det, centre)
        assert abs(0.5 * (zf[0] + zf[1]) / centre - 1) < 0.05
        np.testing.assert_allclose(zd, zf, rtol=0.02)


def test_more_terms_converge_to_floquet(baseline):
    """With 6 half-order terms every zone of the scan above 1.5 kHz (near 2 f_n/j, j = 1, 3, 5,
    7) is found and its boundaries agree with Floquet within 0.2 %; the 2-term determinant
    misses the zones near 2 f_n/5 and 2 f_n/7 (it has no 2.5 or 3.5 order)."""
    flo = [z for z in _floquet_pd(baseline) if z.lo > 1500.0]
    assert len(flo) == 4
    d6 = geardyn.subharmonic_determinant(baseline, mesh_freq_hz=GRID, terms=6).zones()
    d6 = [z for z in d6 if z[0] > 1500.0]
    assert len(d6) == 4
    for zf in flo:
        np.testing.assert_allclose(_near(d6, zf.centre), (zf.lo, zf.hi), rtol=2e-3)
    d2 = geardyn.subharmonic_determinant(baseline, mesh_freq_hz=GRID, terms=2).zones()
    assert len(d2) == 2


def test_section_5_3_observations(baseline):
    """Paper section 5.3: at zeta = 0.01, 3.65 kHz is strongly sub-harmonic (inside a
    period-doubling zone), 3.8 kHz is not, 11 kHz is unstable; both the exact Floquet analysis
    and det(K_u) say so (det < 0 inside a zone)."""
    det = geardyn.subharmonic_determinant(baseline, mesh_freq_hz=[3650.0, 3800.0, 11000.0])
    assert list(det.determinant < 0) == [True, False, True]
    kinds = [geardyn.floquet(baseline.replace(speed_rpm=baseline.speed_for_mesh_frequency(f))).kind
             for f in (3650.0, 3800.0, 11000.0)]  # fmt: skip
    assert kinds == ["period_doubling", "stable", "period_doubling"]


def test_damping_closes_the_zones(baseline):
    """The exact zone near 2 f_n/3 closes between zeta = 0.02 and 0.05 and the zone near 2 f_n
    between 0.05 and 0.1; the derived 2-term determinant follows (no negative values left
    where Floquet finds none)."""
    fn = baseline.natural_frequency_hz
    for zeta, n_expected in ((0.02, 2), (0.05, 1), (0.1, 0)):
        pair = baseline.replace(damping_ratio=zeta)
        flo = [z for z in _floquet_pd(pair) if z.lo > 3000.0]
        det = geardyn.subharmonic_determinant(pair, mesh_freq_hz=GRID).zones()
        assert len(flo) == n_expected == len(det), zeta
        if n_expected == 1:
            assert abs(flo[0].centre / (2 * fn) - 1) < 0.05


def test_determinant_normalisation(baseline):
    """The normalised determinant has the sign of the raw one (units (N/m)^4, ~1e35 here) and
    is O(1): near 1 far below the zones, where K_u is nearly diagonal with entries close to
    the normalising k_0 + m nu^2 w^2."""
    d = geardyn.subharmonic_determinant(baseline, mesh_freq_hz=GRID)
    low = geardyn.subharmonic_determinant(baseline, mesh_freq_hz=[50.0])
    assert np.all(np.sign(d.raw) == np.sign(d.determinant))
    assert np.max(np.abs(d.determinant)) < 10
    assert np.min(np.abs(d.raw)) > 1e25
    assert 0.5 < low.determinant[0] < 1.5
    np.testing.assert_allclose(d.value(GRID[:5]), d.determinant[:5], rtol=1e-14)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mesh_freq_hz": [-1.0]}, "subharmonic_determinant(mesh_freq_hz)"),
        ({"mesh_freq_hz": [np.inf]}, "subharmonic_determinant(mesh_freq_hz)"),
        ({"mesh_freq_hz": [1e3], "terms": 0}, "subharmonic_determinant(terms)"),
        (
            {"mesh_freq_hz": [1e3], "parameter_harmonics": -2},
            "subharmonic_determinant(parameter_harmonics)",
        ),
        ({"mesh_freq_hz": [1e3], "form": "printed", "terms": 3}, "subharmonic_determinant(form)"),
        ({"mesh_freq_hz": [1e3], "form": "print"}, "subharmonic_determinant(form)"),
        ({"mesh_freq_hz": [1e3], "term": 2}, "subharmonic_determinant(term=...)"),
    ],
)
def test_bad_arguments(baseline, kwargs, field):
    """Bad values and unknown keywords raise ParameterError naming the argument."""
    with pytest.raises(geardyn.ParameterError) as exc:
        geardyn.subharmonic_determinant(baseline, **kwargs)
    assert exc.value.field == field


def test_floquet_zones_match_pointwise_floquet(baseline):
    """floquet_zones boundaries are where floquet() changes kind: just inside a zone the kind is
    that of the zone, just outside it is stable."""
    for z in geardyn.floquet_zones(baseline, mesh_freq_hz=np.linspace(3000, 12500, 400)):
        for f, kind in ((z.lo * (1 + 1e-6), z.kind), (z.lo * (1 - 1e-6), "stable")):
            assert (
                geardyn.floquet(
                    baseline.replace(speed_rpm=baseline.speed_for_mesh_frequency(f))
                ).kind
                == kind
            )


def test_floquet_zones_finds_zones_narrower_than_the_grid(baseline):
    """At zeta = 0.002 the high-order period-doubling zones near 1-1.6 kHz are 14-36 Hz
    wide. A 100 Hz grid steps over them; the dip of p(-1) = 1 + tr M + det M that each one
    leaves on the grid is minimised between grid points, so the coarse grid finds the same
    zones, to 1e-6 Hz, as a 0.1 Hz grid (on which every zone spans over 100 grid points and
    shows as sign changes), and floquet() at each zone's centre agrees on its kind."""
    pair = baseline.replace(damping_ratio=0.002)
    fine = geardyn.floquet_zones(pair, mesh_freq_hz=np.linspace(1e3, 14e3, 130001))
    coarse = geardyn.floquet_zones(pair, mesh_freq_hz=np.linspace(1e3, 14e3, 131))
    narrow = [z for z in fine if z.hi - z.lo < 100.0]
    assert len(narrow) >= 3  # the case really has zones narrower than the coarse grid
    assert [z.kind for z in coarse] == [z.kind for z in fine]
    for a, b in zip(coarse, fine, strict=True):
        assert abs(a.lo - b.lo) < 1e-6 and abs(a.hi - b.hi) < 1e-6
        f = 0.5 * (a.lo + a.hi)
        point = pair.replace(speed_rpm=pair.speed_for_mesh_frequency(f))
        assert geardyn.floquet(point).kind == a.kind
