"""Bead forces and the apparent Young's modulus (paper Eqs. 42–45).

Sign convention: forces are the x-components of the force the bead exerts on
the medium per unit bead surface (divided by π a), i.e. the resistance the
tweezers feel; they are positive while the bead is pushed in +x.  In NGSolve
``specialcf.normal`` on the bead points into the medium, so the paper's n̂
(pointing into the bead, the reading that makes F positive) is its negative.

* ``force_skeleton``  Eq. 42:  (1/π) ∮ (1 − φ_b) σ n̂ da, evaluated as the residual functional
  weighted by (1 − φ_b) at the bead DOFs (:meth:`Problem.weighted_reaction`);
  ``force_skeleton_integral`` is the same integral taken on the boundary directly.
* ``force_pore``      Eq. 43:  −(1/π) ∮ φ_b p_pore n̂ da  (+ the Brinkman viscous part)
* ``force`` = F_sk + F_pore, the paper's F; ``force_integral`` = the sum with the boundary-integral
  F_sk.  Both converge to the same F; the residual form much faster (measured: docs/performance.md
  "Mesh convergence"), so ``force`` and E_A use it.
* ``force_traction``: (1/π) ∮ σ n̂ da, the mixture's total traction (no φ weights).
* ``force_reaction``: the same total force from the discrete residual at the bead
  DOFs (docs/model.md, note 7); it converges faster than the boundary integral.
"""
from __future__ import annotations

import numpy as np
import ngsolve as ngs


def _bead_surface(problem, bead: str, symmetric: bool):
    """What the bead-surface integrals share: the pull component, the outward normal, the force scale and an
    integrator over the bead."""
    mesh, coords = problem.mesh, problem.coords
    n = coords.vector(ngs.specialcf.normal(mesh.dim))
    scale = coords.force_scale(symmetric)
    region = mesh.Boundaries(bead)

    def integral(cf):
        return scale * float(ngs.Integrate(coords.weighted(cf), mesh, ngs.BND, definedon=region,
                                           order=2 * problem.order_u + 2))

    return coords.pull_component, n, scale, integral


def _pore_force(problem, bead: str, k: int, n, scale: float, integral) -> tuple[float, float]:
    """(F_pore, its viscous part) of Eq. 43 on ``bead``."""
    vol = ngs.BoundaryFromVolumeCF
    # volume quantities from the adjacent element; the normal is taken outside BoundaryFromVolumeCF so that it is
    # the boundary normal (pointing into the medium)
    cof = vol(problem.J_cf * ngs.Inv(problem.F_cf).trans)  # Nanson: n da = J F^{-T} N dA
    phi = vol(problem.phi_cf)
    f_pore = integral(phi * vol(problem.p_pore_cf) * (cof * n)[k])
    f_vis = 0.0
    if getattr(problem, "brinkman", False):
        from .brinkman import viscous_traction

        if getattr(problem.formulation, "weak_walls", False):
            f_vis = scale * nitsche_viscous_force(problem, k, bead, phi)
        else:  # strong no-slip: the boundary integral of Eq. 43 (what the regression fixture records)
            tv = viscous_traction(vol(problem.F_cf), vol(problem.grad_w_cf), problem.scene.tau_vis, n)
            f_vis = -integral(phi * tv[k])  # Eq. 43 F_vis with n̂ = −n
        f_pore += f_vis
    return f_pore, f_vis


def bead_forces(problem, bead: str, symmetric: bool) -> dict[str, float]:
    """x-components of the Eqs. 42–43 forces on ``bead`` and the mixture's reaction: ``force_skeleton`` (the
    residual form), ``force_pore`` (with ``force_viscous``, its Brinkman part), ``force`` and ``force_reaction``.
    The comparison-only integrals are :func:`bead_force_diagnostics` (they rebuild the stress)."""
    k, n, scale, integral = _bead_surface(problem, bead, symmetric)
    phi = ngs.BoundaryFromVolumeCF(problem.phi_cf)
    f_sk = scale * problem.weighted_reaction(k, bead, 1 - phi)
    f_pore, f_vis = _pore_force(problem, bead, k, n, scale, integral)
    f_react = scale * problem.reaction(k, bead)
    return dict(force_skeleton=f_sk, force_pore=f_pore, force=f_sk + f_pore, force_reaction=f_react,
                force_viscous=f_vis)


def bead_force_diagnostics(problem, bead: str, symmetric: bool) -> dict[str, float]:
    """The comparison-only force integrals (``simulate(diagnostics=True)``): ``force_skeleton_integral`` (Eq. 42 as
    a boundary integral), ``force_integral`` (it + F_pore) and ``force_traction`` (the mixture's total traction).
    Each needs the total first Piola stress on the bead, an L2 projection of the viscoelastic history."""
    k, n, scale, integral = _bead_surface(problem, bead, symmetric)
    vol = ngs.BoundaryFromVolumeCF
    Pn = vol(problem.total_first_piola()) * n
    phi = vol(problem.phi_cf)
    f_sk_integral = -integral((1 - phi) * Pn[k])
    f_pore, _ = _pore_force(problem, bead, k, n, scale, integral)
    return dict(force_traction=-integral(Pn[k]), force_skeleton_integral=f_sk_integral,
                force_integral=f_sk_integral + f_pore)


def nitsche_viscous_force(problem, k: int, bead: str, phi) -> float:
    """Eq. 43's viscous part ∮ φ (σ_vis n̂)·e_k on the bead with Nitsche's no-slip, as the residual of the w
    equation's volume terms tested with v = φ e_k on the bead's w DOFs (zero elsewhere): the variationally
    consistent flux.  The surface flux σ_vis n − (γ τ_vis / h) w it equals in the continuum came out 11 % low
    for a sphere's Brinkman drag at R/√k = 1, h = R/5, where this functional is within 0.05 % (the strong
    condition's reaction 0.14 %; docs/model.md, "No-slip")."""
    from .brinkman import brinkman_residual

    coords, mesh = problem.coords, problem.mesh
    space = problem.unknowns.space("w")
    test = ngs.GridFunction(space)
    direction = tuple(phi if i == k else 0.0 for i in range(mesh.dim))
    test.Set(ngs.CF(direction), ngs.BND, definedon=mesh.Boundaries(bead))
    # brinkman_residual is −Δt × the momentum density; Δt = −1 gives the density itself
    density = brinkman_residual(problem.F_cf, coords.grad_scalar(problem.p_pore_cf), problem.w_cf, problem.grad_w_cf,
                                coords.vector(test), coords.grad(test), problem.scene.tau_pe, problem.scene.tau_vis,
                                ngs.CF(-1.0))
    near = mesh.Boundaries(bead).Neighbours(ngs.VOL)  # the only elements where the test function is nonzero
    return float(ngs.Integrate(coords.weighted(density), mesh, definedon=near,
                               order=2 * problem.order_u + problem.scene.resolved_quadrature_degree))


def apparent_modulus(displacement: np.ndarray, force: np.ndarray, loading_end: int, exclude: float = 0.1) -> float:
    """E_A of Eq. 45: the mean of per-step slopes dF/dΔx over the loading phase,
    excluding the steps within the first ``exclude`` fraction of the travel.

    ``displacement`` and ``force`` start at t = 0; ``loading_end`` is the index of the
    last loading sample.  The mean is weighted by the step's travel Δx_i: for uniform steps
    (the paper) that is Eq. 45 exactly; for adaptive steps it keeps E_A a property of the
    curve rather than of the step sequence (an unweighted mean would count a refined
    transient many times; docs/model.md, note 6).  Either way it equals the secant slope.
    """
    x = np.asarray(displacement[: loading_end + 1], float)
    f = np.asarray(force[: loading_end + 1], float)
    if x.size < 3:
        raise ValueError("apparent_modulus needs at least two loading steps")
    M = int(np.searchsorted(x, exclude * x[-1] - 1e-12 * x[-1]))
    dx = np.diff(x[M:])
    df = np.diff(f[M:])
    keep = dx > 0
    return float(np.sum(df[keep]) / np.sum(dx[keep]))


def bead_pressures(problem, bead: str) -> dict[str, float]:
    """Mean |p|, |p_fl| and |p_pore| over the bead surface (for the regime signatures)."""
    mesh, weighted = problem.mesh, problem.coords.weighted
    region = mesh.Boundaries(bead)
    vol = ngs.BoundaryFromVolumeCF
    length = ngs.Integrate(weighted(ngs.CF(1.0)), mesh, ngs.BND, definedon=region)
    out = {}
    for name, cf in (("skeleton_pressure_bead", problem.p_cf), ("pore_fluid_pressure_bead", problem.p_fl_cf),
                     ("pore_pressure_bead", problem.p_pore_cf)):
        out[name] = float(ngs.Integrate(weighted(ngs.sqrt(vol(cf) ** 2)), mesh, ngs.BND, definedon=region,
                                        order=2 * problem.order_u + 2)) / length
    return out
