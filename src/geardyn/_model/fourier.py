"""Fourier coefficients of the mesh parameters (the paper's Table 2, eqs. 13-15).

Two methods:

``"closed_form"``
    Exact expressions. The rectangular stiffness and its damping are piecewise
    constant (eq. 13); with a piecewise-constant friction law (Coulomb, none) the
    friction term is piecewise linear in time between the breakpoints of the cycle
    (eqs. 14-15), whose Fourier integrals are elementary. The static TE is given
    as a series.
``"fft"``
    Any model: cell averages of the function over ``samples`` equal cells (exact
    Gauss-Legendre quadrature of each cell, split at the breakpoints of the cycle),
    an FFT, and division by the sinc response of the averaging. The error falls as
    ``(h / samples)^2`` for harmonic ``h`` wherever the jumps are.

``"auto"`` (default) takes the closed form where it exists and the FFT elsewhere.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError, check_int
from . import series as _series
from .mesh import MeshCycle
from .pair import GearPair

__all__ = ["MeshFourier", "mesh_fourier"]

Pair = tuple[NDArray[np.float64], NDArray[np.float64]]
_METHODS = ("auto", "closed_form", "fft")
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(3)


@dataclass(frozen=True)
class MeshFourier:
    """Fourier coefficients of the periodic mesh parameters, SI units.

    Each quantity is a pair ``(a, b)`` of arrays of length ``harmonics + 1``:
    ``x(t) = a[0] + sum_i a[i] cos(i w t) + b[i] sin(i w t)``, ``b[0] = 0``, with
    ``w = 2 pi f_mesh`` and ``t = 0`` the entry of a new tooth pair.

    Attributes
    ----------
    stiffness : (a, b)
        Mesh stiffness k(t), N/m.
    damping : (a, b)
        Mesh damping c(t), N s/m.
    static_te : (a, b)
        Static transmission error eps(t), m.
    friction : (a, b)
        Friction term f(t) of the DTE equation (eq. 7), N.
    mean_load : float
        Mean load term T_eq / J_b, N.
    methods : dict
        Method used for each quantity ("closed_form" or "fft").
    """

    harmonics: int
    stiffness: Pair
    damping: Pair
    static_te: Pair
    friction: Pair
    mean_load: float
    methods: dict[str, str] = field(default_factory=dict)

    def table(self) -> str:
        """A text table in the layout of the paper's Table 2 (MN/m, N s/m, um, N)."""
        cols = [
            ("k (MN/m)", self.stiffness, 1e-6),
            ("c (N s/m)", self.damping, 1.0),
            ("eps (um)", self.static_te, 1e6),
            ("f (N)", self.friction, 1.0),
        ]
        head = f"{'harmonic':>9}" + "".join(f"{'a_' + n:>15}{'b_' + n:>15}" for n, _, _ in cols)
        lines = [head]
        for i in range(self.harmonics + 1):
            row = f"{('mean' if i == 0 else str(i)):>9}"
            for _, (a, b), s in cols:
                bi = "" if i == 0 else f"{b[i] * s:.4g}"
                row += f"{a[i] * s:>15.4g}{bi:>15}"
            lines.append(row)
        return "\n".join(lines)

    def as_dict(self) -> dict[str, object]:
        """Plain data (lists), e.g. for JSON."""
        out: dict[str, object] = {"harmonics": self.harmonics, "mean_load": self.mean_load}
        for name in ("stiffness", "damping", "static_te", "friction"):
            a, b = getattr(self, name)
            out[name] = {"a": list(map(float, a)), "b": list(map(float, b))}
        out["methods"] = dict(self.methods)
        return out


def mesh_fourier(
    pair: GearPair, harmonics: int = 3, *, method: str = "auto", samples: int = 2**16
) -> MeshFourier:
    """Fourier coefficients of stiffness, damping, static TE and friction of ``pair``.

    Parameters
    ----------
    pair : GearPair
    harmonics : int
        Highest mesh harmonic (>= 0); arrays have length ``harmonics + 1``.
    method : {"auto", "closed_form", "fft"}
        See the module docstring. ``"closed_form"`` raises :class:`ParameterError`
        for a quantity without a closed form (e.g. arctan friction).
    samples : int
        Number of cells of the FFT method (>= 4 * (harmonics + 1)).

    Returns
    -------
    MeshFourier
    """
    harmonics = check_int("mesh_fourier(harmonics)", harmonics, lo=0)
    if method not in _METHODS:
        raise ParameterError("mesh_fourier(method)", method, f"one of {list(_METHODS)}")
    samples = check_int("mesh_fourier(samples)", samples, lo=4 * (harmonics + 1))
    cyc = MeshCycle(pair)
    tc = cyc.t_c
    funcs: dict[str, Callable[[NDArray], NDArray]] = {
        "stiffness": lambda tau: cyc.stiffness(tau * tc),
        "damping": lambda tau: cyc.damping(tau * tc),
        "static_te": lambda tau: cyc.static_te(tau * tc),
        "friction": lambda tau: cyc.friction_term(tau * tc),
    }
    closed = _closed_forms(cyc, harmonics)
    out: dict[str, Pair] = {}
    methods: dict[str, str] = {}
    for name, fn in funcs.items():
        if method != "fft" and name in closed:
            out[name] = closed[name]
            methods[name] = "closed_form"
        elif method == "closed_form":
            raise ParameterError(
                "mesh_fourier(method)",
                method,
                "'auto' or 'fft' for this pair",
                f"no closed form for {name} with {type(pair.stiffness).__name__} stiffness "
                f"and {type(pair.friction).__name__} friction",
            )
        else:
            out[name] = fft_coefficients(fn, harmonics, samples, cyc.breakpoints)
            methods[name] = "fft"
    return MeshFourier(
        harmonics=harmonics,
        mean_load=cyc.mean_load_term(),
        methods=methods,
        **out,
    )


def _closed_forms(cyc: MeshCycle, harmonics: int) -> dict[str, Pair]:
    p = cyc.pair
    out: dict[str, Pair] = {
        "stiffness": p.stiffness.fourier(harmonics, p.contact_ratio),
        "static_te": p.static_te.fourier(harmonics),
    }
    knots = np.r_[np.asarray(cyc.breakpoints), 1.0]
    tc = cyc.t_c

    def linear_pieces(fn: Callable[[NDArray], NDArray]) -> Pair:
        # exact for functions linear within each segment: two interior samples fix the line
        s0, s1 = knots[:-1], knots[1:]
        w = s1 - s0
        u, v = s0 + 0.25 * w, s0 + 0.75 * w
        fu, fv = fn(u), fn(v)
        start = fu - (fv - fu) * 0.5
        end = fv + (fv - fu) * 0.5
        return _series.piecewise_linear(knots, start, end, harmonics)

    if p.stiffness.piecewise_constant:
        out["damping"] = linear_pieces(lambda tau: cyc.damping(tau * tc))
    if p.friction.piecewise_constant:
        out["friction"] = linear_pieces(lambda tau: cyc.friction_term(tau * tc))
    return out


def fft_coefficients(
    fn: Callable[[NDArray], NDArray],
    harmonics: int,
    samples: int,
    breakpoints: tuple[float, ...] = (),
) -> Pair:
    """Fourier coefficients of a 1-periodic function of the phase by cell-averaged FFT.

    Parameters
    ----------
    fn : callable
        Vectorised ``f(tau)``; it is only evaluated strictly inside smooth pieces.
    harmonics : int
        Highest harmonic returned.
    samples : int
        Number of equal cells ``N``.
    breakpoints : tuple of float
        Phases in [0, 1) where ``f`` may jump or kink.

    Returns
    -------
    a, b : arrays of length ``harmonics + 1``
    """
    n = samples
    h = 1.0 / n
    edges = (np.arange(n + 1) - 0.5) * h  # cell j = [tau_j - h/2, tau_j + h/2], tau_j = j h
    bp = np.mod(np.asarray(breakpoints, dtype=float) + 0.5 * h, 1.0) - 0.5 * h
    all_edges = np.unique(np.concatenate([edges, bp]))
    lo, hi = all_edges[:-1], all_edges[1:]
    half = 0.5 * (hi - lo)
    mid = 0.5 * (hi + lo)
    nodes = mid[:, None] + half[:, None] * _GAUSS_X[None, :]
    vals = np.asarray(fn(nodes.ravel()), dtype=float).reshape(nodes.shape)
    integral = (vals @ _GAUSS_W) * half
    cell = np.clip(np.floor((mid + 0.5 * h) * n).astype(np.int64), 0, n - 1)
    avg = np.bincount(cell, weights=integral, minlength=n) / h
    spec = np.fft.rfft(avg)[: harmonics + 1] / n
    k = np.arange(harmonics + 1)
    spec = spec / np.sinc(k / n)
    a = 2.0 * spec.real
    b = -2.0 * spec.imag
    a[0] = spec[0].real
    b[0] = 0.0
    return a, b
