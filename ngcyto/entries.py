"""The entries of a scene field that is a list of tables (Maxwell branches, filament families, matrix laws).

Of ngcyto this module imports nothing (the fields' checks in :mod:`ngcyto.relaxation`, :mod:`ngcyto.filaments` and
:mod:`ngcyto.laws` read their entries with it).
"""
from __future__ import annotations


def table_entries(name: str, value, *, example: str, most: int | None = None, noun: str = "entries") -> list:
    """``value`` as a list of entries (``[]`` for None), or a one-line error naming the field: a string, a single
    table or anything that is not a list, or more than ``most`` entries."""
    if value is None:
        return []
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
        raise ValueError(f"{name}={value!r}: expected a list of tables, e.g. {example}")
    value = list(value)
    if most is not None and len(value) > most:
        raise ValueError(f"{name}: {len(value)} {noun}; allowed at most {most}")
    return value
