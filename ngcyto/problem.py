"""The composer: one discretized poroviscoelastic problem on a given mesh (reference configuration).

:class:`Problem` puts the pieces together and branches on none of them: the named unknowns
(:mod:`ngcyto.unknowns`), the formulation the scene resolves to (:mod:`ngcyto.formulations`: its unknowns,
energies, residual terms and state quantities), the Maxwell history (:mod:`ngcyto.history`), the pressure
level (:mod:`ngcyto.pressure_level`), the P1 stabilization (:mod:`ngcyto.stabilization`), the boundary data
(:mod:`ngcyto.boundary`), reactions (:mod:`ngcyto.reactions`) and Newton (:mod:`ngcyto.newton`).  Which
unknowns each scene builds, and how geometries, protocols and laws plug in: docs/architecture.md.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
import ngsolve as ngs
from ngsolve.comp import IntegrationRuleSpace

from .boundary import BoundaryData, BoundarySpec, Prescribed, Traction
from .coordinates import coordinates
from .filaments import families_of, has_isotropic_family
from .damage import NetworkDamage
from .formulations import FORMULATIONS, FormContext
from .history import MaxwellHistory
from .kinematics import deformation_gradient, jacobian, porosity, right_cauchy_green
from .materials import scene_direction_rule, scene_network_energy
from .network_points import PointwiseNetwork
from .newton import (CONTACT_EXTRAPOLATION, CONTACT_GROWING_STEPS, CONTACT_GROWTH, ConvergenceError, Jacobian, NewtonControls, Residual, fresh_stats, newton, save_failed_state,
                     tangent_predictor)
from .pressure_level import PressureLevel
from .reactions import Reactions
from .scene import Scene, structure_key
from .solvers import resolve_linear_solver
from .stabilization import stabilization_modulus, stabilization_residual
from .unknowns import Unknowns
from .viscoelastic import second_piola_kirchhoff

__all__ = ["Problem", "BoundarySpec", "Prescribed", "Traction", "ConvergenceError", "structure_key"]


def _compiled(cf, mode: str, maxderiv: int = 2):
    """``cf`` compiled as ``mode`` asks (``maxderiv``: the derivative order the C++ build generates code for — 2 for a
    ``Variation`` energy, 0 for an expression only ever evaluated, such as the point-held network's); a C++ build
    that cannot run (NGSolve calls ``ngscxx`` through the shell, so a virtual environment's python that was not
    activated finds none) falls back to NGSolve's fast compile with one warning per process (issue 39 item 5): the
    numbers are the same, only slower — never a failed run."""
    if cf is None or mode == "none":
        return cf
    if mode == "real":
        global _REAL_COMPILE_FAILED
        if not _REAL_COMPILE_FAILED:
            try:
                return cf.Compile(realcompile=True, maxderiv=maxderiv, wait=True)
            except Exception as exc:  # NGSolve's NgException: "problem calling compiler"
                _REAL_COMPILE_FAILED = True
                import warnings

                warnings.warn(f"compile='real': the C++ build failed ({exc}); the forms are compiled with NGSolve's "
                              "fast Compile instead (same numbers, slower). Activate the virtual environment or put "
                              "ngscxx on PATH to build C++ forms.", RuntimeWarning, stacklevel=2)
    return cf.Compile(realcompile=False, wait=True)


#: set once a C++ build failed in this process: later forms go straight to the fast compile
_REAL_COMPILE_FAILED = False


class Problem:
    """One discretized poroviscoelastic problem on a given mesh (reference configuration).

    Its settings all come from ``scene`` (the solver ones from ``scene.solver``: linear solver, compilation,
    pressure level, chord steps).  ``extra_residual(trial, test)`` returns a CF added to the residual density
    (body forces, fluid sources: manufactured solutions, user experiments); ``trial`` and ``test`` map unknown
    names (``"u"``, ``"p_pore"``, …) to proxies.

    ``jacobian_across_steps`` (default true): with the scene's ``jacobian_reuse``, a step with the Δt of the last
    starts from the last factorization (its predictor and chord steps) instead of linearizing at once; false is
    the policy before issue 40 (one linearization per step at least), kept for benchmarks.

    ``network_evaluation``: ``"auto"`` (default) evaluates an isotropic network once per quadrature point
    (:class:`~ngcyto.network_points.PointwiseNetwork`) and the coordinate-axis network directly in the forms;
    ``"points"`` and ``"direct"`` force one way (the same numbers to round-off; ``"points"`` only for the
    isotropic network).
    """

    NETWORK_EVALUATIONS = ("auto", "points", "direct")

    def __init__(self, scene: Scene, mesh: ngs.Mesh, bc: BoundarySpec, extra_residual: Callable | None = None,
                 network_evaluation: str = "auto", jacobian_across_steps: bool = True):
        if network_evaluation not in self.NETWORK_EVALUATIONS:
            raise ValueError(f"network_evaluation={network_evaluation!r}: allowed values {self.NETWORK_EVALUATIONS}")
        if network_evaluation == "points" and scene.resolved_network == "axes":
            raise ValueError(f"network_evaluation='points' needs the isotropic network or filament_families (network="
                             f"{scene.network!r} resolves to 'axes': two or three directions, cheaper in the forms "
                             "directly)")
        self.jacobian_across_steps = jacobian_across_steps
        # auto: the point-held network where the direction sum is long (an isotropic network or family)
        many = has_isotropic_family(families_of(scene))
        self.network_evaluation = ("points" if network_evaluation == "auto" and many
                                   else "direct" if network_evaluation == "auto" else network_evaluation)
        self.scene, self.mesh, self.bc = scene, mesh, bc
        self.linear_solver = resolve_linear_solver(scene.linear_solver)
        self.coords = coordinates(scene.geometry, mesh)
        self.d = self.coords.dim  # of F, C and the stresses (3 for an axisymmetric body on a 2D mesh)
        self.order_u = scene.displacement_order
        self.taylor_hood = scene.discretization == "taylor-hood"
        self.formulation = FORMULATIONS[scene.resolved_formulation](scene, bc)
        self.volume_change_unknown = self.formulation.volume_change_unknown
        self.brinkman = scene.has_brinkman
        self._build_unknowns()
        self._build_parameters()
        self._build_form(extra_residual)
        self._build_dirichlet()
        self.stats = fresh_stats()
        refresh = self.network.refresh if self.network is not None else None
        self.residual = Residual(self.a, self.gf, self.free, self.stats, before=self.level.hook, refresh=refresh)
        self.jacobian = Jacobian(self.a, self.freedofs, self.linear_solver, self.stats, refresh=refresh)
        self.res = self.residual.vec
        self.force_control = self.boundary_data.force_control  # a held force (creep), or None
        self.residual.border = self.force_control
        self.reactions = Reactions(mesh, self.unknowns, self.residual)
        self._build_state_cfs()

    # ------------------------------------------------------------------ construction
    def _build_unknowns(self) -> None:
        self.unknowns = unknowns = Unknowns(self.mesh)
        dirichlet = dict(zip(("dirichletx", "dirichlety", "dirichletz"), self.bc.displacement_dirichlet))
        unknowns.add("u", ngs.VectorH1(self.mesh, order=self.order_u, **dirichlet))
        self.formulation.add_unknowns(unknowns, self.order_u, self.taylor_hood)
        self.level = PressureLevel(self.scene.pressure_level, self.bc.mean_zero_pressure, self.formulation,
                                   unknowns.space("u"), self.bc.fixed_skeleton, self.coords)
        self.pressure_level = self.level.mode
        self.level.add_unknowns(unknowns)
        self.fes = unknowns.build()
        self.gf, self.gf_old = unknowns.gf, unknowns.gf_old
        # quadrature shared by every volume form and by the history.  IntegrationRuleSpace(order=k) carries the
        # rule of degree 2k; degree 2·order_u is the least on which the history's L2 projection is regular
        # (docs/performance.md, "Quadrature")
        self.quadrature_degree = self.scene.resolved_quadrature_degree
        self.irs = IntegrationRuleSpace(self.mesh, order=self.quadrature_degree // 2)
        self.dxq = ngs.dx(intrules=self.irs.GetIntegrationRules())

    def _build_parameters(self) -> None:
        s = self.scene
        # the Maxwell branches as one component (ngcyto.relaxation): the forms see only Σ w_i θ_i (p_wtheta) and the
        # history tensor, so any number of branches shares one set of forms
        self.viscoelasticity = s.viscoelasticity
        self.p_wtheta = ngs.Parameter(self.viscoelasticity.step_weight(0.0))
        self.decays, self.wthetas = self.viscoelasticity.step_coefficients(0.0)
        self.p_dt_tau, self.p_dt = ngs.Parameter(0.0), ngs.Parameter(0.0)
        self.theta = 0.5 if s.time_integrator == "midpoint" else 1.0
        self.psi_hyp = lambda Cx: scene_network_energy(Cx, s)
        self.network = None  # the point-held isotropic network (docs/performance.md "Against the FEniCS peer")
        C_now = right_cauchy_green(deformation_gradient(self.coords.grad(self.unknowns.current["u"])))
        if self.network_evaluation == "points":
            rule = scene_direction_rule(s, self.d, torsion_free=s.geometry == "axisymmetric")
            self.network = PointwiseNetwork(self.mesh, self.irs, rule, s.alpha, C_now,
                                            compile=lambda cf: _compiled(cf, s.compile, maxderiv=0))
        self.has_history = s.has_history
        self.history = MaxwellHistory(self.irs, self.d) if self.has_history else None
        self.damage = None  # filament breakage (ngcyto.damage): 1 − d scales the network energy, frozen in a step
        if s.damage_threshold is not None:
            self.damage = NetworkDamage(s, self.mesh, self.irs, self.coords, self.dxq, C_now, self.d)
            undamaged = self.psi_hyp
            self.psi_hyp = lambda Cx: self.damage.factor * undamaged(Cx)

    def _form_context(self) -> FormContext:
        un, grad = self.unknowns, self.coords.grad
        F = deformation_gradient(grad(un.trial["u"]))
        grad_u_old = grad(un.old["u"])
        F_theta = deformation_gradient(self.theta * grad(un.trial["u"]) + (1 - self.theta) * grad_u_old)
        return FormContext(scene=self.scene, bc=self.bc, unknowns=un, coords=self.coords, F=F, F_theta=F_theta,
                           J_old=jacobian(deformation_gradient(grad_u_old)),
                           history=self.history.tensor if self.has_history else None,
                           wtheta=self.p_wtheta, dt=self.p_dt, dt_tau=self.p_dt_tau, theta=self.theta,
                           network_energy=self._network_energy())

    def _network_energy(self):
        """Ψ_hyp(C) for the forms: the point-held model (damaged if the network breaks), the damaged
        :attr:`psi_hyp`, or None (the scene's own energy)."""
        if self.network is None:
            return self.psi_hyp if self.damage is not None else None
        if self.damage is None:
            return self.network.energy
        return lambda C: self.damage.factor * self.network.energy(C)

    def _build_form(self, extra_residual: Callable | None) -> None:
        """Σ Variation(energy) + residual terms + element-boundary terms + dead loads, on one BilinearForm."""
        s, un, mode, weighted = self.scene, self.unknowns, self.scene.compile, self.coords.weighted
        ctx = self._form_context()
        terms = self.formulation.terms(ctx)
        level_energy = self.level.energy(un.trial)
        constraint = terms.constraint if level_energy is None else terms.constraint + level_energy
        energies = [terms.skeleton, constraint] + terms.energies
        residuals = [r for r in (self.level.residual(un.trial, un.test),) if r is not None] + terms.residuals
        if not self.taylor_hood and s.alpha_s > 0:
            grad_dp, grad_q = self.formulation.stabilized_pressure(ctx)
            mu = stabilization_modulus(s.stabilization_modulus, right_cauchy_green(ctx.F), s.alpha)
            residuals.append(stabilization_residual(ctx.F, grad_dp, grad_q, s.alpha_s, mu))
        if extra_residual is not None:
            residuals.append(extra_residual(un.trial, un.test))
        residual = sum(residuals[1:], residuals[0]) if residuals else None
        self.a = a = ngs.BilinearForm(self.fes, symmetric=False)
        for e in energies:
            a += ngs.Variation(_compiled(weighted(e), mode) * self.dxq)
        if residual is not None:
            a += _compiled(weighted(residual), mode) * self.dxq
        if terms.boundary is not None:
            a += _compiled(weighted(terms.boundary), mode) * ngs.dx(element_boundary=True)
        for density, regions in terms.surface:
            a += _compiled(weighted(density), mode) * ngs.ds(skeleton=True, definedon=self.mesh.Boundaries(regions))
        self.contact_forces = []
        for contact in self.bc.contacts:  # a rigid indenter's penalty energy, and its drainage off the contact
            # the contact indicator jumps inside an element: a few more points on the surface
            ds = ngs.ds(definedon=self.mesh.Boundaries(contact.region), bonus_intorder=4)
            a += ngs.Variation(_compiled(weighted(contact.energy(un.trial["u"])), mode) * ds)
            # the indenter's force ∫ κ⟨−g⟩ dA = ∂(∫ Ψ_c)/∂δ on the same quadrature points as the energy: the force
            # conjugate to the depth in the discrete problem (another rule reads the pressure between the points,
            # which is not smooth there: 15 % apart between degrees 10 and 30, measured on a sphere)
            force = ngs.BilinearForm(self.fes, symmetric=True)
            force += ngs.Variation(weighted(contact.pressure(un.trial["u"])) * ds)
            self.contact_forces.append(force)
            if contact.drainage > 0 and "p_pore" in un:
                # at the new time, not the midpoint: the penalty is stiff, and the midpoint rule's amplification
                # (1 − z/2)/(1 + z/2) → −1 made the surface pressure flip sign every step (the force swung ±100 %)
                a += _compiled(weighted(contact.drainage_residual(un.trial["u"], un.trial["p_pore"],
                                                                  un.test["p_pore"], ctx.dt_tau)), mode) * ds
    def _build_dirichlet(self) -> None:
        un = self.unknowns
        self.freedofs = ngs.BitArray(self.fes.FreeDofs())
        if self.bc.fixed_skeleton:
            for k in range(un.range("u").start, un.range("u").stop):
                self.freedofs[k] = False
        self.level.pin(un, self.freedofs)
        self.free = np.array(list(self.freedofs), dtype=bool)
        self.boundary_data = BoundaryData(self.bc, self.mesh, un)
        self.boundary_data.add_dead_loads(self.a, self.coords.vector(un.test["u"]), self.coords.weighted)

    def _build_state_cfs(self) -> None:
        """CFs of the current state (fields, stresses) for observables and output."""
        cur = self.unknowns.current
        self.F_cf = F = deformation_gradient(self.coords.grad(cur["u"]))
        self.C_cf = right_cauchy_green(F)
        self.J_cf = J = jacobian(F)
        self.u_cf, self.p_pore_cf = cur["u"], cur["p_pore"]
        for name, cf in self.formulation.state(cur, F, J).items():
            setattr(self, name, cf)
        self.phi_cf = porosity(J, self.scene.phi0)
        self.S_hyp_cf = second_piola_kirchhoff(self.psi_hyp, self.C_cf)
        if self.scene.has_flux_unknown:  # Brinkman's w, or Darcy's with darcy_flux = "mixed"
            self.w_cf, self.grad_w_cf = self.coords.vector(cur["w"]), self.coords.grad(cur["w"])
        if self.has_history:
            # the history reads S_hyp at converged states, where the point-held network is already refreshed
            S_hyp = self.network.stress(self.C_cf) if self.network is not None else self.S_hyp_cf
            if self.network is not None and self.damage is not None:  # (S_hyp_cf carries it through psi_hyp)
                S_hyp = self.damage.factor * S_hyp
            self.history.S_hyp_flat = _compiled(S_hyp.Reshape((self.d * self.d,)), self.scene.compile, maxderiv=0)
            self.Sve_old, self.Shyp_old, self.history_tensor = (self.history.Sve_old, self.history.Shyp_old,
                                                                self.history.history_tensor)

    def retarget(self, scene: Scene, bc: BoundarySpec | None = None) -> None:
        """Run ``scene`` with the forms already built (equal :func:`structure_key`): a sweep worker meshes and
        compiles once per structure, not once per point.  ``bc``: the experiment's boundary conditions for
        ``scene``, whose time functions (the protocol's path or force: runtime fields) replace the built ones
        (:meth:`BoundaryData.retarget`).  Call :meth:`initialize` after."""
        mine, theirs = dict(structure_key(self.scene)), dict(structure_key(scene))
        differ = sorted(k for k in set(mine) | set(theirs) if mine.get(k) != theirs.get(k))
        if differ:
            raise ValueError(f"retarget: scene differs from the built problem in {differ}; build a new Problem")
        if bc is not None:
            self.boundary_data.retarget(bc)
            self.bc = bc
        self.scene = scene
        self.viscoelasticity = scene.viscoelasticity
        self.decays, self.wthetas = self.viscoelasticity.step_coefficients(0.0)
        self.formulation.retarget(scene)

    @property
    def failure_hint(self) -> str | None:
        return self.formulation.failure_hint

    # ------------------------------------------------------------------ stresses of the current state
    def maxwell_stress(self) -> ngs.CoefficientFunction:
        """S_ve of the current (committed) state as a CF usable anywhere (volume or boundary): the history's
        projection (the relaxing branches), plus θ S_hyp of the branches that do not relax (all of them without
        relaxation; docs/model.md, note 2: S_hyp(I) = 0)."""
        elastic = self.viscoelasticity.elastic_theta
        if self.has_history:
            Sve = self.history.projected_stress(self.mesh, self.order_u, self.dxq)
            return Sve + elastic * self.S_hyp_cf if elastic > 0 else Sve
        return self.viscoelasticity.total_theta * self.S_hyp_cf

    def effective_stress(self) -> ngs.CoefficientFunction:
        """Skeleton 2nd Piola–Kirchhoff stress without the pressure: S_hyp + S_ve (sls) or S_ve (maxwell)."""
        Sve = self.maxwell_stress()
        return self.S_hyp_cf + Sve if self.scene.viscoelastic_arrangement == "sls" else Sve

    def total_first_piola(self) -> ngs.CoefficientFunction:
        """Mixture first Piola–Kirchhoff stress P = F S_eff − p J F^{-T} (Eq. 25)."""
        F, J = self.F_cf, self.J_cf
        return F * self.effective_stress() - self.p_cf * J * ngs.Inv(F).trans

    def reaction(self, component: int, region: str) -> float:
        """Σ of the discrete residual over the Dirichlet DOFs of ``region`` (:class:`~ngcyto.reactions.Reactions`)."""
        return self.reactions.total(component, region)

    def weighted_reaction(self, component: int, region: str, weight: ngs.CoefficientFunction) -> float:
        """Σ_i w_i R_i over the Dirichlet DOFs of ``region``: the discrete ∮ w (P N)·e_component dA."""
        return self.reactions.weighted(component, region, weight)

    def contact_force(self, index: int = 0) -> float:
        """The total force of contact ``index`` (:class:`ngcyto.contact.SphereContact`) on the body in the current
        state, on the quadrature of its energy."""
        return float(self.contact_forces[index].Energy(self.gf.vec))

    def held_displacement(self) -> float:
        """The translation of the force-held boundary part (the bead under creep) in the current state."""
        if self.force_control is None:
            raise ValueError("held_displacement: this problem holds no force (its BoundarySpec has no held_force)")
        return self.force_control.displacement(self.gf.vec.FV().NumPy())

    def min_jacobian(self) -> float:
        """Smallest J over the quadrature points (artificial compressibility shows up here)."""
        if not hasattr(self, "_jgf"):
            self._jgf = ngs.GridFunction(self.irs)
        self._jgf.Interpolate(self.J_cf)
        return float(np.min(self._jgf.vec.FV().NumPy()))

    @property
    def ndof(self) -> int:
        return self.fes.ndof

    # ------------------------------------------------------------------ state
    def set_time(self, t: float) -> None:
        """Boundary data at time t: Dirichlet values and traction amplitudes."""
        self.boundary_data.set_time(t, self.gf.vec.FV().NumPy())

    def snapshot(self) -> np.ndarray:
        return self.gf.vec.FV().NumPy().copy()

    def restore(self, state: np.ndarray) -> None:
        self.gf.vec.FV().NumPy()[:] = state

    def checkpoint(self) -> tuple:
        """Everything a step changes (fields, previous fields, history) for :meth:`rollback`."""
        hist = self.history.checkpoint() if self.has_history else ()
        damage = self.damage.checkpoint() if self.damage is not None else None
        return (self.snapshot(), self.gf_old.vec.FV().NumPy().copy(), damage) + hist

    def rollback(self, cp: tuple) -> None:
        """Return to a :meth:`checkpoint` (a rejected adaptive step)."""
        self.restore(cp[0])
        self.gf_old.vec.FV().NumPy()[:] = cp[1]
        if self.damage is not None:
            self.damage.restore(cp[2])
        if self.has_history:
            self.history.restore(cp[3:], self.decays, self.wthetas)

    def set_step(self, dt: float) -> None:
        """Δt into the Parameters of Eq. 40 and of the Darcy term.  A new Δt makes the Jacobian stale; with the
        same Δt its factorization may serve the next step's predictor and chord steps (``jacobian_reuse``: the
        chord test in :func:`~ngcyto.newton.newton` decides whether it still contracts)."""
        s = self.scene
        # steps of one time grid differ in the last bits (t₁ − t₀): the same Δt to 1e-9 is the same Jacobian
        if self.jacobian.dt is None or abs(dt - self.jacobian.dt) > 1e-9 * dt or not self.jacobian_across_steps:
            self.jacobian.valid = False
        self.jacobian.dt = dt
        self.decays, self.wthetas = self.viscoelasticity.step_coefficients(dt)
        self.p_wtheta.Set(self.viscoelasticity.step_weight(dt))
        self.p_dt_tau.Set(dt / s.tau_pe if s.has_fluid_flow else 0.0)
        self.p_dt.Set(dt)
        self.formulation.set_step(dt)
        if self.has_history:
            self.history.update_tensor(self.decays, self.wthetas)

    def _refresh_points(self) -> None:
        """Bring the point-held network to the current state (free after a residual there)."""
        if self.network is not None:
            self.network.refresh(self.gf.vec.FV().NumPy(), False)

    def commit(self) -> None:
        """Accept the current iterate: update the history (Eq. 40) and the previous state."""
        if self.has_history:
            self._refresh_points()
            self.history.commit(self.decays, self.wthetas)
        self.gf_old.vec.data = self.gf.vec

    def initialize(self) -> None:
        """Reference state (u = 0, p_pore = 0, S_ve = 0) and fresh statistics."""
        self.stats.clear()
        self.stats.update(fresh_stats())
        self.jacobian.valid = False
        self.jacobian.dt = None
        if self.network is not None:
            self.network.reset()
        if self.damage is not None:
            self.damage.reset()
        self.gf.vec[:] = 0
        self._increment = None  # (the last step's change of the fields, its Δt): a contact's predictor
        for contact in self.bc.contacts:  # a reused problem's indenter stands where the last run left it until moved
            contact.set_time(0.0)
        self.residual.reaction = np.zeros(self.ndof)  # reactions of the unloaded reference state
        self.residual.floor = 0.0  # a run does not inherit the previous run's round-off floor (same numbers each run)
        self.gf_old.vec[:] = 0
        if self.has_history:
            self._refresh_points()
            self.history.initialize(self.decays, self.wthetas)

    # ------------------------------------------------------------------ time step
    def predict(self, t1: float, t0: float | None = None) -> float:
        """Predictor for the step from t0 to t1: the tangent predictor (:func:`ngcyto.newton.tangent_predictor`) or,
        while a contact's indenter moves, the last step's increment extrapolated (the indenter moves through a
        parameter of the energy, not prescribed DOFs, so the tangent predictor is a plain Newton step from the old
        state, and a sphere's approach then took 12–16 damped Newton iterations a step; docs/model.md "Indentation
        contact").  Where the indenter stands still (a hold) the last increment says nothing (extrapolating the
        approach into the hold lifted the surface off the sphere and Newton diverged).  Returns the scale of the
        Newton tolerance: the residual of the old state under the new boundary data."""
        x = self.gf.vec.FV().NumPy()
        moving = t0 is not None and any(c.depth(t1) != c.depth(t0) for c in self.bc.contacts)
        if moving and self._increment is not None:
            dt = t1 - t0
            self.set_time(t1)
            reference = self.residual()
            increment, dt_last = self._increment
            x += increment * min(dt / dt_last, CONTACT_EXTRAPOLATION)
            return reference
        old = x.copy()
        self.set_time(t1)
        delta = x - old  # nonzero on prescribed DOFs only
        x[:] = old
        return tangent_predictor(self.residual, self.jacobian, delta,
                                 reuse=self.scene.jacobian_reuse and self.jacobian.valid and not self.bc.contacts)

    def newton(self, reference: float | None = None) -> tuple[bool, list[float]]:
        """:func:`ngcyto.newton.newton` with the scene's controls; returns (converged, residual history)."""
        s = self.scene
        # a penalty contact takes plain Newton: its residual is only piecewise smooth, and chord steps with the last
        # factorization drifted into inverted elements (a sphere indentation: F 62× Hertz's, against 0.986 with
        # plain Newton; docs/model.md "Indentation contact")
        contact = bool(self.bc.contacts)
        controls = NewtonControls(s.newton_rtol, s.newton_atol, s.newton_max_iterations,
                                  s.jacobian_reuse and not contact, max_growth=CONTACT_GROWTH if contact else 2.0,
                                  growing_steps=CONTACT_GROWING_STEPS if contact else None)
        return newton(self.residual, self.jacobian, controls, reference)

    def advance(self, t0: float, t1: float, depth: int = 0, failure_dir: str | None = None) -> None:
        """Step from t0 to t1 (tangent predictor, then Newton), halving the step (recursively, bounded) when
        Newton fails; past ``max_step_halvings`` the state is saved and :class:`ConvergenceError` raised."""
        state = self.snapshot()
        self.set_step(t1 - t0)
        if self.damage is not None:  # the step's damage, from the stretch at t0 (ngcyto.damage), then frozen
            damage_state = self.damage.checkpoint()
            self.damage.advance(t1 - t0)
        ok, hist = self.newton(self.predict(t1, t0))
        if ok:
            if self.bc.contacts:  # the increment of a step that moved the indenter, for the next one's predictor
                moved = any(c.depth(t1) != c.depth(t0) for c in self.bc.contacts)
                self._increment = (self.snapshot() - state, t1 - t0) if moved else None
            self.commit()
            return
        self.restore(state)
        if self.damage is not None:
            self.damage.restore(damage_state)
        if depth >= self.scene.max_step_halvings:
            path = save_failed_state(failure_dir, t0, self.snapshot(), self.scene.to_toml(),
                                     **(self.history.arrays() if self.has_history else {}),
                                     **({"damage": self.damage.values} if self.damage is not None else {}))
            raise ConvergenceError(t0, t1 - t0, hist, path, hint=self.failure_hint)
        self.stats["step_halvings"] += 1
        tm = 0.5 * (t0 + t1)
        self.advance(t0, tm, depth + 1, failure_dir)
        self.advance(tm, t1, depth + 1, failure_dir)
