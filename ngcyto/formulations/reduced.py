"""The reduced form: u and p_pore, the other fields eliminated exactly (docs: model choices, "unknowns").

ΔV_f = J − 1 (Eq. 26), p = p_pore − p_fl(J) (Eq. 28) and Darcy's w (Eq. 29) is explicit, so the
conservative part is one step energy Π = ∫ Ψ_skel,step(C) + Ψ_fl(J − 1) − p_pore (J − 1) dX and the
fluid mass balance a residual: the Darcy flux (:mod:`ngcyto.darcy`), or with Brinkman flow the perfusion
velocity w as an unknown (:mod:`ngcyto.brinkman`).  With τ_pe = ∞ nothing flows: p_pore is the
incompressibility multiplier and no fluid equation is built.
"""
from __future__ import annotations

import ngsolve as ngs

from ..brinkman import brinkman_flux_residual, brinkman_residual, nitsche_no_slip_residual, wall_normal_height
from ..darcy import darcy_residual
from ..materials import pore_fluid_pressure
from .base import FormContext, Formulation, Terms, constraint_energy, skeleton_step_energy


class Reduced(Formulation):
    name = "reduced"

    @property
    def weak_walls(self) -> bool:
        """Brinkman no-slip imposed by Nitsche's method on the spec's walls (scene ``no_slip = "nitsche"``)."""
        return self.scene.has_brinkman and self.scene.no_slip == "nitsche" and bool(self.bc.no_slip)

    def add_unknowns(self, unknowns, order_u, taylor_hood):
        s, bc, mesh = self.scene, self.bc, unknowns.mesh
        unknowns.add("p_pore", ngs.H1(mesh, order=1, dirichlet=bc.pressure_dirichlet))
        if s.has_brinkman:
            # Taylor–Hood: P2 w / P1 p (Stokes-stable); P1-stabilized: MINI (P1 + cubic bubble)
            wdir = bc.velocity_dirichlet or bc.displacement_dirichlet
            if self.weak_walls:  # the walls get Nitsche terms instead (terms()); symmetry lines stay strong
                walls = set(bc.no_slip.split("|"))
                wdir = tuple("|".join(r for r in comp.split("|") if r and r not in walls) for comp in wdir)
            W = ngs.VectorH1(mesh, order=2 if taylor_hood else 1,
                             **dict(zip(("dirichletx", "dirichlety", "dirichletz"), wdir)))
            if not taylor_hood:
                W.SetOrder(ngs.TRIG, 3)
                W.Update()
            unknowns.add("w", W)
            # τ_pe and τ_vis as Parameters: one Brinkman Problem (and its compiled code) serves a sweep
            self.p_tau_pe, self.p_tau_vis = ngs.Parameter(s.tau_pe), ngs.Parameter(s.tau_vis)

    def terms(self, ctx: FormContext) -> Terms:
        s, trial, test, old = ctx.scene, ctx.trial, ctx.test, ctx.old
        grad, vec, grad_vec = ctx.coords.grad_scalar, ctx.coords.vector, ctx.coords.grad
        p, q = trial["p_pore"], test["p_pore"]
        # impermeable (τ_pe = ∞): ΔV_f ≡ 0, so Ψ_fl(J − 1) is 0 in the continuum; pointwise it only stiffens the
        # part of J − 1 the P1 pressure does not constrain (E_A 2.7 % high at h_bead 0.05; docs/model.md, choice 16)
        shell = s.has_fluid_flow
        terms = Terms(skeleton_step_energy(ctx.F, s, ctx.history, ctx.wtheta, pore_shell=shell),
                      constraint_energy(ctx.F, p))
        if not s.has_fluid_flow:
            return terms
        if s.has_brinkman:
            w, wt = trial["w"], test["w"]
            w_theta = ctx.theta * vec(w) + (1 - ctx.theta) * vec(old["w"])
            terms.residuals += [(ctx.J_old - 1) * q,
                                brinkman_flux_residual(grad(q), ctx.J_old, ctx.F_theta, w_theta, ctx.dt),
                                brinkman_residual(ctx.F, grad(p), vec(w), grad_vec(w), vec(wt), grad_vec(wt),
                                                  self.p_tau_pe, self.p_tau_vis, ctx.dt)]
            if self.weak_walls:
                n = vec(ngs.specialcf.normal(2))  # outward from the medium (into the bead on the bead)
                g = self.bc.wall_velocity
                terms.surface.append((nitsche_no_slip_residual(
                    ctx.F, vec(w), grad_vec(w), vec(wt), grad_vec(wt), n, self.p_tau_vis,
                    wall_normal_height(w.space.mesh, self.bc.no_slip), ctx.dt,
                    wall_velocity=None if g is None else vec(g)), self.bc.no_slip))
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

    def set_step(self, dt):
        if self.scene.has_brinkman:
            self.p_tau_pe.Set(self.scene.tau_pe)
            self.p_tau_vis.Set(self.scene.tau_vis)
