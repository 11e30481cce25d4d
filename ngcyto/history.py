"""The Maxwell branches' history at the quadrature points (paper Eq. 40).

S_hyp of the last converged state and each branch's S_ve,i live as point values on an ``IntegrationRuleSpace``
(the rule the volume forms integrate with), so the update S_ve,i ← e^(−Δt/τ_i) S_ve,i + w_i θ_i (S_hyp −
S_hyp^old) is plain vector arithmetic.  The step energy (:func:`ngcyto.viscoelastic.step_energy`) reads the
frozen history H = Σ_i (e^(−Δt/τ_i) S_ve,i) − (Σ_i w_i θ_i) S_hyp^n from one GridFunction,
:attr:`MaxwellHistory.tensor`, whatever the number of branches (:mod:`ngcyto.relaxation`).
"""
from __future__ import annotations

import ngsolve as ngs
import numpy as np


def as_matrix(gf: ngs.GridFunction, d: int) -> ngs.CoefficientFunction:
    """A d × d matrix CoefficientFunction of a GridFunction with d² scalar components."""
    return ngs.CF(tuple(gf.components), dims=(d, d))


class MaxwellHistory:
    """S_ve,i^n of each branch, S_hyp^n and the frozen history tensor H of Eq. 40 on the integration-rule space
    ``irs``.  ``Sve_old`` holds the branches' sum S_ve^n (the skeleton's Maxwell stress); the branches themselves are
    the rows of :attr:`branch_stress`, sized by :meth:`initialize` (a Problem retargeted to a scene with another
    number of branches keeps its forms)."""

    def __init__(self, irs, d: int):
        self.d = d
        space = irs ** (d * d)
        self.Sve_old, self.Shyp_old, self._tmp = (ngs.GridFunction(space) for _ in range(3))
        # H held as point values in one GridFunction, set whenever Δt or the history changes, rather than as
        # the expression p_decay·S_ve − p_wtheta·S_hyp: the Variation linearization evaluates every GridFunction
        # of the energy once per pair of proxy components, and reading 4 components instead of 8 made the
        # skeleton energy's linearization 1.5× cheaper (studies/bench_forms.py)
        self.history_tensor = ngs.GridFunction(space)
        self.tensor = as_matrix(self.history_tensor, d)
        self.S_hyp_flat = None  # S_hyp of the current state, flattened (set by the problem)
        self.branch_stress = np.zeros((1, self.Sve_old.vec.size))  # S_ve,i: one row per relaxing branch

    def update_tensor(self, decays: np.ndarray, wthetas: np.ndarray) -> None:
        """H = Σ_i e^(−Δt/τ_i) S_ve,i^n − (Σ_i w_i θ_i) S_hyp^n (Eq. 40) at the integration points; ``decays`` and
        ``wthetas`` per branch (:meth:`ngcyto.relaxation.Viscoelasticity.step_coefficients`)."""
        h = self.history_tensor.vec.FV().NumPy()
        h[:] = decays[0] * self.branch_stress[0]
        for decay, row in zip(decays[1:], self.branch_stress[1:]):
            h += decay * row
        h -= wthetas.sum() * self.Shyp_old.vec.FV().NumPy()

    def commit(self, decays: np.ndarray, wthetas: np.ndarray) -> None:
        """Accept the current state: S_hyp evaluated once at the points, each S_ve,i updated by Eq. 40."""
        self._tmp.Interpolate(self.S_hyp_flat)
        shyp_old = self.Shyp_old.vec.FV().NumPy()
        snew = self._tmp.vec.FV().NumPy()
        increment = snew - shyp_old
        for decay, wtheta, row in zip(decays, wthetas, self.branch_stress):
            row *= decay
            row += wtheta * increment
        self._sum_branches()
        shyp_old[:] = snew
        self.update_tensor(decays, wthetas)

    def _sum_branches(self) -> None:
        sve = self.Sve_old.vec.FV().NumPy()
        sve[:] = self.branch_stress[0]
        for row in self.branch_stress[1:]:
            sve += row

    def initialize(self, decays: np.ndarray, wthetas: np.ndarray) -> None:
        """S_ve,i = 0 for each of ``len(decays)`` branches and S_hyp of the current (reference) state."""
        self.branch_stress = np.zeros((len(decays), self.Sve_old.vec.size))
        self.Sve_old.vec[:] = 0
        self.Shyp_old.Interpolate(self.S_hyp_flat)
        self.update_tensor(decays, wthetas)

    def checkpoint(self) -> tuple:
        return self.branch_stress.copy(), self.Shyp_old.vec.FV().NumPy().copy()

    def restore(self, saved: tuple, decays: np.ndarray, wthetas: np.ndarray) -> None:
        self.branch_stress[:] = saved[0]
        self._sum_branches()
        self.Shyp_old.vec.FV().NumPy()[:] = saved[1]
        self.update_tensor(decays, wthetas)

    def arrays(self) -> dict:
        """The history as arrays (saved with a failed state)."""
        return dict(S_ve=self.Sve_old.vec.FV().NumPy().copy(), S_hyp=self.Shyp_old.vec.FV().NumPy().copy(),
                    S_ve_branches=self.branch_stress.copy())

    def projected_stress(self, mesh: ngs.Mesh, order: int, dx) -> ngs.CoefficientFunction:
        """S_ve^n as a d × d CF usable anywhere (volume or boundary): the point values L2-projected elementwise
        onto polynomials of ``order`` (the displacement's), so that the bead traction can be evaluated.  The
        mass matrix is factored on the first call."""
        if not hasattr(self, "_l2"):
            self._l2 = ngs.L2(mesh, order=order) ** (self.d * self.d)
            self._l2gf = ngs.GridFunction(self._l2)
            uu, vv = self._l2.TnT()
            m = ngs.BilinearForm(self._l2)
            m += ngs.InnerProduct(ngs.CF(tuple(uu)), ngs.CF(tuple(vv))) * dx
            m.Assemble()
            self._l2inv = m.mat.Inverse(inverse="sparsecholesky")
            self._l2rhs = ngs.LinearForm(ngs.InnerProduct(ngs.CF(tuple(self.Sve_old.components)),
                                                          ngs.CF(tuple(vv))) * dx)
        self._l2rhs.Assemble()
        self._l2gf.vec.data = self._l2inv * self._l2rhs.vec
        return as_matrix(self._l2gf, self.d)
