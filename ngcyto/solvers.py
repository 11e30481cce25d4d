"""Direct solvers for the Newton systems: which one ``linear_solver="auto"`` picks, and how it factorizes."""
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


#: NGSolve's PARDISO interface sets MKL's iparm[7] (iterative refinement steps) to 16; MKL's own default, 0, refines
#: (two steps) only where the factorization perturbed a pivot.  The Newton matrices here have no perturbed pivot
#: (iparm[13] = 0), yet every solve ran 2–5 refinement steps that moved the relative residual from 1e-13 to 3e-14:
#: a solve cost 4–7× the triangular solves it needs (the five-field Brinkman system: 15 against 2.1 ms; docs/
#: performance.md "Cost of a Newton iteration").  Newton's tolerance is 1e-9 at the tightest, so the refinement buys
#: nothing; the flags go in through NGSolve's ``inverse_flags`` (MKL PARDISO iparm reference:
#: https://www.intel.com/content/www/us/en/docs/onemkl/developer-reference-c/2025-1/pardiso-iparm-parameter.html)
PARDISO_FLAGS = {"refinement": 0}


def factorize(mat, freedofs, linear_solver: str):
    """``mat.Inverse(freedofs, inverse=linear_solver)``, with :data:`PARDISO_FLAGS` for PARDISO."""
    if linear_solver == "pardiso":
        from pyngcore import Flags  # NGSolve's flags type (netgen's core module)

        mat.inverse_flags = Flags(PARDISO_FLAGS)
    return mat.Inverse(freedofs, inverse=linear_solver)
