"""Mesh stiffness models k(tau) over one mesh cycle.

The mesh phase ``tau = t / t_c`` runs over [0, 1); ``tau = 0`` is the instant a
new tooth pair enters contact. Every model implements :class:`StiffnessModel`:

:class:`Rectangular`   the paper's pulse: ``k_max`` while two pairs are in contact
                       (``tau < Gamma - 1``), ``k_max / k_ratio`` otherwise.
:class:`FourierSeries` ``k = mean + sum a_i cos(i w t) + b_i sin(i w t)`` (e.g. from
                       a finite-element tooth-contact analysis).
:class:`Sampled`       one mesh cycle of equally spaced samples, periodic linear
                       interpolation.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._model import series as _series
from .errors import ParameterError, check_real, from_table

__all__ = ["StiffnessModel", "Rectangular", "FourierSeries", "Sampled", "from_dict", "MODELS"]


class StiffnessModel(abc.ABC):
    """Base class of mesh stiffness models.

    Contract: :meth:`values` is vectorised over the phase, periodic with period 1
    and strictly positive; :meth:`breakpoints` lists every phase in [0, 1) where k
    or its slope jumps (solvers step onto these); :meth:`fourier` returns exact
    coefficients. ``contact_ratio`` is passed by the gear pair; models that do not
    depend on it ignore it.
    """

    #: Short name used in TOML files and ``to_dict`` (a key of :data:`MODELS`).
    model: ClassVar[str]
    #: The parameter keys of ``to_dict`` / ``from_dict`` besides ``model``.
    keys: ClassVar[tuple[str, ...]] = ()
    #: True if k is constant between breakpoints (the exact LTV solution applies).
    piecewise_constant: ClassVar[bool] = False

    @abc.abstractmethod
    def values(self, phase: ArrayLike, contact_ratio: float) -> NDArray[np.float64]:
        """Stiffness at mesh phase ``phase`` (any real; wrapped), N/m."""

    @abc.abstractmethod
    def breakpoints(self, contact_ratio: float) -> tuple[float, ...]:
        """Phases in [0, 1) where k or dk/dtau is discontinuous."""

    @abc.abstractmethod
    def fourier(self, harmonics: int, contact_ratio: float) -> tuple[NDArray, NDArray]:
        """Exact Fourier coefficients ``(a, b)``, length ``harmonics + 1``, N/m."""

    def mean(self, contact_ratio: float) -> float:
        """Mean stiffness over the cycle, N/m."""
        return float(self.fourier(0, contact_ratio)[0][0])

    def bounds(self, contact_ratio: float) -> tuple[float, float]:
        """(min, max) of k over the cycle, N/m."""
        tau = np.linspace(0.0, 1.0, 4097)[:-1]
        tau = np.concatenate([tau, np.asarray(self.breakpoints(contact_ratio))])
        k = self.values(tau, contact_ratio)
        return float(k.min()), float(k.max())

    @abc.abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """Plain-dict description (``{"model": ..., **parameters}``)."""


@dataclass(frozen=True)
class Rectangular(StiffnessModel):
    """Rectangular-pulse mesh stiffness (paper Figure 2(b), eq. 13).

    Parameters
    ----------
    k_max : float
        Stiffness with two tooth pairs in contact, N/m, > 0.
    k_ratio : float
        ``k_max / k_min`` >= 1 (1 gives a constant stiffness).
    """

    k_max: float = 7.20e8
    k_ratio: float = 1.667
    model: ClassVar[str] = "rectangular"
    keys: ClassVar[tuple[str, ...]] = ("k_max", "k_ratio")
    piecewise_constant: ClassVar[bool] = True

    def __post_init__(self) -> None:
        k = check_real("Rectangular.k_max", self.k_max, lo=0.0, lo_open=True)
        r = check_real("Rectangular.k_ratio", self.k_ratio, lo=1.0)
        object.__setattr__(self, "k_max", k)
        object.__setattr__(self, "k_ratio", r)

    @property
    def k_min(self) -> float:
        """Stiffness with one tooth pair in contact, N/m."""
        return self.k_max / self.k_ratio

    def values(self, phase, contact_ratio):
        tau = np.mod(np.asarray(phase, dtype=float), 1.0)
        return np.where(tau < contact_ratio - 1.0, self.k_max, self.k_min)

    def breakpoints(self, contact_ratio):
        ta = contact_ratio - 1.0
        return (0.0,) if ta <= 0.0 or ta >= 1.0 else (0.0, ta)

    def fourier(self, harmonics, contact_ratio):
        ta = contact_ratio - 1.0
        dk = self.k_max - self.k_min
        a = np.zeros(harmonics + 1)
        b = np.zeros(harmonics + 1)
        a[0] = self.k_max * ta + self.k_min * (1.0 - ta)  # eq. (13a), (21)
        i = np.arange(1, harmonics + 1)
        a[1:] = dk / (np.pi * i) * np.sin(2 * np.pi * i * ta)  # eq. (13b)
        b[1:] = dk / (np.pi * i) * (1.0 - np.cos(2 * np.pi * i * ta))  # eq. (13c)
        return a, b

    def bounds(self, contact_ratio):
        if contact_ratio <= 1.0:
            return self.k_min, self.k_min
        if contact_ratio >= 2.0:
            return self.k_max, self.k_max
        return self.k_min, self.k_max

    def to_dict(self):
        return {"model": self.model, "k_max": self.k_max, "k_ratio": self.k_ratio}


def _as_tuple(name: str, values: Any, *, min_len: int = 0) -> tuple[float, ...]:
    try:
        arr = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ParameterError(name, values, "a sequence of finite numbers") from None
    if arr.size < min_len or not np.all(np.isfinite(arr)):
        raise ParameterError(
            name, values, f"a sequence of at least {min_len} finite numbers"
        ) from None
    return tuple(float(x) for x in arr)


@dataclass(frozen=True)
class FourierSeries(StiffnessModel):
    """Mesh stiffness given by its Fourier series.

    ``k(t) = mean + sum_{i=1}^{n} a[i-1] cos(i w t) + b[i-1] sin(i w t)``, ``w`` the
    mesh frequency in rad/s.

    Parameters
    ----------
    mean : float
        Mean stiffness, N/m, > 0.
    a, b : sequence of float
        Cosine and sine amplitudes of harmonics 1..n, N/m (``b`` may be shorter;
        missing terms are zero). k must stay positive over the cycle.
    """

    mean_value: float = 5.567e8
    a: tuple[float, ...] = ()
    b: tuple[float, ...] = ()
    model: ClassVar[str] = "fourier"
    keys: ClassVar[tuple[str, ...]] = ("mean", "a", "b")

    def __init__(self, mean: float, a: ArrayLike = (), b: ArrayLike = ()) -> None:
        object.__setattr__(
            self, "mean_value", check_real("FourierSeries.mean", mean, lo=0.0, lo_open=True)
        )
        a_t = _as_tuple("FourierSeries.a", a)
        b_t = _as_tuple("FourierSeries.b", b)
        n = max(len(a_t), len(b_t))
        object.__setattr__(self, "a", a_t + (0.0,) * (n - len(a_t)))
        object.__setattr__(self, "b", b_t + (0.0,) * (n - len(b_t)))
        kmin = self.bounds(1.5)[0]
        if kmin <= 0:
            raise ParameterError(
                "FourierSeries.a/b",
                (self.a, self.b),
                "harmonics small enough that k(t) > 0 over the whole cycle",
                f"min k = {kmin:.3g} N/m",
            )

    @property
    def harmonics(self) -> int:
        """Number of harmonics n."""
        return len(self.a)

    def _ab(self) -> tuple[NDArray, NDArray]:
        return np.r_[self.mean_value, self.a], np.r_[0.0, self.b]

    def values(self, phase, contact_ratio):
        a, b = self._ab()
        return _series.evaluate(a, b, phase)

    def breakpoints(self, contact_ratio):
        return (0.0,)

    def fourier(self, harmonics, contact_ratio):
        a, b = self._ab()
        return _series.pad(a, b, harmonics)

    def bounds(self, contact_ratio):
        tau = np.linspace(0.0, 1.0, max(4096, 64 * self.harmonics), endpoint=False)
        k = self.values(tau, contact_ratio)
        return float(k.min()), float(k.max())

    def to_dict(self):
        return {"model": self.model, "mean": self.mean_value, "a": list(self.a), "b": list(self.b)}


@dataclass(frozen=True)
class Sampled(StiffnessModel):
    """Mesh stiffness sampled over one mesh cycle, periodic linear interpolation.

    Parameters
    ----------
    values : sequence of float
        ``n >= 2`` samples ``k(j t_c / n)``, ``j = 0..n-1``, N/m, all > 0. The
        interpolation is linear between samples and wraps from the last sample to
        the first; it passes through every sample exactly.
    """

    samples: tuple[float, ...] = ()
    model: ClassVar[str] = "sampled"
    keys: ClassVar[tuple[str, ...]] = ("values",)

    def __init__(self, values: ArrayLike) -> None:
        s = _as_tuple("Sampled.values", values, min_len=2)
        if min(s) <= 0:
            raise ParameterError("Sampled.values", values, "samples all > 0 N/m")
        object.__setattr__(self, "samples", s)

    def _knots(self) -> tuple[NDArray, NDArray]:
        v = np.asarray(self.samples)
        n = v.size
        return np.arange(n + 1) / n, np.r_[v, v[0]]

    def values(self, phase, contact_ratio):
        knots, vals = self._knots()
        tau = np.mod(np.asarray(phase, dtype=float), 1.0)
        return np.interp(tau, knots, vals)

    def breakpoints(self, contact_ratio):
        n = len(self.samples)
        return tuple(j / n for j in range(n))

    def fourier(self, harmonics, contact_ratio):
        knots, vals = self._knots()
        return _series.piecewise_linear(knots, vals[:-1], vals[1:], harmonics)

    def bounds(self, contact_ratio):
        return min(self.samples), max(self.samples)

    def to_dict(self):
        return {"model": self.model, "values": list(self.samples)}


#: The stiffness models by name ("rectangular", "fourier", "sampled"): the one list of
#: model names (TOML files, ``to_dict``).
MODELS: dict[str, type[StiffnessModel]] = {
    cls.model: cls for cls in (Rectangular, FourierSeries, Sampled)
}


def from_dict(d: dict[str, Any], *, where: str = "stiffness") -> StiffnessModel:
    """Build a model from ``{"model": name, **parameters}`` (as written by ``to_dict``)."""
    return from_table(d, "model", MODELS, where, lambda cls: cls.keys)
