"""Typed, validated parameter objects.

Every physical parameter is a dataclass field carrying its unit, allowed range and source in
``field(metadata=...)``. :func:`build` turns a plain mapping (from YAML or kwargs) into such an
object and raises :class:`ConfigError` with one line naming the file, key and allowed range when
anything is wrong: unknown key, wrong type, NaN/inf, out of range.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import typing
from typing import Any, Iterable, Mapping, TypeVar

from .errors import ConfigError  # also importable from here

T = TypeVar("T")
_YAML11_FLOAT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def reject_unknown_kwargs(owner: str, unknown: Mapping[str, Any], allowed: Iterable[str]) -> None:
    """Raise Python's own ``TypeError`` for an unknown constructor kwarg, listing the allowed ones.

    The wording is the interpreter's ("... got an unexpected keyword argument 'x'"), which
    callers such as TorchRL's ``GymEnv`` rely on to drop a kwarg the env does not take. A bad
    *value* of a known kwarg is a :class:`ConfigError` instead.
    """
    if unknown:
        key = sorted(unknown)[0]
        raise TypeError(f"{owner}.__init__() got an unexpected keyword argument {key!r}; "
                        "allowed: " + ", ".join(allowed))


def param(default: Any, unit: str = "", lo: float | None = None, hi: float | None = None,
          src: str = "", choices: tuple | None = None, lo_open: bool = False):
    """A dataclass field with unit, range [lo, hi] (``lo_open``: lo excluded) and source."""
    return dataclasses.field(default=default, metadata={
        "unit": unit, "lo": lo, "hi": hi, "src": src, "choices": choices, "lo_open": lo_open})


def _range_text(meta: Mapping[str, Any]) -> str:
    if meta.get("choices"):
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    lo, hi = meta.get("lo"), meta.get("hi")
    left = "(" if meta.get("lo_open") else "["
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    return f"in {left}{lo_s}, {hi_s}]{unit}"


def _check_value(where: str, key: str, value: Any, ftype: Any, meta: Mapping[str, Any]) -> Any:
    origin = typing.get_origin(ftype)
    if ftype is float or ftype == "float":
        if isinstance(value, str) and _YAML11_FLOAT.match(value.strip()):
            value = float(value)  # PyYAML (YAML 1.1) reads 3.0e4 without a sign as a string
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: {key}: expected a number {_range_text(meta)}, "
                              f"got {type(value).__name__} {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where}: {key}: must be finite {_range_text(meta)}, got {value}")
    elif ftype is int or ftype == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: {key}: expected an integer {_range_text(meta)}, "
                              f"got {type(value).__name__} {value!r}")
    elif ftype is bool or ftype == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: {key}: expected true or false, got {value!r}")
        return value
    elif ftype is str or ftype == "str":
        if not isinstance(value, str):
            raise ConfigError(f"{where}: {key}: expected a string, got {value!r}")
    elif origin is tuple or ftype in ("tuple[float, ...]", "tuple[str, ...]"):
        if isinstance(value, str) or not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: {key}: expected a list, got {value!r}")
        args = typing.get_args(ftype) if origin is tuple else ()
        elem = args[0] if args else (float if "float" in str(ftype) else str)
        return tuple(_check_value(where, f"{key}[{i}]", v, elem, meta) for i, v in enumerate(value))
    choices = meta.get("choices")
    if choices and value not in choices:
        raise ConfigError(f"{where}: {key}: must be {_range_text(meta)}, got {value!r}")
    if isinstance(value, (int, float)):
        lo, hi = meta.get("lo"), meta.get("hi")
        bad_lo = lo is not None and (value <= lo if meta.get("lo_open") else value < lo)
        bad_hi = hi is not None and value > hi
        if bad_lo or bad_hi:
            raise ConfigError(f"{where}: {key}: must be {_range_text(meta)}, got {value:g}")
    return value


@functools.lru_cache(maxsize=None)
def _type_hints(cls: type) -> dict[str, Any]:
    """The resolved field types of a (frozen, never redefined) parameter dataclass, once."""
    return typing.get_type_hints(cls)


def build(cls: type[T], mapping: Mapping[str, Any] | None, where: str) -> T:
    """Validate ``mapping`` against dataclass ``cls``; nested dataclasses are built recursively."""
    mapping = {} if mapping is None else mapping
    if not isinstance(mapping, Mapping):
        raise ConfigError(f"{where}: expected a mapping of keys to values, got {mapping!r}")
    hints = _type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(mapping) - set(fields))
    if unknown:
        raise ConfigError(f"{where}: unknown key {unknown[0]!r}; allowed keys: "
                          + ", ".join(sorted(fields)))
    values = {}
    for name, f in fields.items():
        if name not in mapping:
            continue
        ftype = hints[name]
        if dataclasses.is_dataclass(ftype):
            values[name] = build(ftype, mapping[name], f"{where}: {name}")
        else:
            values[name] = _check_value(where, name, mapping[name], ftype, f.metadata)
    obj = cls(**values)
    check = getattr(obj, "check", None)
    if check is not None:
        check(where)
    return obj


def validate(obj: Any, where: str) -> Any:
    """Re-check an already built dataclass (e.g. after ``dataclasses.replace``)."""
    return build(type(obj), as_mapping(obj), where)


def as_mapping(obj: Any) -> dict[str, Any]:
    """A dataclass as a plain (YAML-serialisable) nested dict."""
    out = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v):
            v = as_mapping(v)
        elif isinstance(v, tuple):
            v = list(v)
        out[f.name] = v
    return out
