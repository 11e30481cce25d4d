"""P1–P1 pressure stabilization (paper Eq. 37).

Eq. 37 adds the small-scale displacement u' = −(α_s h²/(2μ)) F^{-T} ∇p to the
incompressibility residual, tested with H ∇q where H is read as the cofactor
J F^{-T} (docs/model.md, note 5).  The result is a pressure Laplacian

    −(α_s h² / 2μ) ∫ J C^{-1} ∇p · ∇q dX,

i.e. an artificial permeability.  Sign: the paper's "+∫ u'·H∇q" read literally
has the opposite sign, which destabilizes the saddle point; we use the sign of
Brezzi–Pitkäranta (the same sign as physical Darcy flow).  For P1 displacement
J is elementwise constant, so ∇p = ∇p_pore inside each element.

μ: ``"filament"`` uses the filament stiffness c (= 1); ``"eq38"`` uses μ_e of
Eq. 38, floored at :data:`EQ38_FLOOR` so that α = 1 (μ_e = 0) does not divide by zero.
"""
from __future__ import annotations

import ngsolve as ngs

from .darcy import mobility
from .materials import network_shear_modulus

#: lower bound on μ_e in the ``"eq38"`` mode (the reference μ_e at α ≈ 1.01)
EQ38_FLOOR = 1e-2


def stabilization_modulus(kind: str, C: ngs.CoefficientFunction, alpha: float) -> ngs.CoefficientFunction:
    if kind == "filament":
        return ngs.CF(1.0)
    if kind == "eq38":
        mu = network_shear_modulus(C, alpha)
        return ngs.IfPos(mu - EQ38_FLOOR, mu, EQ38_FLOOR)
    raise ValueError(f"stabilization_modulus={kind!r}; allowed: 'filament', 'eq38'")


def stabilization_residual(
    F: ngs.CoefficientFunction,
    grad_p: ngs.CoefficientFunction,
    grad_q: ngs.CoefficientFunction,
    alpha_s: float,
    modulus: ngs.CoefficientFunction,
) -> ngs.CoefficientFunction:
    h = ngs.specialcf.mesh_size
    return -(alpha_s * h * h / (2 * modulus)) * ngs.InnerProduct(mobility(F) * grad_p, grad_q)
