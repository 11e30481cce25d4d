"""Tables the docs print from the code that owns them, written before each build (docs/conf.py).

``generated/orders.md``: the convergence orders every order test asserts (``tests/orders.py``).  What the docs
say about an asserted order is therefore what the test asserts, never a copy of it.
"""
from __future__ import annotations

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


def write_tables(out: Path) -> None:
    """Write every generated table into ``out`` (only when its text changed, so a rebuild stays incremental)."""
    out.mkdir(exist_ok=True)
    for name, text in (("orders.md", orders_table()),):
        target = out / name
        if not target.exists() or target.read_text() != text:
            target.write_text(text)
