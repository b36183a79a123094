"""Harmonic balance (paper section 5.2, eqs. 10-18).

References: the exact periodic solution of geardyn.periodic_response (segment-wise closed
form, itself tested against textbook closed forms in test_floquet.py); a Galerkin projection
computed here by trapezoidal quadrature, which is exact for trigonometric polynomials
(P. J. Davis & P. Rabinowitz, *Methods of Numerical Integration*, 2nd ed., 1984, section 2.9);
the base-excitation response (S. S. Rao, *Mechanical Vibrations*, 5th ed., 2011, eq. 3.68);
the printed first row of the paper's eq. (16), eqs. (17)-(18), and the Fourier coefficients
of its Table 2 (Vaishya & Singh, J. Sound Vib. 2001).
"""

import numpy as np
import pytest

import geardyn
from geardyn import friction as fr
from geardyn import stiffness as stf
from geardyn._hb import hill as _hill
from geardyn._hb.hbm import _friction_series_factory, balance_parts
from geardyn.paper.table2 import PRINTED as TABLE2
from geardyn.paper.table2 import SCALE as TABLE2_SCALE

UM = 1e-6
PEAKS = np.array([1900.0, 2800.0, 5600.0, 8000.0])


def exact_amplitudes(pair, freqs, n=4):
    """Mean and harmonics 1..n-1 of the exact periodic response at each mesh frequency, m."""
    at = [pair.replace(speed_rpm=pair.speed_for_mesh_frequency(f)) for f in freqs]
    return np.array([geardyn.periodic_response(p).amplitudes[:n] for p in at])


def test_hill_h25_converges_to_exact(baseline):
    """Acceptance: with H = 25 harmonics (P = 50) the mean and the first three harmonic
    amplitudes of delta are within 0.1 % of the exact periodic solution at 1.9, 2.8, 5.6 and
    8 kHz for the baseline (Coulomb, zeta = 0.01); the error falls as H grows (3 -> 10 -> 25)."""
    ref = exact_amplitudes(baseline, PEAKS)
    errs = {}
    for h in (3, 10, 25):
        hb = geardyn.harmonic_balance(baseline, mesh_freq_hz=PEAKS, harmonics=h)
        assert hb.amplitudes.shape == (4, h + 1)
        assert np.all(hb.status == "ok")
        errs[h] = np.max(np.abs(hb.amplitudes[:, :4] / ref - 1))
    assert errs[25] < 1e-3
    assert errs[25] < errs[10] < errs[3]


def test_paper_method_equals_hill_at_three_harmonics(baseline):
    """The paper's 7x7 system (products of cosines and sines expanded term by term) and the
    complex Hill matrix at H = P = 3 are two independent constructions of the same balance:
    they agree to 1e-12, matrices and solutions."""
    f = np.linspace(500.0, 12000.0, 57)
    pa = geardyn.harmonic_balance(baseline, mesh_freq_hz=f, method="paper")
    hi = geardyn.harmonic_balance(baseline, mesh_freq_hz=f, harmonics=3, parameter_harmonics=3)
    scale = np.max(np.abs(hi.cos))
    assert np.max(np.abs(pa.cos - hi.cos)) < 1e-12 * scale
    assert np.max(np.abs(pa.sin - hi.sin)) < 1e-12 * scale
    for parts in (balance_parts(baseline, 3, 3, "paper"), balance_parts(baseline, 3, 3, "hill")):
        assert parts[0].shape == (7, 7)
    a = balance_parts(baseline, 3, 3, "paper")[:3]
    b = balance_parts(baseline, 3, 3, "hill")[:3]
    for x, y in zip(a, b, strict=True):
        assert np.max(np.abs(x - y)) <= 1e-12 * np.max(np.abs(y))


@pytest.mark.parametrize("orders", [[0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]])
def test_galerkin_matrix_equals_quadrature_projection(orders):
    """A_K + w A_C + w^2 A_M equals the projection <phi_i, L phi_j> / <phi_i, phi_i> of
    L = m w^2 d2/dth2 + w c(th) d/dth + k(th), computed by trapezoidal quadrature on 4096
    points (exact for these trigonometric polynomials), for random k, c with P = 3; both the
    complex and the trigonometric constructions."""
    rng = np.random.default_rng(7)
    ka, kb, ca, cb = (rng.normal(size=4) for _ in range(4))
    kb[0] = cb[0] = 0.0
    m, w = 0.8, 1.7
    th = np.linspace(0.0, 2 * np.pi, 4096, endpoint=False)

    def series(a, b):
        return a[0] + sum(a[q] * np.cos(q * th) + b[q] * np.sin(q * th) for q in range(1, 4))

    k, c = series(ka, kb), series(ca, cb)
    pos = [o for o in orders if o > 0]
    basis = [(np.ones_like(th), 0 * th, 0 * th)]
    basis += [(np.cos(o * th), -o * np.sin(o * th), -(o**2) * np.cos(o * th)) for o in pos]
    basis += [(np.sin(o * th), o * np.cos(o * th), -(o**2) * np.sin(o * th)) for o in pos]
    ref = np.empty((len(basis), len(basis)))
    for j, (f, df, ddf) in enumerate(basis):
        lf = m * w**2 * ddf + w * c * df + k * f
        for i, (g, _, _) in enumerate(basis):
            ref[i, j] = np.mean(lf * g) / np.mean(g * g)
    for build in (_hill.complex_parts, _hill.trig_parts):
        a_k, a_c, a_m = build(orders, (ka, kb), (ca, cb), m, 3)
        assert np.max(np.abs(a_k + w * a_c + w**2 * a_m - ref)) < 1e-12


def _table2():
    """Table 2 of the paper as printed (geardyn.paper.table2, with the minus sign of a_k2 the
    print lost restored), in SI: ((a, b) of k in N/m, of c in N s/m, of eps in m, of f in N)."""
    out = []
    for q in ("stiffness", "damping", "static_te", "friction"):
        ab = np.array(TABLE2[q]) / TABLE2_SCALE[q]
        out.append((ab[:, 0], ab[:, 1]))
    return tuple(out)


def test_first_row_of_eq16_as_printed():
    """Eq. (18) prints the first row of K_h as [k0, (-w b_c1 + a_k1)/2, -w b_c2 + a_k2/2,
    (-3 w b_c3 + a_k3)/2, (b_k1 + w a_c1)/2, w a_c2 + b_k2/2, (b_k3 + 3 w a_c3)/2]. With the
    harmonics of Table 2 and m_e of the baseline, the general Hill matrix at H = P = 3 has
    exactly that first row."""
    (ak, bk), (ac, bc), _, _ = _table2()
    m = geardyn.GearPair.vaishya_singh_2001().equivalent_mass
    orders = np.arange(4.0)
    a_k, a_c, a_m = _hill.complex_parts(orders, (ak, bk), (ac, bc), m, 3)
    for w in (2 * np.pi * 1900.0, 2 * np.pi * 5600.0):
        row = (a_k + w * a_c + w**2 * a_m)[0]
        printed = [
            ak[0],
            (-w * bc[1] + ak[1]) / 2,
            -w * bc[2] + ak[2] / 2,
            (-3 * w * bc[3] + ak[3]) / 2,
            (bk[1] + w * ac[1]) / 2,
            w * ac[2] + bk[2] / 2,
            (bk[3] + 3 * w * ac[3]) / 2,
        ]
        np.testing.assert_allclose(row, printed, rtol=1e-13)


def test_first_row_forcing_eq17():
    """The mean balance of the forcing, derived from <k eps> + <c eps'>:
    F_1 = N + a_f0 + k0 e0 + sum_i (a_ki a_ei + b_ki b_ei)/2 + i w (a_ci b_ei - b_ci a_ei)/2.
    geardyn's right-hand side equals it with Table 2's harmonics. The print of eq. (17) in
    geardyn's copy differs by exactly b_k2 b_e2/2 + a_k3 a_e3/2 + w a_c1 b_e1 - w b_c1 a_e1/2
    (terms set outside the 1/2 or with a wrong factor), which this test pins down."""
    (ak, bk), (ac, bc), (ae, be), (af, _) = _table2()
    m = geardyn.GearPair.vaishya_singh_2001().equivalent_mass
    load = 6283.2
    orders = np.arange(4.0)
    a_k, a_c, _ = _hill.complex_parts(orders, (ak, bk), (ac, bc), m, 3)
    eps = _hill.real_vector(orders, ae, be)
    w = 2 * np.pi * 2800.0
    ours = load + af[0] + (a_k @ eps + w * (a_c @ eps))[0]
    i = np.arange(1, 4)
    derived = load + af[0] + ak[0] * ae[0]
    derived += np.sum(ak[i] * ae[i] + bk[i] * be[i]) / 2
    derived += np.sum(i * w * (ac[i] * be[i] - bc[i] * ae[i])) / 2
    np.testing.assert_allclose(ours, derived, rtol=1e-13)
    printed = (
        (
            bk[1] * be[1]
            + bk[3] * be[3]
            + ak[1] * ae[1]
            - 3 * w * bc[3] * ae[3]
            + ak[2] * ae[2]
            + 3 * w * ac[3] * be[3]
            + 3 * w * ac[1] * be[1]
        )
        / 2
        + load
        + bk[2] * be[2]
        + af[0]
        + w * ac[2] * be[2]
        + ak[0] * ae[0]
        + ak[3] * ae[3]
        - w * bc[2] * ae[2]
        - w * bc[1] * ae[1]
    )
    diff = bk[2] * be[2] / 2 + ak[3] * ae[3] / 2 + w * ac[1] * be[1] - w * bc[1] * ae[1] / 2
    np.testing.assert_allclose(printed - derived, diff, rtol=1e-9)


def test_constant_stiffness_hbm_is_exact(baseline):
    """k_ratio = 1, no friction: the balance is exact for any H >= the TE harmonics, and equals
    the base-excitation response of Rao (2011, eq. 3.68) at every frequency."""
    k, zeta = 5.4e8, 0.02
    te = geardyn.StaticTE(a=(0.3 * UM, 0.1 * UM), b=(0.9 * UM, 0.0))
    pair = baseline.replace(
        stiffness=stf.Rectangular(k_max=k, k_ratio=1.0),
        friction=fr.NoFriction(),
        static_te=te,
        damping_ratio=zeta,
    )
    f = np.array([700.0, 2650.0, 5480.0, 9100.0])
    hb = geardyn.harmonic_balance(pair, mesh_freq_hz=f, harmonics=4)
    m = pair.equivalent_mass
    c = 2 * zeta * np.sqrt(k * m)
    for j in (1, 2):
        w = 2 * np.pi * j * f
        y = np.hypot(te.a[j - 1], te.b[j - 1])
        x = y * np.sqrt((k**2 + (c * w) ** 2) / ((k - m * w**2) ** 2 + (c * w) ** 2))
        np.testing.assert_allclose(hb.amplitudes[:, j], x, rtol=1e-10)
    np.testing.assert_allclose(hb.amplitudes[:, 0], pair.normal_load / k, rtol=1e-12)
    assert np.max(hb.amplitudes[:, 3:]) < 1e-12 * np.max(hb.amplitudes[:, 1])


def test_speed_dependent_friction(baseline, at):
    """Arctan friction: the per-frequency friction coefficients equal mesh_fourier of the pair
    at that speed (FFT method, 1e-6 of the largest), and the H = 25 balance matches the exact
    (quadrature) periodic solution within 0.1 % on the first three harmonics."""
    pair = baseline.replace(friction=fr.Arctan(mu0=0.1, v0=0.05))
    coeffs = _friction_series_factory(pair, 3)
    f = np.array([1200.0, 2800.0])
    got = coeffs(2 * np.pi * f)
    for i, fi in enumerate(f):
        mf = geardyn.mesh_fourier(at(pair, fi), harmonics=3, method="fft", samples=2**16)
        ref = _hill.real_vector(np.arange(4.0), *mf.friction)
        assert np.max(np.abs(got[i] - ref)) < 1e-6 * np.max(np.abs(ref))
    hb = geardyn.harmonic_balance(pair, mesh_freq_hz=f, harmonics=25)
    assert hb.speed_dependent_friction
    ref = exact_amplitudes(pair, f)
    assert np.max(np.abs(hb.amplitudes[:, 1:4] / ref[:, 1:4] - 1)) < 1e-3


def test_kelley_lemanski_balance_matches_exact(baseline):
    """Kelley-Lemanski friction (load-, speed- and curvature-dependent, with kinks where it is
    clipped): the H = 30 balance with per-frequency FFT friction coefficients and the exact
    quadrature solution agree within 0.2 % on harmonics 1-3 (two independent methods)."""
    pair = baseline.replace(friction=fr.KelleyLemanski(), face_width=0.02)
    f = np.array([1500.0, 4200.0])
    hb = geardyn.harmonic_balance(pair, mesh_freq_hz=f, harmonics=30)
    ref = exact_amplitudes(pair, f)
    assert np.max(np.abs(hb.amplitudes[:, 1:4] / ref[:, 1:4] - 1)) < 2e-3


def test_vectorised_equals_pointwise(baseline):
    """One call over many frequencies equals single-frequency calls (1e-13), in any chunking."""
    f = np.array([800.0, 3300.0, 5600.0, 10200.0, 2100.0])
    a = geardyn.harmonic_balance(baseline, mesh_freq_hz=f, harmonics=8, chunk=2)
    for i, fi in enumerate(f):
        b = geardyn.harmonic_balance(baseline, mesh_freq_hz=[fi], harmonics=8)
        np.testing.assert_allclose(a.cos[i], b.cos[0], rtol=1e-13, atol=1e-22)
        np.testing.assert_allclose(a.sin[i], b.sin[0], rtol=1e-13, atol=1e-22)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mesh_freq_hz": [1000.0, -5.0]}, "harmonic_balance(mesh_freq_hz)"),
        ({"mesh_freq_hz": [1000.0, np.nan]}, "harmonic_balance(mesh_freq_hz)"),
        ({"mesh_freq_hz": [0.0]}, "harmonic_balance(mesh_freq_hz)"),
        ({"mesh_freq_hz": []}, "harmonic_balance(mesh_freq_hz)"),
        ({"mesh_freq_hz": "1 kHz"}, "harmonic_balance(mesh_freq_hz)"),
        ({"mesh_freq_hz": [1e3], "harmonics": 0}, "harmonic_balance(harmonics)"),
        ({"mesh_freq_hz": [1e3], "harmonics": 3.5}, "harmonic_balance(harmonics)"),
        (
            {"mesh_freq_hz": [1e3], "parameter_harmonics": -1},
            "harmonic_balance(parameter_harmonics)",
        ),
        ({"mesh_freq_hz": [1e3], "method": "paper", "harmonics": 5}, "harmonic_balance(harmonics)"),
        ({"mesh_freq_hz": [1e3], "method": "galerkin"}, "harmonic_balance(method)"),
        ({"mesh_freq_hz": [1e3], "harmonic": 5}, "harmonic_balance(harmonic=...)"),
        # sizes whose arrays cannot fit in memory: refused before any work
        ({"mesh_freq_hz": [1e3, 2e3], "harmonics": 10**5}, "harmonic_balance(harmonics)"),
        ({"harmonics": 5}, None),
    ],
)
def test_bad_arguments(baseline, kwargs, field):
    """Bad frequencies (non-positive, non-finite, empty, text), bad harmonic counts, bad
    methods and unknown keywords raise ParameterError naming the argument (a missing
    mesh_freq_hz is a TypeError, as for any required keyword)."""
    if field is None:
        with pytest.raises(TypeError):
            geardyn.harmonic_balance(baseline, **kwargs)
        return
    with pytest.raises(geardyn.ParameterError) as exc:
        geardyn.harmonic_balance(baseline, **kwargs)
    assert exc.value.field == field
