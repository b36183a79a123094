"""Amplitude spectra of sampled mesh-periodic signals (one class for every result)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Spectrum", "amplitude_spectrum"]


@dataclass(frozen=True)
class Spectrum:
    """One-sided amplitude spectrum.

    Attributes
    ----------
    frequency_hz : array
        Frequency of each line, Hz.
    order : array
        The same in orders of the mesh frequency.
    amplitude : array
        Amplitude of each line in the unit of the quantity (a tone ``A cos`` gives ``A``;
        line 0 is the mean).
    quantity : str
        What was analysed (``"delta"``, ``"mesh_force"``, ...).
    unit : str
    window : str
        ``"rect"`` or ``"hann"`` (amplitude-corrected).
    """

    frequency_hz: NDArray[np.float64]
    order: NDArray[np.float64]
    amplitude: NDArray[np.float64]
    quantity: str = "delta"
    unit: str = "m"
    window: str = "rect"

    def at_orders(self, orders: Any) -> NDArray[np.float64]:
        """Amplitudes at the given (integer or half-integer) mesh orders (nearest line)."""
        orders = np.atleast_1d(np.asarray(orders, dtype=float))
        idx = np.array([int(np.argmin(np.abs(self.order - o))) for o in orders])
        return self.amplitude[idx]


def amplitude_spectrum(
    samples: ArrayLike,
    *,
    samples_per_cycle: int,
    mesh_frequency_hz: float,
    window: str = "rect",
    remove_mean: bool = False,
    quantity: str = "delta",
    unit: str = "m",
) -> Spectrum:
    """Spectrum of uniform samples spanning a whole number of mesh cycles.

    With ``window="rect"`` a periodic (or period-n) signal gives exact lines at whole
    (or 1/n) orders. ``"hann"`` is amplitude-corrected (divided by the window's sum) and
    suits growing responses.
    """
    y = np.asarray(samples, dtype=float)
    if remove_mean:
        y = y - np.mean(y)
    n = y.size
    w = np.ones(n) if window == "rect" else np.hanning(n + 1)[:-1]
    amp = np.abs(np.fft.rfft(y * w)) / np.sum(w)
    amp[1:] *= 2.0
    if n % 2 == 0:
        amp[-1] *= 0.5  # the Nyquist line is not folded
    order = np.arange(amp.size) * samples_per_cycle / n
    return Spectrum(
        frequency_hz=order * mesh_frequency_hz,
        order=order,
        amplitude=amp,
        quantity=quantity,
        unit=unit,
        window=window,
    )
