"""Strict JSON for every file ngcyto writes, and the TOML values of its scene and sweep files.

JSON: strict (RFC 8259: no NaN or Infinity tokens, which strict readers reject).

NaN (a metric that could not be measured) is written as ``null``; ±inf (an infinite τ, no relaxation or no pore
flow) as the strings ``"inf"`` / ``"-inf"``, which scene loading reads back as infinity; NumPy scalars and arrays
as plain numbers and lists.
"""
from __future__ import annotations

import json
import math
from typing import Any


def strict(value: Any) -> Any:
    """``value`` made writable as strict JSON (see the module docstring)."""
    if isinstance(value, dict):
        return {str(k): strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict(v) for v in value]
    if hasattr(value, "tolist") and type(value).__module__ == "numpy":  # scalars and arrays
        return strict(value.tolist())
    if isinstance(value, float):
        if math.isnan(value):
            return None
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def dumps(value: Any, **kwargs: Any) -> str:
    """``json.dumps`` of :func:`strict` ``(value)``, refusing any NaN left (``allow_nan=False``)."""
    return json.dumps(strict(value), allow_nan=False, **kwargs)


def toml_value(v: Any) -> str:
    """``v`` written as a TOML value (scene and sweep files): strings quoted, ±inf as TOML writes them, named
    tuples (a Maxwell branch, a filament family) as inline tables, sequences as arrays."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if hasattr(v, "toml_table"):  # a value that says how it is written (a matrix law: its parameters flat)
        return toml_value(v.toml_table())
    if hasattr(v, "_asdict"):  # a named tuple as an inline table: {theta = 0.5, tau = 0.001}
        return toml_value(v._asdict())
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")
