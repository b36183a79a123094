"""Figure 16: LTV stability map over contact ratio and pinion speed, and the LTV/NLTV ratio."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .. import GearPair, sweep
from ..plots import new_figure
from ._maps import STARTS, counts, for_netcdf, time_analyses
from ._runner import FigureOutput, FigureSpec

SPEC = FigureSpec(
    number=16,
    title="Stability over contact ratio and speed, up to the natural frequency",
    paper_says=(
        "(a) Unstable zones of the LTV model over contact ratio and pinion speed up to the "
        "natural frequency (about 13 400 rpm): super- and sub-harmonic resonances appear as "
        "shaded zones; zones near w0 = 2 wn / 3 are period-doubling, super-harmonics of w0 "
        "saddle-node instabilities; the zones lean to higher speed as Gamma grows because the "
        "mean stiffness rises (eq. 21). (b) Contours of gamma = delta_LTV / delta_NLTV at 3, "
        "100 and 100 000: the largest effect of the friction non-linearity is at the primary "
        "resonance w0 = wn; taking gamma > 100 as the stability threshold, the inner contours "
        "are zones stabilised by friction, for saddle-node and period-doubling zones alike."
    ),
)

GAMMA = (1.1, 1.9)
RPM = (500.0, 14000.0)


def build(quick: bool = False) -> FigureOutput:
    pair = GearPair.vaishya_singh_2001()  # zeta = 0.01, Coulomb mu0 = 0.1
    g_fl = np.linspace(*GAMMA, 81 if quick else 200)
    r_fl = np.linspace(*RPM, 161 if quick else 400)
    fl = sweep(
        pair, ["floquet"], contact_ratio=g_fl, speed_rpm=r_fl, progress=False, chunk_size=4096
    )
    g_ti = np.linspace(*GAMMA, 9 if quick else 100)
    r_ti = np.linspace(*RPM, 25 if quick else 200)
    ti = sweep(
        pair,
        time_analyses(300),
        contact_ratio=g_ti,
        speed_rpm=r_ti,
        progress=False,
    )
    gamma = 10 ** (ti.L_delta / 20)

    fig, axes = new_figure(1, 2, figsize=(13.0, 5.0), layout="constrained")
    ax = axes[0, 0]
    rho = fl.spectral_radius.values
    kind = fl.kind.values.astype(str)
    shade = np.where(kind == "period_doubling", 1.0, np.where(kind == "saddle_node", 2.0, np.nan))
    shade = np.where(kind == "complex", 3.0, shade)
    from matplotlib.colors import ListedColormap

    ax.pcolormesh(
        r_fl,
        g_fl,
        shade,
        cmap=ListedColormap(["C3", "C0", "C2"]),
        vmin=0.5,
        vmax=3.5,
        shading="nearest",
    )
    ax.contour(r_fl, g_fl, rho, levels=[1.0], colors="k", linewidths=0.6)
    fn_rpm = [
        pair.replace(contact_ratio=float(g)).speed_for_mesh_frequency(
            pair.replace(contact_ratio=float(g)).natural_frequency_hz
        )
        for g in g_fl
    ]
    for k, style in ((1, "-"), (2, "--"), (2 / 3, ":")):
        ax.plot(
            np.array(fn_rpm) * k,
            g_fl,
            color="0.4",
            ls=style,
            lw=0.8,
            label=f"f_mesh = {k:.3g} f_n" if k != 1 else "f_mesh = f_n",
        )
    ax.set_xlim(*RPM)
    from matplotlib.patches import Patch

    handles = [
        Patch(color="C3", label="period doubling (multiplier < -1)"),
        Patch(color="C0", label="saddle node (multiplier > +1)"),
    ]
    ax.legend(
        handles=handles + ax.get_legend_handles_labels()[0], fontsize="small", loc="upper left"
    )
    ax.set_xlabel("pinion speed (rpm)")
    ax.set_ylabel("contact ratio")
    ax.set_title("(a) exact Floquet: LTV unstable zones", fontsize="medium")

    ax = axes[0, 1]
    lg = np.log10(gamma.values)
    # gamma = +inf where the LTV run diverged and the NLTV run ended 'ok': a category
    unbounded = lg == np.inf
    lg = np.where(np.isfinite(lg), lg, np.nan)
    mesh = ax.pcolormesh(
        r_ti,
        g_ti,
        lg,
        cmap="magma_r",
        shading="nearest",
        vmin=-0.5,
        vmax=max(1.0, np.nanmax(lg)) if np.isfinite(lg).any() else 1.0,
    )
    fig.colorbar(mesh, ax=ax, label="log10 gamma = log10(p2p_LTV / p2p_NLTV)")
    ax.pcolormesh(r_ti, g_ti, np.where(unbounded, 1.0, np.nan), cmap=ListedColormap(["0.55"]),
                  shading="nearest")  # fmt: skip
    if np.isfinite(lg).sum() > 4:
        ax.contour(
            r_ti, g_ti, lg, levels=[np.log10(3), 2.0, 5.0], colors=["w", "C0", "C2"], linewidths=1.0
        )
    ax.contour(r_fl, g_fl, rho, levels=[1.0], colors="k", linewidths=0.5, linestyles="--")
    bad = ti.status_nltv.values.astype(str) != "ok"
    rr, gg = np.meshgrid(r_ti, g_ti)
    ms = 4.0 if bad.size < 2000 else 1.5
    ax.plot(rr[bad], gg[bad], "x", color="C3", ms=ms, label="NLTV not bounded/steady")
    ax.legend(
        handles=[Patch(color="0.55", label="gamma = +inf: LTV diverged, NLTV bounded")]
        + ax.get_legend_handles_labels()[0],
        fontsize="small",
        loc="upper left",
    )
    ax.set_xlabel("pinion speed (rpm)")
    ax.set_ylabel("contact ratio")
    ax.set_title("(b) gamma from time integration (contours 3, 100, 1e5)", fontsize="medium")

    # agreement of the paper's numerical threshold with the exact boundaries
    fl_at = fl.spectral_radius.interp(
        contact_ratio=ti.contact_ratio, speed_rpm=ti.speed_rpm, method="nearest"
    )
    unstable = fl_at.values > 1.0
    big = gamma.values > 100
    defined = ~np.isnan(gamma.values)  # +inf (LTV diverged, NLTV bounded) is defined
    n_u, n_s = int((unstable & defined).sum()), int((~unstable & defined).sum())
    hit = int((big & unstable & defined).sum())
    false_alarm = int((big & ~unstable & defined).sum())
    frac = np.mean(kind != "stable")
    n_bounded = int((unstable & (ti.status_nltv.values.astype(str) == "ok")).sum())
    data = xr.merge(
        [
            for_netcdf(fl.drop_vars("status")).rename(
                {"contact_ratio": "gamma_floquet", "speed_rpm": "rpm_floquet"}
            ),
            for_netcdf(ti.rename({"status": "status_time"})).rename(
                {"contact_ratio": "gamma_time", "speed_rpm": "rpm_time"}
            ),
        ],
        compat="no_conflicts",  # the default today, explicit so that it does not change
        combine_attrs="drop_conflicts",  # keeps each variable's attributes
    )
    data.attrs = {"pair": pair.to_json(), "analyses_floquet": fl.attrs["analyses"],
                  "analyses_time": ti.attrs["analyses"]}  # fmt: skip
    caption = (
        f"Figure 16 (geardyn). Baseline pair, zeta = {pair.damping_ratio:g}, Coulomb mu0 = "
        f"{pair.friction.mu0:g}. (a) Exact Floquet multipliers of the LTV model (segment-wise "
        f"closed form) on {g_fl.size} x {r_fl.size} points, {GAMMA[0]}-{GAMMA[1]} in contact "
        f"ratio and {RPM[0]:g}-{RPM[1]:g} rpm: {100 * frac:.1f} % of the map is unstable; "
        "period-doubling zones (red) lie at f_mesh near 2 f_n / k with k odd, saddle-node zones "
        "(blue) at k even, and all lean to higher speed as the contact ratio grows, as the "
        "paper states. (b) gamma = p2p_LTV / p2p_NLTV from time integration on the compiled "
        f"engine ({g_ti.size} x {r_ti.size} points, LTV and NLTV with rigid_body='project', "
        f"at most 300 mesh cycles, stopped at steady state; {STARTS} Statuses LTV: "
        f"{counts(ti.status_ltv.values)}; NLTV: {counts(ti.status_nltv.values)}). gamma is "
        "defined where the NLTV run ended 'ok' and the LTV run ended 'ok' or diverged; where "
        f"the LTV run diverged gamma is +inf (grey, {int(unbounded.sum())} points: the LTV "
        "response is unbounded, the NLTV one bounded). Dashed black: exact Floquet boundary. "
        f"Comparison of the paper's threshold gamma > 100 with the exact boundary: of {n_u} "
        f"Floquet-unstable points with gamma defined, {hit} have gamma > 100; of {n_s} stable "
        f"points, {false_alarm} have gamma > 100. "
        + (
            "The threshold and the exact boundary disagree at "
            f"{(n_u - hit) + false_alarm} points: a fixed number of cycles cannot tell slow "
            "growth from a bounded response, and the exact multipliers can."
            if (n_u - hit) + false_alarm
            else "On this grid they agree."
        )
        + (
            f" Of the {int(unstable.sum())} Floquet-unstable points, {n_bounded} have a "
            "bounded NLTV response (friction stabilises them) and "
            f"{int(unstable.sum()) - n_bounded} diverge with friction too."
            if unstable.any()
            else ""
        )
    )
    return FigureOutput(figure=fig, data=data, caption=caption)
