"""Reactions: the discrete residual on Dirichlet DOFs as the force a boundary exerts.

A boundary integral of the stress is only as good as the gradient trace of u_h, which is poor where the bead
starts a shear layer; the residual functional Σ_i w_i R_i over the DOFs of a boundary is the variationally
consistent flux and converges like the energy (docs/verification.md, "mesh convergence").
"""
from __future__ import annotations

import numpy as np
import ngsolve as ngs

from .unknowns import Unknowns


class Reactions:
    """Σ_i w_i R_i over the DOFs of one component of a field on a boundary region, for the residual of the
    current state (``residual.reaction``, the full residual including the Dirichlet rows)."""

    def __init__(self, mesh: ngs.Mesh, unknowns: Unknowns, residual):
        self.mesh, self.unknowns, self.residual = mesh, unknowns, residual
        self._scratch = ngs.GridFunction(unknowns.fes)
        self._unweighted: dict[tuple, np.ndarray] = {}

    def weights(self, component: int, region: str, weight, field: str = "u") -> np.ndarray:
        """Coefficients of ``weight`` interpolated into the trace of one component of ``field`` on ``region``
        (zero elsewhere): the test function whose residual is a (weighted) reaction.  A view of one scratch
        vector, overwritten by the next call."""
        g = self._scratch
        g.vec[:] = 0.0
        self.unknowns.component_gf(g, field, component).Set(weight, ngs.BND, definedon=self.mesh.Boundaries(region))
        return g.vec.FV().NumPy()

    def total(self, component: int, region: str) -> float:
        """Σ of the residual over the Dirichlet DOFs of ``region`` (the internal force on them)."""
        key = (component, region)
        if key not in self._unweighted:
            self._unweighted[key] = self.weights(component, region, 1.0).copy()
        return float(np.dot(self.residual.reaction, self._unweighted[key]))

    def weighted(self, component: int, region: str, weight: ngs.CoefficientFunction) -> float:
        """Σ_i w_i R_i: the discrete counterpart of ∮ w (P N)·e_component dA."""
        return float(np.dot(self.residual.reaction, self.weights(component, region, weight)))
