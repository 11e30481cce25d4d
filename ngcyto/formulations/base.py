"""The interface every formulation implements, the context it is built in, and the step energies they share."""
from __future__ import annotations

from dataclasses import dataclass, field

import ngsolve as ngs

from ..kinematics import jacobian, right_cauchy_green
from ..laws import matrix_energy
from ..materials import pore_fluid_energy, scene_network_energy
from ..scene import Scene
from ..viscoelastic import step_energy
from .brinkman_flow import BrinkmanFlow


def skeleton_step_energy(F, scene: Scene, history=None, wtheta=None, pore_shell: bool = True,
                         network=None) -> ngs.CoefficientFunction:
    """Ψ_skel,step(C) + Ψ_fl(J − 1): the part of the step energy that depends on the deformation alone.

    Ψ_skel,step is :func:`ngcyto.viscoelastic.step_energy` (Eqs. 16, 17, 40) plus the scene's elastic
    ``matrix_laws`` (:mod:`ngcyto.laws`), and Ψ_fl is Eq. 19 with
    ΔV_f = J − 1 (Eq. 26).  ``pore_shell=False`` leaves Ψ_fl out: the seven- and five-field systems carry
    ΔV_f as an unknown and p_fl through Eq. 36d instead.  ``network``: Ψ_hyp as a function of C (the
    problem's :class:`~ngcyto.network_points.PointwiseNetwork` model); default the scene's network energy.
    """
    wtheta = scene.viscoelasticity.step_weight(0.0) if wtheta is None else wtheta  # unrelaxed: Σ θ_i
    C = right_cauchy_green(F)
    psi_hyp = scene_network_energy(C, scene) if network is None else network(C)
    psi_skel = step_energy(psi_hyp, C, history, wtheta, scene.viscoelastic_arrangement)
    if scene.matrix_laws:  # elastic, beside the branches (ngcyto.laws)
        psi_skel = psi_skel + matrix_energy(scene, C, jacobian(F))
    return psi_skel + pore_fluid_energy(jacobian(F), scene.h_over_r) if pore_shell else psi_skel


def constraint_energy(F, p) -> ngs.CoefficientFunction:
    """−p (J − 1): Eq. 18 (with p = p_pore − p_fl, Eq. 28, in the reduced form); its p-derivative is the
    volume constraint."""
    return -p * (jacobian(F) - 1)


def mixture_step_energy(F, p, scene: Scene, history=None, wtheta=None) -> ngs.CoefficientFunction:
    """Energy density of one step: Ψ_skel,step(C) + Ψ_fl(J − 1) − p_pore (J − 1).

    The sum of :func:`skeleton_step_energy` and :func:`constraint_energy`; its derivative with respect to
    F is the mixture stress of Eq. 25.
    """
    return skeleton_step_energy(F, scene, history, wtheta) + constraint_energy(F, p)


@dataclass
class FormContext:
    """What a formulation builds its terms from: the scene, the unknowns (trial, test, previous values by
    name), the kinematics of the trial displacement and the step Parameters.

    coords : :mod:`ngcyto.coordinates` — take every gradient and vector field through it (``coords.grad_scalar(q)``,
        ``coords.grad(w)``, ``coords.vector(w)``), never ``ngs.grad`` directly, so that a formulation holds in any
        geometry.
    F : deformation gradient of the trial displacement; F_theta : at θ u + (1 − θ) u^n; J_old : J of u^n.
    history : the frozen Maxwell history H of Eq. 40 (a matrix CF) or ``None``.
    wtheta, dt, dt_tau : Parameters wθ (Eq. 40), Δt and Δt/τ_pe, set every step.
    theta : the θ of the time integrator (½ midpoint, 1 backward Euler).
    network_energy : Ψ_hyp as a function of C for :func:`skeleton_step_energy` (``None``: the scene's energy).
    """

    scene: Scene
    bc: object
    unknowns: object
    coords: object  # the coordinate system (ngcyto.coordinates): gradients and vectors of the mesh fields
    F: ngs.CoefficientFunction
    F_theta: ngs.CoefficientFunction
    J_old: ngs.CoefficientFunction
    history: ngs.CoefficientFunction | None
    wtheta: ngs.Parameter
    dt: ngs.Parameter
    dt_tau: ngs.Parameter
    theta: float
    network_energy: object = None

    @property
    def trial(self):
        return self.unknowns.trial

    @property
    def test(self):
        return self.unknowns.test

    @property
    def old(self):
        return self.unknowns.old


@dataclass
class Terms:
    """A formulation's contribution to the step's form.

    skeleton, constraint : the two ``Variation`` energies every formulation has (the skeleton's step energy
        and −p (J − 1)); the pressure level may add its multiplier to ``constraint``.
    energies : further ``Variation`` energies.
    residuals : residual densities (dissipative terms, projections), summed in this order.
    boundary : a residual density on element boundaries (``None`` if there is none).
    surface : ``(density, regions)`` pairs: residual densities on those boundary regions, integrated with the
        adjacent element's gradients (``ds(skeleton=True)``: weakly imposed conditions such as Nitsche's).

    Why several energies and not one: NGSolve linearizes an energy by evaluating it with second-order dual
    numbers once per pair of the proxy components it depends on, so the costly skeleton energy should see
    only the d² components of ∇u (1.2× cheaper for the energy part, studies/bench_forms.py).
    """

    skeleton: ngs.CoefficientFunction
    constraint: ngs.CoefficientFunction
    energies: list = field(default_factory=list)
    residuals: list = field(default_factory=list)
    boundary: ngs.CoefficientFunction | None = None
    surface: list = field(default_factory=list)


class Formulation:
    """One way of carrying the model's unknowns.

    Class attributes: ``name`` (``Scene.formulation``); ``carries_brinkman`` (the perfusion velocity w can be
    an unknown: then ``self.brinkman`` is a :class:`~ngcyto.formulations.brinkman_flow.BrinkmanFlow` in a
    Brinkman scene and in a Darcy scene with ``darcy_flux = "mixed"`` — ``Scene.has_flux_unknown`` — else
    ``None``); ``volume_change_unknown`` (ΔV_f and p are unknowns);
    ``multiplier_rows`` (where a pressure-level multiplier goes: ``None`` = the energy, else a field's rows);
    ``shifted_fields`` (fields that move with p_pore under a level shift); ``allows_shift`` and
    ``shift_refusal`` (why not).
    """

    name = ""
    carries_brinkman = False  # builds w and its terms (BrinkmanFlow) where Scene.has_flux_unknown
    volume_change_unknown = False
    multiplier_rows: str | None = None
    shifted_fields: tuple[str, ...] = ()
    allows_shift = True
    shift_refusal = ""

    def __init__(self, scene: Scene, bc):
        self.scene, self.bc = scene, bc
        self.brinkman = BrinkmanFlow(scene, bc) if self.carries_brinkman and scene.has_flux_unknown else None

    @property
    def weak_walls(self) -> bool:
        """Brinkman no-slip imposed by Nitsche's method on the spec's walls (scene ``no_slip = "nitsche"``)."""
        return self.brinkman is not None and self.brinkman.weak_walls

    @property
    def failure_hint(self) -> str | None:
        """Advice for a failed step (:class:`~ngcyto.newton.ConvergenceError`), ``None`` for the generic one."""
        return None

    def add_unknowns(self, unknowns, order_u: int, taylor_hood: bool) -> None:
        raise NotImplementedError

    def terms(self, ctx: FormContext) -> Terms:
        raise NotImplementedError

    def stabilized_pressure(self, ctx: FormContext):
        """(∇ of the pressure Eq. 37 acts on, ∇ of its test function) for the P1 stabilization, or ``None``."""
        return None

    def state(self, current: dict, F, J) -> dict:
        """``p_cf``, ``p_fl_cf``, ``volume_change_cf`` of the current state (GridFunction components by name)."""
        raise NotImplementedError

    def set_step(self, dt: float) -> None:
        """Set the formulation's own Parameters for a step (Δt and the scene's τ's are known then); a subclass
        that has its own calls this too."""
        if self.brinkman is not None:
            self.brinkman.set_step(self.scene)

    def retarget(self, scene: Scene) -> None:
        self.scene = scene
