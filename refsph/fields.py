"""Validated fields of frozen dataclasses (the scene's case and the method's models): units, docs, ranges.

`_f(default, unit, doc, lo, hi, ...)` declares a field; `check_fields(obj)` validates every field of a dataclass
instance and raises `SceneError` naming the field, the value and the allowed range.
"""
from __future__ import annotations

import math
from dataclasses import field, fields


class SceneError(ValueError):
    """An invalid scene or method parameter (the message names the field, the value and the allowed range)."""


def _f(default, unit, doc, lo=None, hi=None, lo_open=False, hi_open=False, choices=None):
    return field(default=default, metadata=dict(unit=unit, doc=doc, lo=lo, hi=hi, lo_open=lo_open,
                                                hi_open=hi_open, choices=choices))


_TYPES = {"str": str, "float": float, "int": int, "bool": bool}
KIND_TEXT = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}


def field_type(f):
    return f.type if isinstance(f.type, type) else _TYPES.get(f.type)


def allowed(md) -> str:
    """' (allowed range [lo, hi] unit)' or ' (allowed values ...)' of a field's metadata, or ''."""
    if md.get("choices") is not None:
        return f" (allowed values {', '.join(map(repr, md['choices']))})"
    lo, hi = md.get("lo"), md.get("hi")
    if lo is None and hi is None:
        return ""
    lb = "(" if md["lo_open"] else "["
    rb = ")" if md["hi_open"] else "]"
    return f" (allowed range {lb}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{rb} {md['unit']})"


def check_field(f, value, prefix=""):
    """Validate one field value against its declared type, choices and range."""
    md = f.metadata
    name = prefix + f.name
    typ = field_type(f)
    if typ is None or "unit" not in md:
        return
    if typ is bool:
        if not isinstance(value, bool):
            raise SceneError(f"{name} = {value!r}: must be true or false")
        return
    if typ is str:
        if not isinstance(value, str):
            raise SceneError(f"{name} = {value!r}: must be a string{allowed(md)}")
    elif typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SceneError(f"{name} = {value!r}: must be an integer{allowed(md)}")
    elif typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(f"{name} = {value!r}: must be a number{allowed(md) or ' (' + md['unit'] + ')'}")
        if not math.isfinite(value):
            raise SceneError(f"{name} = {value!r}: must be finite{allowed(md)}")
    if md["choices"] is not None and value not in md["choices"]:
        raise SceneError(f"{name} = {value!r}: allowed values are {', '.join(map(repr, md['choices']))}")
    lo, hi = md["lo"], md["hi"]
    if lo is not None or hi is not None:
        bad = (lo is not None and (value < lo or (md["lo_open"] and value == lo))) or \
              (hi is not None and (value > hi or (md["hi_open"] and value == hi)))
        if bad:
            lb = "(" if md["lo_open"] else "["
            rb = ")" if md["hi_open"] else "]"
            rng = f"{lb}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{rb}"
            raise SceneError(f"{name} = {value!r}: allowed range {rng} {md['unit']}")


def check_fields(obj, prefix=""):
    for f in fields(obj):
        check_field(f, getattr(obj, f.name), prefix)


def parse_text(f, text: str, name: str):
    """Parse a command-line value to the field's type (the error names the field)."""
    typ = field_type(f)
    try:
        if typ is bool:
            low = text.strip().lower()
            if low not in ("true", "false", "1", "0", "yes", "no", "on", "off"):
                raise ValueError
            return low in ("true", "1", "yes", "on")
        if typ is int:
            return int(text)
        if typ is float:
            return float(text)
        return text
    except ValueError:
        raise SceneError(f"{name} = {text!r}: must be {KIND_TEXT[typ]}{allowed(f.metadata)}") from None
