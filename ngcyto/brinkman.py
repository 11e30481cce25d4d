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

import math

import ngsolve as ngs


def brinkman_residual(F, p_grad, w, grad_w, w_test, grad_w_test, tau_pe: float, tau_vis: float | None,
                      dt: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
    """Residual density of the pulled-back Brinkman equation (times −Δt, see module docstring).

    ``tau_vis=None`` leaves out the viscous term: Darcy's law τ_pe J w·w̃ + J (F^{-T}∇p)·w̃ = 0 tested in w's
    space, the Darcy limit of this discretization (scene ``darcy_flux = "mixed"``; docs/model.md, "Darcy flux")."""
    J = ngs.Det(F)
    Finv = ngs.Inv(F)
    momentum = tau_pe * J * ngs.InnerProduct(w, w_test) + J * ngs.InnerProduct(Finv.trans * p_grad, w_test)
    if tau_vis is not None:
        momentum = momentum + tau_vis * J * ngs.InnerProduct(grad_w * (Finv * Finv.trans), grad_w_test)
    return -dt * momentum


def brinkman_flux_residual(q_grad, J_old, F_theta, w_theta, dt) -> ngs.CoefficientFunction:
    """(J_n − 1) q-free part of the mass balance with the Brinkman flux: Δt (J F_θ^{-1} w_θ)·∇q."""
    return dt * ngs.InnerProduct(ngs.Det(F_theta) * ngs.Inv(F_theta) * w_theta, q_grad)


#: γ of the Nitsche penalty γ τ_vis / h (Juntunen & Stenberg 2010): large enough for coercivity with P2 (and the
#: MINI space); E_A changes by < 0.1 % between γ = 10 and 100 on the bead pull (docs/model.md, "No-slip").
NITSCHE_PENALTY = 20.0


def wall_normal_height(mesh: ngs.Mesh, walls: str) -> ngs.GridFunction:
    """The length h in Nitsche's penalty γ τ_vis / h: for an element with a facet F on ``walls``, its height
    normal to F — 2|K|/|F| for a triangle, |K|/|F| for a quadrilateral (a wall-layer row: its thickness, not its
    length along the wall, which ``specialcf.mesh_size`` would give and which left the penalty 50× too weak on
    the thinnest rows; the penalty must dominate the inverse estimate ‖∇v·n‖²_F ≤ C/h_⊥ ‖∇v‖²_K).  Elsewhere the
    element's own size (never evaluated: the penalty lives on the walls).  Piecewise constant (L2, order 0);
    a 2D mesh (planar or the axisymmetric meridian section): a wall facet is one edge."""
    height = ngs.GridFunction(ngs.L2(mesh, order=0))
    height.Set(ngs.specialcf.mesh_size)
    area = ngs.Integrate(ngs.CF(1.0), mesh, element_wise=True)
    values = height.vec.FV().NumPy()
    for facet in mesh.Boundaries(walls).Elements():
        a, b = (mesh[v].point for v in facet.vertices)
        length = math.dist(a, b)
        for element in mesh[facet.edges[0]].elements:
            factor = 2.0 if mesh[element].type == ngs.ET.TRIG else 1.0
            values[element.nr] = factor * area[element.nr] / length
    return height


def nitsche_no_slip_residual(F, w, grad_w, w_test, grad_w_test, n, tau_vis, h, dt, wall_velocity=None,
                             penalty: float = NITSCHE_PENALTY) -> ngs.CoefficientFunction:
    """No-slip w = g on a wall imposed weakly (symmetric Nitsche), times −Δt like :func:`brinkman_residual`:

        − (τ_vis J ∇w C⁻¹ N)·w̃ − (τ_vis J ∇w̃ C⁻¹ N)·(w − g) + (γ τ_vis / h) (w − g)·w̃      on the wall.

    The first term is the boundary term of the integrated-by-parts viscous stress (consistency), the second keeps
    the form symmetric, the third is the penalty.  Every term carries τ_vis, so as τ_vis → 0 the wall condition
    fades with the viscous stress that needs it and the Darcy limit keeps only the no-penetration condition,
    which the mass balance's flux form imposes naturally (Juntunen & Stenberg, "Analysis of finite element
    methods for the Brinkman problem", Calcolo 47 (2010); docs/model.md, "No-slip").  A strong w = 0 instead
    keeps a boundary layer of width sqrt(τ_vis/τ_pe) that no practical mesh resolves as τ_vis → 0."""
    J = ngs.Det(F)
    Finv = ngs.Inv(F)
    Cinv = Finv * Finv.trans
    slip = w if wall_velocity is None else w - wall_velocity
    flux, flux_test = tau_vis * J * grad_w * Cinv * n, tau_vis * J * grad_w_test * Cinv * n
    return -dt * (-ngs.InnerProduct(flux, w_test) - ngs.InnerProduct(flux_test, slip)
                  + penalty * tau_vis / h * ngs.InnerProduct(slip, w_test))


def viscous_traction(F, grad_w, tau_vis: float, n) -> ngs.CoefficientFunction:
    """σ_vis n da per unit reference area: τ_vis J (∇_X w) C^{-1} N (Eq. 44 with Nanson's formula)."""
    J = ngs.Det(F)
    Finv = ngs.Inv(F)
    return tau_vis * J * grad_w * Finv * Finv.trans * n
