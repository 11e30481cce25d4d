"""Experiments: geometry, boundary conditions, time grid and observables of a test.

An experiment is any object with the four methods of :class:`Experiment`; ``simulate``
runs it.  Two ship with ngcyto:

* :class:`BeadPull` — the paper's stress-relaxation test (Section 4): bead moved at unit
  speed by Δx, then held; observables: forces of Eqs. 42–43, reaction, E_A (Eq. 45).
* :class:`ConfinedCompression` — a 1D consolidation column (Terzaghi): base fixed and
  impermeable, sides on rollers and impermeable, a step load on the drained top;
  observable: the settlement.

A user-defined experiment subclasses :class:`Experiment` (see
``studies/custom_experiment.py``) and is passed as ``simulate(scene, experiment=...)``.
"""
from __future__ import annotations

import math

import numpy as np
import ngsolve as ngs

from geometry import AXIS, BASE, BEAD, OUTER, SIDE, SYMMETRY, TOP, axisymmetric_bead_domain, bead_domain, column

from .observables import apparent_modulus, bead_force_diagnostics, bead_forces, bead_pressures
from .boundary import BoundarySpec, HeldForce, Prescribed, Traction
from .coordinates import COORDINATES
from .loading import MAX_CREEP_TRAVEL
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


EXPERIMENTS = {e.name: e for e in (BeadPull(), ConfinedCompression())}
