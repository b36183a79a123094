"""How the figures write their data (private): every variable with units and a long name,
statuses and Floquet kinds in the one encoding of :mod:`geardyn.datasets`."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import datasets
from ..analyses import KINDS
from ..codes import OrbitVerdict

__all__ = ["var", "status_var", "kind_var", "verdict_var", "TOOTH_PAIR"]


def var(dims: Any, values: Any, units: str, long_name: str, **extra: Any) -> tuple:
    """A variable ``(dims, values, attrs)`` for ``xarray.Dataset``."""
    return (dims, values, {"units": units, "long_name": long_name, **extra})


def status_var(dims: Any, statuses: Any, long_name: str) -> tuple:
    """Statuses (names or :class:`~geardyn.Status` members) as a categorical variable."""
    codes, attrs = datasets.encode(statuses, datasets.STATUS_NAMES)
    return (dims, codes, {"long_name": long_name, **attrs})


def kind_var(dims: Any, kinds: Any, long_name: str) -> tuple:
    """Floquet kinds (names) as a categorical variable."""
    codes, attrs = datasets.encode(kinds, KINDS)
    return (dims, codes, {"long_name": long_name, **attrs})


def verdict_var(dims: Any, verdicts: Any, long_name: str) -> tuple:
    """Periodic-orbit verdicts (names; "" where none was computed) as a categorical variable."""
    codes, attrs = datasets.encode(verdicts, OrbitVerdict.labels(), missing="")
    return (dims, codes, {"long_name": long_name, **attrs})


#: the tooth-pair coordinate of the figures' (time, tooth_pair) variables
TOOTH_PAIR = var(
    "tooth_pair", np.array([1, 2]), "1", "tooth pair (1: older, leaves at t_a; 2: enters at t = 0)"
)
