"""Argument checks shared by the LTV analyses (private)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from .pair import GearPair


def check_pair(func: str, pair: Any) -> GearPair:
    if not isinstance(pair, GearPair):
        raise ParameterError(f"{func}(pair)", pair, "a geardyn.GearPair")
    _linear_mesh(f"{func}(pair)", pair)
    return pair


def _linear_mesh(where: str, pair: GearPair) -> None:
    """The exact LTV analyses and harmonic balance are of the linear mesh (no contact loss)."""
    if pair.backlash is not None:
        raise ParameterError(
            f"{where}.backlash",
            pair.backlash,
            "None for this analysis, which is of the linear mesh (the teeth never separate)",
            "pass pair.replace(backlash=None) for the linear-mesh result",
        )


def check_choice(field: str, value: Any, choices: Iterable[str]) -> str:
    choices = tuple(choices)
    if not isinstance(value, str) or value not in choices:
        raise ParameterError(field, value, f"one of {list(choices)}")
    return value


def check_frequencies(field: str, value: Any) -> NDArray[np.float64]:
    """A non-empty 1-D array of finite, strictly positive frequencies (Hz)."""
    allowed = "a non-empty 1-D array of finite frequencies > 0 Hz"
    if isinstance(value, str | bytes):
        raise ParameterError(field, value, allowed)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(field, value, allowed) from None
    arr = np.atleast_1d(arr)
    if arr.ndim != 1 or arr.size == 0:
        raise ParameterError(field, value, allowed)
    bad = ~np.isfinite(arr) | (arr <= 0.0)
    if np.any(bad):
        first = arr[np.argmax(bad)]
        raise ParameterError(field, float(first), allowed, "non-positive or non-finite entry")
    return arr


def check_pairs(func: str, pairs: Any) -> list[GearPair]:
    if isinstance(pairs, GearPair):
        raise ParameterError(f"{func}(pairs)", pairs, "a sequence of geardyn.GearPair")
    try:
        out = list(pairs)
    except TypeError:
        raise ParameterError(f"{func}(pairs)", pairs, "a sequence of geardyn.GearPair") from None
    for i, p in enumerate(out):
        if not isinstance(p, GearPair):
            raise ParameterError(f"{func}(pairs[{i}])", p, "a geardyn.GearPair")
        _linear_mesh(f"{func}(pairs[{i}])", p)
    return out


__all__ = ["check_choice", "check_frequencies", "check_pair", "check_pairs"]
