"""Reference: exact piecewise solution of the NLTV model with Coulomb friction.

Independent of geardyn's engine. Model: rectangular stiffness, no static TE, Coulomb
friction mu_i = mu0 sgn(V_s,i), rigid-body treatment "project", so that
V_s,i = V_kin,i(t) - w_i(t) delta' with V_kin,i and w_i linear in time within a segment of
the mesh cycle (the contact point moves uniformly along the line of action).

* While every pair in contact slides, the equation
  m_e delta'' + c delta' + k delta = N + mu0 sum_i m_i N_i w_i(t) is linear with constant
  coefficients and a linear-in-time force: exact by a matrix exponential of the augmented
  state (delta, delta', 1, t) (C. F. Van Loan, IEEE Trans. Autom. Control 23, 1978).
* While pair i is held at V_s,i = 0 (Filippov sliding mode, A. F. Filippov, "Differential
  Equations with Discontinuous Righthand Sides", Kluwer 1988, chapter 2, section 4),
  delta' = V_kin,i / w_i is known in closed form, delta is its integral (a logarithm), and
  the friction coefficient that keeps V_s,i at zero follows from the equation of motion;
  the pair slips again when it reaches +-mu0.

Events (sign changes of V_s, stick exits) are bracketed on a fine grid and located with
Brent's method to 1e-16 s.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

from geardyn._model.mesh import MeshCycle


class ExactCoulombProject:
    def __init__(self, pair, grid=400):
        self.trace = None  # list of sampled delta values while a cycle is traced
        self.trace_density = 0
        self.pair = pair
        self.cyc = cyc = MeshCycle(pair)
        self.tc = cyc.t_c
        self.mu0 = pair.friction.mu0
        self.me = pair.equivalent_mass
        self.load = cyc.mean_load_term()
        self.grid = grid
        jb = pair.inertia_sum
        self.ap = pair.inertia_gear * pair.base_radius_pinion / jb
        self.ag = pair.inertia_pinion * pair.base_radius_gear / jb
        self.knots = np.r_[np.asarray(cyc.breakpoints), 1.0]
        assert pair.static_te.is_zero

    # linear functions of local time within the cycle: V_kin,i and w_i
    def _lin(self, i):
        p = self.pair
        tc = self.tc
        # xi_p,i(t) = xi_A + (t/tc + 1 - i) p_b
        xp0 = p.xi_start + (1 - i) * p.base_pitch
        xp1 = p.base_pitch / tc
        big = p.line_of_action_length
        vk = (
            (big - xp0) * p.omega_gear - xp0 * p.omega_pinion,
            -xp1 * (p.omega_gear + p.omega_pinion),
        )
        w = (self.ap * xp0 + self.ag * (big - xp0), (self.ap - self.ag) * xp1)
        return vk, w

    def _seg(self, j):
        t0, t1 = self.knots[j], self.knots[j + 1]
        mid = 0.5 * (t0 + t1) * self.tc
        con = self.cyc.contact(np.array([mid]))
        return (
            t0 * self.tc,
            t1 * self.tc,
            float(self.cyc.stiffness(mid)),
            float(self.cyc.damping(mid)),
            con.load[0].copy(),
        )

    def _vs(self, i, t, v):
        (a, b), (g, e) = self._lin(i)
        return a + b * t - (g + e * t) * v

    # ---------------------------------------------------------------- slip
    def _slip_matrix(self, k, c, loads, modes):
        f0 = f1 = 0.0
        for i in range(2):
            if loads[i] > 0:
                _, (g, e) = self._lin(i)
                f0 += self.mu0 * modes[i] * loads[i] * g
                f1 += self.mu0 * modes[i] * loads[i] * e
        me = self.me
        A = np.zeros((4, 4))
        A[0, 1] = 1
        A[1, 0] = -k / me
        A[1, 1] = -c / me
        A[1, 2] = (self.load + f0) / me
        A[1, 3] = f1 / me
        A[3, 2] = 1
        return A

    # ---------------------------------------------------------------- stick
    def _stick_state(self, i, ts, ds, t):
        (a, b), (g, e) = self._lin(i)
        if e == 0:
            integ = (a * (t - ts) + 0.5 * b * (t * t - ts * ts)) / g
        else:
            integ = (b / e) * (t - ts) + ((a * e - b * g) / e**2) * math.log(
                (g + e * t) / (g + e * ts)
            )
        v = (a + b * t) / (g + e * t)
        return ds + integ, v

    def _mu_star(self, i, t, d, v, k, c, loads, modes):
        (a, b), (g, e) = self._lin(i)
        w = g + e * t
        vdot = (b * w - (a + b * t) * e) / w**2  # d/dt (V_kin / w)
        f_other = 0.0
        o = 1 - i
        if loads[o] > 0:
            _, (go, eo) = self._lin(o)
            f_other = self.mu0 * modes[o] * loads[o] * (go + eo * t)
        return (self.me * vdot - self.load - f_other + k * d + c * v) / (loads[i] * w)

    # ------------------------------------------------------------------ run
    def peak_to_peak(self, d0, v0, cycles, samples_per_cycle=20000):
        """Peak-to-peak of delta over the last of ``cycles`` cycles from (d0, v0): the exact
        solution sampled uniformly within each piece (about ``samples_per_cycle`` samples per
        cycle; the sampled extremum is low by about (omega h)^2 / 8 relative)."""
        self.trace_density = samples_per_cycle
        self.run(d0, v0, cycles, trace_last=True)
        d = np.asarray(self.trace)
        self.trace = None
        return float(d.max() - d.min())

    def _sample(self, step, z, t0, t1):
        """Append delta on a uniform grid of [t0, t1]; ``step(h)`` is the propagator."""
        if self.trace is None or t1 <= t0:
            return
        n = max(2, int(math.ceil(self.trace_density * (t1 - t0) / self.tc)))
        E = step((t1 - t0) / n)
        for _ in range(n):
            z = E @ z
            self.trace.append(z[0])

    def run(self, d0, v0, cycles, trace_last=False):
        d, v = d0, v0
        modes = [2, 2]
        events = []
        for n in range(cycles):
            if trace_last and n == cycles - 1:
                self.trace = [d]
            for j in range(len(self.knots) - 1):
                ta, tb, k, c, loads = self._seg(j)
                # classify at the segment start (as the engine: not logged)
                for i in range(2):
                    if loads[i] <= 0:
                        modes[i] = 2
                    elif modes[i] == 2:
                        modes[i] = 1 if self._vs(i, ta, v) > 0 else -1
                    elif modes[i] == 0:
                        mus = self._mu_star(i, ta, d, v, k, c, loads, modes)
                        if abs(mus) > self.mu0:
                            modes[i] = 1 if mus > 0 else -1
                t = ta
                while t < tb:
                    if 0 in modes:
                        t, d, v, ev = self._stick_piece(t, tb, d, v, k, c, loads, modes)
                    else:
                        t, d, v, ev = self._slip_piece(t, tb, d, v, k, c, loads, modes)
                    if ev is not None:
                        i, old, new = ev
                        events.append((n * self.tc + t, i, old, new))
            modes = [modes[1], 2]
        return np.array(events).reshape(-1, 4), (d, v)

    def _slip_piece(self, t, tb, d, v, k, c, loads, modes):
        A = self._slip_matrix(k, c, loads, modes)
        z0 = np.array([d, v, 1.0, t])

        def state(tt):
            return expm(A * (tt - t)) @ z0

        grid = np.linspace(t, tb, max(8, int(self.grid * (tb - t) / self.tc)) + 1)
        best = None
        for i in range(2):
            if loads[i] <= 0:
                continue
            g = [modes[i] * self._vs(i, tt, state(tt)[1]) for tt in grid]
            for q in range(1, grid.size):
                if g[q] < 0:
                    te = brentq(
                        lambda tt, i=i: modes[i] * self._vs(i, tt, state(tt)[1]),
                        grid[q - 1],
                        grid[q],
                        xtol=1e-16,
                        rtol=4 * np.finfo(float).eps,
                    )
                    if best is None or te < best[0]:
                        best = (te, i)
                    break
        self._sample(lambda h: expm(A * h), z0, t, tb if best is None else best[0])
        if best is None:
            z = state(tb)
            return tb, z[0], z[1], None
        te, i = best
        z = state(te)
        d, v = z[0], z[1]
        old = modes[i]
        # Filippov: stick if the friction needed to keep V_s = 0 is within the bounds
        trial = list(modes)
        trial[i] = 0
        other = 1 - i
        if trial[other] == 0:
            new = -old
        else:
            mus = self._mu_star(i, te, d, v, k, c, loads, trial)
            if abs(mus) <= self.mu0:
                new = 0
            else:
                new = 1 if mus > 0 else -1
                if new == old:
                    new = -old
        modes[i] = new
        return te, d, v, (i, old, new)

    def _stick_piece(self, t, tb, d, v, k, c, loads, modes):
        i = modes.index(0)
        ds = d
        ts = t
        o = 1 - i

        def exit_fn(tt):
            dd, vv = self._stick_state(i, ts, ds, tt)
            return self.mu0 - abs(self._mu_star(i, tt, dd, vv, k, c, loads, modes))

        def other_fn(tt):
            _, vv = self._stick_state(i, ts, ds, tt)
            return modes[o] * self._vs(o, tt, vv)

        fns = [(exit_fn, "exit")]
        if loads[o] > 0 and modes[o] in (1, -1):
            fns.append((other_fn, "other"))
        grid = np.linspace(t, tb, max(8, int(self.grid * (tb - t) / self.tc)) + 1)
        best = None
        for fn, kind in fns:
            vals = [fn(tt) for tt in grid]
            for q in range(1, grid.size):
                if vals[q] < 0:
                    te = brentq(fn, grid[q - 1], grid[q], xtol=1e-16, rtol=4 * np.finfo(float).eps)
                    if best is None or te < best[0]:
                        best = (te, kind)
                    break
        if self.trace is not None:  # delta is known in closed form while stuck
            t_end = tb if best is None else best[0]
            n = max(2, int(math.ceil(self.trace_density * (t_end - t) / self.tc)))
            for tt in np.linspace(t, t_end, n + 1)[1:]:
                self.trace.append(self._stick_state(i, ts, ds, tt)[0])
        if best is None:
            d, v = self._stick_state(i, ts, ds, tb)
            return tb, d, v, None
        te, kind = best
        d, v = self._stick_state(i, ts, ds, te)
        if kind == "exit":
            mus = self._mu_star(i, te, d, v, k, c, loads, modes)
            new = 1 if mus > 0 else -1
            modes[i] = new
            return te, d, v, (i, 0, new)
        old = modes[o]
        modes[o] = -old  # one velocity cannot hold both pairs at V_s = 0
        return te, d, v, (o, old, -old)
