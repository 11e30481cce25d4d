"""The bead-pull experiment (paper Section 4): ramp Δx at unit speed, then hold."""
from __future__ import annotations

import math
import os
import time as _time

import numpy as np
import ngsolve as ngs

from geometry import BEAD, OUTER, SYMMETRY, bead_domain

from .observables import apparent_modulus, bead_forces
from .problem import BoundarySpec, Prescribed, Problem
from .result import Result
from .scene import Scene


def bead_mesh(scene: Scene) -> ngs.Mesh:
    order = 2 if scene.discretization == "taylor-hood" else 1
    return bead_domain(scene.domain_size, scene.h_bead, scene.h_far, scene.symmetric, order=order)


def bead_boundary_spec(scene: Scene) -> BoundarySpec:
    """Bead: u = (Δx(t), 0); outer: clamped or traction-free; symmetry line: u_y = 0, no flux."""
    outer = f"|{OUTER}" if scene.outer_boundary == "clamped" else ""
    sym = f"|{SYMMETRY}" if scene.symmetric else ""
    ux = BEAD + outer
    uy = BEAD + outer + sym
    ramp = scene.displacement
    return BoundarySpec(
        displacement_dirichlet=(ux, uy),
        prescribed=[Prescribed(0, BEAD, lambda t: min(t, ramp))],
        # with the whole boundary clamped and no flux, the pressure level is free (MODEL-NOTES 13)
        mean_zero_pressure=scene.outer_boundary == "clamped",
    )


def time_grid(scene: Scene, h_min: float) -> tuple[np.ndarray, int]:
    """Uniform steps through loading (ending exactly at t = Δx) and through the hold."""
    dt = scene.time_step(h_min)
    n_load = max(2, math.ceil(scene.loading_time / dt - 1e-9))
    t_load = np.linspace(0.0, scene.loading_time, n_load + 1)
    if scene.hold_time > 0:
        n_hold = max(1, math.ceil(scene.hold_time / dt - 1e-9))
        t_hold = scene.loading_time + np.linspace(0.0, scene.hold_time, n_hold + 1)[1:]
        t = np.concatenate([t_load, t_hold])
    else:
        t = t_load
    return t, n_load


def simulate(scene: Scene | None = None, *, progress: bool = False, compile: str = "none",
             mesh: ngs.Mesh | None = None, vtk_dir: str | None = None, linear_solver: str = "umfpack") -> Result:
    """Run the bead pull of ``scene`` and return its :class:`Result`.

    progress : show a tqdm bar over time steps.
    compile : ``"none"``, ``"fast"`` (NGSolve Compile) or ``"real"`` (C++ compilation; needs ngscxx on PATH).
    mesh : reuse a mesh (must match the scene's geometry).
    vtk_dir : write p, p_fl, p_pore, u, J, φ at ``scene.output_times`` there.
    """
    scene = scene or Scene()
    wall0 = _time.perf_counter()
    mesh = mesh or bead_mesh(scene)
    h_min = scene.h_bead
    times, n_load = time_grid(scene, h_min)
    with ngs.TaskManager():
        problem = Problem(scene, mesh, bead_boundary_spec(scene), compile=compile, linear_solver=linear_solver)
        problem.initialize()
        rec = {k: [0.0] for k in ("force", "force_skeleton", "force_pore", "force_reaction", "force_traction")}
        newton_its = [0]
        disp = [0.0]
        problem._reaction_vec = np.zeros(problem.ndof)
        vtk_files: list[str] = []
        pending = sorted(scene.output_times)
        jmin = 1.0
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(times) - 1, desc="time steps", unit="step")
        for t0, t1 in zip(times[:-1], times[1:]):
            before = problem.stats["newton_iterations"]
            problem.advance(float(t0), float(t1), failure_dir=vtk_dir)
            f = bead_forces(problem, BEAD, scene.symmetric)
            for k in rec:
                rec[k].append(f[k])
            disp.append(min(float(t1), scene.displacement))
            newton_its.append(problem.stats["newton_iterations"] - before)
            jmin = min(jmin, problem.min_jacobian())
            while pending and pending[0] <= t1 + 0.5 * (t1 - t0):
                if vtk_dir is not None:
                    vtk_files.append(write_fields(problem, vtk_dir, float(t1)))
                pending.pop(0)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(t=f"{t1:.3g}", F=f"{f['force']:.4g}")
        if bar is not None:
            bar.close()
    arrays = {k: np.array(v) for k, v in rec.items()}
    disp = np.array(disp)
    E_A = apparent_modulus(disp, arrays["force"], n_load)
    stats = dict(problem.stats, ndof=problem.ndof, nsteps=len(times) - 1, wall_time=_time.perf_counter() - wall0,
                 dt=float(times[1] - times[0]), nelements=mesh.ne, min_jacobian=jmin)
    return Result(scene=scene, time=times, bead_displacement=disp, newton_iterations=np.array(newton_its),
                  apparent_modulus=E_A, loading_end=n_load, stats=stats, field_files=vtk_files, **arrays)


def write_fields(problem: Problem, directory: str, t: float) -> str:
    """VTK file of p, p_fl, p_pore, u, J and φ at the current state."""
    os.makedirs(directory, exist_ok=True)
    name = os.path.join(directory, f"fields_t{t:.4f}")
    vtk = ngs.VTKOutput(problem.mesh, coefs=[problem.p_cf, problem.p_fl_cf, problem.p_pore_cf, problem.u_cf,
                                             problem.J_cf, problem.phi_cf],
                        names=["p", "p_fl", "p_pore", "u", "J", "phi"], filename=name,
                        subdivision=problem.order_u - 1)
    vtk.Do()
    return name + ".vtu"
