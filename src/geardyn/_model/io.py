"""Saving result objects as ``xarray.Dataset`` (NetCDF-safe) and reading them back.

Result classes inherit :class:`DatasetIO` and name the dimensions of their array fields in
``_DIMS``. Arrays become data variables (complex ones as ``<name>_real`` / ``<name>_imag``,
string arrays as int8 codes with ``flag_meanings``), nested results get a ``<field>__``
prefix, and scalars go both into readable attributes and into one JSON attribute that
:meth:`DatasetIO.from_dataset` reads back exactly.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any, ClassVar

import numpy as np

from ..errors import ParameterError
from ..status import Status

__all__ = ["DatasetIO"]

_SCALARS = "geardyn_fields"
_RESULT = "geardyn_result"


class DatasetIO:
    """Mixin giving a frozen result dataclass ``to_dataset`` and ``from_dataset``."""

    #: dimensions of every array field (all other fields are scalars or nested results)
    _DIMS: ClassVar[dict[str, tuple[str, ...]]] = {}
    #: units of array fields (NetCDF ``units`` attribute)
    _UNITS: ClassVar[dict[str, str]] = {}
    #: classes of fields that are results themselves
    _NESTED: ClassVar[dict[str, type]] = {}

    def to_dataset(self):
        """The result as an ``xarray.Dataset``; ``to_netcdf`` can write it as is.

        Read it back with ``type(result).from_dataset(ds)``.
        """
        import xarray as xr

        data: dict[str, Any] = {}
        attrs: dict[str, Any] = {_RESULT: type(self).__name__}
        _flatten(self, "", data, attrs)
        return xr.Dataset(data, attrs=attrs)

    @classmethod
    def from_dataset(cls, ds):
        """Rebuild a result written by :meth:`to_dataset` (also after a NetCDF round trip)."""
        name = ds.attrs.get(_RESULT)
        if name != cls.__name__:
            raise ParameterError(
                f"{cls.__name__}.from_dataset(ds)",
                f"a dataset of {name!r}",
                f"a dataset written by {cls.__name__}.to_dataset()",
            )
        return _build(cls, ds, "")


def _fields(cls) -> list[dataclasses.Field]:
    # private fields (e.g. callables kept for convenience) are not saved
    return [f for f in dataclasses.fields(cls) if not f.name.startswith("_")]


def _flatten(obj: DatasetIO, prefix: str, data: dict, attrs: dict) -> None:
    scalars: dict[str, Any] = {}
    for f in _fields(type(obj)):
        value = getattr(obj, f.name)
        key = prefix + f.name
        if isinstance(value, DatasetIO):
            _flatten(value, key + "__", data, attrs)
            continue
        if f.name in obj._DIMS:
            dims = tuple(prefix + d for d in obj._DIMS[f.name])
            a = np.asarray(value)
            units = obj._UNITS.get(f.name)
            meta = {"units": units} if units else {}
            if np.iscomplexobj(a):
                data[key + "_real"] = (dims, a.real, meta)
                data[key + "_imag"] = (dims, a.imag, meta)
            elif a.dtype.kind in "US":
                names = sorted({str(v) for v in a.ravel()})
                codes = np.searchsorted(names, a.astype(str)).astype(np.int8)
                data[key] = (dims, codes, {"flag_values": list(range(len(names))),
                                           "flag_meanings": " ".join(names)})  # fmt: skip
            else:
                data[key] = (dims, a, meta)
            continue
        if isinstance(value, Status):
            value = value.value
        elif isinstance(value, np.generic):
            value = value.item()
        elif isinstance(value, tuple):
            value = [float(v) for v in value]
        scalars[f.name] = value
        if isinstance(value, bool):
            attrs[key] = int(value)
        elif isinstance(value, int | float | str):
            attrs[key] = value
    attrs[prefix + _SCALARS] = json.dumps(scalars)


def _build(cls, ds, prefix: str):
    scalars = json.loads(ds.attrs[prefix + _SCALARS])
    kwargs: dict[str, Any] = {}
    for f in _fields(cls):
        key = prefix + f.name
        if f.name in cls._DIMS:
            if key + "_real" in ds:
                kwargs[f.name] = ds[key + "_real"].values + 1j * ds[key + "_imag"].values
            elif "flag_meanings" in ds[key].attrs:
                names = np.asarray(ds[key].attrs["flag_meanings"].split(" "))
                kwargs[f.name] = names[ds[key].values.astype(int)]
            else:
                kwargs[f.name] = ds[key].values
        elif f.name in scalars:
            value = scalars[f.name]
            if f.name == "status" and isinstance(value, str):
                value = Status(value)
            elif isinstance(value, list):
                value = tuple(value)
            kwargs[f.name] = value
        else:  # a nested result
            kwargs[f.name] = _build(_nested_type(cls, f.name), ds, key + "__")
    return cls(**kwargs)


def _nested_type(cls, name: str) -> type:
    if name not in cls._NESTED:
        raise ParameterError(f"{cls.__name__}.from_dataset(ds)", name, "a saved field")
    return cls._NESTED[name]
