"""Darcy–Brinkman pore flow (paper Eqs. 9, 12, 29 second line, 34, 36f, 44).

Eulerian, nondimensional: τ_pe w = −∇_x p_pore + τ_vis ∇_x² w.  Pulled back exactly
(docs/model.md, note 4), ∇_x² w = (1/J) ∇_X·(J (∇_X w) C^{-1}); multiplied by J and tested with w̃
(w̃ = 0 where w is prescribed, no-slip on every surface) it reads

    ∫ [ τ_pe J w·w̃ + J (F^{-T} ∇_X p_pore)·w̃ + τ_vis J (∇_X w C^{-1}) : ∇_X w̃ ] dX = 0.

The paper's Eqs. 29/34 write ∇_X·[∇_X(J C^{-1} w)] and its weak form 36f differs again; both
differentiate J C^{-1}, which the exact pull-back does not, and agree with it only for small strain.
We build the exact form only.  The mass balance uses the flux J F^{-1} w:

    ∫ [ −(J − J_n) q + Δt (J F_θ^{-1} w_θ)·∇q ] dX = 0,

the boundary term vanishing because w = 0 on walls.  The w equation is multiplied by Δt so that the
(p, w) coupling is symmetric.  Viscous stress on the bead (Eq. 44): σ_vis = τ_vis ∇_x w.
"""
from __future__ import annotations

import ngsolve as ngs


def brinkman_residual(F, p_grad, w, grad_w, w_test, grad_w_test, tau_pe: float, tau_vis: float,
                      dt: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
    """Residual density of the pulled-back Brinkman equation (times −Δt, see module docstring)."""
    J = ngs.Det(F)
    Finv = ngs.Inv(F)
    Cinv = Finv * Finv.trans
    momentum = (tau_pe * J * ngs.InnerProduct(w, w_test) + J * ngs.InnerProduct(Finv.trans * p_grad, w_test)
                + tau_vis * J * ngs.InnerProduct(grad_w * Cinv, grad_w_test))
    return -dt * momentum


def brinkman_flux_residual(q_grad, J_old, F_theta, w_theta, dt) -> ngs.CoefficientFunction:
    """(J_n − 1) q-free part of the mass balance with the Brinkman flux: Δt (J F_θ^{-1} w_θ)·∇q."""
    return dt * ngs.InnerProduct(ngs.Det(F_theta) * ngs.Inv(F_theta) * w_theta, q_grad)


def viscous_traction(F, grad_w, tau_vis: float, n) -> ngs.CoefficientFunction:
    """σ_vis n da per unit reference area: τ_vis J (∇_X w) C^{-1} N (Eq. 44 with Nanson's formula)."""
    J = ngs.Det(F)
    Finv = ngs.Inv(F)
    return tau_vis * J * grad_w * Finv * Finv.trans * n
