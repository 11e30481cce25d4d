"""The five-field system: u, p, ΔV_f, p_pore with Darcy's w eliminated exactly (Darcy flow, Taylor–Hood);
with Brinkman flow w is a sixth unknown (:mod:`ngcyto.formulations.brinkman_flow`).

Π = Ψ_skel,step − p (J − 1 − ΔV_f) − p_pore ΔV_f + Ψ_fl(ΔV_f): its δΔV_f is Eq. 36d, δp Eq. 36b, δu
Eq. 36a; δp_pore (−ΔV_f q̃) plus the Darcy residual (whose (J_n − 1) q̃ equals ΔV_f^n q̃ by Eq. 36b of the
last step) is Eq. 36c with w eliminated.  The pore-shell energy acts on the P1 volume change ΔV_f rather
than pointwise on J − 1 (docs: model choices, "formulations").
"""
from __future__ import annotations

import ngsolve as ngs

from ..darcy import darcy_residual
from ..materials import pore_fluid_energy, pore_fluid_pressure
from .base import FormContext, Formulation, Terms, constraint_energy, skeleton_step_energy


class VolumeChangeFormulation(Formulation):
    """Common to the five- and seven-field systems: p and ΔV_f as P1 unknowns after p_pore."""

    volume_change_unknown = True

    @property
    def failure_hint(self):
        if self.scene.alpha != 1.0:
            return None
        # see Scene.resolved_formulation: singular at rest without pre-stretch
        return (f"formulation={self.scene.formulation!r} at alpha=1: without pre-stretch the network has no shear "
                "stiffness (1 - 1/alpha = 0) and a system with the volume change as an unknown has a singular "
                "Jacobian at rest (measured for five-field); use formulation='reduced' (what 'auto' picks at "
                "alpha=1) or alpha > 1.")

    def add_unknowns(self, unknowns, order_u, taylor_hood):
        mesh = unknowns.mesh
        unknowns.add("p_pore", ngs.H1(mesh, order=1, dirichlet=self.bc.pressure_dirichlet))
        unknowns.add("p", ngs.H1(mesh, order=1))
        unknowns.add("dvf", ngs.H1(mesh, order=1))

    def state(self, current, F, J):
        # the unknowns themselves: p, and p_fl of ΔV_f (Eq. 36d)
        dvf = current["dvf"]
        return dict(volume_change_cf=dvf, p_fl_cf=pore_fluid_pressure(1 + dvf, self.scene.h_over_r), p_cf=current["p"])


class FiveField(VolumeChangeFormulation):
    name = "five-field"
    shifted_fields = ("p",)  # the null mode: a constant added to p_pore, and to p with it (Eq. 36d)
    carries_brinkman = True

    def add_unknowns(self, unknowns, order_u, taylor_hood):
        super().add_unknowns(unknowns, order_u, taylor_hood)
        if self.brinkman is not None:
            self.brinkman.add_unknowns(unknowns, taylor_hood)

    def terms(self, ctx: FormContext) -> Terms:
        s, trial, old = ctx.scene, ctx.trial, ctx.old
        p_pore, dvf = trial["p_pore"], trial["dvf"]
        # Eq. 36a: −p (J − 1) with the skeleton pressure p, no pore shell (Eq. 36d has it); a third energy so the
        # costly ones see few proxy components (Terms)
        terms = Terms(skeleton_step_energy(ctx.F, s, ctx.history, ctx.wtheta, pore_shell=False,
                                           network=ctx.network_energy),
                      constraint_energy(ctx.F, trial["p"]),
                      energies=[(trial["p"] - p_pore) * dvf + pore_fluid_energy(1 + dvf, s.h_over_r)])
        if self.brinkman is not None:  # the same mass balance with the Brinkman flux, and w's momentum equation
            self.brinkman.residuals(ctx, terms)
        else:
            grad, q = ctx.coords.grad_scalar, ctx.test["p_pore"]
            grad_p_theta = ctx.theta * grad(p_pore) + (1 - ctx.theta) * grad(old["p_pore"])
            terms.residuals.append(darcy_residual(q, ctx.J_old, ctx.F_theta, grad_p_theta, grad(q), ctx.dt_tau))
        return terms
