"""The paper's seven-field system (Eqs. 36a–e, 37; u, p, ΔV_f, p_pore, w; Darcy flow), kept to measure what
the reduction buys.  The equations are in :mod:`ngcyto.seven_field`; this module says which unknowns
carry them and how they enter the form.
"""
from __future__ import annotations

import ngsolve as ngs

from ..seven_field import drained_boundary_flux, seven_field_residual
from .base import FormContext, Terms, constraint_energy, skeleton_step_energy
from .five_field import VolumeChangeFormulation


class SevenField(VolumeChangeFormulation):
    name = "seven-field"
    # ∫ p_pore = 0 with the multiplier in the rows of Eq. 36b: a bordered system is regular only if the
    # multiplier's column is not in the range of the Jacobian, whose left null vector is 1 on the 36b and 36c
    # rows; in the 36d rows (what λ p_pore in the energy gives) it is, and p came out garbage
    multiplier_rows = "p"
    allows_shift = False
    shift_refusal = ("pinning a pore-pressure DOF removes one row of the L2 projection Eq. 36d and leaves a spurious "
                     "pressure mode (Newton stalls); use 'multiplier' or 'auto'")

    def add_unknowns(self, unknowns, order_u, taylor_hood):
        super().add_unknowns(unknowns, order_u, taylor_hood)
        unknowns.add("w", ngs.VectorH1(unknowns.mesh, order=1))
        self.p_inv_tau_pe = ngs.Parameter(1 / self.scene.tau_pe)

    def terms(self, ctx: FormContext) -> Terms:
        s, trial, test, old = ctx.scene, ctx.trial, ctx.test, ctx.old
        grad, vec = ctx.coords.grad_scalar, ctx.coords.vector
        fields = dict(p=trial["p"], dvf=trial["dvf"], p_pore=trial["p_pore"], w=vec(trial["w"]),
                      grad_p_pore=grad(trial["p_pore"]),
                      w_theta=ctx.theta * vec(trial["w"]) + (1 - ctx.theta) * vec(old["w"]), dvf_old=old["dvf"])
        tests = dict(p=test["p"], dvf=test["dvf"], grad_dvf=grad(test["dvf"]), p_pore=test["p_pore"], w=vec(test["w"]))
        terms = Terms(skeleton_step_energy(ctx.F, s, ctx.history, ctx.wtheta, pore_shell=False,
                                           network=ctx.network_energy),
                      constraint_energy(ctx.F, trial["p"]),
                      residuals=[seven_field_residual(ctx.F, ctx.F_theta, fields, tests, s.h_over_r, ctx.dt,
                                                      self.p_inv_tau_pe)])
        if self.bc.pressure_dirichlet:
            mesh = ctx.unknowns.mesh
            drained = ngs.GridFunction(ngs.FacetFESpace(mesh, order=0))
            drained.Set(1.0, definedon=mesh.Boundaries(self.bc.pressure_dirichlet))
            terms.boundary = drained_boundary_flux(ctx.F_theta, fields["w_theta"], tests["dvf"], drained, ctx.dt)
        return terms

    def stabilized_pressure(self, ctx):
        # Eq. 37 literally: the seven-field volume constraint (Eq. 36b) holds at each time, not per step, so the
        # perturbation acts on p itself.  On the increment (as in the reduced form) nothing holds p's checkerboard
        # mode, which then alternates from step to step: adaptive steps stopped at the first step of regimes II,
        # V and VII on the draft mesh (error estimate 0.06–0.15)
        grad = ctx.coords.grad_scalar
        return grad(ctx.trial["p"]), grad(ctx.test["p"])

    def set_step(self, dt):
        super().set_step(dt)
        self.p_inv_tau_pe.Set(1 / self.scene.tau_pe)
