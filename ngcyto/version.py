"""The version of ngcyto (read by pyproject.toml; part of a sweep point's key)."""
__version__ = "0.3.0.dev0"

#: The version of the model's behaviour: bumped whenever a number of a simulation moves (a fixed bug, a changed
#: default, a new discretization choice).  A sweep point's cache key carries it, and tests/test_regression.py ties
#: it to the regression fixture of today's defaults (a re-recorded fixture without a bump fails).
MODEL_VERSION = 3
