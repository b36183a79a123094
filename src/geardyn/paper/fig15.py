"""Figure 15: L_delta = 20 log10(p2p_LTV / p2p_NLTV) over contact ratio and pinion speed."""

from __future__ import annotations

import numpy as np

from .. import GearPair, sweep
from ..plots import new_figure
from ._maps import STARTS, counts, for_netcdf, time_analyses
from ._runner import FigureOutput, FigureSpec

SPEC = FigureSpec(
    number=15,
    title="Ratio L_delta of the LTV and NLTV peak-to-peak DTE",
    paper_says=(
        "The peak-to-peak DTE of the LTV and NLTV models, computed by numerical integration "
        "over several contact ratios and pinion speeds crossing several instability regimes, "
        "is compared as L_delta = 20 log10(delta_LTV / delta_NLTV): L_delta >= 0 over almost "
        "the whole range (NLTV never larger); very large values mark zones where the LTV "
        "response is unstable while the friction non-linearity keeps the NLTV response "
        "bounded; numerical integration cannot locate every unstable zone with certainty."
    ),
)

GAMMA = (1.3, 1.7)
CYC = 300
RPM = (3000.0, 10000.0)


def build(quick: bool = False) -> FigureOutput:
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    pair = GearPair.vaishya_singh_2001()
    g = np.linspace(*GAMMA, 9 if quick else 41)
    r = np.linspace(*RPM, 21 if quick else 101)
    ds = sweep(
        pair,
        time_analyses(CYC),
        contact_ratio=g,
        speed_rpm=r,
        progress=False,
    )
    ld = ds.L_delta.values
    # +inf where the LTV run diverged and the NLTV run ended 'ok': a category, not a colour
    unbounded = ld == np.inf
    finite = np.where(np.isfinite(ld), ld, np.nan)
    fig, axes = new_figure(1, 1, figsize=(7.5, 5.0), layout="constrained")
    ax = axes[0, 0]
    vmax = max(3.0, float(np.nanmax(finite))) if np.isfinite(finite).any() else 3.0
    mesh = ax.pcolormesh(r, g, finite, cmap="RdBu_r", vmin=-vmax, vmax=vmax, shading="nearest")
    fig.colorbar(mesh, ax=ax, label="L_delta (dB)")
    ax.pcolormesh(r, g, np.where(unbounded, 1.0, np.nan), cmap=ListedColormap(["k"]),
                  shading="nearest")  # fmt: skip
    # no L_delta (the NLTV run not 'ok', or the LTV run neither 'ok' nor diverged): grey,
    # apart from the near-white colours of |L_delta| ~ 0 dB
    blank = np.isnan(ld)
    ax.pcolormesh(r, g, np.where(blank, 1.0, np.nan), cmap=ListedColormap(["0.6"]),
                  shading="nearest")  # fmt: skip
    if np.isfinite(finite).sum() > 4:
        cs = ax.contour(r, g, finite, levels=[1.0, 10.0, 40.0], colors="k", linewidths=0.7)
        ax.clabel(cs, fmt="%g dB", fontsize="small")
    # the exact boundary on a fine grid (cheap), not the time-integration grid
    gf, rf = np.linspace(*GAMMA, 161), np.linspace(*RPM, 401)
    fl = sweep(pair, ["floquet"], contact_ratio=gf, speed_rpm=rf, progress=False, chunk_size=8192)
    ax.contour(rf, gf, fl.spectral_radius.values, levels=[1.0], colors="C2", linewidths=1.0,
               linestyles="--")  # fmt: skip
    ax.plot([], [], "--", color="C2", label="exact Floquet boundary (LTV)")
    handles = []  # a legend entry only for a category on the map
    if unbounded.any():
        handles.append(Patch(color="k", label="L_delta = +inf: LTV diverged, NLTV bounded"))
    if blank.any():
        handles.append(
            Patch(color="0.6", label="no L_delta: NLTV not 'ok', or LTV neither 'ok' nor diverged")
        )
    ax.legend(handles=handles + ax.get_legend_handles_labels()[0], fontsize="small",
              loc="upper left")  # fmt: skip
    ax.set_xlabel("pinion speed (rpm)")
    ax.set_ylabel("contact ratio")
    ax.set_title("L_delta = 20 log10(p2p_LTV / p2p_NLTV)", fontsize="medium")
    fin = ld[np.isfinite(ld)]
    neg = int((fin < -0.5).sum())
    n_inf = int(unbounded.sum())
    caption = (
        f"Figure 15 (geardyn). Baseline pair (zeta = {pair.damping_ratio:g}, Coulomb mu0 = "
        f"{pair.friction.mu0:g}) over contact ratio {GAMMA[0]}-{GAMMA[1]} and "
        f"{RPM[0]:g}-{RPM[1]:g} rpm ({g.size} x {r.size} points; the paper does not state its "
        "ranges). Peak-to-peak DTE over the last two mesh cycles from time integration of the "
        "LTV and NLTV (rigid_body='project') models on the compiled engine, at most "
        f"{CYC} cycles, stopped at steady state. {STARTS} "
        f"(Statuses LTV: {counts(ds.status_ltv.values)}; NLTV: "
        f"{counts(ds.status_nltv.values)}). L_delta is finite where both runs ended 'ok' "
        "and +inf (black) where the LTV run diverged while the NLTV run ended 'ok' (the LTV "
        "response is unbounded, the NLTV one bounded); grey elsewhere. "
        f"Measured: {n_inf} points have L_delta = +inf; the {fin.size} finite values range "
        f"from {fin.min():.2f} to {fin.max():.2f} dB, and {neg} of them are below -0.5 dB "
        "(the paper: L_delta >= 0 almost everywhere). Dashed green: exact Floquet boundary "
        "of the LTV model."
        if fin.size
        else "Figure 15 (geardyn): no point where both runs ended 'ok' in this run "
        f"({n_inf} points with L_delta = +inf: LTV diverged, NLTV bounded)."
    )
    data = for_netcdf(ds)
    data.attrs = {"pair": pair.to_json(), "analyses": ds.attrs["analyses"]}
    return FigureOutput(figure=fig, data=data, caption=caption)
