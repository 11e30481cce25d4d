"""Optional dependencies: imported where used, with an error that says which extra installs them."""
from __future__ import annotations

import importlib

#: module → (the extra that installs it, what ngcyto needs it for)
EXTRAS = {
    "dask.distributed": ("cluster", "sweeps on a Dask cluster (dask_scheduler / --dask-local)"),
    "pint": ("units", "recordings and parameters in physical units (ngcyto fit)"),
    "lumicks.pylake": ("lumicks", "reading LUMICKS Bluelake HDF5 recordings (ngcyto fit FILE.h5)"),
    "afmformats": ("afm", "reading JPK stress-relaxation files (ngcyto fit FILE.jpk-force --experiment indentation)"),
}


class MissingExtra(ImportError):
    """An optional dependency is missing; the message names the extra that installs it."""


def require(module: str):
    """Import ``module`` or raise :class:`MissingExtra` naming the extra (``pip install 'ngcyto[extra]'``)."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        extra, purpose = EXTRAS[module]
        raise MissingExtra(f"{purpose} needs {module.split('.')[0]}: pip install 'ngcyto[{extra}]' "
                           f"({exc})") from None
