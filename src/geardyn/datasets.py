"""How geardyn writes its datasets (NetCDF and Zarr): one categorical encoding, and the
attributes that make every file self-describing.

Categorical values (run statuses, Floquet kinds) are stored in one way everywhere: by
result ``to_dataset()`` methods, by sweep stores and by the paper's figure data.

- the values are ``int8`` codes, the positions of the names in a fixed category tuple
  (statuses: :data:`STATUS_NAMES`, the order of :class:`~geardyn.status.Status`;
  Floquet kinds: ``geardyn.analyses.KINDS``);
- CF attributes ``flag_values`` (``0 .. n-1``, int8) and ``flag_meanings`` (the names,
  space-separated) say what each code means;
- :data:`MISSING` (``-1``, declared as ``_FillValue``) marks a value that is not there
  (a sweep point not computed yet). Opened with xarray's default masking, a categorical
  variable becomes floating point with NaN there; opened with ``mask_and_scale=False``
  it stays int8 with -1. :func:`decode` accepts both.

Reading goes through the file's own ``flag_values`` / ``flag_meanings``, never through
the code order of the installed version, so files written with another order still
decode to the same names.

Every data variable and coordinate carries ``units`` (``"1"`` for dimensionless values
and codes) and ``long_name``; :func:`global_attrs` gives the dataset's ``title``,
``source`` and ``geardyn_version``.

Examples
--------
>>> import numpy as np
>>> from geardyn import datasets
>>> codes, attrs = datasets.encode(["ok", "diverged", ""], datasets.STATUS_NAMES)
>>> codes
array([ 0,  1, -1], dtype=int8)
>>> attrs["flag_meanings"]
'ok diverged not_converged unstable failed not_found'
>>> datasets.decode(codes, attrs, missing="pending")
array(['ok', 'diverged', 'pending'], dtype='<U8')
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import ParameterError
from .status import Status

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = [
    "MISSING",
    "STATUS_NAMES",
    "encode",
    "decode",
    "code_attrs",
    "is_categorical",
    "encode_dataset",
    "decode_dataset",
    "global_attrs",
]

#: code of a missing value (not computed yet); the ``_FillValue`` of categorical variables
MISSING = -1
#: names of the statuses in the order of their codes (the order of the Status members)
STATUS_NAMES: tuple[str, ...] = tuple(s.value for s in Status)

#: attributes of the encoded form, removed by decoding (the last one: older sweep stores)
_CODE_ATTRS = ("flag_values", "flag_meanings", "_FillValue", "geardyn_categorical")


def encode(
    values: Any, categories: Sequence[str], *, missing: str | Iterable[str] = ""
) -> tuple[np.ndarray, dict[str, Any]]:
    """Names to int8 codes, with the CF attributes that say what the codes mean.

    Parameters
    ----------
    values : array_like of str
        Names (or :class:`~geardyn.status.Status` members), any shape.
    categories : sequence of str
        All possible names, in the order of their codes (at most 127, no spaces).
    missing : str or iterable of str
        Name(s) that mean "no value"; they get the code :data:`MISSING`.

    Returns
    -------
    codes : numpy.ndarray of int8
        Same shape as ``values``.
    attrs : dict
        ``flag_values``, ``flag_meanings``, ``_FillValue`` and ``units`` (``"1"``);
        add a ``long_name``.

    Raises
    ------
    ParameterError
        If a value is neither a category nor a missing name, or the categories are
        not valid names.
    """
    cats = _check_categories(categories)
    lut = {c: i for i, c in enumerate(cats)}
    lut.update({m: MISSING for m in ((missing,) if isinstance(missing, str) else missing)})
    arr = np.asarray(values, dtype=object)
    names, where = np.unique(arr.astype(str).ravel(), return_inverse=True)
    for name in names.tolist():
        if name not in lut:
            raise ParameterError("categorical value", name, f"one of {list(cats)}")
    lookup = np.array([lut[n] for n in names.tolist()], dtype=np.int8)
    return lookup[where].reshape(arr.shape), code_attrs(cats)


def code_attrs(categories: Sequence[str]) -> dict[str, Any]:
    """The attributes of a categorical variable with these categories (see :func:`encode`)."""
    cats = _check_categories(categories)
    return {
        "units": "1",
        "flag_values": np.arange(len(cats), dtype=np.int8),
        "flag_meanings": " ".join(cats),
        "_FillValue": np.int8(MISSING),
    }


def is_categorical(attrs: Mapping[str, Any]) -> bool:
    """True if a variable with these attributes holds categorical codes."""
    return "flag_meanings" in attrs


def decode(codes: Any, attrs: Mapping[str, Any] | None = None, *, missing: str = "") -> np.ndarray:
    """Codes back to names, by the ``flag_values`` / ``flag_meanings`` of the file.

    Parameters
    ----------
    codes : array_like or xarray.DataArray
        Integer codes, or floating point with NaN where xarray masked the fill value.
    attrs : mapping, optional
        The variable's attributes; by default ``codes.attrs`` (a DataArray).
    missing : str
        Name given to missing values (:data:`MISSING`, the ``_FillValue``, or NaN).

    Returns
    -------
    numpy.ndarray of str
        Same shape as ``codes``.

    Raises
    ------
    ParameterError
        If the attributes have no ``flag_meanings`` or a code is not among the
        ``flag_values``.
    """
    if attrs is None:
        attrs = getattr(codes, "attrs", None) or {}
    if not is_categorical(attrs):
        raise ParameterError("decode(attrs)", sorted(attrs), "attributes with flag_meanings")
    names = str(attrs["flag_meanings"]).split()
    flags = attrs.get("flag_values")
    flags = list(range(len(names))) if flags is None else np.atleast_1d(flags).tolist()
    if len(flags) != len(names):
        raise ParameterError("decode(attrs)", dict(attrs), "as many flag_values as flag_meanings")
    # a table over every int8 code: the file's names, the missing name at the fill value
    table = np.full(256, "", dtype=object)
    known = np.zeros(256, dtype=bool)
    fill = getattr(codes, "encoding", {}).get("_FillValue", attrs.get("_FillValue", MISSING))
    for code, name in [(MISSING, missing), (int(fill), missing), *zip(flags, names, strict=True)]:
        table[int(code) + 128] = name
        known[int(code) + 128] = True
    arr = np.asarray(getattr(codes, "values", codes))
    if arr.dtype.kind == "f":
        arr = np.where(np.isnan(arr), MISSING, arr)
    ints = arr.astype(np.int64)
    idx = np.clip(ints, -128, 127) + 128
    bad = (idx != ints + 128) | ~known[idx]
    if bad.any():
        raise ParameterError("categorical code", int(ints[bad][0]), f"one of {flags} or {MISSING}")
    return np.asarray(table[idx], dtype=str)


def decode_dataset(ds: xr.Dataset, *, missing: str = "") -> xr.Dataset:
    """A copy of ``ds`` with every categorical variable decoded to names.

    A decoded variable keeps its other attributes and gets ``categories`` (the
    names, space-separated), from which :func:`encode_dataset` encodes it again.
    """
    out = ds.copy()
    for name, var in ds.variables.items():
        if is_categorical(var.attrs):
            attrs = {k: v for k, v in var.attrs.items() if k not in _CODE_ATTRS}
            attrs["categories"] = str(var.attrs["flag_meanings"])
            out[name] = (var.dims, decode(var, missing=missing), attrs)
    return out


def encode_dataset(ds: xr.Dataset, *, missing: str | Iterable[str] = "") -> xr.Dataset:
    """A copy of ``ds`` with every variable that has a ``categories`` attribute (see
    :func:`decode_dataset`) encoded as codes."""
    out = ds.copy()
    for name, var in ds.variables.items():
        if "categories" in var.attrs:
            codes, enc = encode(var.values, str(var.attrs["categories"]).split(), missing=missing)
            attrs = {k: v for k, v in var.attrs.items() if k != "categories"}
            out[name] = (var.dims, codes, {**attrs, **enc})
    return out


def global_attrs(title: str, source: str) -> dict[str, str]:
    """``title``, ``source`` and ``geardyn_version`` attributes of a dataset."""
    return {"title": title, "source": source, "geardyn_version": _version()}


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("geardyn")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0+unknown"


def _check_categories(categories: Sequence[str]) -> tuple[str, ...]:
    cats = tuple(str(c) for c in categories)
    if (
        not cats
        or len(cats) > 127
        or len(set(cats)) != len(cats)
        or any(not c or c.split() != [c] for c in cats)
    ):
        raise ParameterError("categories", categories, "1 to 127 distinct names without spaces")
    return cats
