"""Sub-harmonic (period-doubling) instability by harmonic balance (paper eqs. 19-20).

At the boundary of a period-doubling zone the LTV equation has a solution of twice
the mesh period made of half-order harmonics only,

    delta_u = sum_{i=1}^{n} c_i cos((i - 1/2) w t) + d_i sin((i - 1/2) w t),

so the homogeneous balance ``K_u(w) (c, d) = 0`` (eq. 19) has a non-trivial solution:
``det K_u(w) = 0``. The paper keeps n = 2 terms (0.5 w and 1.5 w) and the parameter
series to 3 harmonics (eq. 20); geardyn builds ``K_u`` for any number of terms from the
same Galerkin machinery as the harmonic balance (:mod:`geardyn._hb.hill`, complex
exponentials with half-integer orders; P defaults to ``2 n - 1``, the full coupling).

``form="printed"`` evaluates eq. (20) exactly as printed in the paper (n = 2, P = 3).
It differs from the derivation in the damping terms of its upper-right block (the
cosine balances against the sine unknowns): the print repeats there the transpose of
the lower-left block, so ``-w c_0/2`` appears where the derivation gives ``+w c_0/2``
and the ``a_c`` terms carry the wrong signs and factors. Without damping the two agree.
See docs/ltv.md for the entry-by-entry comparison.

The determinant of an n-term matrix has the units (N/m)^(2n) and spans many decades;
geardyn reports it normalised by ``prod_i (k_0 + m_e nu_i^2 w^2)^2``, a positive scale
of the diagonal, so its sign (and zero crossings) are those of ``det K_u`` and its
magnitude is O(1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._model.fourier import mesh_fourier
from .._model.pair import GearPair
from .._model.validate import check_choice, check_frequencies, check_pair
from ..errors import ParameterError, check_int, checked_keywords
from . import hill as _hill

__all__ = ["SubharmonicDeterminant", "subharmonic_determinant"]

_FORMS = ("derived", "printed")


@dataclass(frozen=True)
class SubharmonicDeterminant:
    """``det K_u`` over a set of mesh frequencies.

    Attributes
    ----------
    frequencies : array (n,)
        Mesh frequencies f_0, Hz.
    determinant : array (n,)
        Normalised determinant (see the module docstring); negative inside the
        approximate period-doubling zones.
    scale : array (n,)
        The normalisation ``prod (k_0 + m_e nu_i^2 w^2)^2``, (N/m)^(2 terms); the raw
        determinant is ``determinant * scale``.
    terms : int
        Number of half-order terms n.
    parameter_harmonics : int
    form : str
        "derived" or "printed".
    """

    frequencies: NDArray[np.float64]
    determinant: NDArray[np.float64]
    scale: NDArray[np.float64]
    terms: int
    parameter_harmonics: int
    form: str
    _evaluate: Any = field(repr=False, compare=False, default=None)

    @property
    def raw(self) -> NDArray[np.float64]:
        """``det K_u`` in (N/m)^(2 terms)."""
        return self.determinant * self.scale

    def value(self, mesh_freq_hz: Any) -> NDArray[np.float64]:
        """Normalised determinant at other frequencies (Hz)."""
        f = check_frequencies("SubharmonicDeterminant.value(mesh_freq_hz)", mesh_freq_hz)
        return self._evaluate(f)[0]

    def crossings(self) -> NDArray[np.float64]:
        """Frequencies (Hz) where the determinant changes sign between grid points,
        refined by Brent's method to 1e-9 relative: the instability boundaries."""
        from scipy import optimize  # deferred: scipy.optimize costs ~0.3 s to import

        d = self.determinant
        f = self.frequencies
        idx = np.nonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[0]
        out = []
        for i in idx:
            out.append(
                optimize.brentq(
                    lambda x: float(self._evaluate(np.array([x]))[0][0]),
                    f[i],
                    f[i + 1],
                    xtol=1e-12,
                    rtol=1e-10,
                )  # fmt: skip
            )
        exact0 = f[d == 0.0]
        return np.sort(np.concatenate([np.asarray(out, dtype=float), exact0]))

    def zones(self) -> NDArray[np.float64]:
        """Intervals (Hz), shape (m, 2), where the determinant is negative (the
        approximate period-doubling zones); an interval open at an end of the grid
        is cut there."""
        f = self.frequencies
        cr = list(self.crossings())
        neg0 = self.determinant[0] < 0
        bounds = ([f[0]] if neg0 else []) + cr
        if len(bounds) % 2:
            bounds.append(f[-1])
        return np.asarray(bounds, dtype=float).reshape(-1, 2)


def _printed_ku(mf, mass: float, w: NDArray[np.float64]) -> NDArray[np.float64]:
    """The paper's eq. (20) as printed, shape (n, 4, 4); unknowns (c1, c2, d1, d2)."""
    ak, bk = mf.stiffness
    ac, bc = mf.damping
    k0, c0 = ak[0], ac[0]
    m = mass
    o = w
    z = np.zeros((w.size, 4, 4))
    z[:, 0, 0] = -(o**2) * m / 4 - o * bc[1] / 4 + k0 + ak[1] / 2
    z[:, 0, 1] = -3 * o * bc[1] / 4 - 3 * o * bc[2] / 4 + ak[1] / 2 + ak[2] / 2
    z[:, 1, 0] = -o * bc[1] / 4 - o * bc[2] / 4 + ak[1] / 2 + ak[2] / 2
    z[:, 1, 1] = -9 * o**2 * m / 4 - 3 * o * bc[3] / 4 + k0 + ak[3] / 2
    z[:, 2, 0] = -o * c0 / 2 + o * ac[1] / 4 + bk[1] / 2
    z[:, 2, 1] = -3 * o * ac[1] / 4 + 3 * o * ac[2] / 4 - bk[1] / 2 + bk[2] / 2
    z[:, 3, 0] = o * ac[2] / 4 - o * ac[1] / 4 + bk[1] / 2 + bk[2] / 2
    z[:, 3, 1] = -3 * o * c0 / 2 + 3 * o * ac[3] / 4 + bk[3] / 2
    # K_2 (columns d1, d2)
    z[:, 0, 2] = -o * c0 / 2 + o * ac[1] / 4 + bk[1] / 2
    z[:, 0, 3] = o * ac[2] / 4 - o * ac[1] / 4 + bk[1] / 2 + bk[2] / 2
    z[:, 1, 2] = -3 * o * ac[1] / 4 + 3 * o * ac[2] / 4 - bk[1] / 2 + bk[2] / 2
    z[:, 1, 3] = -3 * o * c0 / 2 + 3 * o * ac[3] / 4 + bk[3] / 2
    z[:, 2, 2] = -(o**2) * m / 4 + o * bc[1] / 4 + k0 - ak[1] / 2
    z[:, 2, 3] = -3 * o * bc[1] / 4 + 3 * o * bc[2] / 4 + ak[1] / 2 - ak[2] / 2
    z[:, 3, 2] = o * bc[1] / 4 + o * bc[2] / 4 + ak[1] / 2 - ak[2] / 2
    z[:, 3, 3] = -9 * o**2 * m / 4 + 3 * o * bc[3] / 4 + k0 - ak[3] / 2
    return z


def subharmonic_matrix_parts(pair: GearPair, terms: int, parameter_harmonics: int):
    """``(A_K, A_C, A_M)`` of the derived K_u: ``K_u(w) = A_K + w A_C + w^2 A_M``."""
    mf = mesh_fourier(pair, harmonics=max(parameter_harmonics, 1))
    orders = np.arange(terms) + 0.5
    return _hill.complex_parts(
        orders, mf.stiffness, mf.damping, pair.equivalent_mass, parameter_harmonics
    )


@checked_keywords
def subharmonic_determinant(
    pair: GearPair,
    *,
    mesh_freq_hz: Any,
    terms: int = 2,
    parameter_harmonics: int | None = None,
    form: str = "derived",
) -> SubharmonicDeterminant:
    """Normalised ``det K_u`` of the sub-harmonic balance (paper eqs. 19-20).

    Parameters
    ----------
    pair : GearPair
        Its speed is ignored.
    mesh_freq_hz : array_like
        Mesh frequencies f_0 (Hz, finite, > 0).
    terms : int
        Half-order terms n >= 1 (orders 0.5, 1.5, ..., n - 0.5); the paper uses 2.
    parameter_harmonics : int, optional
        Harmonics of k and c kept (default ``2 n - 1``; the paper's 3 for n = 2).
    form : {"derived", "printed"}
        ``"printed"``: eq. (20) as printed (needs n = 2, P = 3).

    Returns
    -------
    SubharmonicDeterminant
    """
    check_pair("subharmonic_determinant", pair)
    freqs = check_frequencies("subharmonic_determinant(mesh_freq_hz)", mesh_freq_hz)
    terms = check_int("subharmonic_determinant(terms)", terms, lo=1)
    p = (
        2 * terms - 1
        if parameter_harmonics is None
        else check_int("subharmonic_determinant(parameter_harmonics)", parameter_harmonics, lo=0)
    )
    check_choice("subharmonic_determinant(form)", form, _FORMS)
    mass = pair.equivalent_mass
    k0 = pair.mean_stiffness
    nus = np.arange(terms) + 0.5
    if form == "printed":
        if terms != 2 or p != 3:
            raise ParameterError(
                "subharmonic_determinant(form)",
                form,
                "'derived' unless terms = 2 and parameter_harmonics = 3",
                "the printed eq. (20) exists only for the paper's two terms",
            )
        mf = mesh_fourier(pair, harmonics=3)

        def matrices(w):
            return _printed_ku(mf, mass, w)

    else:
        a_k, a_c, a_m = subharmonic_matrix_parts(pair, terms, p)

        def matrices(w):
            return a_k[None] + w[:, None, None] * a_c[None] + (w**2)[:, None, None] * a_m[None]

    def evaluate(f):
        w = 2.0 * np.pi * np.asarray(f, dtype=float)
        scale = np.prod((k0 + mass * np.outer(w**2, nus**2)) ** 2, axis=1)
        diag = (k0 + mass * np.outer(w**2, nus**2))[:, :, None]
        # normalise row by row (each cos/sin row by its order's scale): det / scale
        dscale = np.concatenate([diag, diag], axis=1)
        det = np.linalg.det(matrices(w) / dscale)
        return det, scale

    det, scale = evaluate(freqs)
    return SubharmonicDeterminant(
        frequencies=freqs,
        determinant=det,
        scale=scale,
        terms=terms,
        parameter_harmonics=p,
        form=form,
        _evaluate=evaluate,
    )
