"""Tables the docs print from the code that owns them, written before each build (docs/conf.py).

``generated/orders.md``: the convergence orders every order test asserts (``tests/orders.py``).
``generated/scene-fields.md``: every scene field with its group, default, unit, allowed values and meaning, read
from the metadata on the field itself (``ngcyto.settings``), as ``ngcyto run --help`` prints them.
What the docs say about an asserted order or a field's default is therefore the code's, never a copy of it.
"""
from __future__ import annotations

import dataclasses
import importlib.util
import sys
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent


def _module(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up while the class is built
    spec.loader.exec_module(module)
    return module


def orders_table() -> str:
    """The Markdown table of ``tests/orders.py``: quantity, refinement, measured, theory, asserted."""
    orders = _module(_ROOT / "tests" / "orders.py", "_ngcyto_test_orders")
    rows = ["| order of | refined over | measured | theory | asserted (≥) |", "|---|---|---:|---:|---:|"]
    for key, row in orders.ORDERS.items():
        theory = "—" if row.theory is None else f"{row.theory:g}"
        rows.append(f"| {key} | {row.refined} | {row.measured:.2f} | {theory} | {row.asserted:.2f} |")
    return "\n".join(rows) + "\n"


def _cell(text: str) -> str:
    """A table cell's text: the table's own bars escaped, angle brackets kept out of HTML."""
    return text.replace("|", "\\|").replace("<", "&lt;").replace(">", "&gt;")


def field_default(value) -> str:
    """A field's default as the table prints it: TOML (in backticks), or "omitted" where none is set."""
    from ngcyto.jsonio import toml_value

    return "omitted" if value is None or value == () else f"`{toml_value(value)}`"


def scene_fields_table() -> str:
    """The Markdown table of every scene field, group by group, from ``ngcyto.settings``' field metadata."""
    from ngcyto.settings import GROUPS, meta

    rows = ["| group | field | default | unit | allowed | meaning |", "|---|---|---|---|---|---|"]
    for group, cls in GROUPS.items():
        for f in dataclasses.fields(cls):
            m = meta(f.name)
            rows.append(f"| {group} | `{f.name}` | {_cell(field_default(f.default))} | {_cell(m.unit)} | "
                        f"{_cell(m.allowed)} | {_cell(m.doc)} |")
    return "\n".join(rows) + "\n"


def write_tables(out: Path) -> None:
    """Write every generated table into ``out`` (only when its text changed, so a rebuild stays incremental)."""
    out.mkdir(exist_ok=True)
    for name, text in (("orders.md", orders_table()), ("scene-fields.md", scene_fields_table())):
        target = out / name
        if not target.exists() or target.read_text() != text:
            target.write_text(text)
