"""Figure 14: NLTV response at the Figure 13 point: friction keeps it bounded."""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..plots import new_figure, spectrum_plot, time_plot
from ._data import TOOTH_PAIR, var
from ._nltv_common import fig13_pair, fig13_runs, line_ratios, trajectory_vars
from ._runner import FigureOutput, FigureSpec

SPEC = FigureSpec(
    number=14,
    title="NLTV response at the saddle-node point: friction stabilises",
    paper_says=(
        "At the operating point of Figure 13 the NLTV model is stable in the long term: (a) time "
        "response, (b) spectrum. The spectral ratios of Figures 13(b) and 14(b) are similar (a "
        "period-doubling instability would change the spectrum completely): under certain "
        "conditions friction at the teeth has a stabilising effect (without backlash)."
    ),
)

WINDOW = 16


def build(quick: bool = False) -> FigureOutput:
    ltv, nltv = fig13_runs(quick)
    pair = fig13_pair()
    fig, axes = new_figure(2, 1, figsize=(7.5, 6.5), layout="constrained")
    time_plot(nltv, ax=axes[0, 0], title="(a) delta(t) from the static deflection")
    spectrum_plot(nltv, cycles=WINDOW, x="order", max_order=12, ax=axes[1, 0],
                  title=f"(b) spectrum over the last {WINDOW} cycles")  # fmt: skip
    fig.suptitle(f"NLTV (rigid body 'project'), Gamma = {pair.contact_ratio:g}, "
                 f"{pair.speed_rpm:g} rpm, zeta = {pair.damping_ratio:g}, Coulomb mu0 = 0.1",
                 fontsize="medium")  # fmt: skip
    complete = ltv.delta.size // ltv.samples_per_cycle
    r_l = line_ratios(ltv, min(WINDOW, complete))
    r_n = line_ratios(nltv, WINDOW)
    corr = float(np.corrcoef(r_l, r_n)[0, 1])
    top_l = np.argsort(r_l)[::-1][:3] + 1
    top_n = np.argsort(r_n)[::-1][:3] + 1
    half = float(nltv.spectrum(cycles=WINDOW).at_orders([0.5])[0] / nltv.spectrum(
        cycles=WINDOW).at_orders([1.0])[0])  # fmt: skip
    static = pair.normal_load / pair.mean_stiffness
    data = xr.Dataset(
        {
            **trajectory_vars(nltv, "nltv", "sample"),
            "line_ratios_nltv": var(
                ("order",), r_n, "1", "mesh-order amplitude / largest of them, NLTV"
            ),
            "line_ratios_ltv": var(
                ("order",), r_l, "1", "mesh-order amplitude / largest of them, LTV (Figure 13)"
            ),
            "line_ratio_correlation": var(
                (), corr, "1", "correlation of the LTV and NLTV line ratios"
            ),
            "p2p_nltv": var((), nltv.peak_to_peak(2), "m", "peak-to-peak DTE (2 cycles), NLTV"),
        },
        coords={
            "order": var("order", np.arange(1, r_n.size + 1), "1", "mesh order"),
            "tooth_pair": TOOTH_PAIR,
        },
        attrs={"pair": pair.to_json()},
    )
    caption = (
        "Figure 14 (geardyn). NLTV model (eq. 22, rigid body 'project', Coulomb mu0 = 0.1 with "
        "events and a Filippov sliding mode) at the operating point of Figure 13, same start, "
        f"DoPri5 until periodic (steady-state test rtol 1e-6): status '{nltv.status}' after "
        f"{nltv.cycles} cycles, peak-to-peak {nltv.peak_to_peak(2) * 1e6:.4g} um "
        f"({nltv.peak_to_peak(2) / static:.1f} times the static deflection; geardyn, like the "
        "paper, has no backlash, so the teeth never separate in the model). The LTV run at the "
        f"same point ended '{ltv.status}' (Figure 13): friction from the instantaneous sliding "
        "velocity stabilises this saddle-node point, as the paper reports. geardyn finds this "
        "only near the edges of the zone (multiplier up to about 1.08); at its centre "
        "(Gamma = 1.46, multiplier 1.20) the NLTV response diverges too. Spectra: the "
        f"normalised line ratios of orders 1-12 of Figures 13(b) and 14(b) correlate with "
        f"r = {corr:.2f}; the three largest lines are at orders {list(map(int, top_l))} (LTV) "
        f"and {list(map(int, top_n))} (NLTV); no half-order line appears "
        f"(ratio at order 1/2: {half:.1e}), unlike a period-doubling instability."
    )
    return FigureOutput(figure=fig, data=data, caption=caption)
