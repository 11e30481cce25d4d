"""The reduced form: u and p_pore, the other fields eliminated exactly (docs: model choices, "unknowns").

ΔV_f = J − 1 (Eq. 26), p = p_pore − p_fl(J) (Eq. 28) and Darcy's w (Eq. 29) is explicit, so the
conservative part is one step energy Π = ∫ Ψ_skel,step(C) + Ψ_fl(J − 1) − p_pore (J − 1) dX and the
fluid mass balance a residual: the Darcy flux (:mod:`ngcyto.darcy`), or with Brinkman flow the perfusion
velocity w as an unknown (:mod:`ngcyto.brinkman`).  With τ_pe = ∞ nothing flows: p_pore is the
incompressibility multiplier and no fluid equation is built.
"""
from __future__ import annotations

import ngsolve as ngs

from ..darcy import darcy_residual
from ..materials import pore_fluid_pressure
from .base import FormContext, Formulation, Terms, constraint_energy, skeleton_step_energy


class Reduced(Formulation):
    name = "reduced"
    carries_brinkman = True

    def add_unknowns(self, unknowns, order_u, taylor_hood):
        unknowns.add("p_pore", ngs.H1(unknowns.mesh, order=1, dirichlet=self.bc.pressure_dirichlet))
        if self.brinkman is not None:
            self.brinkman.add_unknowns(unknowns, taylor_hood)

    def terms(self, ctx: FormContext) -> Terms:
        s, trial, test, old = ctx.scene, ctx.trial, ctx.test, ctx.old
        grad = ctx.coords.grad_scalar
        p, q = trial["p_pore"], test["p_pore"]
        # impermeable (τ_pe = ∞): ΔV_f ≡ 0, so Ψ_fl(J − 1) is 0 in the continuum; pointwise it only stiffens the
        # part of J − 1 the P1 pressure does not constrain (E_A 2.7 % high at h_bead 0.05; docs/model.md, choice 16)
        shell = s.has_fluid_flow
        terms = Terms(skeleton_step_energy(ctx.F, s, ctx.history, ctx.wtheta, pore_shell=shell,
                                           network=ctx.network_energy),
                      constraint_energy(ctx.F, p))
        if not s.has_fluid_flow:
            return terms
        if self.brinkman is not None:
            self.brinkman.residuals(ctx, terms)
        else:
            grad_p_theta = ctx.theta * grad(p) + (1 - ctx.theta) * grad(old["p_pore"])
            terms.residuals.append(darcy_residual(q, ctx.J_old, ctx.F_theta, grad_p_theta, grad(q), ctx.dt_tau))
        return terms

    def stabilized_pressure(self, ctx):
        # the increment p − p_old: Eq. 37 perturbs the displacement in the volume constraint (J(u + u') − 1 = 0
        # at every time), and the mass balance here is written per step, (J − J_old) + Δt·flux = 0, so its
        # consistent per-step form stabilizes the pressure increment.  Stabilizing p itself added a pressure
        # Laplacian at *every step*: the solution then depended on the number of steps (a zero-length step
        # changed it) and adaptive steps could not converge.
        grad = ctx.coords.grad_scalar
        return grad(ctx.trial["p_pore"]) - grad(ctx.old["p_pore"]), grad(ctx.test["p_pore"])

    def state(self, current, F, J):
        p_fl = pore_fluid_pressure(J, self.scene.h_over_r)
        return dict(volume_change_cf=J - 1, p_fl_cf=p_fl, p_cf=current["p_pore"] - p_fl)  # Eqs. 26, 28

