"""Paper figures 7-9 and 11-14 (NLTV, section 6-7 of Vaishya & Singh 2001) as code.

Each figure builds in quick mode, writes PNG + NetCDF (numeric variables) + caption, and its
data shows what the paper states: (7) vibration makes V_s cross zero repeatedly, for both
pairs; (8) the NLTV non-linearity damps the pitch-point excitation locally; (9) friction alone
is a minor excitation; (11/12) LTV and NLTV nearly equal away from resonance and the three
rigid-body treatments agree; (13/14) LTV diverges at a saddle-node point where NLTV stays
bounded, with similar spectral ratios.
"""

import numpy as np
import pytest

from geardyn.datasets import decode
from geardyn.paper import available

NUMBERS = (7, 8, 9, 11, 12, 13, 14)


@pytest.fixture(scope="module")
def figures(quick_figures):
    return quick_figures(NUMBERS)


def test_figures_are_discovered_and_written(figures):
    """The runner finds figures 7-9, 11-14; each writes a PNG, numeric NetCDF data and a
    caption that starts with the figure number."""
    assert set(NUMBERS) <= set(available())
    for n, (data, caption, paths) in figures.items():
        assert paths["png"].stat().st_size > 10_000
        assert caption.startswith(f"Figure {n} (geardyn)")
        for name, var in data.data_vars.items():
            assert np.issubdtype(var.dtype, np.number), (n, name)


def test_fig07_vibration_makes_vs_cross_zero(figures):
    """Fig. 7 (section 6.1): kinematic V_s crosses zero once, for one pair only; along the
    LTV response both pairs cross several times; the NLTV response vibrates less."""
    d, caption, _ = figures[7]
    assert list(d.crossings_kinematic.values) == [0, 1]
    assert np.all(d.crossings_ltv.values >= 2)
    assert d.p2p_nltv < d.p2p_ltv
    assert d.stick_time_last_cycle > 0
    assert "operating point" in caption


def test_fig08_nonlinearity_acts_locally_at_the_pitch_point(figures):
    """Fig. 8 (section 6.3): the friction-induced ringing after the pitch point is much
    weaker in the NLTV model, and before the pitch point NLTV and LTV are nearly equal."""
    d, caption, _ = figures[8]
    assert d.pitch_velocity_nltv < 0.5 * d.pitch_velocity_ltv
    assert d.max_difference_elsewhere < 1e-2 * d.p2p_ltv_mu01
    assert "Coulomb" in caption and "pseudo-Coulomb" in caption


def test_fig09_friction_alone_is_a_minor_excitation(figures):
    """Fig. 9 (section 6.3): with static TE and stiffness variation removed, the NLTV
    response to friction alone is a small fraction of the full response."""
    d, _, _ = figures[9]
    assert d.p2p_friction < 0.3 * d.p2p_all
    assert decode(d.status_all) == "ok" == decode(d.status_friction)


def test_fig11_12_ltv_and_nltv_nearly_equal(figures):
    """Figs. 11/12 (section 7.1): LTV and NLTV peak-to-peak within 2.5 % (geardyn: 1.9 %, see
    docs/nltv.md) and the three rigid-body treatments within 1 %."""
    d, caption, _ = figures[12]
    assert abs(float(d.p2p_ltv / d.p2p_nltv) - 1) < 0.025
    assert abs(float(d.p2p_steady_ltv / d.p2p_steady_nltv_project) - 1) < 0.025
    for rb in ("filter", "ground"):
        assert abs(float(d[f"p2p_steady_nltv_{rb}"] / d.p2p_steady_nltv_project) - 1) < 0.01
    d11, caption11, _ = figures[11]
    assert decode(d11.status_ltv) == "ok"
    assert "resonance" in caption11


def test_fig13_14_friction_stabilises_saddle_node_point(figures):
    """Figs. 13/14 (section 7.1): at the saddle-node point (exact Floquet radius > 1) the LTV
    run diverges and the NLTV run is bounded and periodic, with similar spectral ratios; the
    caption explains the choice of Gamma against the paper's 1.473."""
    d13, c13, _ = figures[13]
    d14, c14, _ = figures[14]
    assert float(d13.spectral_radius) > 1.0
    assert decode(d13.status_ltv) == "diverged"
    assert decode(d14.status_nltv) == "ok"
    assert float(d14.line_ratio_correlation) > 0.9
    assert "1.473" in c13


@pytest.mark.parametrize("number", [15, 16])
def test_maps_show_unbounded_ltv_points_as_a_category(number, monkeypatch):
    """Figures 15/16 where the LTV run diverged and the NLTV run ended 'ok': L_delta (and
    gamma) is +inf, drawn as a category with a legend entry, never as a colour of the
    scale, and the caption counts those points apart from the finite values. The quick
    grid has no such point, so two are made so (statuses and values as a sweep gives)."""
    import importlib

    mod = importlib.import_module(f"geardyn.paper.fig{number}")
    real = mod.sweep

    def with_unbounded_points(*args, **kwargs):
        ds = real(*args, **kwargs)
        if "L_delta" in ds:
            ok = np.argwhere((ds.status_ltv.values == "ok") & (ds.status_nltv.values == "ok"))
            for i, j in ok[:2]:
                ds.status_ltv[i, j], ds.p2p_ltv[i, j], ds.L_delta[i, j] = "diverged", np.nan, np.inf
        return ds

    monkeypatch.setattr(mod, "sweep", with_unbounded_points)
    out = mod.build(quick=True)
    ax = out.figure.axes[0 if number == 15 else 1]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    name = "L_delta" if number == 15 else "gamma"
    assert f"{name} = +inf: LTV diverged, NLTV bounded" in legend
    for mesh in ax.collections[:1]:  # the colour scale spans the finite values only
        assert np.isfinite(mesh.norm.vmax)
    if number == 15:
        assert "Measured: 2 points have L_delta = +inf; the 176 finite values" in out.caption
    else:
        assert "gamma is +inf (grey, 2 points" in out.caption
    assert np.isinf(out.data.L_delta.values).sum() == 2


def test_figure_15_legend_names_only_the_categories_on_the_map():
    """No legend entry for a category that no cell has; blanked cells (no L_delta) are
    grey with an entry of their own, apart from the near-white colours of 0 dB."""
    from geardyn.paper import fig15

    out = fig15.build(quick=True)
    ld = out.data.L_delta.values
    legend = [t.get_text() for t in out.figure.axes[0].get_legend().get_texts()]
    assert ("L_delta = +inf: LTV diverged, NLTV bounded" in legend) == bool(np.isinf(ld).any())
    has_blank = "no L_delta: NLTV not 'ok', or LTV neither 'ok' nor diverged" in legend
    assert has_blank == bool(np.isnan(ld).any())
