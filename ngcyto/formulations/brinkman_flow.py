"""Darcy–Brinkman pore flow as a part of a formulation: the perfusion velocity w as an unknown and its terms.

Shared by the formulations that carry Brinkman flow (``reduced`` and ``five-field``): both keep p_pore as
the mass balance's multiplier, so the flow enters in the same way — the mass balance's flux form with the
Brinkman flux and the pulled-back Brinkman momentum equation (:mod:`ngcyto.brinkman`), and Nitsche's no-slip on
the walls (scene ``no_slip = "nitsche"``; docs/model.md, "No-slip").

A Darcy scene with ``darcy_flux = "mixed"`` builds the same w without its viscous term: the Brinkman
discretization at τ_vis = 0, where no wall condition is left but no-penetration, which the flux form of the mass
balance imposes weakly (docs/model.md, "Darcy flux").
"""
from __future__ import annotations

import ngsolve as ngs

from ..brinkman import brinkman_flux_residual, brinkman_residual, nitsche_no_slip_residual, wall_normal_height


class BrinkmanFlow:
    """The w unknown and its residuals for a formulation built on ``scene`` and ``bc``."""

    def __init__(self, scene, bc):
        self.scene, self.bc = scene, bc
        #: Darcy's law with w as an unknown (scene ``darcy_flux = "mixed"``): no viscous term, no wall condition
        self.darcy_limit = not scene.has_brinkman

    @property
    def weak_walls(self) -> bool:
        """Brinkman no-slip imposed by Nitsche's method on the spec's walls (scene ``no_slip = "nitsche"``)."""
        return not self.darcy_limit and self.scene.no_slip == "nitsche" and bool(self.bc.no_slip)

    def add_unknowns(self, unknowns, taylor_hood: bool) -> None:
        # Taylor–Hood: P2 w / P1 p (Stokes-stable); P1-stabilized: MINI (P1 + cubic bubble)
        bc, mesh = self.bc, unknowns.mesh
        wdir = bc.velocity_dirichlet or bc.displacement_dirichlet
        # the walls get Nitsche terms instead (residuals()), or none in the Darcy limit; symmetry lines stay strong
        if self.weak_walls or self.darcy_limit:
            walls = set(bc.no_slip.split("|"))
            wdir = tuple("|".join(r for r in comp.split("|") if r and r not in walls) for comp in wdir)
        W = ngs.VectorH1(mesh, order=2 if taylor_hood else 1,
                         **dict(zip(("dirichletx", "dirichlety", "dirichletz"), wdir)))
        if not taylor_hood:
            W.SetOrder(ngs.TRIG, 3)
            W.Update()
        unknowns.add("w", W)
        # τ_pe and τ_vis as Parameters: one Brinkman Problem (and its compiled code) serves a sweep
        self.p_tau_pe = ngs.Parameter(self.scene.tau_pe)
        self.p_tau_vis = None if self.darcy_limit else ngs.Parameter(self.scene.tau_vis)

    def residuals(self, ctx, terms) -> None:
        """Append to ``terms`` (:class:`~ngcyto.formulations.base.Terms`, built in the
        :class:`~ngcyto.formulations.base.FormContext` ``ctx``; this module is imported by that one) the mass
        balance's (J_n − 1) q and Brinkman flux, the momentum equation, and Nitsche's wall terms.  The
        formulation supplies −(J − 1) q or −ΔV_f q itself (its energy's δp_pore)."""
        trial, test, old = ctx.trial, ctx.test, ctx.old
        grad, vec, grad_vec = ctx.coords.grad_scalar, ctx.coords.vector, ctx.coords.grad
        p, q = trial["p_pore"], test["p_pore"]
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

    def set_step(self, scene) -> None:
        """Set τ_pe and τ_vis of ``scene`` (the formulation's, after a retarget)."""
        self.p_tau_pe.Set(scene.tau_pe)
        if self.p_tau_vis is not None:
            self.p_tau_vis.Set(scene.tau_vis)
