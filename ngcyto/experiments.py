"""Experiments: geometry, boundary conditions, time grid and observables of a test.

An experiment is any object with the four methods of :class:`Experiment`; ``simulate``
runs it.  Three ship with ngcyto:

* :class:`BeadPull` — the paper's stress-relaxation test (Section 4): bead moved at unit
  speed by Δx, then held; observables: forces of Eqs. 42–43, reaction, E_A (Eq. 45).
* :class:`ConfinedCompression` — a 1D consolidation column (Terzaghi): base fixed and
  impermeable, sides on rollers and impermeable, a step load on the drained top;
  observable: the settlement.
* :class:`Indentation` — AFM indentation of a layer on a clamped, impermeable substrate by a flat punch or a
  sphere (axisymmetric); observables: the indentation depth, the indenter force, the contact radius.

A user-defined experiment subclasses :class:`Experiment` (see
``studies/custom_experiment.py``) and is passed as ``simulate(scene, experiment=...)``.
"""
from __future__ import annotations

import math

import numpy as np
import ngsolve as ngs

from geometry import (AXIS, BASE, BEAD, CONTACT, OUTER, RIM, SIDE, SUBSTRATE, SURFACE, SYMMETRY, TOP,
                      axisymmetric_bead_domain, bead_domain, column, indentation_sample)

from .observables import apparent_modulus, bead_force_diagnostics, bead_forces, bead_pressures
from .boundary import BoundarySpec, HeldForce, Prescribed, Traction
from .contact import SphereContact
from .coordinates import COORDINATES
from .loading import MAX_CREEP_TRAVEL
from .settings import EXPERIMENTS as EXPERIMENT_NAMES
from .problem import Problem
from .scene import Scene


def uniform_grid(t_load: float, t_hold: float, dt: float, growth: float = 1.0) -> tuple[np.ndarray, int]:
    """Uniform steps through loading (ending exactly at t_load), then the hold.

    The hold is uniform for ``growth = 1``; otherwise step k of the hold is dt·growth^k, and the
    steps are rescaled slightly so the hold ends exactly at t_load + t_hold.
    """
    if t_load > 0:
        n_load = max(2, math.ceil(t_load / dt - 1e-9))
        t = np.linspace(0.0, t_load, n_load + 1)
        dt = t_load / n_load
    else:
        n_load, t = 0, np.zeros(1)
    if t_hold > 0:
        if growth == 1.0:
            n_hold = max(1, math.ceil(t_hold / dt - 1e-9))
            hold = np.linspace(0.0, t_hold, n_hold + 1)[1:]
        else:
            # smallest n with dt (g^n − 1)/(g − 1) ≥ t_hold, then scale the geometric steps onto t_hold
            n_hold = max(1, math.ceil(math.log1p(t_hold / dt * (growth - 1)) / math.log(growth) - 1e-9))
            steps = dt * growth ** np.arange(n_hold)
            hold = np.cumsum(steps * (t_hold / steps.sum()))
            hold[-1] = t_hold
        t = np.concatenate([t, t_load + hold])
    return t, n_load


def segment_grid(marks, dt: float, loading_end: float) -> tuple[np.ndarray, int]:
    """Uniform steps of at most ``dt`` between consecutive ``marks`` (sorted times from 0), each mark a grid time;
    returns the times and the index of ``loading_end``."""
    t = [0.0]
    for a, b in zip(marks[:-1], marks[1:]):
        if b - a <= 1e-12 * max(1.0, b):
            continue
        n = max(1, math.ceil((b - a) / dt - 1e-9))
        t.extend(np.linspace(a, b, n + 1)[1:].tolist())
    grid = np.asarray(t)
    return grid, int(np.argmin(np.abs(grid - loading_end)))


class Experiment:
    """Base class: override ``mesh``, ``boundary_spec`` and ``observe``; the rest has defaults."""

    name = "experiment"

    def mesh(self, scene: Scene) -> ngs.Mesh:
        raise NotImplementedError

    def boundary_spec(self, scene: Scene) -> BoundarySpec:
        raise NotImplementedError

    def time_grid(self, scene: Scene) -> tuple[np.ndarray, int]:
        """Times (starting at 0) and the index of the end of loading: the ramp-and-hold's loading and hold grid
        (:func:`uniform_grid`), or for a protocol with more kinks or a largest step (cycles, oscillation) uniform
        steps of at most Δt and its ``max_step`` between its must-hit times."""
        path = scene.bead_path
        dt = scene.time_step(scene.h_bead)
        if path.max_step is None and tuple(path.kinks) == (path.loading_end,):
            return uniform_grid(path.loading_end, path.duration - path.loading_end, dt, scene.hold_dt_growth)
        return segment_grid(sorted({0.0, path.loading_end, *path.must_hit, path.duration}),
                            min(dt, path.max_step or dt), path.loading_end)

    #: the observables the adaptive step size judges (docs/user-guide.md "Time steps"); None: every scalar that
    #: :meth:`observe` returns (the default of an experiment that declares nothing)
    controlled: tuple[str, ...] | None = None

    def controlled_for(self, scene: Scene) -> tuple[str, ...] | None:
        """The observables the adaptive step size judges for ``scene`` (default: :attr:`controlled`)."""
        return self.controlled

    def judges_loading(self, scene: Scene) -> bool:
        """Whether the adaptive steps judge the loading phase (default True); False: its observables are only
        piecewise smooth there, and it takes uniform steps of t_load / loading_steps_min (:mod:`ngcyto.stepping`)."""
        return True

    def observe(self, problem: Problem, scene: Scene, t: float) -> dict[str, float]:
        """Scalar observables of the current state (each becomes a time series)."""
        return {}

    def diagnose(self, problem: Problem, scene: Scene, t: float) -> dict[str, float]:
        """Comparison-only observables, computed only when asked for (``simulate(diagnostics=True)``, ``ngcyto run
        --diagnostics``): they never steer the step size and cost nothing otherwise."""
        return {}

    def summarize(self, series: dict[str, np.ndarray], loading_end: int, scene: Scene) -> dict:
        """Derived scalars (e.g. the apparent modulus)."""
        return {}


class BeadPull(Experiment):
    name = "bead-pull"
    controlled = ("force",)  # what the scene reports and E_A is taken from

    def controlled_for(self, scene):
        # under a held force the force is given: what the run computes, and the step size judges, is the path
        return ("bead_displacement",) if scene.bead_path.force_driven else self.controlled

    def mesh(self, scene):
        if scene.geometry == "axisymmetric":
            return axisymmetric_bead_domain(scene.domain_size, scene.h_bead, scene.h_far, scene.outer_shape,
                                            order=scene.displacement_order, layer_refinement=scene.layer_refinement,
                                            wall_layers=scene.wall_layer_thicknesses)
        return bead_domain(scene.domain_size, scene.h_bead, scene.h_far, scene.symmetric, order=scene.displacement_order,
                           layer_refinement=scene.layer_refinement, wall_layers=scene.wall_layer_thicknesses)

    def boundary_spec(self, scene):
        """Bead: u = Δx(t) e_pull (or, under a held force, u = X e_pull with X solved for: ngcyto.force_control);
        outer: clamped or traction-free; the symmetry line (planar) or the axis (axisymmetric): the normal
        component 0, no flux.  Brinkman's w: no-slip on the bead and the outer wall."""
        outer = f"|{OUTER}" if scene.outer_boundary == "clamped" else ""
        walls = f"{BEAD}|{OUTER}"
        if scene.geometry == "axisymmetric":  # pulled along z (component 1); u_r = w_r = 0 on the axis
            pull, line = 1, f"|{AXIS}"
        else:  # pulled along x; u_y = w_y = 0 on the symmetry line
            pull, line = 0, f"|{SYMMETRY}" if scene.symmetric else ""
        along, across = BEAD + outer, BEAD + outer + line
        path = scene.bead_path  # the loading protocol: its position (or force) is what the bead is given
        held = None
        if path.force_driven:  # the total force on the bead, in the normalization of result.force
            held = HeldForce(pull, BEAD, path.force, COORDINATES[scene.geometry].force_scale(scene.symmetric))
        return BoundarySpec(
            displacement_dirichlet=(along, across) if pull == 0 else (across, along),
            prescribed=[] if held else [Prescribed(pull, BEAD, path.position)], held_force=held,
            velocity_dirichlet=(walls, walls + line) if pull == 0 else (walls + line, walls), no_slip=walls,
            # with the whole boundary clamped and no flux, the pressure level is free (docs/model.md, note 13)
            mean_zero_pressure=scene.outer_boundary == "clamped",
        )

    def observe(self, problem, scene, t):
        if scene.bead_path.force_driven:
            x = problem.held_displacement()
            if not abs(x) <= MAX_CREEP_TRAVEL:  # (NaN included) past the travel the mesh around the bead is built for
                field = "creep_force" if scene.loading == "creep" else "force_trace"
                raise ValueError(f"{field}: the bead travelled {x:.3f} a by t = {t:.4g} under loading="
                                 f"{scene.loading!r}; allowed: a force that keeps the travel within "
                                 f"{MAX_CREEP_TRAVEL:g} bead diameter — lower the force or the hold")
            out = {"bead_displacement": x}
        else:
            out = {"bead_displacement": scene.bead_path.position(t)}
        out.update(bead_forces(problem, BEAD, scene.symmetric))  # the axisymmetric force scale ignores it
        if scene.resolved_bead_force == "total":  # the paper's split stays in force_skeleton / force_pore
            out["force_split"], out["force"] = out["force"], out["force_reaction"]
        return out

    def diagnose(self, problem, scene, t):
        """The boundary-integral forces and the bead pressures (the regime signatures' pressure ratios)."""
        out = bead_force_diagnostics(problem, BEAD, scene.symmetric)
        out.update(bead_pressures(problem, BEAD))
        return out

    def summarize(self, series, loading_end, scene):
        """E_A (Eq. 45) over the loading phase, and what the protocol derives from the force it drove (per-cycle
        energies and peaks, an oscillation's dynamic stiffness: :mod:`ngcyto.loading`)."""
        out = {"apparent_modulus": apparent_modulus(series["bead_displacement"], series["force"], loading_end)}
        out.update(scene.bead_path.summarize(series["time"], series["bead_displacement"], series["force"]))
        return out


class ConfinedCompression(Experiment):
    """1D consolidation: the drained top (p_pore = 0) carries the step traction −load·e_y."""

    name = "confined-compression"
    controlled = ("settlement",)

    def mesh(self, scene):
        return column(scene.column_height, h=scene.h_bead, order=scene.displacement_order)

    def boundary_spec(self, scene):
        load = scene.load
        return BoundarySpec(displacement_dirichlet=(f"{BASE}|{SIDE}", BASE), pressure_dirichlet=TOP,
                            velocity_dirichlet=(f"{BASE}|{SIDE}", f"{BASE}|{SIDE}"), no_slip=f"{BASE}|{SIDE}",
                            tractions=[Traction(TOP, lambda t: load if t > 0 else 0.0, (0.0, -1.0))])

    def observe(self, problem, scene, t):
        mesh, weighted = problem.mesh, problem.coords.weighted
        top = mesh.Boundaries(TOP)
        width = ngs.Integrate(weighted(ngs.CF(1.0)), mesh, ngs.BND, definedon=top)
        uy_top = ngs.Integrate(weighted(problem.u_cf[1]), mesh, ngs.BND, definedon=top) / width
        return {"settlement": -uy_top}


class Indentation(Experiment):
    """An indenter pressed into a layer along its axis, held, released (docs/user-guide.md "Indentation").

    The layer (``sample_thickness`` × ``sample_radius``, meridian section) sits on a clamped, impermeable
    substrate; its top and rim are free and drain (p_pore = 0).  ``indenter = "flat"``: a rigid punch of radius
    ``indenter_radius`` whose face prescribes u_z = −δ(t) (and u_r = 0 when ``indenter_contact = "bonded"``) and
    is impermeable.  ``"sphere"``: a rigid sphere of that radius in frictionless unilateral contact
    (:class:`ngcyto.contact.SphereContact`, κ = contact_penalty · c / h_bead), impermeable where it touches.
    δ(t) is the protocol's path (ramp-and-hold to ``indentation_depth``, a trace, cycles, an oscillation) or,
    for a flat punch under a held force (creep), solved for.

    ``force`` is the force on the indenter (compressive positive) in the bead's normalization — the total force
    divided by π a² c, a the unit of length — so that SI scales convert it as they convert a bead force.
    """

    name = "indentation"
    controlled = ("force",)

    def controlled_for(self, scene):
        return ("indentation_depth",) if scene.bead_path.force_driven else self.controlled

    def judges_loading(self, scene):
        return scene.indenter != "sphere"  # a node touching the sphere is a kink in the force

    @staticmethod
    def deepest(scene) -> float:
        """The largest depth of the protocol's path (the times it must hit include its turns and its end)."""
        path = scene.bead_path
        return max(path.position(t) for t in (*path.must_hit, path.loading_end))

    def mesh(self, scene):
        """The layer, fine (h_bead) over the top out to twice the contact radius: the punch's, or for a sphere
        Hertz's sqrt(R h) at the deepest point of the path (a held force has no path: the punch's radius then)."""
        if scene.indenter == "flat":
            contact = scene.indenter_radius
        else:
            contact = min(scene.indenter_radius, math.sqrt(scene.indenter_radius * self.deepest(scene)))
        return indentation_sample(scene.sample_radius, scene.sample_thickness, contact, scene.h_bead,
                                  scene.h_far, punch=scene.indenter == "flat", order=scene.displacement_order)

    @staticmethod
    def contact(scene) -> SphereContact:
        """The sphere's contact: the penalty and the drainage coefficient per length, on the contact's element size."""
        kappa = scene.contact_penalty / scene.h_bead
        # sealed to drained over a hundredth of the deepest indentation (a ring far narrower than an element)
        return SphereContact(SURFACE, scene.indenter_radius, scene.bead_path.position, kappa,
                             drainage=kappa if scene.has_fluid_flow else 0.0,
                             drainage_gap=1e-2 * Indentation.deepest(scene))

    def boundary_spec(self, scene):
        path = scene.bead_path
        if scene.indenter == "sphere":
            return BoundarySpec(displacement_dirichlet=(f"{AXIS}|{SUBSTRATE}", SUBSTRATE), pressure_dirichlet=RIM,
                                contacts=[self.contact(scene)])
        radial = f"{AXIS}|{SUBSTRATE}" + (f"|{CONTACT}" if scene.indenter_contact == "bonded" else "")
        held, prescribed = None, []
        scale = COORDINATES[scene.geometry].force_scale(False)
        if path.force_driven:  # the punch's force held: its depth solved for (pushing down is a negative reaction)
            held = HeldForce(1, CONTACT, lambda t: -path.force(t), scale)
        else:
            prescribed = [Prescribed(1, CONTACT, lambda t: -path.position(t))]
        return BoundarySpec(displacement_dirichlet=(radial, f"{SUBSTRATE}|{CONTACT}"), prescribed=prescribed,
                            held_force=held, pressure_dirichlet=f"{SURFACE}|{RIM}")

    def observe(self, problem, scene, t):
        if scene.indenter == "sphere":
            contact = problem.bc.contacts[0]
            mesh, coords, u = problem.mesh, problem.coords, problem.u_cf
            top = mesh.Boundaries(SURFACE)
            order = 2 * problem.order_u + 6
            force = problem.contact_force(0) * coords.force_scale(False)
            # the contact is the disc [0, r_c] of the reference surface; its current radius r_c + u_r(r_c) is the
            # integral of ∂(r + u_r)/∂r = F_rr over the touching part
            stretch = ngs.BoundaryFromVolumeCF(problem.F_cf[0, 0])
            radius = float(ngs.Integrate(contact.in_contact(u) * stretch, mesh, ngs.BND, definedon=top, order=order))
            depth = scene.bead_path.position(t)
        else:
            scale = problem.coords.force_scale(False)
            if scene.bead_path.force_driven:
                depth = -problem.held_displacement()
                if not abs(depth) < scene.sample_thickness / 2:
                    raise ValueError(f"creep_force: the punch went {depth:.3g} a deep by t = {t:.4g}; allowed: a force "
                                     f"that keeps the depth within half the layer ({scene.sample_thickness / 2:g})")
            else:
                depth = scene.bead_path.position(t)
            force = -scale * problem.reaction(1, CONTACT)
            radius = scene.indenter_radius
        return {"indentation_depth": depth, "force": force, "contact_radius": radius}

    def summarize(self, series, loading_end, scene):
        """The flat punch's loading stiffness dF/dδ (Eq. 45's slope; ``apparent_modulus``) and what the protocol
        derives from the force (:mod:`ngcyto.loading`); a sphere's force is not linear in δ, so it has none."""
        out = {}
        if scene.indenter == "flat":
            out["apparent_modulus"] = apparent_modulus(series["indentation_depth"], series["force"], loading_end)
        out.update(scene.bead_path.summarize(series["time"], series["indentation_depth"], series["force"]))
        return out


_IMPLEMENTED = {e.name: e for e in (BeadPull(), ConfinedCompression(), Indentation())}
#: name → experiment; the names are those a scene accepts (``ngcyto.settings.EXPERIMENTS``, the one list of them)
EXPERIMENTS = {name: _IMPLEMENTED[name] for name in EXPERIMENT_NAMES}
