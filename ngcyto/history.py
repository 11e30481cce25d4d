"""The Maxwell branch's history at the quadrature points (paper Eq. 40).

S_ve and S_hyp of the last converged state live as point values on an ``IntegrationRuleSpace`` (the
rule the volume forms integrate with), so the update S_ve ← e^(−Δt/τ) S_ve + wθ (S_hyp − S_hyp^old) is
plain vector arithmetic.  The step energy (:func:`ngcyto.viscoelastic.step_energy`) reads the frozen
history H = e^(−Δt/τ_ve) S_ve^n − wθ S_hyp^n from one GridFunction, :attr:`MaxwellHistory.tensor`.
"""
from __future__ import annotations

import ngsolve as ngs


def as_matrix(gf: ngs.GridFunction, d: int) -> ngs.CoefficientFunction:
    """A d × d matrix CoefficientFunction of a GridFunction with d² scalar components."""
    return ngs.CF(tuple(gf.components), dims=(d, d))


class MaxwellHistory:
    """S_ve^n, S_hyp^n and the frozen history tensor H of Eq. 40 on the integration-rule space ``irs``."""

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

    def update_tensor(self, decay: float, wtheta: float) -> None:
        """H = e^(−Δt/τ_ve) S_ve^n − wθ S_hyp^n (Eq. 40) at the integration points."""
        h = self.history_tensor.vec.FV().NumPy()
        h[:] = decay * self.Sve_old.vec.FV().NumPy()
        h -= wtheta * self.Shyp_old.vec.FV().NumPy()

    def commit(self, decay: float, wtheta: float) -> None:
        """Accept the current state: S_hyp evaluated once at the points, S_ve updated by Eq. 40."""
        self._tmp.Interpolate(self.S_hyp_flat)
        sve = self.Sve_old.vec.FV().NumPy()
        shyp_old = self.Shyp_old.vec.FV().NumPy()
        snew = self._tmp.vec.FV().NumPy()
        sve *= decay
        sve += wtheta * (snew - shyp_old)
        shyp_old[:] = snew
        self.update_tensor(decay, wtheta)

    def initialize(self, decay: float, wtheta: float) -> None:
        """S_ve = 0 and S_hyp of the current (reference) state."""
        self.Sve_old.vec[:] = 0
        self.Shyp_old.Interpolate(self.S_hyp_flat)
        self.update_tensor(decay, wtheta)

    def checkpoint(self) -> tuple:
        return self.Sve_old.vec.FV().NumPy().copy(), self.Shyp_old.vec.FV().NumPy().copy()

    def restore(self, saved: tuple, decay: float, wtheta: float) -> None:
        self.Sve_old.vec.FV().NumPy()[:] = saved[0]
        self.Shyp_old.vec.FV().NumPy()[:] = saved[1]
        self.update_tensor(decay, wtheta)

    def arrays(self) -> dict:
        """The history as arrays (saved with a failed state)."""
        return dict(S_ve=self.Sve_old.vec.FV().NumPy().copy(), S_hyp=self.Shyp_old.vec.FV().NumPy().copy())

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
