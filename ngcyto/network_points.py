"""A direction-sum network evaluated once per quadrature point, not once per pair of dual numbers.

NGSolve linearizes a ``Variation`` energy by evaluating it with second-order dual numbers once per pair of the
proxy components it depends on (21 pairs for the axisymmetric displacement), and its residual with first-order
ones once per component.  For the isotropic network (:func:`ngcyto.materials.isotropic_network_energy`, 71
directions at degree 27 in an axisymmetric scene) that repeats every direction's square root about 30 times per
point and Newton iteration: 80 % of the step's cost (docs/performance.md "Against the FEniCS peer").

:class:`PointwiseNetwork` evaluates the same energy Ψ(c) of the packed isochoric components c of C̄
(:func:`ngcyto.materials.packed_components`) at the points of the volume rule, in plain numbers, together with its
gradient g = ∂Ψ/∂c and Hessian H = ∂²Ψ/∂c² at the current state c₀, and gives the forms the second-order model

    Ψ₀(c) = g·(c − c₀) + ½ (c − c₀)·H (c − c₀) = b·c + ½ c·H c + const,   b = g − H c₀,

whose first and second derivatives at c = c₀ are Ψ's own (the forms read b and H, not c₀: each point-held quantity
is read once per pair of dual numbers, and fewer components are cheaper).  Its gradient at c₀ is g for any H, so a
state refresh needs no new Hessian: b is formed with the last one, and a linearization refreshes both.  So a
residual or a linearization evaluated at the state the points were refreshed at is exact — the same numbers as the
direct energy to round-off (tests/test_network_points.py) — and only c's dependence on the displacement (C̄ =
J^(−2/d) FᵀF, a few operations) goes through the dual numbers.  g and H come from the per-filament law
:func:`ngcyto.materials.filament_energy` by NGSolve's symbolic ``Diff`` (ψ′, ψ″ of every direction's I₄ at once) and
the chain rule of the linear map I₄ = N c (g = Nᵀ diag(w) ψ′, H = Nᵀ diag(w ψ″) N): no stress is written by hand.

The model is only right at the state it was refreshed at: :meth:`PointwiseNetwork.refresh` is called by the
residual and the Jacobian before every evaluation (:class:`ngcyto.newton.Residual`, :class:`ngcyto.newton.Jacobian`)
and skips the work when the state has not changed since (the predictor's and the history's evaluations at a
converged state cost nothing more).
"""
from __future__ import annotations

from typing import Callable

import numpy as np
import ngsolve as ngs

from .kinematics import isochoric_cauchy_green
from .materials import DirectionRule, packed_components, stretch_derivatives


class PointwiseNetwork:
    """Ψ_hyp of a :class:`~ngcyto.materials.DirectionRule` network held at the points of ``irs`` on ``mesh``.

    ``C_current`` is C of the current state (a CF of the GridFunction the problem solves for); ``compile`` is
    applied to the point expressions (the problem's ``scene.compile``).  ``refresh_count`` and
    ``hessian_count`` count the evaluations that did work.

    How the points are evaluated (docs/performance.md "Against the FEniCS peer"): NGSolve evaluates the packed C̄
    and ψ′, ψ″ of every direction's I₄ at all points at once (``cf(mesh.MapToAllElements(...))``); the linear maps
    g = Nᵀ diag(w) ψ′ and H = Σ_k w_k ψ″_k N_k ⊗ N_k are numpy products.  Interpolating the same expressions into
    the GridFunctions cost 3–8× more (an ``Interpolate`` into many components projects each one element by
    element).
    """

    def __init__(self, mesh: ngs.Mesh, irs, rule: DirectionRule, alpha: float, C_current: ngs.CoefficientFunction,
                 compile: Callable = lambda cf: cf):
        self.rule, self.alpha = rule, alpha
        self.m = m = len(rule.pairs)
        # several filament families: the directions grouped by pre-stretch, each group's ψ′, ψ″ one expression
        c_now = packed_components(isochoric_cauchy_green(C_current), rule.pairs)
        # Evaluated from the displacement itself: an IntegrationRuleSpace GridFunction read at ``MapToAllElements``
        # points under a TaskManager gave wrong values (NGSolve 6.2.2608; measured 2e-5 off), so no point-held
        # quantity enters these expressions
        self._N, self._w, d1, d2 = stretch_derivatives(rule, c_now, alpha)
        # the chain rule's linear maps with the weights folded in: g = G ψ′, H (flattened) = K ψ″
        self._G = (self._N * self._w[:, None]).T.copy()  # (m × n)
        self._K = np.einsum("ki,kj,k->ijk", self._N, self._N, self._w).reshape(m * m, rule.size)
        self._mips = mesh.MapToAllElements(irs.GetIntegrationRules(), ngs.VOL)  # the points, in irs order
        self._c_cf, self._d1_cf, self._d2_cf = compile(c_now), compile(d1), compile(d2)
        # one vector-valued GridFunction per quantity: the forms read each with one evaluation
        self.b_points = ngs.GridFunction(ngs.VectorValued(irs, m))
        self.hessian_points = ngs.GridFunction(ngs.VectorValued(irs, m * m))
        self.b, self.H = ngs.CF(self.b_points), ngs.CF(self.hessian_points).Reshape((m, m))
        npts = self.b_points.vec.size // m
        self._c = self._g = np.zeros((m, npts))  # c₀ and g at the points (components × points)
        self._hess = np.zeros((m, m, npts))  # always what hessian_points holds (b = g − H c₀ with the forms' H)
        self._state_at: np.ndarray | None = None
        self._hessian_at: np.ndarray | None = None
        self.refresh_count = self.hessian_count = 0

    def energy(self, C: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
        """The second-order model Ψ₀ of Ψ_hyp at the refreshed state, as a function of the trial C (units of c)."""
        c = packed_components(isochoric_cauchy_green(C), self.rule.pairs)
        return ngs.InnerProduct(self.b, c) + 0.5 * ngs.InnerProduct(self.H * c, c)

    def stress(self, C: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
        """S_hyp = 2 ∂Ψ/∂C at the refreshed state (C the current state's: the model's gradient there is Ψ's),
        by ``Diff`` of the model."""
        Cv = C.MakeVariable()
        return 2 * self.energy(Cv).Diff(Cv)

    @staticmethod
    def _store(gf: ngs.GridFunction, values_t: np.ndarray) -> None:
        """``values_t``: (components × points); a VectorValued vector holds one component after the other."""
        gf.vec.FV().NumPy()[:] = values_t.ravel()

    def _store_b(self) -> None:
        self._store(self.b_points, self._g - np.einsum("ijp,jp->ip", self._hess, self._c))

    def refresh(self, vec: np.ndarray, hessian: bool) -> None:
        """Evaluate c₀ and g (and H if ``hessian``) at the state ``vec`` (the problem's GridFunction values), unless
        they already belong to it."""
        if self._state_at is None or not np.array_equal(vec, self._state_at):
            self._c = self._c_cf(self._mips).T  # (m × points)
            self._g = self._G @ self._d1_cf(self._mips).T
            self._state_at = vec.copy()
            self._hessian_at = None
            self.refresh_count += 1
            if not hessian:
                self._store_b()  # with the last H: the gradient at c₀ is g all the same
        if hessian and self._hessian_at is None:
            self._hess = (self._K @ self._d2_cf(self._mips).T).reshape(self.m, self.m, -1)
            self._store(self.hessian_points, self._hess.reshape(self.m * self.m, -1))
            self._store_b()
            self._hessian_at = self._state_at
            self.hessian_count += 1

    def forget(self) -> None:
        """Drop the cached state (the next :meth:`refresh` evaluates)."""
        self._state_at = self._hessian_at = None

    def reset(self) -> None:
        """As built: no cached state and no last Hessian (b is then formed with H = 0, as in the first run), so a
        run of a reused problem repeats a fresh one's numbers and iterations."""
        self.forget()
        self._hess = np.zeros_like(self._hess)
        self.hessian_points.vec[:] = 0.0  # b's H and the forms' H must be the same: the gradient is b + H c₀
