"""Galerkin (harmonic balance) matrices of the LTV operator (private).

The operator ``L delta = m delta'' + c(t) delta' + k(t) delta`` with mesh-periodic
``k``, ``c`` is projected on a real trigonometric basis of orders ``nu`` (integers for
the harmonic response, half-integers for the sub-harmonic one), in the mesh angle
``theta = w t``. Because ``d/dt = w d/dtheta`` and the Fourier coefficients of ``k``
and ``c`` (as functions of the mesh phase) do not depend on the speed, the projected
matrix is ``A(w) = A_K + w A_C + w^2 A_M`` with three constant matrices.

Basis and row order (the paper's eq. 16 layout)::

    unknowns  [c_0 (if 0 is an order), c_nu for nu > 0 ..., s_nu for nu > 0 ...]
    rows      [mean balance, cos(nu theta) balance ..., sin(nu theta) balance ...]

Two independent constructions, used against each other in the tests:

:func:`complex_parts`
    complex exponentials: ``M[n, m] = K_{n-m} + i m w C_{n-m} - m_e n^2 w^2 delta_nm``
    (a Toeplitz "Hill" matrix), converted to the real basis;
:func:`trig_parts`
    products of cosines and sines expanded term by term (as the paper derives its
    eqs. 17-20).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def _complex_series(a: Array, b: Array, p: int) -> dict[int, complex]:
    """``{q: X_q}`` with ``x = sum_q X_q e^{i q theta}``, |q| <= p, from real (a, b)."""
    out = {0: complex(a[0])}
    for q in range(1, min(p, a.size - 1) + 1):
        out[q] = 0.5 * (a[q] - 1j * b[q])
        out[-q] = 0.5 * (a[q] + 1j * b[q])
    return out


def _orders(pos_orders):
    pos = np.asarray(pos_orders, dtype=float)
    has0 = bool(pos.size and pos[0] == 0.0)
    return pos, has0


def complex_parts(pos_orders, k_ab, c_ab, mass: float, p: int) -> tuple[Array, Array, Array]:
    """``(A_K, A_C, A_M)`` from the complex Hill (Toeplitz) matrix.

    Parameters
    ----------
    pos_orders : sequence of float
        Non-negative orders of the basis, increasing (0 first if present); integers or
        half-integers, all of one kind.
    k_ab, c_ab : (a, b) arrays
        Fourier coefficients of stiffness and damping (index 0 the mean).
    mass : float
        m_e.
    p : int
        Highest parameter harmonic kept.
    """
    pos, has0 = _orders(pos_orders)
    nz = pos[pos > 0]
    full = np.concatenate([-nz[::-1], [0.0] if has0 else [], nz])
    kq = _complex_series(np.asarray(k_ab[0]), np.asarray(k_ab[1]), p)
    cq = _complex_series(np.asarray(c_ab[0]), np.asarray(c_ab[1]), p)
    n = full.size
    mk = np.zeros((n, n), complex)
    mc = np.zeros((n, n), complex)
    for i, oi in enumerate(full):
        for j, oj in enumerate(full):
            q = int(round(oi - oj))
            if q in kq:
                mk[i, j] = kq[q]
            if q in cq:
                mc[i, j] = 1j * oj * cq[q]
    mm = np.diag(-mass * full**2).astype(complex)
    # real basis -> complex amplitudes: D_nu = (c - i s)/2, D_-nu = (c + i s)/2, D_0 = c_0
    nb = (1 if has0 else 0) + 2 * nz.size
    t = np.zeros((n, nb), complex)
    idx = {o: i for i, o in enumerate(full)}
    col = 0
    if has0:
        t[idx[0.0], 0] = 1.0
        col = 1
    for r, o in enumerate(nz):
        ic, is_ = col + r, col + nz.size + r
        t[idx[o], ic] = 0.5
        t[idx[o], is_] = -0.5j
        t[idx[-o], ic] = 0.5
        t[idx[-o], is_] = 0.5j

    def real(mat):
        r_ = mat @ t
        rows = []
        if has0:
            rows.append(r_[idx[0.0]].real)
        rows += [2.0 * r_[idx[o]].real for o in nz]
        rows += [-2.0 * r_[idx[o]].imag for o in nz]
        return np.array(rows)

    return real(mk), real(mc), real(mm)


def _trig_mult(pos, has0, pa: Array, pb: Array, p: int) -> Array:
    """Matrix of multiplication by ``pa0 + sum pa_q cos q th + pb_q sin q th`` (real basis)."""
    nz = pos[pos > 0]
    off = 1 if has0 else 0
    nb = off + 2 * nz.size
    cos_i = {0.0: 0} if has0 else {}
    sin_i = {}
    for r, o in enumerate(nz):
        cos_i[float(o)] = off + r
        sin_i[float(o)] = off + nz.size + r
    out = np.zeros((nb, nb))

    def add_cos(freq, col, val):  # val * cos(freq th) -> its coefficient row
        f = abs(freq)
        if f in cos_i:
            out[cos_i[f], col] += val

    def add_sin(freq, col, val):  # val * sin(freq th), sin(-x) = -sin(x)
        if freq == 0:
            return
        f = abs(freq)
        if f in sin_i:
            out[sin_i[f], col] += val * np.sign(freq)

    terms = [(0, pa[0], 0.0)] + [(q, pa[q], pb[q]) for q in range(1, min(p, pa.size - 1) + 1)]
    for o, col in cos_i.items():  # basis function cos(o th)
        for q, aq, bq in terms:
            if q == 0:
                add_cos(o, col, aq)
                continue
            # cos q cos o = (cos(o+q) + cos(o-q))/2 ; sin q cos o = (sin(o+q) - sin(o-q))/2
            add_cos(o + q, col, aq / 2)
            add_cos(o - q, col, aq / 2)
            add_sin(o + q, col, bq / 2)
            add_sin(o - q, col, -bq / 2)
    for o, col in sin_i.items():  # basis function sin(o th)
        for q, aq, bq in terms:
            if q == 0:
                add_sin(o, col, aq)
                continue
            # cos q sin o = (sin(o+q) + sin(o-q))/2 ; sin q sin o = (cos(o-q) - cos(o+q))/2
            add_sin(o + q, col, aq / 2)
            add_sin(o - q, col, aq / 2)
            add_cos(o - q, col, bq / 2)
            add_cos(o + q, col, -bq / 2)
    return out


def _trig_derivative(pos, has0) -> Array:
    """d/dtheta in the real basis: c cos(o th) + s sin(o th) -> o s cos - o c sin."""
    nz = pos[pos > 0]
    off = 1 if has0 else 0
    nb = off + 2 * nz.size
    d = np.zeros((nb, nb))
    for r, o in enumerate(nz):
        ic, is_ = off + r, off + nz.size + r
        d[ic, is_] = o
        d[is_, ic] = -o
    return d


def trig_parts(pos_orders, k_ab, c_ab, mass: float, p: int) -> tuple[Array, Array, Array]:
    """``(A_K, A_C, A_M)`` by expanding products of cosines and sines (see module docstring)."""
    pos, has0 = _orders(pos_orders)
    ka, kb = (np.asarray(x, dtype=float) for x in k_ab)
    ca, cb = (np.asarray(x, dtype=float) for x in c_ab)
    d = _trig_derivative(pos, has0)
    a_k = _trig_mult(pos, has0, ka, kb, p)
    a_c = _trig_mult(pos, has0, ca, cb, p) @ d
    a_m = mass * d @ d
    return a_k, a_c, a_m


def real_vector(pos_orders, a: Array, b: Array) -> Array:
    """Coefficient vector of ``a0 + sum a_o cos o th + b_o sin o th`` in the real basis
    (integer orders; missing orders are zero)."""
    pos, has0 = _orders(pos_orders)
    nz = pos[pos > 0].astype(int)
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)

    def get(arr, i):
        return arr[i] if i < arr.size else 0.0

    head = [get(a, 0)] if has0 else []
    return np.array(head + [get(a, o) for o in nz] + [get(b, o) for o in nz])
