import numpy as np
import ngsolve as ngs
import pytest
from netgen.geom2d import unit_square

ngs.ngsglobals.msg_level = 0


@pytest.fixture(scope="session")
def point_mesh():
    """A tiny mesh for evaluating CoefficientFunctions at a point."""
    return ngs.Mesh(unit_square.GenerateMesh(maxh=0.5))


def evaluate(cf, mesh, x=0.3, y=0.4):
    v = cf(mesh(x, y))
    return np.array(v, dtype=float) if isinstance(v, tuple) else float(v)


def docs_tables():
    """docs/_tables.py (the tables the docs print from the code), loaded from its file: docs/ is not a package."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("docs_tables", Path(__file__).parent.parent / "docs" / "_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def fitted_order(h, err):
    """Slope of log(err) against log(h)."""
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])
