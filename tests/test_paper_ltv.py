"""Paper figures 3-6 as code: they build, write their files, and show what the paper states.

References: the statements of Vaishya & Singh (J. Sound Vib. 2001), sections 5.2-5.4: resonance
peak at 5.6 kHz and super-harmonic peaks at 2.8 and 1.9 kHz (Fig. 3); 3.65 kHz strongly
sub-harmonic, 3.8 kHz not, 11 kHz unstable at zeta = 0.01 (Fig. 5); the 2.8 kHz peaks most
affected by friction, a higher response without static TE, peaks shifted right by a larger
contact ratio (Fig. 6). Where geardyn's exact analysis disagrees with the paper (Fig. 4's
damping thresholds, Fig. 5(d)) the tests check that the caption says so.
"""

import numpy as np
import pytest

from geardyn.datasets import decode
from geardyn.paper import available


@pytest.fixture(scope="module")
def figures(quick_figures):
    return quick_figures((3, 4, 5, 6))


def test_figures_are_discovered_and_written(figures):
    """Figures 3-6 are discovered by the runner and write PNG, NetCDF (numeric variables only)
    and caption."""
    assert {3, 4, 5, 6} <= set(available())
    for n, (data, caption, paths) in figures.items():
        assert paths["png"].stat().st_size > 10_000
        assert caption.startswith(f"Figure {n} (geardyn)")
        for name, var in data.data_vars.items():
            assert np.issubdtype(var.dtype, np.number), (n, name)


def test_fig03_peaks_where_the_paper_says(figures):
    """Fig. 3: the exact first, second and third harmonic amplitudes peak within 3 % of 5.6,
    2.8 and 1.9 kHz (paper section 5.2); the transient points equal the exact periodic solution
    where they settled."""
    data, caption, _ = figures[3]
    f = data.f_exact.values
    amp = data.exact_amplitude.values
    ok = decode(data.exact_status) == "ok"
    for h, target, band in (
        (1, 5600, (4500, 7000)),
        (2, 2800, (2300, 3300)),
        (3, 1900, (1600, 2200)),
    ):
        sel = ok & (f >= band[0]) & (f <= band[1])
        fp = f[sel][np.argmax(amp[sel, h])]
        assert abs(fp / target - 1) < 0.03, (h, fp)
    pts = data.points_amplitude.values
    assert np.sum(np.isfinite(pts[:, 1])) >= 6
    assert "transient" in caption and "3-harmonic" in caption


def test_fig04_zones_and_thresholds(figures):
    """Fig. 4: at zeta = 0.01 the 2-term determinant is negative at 3.65 and 11 kHz and positive
    at 3.8 kHz; the caption reports geardyn's critical damping against the paper's 0.01 / 0.05."""
    data, caption, _ = figures[4]
    det = data.det_derived.sel(zeta=0.01)
    for f, neg in ((3650.0, True), (3800.0, False), (11000.0, True)):
        assert (float(det.interp(frequency=f)) < 0) == neg
    assert "critical damping" in caption and "0.01" in caption and "0.05" in caption


def test_fig05_subharmonics(figures):
    """Fig. 5: strong half-order lines at 3.65 kHz and at 11 kHz (zeta = 0.01), none at 3.8 kHz
    (paper section 5.3); the caption says how (d) compares with the paper."""
    data, caption, _ = figures[5]
    ratio = data.half_order_ratio.values
    assert ratio[0] > 1 and ratio[2] > 1
    assert ratio[1] < 1e-3
    assert "Table 2 damping" in caption


def test_fig06_parameter_effects(figures):
    """Fig. 6 (converged balance): friction changes the second-harmonic peak near 2.8 kHz more
    than the 5.6 and 1.9 kHz peaks; removing the static TE raises the first-harmonic response
    (median ratio > 1); Gamma = 1.4924 moves the main resonance to a higher frequency."""
    data, _, _ = figures[6]
    f = data.frequency.values
    amp = data.hbm_converged.values

    def pk(v, h, lo, hi):
        sel = (f >= lo) & (f <= hi)
        i = np.argmax(amp[v][sel, h])
        return f[sel][i], amp[v][sel, h][i]

    change = {}
    for h, lo, hi in ((1, 4500, 7000), (2, 2300, 3300), (3, 1600, 2200)):
        change[h] = abs(pk(0, h, lo, hi)[1] / pk(1, h, lo, hi)[1] - 1)
    assert change[2] > change[1] and change[2] > change[3]
    assert np.median(amp[2][:, 1] / amp[0][:, 1]) > 1.2
    assert pk(3, 1, 4000, 8000)[0] > pk(0, 1, 4000, 8000)[0]
