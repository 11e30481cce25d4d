"""Run an experiment in time: uniform steps, Newton with step halving, observables per step."""
from __future__ import annotations

import os
import time as _time

import numpy as np
import ngsolve as ngs

from .experiments import EXPERIMENTS, Experiment
from .problem import Problem
from .result import Result
from .scene import Scene


def simulate(scene: Scene | None = None, *, experiment: Experiment | None = None, progress: bool = False,
             compile: str = "none", mesh: ngs.Mesh | None = None, vtk_dir: str | None = None,
             linear_solver: str = "umfpack", callback=None, problem: Problem | None = None) -> Result:
    """Run ``scene`` (its ``experiment`` field, or a user ``experiment``) and return a :class:`Result`.

    progress : show a tqdm bar over time steps.
    compile : ``"none"``, ``"fast"`` (NGSolve Compile) or ``"real"`` (C++ compilation; needs ngscxx on PATH).
    mesh : reuse a mesh (must match the experiment's geometry).
    vtk_dir : write p, p_fl, p_pore, u, J, φ at ``scene.output_times`` there (and a failed state).
    callback : ``callback(problem, t)`` after every converged step (sampling fields, custom output).
    problem : reuse a built :class:`Problem` (same :func:`~ngcyto.problem.structure_key`); its mesh,
        forms and compiled code are kept and only the runtime fields (τ's, steps, Newton) change.
    """
    scene = scene or Scene()
    experiment = experiment or EXPERIMENTS[scene.experiment]
    wall0 = _time.perf_counter()
    if problem is not None:
        problem.retarget(scene)
        mesh = problem.mesh
    mesh = mesh or experiment.mesh(scene)
    times, n_load = experiment.time_grid(scene)
    rec: dict[str, list[float]] = {}
    with ngs.TaskManager():
        if problem is None:
            problem = Problem(scene, mesh, experiment.boundary_spec(scene), compile=compile,
                              linear_solver=linear_solver)
        problem.initialize()

        def record(t: float, its: int) -> dict[str, float]:
            obs = experiment.observe(problem, scene, t)
            obs["newton_iterations"] = its
            for k, v in obs.items():
                rec.setdefault(k, []).append(v)
            return obs

        record(0.0, 0)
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
            obs = record(float(t1), problem.stats["newton_iterations"] - before)
            jmin = min(jmin, problem.min_jacobian())
            if callback is not None:
                callback(problem, float(t1))
            while pending and pending[0] <= t1 + 0.5 * (t1 - t0):
                if vtk_dir is not None:
                    vtk_files.append(write_fields(problem, vtk_dir, float(t1)))
                pending.pop(0)
            if bar is not None:
                bar.update(1)
                if "force" in obs:
                    bar.set_postfix(t=f"{t1:.3g}", F=f"{obs['force']:.4g}")
        if bar is not None:
            bar.close()
    series = {"time": np.asarray(times, float)}
    series.update({k: np.asarray(v) for k, v in rec.items()})
    summary = experiment.summarize(series, n_load, scene)
    stats = dict(problem.stats, ndof=problem.ndof, nsteps=len(times) - 1, wall_time=_time.perf_counter() - wall0,
                 dt=float(times[1] - times[0]) if len(times) > 1 else 0.0, nelements=mesh.ne, min_jacobian=jmin)
    return Result(scene=scene, series=series, loading_end=n_load, apparent_modulus=summary.get("apparent_modulus"),
                  stats=stats, field_files=vtk_files)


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
