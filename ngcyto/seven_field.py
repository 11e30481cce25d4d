"""The paper's seven-field system (Eqs. 36a–e, 37), kept to measure what the reduction buys.

Unknowns u, p (skeleton pressure), ΔV_f, p_pore, w (d components): d + 3 + d scalar fields, 7 in 2D,
P1 except u (P2 for Taylor–Hood; all P1 with P1-stabilized, the paper's discretization).  Eq. 36a is the
u-derivative of the step energy Ψ_skel,step(C) − p (J − 1) (the pore-shell energy Ψ_fl is *not* in it:
the fluid pressure enters through Eq. 36d), differentiated by ``Variation`` like the reduced form's; its p-derivative
−(J − 1) p̃ is completed to Eq. 36b by the ΔV_f p̃ term here.  The remaining equations, one step of
the θ-method multiplied by Δt:

    36b   ΔV_f p̃                                          (with −(J − 1) p̃ from the energy)
    36c   (ΔV_f − ΔV_f^n) ṽ − Δt (J F^{-1} w)_θ · ∇ṽ       (+ its boundary term where drained, below)
    36d   (p_pore − p − p_fl(ΔV_f)) p̃_pore                 (Eq. 28 as an L2 projection)
    36e   (w + F^{-T} ∇p_pore / τ_pe) · w̃                  (Darcy, Eq. 34, at t^{n+1})

with (J F^{-1} w)_θ evaluated at F_θ and w_θ = θ w + (1 − θ) w^n, the same θ-weighting as the
reduced Darcy flux.  Eliminating ΔV_f = J − 1, p = p_pore − p_fl and w gives the reduced form of
:mod:`ngcyto.darcy` exactly in the continuum; discretely the two differ because w is the L2
projection of the P1 pressure gradient onto continuous P1 — the paper's discretization.

The five-field system (``Scene.formulation = "five-field"``) keeps u, p, ΔV_f, p_pore and eliminates w
only; it needs nothing here (one energy and the reduced Darcy residual, :class:`ngcyto.problem.Problem`).
"""
from __future__ import annotations

import ngsolve as ngs

from .kinematics import jacobian
from .materials import pore_fluid_pressure


def pulled_back_flux(F: ngs.CoefficientFunction, w: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
    """J F^{-1} w: the Piola pull-back of the perfusion flux (Eq. 36c)."""
    return jacobian(F) * (ngs.Inv(F) * w)


def seven_field_residual(
    F: ngs.CoefficientFunction,
    F_theta: ngs.CoefficientFunction,
    fields: dict,
    tests: dict,
    h_over_r: float,
    dt: ngs.CoefficientFunction,
    inv_tau_pe: ngs.CoefficientFunction,
) -> ngs.CoefficientFunction:
    """Residual density of Eqs. 36b (the ΔV_f part), 36c, 36d, 36e.

    ``fields``: trial ``p``, ``dvf``, ``p_pore``, ``w`` (vector), ``grad_p_pore``, the θ-weighted
    ``w_theta`` and the previous ``dvf_old``; ``tests``: ``p``, ``dvf``, ``grad_dvf``, ``p_pore``, ``w``.
    """
    f, t = fields, tests
    flux = pulled_back_flux(F_theta, f["w_theta"])
    r = f["dvf"] * t["p"]
    r = r + (f["dvf"] - f["dvf_old"]) * t["dvf"] - dt * ngs.InnerProduct(flux, t["grad_dvf"])
    r = r + (f["p_pore"] - f["p"] - pore_fluid_pressure(1 + f["dvf"], h_over_r)) * t["p_pore"]
    darcy_w = f["w"] + inv_tau_pe * (ngs.Inv(F).trans * f["grad_p_pore"])
    return r + ngs.InnerProduct(darcy_w, t["w"])


def drained_boundary_flux(
    F_theta: ngs.CoefficientFunction,
    w_theta: ngs.CoefficientFunction,
    test_dvf: ngs.CoefficientFunction,
    drained: ngs.CoefficientFunction,
    dt: ngs.CoefficientFunction,
) -> ngs.CoefficientFunction:
    """Eq. 36c's boundary term Δt (J F^{-1} w)_θ · N ṽ where the pore fluid drains (p_pore = 0).

    Why: ṽ does not vanish on a drained boundary (ΔV_f is free there), so dropping the term would
    close it to flow.  It needs the full ∇u on the boundary, so it is integrated over element
    boundaries (``dx(element_boundary=True)``), where the trial gradient is the volume one, with
    ``drained`` = 1 on the drained facets and 0 on every other facet.
    """
    n = ngs.specialcf.normal(F_theta.dims[0])  # outward normal of the element = of Ω on ∂Ω
    return drained * dt * ngs.InnerProduct(pulled_back_flux(F_theta, w_theta), n) * test_dvf
