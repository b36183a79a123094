"""Fourier-series arithmetic shared by the model objects (private).

Series are real, over one period of the mesh phase ``tau`` in [0, 1):
``f(tau) = a[0] + sum_{i>=1} a[i] cos(2 pi i tau) + b[i] sin(2 pi i tau)``, with ``b[0] = 0``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def evaluate(a: ArrayLike, b: ArrayLike, phase: ArrayLike) -> NDArray[np.float64]:
    """Evaluate a series (``a``, ``b`` of equal length, index 0 the mean) at ``phase``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    tau = np.asarray(phase, dtype=float)
    i = np.arange(1, a.size)
    ang = 2.0 * np.pi * np.multiply.outer(tau, i)
    return a[0] + np.cos(ang) @ a[1:] + np.sin(ang) @ b[1:]


def derivative(a: ArrayLike, b: ArrayLike, phase: ArrayLike) -> NDArray[np.float64]:
    """d f / d tau of a series at ``phase`` (multiply by ``1/t_c`` for a time rate)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    tau = np.asarray(phase, dtype=float)
    i = np.arange(1, a.size)
    w = 2.0 * np.pi * i
    ang = 2.0 * np.pi * np.multiply.outer(tau, i)
    return np.cos(ang) @ (w * b[1:]) - np.sin(ang) @ (w * a[1:])


def piecewise_linear(
    knots: ArrayLike, start: ArrayLike, end: ArrayLike, harmonics: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact Fourier coefficients of a periodic piecewise-linear function.

    Parameters
    ----------
    knots : array, shape (n + 1,)
        Increasing phases ``0 = s_0 < s_1 < ... < s_n = 1`` bounding the segments.
    start, end : array, shape (n,)
        Values at the start (right limit at ``s_j``) and at the end (left limit at
        ``s_{j+1}``) of each segment; the function may jump at the knots.
    harmonics : int
        Highest harmonic returned.

    Returns
    -------
    a, b : arrays of length ``harmonics + 1``
    """
    s = np.asarray(knots, dtype=float)
    f0 = np.asarray(start, dtype=float)
    f1 = np.asarray(end, dtype=float)
    s0, s1 = s[:-1], s[1:]
    width = s1 - s0
    slope = np.divide(f1 - f0, width, out=np.zeros_like(f0), where=width > 0)
    alpha = f0 - slope * s0
    a = np.zeros(harmonics + 1)
    b = np.zeros(harmonics + 1)
    a[0] = np.sum(0.5 * (f0 + f1) * width)
    for k in range(1, harmonics + 1):
        w = 2.0 * np.pi * k
        c1, c0 = np.cos(w * s1), np.cos(w * s0)
        n1, n0 = np.sin(w * s1), np.sin(w * s0)
        int_cos = alpha * (n1 - n0) / w + slope * ((s1 * n1 - s0 * n0) / w + (c1 - c0) / w**2)
        int_sin = -alpha * (c1 - c0) / w + slope * (-(s1 * c1 - s0 * c0) / w + (n1 - n0) / w**2)
        a[k] = 2.0 * np.sum(int_cos)
        b[k] = 2.0 * np.sum(int_sin)
    return a, b


def pad(a: ArrayLike, b: ArrayLike, harmonics: int) -> tuple[NDArray, NDArray]:
    """Truncate or zero-pad a series to ``harmonics`` (length ``harmonics + 1``)."""
    a = np.asarray(a, dtype=float)[: harmonics + 1]
    b = np.asarray(b, dtype=float)[: harmonics + 1]
    out_a = np.zeros(harmonics + 1)
    out_b = np.zeros(harmonics + 1)
    out_a[: a.size] = a
    out_b[: b.size] = b
    out_b[0] = 0.0
    return out_a, out_b
