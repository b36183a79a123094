"""Acceptance: run-up and run-down sweeps of the baseline with a backlash show a hysteresis
band near the primary resonance whose edges move as the theory of softening (clearance)
oscillators says when the damping and the load grow.

Theory. A gear mesh with backlash is a piecewise-linear oscillator with a clearance: while
the teeth are apart the mesh spring does not act, so the resonance leans towards lower
frequencies, like that of a softening spring, and two responses coexist below f_n
(Comparin & Singh 1989, "Non-linear frequency response characteristics of an impact
pair", J. Sound Vib. 134(2) 259-290; Kahraman & Singh 1990, "Non-linear dynamics of a spur
gear pair", J. Sound Vib. 142(1) 49-75). What that theory says about the edges of the band:

1. The branch in contact is the linear response, and it exists until that response first
   needs the teeth to pull (x = delta - eps < 0 somewhere in the cycle): there the run-up
   jumps onto the separated branch. The jump-up frequency is therefore where the exact
   linear-mesh response loses contact. More damping lowers the linear response, so the
   jump-up moves towards f_n; with enough damping the linear response separates only
   weakly or not at all near f_n and the band disappears (Kahraman & Singh 1990: damping
   removes the jump).
2. Where the alternating excitation is proportional to the mean load (stiffness variation,
   friction), the whole one-sided motion scales with the static deflection delta_st, so
   the jump-up frequency depends only on the ratio of alternating to mean excitation
   (F_a/F_m in Kahraman & Singh). The baseline's static TE does not scale with the load
   and partly cancels the load-proportional excitation, so that ratio *grows* with the
   load here: the jump-up moves away from f_n as the torque grows, and not at all once
   the static TE is removed.
3. The separated branch meets the back flank at a swing set by the dimensionless
   clearance b / delta_st: a larger load (smaller b / delta_st) reaches it at a higher
   frequency, which raises the lower edge of the band and narrows it; scaling b with the
   load leaves that frequency where it was.

What the runs show besides (not asserted, see docs/backlash.md): with b = 100 um the band
does not narrow between zeta = 0.01 and 0.05. Its lower edge is set by the back flank, not
by the damping (the separated branch is a free flight under the mean load, nearly
independent of zeta); the jump-up edge moves up with zeta, and the band vanishes only
above zeta of about 0.067, where the linear response separates too little for a jump.

Reference: the exact periodic response of the linear mesh (geardyn.periodic_many and one
exact-start cycle of the LTV model) for the contact loss, and the runs themselves. No
number below is typed in from the code; the tolerances are grid steps.
"""

import numpy as np
import pytest

import geardyn as gd
from geardyn.solvers import Record

#: mesh frequency / f_n of the sweeps, and the step (the resolution of every edge)
STEP = 0.005
RATIOS = np.round(np.arange(0.47, 1.1 + STEP / 2, STEP), 6)
BASE = gd.GearPair.vaishya_singh_2001()
FN = BASE.natural_frequency_hz
T0, T1 = BASE.torque, 2.0 * BASE.torque  # the baseline torque and twice it
B0 = 100e-6
#: (zeta, torque, backlash, static TE) of every sweep
CASES = {
    (0.01, T0, B0, "te"), (0.05, T0, B0, "te"), (0.01, T1, B0, "te"), (0.05, T1, B0, "te"),
    (0.01, T1, 2 * B0, "te"), (0.05, T1, 2 * B0, "te"), (0.08, T0, B0, "te"),
    (0.05, T0, B0, "none"), (0.05, T1, B0, "none"),
}  # fmt: skip
MAIN = [(z, t, B0, "te") for z in (0.01, 0.05) for t in (T0, T1)]


def _pair(zeta, torque, backlash, te):
    pair = BASE.replace(damping_ratio=zeta, torque=torque, backlash=backlash)
    return pair if te == "te" else pair.replace(static_te=gd.StaticTE())


def _speeds():
    return [BASE.speed_for_mesh_frequency(r * FN) for r in RATIOS]


def _linear(pair):
    """(peak-to-peak, smallest and largest x = delta - eps) of the exact periodic response
    of the linear mesh at every speed (NaN where it is not stable)."""
    lin = [pair.replace(backlash=None, speed_rpm=s) for s in _speeds()]
    pb = gd.periodic_many(lin)
    ok = np.asarray(pb.status) == "ok"
    runs = gd.simulate_many(lin, model="ltv", cycles=1,
                            initial=[(float(a), float(b)) for a, b in pb.initial_state],
                            record=Record(samples_per_cycle=256, cycles=1))  # fmt: skip
    lo, hi = np.full(len(lin), np.nan), np.full(len(lin), np.nan)
    for i, (q, tr) in enumerate(zip(lin, runs, strict=True)):
        if ok[i]:
            cyc = gd.MeshCycle(q)
            x = tr.delta - cyc.static_te(tr.phase * cyc.t_c)
            lo[i], hi[i] = x.min(), x.max()
    return np.where(ok, pb.peak_to_peak, np.nan), lo, hi


class Band:
    """The measured band of one pair of sweeps, as grid indices and frequency ratios."""

    def __init__(self, pair, ds, lin):
        self.pair, self.ds = pair, ds
        self.p2p_lin, self.x_lo, self.x_hi = lin
        self.up = ds.sel(direction="up")
        self.down = ds.sel(direction="down")
        pu, pd = self.up.peak_to_peak.values, self.down.peak_to_peak.values
        self.same = np.abs(pu - pd) <= 0.02 * np.maximum(pu, pd)
        sel = (RATIOS >= 0.8) & (RATIOS <= 1.05)
        self.k0 = int(np.nanargmax(np.where(sel, self.p2p_lin, np.nan)))  # the resonance
        a = self.k0
        while a > 0 and self.same[a - 1]:
            a -= 1
        self.edges = None
        if a > 0:
            c = a - 1
            while c > 0 and not self.same[c - 1]:
                c -= 1
            self.edges = (c, a - 1)  # the sweeps differ at c .. a-1

    @property
    def low(self) -> float:
        """Lowest ratio of the band (the run-down drops below it)."""
        return float(RATIOS[self.edges[0]])

    @property
    def jump_up(self) -> float:
        """First ratio above the band: the run-up is on the separated branch there."""
        return float(RATIOS[self.edges[1] + 1])

    @property
    def width(self) -> float:
        return self.jump_up - self.low

    def linear_contact_loss(self) -> float:
        """Lowest ratio of the stretch around the resonance where the linear mesh's x < 0."""
        neg = np.nan_to_num(self.x_lo, nan=1.0) < 0
        assert neg[self.k0]
        a = self.k0
        while a > 0 and neg[a - 1]:
            a -= 1
        return float(RATIOS[a])

    def back_flank_reached(self) -> float:
        """Highest ratio of the band at which the run-down's smallest delta is within 5 % of
        -b (where the separated branch meets the back flank)."""
        c, d = self.edges
        dmin = self.down.delta_min.values[c : d + 1]
        hit = np.nonzero(dmin <= -0.95 * self.pair.backlash)[0]
        assert hit.size, "the separated branch never reaches the back flank"
        return float(RATIOS[c + hit.max()])


@pytest.fixture(scope="module")
def bands():
    out = {}
    for key in sorted(CASES, key=str):
        pair = _pair(*key)
        ds = gd.frequency_response(pair, speed_rpm=_speeds(), cycles=200, direction="both")
        out[key] = Band(pair, ds, _linear(pair))
    return out


def test_band_below_the_resonance_in_both_directions(bands):
    """At both damping ratios and both loads the run-up and the run-down differ on a band
    below f_n: there the run-down's teeth are apart part of every cycle, and the run-up's
    stay in contact wherever the linear mesh's response is stable and in contact (not in
    the parametric instability zone near 2 f_n / 3 at zeta = 0.01, nor at the band's top
    point, where the run-up starts to leave)."""
    for key in MAIN:
        b = bands[key]
        assert b.edges is not None, key
        c, d = b.edges
        assert 0.45 < b.low < b.jump_up < 1.0, key
        assert b.width > 0.2, key  # a wide band: tens of grid steps
        assert np.all(b.down.separated_fraction.values[c : d + 1] > 0.3), key
        linear_ok = np.nan_to_num(b.x_lo, nan=-1.0)[c:d] > 0
        assert linear_ok.mean() > 0.8, key
        assert np.all(b.up.separated_fraction.values[c:d][linear_ok] == 0.0), key
        # above the band the two sweeps are on one separated branch up to the resonance
        assert np.all(b.same[d + 1 : b.k0 + 1]), key
        assert np.all(b.up.separated_fraction.values[d + 1 : b.k0 + 1] > 0), key
        assert set(gd.datasets.decode(b.ds.status).ravel()) == {"ok"}, key


def test_jump_up_is_where_the_linear_mesh_loses_contact(bands):
    """Theory 1: the run-up leaves the branch in contact where the exact linear-mesh
    response first has delta - eps < 0 (within two grid steps: the NLTV runs and the
    dynamic friction load shift it a little against the LTV reference)."""
    for key in MAIN + [(0.05, T0, B0, "none"), (0.05, T1, B0, "none")]:
        b = bands[key]
        assert abs(b.jump_up - b.linear_contact_loss()) <= 2 * STEP + 1e-9, (
            key, b.jump_up, b.linear_contact_loss())  # fmt: skip


def test_damping_moves_the_jump_up_towards_fn_and_closes_the_band(bands):
    """Theory 1: at both loads the jump-up frequency is higher at zeta = 0.05 than at 0.01;
    at zeta = 0.08 the linear mesh still loses contact next to f_n, but the run-up and the
    run-down agree everywhere below the resonance: no band."""
    for t in (T0, T1):
        lo, hi = bands[(0.01, t, B0, "te")], bands[(0.05, t, B0, "te")]
        assert hi.jump_up > lo.jump_up, (t, lo.jump_up, hi.jump_up)
    heavy = bands[(0.08, T0, B0, "te")]
    assert np.nan_to_num(heavy.x_lo, nan=1.0)[heavy.k0] < 0  # the linear response separates
    assert heavy.up.separated_fraction.values[heavy.k0] > 0
    assert heavy.edges is None
    assert np.all(heavy.same[: heavy.k0 + 1])


def test_load_moves_the_jump_up_as_the_ratio_of_alternating_to_mean_deflection(bands):
    """Theory 2: the linear response's swing relative to its mean deflection grows with the
    load for the baseline (its static TE does not scale with the load) and the jump-up
    moves away from f_n; without the static TE the ratio is the same at both loads and so
    is the jump-up frequency."""

    def swing(b):  # half the swing of x over its mean, at the grid point 0.85 f_n
        k = int(np.argmin(np.abs(RATIOS - 0.85)))
        return (b.x_hi[k] - b.x_lo[k]) / (b.x_hi[k] + b.x_lo[k])

    for z in (0.01, 0.05):
        light, heavy = bands[(z, T0, B0, "te")], bands[(z, T1, B0, "te")]
        assert swing(heavy) > 1.1 * swing(light), z
        assert heavy.jump_up < light.jump_up, (z, light.jump_up, heavy.jump_up)
    light, heavy = bands[(0.05, T0, B0, "none")], bands[(0.05, T1, B0, "none")]
    assert swing(heavy) == pytest.approx(swing(light), rel=1e-6)
    assert abs(heavy.jump_up - light.jump_up) <= STEP + 1e-9


def test_load_moves_the_lower_edge_by_the_dimensionless_clearance(bands):
    """Theory 3: the band ends below where the run-down's swing has reached the back flank;
    doubling the torque (halving b / delta_st) makes the separated branch reach it at a
    higher frequency, raises the band's lower edge and narrows the band, at both damping
    ratios; doubling b with the torque puts the back-flank contact back where it was."""
    for key in MAIN + [(0.01, T1, 2 * B0, "te"), (0.05, T1, 2 * B0, "te")]:
        b = bands[key]
        c = b.edges[0]
        assert b.down.delta_min.values[c] <= -0.9 * b.pair.backlash, key
        assert b.back_flank_reached() >= b.low, key
    for z in (0.01, 0.05):
        light, heavy = bands[(z, T0, B0, "te")], bands[(z, T1, B0, "te")]
        scaled = bands[(z, T1, 2 * B0, "te")]
        assert heavy.back_flank_reached() > light.back_flank_reached() + 10 * STEP, z
        assert heavy.low > light.low + 5 * STEP, (z, light.low, heavy.low)
        assert heavy.width < light.width, (z, light.width, heavy.width)
        assert abs(scaled.back_flank_reached() - light.back_flank_reached()) <= STEP + 1e-9, z
