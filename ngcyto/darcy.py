"""Darcy pore flow (paper Eqs. 10, 11, 27, 29 first line, 32, 34, 36c, 36e).

With Darcy's law the perfusion velocity w = −(1/τ_pe) F^{-T} ∇_X p_pore is an
explicit function of the pore pressure, and ΔV_f = J − 1 (Eq. 26), so the
fluid mass balance (Eq. 32) becomes a diffusion equation for p_pore.  Its weak
form, integrated over one step, has no potential and enters as a residual:

    ∫ [ −(J − J_n) q − (Δt/τ_pe) K(u_θ) ∇p_θ · ∇q ] dX = 0,   K = J C^{-1},

with u_θ, p_θ the θ-weighted states (θ = ½ implicit midpoint, θ = 1 backward
Euler).  The −(J − 1) q part comes from the constraint energy −p_pore (J − 1),
so only the remainder is returned here.  No-penetration on every boundary is
the natural condition of this form.
"""
from __future__ import annotations

import ngsolve as ngs


def mobility(F: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
    """Pulled-back permeability tensor K = J F^{-1} F^{-T} = J C^{-1} (per unit 1/τ_pe)."""
    Finv = ngs.Inv(F)
    return ngs.Det(F) * Finv * Finv.trans


def darcy_residual(
    q: ngs.CoefficientFunction,
    J_old: ngs.CoefficientFunction,
    F_theta: ngs.CoefficientFunction,
    grad_p_theta: ngs.CoefficientFunction,
    grad_q: ngs.CoefficientFunction,
    dt_over_tau_pe: ngs.CoefficientFunction,
) -> ngs.CoefficientFunction:
    """Residual density (J_n − 1) q − (Δt/τ_pe) K(F_θ) ∇p_θ·∇q (see module docstring)."""
    return (J_old - 1) * q - dt_over_tau_pe * ngs.InnerProduct(mobility(F_theta) * grad_p_theta, grad_q)
