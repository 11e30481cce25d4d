"""The headline numbers of a study, written as JSON where its test reads them (tests/test_studies.py).

Each study ends with ``write_headline(name, quick, **numbers)``: the numbers its text claims (a regime label,
a convergence ratio, a coverage), so that the test asserts what the study says rather than only that it ran.
Quick runs write ``studies/out/quick-headlines/<name>.json``, full runs ``studies/out/headlines/<name>.json``.
"""
from __future__ import annotations

import json
import math
from pathlib import Path


def headline_path(study: str, quick: bool) -> Path:
    return Path(__file__).parent / "out" / ("quick-headlines" if quick else "headlines") / f"{study}.json"


def write_headline(study: str, quick: bool, **numbers) -> Path:
    """Write ``numbers`` (JSON-able; NaN and inf become null) for ``study``; returns the path."""
    def clean(v):
        if isinstance(v, dict):
            return {str(k): clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if hasattr(v, "item"):  # numpy scalars
            v = v.item()
        if isinstance(v, float) and not math.isfinite(v):
            return None
        return v

    path = headline_path(study, quick)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(clean(numbers), indent=2))
    print(f"headline: {path}")
    return path
