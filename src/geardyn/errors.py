"""Exception types of geardyn.

Every invalid input raises a :class:`ParameterError` (a :class:`ValueError`) that
names the offending field and the range it must lie in, before any work starts.
Numerical failures of a single run are *not* exceptions: results carry a ``status``.
"""

from __future__ import annotations

import functools
import inspect
import math
import os
from collections.abc import Callable, Mapping
from numbers import Integral, Real
from typing import Any, TypeVar

__all__ = ["GeardynError", "ParameterError", "ConfigError"]


class GeardynError(Exception):
    """Base class of all geardyn exceptions."""


class ParameterError(GeardynError, ValueError):
    """A parameter is missing, of the wrong type, or outside its allowed range.

    Attributes
    ----------
    field : str
        Qualified name of the parameter, e.g. ``"GearPair.contact_ratio"``.
    value : object
        The rejected value.
    allowed : str
        Human-readable description of the allowed values, e.g. ``"[1, 2]"``.
    """

    def __init__(self, field: str, value: object, allowed: str, hint: str = "") -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        msg = f"{field} = {value!r} is not allowed: must be {allowed}"
        if hint:
            msg += f" ({hint})"
        super().__init__(msg)


class ConfigError(ParameterError):
    """A configuration file (TOML) has an unknown key or a bad value."""


# ---------------------------------------------------------------------------
# validators shared by the model objects (private helpers)
# ---------------------------------------------------------------------------


def _is_real(value: object) -> bool:
    if type(value) is float or type(value) is int:
        return True
    return isinstance(value, Real) and not isinstance(value, bool)


def _range_text(lo, hi, lo_open, hi_open) -> str:
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    if lo is None and hi is None:
        return "a finite real number"
    if hi is None:
        return f"a finite number {'>' if lo_open else '>='} {lo_s}"
    if lo is None:
        return f"a finite number {'<' if hi_open else '<='} {hi_s}"
    return f"a finite number in {'(' if lo_open else '['}{lo_s}, {hi_s}{')' if hi_open else ']'}"


def check_real(
    field: str,
    value: object,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    """Return ``float(value)`` if it is a finite real number in the given range.

    Raises
    ------
    ParameterError
        Naming ``field`` and the allowed range otherwise.
    """
    if not _is_real(value):
        raise ParameterError(
            field, value, _range_text(lo, hi, lo_open, hi_open), "not a real number"
        )
    x = float(value)  # type: ignore[arg-type]
    if (
        not math.isfinite(x)
        or (lo is not None and (x < lo or (lo_open and x == lo)))
        or (hi is not None and (x > hi or (hi_open and x == hi)))
    ):
        raise ParameterError(field, value, _range_text(lo, hi, lo_open, hi_open))
    return x


F = TypeVar("F", bound=Callable[..., Any])


def checked_keywords(func: F) -> F:
    """Decorate a verb so that an unknown keyword argument raises :class:`ParameterError`
    naming it and the allowed keywords (instead of a ``TypeError``); the signature stays
    explicit (``inspect.signature`` shows it)."""
    params = inspect.signature(func).parameters
    allowed = [n for n, p in params.items() if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)]
    if any(p.kind is p.VAR_KEYWORD for p in params.values()):
        raise TypeError(f"{func.__name__} takes **kwargs: nothing to check")

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        for key in kwargs:
            if key not in params:
                reject_unknown(func.__name__, {key: kwargs[key]}, allowed)
        return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def check_keys(
    field: str, given: Mapping[str, Any], allowed, what: str, *, error: type = ParameterError
) -> None:
    """Raise ``error`` (a :class:`ParameterError`) for the first key of ``given`` not in
    ``allowed``; ``field`` may hold ``{key}`` (e.g. ``"settings.nltv.{key}"``)."""
    for key, value in given.items():
        if key not in allowed:
            raise error(field.format(key=key), value, f"{what}: {sorted(allowed)}")


def from_table(d: Mapping[str, Any], tag: str, registry: Mapping[str, type], where: str,
               keys: Callable[[type], Any]) -> Any:  # fmt: skip
    """An object from a TOML table ``{tag: name, **parameters}``: ``registry[name]`` built
    with the parameters, each checked against ``keys(cls)``; a :class:`ConfigError` names
    the bad key (``where.key``) otherwise."""
    d = dict(d)
    name = d.pop(tag, None)
    if name not in registry:
        raise ConfigError(f"{where}.{tag}", name, f"one of {list(registry)}")
    cls = registry[name]
    check_keys(
        f"{where}.{{key}}", d, list(keys(cls)), f"a key of {tag} {name!r}", error=ConfigError
    )
    return cls(**d)


def from_registry(spec: Any, registry: Mapping[str, type], base: type, field: str) -> Any:
    """An option object from ``spec``: an instance of ``base`` as it is, a name of
    ``registry`` (default options), or a mapping ``{"name": ..., **options}`` (the form of
    a TOML table); anything else is a :class:`ParameterError` naming the allowed names."""
    if isinstance(spec, base):
        return spec
    if isinstance(spec, str) and spec in registry:
        return registry[spec]()
    if isinstance(spec, Mapping) and spec.get("name") in registry:
        import dataclasses

        cls = registry[spec["name"]]
        opts = {k: v for k, v in spec.items() if k != "name"}
        check_keys(f"{field}.{{key}}", opts, [f.name for f in dataclasses.fields(cls)],
                   f"an option of {cls.__name__}")  # fmt: skip
        return cls(**opts)
    raise ParameterError(
        field, spec, f"a {base.__name__} object, one of {sorted(registry)} or a table with name"
    )


def reject_unknown(func: str, unknown: dict[str, object], allowed) -> None:
    """Raise :class:`ParameterError` naming the first unknown keyword argument of ``func``."""
    check_keys(f"{func}({{key}}=...)", unknown, allowed, "one of the keywords")


def check_int(field: str, value: object, *, lo: int) -> int:
    """Return ``int(value)`` if it is an integer >= ``lo``."""
    allowed = f"an integer >= {lo}"
    if isinstance(value, bool) or not isinstance(value, Integral | Real):
        raise ParameterError(field, value, allowed, "not an integer")
    if not isinstance(value, Integral) and not float(value).is_integer():
        raise ParameterError(field, value, allowed, "not an integer")
    n = int(value)
    if n < lo:
        raise ParameterError(field, value, allowed)
    return n


def _memory_limit() -> float:
    """Half the machine's physical memory, bytes (inf if unknown)."""
    try:
        return 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return math.inf


def check_memory(field: str, value: object, need_bytes: float, hint: str = "") -> None:
    """Raise :class:`ParameterError` on ``field`` if a result would need more than half the
    physical memory: a clear error before any work instead of a MemoryError midway."""
    limit = _memory_limit()
    if need_bytes > limit:
        raise ParameterError(
            field,
            value,
            f"a size whose results fit in half the memory ({limit / 2**30:.1f} GiB); "
            f"this one needs {need_bytes / 2**30:.3g} GiB",
            hint,
        )
