"""Spaces, forms and the Newton solve of one poroviscoelastic problem.

The unknowns a scene builds ("model only what a scene requires"):

==========================  ==========================================================
scene                       unknowns
==========================  ==========================================================
finite τ_pe (Darcy)         u, p_pore  (one p_pore DOF pinned, then shifted, if clamped)
τ_pe = ∞ (impermeable)      u, p       (incompressible; no fluid equation, no pore shell)
finite τ_ve and θ_ve > 0    + history S_ve^n, S_hyp^n at integration points (not unknowns)
τ_ve = ∞ or θ_ve = 0        no history
formulation="seven-field"   u, p, ΔV_f, p_pore, w (the paper's Eqs. 36a–e, 37; Darcy only;
                            :mod:`ngcyto.seven_field`), the mean-zero level by a multiplier
formulation="five-field"    u, p, ΔV_f, p_pore (the same, w eliminated; Darcy, Taylor–Hood)
==========================  ==========================================================

The paper's seven fields (u, p, ΔV_f, p_pore, w) reduce exactly to (u, p_pore):
ΔV_f = J − 1 (Eq. 26), p = p_pore − p_fl(J) (Eq. 28) and Darcy's w (Eq. 29) is
explicit.  The conservative part of the model is one step energy

    Π = ∫ Ψ_skel,step(C) + Ψ_fl(J − 1) − p_pore (J − 1) + λ p_pore  dX

differentiated by ``Variation``; the Darcy flux (:mod:`ngcyto.darcy`) and the
P1 stabilization (:mod:`ngcyto.stabilization`) are residual terms.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import ngsolve as ngs
from ngsolve.comp import IntegrationRuleSpace

from .brinkman import brinkman_flux_residual, brinkman_residual
from .darcy import darcy_residual
from .kinematics import deformation_gradient, jacobian, porosity, right_cauchy_green
from .materials import network_energy, pore_fluid_energy, pore_fluid_pressure
from .scene import Scene
from .seven_field import drained_boundary_flux, seven_field_residual
from .stabilization import stabilization_modulus, stabilization_residual
from .viscoelastic import decay_factor, increment_weight, second_piola_kirchhoff, step_energy


def skeleton_step_energy(F, scene: Scene, history=None, wtheta=None, pore_shell: bool = True) -> ngs.CoefficientFunction:
    """Ψ_skel,step(C) + Ψ_fl(J − 1): the part of the step energy that depends on the deformation alone.

    Ψ_skel,step is :func:`ngcyto.viscoelastic.step_energy` (Eqs. 16, 17, 40) and Ψ_fl is Eq. 19 with
    ΔV_f = J − 1 (Eq. 26).  ``pore_shell=False`` leaves Ψ_fl out: the seven- and five-field systems
    (:mod:`ngcyto.seven_field`) carry ΔV_f as an unknown and p_fl through Eq. 36d instead.
    """
    wtheta = scene.theta_ve if wtheta is None else wtheta
    C = right_cauchy_green(F)
    psi_hyp = network_energy(C, scene.alpha, scene.isochoric_split)
    psi_skel = step_energy(psi_hyp, C, history, wtheta, scene.viscoelastic_arrangement)
    return psi_skel + pore_fluid_energy(jacobian(F), scene.h_over_r) if pore_shell else psi_skel


def constraint_energy(F, p) -> ngs.CoefficientFunction:
    """−p_pore (J − 1): Eq. 18 with p = p_pore − p_fl (Eq. 28); its p-derivative is the volume constraint."""
    return -p * (jacobian(F) - 1)


def mixture_step_energy(F, p, scene: Scene, history=None, wtheta=None) -> ngs.CoefficientFunction:
    """Energy density of one step: Ψ_skel,step(C) + Ψ_fl(J − 1) − p_pore (J − 1).

    The sum of :func:`skeleton_step_energy` and :func:`constraint_energy`.
    Its derivative with respect to F is the mixture stress of Eq. 25.
    """
    return skeleton_step_energy(F, scene, history, wtheta) + constraint_energy(F, p)


# a chord step (reused Jacobian) is kept only if it divides the residual norm by at least this: a full
# Newton iteration costs about 8 chord steps here (a linearization ≈ a factorization; studies/bench_newton.py),
# and Newton's quadratic convergence gains more than one digit per iteration near the solution
CHORD_CONTRACTION = 10.0


def fresh_stats() -> dict:
    """The counters and timers of a :class:`Problem` run (copied into ``Result.stats``).

    ``newton_iterations`` counts linearized iterations, ``chord_iterations`` those with a reused
    factorization (``chord_rejections`` of them undone); ``assembly_time`` includes
    ``linearization_time`` (``AssembleLinearization``) and the residual evaluations; ``solve_time`` is
    factorization + solve; ``predictor_solves`` counts tangent predictors.
    """
    return dict(newton_iterations=0, chord_iterations=0, chord_rejections=0, predictor_solves=0,
                line_search_cuts=0, step_halvings=0, assembly_time=0.0, linearization_time=0.0, solve_time=0.0)


class ConvergenceError(RuntimeError):
    """Newton failed even after the allowed step halvings.

    Attributes: ``time`` (start of the failed step), ``dt`` (smallest step tried),
    ``residuals`` (residual history of the last attempt), ``state_file`` (the last
    converged state, saved as ``.npz``) .
    """

    def __init__(self, time: float, dt: float, residuals: list[float], state_file: str | None = None,
                 hint: str | None = None):
        self.time, self.dt, self.residuals, self.state_file = time, dt, list(residuals), state_file
        hist = ", ".join(f"{r:.3e}" for r in residuals)
        msg = f"Newton did not converge at t={time:.6g} with dt={dt:.3e}; residual history [{hist}]"
        if state_file:
            msg += f"; last converged state saved to {state_file}"
        msg += ". " + (hint or "Try a smaller dt, a finer h_bead, or backward-euler.")
        super().__init__(msg)


@dataclass
class Prescribed:
    """Dirichlet value ``amplitude(t) * shape`` on FE component ``component`` of ``region``.

    Components 0..d−1 are the displacement components, d is the pore pressure.
    ``shape`` is a CoefficientFunction (default 1) interpolated on the boundary once.
    """

    component: int
    region: str
    amplitude: Callable[[float], float]
    shape: object = None


@dataclass
class Traction:
    """Dead-load traction ``amplitude(t) * vector`` (per unit reference length/area) on ``region``."""

    region: str
    amplitude: Callable[[float], float]
    vector: tuple[float, ...]


@dataclass
class BoundarySpec:
    """Boundary conditions of a problem.

    displacement_dirichlet : per displacement component, the '|'-joined boundaries where it is fixed.
    prescribed : non-zero values on some of those boundaries.
    pressure_dirichlet : '|'-joined drained boundaries (p_pore = 0); '' = no-flux everywhere.
    mean_zero_pressure : fix the pressure level by ∫ p_pore dX = 0 (MODEL-NOTES 13).
    tractions : dead loads on parts of the boundary.
    velocity_dirichlet : per component of the Brinkman velocity w, where it is 0 (no-slip / symmetry).
    """

    displacement_dirichlet: tuple[str, ...]
    prescribed: list[Prescribed] = field(default_factory=list)
    tractions: list[Traction] = field(default_factory=list)
    velocity_dirichlet: tuple[str, ...] | None = None
    #: hold every displacement DOF at its prescribed value (a rigid skeleton: flow-only verification)
    fixed_skeleton: bool = False
    pressure_dirichlet: str = ""
    mean_zero_pressure: bool = False


# Scene fields that enter a built Problem only through Parameters or Python-side controls
# (step weights, Newton settings, time grid), so one Problem — and its compiled forms — can run
# many scenes that differ only in them (sweeps; see Problem.retarget).
RUNTIME_FIELDS = ("tau_ve", "tau_pe", "tau_vis", "theta_ve", "viscoelastic_weight", "dt", "alpha_cfl", "hold_time",
                  "dt_tolerance", "dt_max", "loading_steps_min",
                  "hold_dt_growth", "output_times", "newton_rtol", "newton_atol", "newton_max_iterations",
                  "max_step_halvings", "newton_predictor")


def structure_key(scene: Scene) -> tuple:
    """What a built Problem depends on beyond its Parameters: two scenes with equal keys share forms.

    τ_ve and θ_ve are Parameters only while the Maxwell branch has history; τ_pe and τ_vis are
    Parameters whenever the unknowns are the same (finite τ_pe; Brinkman or not).
    """
    fixed = tuple((k, v) for k, v in scene.to_dict().items() if k not in RUNTIME_FIELDS)
    extra = (("has_history", scene.has_history), ("has_fluid_flow", scene.has_fluid_flow),
             ("has_brinkman", scene.has_brinkman), ("resolved_formulation", scene.resolved_formulation))
    if not scene.has_history:
        extra += (("theta_ve", scene.theta_ve),)
    return fixed + extra


LINEAR_SOLVERS = ("auto", "pardiso", "umfpack", "sparsecholesky")


def resolve_linear_solver(name: str) -> str:
    """``"auto"``: PARDISO when NGSolve finds MKL, else UMFPACK (issue 6 item 2)."""
    if name not in LINEAR_SOLVERS:
        raise ValueError(f"linear_solver={name!r}: allowed values {LINEAR_SOLVERS}")
    if name != "auto":
        return name
    global _AUTO_SOLVER
    if _AUTO_SOLVER is None:
        # MKL (PARDISO) reads its threading layer when NGSolve first loads it, which the probe below does.  A run
        # holds MKL to one thread (simulate), and with the default Intel layer the idle OpenMP pool of libiomp5
        # slowed NGSolve's multithreaded assembly; the sequential layer loads no OpenMP runtime
        # (studies/bench_solvers.py).  Set here, not on import; setdefault: a user's own choice stands.
        os.environ.setdefault("MKL_THREADING_LAYER", "SEQUENTIAL")
        from netgen.geom2d import unit_square

        # maxh 0.2: 17 interior DOFs.  The probe used maxh 0.5 until 2026-12-16, which has no free DOF:
        # PARDISO rejects an empty matrix ("phase 12: -1"), so "auto" never chose it even with MKL installed
        m = ngs.Mesh(unit_square.GenerateMesh(maxh=0.2))
        fes = ngs.H1(m, order=1, dirichlet=".*")
        u, v = fes.TnT()
        a = ngs.BilinearForm(u * v * ngs.dx).Assemble()
        try:
            a.mat.Inverse(fes.FreeDofs(), inverse="pardiso")
            _AUTO_SOLVER = "pardiso"
        except Exception:  # NGSolve raises when MKL is not loadable
            _AUTO_SOLVER = "umfpack"
    return _AUTO_SOLVER


_AUTO_SOLVER: str | None = None


class Problem:
    """One discretized poroviscoelastic problem on a given mesh (reference configuration)."""

    def __init__(self, scene: Scene, mesh: ngs.Mesh, bc: BoundarySpec, compile: str = "none",
                 linear_solver: str = "auto", extra_residual: Callable | None = None,
                 jacobian_reuse: bool = True, pressure_level: str = "auto"):
        """``extra_residual(trial, test)`` returns a CF added to the residual density
        (body forces, fluid sources: manufactured solutions, user experiments).

        ``pressure_level`` — how ``bc.mean_zero_pressure`` (∫ p_pore dX = 0, MODEL-NOTES 13) is imposed:
        ``"shift"`` pins one pore-pressure DOF in the Newton updates and shifts p_pore to zero mean
        before every residual evaluation (a dot product); ``"multiplier"`` adds a Lagrange multiplier
        (a NumberSpace); ``"auto"`` (default) shifts when a constant pressure is a null mode of the
        problem and uses the multiplier otherwise.  It is a null mode when the displacement is held on
        every boundary that is not a symmetry line (the Piola identity: ∫ cof F : ∇v dX = 0 for every
        v that vanishes there) — the clamped bead pull; a user experiment with a free edge (where
        ∫ p = 0 is then a real constraint) gets the multiplier.  Where both apply they give the same
        state; the multiplier couples one DOF to every element, which made the linearization 1.2×
        dearer (``studies/bench_forms.py``).
        """
        if pressure_level not in ("auto", "shift", "multiplier"):
            raise ValueError(f"pressure_level={pressure_level!r}: allowed values ('auto', 'shift', 'multiplier')")
        self.scene, self.mesh, self.bc = scene, mesh, bc
        self.linear_solver = resolve_linear_solver(linear_solver)
        self.jacobian_reuse = bool(jacobian_reuse)
        self._jacobian_valid = False  # the factorization belongs to the current step (its Δt, near its state)
        d = self.d = mesh.dim
        th = scene.discretization == "taylor-hood"
        self.order_u = scene.displacement_order
        s = scene

        comps = [ngs.H1(mesh, order=self.order_u, dirichlet=bc.displacement_dirichlet[i]) for i in range(d)]
        self.seven_field = s.resolved_formulation == "seven-field"
        if self.seven_field and pressure_level == "shift":
            raise ValueError("pressure_level='shift' with formulation='seven-field': pinning a pore-pressure DOF "
                             "removes one row of the L2 projection Eq. 36d and leaves a spurious pressure mode "
                             "(Newton stalls); use 'multiplier' or 'auto'")
        # the resolved level: None (the level is set by the boundary), "shift" or "multiplier"
        self.pressure_level = None
        if bc.mean_zero_pressure:
            # seven-field: the multiplier (see the error above; measured: a singular value 1e-7 of the largest)
            null_mode = pressure_level != "multiplier" and not self.seven_field \
                and self._constant_pressure_is_null_mode(comps)
            if pressure_level == "shift" and not null_mode:
                raise ValueError("pressure_level='shift': a constant pore pressure is not a null mode of this problem "
                                 "(the displacement is free on part of the boundary), so ∫ p_pore dX = 0 is a real "
                                 "constraint; use 'multiplier' or 'auto'")
            self.pressure_level = "shift" if null_mode else "multiplier"
        spaces = comps + [ngs.H1(mesh, order=1, dirichlet=bc.pressure_dirichlet)]
        # the paper's system (Scene.formulation): p, ΔV_f and w as unknowns after p_pore, all P1
        # five-field: the same without w (Darcy's law is explicit, so w is eliminated exactly)
        self.five_field = s.resolved_formulation == "five-field"
        self.volume_change_unknown = self.seven_field or self.five_field
        # a failed step's advice (ConvergenceError); see Scene.resolved_formulation: singular at rest without
        # pre-stretch
        self.failure_hint = None
        if self.volume_change_unknown and s.alpha == 1.0:
            self.failure_hint = (
                f"formulation={s.formulation!r} at alpha=1: without pre-stretch the network has no shear stiffness "
                "(1 - 1/alpha = 0) and a system with the volume change as an unknown has a singular Jacobian at "
                "rest (measured for five-field); use formulation='reduced' (what 'auto' picks at alpha=1) or "
                "alpha > 1.")
        if self.volume_change_unknown:
            self.i_p, self.i_dvf, self.i_w = d + 1, d + 2, d + 3
            spaces += [ngs.H1(mesh, order=1) for _ in range(2 + (d if self.seven_field else 0))]
        self.brinkman = s.has_brinkman
        if self.brinkman:
            # Taylor–Hood: P2 w / P1 p (Stokes-stable); P1-stabilized: MINI (P1 + cubic bubble) for w
            wdir = bc.velocity_dirichlet or bc.displacement_dirichlet
            for i in range(d):
                Wi = ngs.H1(mesh, order=2 if th else 1, dirichlet=wdir[i])
                if not th:
                    Wi.SetOrder(ngs.TRIG, 3)
                    Wi.Update()
                spaces.append(Wi)
        self.iw = d + 1
        if self.pressure_level == "multiplier":
            spaces.append(ngs.NumberSpace(mesh))
        self.fes = fes = ngs.FESpace(spaces)
        self.ip = d  # index of the pressure component
        self.gf = ngs.GridFunction(fes)
        self.gf_old = ngs.GridFunction(fes)

        # quadrature shared by every volume form and by the history.  IntegrationRuleSpace(order=k)
        # carries the rule of degree 2k; degree 2·order_u is the least on which the history's L2
        # projection is regular (a 3-point rule cannot carry a P2 field).  Until 2026-12-16 this was
        # order=2·order_u, i.e. degree 8 (25 points) for Taylor–Hood: 2× the linearization cost for
        # E_A changes ≤ 3e-9 relative on the seven baselines (README "Quadrature").
        self.quadrature_degree = s.quadrature_degree or 2 * self.order_u
        self.irs = IntegrationRuleSpace(mesh, order=self.quadrature_degree // 2)
        self.dxq = ngs.dx(intrules=self.irs.GetIntegrationRules())

        # step parameters
        self.p_decay = ngs.Parameter(1.0)
        self.p_wtheta = ngs.Parameter(s.theta_ve)
        self.p_dt_tau = ngs.Parameter(0.0)
        self.theta = 0.5 if s.time_integrator == "midpoint" else 1.0

        trial, test = fes.TrialFunction(), fes.TestFunction()
        grad_u = ngs.CF(tuple(ngs.grad(trial[i]) for i in range(d)), dims=(d, d))
        p, q = trial[self.ip], test[self.ip]
        F = deformation_gradient(grad_u)
        C = right_cauchy_green(F)

        # --- history -------------------------------------------------------
        self.psi_hyp = lambda Cx: network_energy(Cx, s.alpha, s.isochoric_split)
        self.has_history = s.has_history
        if self.has_history:
            hs = self.irs ** (d * d)
            self.Sve_old, self.Shyp_old, self._tmp = (ngs.GridFunction(hs) for _ in range(3))
            # H = e^(−Δt/τ) S_ve^n − wθ S_hyp^n (Eq. 40) held as point values in one GridFunction, set by
            # _update_history_tensor whenever Δt or the history changes, rather than as the expression
            # p_decay·S_ve − p_wtheta·S_hyp: the Variation linearization evaluates every GridFunction of
            # the energy once per pair of proxy components, and reading 4 components instead of 8 made
            # the skeleton energy's linearization 1.5× cheaper (studies/bench_forms.py)
            self.history_tensor = ngs.GridFunction(hs)
            H = self._as_matrix(self.history_tensor)
        elif s.isochoric_split == "j-2" and s.theta_ve > 0:
            # no relaxation: S_ve = θ (S_hyp − S_hyp(I)); S_hyp(I) ≠ 0 for the literal split
            H = -s.theta_ve * self._reference_stress()
        else:
            H = None
        # Π's density as two Variation terms, not one: NGSolve linearizes an energy by evaluating it
        # with second-order dual numbers once per pair of the proxy components it depends on, so the
        # costly skeleton energy (Köry network, history, pore shell) should see only the d² components
        # of ∇u, not p_pore and the multiplier too.  Same Jacobian to round-off, 1.2× cheaper for the
        # energy part (studies/bench_forms.py; README "Cost of a Newton iteration").
        if self.volume_change_unknown:
            # Eq. 36a: −p (J − 1) with the skeleton pressure p, no pore shell (Eq. 36d has it)
            energies = [skeleton_step_energy(F, s, H, self.p_wtheta, pore_shell=False),
                        constraint_energy(F, trial[self.i_p])]
            if self.five_field:
                # Π = Ψ_skel,step − p (J − 1 − ΔV_f) − p_pore ΔV_f + Ψ_fl(ΔV_f): its δΔV_f is Eq. 36d, δp Eq. 36b,
                # δu Eq. 36a; δp_pore (−ΔV_f q̃) plus the Darcy residual (whose (J_n − 1) q̃ equals ΔV_f^n q̃ by
                # Eq. 36b of the last step) is Eq. 36c with w eliminated.  A third term, so the costly ones see
                # few proxy components (see the reduced form's split below)
                dvf = trial[self.i_dvf]
                energies.append((trial[self.i_p] - p) * dvf + pore_fluid_energy(1 + dvf, s.h_over_r))
        else:
            # impermeable (τ_pe = ∞): ΔV_f ≡ 0, so Ψ_fl(J − 1) is 0 in the continuum; pointwise it only stiffens the
            # part of J − 1 the P1 pressure does not constrain (Scene.pore_shell, README Model choice 16)
            shell = s.pore_shell == "pointwise" or s.has_fluid_flow
            energies = [skeleton_step_energy(F, s, H, self.p_wtheta, pore_shell=shell), constraint_energy(F, p)]
        residual = ngs.CF(0)
        if self.pressure_level == "multiplier" and self.seven_field:
            # ∫ p_pore = 0 with the multiplier in the rows of Eq. 36b: a bordered system is regular only if the
            # multiplier's column is not in the range of the Jacobian, whose left null vector is 1 on the 36b and
            # 36c rows; in the 36d rows (what λ p_pore in the energy gives) it is, and p came out garbage
            residual = residual + trial[-1] * test[self.i_p] + test[-1] * p
        elif self.pressure_level == "multiplier":
            energies[1] = energies[1] + trial[-1] * p
        boundary_residual = None
        self.p_dt = ngs.Parameter(0.0)
        if s.has_fluid_flow:
            u_old_grad = ngs.CF(tuple(ngs.grad(self.gf_old.components[i]) for i in range(d)), dims=(d, d))
            F_theta = deformation_gradient(self.theta * grad_u + (1 - self.theta) * u_old_grad)
            J_old = jacobian(deformation_gradient(u_old_grad))
            if self.seven_field:
                old = self.gf_old.components
                w = ngs.CF(tuple(trial[self.i_w + i] for i in range(d)))
                w_old = ngs.CF(tuple(old[self.i_w + i] for i in range(d)))
                fields = dict(p=trial[self.i_p], dvf=trial[self.i_dvf], p_pore=p, w=w, grad_p_pore=ngs.grad(p),
                              w_theta=self.theta * w + (1 - self.theta) * w_old, dvf_old=old[self.i_dvf])
                tests = dict(p=test[self.i_p], dvf=test[self.i_dvf], grad_dvf=ngs.grad(test[self.i_dvf]), p_pore=q,
                             w=ngs.CF(tuple(test[self.i_w + i] for i in range(d))))
                self.p_inv_tau_pe = ngs.Parameter(1 / s.tau_pe)
                residual = residual + seven_field_residual(F, F_theta, fields, tests, s.h_over_r, self.p_dt,
                                                           self.p_inv_tau_pe)
                if bc.pressure_dirichlet:
                    drained = ngs.GridFunction(ngs.FacetFESpace(mesh, order=0))
                    drained.Set(1.0, definedon=mesh.Boundaries(bc.pressure_dirichlet))
                    boundary_residual = drained_boundary_flux(F_theta, fields["w_theta"], tests["dvf"], drained,
                                                              self.p_dt)
            elif self.brinkman:
                iw = self.iw
                w = ngs.CF(tuple(trial[iw + i] for i in range(d)))
                wt = ngs.CF(tuple(test[iw + i] for i in range(d)))
                gw = ngs.CF(tuple(ngs.grad(trial[iw + i]) for i in range(d)), dims=(d, d))
                gwt = ngs.CF(tuple(ngs.grad(test[iw + i]) for i in range(d)), dims=(d, d))
                w_old = ngs.CF(tuple(self.gf_old.components[iw + i] for i in range(d)))
                w_theta = self.theta * w + (1 - self.theta) * w_old
                residual = residual + (J_old - 1) * q + brinkman_flux_residual(ngs.grad(q), J_old, F_theta, w_theta,
                                                                               self.p_dt)
                # τ_pe and τ_vis as Parameters: one Brinkman Problem (and its compiled code) serves a sweep
                self.p_tau_pe, self.p_tau_vis = ngs.Parameter(s.tau_pe), ngs.Parameter(s.tau_vis)
                residual = residual + brinkman_residual(F, ngs.grad(p), w, gw, wt, gwt, self.p_tau_pe,
                                                        self.p_tau_vis, self.p_dt)
            else:
                grad_p_theta = self.theta * ngs.grad(p) + (1 - self.theta) * ngs.grad(self.gf_old.components[self.ip])
                residual = residual + darcy_residual(q, J_old, F_theta, grad_p_theta, ngs.grad(q), self.p_dt_tau)
        if not th and s.alpha_s > 0:
            mu = stabilization_modulus(s.stabilization_modulus, C, s.alpha, s.isochoric_split)
            # the increment p − p_old: Eq. 37 perturbs the displacement in the volume constraint
            # (J(u + u') − 1 = 0 at every time), and the mass balance here is written per step,
            # (J − J_old) + Δt·flux = 0, so its consistent per-step form stabilizes the pressure increment.
            # Stabilizing p itself added a pressure Laplacian at *every step*: the solution then depended
            # on the number of steps (a zero-length step changed it) and adaptive steps could not converge.
            if self.seven_field:  # (five-field is Taylor–Hood only: no stabilization)
                # Eq. 37 literally: the seven-field volume constraint (Eq. 36b) holds at each time, not per
                # step, so the perturbation acts on p itself.  On the increment (as in the reduced form) nothing
                # holds p's checkerboard mode, which then alternates from step to step: adaptive steps stopped
                # at the first step of regimes II, V and VII on the draft mesh (error estimate 0.06–0.15)
                grad_dp = ngs.grad(trial[self.i_p])
                residual = residual + stabilization_residual(F, grad_dp, ngs.grad(test[self.i_p]), s.alpha_s, mu)
            else:
                grad_dp = ngs.grad(p) - ngs.grad(self.gf_old.components[self.ip])
                residual = residual + stabilization_residual(F, grad_dp, ngs.grad(q), s.alpha_s, mu)

        if extra_residual is not None:
            residual = residual + extra_residual(trial, test)
        # dead loads: −∫ t(t)·v dS on each loaded region (the amplitude is a Parameter set in set_time)
        self._tractions = [(tr, ngs.Parameter(0.0)) for tr in bc.tractions]
        v_test = ngs.CF(tuple(test[i] for i in range(d)))
        has_residual = s.has_fluid_flow or (not th and s.alpha_s > 0) or extra_residual is not None
        realc = compile == "real"
        if compile != "none":
            energies = [e.Compile(realcompile=realc, wait=True) for e in energies]
            residual = residual.Compile(realcompile=realc, wait=True)
            if boundary_residual is not None:
                boundary_residual = boundary_residual.Compile(realcompile=realc, wait=True)
        self.a = a = ngs.BilinearForm(fes, symmetric=False)
        for e in energies:
            a += ngs.Variation(e * self.dxq)
        if has_residual:
            a += residual * self.dxq
        if boundary_residual is not None:
            a += boundary_residual * ngs.dx(element_boundary=True)
        for tr, par in self._tractions:
            a += -par * ngs.InnerProduct(ngs.CF(tuple(tr.vector)), v_test) * ngs.ds(definedon=mesh.Boundaries(tr.region))

        # --- Dirichlet bookkeeping ----------------------------------------
        self.freedofs = ngs.BitArray(fes.FreeDofs())
        if bc.fixed_skeleton:
            for i in range(d):
                for k in fes.Range(i):
                    self.freedofs[k] = False
        if self.pressure_level == "shift":
            # pin the pore pressure at the vertex farthest from the origin, the bead centre (P1 DOFs = vertices)
            pdofs = fes.Range(self.ip)
            pts = np.array([v.point for v in mesh.vertices])
            self.freedofs[pdofs.start + int(np.argmax(np.einsum("ij,ij->i", pts, pts)))] = False
            # mean(p) = w · p with w_i = ∫ φ_i dX / |Ω| (the P1 basis is a partition of unity)
            mass = ngs.LinearForm(fes.TestFunction()[self.ip] * ngs.dx).Assemble().vec.FV().NumPy()
            self._pressure_slice = slice(pdofs.start, pdofs.stop)
            # the null mode: a constant added to p_pore, and in the five-field system to p with it (Eq. 36d)
            self._shifted = [self._pressure_slice]
            if self.five_field:
                r = fes.Range(self.i_p)
                self._shifted.append(slice(r.start, r.stop))
            self._pressure_mean_weights = mass[self._pressure_slice] / np.sum(mass[self._pressure_slice])
        self.free = np.array(list(self.freedofs), dtype=bool)
        self._prescribed = []
        scratch = ngs.GridFunction(fes)
        for pr in bc.prescribed:
            scratch.vec[:] = 0
            shape_cf = 1.0 if pr.shape is None else pr.shape
            scratch.components[pr.component].Set(shape_cf, ngs.BND, definedon=mesh.Boundaries(pr.region))
            local = fes.components[pr.component].GetDofs(mesh.Boundaries(pr.region))
            mask = np.zeros(fes.ndof, dtype=bool)
            start = fes.Range(pr.component).start
            mask[start:start + len(local)] = np.array(list(local), dtype=bool)
            self._prescribed.append((pr, mask, scratch.vec.FV().NumPy()[mask].copy()))
        self.res = self.gf.vec.CreateVector()
        self.stats = fresh_stats()

        # --- quantities of the current state (for output) ------------------
        self._build_state_cfs()
        self._S_hyp_flat = self.S_hyp_cf.Reshape((d * d,))
        if compile != "none" and self.has_history:
            self._S_hyp_flat = self._S_hyp_flat.Compile(realcompile=realc, wait=True)

    def retarget(self, scene: Scene) -> None:
        """Run ``scene`` with the forms already built (they must agree in :func:`structure_key`).

        Reusing a Problem skips meshing, form construction and compilation — a sweep worker
        compiles once per structure instead of once per point.  Call :meth:`initialize` after.
        """
        mine, theirs = dict(structure_key(self.scene)), dict(structure_key(scene))
        differ = sorted(k for k in set(mine) | set(theirs) if mine.get(k) != theirs.get(k))
        if differ:
            raise ValueError(f"retarget: scene differs from the built problem in {differ}; build a new Problem")
        self.scene = scene

    # ------------------------------------------------------------------ helpers
    def _constant_pressure_is_null_mode(self, comps) -> bool:
        """Whether p_pore + const leaves every free equation unchanged: the pressure enters them only
        through ∇p and −p (J − 1), whose u-derivative tested with a free v is −∫ cof F : ∇v = −∮ cof F N·v,
        zero for every state if it is zero at the reference, ∫ div v dX (measured: ≤ 2e-15 of the
        largest entry for the bead pull, 0.99 with a free edge)."""
        if self.bc.fixed_skeleton:
            return True
        d = self.mesh.dim
        fes_u = ngs.FESpace(comps)
        v = fes_u.TestFunction()
        g = ngs.LinearForm(sum(ngs.grad(v[i])[i] for i in range(d)) * ngs.dx(bonus_intorder=2)).Assemble()
        g = np.abs(g.vec.FV().NumPy())
        free = np.array(list(fes_u.FreeDofs()), dtype=bool)
        return not free.any() or float(np.max(g[free])) <= 1e-8 * float(np.max(g))

    def _as_matrix(self, gf_hist: ngs.GridFunction) -> ngs.CoefficientFunction:
        d = self.d
        return ngs.CF(tuple(gf_hist.components), dims=(d, d))

    def _reference_stress(self) -> ngs.CoefficientFunction:
        return second_piola_kirchhoff(self.psi_hyp, ngs.Id(self.d) + 0 * ngs.x)

    def _build_state_cfs(self) -> None:
        s, d, gf = self.scene, self.d, self.gf
        grad_u = ngs.CF(tuple(ngs.grad(gf.components[i]) for i in range(d)), dims=(d, d))
        self.F_cf = F = deformation_gradient(grad_u)
        self.C_cf = C = right_cauchy_green(F)
        self.J_cf = J = jacobian(F)
        self.u_cf = ngs.CF(tuple(gf.components[i] for i in range(d)))
        self.p_pore_cf = gf.components[self.ip]
        if self.volume_change_unknown:  # the unknowns themselves: p, and p_fl of ΔV_f (Eq. 36d)
            self.volume_change_cf = gf.components[self.i_dvf]
            self.p_fl_cf = pore_fluid_pressure(1 + self.volume_change_cf, s.h_over_r)
            self.p_cf = gf.components[self.i_p]
        else:
            self.volume_change_cf = J - 1  # ΔV_f (Eq. 26)
            self.p_fl_cf = pore_fluid_pressure(J, s.h_over_r)
            self.p_cf = self.p_pore_cf - self.p_fl_cf  # skeleton pressure (Eq. 28)
        self.phi_cf = porosity(J, s.phi0)
        self.S_hyp_cf = second_piola_kirchhoff(self.psi_hyp, C)
        if self.brinkman:
            iw = self.iw
            self.w_cf = ngs.CF(tuple(gf.components[iw + i] for i in range(d)))
            self.grad_w_cf = ngs.CF(tuple(ngs.grad(gf.components[iw + i]) for i in range(d)), dims=(d, d))

    def maxwell_stress(self) -> ngs.CoefficientFunction:
        """S_ve of the current (committed) state as a CF usable anywhere (volume or boundary).

        With history the integration-point values are L2-projected elementwise
        (order of the displacement) so that they can be evaluated on the bead.
        """
        s = self.scene
        if self.has_history:
            if not hasattr(self, "_l2"):
                d = self.d
                self._l2 = ngs.L2(self.mesh, order=self.order_u) ** (d * d)
                self._l2gf = ngs.GridFunction(self._l2)
                uu, vv = self._l2.TnT()
                m = ngs.BilinearForm(self._l2)
                m += ngs.InnerProduct(ngs.CF(tuple(uu)), ngs.CF(tuple(vv))) * self.dxq
                m.Assemble()
                self._l2inv = m.mat.Inverse(inverse="sparsecholesky")
                vv = self._l2.TestFunction()
                self._l2rhs = ngs.LinearForm(ngs.InnerProduct(ngs.CF(tuple(self.Sve_old.components)),
                                                              ngs.CF(tuple(vv))) * self.dxq)
            self._l2rhs.Assemble()
            self._l2gf.vec.data = self._l2inv * self._l2rhs.vec
            return self._as_matrix(self._l2gf)
        if s.theta_ve == 0:
            return ngs.CF((0,) * (self.d * self.d), dims=(self.d, self.d))
        if s.isochoric_split == "j-2":  # S_hyp(I) ≠ 0 only for the literal split
            return s.theta_ve * (self.S_hyp_cf - self._reference_stress())
        return s.theta_ve * self.S_hyp_cf

    def effective_stress(self) -> ngs.CoefficientFunction:
        """Skeleton 2nd Piola–Kirchhoff stress without the pressure: S_hyp + S_ve (sls) or S_ve (maxwell)."""
        Sve = self.maxwell_stress()
        return self.S_hyp_cf + Sve if self.scene.viscoelastic_arrangement == "sls" else Sve

    def total_first_piola(self) -> ngs.CoefficientFunction:
        """Mixture first Piola–Kirchhoff stress P = F S_eff − p J F^{-T} (Eq. 25)."""
        F, J = self.F_cf, self.J_cf
        return F * self.effective_stress() - self.p_cf * J * ngs.Inv(F).trans

    # ------------------------------------------------------------------ state
    def set_time(self, t: float) -> None:
        """Boundary data at time t: Dirichlet values and traction amplitudes."""
        v = self.gf.vec.FV().NumPy()
        for pr, mask, values in self._prescribed:
            v[mask] = pr.amplitude(t) * values
        for tr, par in self._tractions:
            par.Set(tr.amplitude(t))

    def checkpoint(self) -> tuple:
        """Everything a step changes (fields, previous fields, history) for :meth:`rollback`."""
        hist = (self.Sve_old.vec.FV().NumPy().copy(), self.Shyp_old.vec.FV().NumPy().copy()) \
            if self.has_history else ()
        return (self.snapshot(), self.gf_old.vec.FV().NumPy().copy()) + hist

    def rollback(self, cp: tuple) -> None:
        """Return to a :meth:`checkpoint` (a rejected adaptive step)."""
        self.restore(cp[0])
        self.gf_old.vec.FV().NumPy()[:] = cp[1]
        if self.has_history:
            self.Sve_old.vec.FV().NumPy()[:] = cp[2]
            self.Shyp_old.vec.FV().NumPy()[:] = cp[3]
            self._update_history_tensor()

    def snapshot(self) -> np.ndarray:
        return self.gf.vec.FV().NumPy().copy()

    def restore(self, state: np.ndarray) -> None:
        self.gf.vec.FV().NumPy()[:] = state

    def set_step(self, dt: float) -> None:
        s = self.scene
        self._jacobian_valid = False  # Δt enters the Jacobian (Eq. 40 weights, the Darcy term)
        w = increment_weight(dt, s.tau_ve, s.viscoelastic_weight)
        self.p_decay.Set(decay_factor(dt, s.tau_ve))
        self.p_wtheta.Set(w * s.theta_ve)
        self.p_dt_tau.Set(dt / s.tau_pe if s.has_fluid_flow else 0.0)
        self.p_dt.Set(dt)
        if self.seven_field:
            self.p_inv_tau_pe.Set(1 / s.tau_pe)
        if self.brinkman:
            self.p_tau_pe.Set(s.tau_pe)
            self.p_tau_vis.Set(s.tau_vis)
        self._update_history_tensor()

    def _update_history_tensor(self) -> None:
        """H = e^(−Δt/τ_ve) S_ve^n − wθ S_hyp^n (Eq. 40), the history frozen during a step.

        Point values at the integration points, so plain vector arithmetic; called whenever the
        step weights (:meth:`set_step`) or the history (:meth:`commit`, :meth:`rollback`,
        :meth:`initialize`) change.
        """
        if self.has_history:
            h = self.history_tensor.vec.FV().NumPy()
            h[:] = self.p_decay.Get() * self.Sve_old.vec.FV().NumPy()
            h -= self.p_wtheta.Get() * self.Shyp_old.vec.FV().NumPy()

    def _residual_norm(self) -> float:
        """Assemble the residual at the current iterate; keep the unmasked copy for reactions.

        With ``pressure_level="shift"`` the pore pressure is first shifted to zero mean (MODEL-NOTES 13):
        the free equations do not see a constant pressure, but the reactions weighted by 1 − φ_b (Eq. 42)
        do, and the last residual of a Newton solve is the one its reactions are read from.
        """
        if self.pressure_level == "shift":
            x = self.gf.vec.FV().NumPy()
            mean = float(np.dot(self._pressure_mean_weights, x[self._pressure_slice]))
            for sl in self._shifted:
                x[sl] -= mean
        t0 = time.perf_counter()
        self.a.Apply(self.gf.vec, self.res)
        self.stats["assembly_time"] += time.perf_counter() - t0
        r = self.res.FV().NumPy()
        self._reaction_vec = r.copy()
        r[~self.free] = 0.0
        return float(np.linalg.norm(r))

    def predict(self, t1: float) -> float:
        """Tangent predictor for the step to t1 (``scene.newton_predictor = "tangent"``).

        Linearizes at the last converged state (smooth, inside the elliptic range) and solves for
        the response to the new boundary data, instead of starting Newton from the old field with
        the bead nodes alone moved: that start puts a displacement jump into the first ring of
        elements, which near τ_ve → 0 (a skeleton of vanishing step stiffness) compresses filaments
        past their natural length (MODEL-NOTES 14) and stalls Newton.  Returns the norm of the
        predictor's right-hand side (the size of the load increment), the scale of the Newton
        tolerance.
        """
        x = self.gf.vec.FV().NumPy()
        old = x.copy()
        self.set_time(t1)
        delta = x - old  # nonzero on prescribed DOFs only
        x[:] = old
        t0 = time.perf_counter()
        self.a.AssembleLinearization(self.gf.vec)
        self.stats["linearization_time"] += time.perf_counter() - t0
        self.a.Apply(self.gf.vec, self.res)
        t1_ = time.perf_counter()
        dvec = self.gf.vec.CreateVector()
        dvec.FV().NumPy()[:] = delta
        rhs = self.res.CreateVector()
        rhs.data = self.res + self.a.mat * dvec
        rhs.FV().NumPy()[~self.free] = 0.0
        inv = self._factor()
        self._jacobian_inverse, self._jacobian_valid = inv, True
        du = self.gf.vec.CreateVector()
        du.data = inv * rhs
        self.stats["assembly_time"] += t1_ - t0
        self.stats["solve_time"] += time.perf_counter() - t1_
        self.stats["predictor_solves"] += 1
        step = du.FV().NumPy() * self.free
        if np.all(np.isfinite(step)):
            x[:] = old + delta - step
        else:  # a singular tangent: fall back to the plain start
            x[:] = old + delta
        return float(np.linalg.norm(rhs.FV().NumPy()))

    def _factor(self):
        """The factorization of the Jacobian just assembled.  While ``a.mat`` is the same object
        (same sparsity pattern: every Newton iteration and step of a run), the solver is refactored
        in place with ``Update()``, which keeps its symbolic analysis, instead of being rebuilt."""
        mat = self.a.mat
        if getattr(self, "_inv_mat", None) is mat:
            self._inv.Update()
        else:
            self._inv = mat.Inverse(self.freedofs, inverse=self.linear_solver)
            self._inv_mat = mat
        return self._inv

    def newton(self, reference: float | None = None) -> tuple[bool, list[float]]:
        """Newton with backtracking on the residual norm; returns (converged, residual history).

        Converged when ‖r‖ ≤ max(atol, rtol r_ref) with r_ref = max(‖r_0‖, ``reference``) (the
        predictor passes the size of the load increment, so a good prediction does not tighten
        the tolerance).  A full step is accepted when the residual stays finite and grows less
        than 2× (Newton on saddle-point problems is not monotone); otherwise the step is halved
        up to 6 times.

        With ``jacobian_reuse`` (default) an iteration first tries the factorization already at hand
        (the predictor's, or the last Newton iteration's, of this step): a chord step costs one
        solve and one residual instead of a linearization, a factorization, a solve and a residual
        (the linearization — NGSolve's automatic Hessian of Ψ — costs about one factorization here,
        ``studies/bench_newton.py``).  It is kept only if it cuts the residual at least
        ``CHORD_CONTRACTION``-fold; otherwise it is undone and a full Newton iteration follows.  The
        converged state meets the same tolerance either way.
        """
        s = self.scene
        hist: list[float] = [self._residual_norm()]
        scale = max(hist[0], reference or 0.0)
        du = self.gf.vec.CreateVector()
        x = self.gf.vec.FV().NumPy()
        for it in range(s.newton_max_iterations):
            nrm = hist[-1]
            if not math.isfinite(nrm):
                return False, hist
            if nrm <= max(s.newton_atol, s.newton_rtol * scale):
                return True, hist
            x_old = x.copy()
            if self.jacobian_reuse and self._jacobian_valid:
                res_old, react_old = self.res.FV().NumPy().copy(), self._reaction_vec
                t1 = time.perf_counter()
                du.data = self._jacobian_inverse * self.res
                self.stats["solve_time"] += time.perf_counter() - t1
                self.stats["chord_iterations"] += 1
                x[:] = x_old - du.FV().NumPy()
                new = self._residual_norm() if np.all(np.isfinite(x)) else math.inf
                if math.isfinite(new) and new <= nrm / CHORD_CONTRACTION:
                    hist.append(new)
                    continue
                # too slow a contraction: back to x_old, and linearize there
                x[:] = x_old
                self.res.FV().NumPy()[:] = res_old
                self._reaction_vec = react_old
                self._jacobian_valid = False
                self.stats["chord_rejections"] += 1
            t0 = time.perf_counter()
            self.a.AssembleLinearization(self.gf.vec)
            t1 = time.perf_counter()
            inv = self._factor()
            self._jacobian_inverse, self._jacobian_valid = inv, True
            du.data = inv * self.res
            t2 = time.perf_counter()
            self.stats["assembly_time"] += t1 - t0
            self.stats["linearization_time"] += t1 - t0
            self.stats["solve_time"] += t2 - t1
            self.stats["newton_iterations"] += 1
            step = du.FV().NumPy().copy()
            lam = 1.0
            while True:
                x[:] = x_old - lam * step
                new = self._residual_norm() if np.all(np.isfinite(x)) else math.inf
                if math.isfinite(new) and (new < nrm or (lam == 1.0 and new < 2 * nrm)):
                    break
                if lam < 1 / 32:
                    hist.append(new)
                    x[:] = x_old
                    return False, hist
                lam *= 0.5
                self.stats["line_search_cuts"] += 1
            hist.append(new)
        return hist[-1] <= max(s.newton_atol, s.newton_rtol * scale), hist

    def commit(self) -> None:
        """Accept the current iterate: update history (Eq. 40) and the previous state.

        S_hyp is evaluated once per step at the integration points (compiled, like the forms);
        the update S_ve ← e^(−Δt/τ) S_ve + wθ (S_hyp − S_hyp^old) is then plain vector
        arithmetic, because the DOFs of an IntegrationRuleSpace are point values.
        """
        if self.has_history:
            self._tmp.Interpolate(self._S_hyp_flat)
            sve = self.Sve_old.vec.FV().NumPy()
            shyp_old = self.Shyp_old.vec.FV().NumPy()
            snew = self._tmp.vec.FV().NumPy()
            sve *= self.p_decay.Get()
            sve += self.p_wtheta.Get() * (snew - shyp_old)
            shyp_old[:] = snew
            self._update_history_tensor()
        self.gf_old.vec.data = self.gf.vec

    def initialize(self) -> None:
        """Reference state (u = 0, p_pore = 0, S_ve = 0) and fresh statistics."""
        self.stats = fresh_stats()
        self._jacobian_valid = False
        self.gf.vec[:] = 0
        self._reaction_vec = np.zeros(self.ndof)  # reactions of the unloaded reference state
        self.gf_old.vec[:] = 0
        if self.has_history:
            self.Sve_old.vec[:] = 0
            self.Shyp_old.Interpolate(self._S_hyp_flat)
            self._update_history_tensor()

    def advance(self, t0: float, t1: float, depth: int = 0, failure_dir: str | None = None) -> None:
        """Step from t0 to t1, halving the step (recursively, bounded) when Newton fails."""
        state = self.snapshot()
        self.set_step(t1 - t0)
        reference = None
        if self.scene.newton_predictor == "tangent":
            reference = self.predict(t1)
        else:
            self.set_time(t1)
        ok, hist = self.newton(reference)
        if ok:
            self.commit()
            return
        self.restore(state)
        if depth >= self.scene.max_step_halvings:
            path = self.save_state(failure_dir, t0)
            raise ConvergenceError(t0, t1 - t0, hist, path, hint=self.failure_hint)
        self.stats["step_halvings"] += 1
        tm = 0.5 * (t0 + t1)
        self.advance(t0, tm, depth + 1, failure_dir)
        self.advance(tm, t1, depth + 1, failure_dir)

    def save_state(self, directory: str | None, t: float) -> str:
        import os
        import tempfile

        directory = directory or tempfile.gettempdir()
        os.makedirs(directory, exist_ok=True)
        path = os.path.join(directory, f"ngcyto-failed-state-t{t:.6g}.npz")
        extra = {}
        if self.has_history:
            extra = dict(S_ve=self.Sve_old.vec.FV().NumPy().copy(), S_hyp=self.Shyp_old.vec.FV().NumPy().copy())
        np.savez(path, state=self.snapshot(), time=t, scene_toml=self.scene.to_toml(), **extra)
        return path

    def _trace_weights(self, component: int, region: str, weight) -> np.ndarray:
        """Coefficients of ``weight`` interpolated into the trace of ``component`` on ``region``
        (zero elsewhere): the test function whose residual is a (weighted) reaction.  A view of one
        scratch vector, overwritten by the next call."""
        if not hasattr(self, "_weight_gf"):
            self._weight_gf = ngs.GridFunction(self.fes)
        g = self._weight_gf
        g.vec[:] = 0.0
        g.components[component].Set(weight, ngs.BND, definedon=self.mesh.Boundaries(region))
        return g.vec.FV().NumPy()

    def reaction(self, component: int, region: str) -> float:
        """Σ of the discrete residual over the Dirichlet DOFs of ``region`` (internal force on them)."""
        key = (component, region)
        cache = self.__dict__.setdefault("_reaction_weights", {})
        if key not in cache:
            cache[key] = self._trace_weights(component, region, 1.0).copy()
        return float(np.dot(self._reaction_vec, cache[key]))

    def weighted_reaction(self, component: int, region: str, weight: ngs.CoefficientFunction) -> float:
        """Σ_i w_i R_i over the Dirichlet DOFs of ``region``: the discrete counterpart of
        ∮ w (P N)·e_component dA, with w interpolated into the trace space of that component.

        Why: a boundary integral of the stress is only as good as the gradient trace of u_h, which
        is poor where the bead starts a shear layer; the residual functional is the variationally
        consistent flux and converges like the energy (README "Mesh convergence").
        """
        return float(np.dot(self._reaction_vec, self._trace_weights(component, region, weight)))

    def min_jacobian(self) -> float:
        """Smallest J over the quadrature points (artificial compressibility shows up here)."""
        if not hasattr(self, "_jgf"):
            self._jgf = ngs.GridFunction(self.irs)
        self._jgf.Interpolate(self.J_cf)
        return float(np.min(self._jgf.vec.FV().NumPy()))

    @property
    def ndof(self) -> int:
        return self.fes.ndof
