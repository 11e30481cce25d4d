"""The composer: one discretized poroviscoelastic problem on a given mesh (reference configuration).

:class:`Problem` puts the pieces together and branches on none of them:

* the unknowns by name (:mod:`ngcyto.unknowns`): the displacement ``u`` (a ``VectorH1``) and what the
  formulation adds;
* the formulation (:mod:`ngcyto.formulations`): its unknowns, energies, residual terms, the pressure the P1
  stabilization acts on, and its state quantities;
* the Maxwell history (:mod:`ngcyto.history`), the pressure level (:mod:`ngcyto.pressure_level`), the P1
  stabilization (:mod:`ngcyto.stabilization`), the boundary conditions (:mod:`ngcyto.boundary`);
* Newton (:mod:`ngcyto.newton`), a function of the form, the state and a hook.

The unknowns a scene builds ("model only what a scene requires"): finite τ_pe (Darcy): u, p_pore; τ_pe = ∞:
u, p; Brinkman: + w; five-field: u, p, ΔV_f, p_pore; seven-field: + w; finite τ_ve and θ_ve > 0: + the
history S_ve^n, S_hyp^n at integration points (not unknowns).

How the planned extensions plug in: an axisymmetric or 3D geometry is a kinematics function
(``deformation_gradient``) and a measure (``dx`` weighted by 2πr) chosen by the geometry, handed to the same
formulations; a loading protocol is the ``amplitude`` of a :class:`~ngcyto.boundary.Prescribed`; a material
law is the energy function the formulation's ``skeleton_step_energy`` calls.
"""
from __future__ import annotations

import os
import tempfile
from typing import Callable

import numpy as np
import ngsolve as ngs
from ngsolve.comp import IntegrationRuleSpace

from .boundary import BoundarySpec, Prescribed, Traction
from .formulations import FORMULATIONS, FormContext, constraint_energy, mixture_step_energy, skeleton_step_energy
from .history import MaxwellHistory, as_matrix
from .kinematics import deformation_gradient, jacobian, porosity, right_cauchy_green
from .materials import network_energy
from .newton import (ConvergenceError, Jacobian, NewtonControls, Residual, fresh_stats, newton,
                     tangent_predictor)
from .pressure_level import PressureLevel
from .scene import Scene
from .solvers import LINEAR_SOLVERS, resolve_linear_solver
from .unknowns import Unknowns
from .stabilization import stabilization_modulus, stabilization_residual
from .viscoelastic import decay_factor, increment_weight, second_piola_kirchhoff

__all__ = ["Problem", "BoundarySpec", "Prescribed", "Traction", "ConvergenceError", "structure_key",
           "RUNTIME_FIELDS", "LINEAR_SOLVERS", "resolve_linear_solver", "fresh_stats",
           "skeleton_step_energy", "constraint_energy", "mixture_step_energy"]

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


class Problem:
    """One discretized poroviscoelastic problem on a given mesh (reference configuration)."""

    def __init__(self, scene: Scene, mesh: ngs.Mesh, bc: BoundarySpec, compile: str = "none",
                 linear_solver: str = "auto", extra_residual: Callable | None = None,
                 jacobian_reuse: bool = True, pressure_level: str = "auto"):
        """``extra_residual(trial, test)`` returns a CF added to the residual density (body forces, fluid
        sources: manufactured solutions, user experiments); ``trial`` and ``test`` map unknown names
        (``"u"``, ``"p_pore"``, …) to proxies.  ``pressure_level``: ``"auto"``, ``"shift"`` or
        ``"multiplier"`` (:mod:`ngcyto.pressure_level`).
        """
        self.scene, self.mesh, self.bc = scene, mesh, bc
        self.linear_solver = resolve_linear_solver(linear_solver)
        self.jacobian_reuse = bool(jacobian_reuse)
        self.d = mesh.dim
        self.order_u = scene.displacement_order
        self.taylor_hood = scene.discretization == "taylor-hood"
        self.formulation = FORMULATIONS[scene.resolved_formulation](scene, bc)
        self.volume_change_unknown = self.formulation.volume_change_unknown
        self.brinkman = scene.has_brinkman
        self._build_unknowns(pressure_level)
        self._build_parameters()
        self._build_form(compile, extra_residual)
        self._build_dirichlet()
        self.stats = fresh_stats()
        self.residual = Residual(self.a, self.gf, self.free, self.stats, before=self.level.hook)
        self.jacobian = Jacobian(self.a, self.freedofs, self.linear_solver, self.stats)
        self.res = self.residual.vec
        self._build_state_cfs(compile)

    # ------------------------------------------------------------------ construction
    def _build_unknowns(self, pressure_level: str) -> None:
        self.unknowns = unknowns = Unknowns(self.mesh)
        dirichlet = dict(zip(("dirichletx", "dirichlety", "dirichletz"), self.bc.displacement_dirichlet))
        unknowns.add("u", ngs.VectorH1(self.mesh, order=self.order_u, **dirichlet))
        self.formulation.add_unknowns(unknowns, self.order_u, self.taylor_hood)
        self.level = PressureLevel(pressure_level, self.bc.mean_zero_pressure, self.formulation,
                                   unknowns.space("u"), self.bc.fixed_skeleton)
        self.pressure_level = self.level.mode
        self.level.add_unknowns(unknowns)
        self.fes = unknowns.build()
        self.gf, self.gf_old = unknowns.gf, unknowns.gf_old
        # quadrature shared by every volume form and by the history.  IntegrationRuleSpace(order=k) carries the
        # rule of degree 2k; degree 2·order_u is the least on which the history's L2 projection is regular
        # (docs: numerics, "quadrature")
        self.quadrature_degree = self.scene.quadrature_degree or 2 * self.order_u
        self.irs = IntegrationRuleSpace(self.mesh, order=self.quadrature_degree // 2)
        self.dxq = ngs.dx(intrules=self.irs.GetIntegrationRules())

    def _build_parameters(self) -> None:
        s = self.scene
        self.p_decay, self.p_wtheta = ngs.Parameter(1.0), ngs.Parameter(s.theta_ve)
        self.p_dt_tau, self.p_dt = ngs.Parameter(0.0), ngs.Parameter(0.0)
        self.theta = 0.5 if s.time_integrator == "midpoint" else 1.0
        self.psi_hyp = lambda Cx: network_energy(Cx, s.alpha, s.isochoric_split)
        self.has_history = s.has_history
        self.history = MaxwellHistory(self.irs, self.d) if self.has_history else None

    def _history_term(self):
        """H of Eq. 40 in the step energy: the history tensor, the fixed θ S_hyp(I) term of the literal
        split without relaxation, or nothing."""
        s = self.scene
        if self.has_history:
            return self.history.tensor
        if s.isochoric_split == "j-2" and s.theta_ve > 0:
            # no relaxation: S_ve = θ (S_hyp − S_hyp(I)); S_hyp(I) ≠ 0 for the literal split
            return -s.theta_ve * self._reference_stress()
        return None

    def _form_context(self) -> FormContext:
        un = self.unknowns
        F = deformation_gradient(ngs.grad(un.trial["u"]))
        grad_u_old = ngs.grad(un.old["u"])
        F_theta = deformation_gradient(self.theta * ngs.grad(un.trial["u"]) + (1 - self.theta) * grad_u_old)
        return FormContext(scene=self.scene, bc=self.bc, unknowns=un, F=F, F_theta=F_theta,
                           J_old=jacobian(deformation_gradient(grad_u_old)), history=self._history_term(),
                           wtheta=self.p_wtheta, dt=self.p_dt, dt_tau=self.p_dt_tau, theta=self.theta)

    def _build_form(self, compile: str, extra_residual: Callable | None) -> None:
        s, un = self.scene, self.unknowns
        ctx = self._form_context()
        terms = self.formulation.terms(ctx)
        constraint = terms.constraint
        level_energy = self.level.energy(un.trial)
        if level_energy is not None:
            constraint = constraint + level_energy
        energies = [terms.skeleton, constraint] + terms.energies
        residuals = [r for r in (self.level.residual(un.trial, un.test),) if r is not None] + terms.residuals
        if not self.taylor_hood and s.alpha_s > 0:
            grad_dp, grad_q = self.formulation.stabilized_pressure(ctx)
            mu = stabilization_modulus(s.stabilization_modulus, right_cauchy_green(ctx.F), s.alpha, s.isochoric_split)
            residuals.append(stabilization_residual(ctx.F, grad_dp, grad_q, s.alpha_s, mu))
        if extra_residual is not None:
            residuals.append(extra_residual(un.trial, un.test))
        residual = None
        if residuals:
            residual = ngs.CF(0)
            for r in residuals:
                residual = residual + r
        boundary = terms.boundary
        if compile != "none":
            realc = compile == "real"
            energies = [e.Compile(realcompile=realc, wait=True) for e in energies]
            residual = residual.Compile(realcompile=realc, wait=True) if residual is not None else None
            boundary = boundary.Compile(realcompile=realc, wait=True) if boundary is not None else None
        self.a = a = ngs.BilinearForm(self.fes, symmetric=False)
        for e in energies:
            a += ngs.Variation(e * self.dxq)
        if residual is not None:
            a += residual * self.dxq
        if boundary is not None:
            a += boundary * ngs.dx(element_boundary=True)
        # dead loads: −∫ t(t)·v dS on each loaded region (the amplitude is a Parameter set in set_time)
        self._tractions = [(tr, ngs.Parameter(0.0)) for tr in self.bc.tractions]
        for tr, par in self._tractions:
            a += -par * ngs.InnerProduct(ngs.CF(tuple(tr.vector)), un.test["u"]) \
                * ngs.ds(definedon=self.mesh.Boundaries(tr.region))

    def _build_dirichlet(self) -> None:
        un = self.unknowns
        self.freedofs = ngs.BitArray(self.fes.FreeDofs())
        if self.bc.fixed_skeleton:
            for k in range(un.range("u").start, un.range("u").stop):
                self.freedofs[k] = False
        self.level.pin(un, self.freedofs)
        self.free = np.array(list(self.freedofs), dtype=bool)
        # each prescribed value: its DOF mask and the interpolated shape there (scaled by amplitude(t) in set_time)
        self._prescribed = []
        scratch = ngs.GridFunction(self.fes)
        for pr in self.bc.prescribed:
            if pr.field not in un:
                raise ValueError(f"Prescribed(field={pr.field!r}): this problem's unknowns are {un.names}")
            region = self.mesh.Boundaries(pr.region)
            scratch.vec[:] = 0
            un.component_gf(scratch, pr.field, pr.component).Set(1.0 if pr.shape is None else pr.shape, ngs.BND,
                                                                 definedon=region)
            local = np.array(list(un.component_space(pr.field, pr.component).GetDofs(region)), dtype=bool)
            mask = np.zeros(self.fes.ndof, dtype=bool)
            start = un.component_range(pr.field, pr.component).start
            mask[start:start + len(local)] = local
            self._prescribed.append((pr, mask, scratch.vec.FV().NumPy()[mask].copy()))

    def _build_state_cfs(self, compile: str) -> None:
        s, d, cur = self.scene, self.d, self.unknowns.current
        self.F_cf = F = deformation_gradient(ngs.grad(cur["u"]))
        self.C_cf = C = right_cauchy_green(F)
        self.J_cf = J = jacobian(F)
        self.u_cf = cur["u"]
        self.p_pore_cf = cur["p_pore"]
        for name, cf in self.formulation.state(cur, F, J).items():
            setattr(self, name, cf)
        self.phi_cf = porosity(J, s.phi0)
        self.S_hyp_cf = second_piola_kirchhoff(self.psi_hyp, C)
        if self.brinkman:
            self.w_cf, self.grad_w_cf = cur["w"], ngs.grad(cur["w"])
        if self.has_history:
            flat = self.S_hyp_cf.Reshape((d * d,))
            self.history.S_hyp_flat = flat if compile == "none" else flat.Compile(realcompile=compile == "real",
                                                                                   wait=True)
            self.Sve_old, self.Shyp_old, self.history_tensor = (self.history.Sve_old, self.history.Shyp_old,
                                                                self.history.history_tensor)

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
        self.formulation.retarget(scene)

    @property
    def failure_hint(self) -> str | None:
        return self.formulation.failure_hint

    # ------------------------------------------------------------------ stresses of the current state
    def _as_matrix(self, gf_hist: ngs.GridFunction) -> ngs.CoefficientFunction:
        return as_matrix(gf_hist, self.d)

    def _reference_stress(self) -> ngs.CoefficientFunction:
        return second_piola_kirchhoff(self.psi_hyp, ngs.Id(self.d) + 0 * ngs.x)

    def maxwell_stress(self) -> ngs.CoefficientFunction:
        """S_ve of the current (committed) state as a CF usable anywhere (volume or boundary).

        With history the integration-point values are L2-projected elementwise (order of the displacement)
        so that they can be evaluated on the bead.
        """
        s, d = self.scene, self.d
        if self.has_history:
            if not hasattr(self, "_l2"):
                self._l2 = ngs.L2(self.mesh, order=self.order_u) ** (d * d)
                self._l2gf = ngs.GridFunction(self._l2)
                uu, vv = self._l2.TnT()
                m = ngs.BilinearForm(self._l2)
                m += ngs.InnerProduct(ngs.CF(tuple(uu)), ngs.CF(tuple(vv))) * self.dxq
                m.Assemble()
                self._l2inv = m.mat.Inverse(inverse="sparsecholesky")
                self._l2rhs = ngs.LinearForm(ngs.InnerProduct(ngs.CF(tuple(self.Sve_old.components)),
                                                              ngs.CF(tuple(vv))) * self.dxq)
            self._l2rhs.Assemble()
            self._l2gf.vec.data = self._l2inv * self._l2rhs.vec
            return self._as_matrix(self._l2gf)
        if s.theta_ve == 0:
            return ngs.CF((0,) * (d * d), dims=(d, d))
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

    def snapshot(self) -> np.ndarray:
        return self.gf.vec.FV().NumPy().copy()

    def restore(self, state: np.ndarray) -> None:
        self.gf.vec.FV().NumPy()[:] = state

    def checkpoint(self) -> tuple:
        """Everything a step changes (fields, previous fields, history) for :meth:`rollback`."""
        hist = self.history.checkpoint() if self.has_history else ()
        return (self.snapshot(), self.gf_old.vec.FV().NumPy().copy()) + hist

    def rollback(self, cp: tuple) -> None:
        """Return to a :meth:`checkpoint` (a rejected adaptive step)."""
        self.restore(cp[0])
        self.gf_old.vec.FV().NumPy()[:] = cp[1]
        if self.has_history:
            self.history.restore(cp[2:], self.p_decay.Get(), self.p_wtheta.Get())

    def set_step(self, dt: float) -> None:
        s = self.scene
        self.jacobian.valid = False  # Δt enters the Jacobian (Eq. 40 weights, the Darcy term)
        w = increment_weight(dt, s.tau_ve, s.viscoelastic_weight)
        self.p_decay.Set(decay_factor(dt, s.tau_ve))
        self.p_wtheta.Set(w * s.theta_ve)
        self.p_dt_tau.Set(dt / s.tau_pe if s.has_fluid_flow else 0.0)
        self.p_dt.Set(dt)
        self.formulation.set_step(dt)
        if self.has_history:
            self.history.update_tensor(self.p_decay.Get(), self.p_wtheta.Get())

    def commit(self) -> None:
        """Accept the current iterate: update the history (Eq. 40) and the previous state."""
        if self.has_history:
            self.history.commit(self.p_decay.Get(), self.p_wtheta.Get())
        self.gf_old.vec.data = self.gf.vec

    def initialize(self) -> None:
        """Reference state (u = 0, p_pore = 0, S_ve = 0) and fresh statistics."""
        self.stats.clear()
        self.stats.update(fresh_stats())
        self.jacobian.valid = False
        self.gf.vec[:] = 0
        self.residual.reaction = np.zeros(self.ndof)  # reactions of the unloaded reference state
        self.gf_old.vec[:] = 0
        if self.has_history:
            self.history.initialize(self.p_decay.Get(), self.p_wtheta.Get())

    # ------------------------------------------------------------------ time step
    def predict(self, t1: float) -> float:
        """Tangent predictor for the step to t1 (:func:`ngcyto.newton.tangent_predictor`)."""
        x = self.gf.vec.FV().NumPy()
        old = x.copy()
        self.set_time(t1)
        delta = x - old  # nonzero on prescribed DOFs only
        x[:] = old
        return tangent_predictor(self.residual, self.jacobian, delta)

    def newton(self, reference: float | None = None) -> tuple[bool, list[float]]:
        """:func:`ngcyto.newton.newton` with the scene's controls; returns (converged, residual history)."""
        s = self.scene
        controls = NewtonControls(s.newton_rtol, s.newton_atol, s.newton_max_iterations, self.jacobian_reuse)
        return newton(self.residual, self.jacobian, controls, reference)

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
        directory = directory or tempfile.gettempdir()
        os.makedirs(directory, exist_ok=True)
        path = os.path.join(directory, f"ngcyto-failed-state-t{t:.6g}.npz")
        extra = self.history.arrays() if self.has_history else {}
        np.savez(path, state=self.snapshot(), time=t, scene_toml=self.scene.to_toml(), **extra)
        return path

    # ------------------------------------------------------------------ observables
    def _trace_weights(self, component: int, region: str, weight, field: str = "u") -> np.ndarray:
        """Coefficients of ``weight`` interpolated into the trace of one component of ``field`` on ``region``
        (zero elsewhere): the test function whose residual is a (weighted) reaction.  A view of one scratch
        vector, overwritten by the next call."""
        if not hasattr(self, "_weight_gf"):
            self._weight_gf = ngs.GridFunction(self.fes)
        g = self._weight_gf
        g.vec[:] = 0.0
        self.unknowns.component_gf(g, field, component).Set(weight, ngs.BND, definedon=self.mesh.Boundaries(region))
        return g.vec.FV().NumPy()

    def reaction(self, component: int, region: str) -> float:
        """Σ of the discrete residual over the Dirichlet DOFs of ``region`` (internal force on them)."""
        cache = self.__dict__.setdefault("_reaction_weights", {})
        if (component, region) not in cache:
            cache[component, region] = self._trace_weights(component, region, 1.0).copy()
        return float(np.dot(self.residual.reaction, cache[component, region]))

    def weighted_reaction(self, component: int, region: str, weight: ngs.CoefficientFunction) -> float:
        """Σ_i w_i R_i over the Dirichlet DOFs of ``region``: the discrete counterpart of ∮ w (P N)·e_component dA.

        Why: a boundary integral of the stress is only as good as the gradient trace of u_h, which is poor
        where the bead starts a shear layer; the residual functional is the variationally consistent flux and
        converges like the energy (docs: verification, "mesh convergence").
        """
        return float(np.dot(self.residual.reaction, self._trace_weights(component, region, weight)))

    def min_jacobian(self) -> float:
        """Smallest J over the quadrature points (artificial compressibility shows up here)."""
        if not hasattr(self, "_jgf"):
            self._jgf = ngs.GridFunction(self.irs)
        self._jgf.Interpolate(self.J_cf)
        return float(np.min(self._jgf.vec.FV().NumPy()))

    @property
    def ndof(self) -> int:
        return self.fes.ndof
