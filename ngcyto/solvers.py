"""Direct solvers for the Newton systems: which one ``linear_solver="auto"`` picks."""
from __future__ import annotations

import os

import ngsolve as ngs

from .settings import LINEAR_SOLVERS


def resolve_linear_solver(name: str) -> str:
    """``"auto"``: PARDISO when NGSolve finds MKL, else UMFPACK (issue 6 item 2)."""
    if name not in LINEAR_SOLVERS:
        raise ValueError(f"linear_solver={name!r}: allowed values {LINEAR_SOLVERS}")
    if name != "auto":
        return name
    global _AUTO_SOLVER
    if _AUTO_SOLVER is None:
        # MKL (PARDISO) reads its threading layer when NGSolve first loads it, which the probe below does.  A run
        # holds MKL to one thread (simulate), and with the default Intel layer the idle OpenMP pool of libiomp5
        # slowed NGSolve's multithreaded assembly; the sequential layer loads no OpenMP runtime
        # (studies/bench_solvers.py).  Set here, not on import; setdefault: a user's own choice stands.
        os.environ.setdefault("MKL_THREADING_LAYER", "SEQUENTIAL")
        from netgen.geom2d import unit_square

        # maxh 0.2: 17 interior DOFs.  At maxh 0.5 there is no free DOF, and PARDISO rejects an empty matrix
        # ("phase 12: -1"): "auto" would never choose it even with MKL installed
        m = ngs.Mesh(unit_square.GenerateMesh(maxh=0.2))
        fes = ngs.H1(m, order=1, dirichlet=".*")
        u, v = fes.TnT()
        a = ngs.BilinearForm(u * v * ngs.dx).Assemble()
        try:
            a.mat.Inverse(fes.FreeDofs(), inverse="pardiso")
            _AUTO_SOLVER = "pardiso"
        except Exception:  # NGSolve raises when MKL is not loadable
            _AUTO_SOLVER = "umfpack"
    return _AUTO_SOLVER


_AUTO_SOLVER: str | None = None
