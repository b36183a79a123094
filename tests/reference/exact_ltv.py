"""Reference: exact piecewise matrix-exponential propagation of the LTV equation.

Independent of geardyn's engine. For a rectangular (piecewise-constant) stiffness, a
friction law that is piecewise constant in time along the kinematic sliding velocity
(none or Coulomb) and a static TE given by a Fourier series, the LTV equation (paper
eq. 7) is, within each segment of the mesh cycle, a constant-coefficient linear system
forced by a constant, a ramp and harmonics. Augmenting the state with
(1, t, cos h w t, sin h w t) makes it homogeneous, so that the propagation over a segment
is one matrix exponential (C. Moler and C. Van Loan, "Nineteen dubious ways to compute
the exponential of a matrix, twenty-five years later", SIAM Review 45, 2003, section 3;
the augmentation trick is in C. F. Van Loan, IEEE Trans. Autom. Control 23, 1978).
Only the foundation (GearPair, MeshCycle) is used to evaluate k, c, f and eps.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from geardyn._model.mesh import MeshCycle


class ExactLTV:
    def __init__(self, pair):
        self.pair = pair
        cyc = MeshCycle(pair)
        self.cyc = cyc
        self.tc = tc = cyc.t_c
        self.w = 2 * np.pi / tc
        te = pair.static_te
        self.H = te.harmonics
        self.e0 = te.mean
        self.a = np.asarray(te.a)
        self.b = np.asarray(te.b)
        self.me = pair.equivalent_mass
        self.load = cyc.mean_load_term()
        knots = np.r_[np.asarray(cyc.breakpoints), 1.0]
        self.knots = knots
        self.mats = []
        for t0, t1 in zip(knots[:-1], knots[1:], strict=True):
            u, v = t0 + 0.25 * (t1 - t0), t0 + 0.75 * (t1 - t0)
            k = float(cyc.stiffness(0.5 * (t0 + t1) * tc))
            c = float(cyc.damping(0.5 * (t0 + t1) * tc))
            fu, fv = cyc.friction_term(np.array([u, v]) * tc)
            f1 = (fv - fu) / ((v - u) * tc)  # N/s, exact: f is linear on the segment
            f0 = fu - f1 * u * tc
            self.mats.append(self._matrix(k, c, f0, f1))

    @property
    def n(self):
        return 4 + 2 * self.H

    def _matrix(self, k, c, f0, f1):
        n, me, w = self.n, self.me, self.w
        A = np.zeros((n, n))
        A[0, 1] = 1.0
        A[1, 0] = -k / me
        A[1, 1] = -c / me
        A[1, 2] = (self.load + f0 + k * self.e0) / me
        A[1, 3] = f1 / me
        A[3, 2] = 1.0  # t' = 1
        for h in range(1, self.H + 1):
            ic, is_ = 4 + 2 * (h - 1), 5 + 2 * (h - 1)
            a, b = self.a[h - 1], self.b[h - 1]
            # eps = a C + b S, eps' = h w (-a S + b C)
            A[1, ic] = (k * a + c * h * w * b) / me
            A[1, is_] = (k * b - c * h * w * a) / me
            A[ic, is_] = -h * w
            A[is_, ic] = h * w
        return A

    def augment(self, delta, delta_dot, t_local=0.0):
        z = np.zeros(self.n)
        z[0], z[1], z[2], z[3] = delta, delta_dot, 1.0, t_local
        for h in range(1, self.H + 1):
            z[4 + 2 * (h - 1)] = np.cos(h * self.w * t_local)
            z[5 + 2 * (h - 1)] = np.sin(h * self.w * t_local)
        return z

    def cycle(self, z):
        """Propagate one mesh cycle from local time 0; returns the state at t_c (local 0)."""
        for j, A in enumerate(self.mats):
            dt = (self.knots[j + 1] - self.knots[j]) * self.tc
            z = expm(A * dt) @ z
        return self.augment(z[0], z[1], 0.0)

    def run(self, delta0, delta_dot0, cycles):
        z = self.augment(delta0, delta_dot0)
        for _ in range(cycles):
            z = self.cycle(z)
        return z[0], z[1]

    def monodromy(self):
        """2x2 monodromy of the homogeneous part (Floquet multipliers = its eigenvalues)."""
        Phi = np.eye(2)
        for j, A in enumerate(self.mats):
            dt = (self.knots[j + 1] - self.knots[j]) * self.tc
            Phi = expm(A[:2, :2] * dt) @ Phi
        return Phi

    def periodic(self):
        """Initial (delta, delta_dot) of the periodic response: a fixed point of one cycle."""
        z0 = self.augment(0.0, 0.0)
        zf = self.cycle(z0)
        Phi = self.monodromy()
        x = np.linalg.solve(np.eye(2) - Phi, zf[:2])
        return x

    def waveform(self, x0, samples_per_segment=2000):
        """delta over one cycle from state x0 at local time 0 (dense, for extrema)."""
        z = self.augment(x0[0], x0[1])
        out = [z[0]]
        for j, A in enumerate(self.mats):
            dt = (self.knots[j + 1] - self.knots[j]) * self.tc
            E = expm(A * dt / samples_per_segment)
            for _ in range(samples_per_segment):
                z = E @ z
                out.append(z[0])
        return np.array(out)

    def peak_to_peak(self, x0, samples_per_segment=2000):
        """Peak-to-peak of the cycle from x0: dense samples, each extremum refined by a
        parabola through its neighbours (error ~ (w h)^4)."""
        d = self.waveform(x0, samples_per_segment)
        return _refined_max(d) - (-_refined_max(-d))


def _refined_max(d):
    i = int(np.argmax(d))
    if 0 < i < d.size - 1:
        y0, y1, y2 = d[i - 1], d[i], d[i + 1]
        den = y0 - 2 * y1 + y2
        if den < 0:
            return y1 - 0.125 * (y2 - y0) ** 2 / den
    return d[i]
