"""Saving result objects as ``xarray.Dataset`` (NetCDF-safe) and reading them back.

Result classes inherit :class:`DatasetIO` and name the dimensions of their array fields in
``_DIMS``, their units in ``_UNITS`` and their long names in ``_LONG_NAMES``. Arrays become
data variables (complex ones as ``<name>_real`` / ``<name>_imag``), categorical arrays
(names in ``_CATEGORIES``: string arrays, and integer code arrays such as ``kind_code``) use
the one encoding of :mod:`geardyn.datasets`, nested results get a ``<field>__`` prefix, and
scalars go both into readable attributes and into one JSON attribute that
:meth:`DatasetIO.from_dataset` reads back exactly.

Reading decodes categorical arrays by the file's ``flag_values`` / ``flag_meanings``, so
files written before the encoding was unified (string arrays coded in sorted order, code
arrays without attributes) read back the same.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any, ClassVar

import numpy as np

from .. import datasets
from ..errors import ParameterError
from ..status import Status

__all__ = ["DatasetIO"]

_SCALARS = "geardyn_fields"
_RESULT = "geardyn_result"


class DatasetIO:
    """Mixin giving a frozen result dataclass ``to_dataset`` and ``from_dataset``."""

    #: dimensions of every array field (all other fields are scalars or nested results)
    _DIMS: ClassVar[dict[str, tuple[str, ...]]] = {}
    #: units of array fields (NetCDF ``units`` attribute; "1" if dimensionless)
    _UNITS: ClassVar[dict[str, str]] = {}
    #: long names of array fields (NetCDF ``long_name`` attribute)
    _LONG_NAMES: ClassVar[dict[str, str]] = {}
    #: categories of string array fields (saved as codes, read back as names)
    _CATEGORIES: ClassVar[dict[str, tuple[str, ...]]] = {"status": datasets.STATUS_NAMES}
    #: categories of integer array fields that index them (e.g. ``kind_code``)
    _CODES: ClassVar[dict[str, tuple[str, ...]]] = {}
    #: classes of fields that are results themselves
    _NESTED: ClassVar[dict[str, type]] = {}

    def to_dataset(self):
        """The result as an ``xarray.Dataset``; ``to_netcdf`` can write it as is.

        Read it back with ``type(result).from_dataset(ds)``.
        """
        import xarray as xr

        name = type(self).__name__
        title = (type(self).__doc__ or name).strip().splitlines()[0].rstrip(".")
        data: dict[str, Any] = {}
        attrs: dict[str, Any] = {
            **datasets.global_attrs(title, f"geardyn.{name}.to_dataset()"),
            _RESULT: name,
        }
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
            long_name = obj._LONG_NAMES.get(f.name, "")
            meta = {"units": obj._UNITS.get(f.name, ""), "long_name": long_name}
            if f.name in obj._CODES:
                cats = obj._CODES[f.name]
                codes, enc = datasets.encode(np.asarray(cats)[a], cats)
                data[key] = (dims, codes, {**meta, **enc})
            elif a.dtype.kind in "US":
                codes, enc = datasets.encode(a, obj._CATEGORIES[f.name])
                data[key] = (dims, codes, {**meta, **enc})
            elif np.iscomplexobj(a):
                for part, x, text in (("real", a.real, "real"), ("imag", a.imag, "imaginary")):
                    data[f"{key}_{part}"] = (dims, x, {**meta, "long_name": f"{long_name} "
                                                       f"({text} part)"})  # fmt: skip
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
            elif datasets.is_categorical(ds[key].attrs):
                names = datasets.decode(ds[key])  # by the file's own flag_meanings
                if f.name in cls._CODES:  # names to this version's codes
                    kwargs[f.name], _ = datasets.encode(names, cls._CODES[f.name])
                else:
                    kwargs[f.name] = names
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
