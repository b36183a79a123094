"""Sweep descriptions in TOML, for ``geardyn sweep sweep.toml``.

Example::

    analyses = ["floquet", "ltv", "nltv"]

    [pair]                       # a GearPair, as for `geardyn mesh`
    preset = "vaishya_singh_2001"
    damping_ratio = 0.01

    [axes]                       # first axis varies slowest
    contact_ratio = { start = 1.1, stop = 1.9, num = 100 }
    speed_rpm = { start = 500, stop = 14000, num = 200 }
    # mu0 = [0.0, 0.05, 0.1]     # or explicit values; spacing = "log" for geometric

    [settings.nltv]              # settings of an analysis (its dataclass fields)
    cycles = 300

    [output]
    store = "map.zarr"           # relative to the TOML file

    [backend]
    scheduler = "local"          # omit for in-process; or "tcp://host:8786"
    chunk_size = 256
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import analyses as _analyses
from .._model.pair import GearPair
from ..errors import ConfigError, ParameterError

__all__ = ["SweepFile", "load"]

_TOP = ("analyses", "pair", "axes", "settings", "output", "backend")


@dataclass
class SweepFile:
    """A parsed sweep description (arguments of :func:`geardyn.sweep`)."""

    pair: GearPair
    analyses: list[_analyses.Analysis]
    axes: dict[str, np.ndarray]
    store: Path | None = None
    scheduler: Any = None
    chunk_size: int = 256
    extra: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_toml(cls, path: str | Path) -> SweepFile:
        """Read a sweep description (the format of this module's docstring)."""
        return load(path)


def _axis(where: str, spec: Any) -> np.ndarray:
    if isinstance(spec, list):
        return np.asarray(spec, dtype=float)
    if not isinstance(spec, dict):
        raise ConfigError(where, spec, "a list of values or {start, stop, num[, spacing]}")
    for key in spec:
        if key not in ("start", "stop", "num", "spacing"):
            raise ConfigError(f"{where}.{key}", spec[key], "one of start, stop, num, spacing")
    try:
        start, stop, num = float(spec["start"]), float(spec["stop"]), int(spec["num"])
    except (KeyError, TypeError, ValueError):
        raise ConfigError(where, spec, "numbers start, stop and an integer num >= 1") from None
    if num < 1:
        raise ConfigError(f"{where}.num", num, "an integer >= 1")
    spacing = spec.get("spacing", "linear")
    if spacing == "linear":
        return np.linspace(start, stop, num)
    if spacing == "log":
        if start <= 0 or stop <= 0:
            raise ConfigError(where, spec, "start, stop > 0 for spacing = 'log'")
        return np.geomspace(start, stop, num)
    raise ConfigError(f"{where}.spacing", spacing, "'linear' or 'log'")


def load(path: str | Path) -> SweepFile:
    """Parse a sweep TOML file; errors name the key and the problem."""
    path = Path(path)
    name = path.name
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(name, None, "valid TOML", str(exc)) from None
    for key in data:
        if key not in _TOP:
            raise ConfigError(f"{name}.{key}", data[key], f"one of {list(_TOP)}")
    pair_data = data.get("pair", {"preset": "vaishya_singh_2001"})
    if not isinstance(pair_data, dict):
        raise ConfigError(f"{name}.pair", pair_data, "a table")
    try:
        pair = GearPair.from_dict(pair_data, where=f"{name}.pair")
    except ConfigError:
        raise
    except ParameterError as exc:
        raise ConfigError(f"{name}.pair: {exc.field}", exc.value, exc.allowed) from None
    axes_data = data.get("axes")
    if not isinstance(axes_data, dict) or not axes_data:
        raise ConfigError(f"{name}.axes", axes_data, "a table with at least one axis")
    axes = {k: _axis(f"{name}.axes.{k}", v) for k, v in axes_data.items()}
    names = data.get("analyses", ["floquet"])
    if isinstance(names, str):
        names = [names]
    settings = data.get("settings", {})
    if not isinstance(settings, dict):
        raise ConfigError(f"{name}.settings", settings, "a table of tables")
    for key in settings:
        if key not in names:
            raise ConfigError(
                f"{name}.settings.{key}", settings[key], f"one of the analyses {names}"
            )
    objs = []
    for a in names:
        try:
            objs.append(_analyses.by_name(a, **settings.get(a, {})))
        except ParameterError as exc:
            raise ConfigError(f"{name}.{exc.field}", exc.value, exc.allowed) from None
    out = data.get("output", {})
    backend = data.get("backend", {})
    for key in out:
        if key != "store":
            raise ConfigError(f"{name}.output.{key}", out[key], "the key 'store'")
    for key in backend:
        if key not in ("scheduler", "chunk_size"):
            raise ConfigError(f"{name}.backend.{key}", backend[key], "'scheduler' or 'chunk_size'")
    store = out.get("store")
    return SweepFile(
        pair=pair,
        analyses=objs,
        axes=axes,
        store=None if store is None else (path.parent / store),
        scheduler=backend.get("scheduler"),
        chunk_size=int(backend.get("chunk_size", 256)),
    )
