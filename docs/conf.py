"""Sphinx configuration of the ngcyto docs (``python -m sphinx -W -b html docs docs/_build/html``)."""
project = "ngcyto"
author = "the ngcyto developers"
extensions = ["myst_parser"]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build"]
myst_heading_anchors = 3
html_theme = "alabaster"
suppress_warnings = ["myst.xref_missing"]
