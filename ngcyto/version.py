"""The version of ngcyto (read by pyproject.toml; part of a sweep point's key)."""
__version__ = "0.2.0.dev0"
