"""Draw docs/backlash_schematic.png: the drive and coast lines of action of the baseline pair
with the contact positions of docs/conventions.md §9.1, and the mesh force against the
contact coordinate x = delta - eps.

Run: ``PYTHONPATH=src .venv/bin/python docs/backlash_schematic.py`` (from the repository).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import geardyn as gd
from geardyn.plots import new_figure

OUT = Path(__file__).with_name("backlash_schematic.png")


def main() -> Path:
    p = gd.GearPair.vaishya_singh_2001()
    mm = 1e3
    r1, r2, c = p.base_radius_pinion * mm, p.base_radius_gear * mm, p.centre_distance * mm
    phi = np.arccos((r1 + r2) / c)
    o1, o2 = np.array([0.0, 0.0]), np.array([c, 0.0])
    cs, sn = np.cos(phi), np.sin(phi)
    # drive line: T1 above the line of centres, T2 below; the coast line is its mirror image
    t1, t2 = r1 * np.array([cs, sn]), o2 - r2 * np.array([cs, sn])
    mirror = np.array([1.0, -1.0])
    t1c, t2c = t1 * mirror, t2 * mirror
    length = np.linalg.norm(t2 - t1)
    u, uc = (t2 - t1) / length, (t2c - t1c) / length
    xa, xb = p.xi_start * mm, p.xi_end * mm
    # one drive-flank contact point (a tooth pair 30 % of the way from A to B) and its
    # back-flank position xi' = xi_A + xi_B - xi_p
    xp = xa + 0.3 * (xb - xa)
    xpc = xa + xb - xp

    fig, axes = new_figure(1, 2, figsize=(12.0, 5.6), layout="constrained",
                           gridspec_kw={"width_ratios": [1.6, 1.0]})  # fmt: skip
    ax = axes[0, 0]
    th = np.linspace(0, 2 * np.pi, 400)
    for o, r, name in ((o1, r1, "pinion"), (o2, r2, "gear")):
        ax.plot(o[0] + r * np.cos(th), o[1] + r * np.sin(th), color="0.55", lw=0.9)
        ax.plot(*o, "k+", ms=8)
        side = 1.0 if name == "pinion" else -1.0
        ax.annotate(f"{name}\nbase circle\nR = {r:.2f} mm", (o[0] + side * (r - 1.0), 9.0),
                    ha="right" if side > 0 else "left", fontsize="small", color="0.35")  # fmt: skip
    ax.plot([o1[0], o2[0]], [0.0, 0.0], color="0.7", lw=0.8, ls="--")
    ax.annotate("line of centres", (t2[0] + 1.0, 0.4), fontsize="small", color="0.4")
    for a, b, col, name in ((t1, t2, "C0", "drive line"), (t1c, t2c, "C3", "coast line")):
        ax.plot([a[0], b[0]], [a[1], b[1]], color=col, lw=1.0, alpha=0.6)
        ax.annotate(name, a + 0.1 * (b - a) + np.array([0.0, 1.2 if col == "C0" else -2.4]),
                    color=col, fontsize="small")  # fmt: skip
    # contact segments A-B (drive) and B'-A' (coast), with the pitch point
    seg = [t1 + xa * u, t1 + xb * u]
    segc = [t1c + xa * uc, t1c + xb * uc]
    ax.plot(*np.array(seg).T, color="C0", lw=4, solid_capstyle="butt")
    ax.plot(*np.array(segc).T, color="C3", lw=4, solid_capstyle="butt")
    for pt, lab, dy in ((t1, "T1", 1.0), (t2, "T2", -2.2), (t1c, "T1'", -2.2), (t2c, "T2'", 1.0),
                        (seg[0], "A", 1.0), (seg[1], "B", 1.0), (segc[0], "A'", -2.2),
                        (segc[1], "B'", -2.2)):  # fmt: skip
        ax.plot(*pt, "ko", ms=3)
        ax.annotate(lab, pt + np.array([-0.6, dy]), fontsize="small")
    pitch = np.array([r1 / cs, 0.0])
    ax.plot(*pitch, "ks", ms=4)
    ax.annotate("P", pitch + np.array([0.5, -0.4]), fontsize="small")
    d, dc = t1 + xp * u, t1c + xpc * uc
    ax.plot(*d, "o", color="C0", ms=8)
    ax.plot(*dc, "o", color="C3", ms=8)
    ax.annotate(f"drive contact\nxi_p = {xp:.2f} mm from T1", xy=d, xytext=(t1[0] - 8.5, 5.0),
                color="C0", fontsize="small",
                arrowprops={"arrowstyle": "-", "color": "C0", "lw": 0.6})  # fmt: skip
    ax.annotate(f"back-flank contact\nxi'_p = xi_A + xi_B - xi_p\n= {xpc:.2f} mm from T1'",
                xy=dc, xytext=(t1[0] - 8.5, -9.0), color="C3", fontsize="small",
                arrowprops={"arrowstyle": "-", "color": "C3", "lw": 0.6})  # fmt: skip
    for a, b, col in ((seg[0], seg[1], "C0"), (segc[1], segc[0], "C3")):  # direction of motion
        mid = 0.5 * (a + b)
        ax.annotate("", xy=mid + 0.12 * (b - a), xytext=mid - 0.12 * (b - a),
                    arrowprops={"arrowstyle": "->", "color": col, "lw": 1.5})  # fmt: skip
    ax.set_aspect("equal")
    ax.set_xlim(t1[0] - 9.0, t2[0] + 9.0)
    ax.set_ylim(t2[1] - 3.0, t2c[1] + 3.0)
    ax.set_xlabel("mm")
    ax.set_ylabel("mm")
    ax.set_title(
        f"Baseline pair ({p.teeth_pinion}/{p.teeth_gear} teeth, pressure angle "
        f"{np.degrees(phi):.1f} deg): drive line T1-T2, coast line T1'-T2'\n(its mirror "
        "image about the line of centres); contact moves A -> B on the drive flank, "
        "B' -> A' on the back flank",
        fontsize="small",
    )

    ax = axes[0, 1]
    b = 100.0  # um
    x = np.linspace(-1.6 * b, 0.6 * b, 500)
    k = p.mean_stiffness * 1e-6  # N / um
    w = np.where(x > 0, k * x, np.where(x < -b, k * (x + b), 0.0)) * 1e-3  # kN
    ax.axvspan(-b, 0.0, color="0.88", label="teeth apart (-b <= x <= 0): W = 0")
    ax.plot(x[x > 0], w[x > 0], color="C0", lw=2, label="drive flank (x > 0): W = k x + c x'")
    ax.plot(x[x < -b], w[x < -b], color="C3", lw=2,
            label="back flank (x < -b): W = k (x + b) + c x'")  # fmt: skip
    ax.plot(x[(x >= -b) & (x <= 0)], w[(x >= -b) & (x <= 0)], color="0.4", lw=2)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.axvline(0.0, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel(r"x = $\delta - \epsilon(t)$ ($\mu$m), here with b = 100 $\mu$m")
    ax.set_ylabel("mesh force W, stiffness part (kN)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small", loc="upper left")
    ax.set_title(f"Mesh force, k = mean stiffness ({p.mean_stiffness * 1e-6:.0f} N/um)",
                 fontsize="small")  # fmt: skip
    fig.savefig(OUT, dpi=110)
    return OUT


if __name__ == "__main__":
    print(f"wrote {main()}")
