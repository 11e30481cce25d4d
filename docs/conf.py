"""Sphinx configuration of the ngcyto docs (``python -m sphinx -W -b html docs docs/_build/html``).

The studies are rendered from their jupytext sources: before the build, each ``studies/*.py`` (not the
benchmarks) is converted, unexecuted, into ``docs/studies/<name>.ipynb`` (generated, not in git), which MyST-NB
renders with its code and text; run a study to see its output (``python studies/<name>.py``).  The tables
that print what the code owns (the asserted convergence orders) are written into ``docs/generated/`` by
``docs/_tables.py`` (generated, not in git) and included where they are discussed.
"""
import sys
from pathlib import Path

import jupytext

sys.path.insert(0, str(Path(__file__).parent))
from _tables import write_tables  # noqa: E402  (docs/_tables.py: the tables printed from the code)

project = "ngcyto"
author = "the ngcyto developers"
extensions = ["myst_nb"]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "jupyter_execute", "generated"]
myst_heading_anchors = 3
html_theme = "alabaster"
suppress_warnings = ["myst.xref_missing", "mystnb.unknown_mime_type"]
nb_execution_mode = "off"  # the studies run in the tests (quick) and from the command line (full)

_HERE = Path(__file__).parent
_STUDIES = sorted(p for p in (_HERE.parent / "studies").glob("*.py") if not p.name.startswith(("bench_", "_")))


def _render_studies(app) -> None:
    out = _HERE / "studies"
    out.mkdir(exist_ok=True)
    for script in _STUDIES:
        target = out / f"{script.stem}.ipynb"
        if not target.exists() or target.stat().st_mtime < script.stat().st_mtime:
            nb = jupytext.read(script)
            nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
            nb.metadata["language_info"] = {"name": "python"}
            jupytext.write(nb, target)


def _write_tables(app) -> None:
    write_tables(_HERE / "generated")


def setup(app):
    app.connect("builder-inited", _render_studies)
    app.connect("builder-inited", _write_tables)
    return {"parallel_read_safe": True}
