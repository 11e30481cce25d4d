"""Run an experiment in time: fixed or adaptive steps, Newton with step halving, observables per step."""
from __future__ import annotations

import math
import os
import time as _time

import numpy as np
import ngsolve as ngs

from .ellipticity import EllipticityCheck
from .experiments import EXPERIMENTS, Experiment
from .filaments import checks_ellipticity
from .problem import Problem
from .result import Result
from .scene import Scene
from .settings import field_names


def simulate(scene: Scene | None = None, *, experiment: Experiment | None = None, progress: bool = False,
             compile: str | None = None, mesh: ngs.Mesh | None = None, vtk_dir: str | None = None,
             linear_solver: str | None = None, callback=None, problem: Problem | None = None,
             jacobian_reuse: bool | None = None, threads: int | None = None,
             keep_on_interrupt: bool = False, diagnostics: bool = False) -> Result:
    """Run ``scene`` (its ``experiment`` field, or a user ``experiment``) and return a :class:`Result`.

    progress : show a tqdm bar over time steps.
    compile, linear_solver, jacobian_reuse : shorthand for the scene's solver settings (``scene.solver``; the one
        place they live): ``simulate(scene, compile="fast")`` runs ``scene.replace(compile="fast")``.
    mesh : reuse a mesh (must match the experiment's geometry).
    vtk_dir : write p, p_fl, p_pore, u, J, φ at ``scene.output_times`` there (and a failed state).
    callback : ``callback(problem, t)`` after every converged step (sampling fields, custom output).
    problem : reuse a built :class:`Problem` (same :func:`~ngcyto.problem.structure_key`); its mesh,
        forms and compiled code are kept and only the runtime fields (τ's, steps, Newton) change.
    diagnostics : also record the experiment's comparison-only observables (:meth:`Experiment.diagnose`: for the
        bead pull the boundary-integral forces ``force_integral``, ``force_skeleton_integral``, ``force_traction``
        and the mean bead pressures the regime signatures use); they cost a stress projection per step and never
        steer the step size.
    keep_on_interrupt : on Ctrl-C (``KeyboardInterrupt``) return the steps finished so far, with
        ``result.interrupted`` true, instead of raising (``ngcyto run`` does; a sweep worker must not).
    threads : NGSolve threads for this run (``TaskManager``; parallel assembly and residuals); ``None``
        keeps NGSolve's setting (``ngsolve.SetNumThreads``, 1 unless changed).  OpenBLAS (and MKL, when
        PARDISO is used) is held to one thread during the run either way: its pool spins between calls
        and takes the cores the TaskManager needs — 2 NGSolve threads ran the default scene in 15.8 s
        with it, 3.6 s without (docs/performance.md "Cost of a Newton iteration").
    """
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise ValueError(f"threads={threads!r}: expected a positive integer (or None for NGSolve's setting)")
    from threadpoolctl import threadpool_limits

    from .solvers import resolve_linear_solver

    scene = scene or Scene()
    given = {k: v for k, v in (("compile", compile), ("linear_solver", linear_solver),
                               ("jacobian_reuse", jacobian_reuse)) if v is not None}
    if problem is not None:  # the built problem's structural solver settings, unless asked otherwise
        built = field_names(execution=True, runtime=False)  # compile, linear_solver, pressure_level
        given = {**{k: getattr(problem.scene, k) for k in built}, **given}
    if given:
        scene = scene.replace(**given)
    # resolved before the BLAS limit is entered: the PARDISO probe is what loads MKL, and threadpoolctl
    # limits only the libraries loaded when its context opens
    resolve_linear_solver(scene.linear_solver)
    saved = ngs.GetNumThreads()
    if threads is not None:
        ngs.SetNumThreads(threads)
    try:
        with threadpool_limits(1):  # every BLAS pool (OpenBLAS, MKL) and an OpenMP runtime if one is loaded
            return _simulate(scene, experiment, progress, mesh, vtk_dir, callback, problem, keep_on_interrupt,
                             diagnostics)
    finally:
        if threads is not None:
            ngs.SetNumThreads(saved)


def _simulate(scene, experiment, progress, mesh, vtk_dir, callback, problem, keep_on_interrupt,
              diagnostics=False) -> Result:
    experiment = experiment or EXPERIMENTS[scene.experiment]
    wall0 = _time.perf_counter()
    if problem is not None:  # the protocol's time functions are the new scene's (its loading fields are runtime)
        problem.retarget(scene, experiment.boundary_spec(scene))
        mesh = problem.mesh
    mesh = mesh or experiment.mesh(scene)
    adaptive = scene.dt == "adaptive"
    if adaptive:
        from .stepping import AdaptiveSteps

        t_load = scene.loading_time
        stepper = AdaptiveSteps(scene, t_load, scene.total_time, experiment.controlled_for(scene),
                                judge_loading=experiment.judges_loading(scene))
        total_time = scene.total_time
    else:
        grid, n_load = experiment.time_grid(scene)
        total_time = float(grid[-1])
    rec: dict[str, list[float]] = {}
    times = [0.0]
    with ngs.TaskManager():
        if problem is None:
            problem = Problem(scene, mesh, experiment.boundary_spec(scene))
        problem.initialize()

        spent = dict(observe_time=0.0, diagnostics_time=0.0)  # the step's observables and the optional diagnostics

        def observe(t: float, its: int) -> dict[str, float]:
            t_start = _time.perf_counter()
            obs = experiment.observe(problem, scene, t)
            obs["newton_iterations"] = its
            spent["observe_time"] += _time.perf_counter() - t_start
            return obs

        def diagnose(obs: dict[str, float], t: float) -> dict[str, float]:
            # after the step is accepted: a diagnostic never steers the step size, and a rejected step costs none
            if diagnostics:
                t_start = _time.perf_counter()
                obs.update(experiment.diagnose(problem, scene, t))
                spent["diagnostics_time"] += _time.perf_counter() - t_start
            return obs

        # the acoustic tensor's check (ngcyto.ellipticity), of an accepted state only: it never steers the step
        ellipticity = EllipticityCheck(problem) if checks_ellipticity(scene) else None

        def record(obs: dict[str, float], t: float) -> None:
            if ellipticity is not None:
                t_start = _time.perf_counter()
                obs.update(ellipticity.monitor(t))
                spent["ellipticity_time"] = spent.get("ellipticity_time", 0.0) + _time.perf_counter() - t_start
            if problem.damage is not None:  # filament breakage (ngcyto.damage): the state after the step
                obs.update(problem.damage.measures())
            for k, v in obs.items():
                rec.setdefault(k, []).append(v)

        obs0 = observe(0.0, 0)
        record(diagnose(dict(obs0), 0.0), 0.0)
        if adaptive:
            stepper.start(0.0, obs0)
        fields_out = FieldSeries(problem, vtk_dir) if vtk_dir is not None and scene.output_times else None
        pending = sorted(scene.output_times)
        jmin = 1.0
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=round(total_time, 12), desc="simulated time", unit="t",
                       bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} [{elapsed}<{remaining}{postfix}]")
        t0 = 0.0
        k = 0
        interrupted = False
        try:
            while not stepper.finished(t0) if adaptive else k < len(grid) - 1:
                t1 = stepper.propose(t0) if adaptive else float(grid[k + 1])
                before = problem.stats["newton_iterations"]
                if adaptive:
                    cp = problem.checkpoint()
                problem.advance(float(t0), float(t1), failure_dir=vtk_dir)
                obs = observe(float(t1), problem.stats["newton_iterations"] - before)
                if adaptive and not stepper.judge(t0, t1, obs):
                    problem.rollback(cp)
                    continue
                record(diagnose(obs, float(t1)), float(t1))
                times.append(float(t1))
                jmin = min(jmin, problem.min_jacobian())
                if callback is not None:
                    callback(problem, float(t1))
                while pending and pending[0] <= t1 + 0.5 * (t1 - t0):
                    if fields_out is not None:
                        fields_out.write(float(t1))
                    pending.pop(0)
                if bar is not None:
                    bar.update(t1 - t0)
                    if "force" in obs:
                        bar.set_postfix(t=f"{t1:.3g}", F=f"{obs['force']:.4g}")
                t0 = t1
                k += 1
        except KeyboardInterrupt:  # the steps recorded so far are complete; the one in progress is dropped
            if not keep_on_interrupt:
                raise
            interrupted = True
            for values in rec.values():  # a step interrupted while being recorded is dropped whole
                del values[len(times):]
        if bar is not None:
            bar.close()
    times_arr = np.asarray(times, float)
    if adaptive:
        n_load = int(np.argmin(np.abs(times_arr - scene.loading_time))) if scene.loading_time > 0 else 0
    series = {"time": times_arr}
    series.update({k: np.asarray(v) for k, v in rec.items()})
    # an interrupted run may stop before the loading ends: no E_A then
    loaded = times_arr[-1] >= scene.loading_time * (1 - 1e-9) if adaptive else n_load < len(times)
    summary = experiment.summarize(series, n_load, scene) if loaded and len(times) > 1 else {}
    steps = np.diff(times_arr)
    stats = dict(problem.stats, **spent, ndof=problem.ndof, nsteps=len(times) - 1, wall_time=_time.perf_counter() - wall0,
                 dt=float(steps[0]) if steps.size else 0.0, dt_min=float(steps.min()) if steps.size else 0.0,
                 dt_max=float(steps.max()) if steps.size else 0.0, nelements=mesh.ne, min_jacobian=jmin)
    if adaptive:
        stats["rejected_steps"] = stepper.rejected
    if interrupted:
        stats["interrupted"] = True
    if ellipticity is not None:
        stats["non_elliptic_max"] = float(series["non_elliptic_fraction"].max())
        stats["non_elliptic_volume_max"] = float(series["non_elliptic_volume"].max())
    protocol_summary = {k: v for k, v in summary.items() if k != "apparent_modulus"}
    if "dynamic_stiffness_storage" in protocol_summary:
        protocol_summary.update(oscillation_moduli(scene, protocol_summary))
    if "creep_force" in protocol_summary:  # the calibration turns the creep displacement into a compliance
        protocol_summary["calibration"] = elastic_calibration(scene)
    return Result(scene=scene, series=series, loading_end=min(n_load, len(times) - 1), apparent_modulus=summary.get("apparent_modulus"),
                  stats=stats, field_files=fields_out.files if fields_out is not None else [],
                  protocol_summary=protocol_summary)


#: per process: the elastic calibration E_A/G of a mesh (its scene's fields that shape the mesh and the elastic
#: problem) → value, so that a frequency sweep computes it once
_CALIBRATIONS: dict[str, float] = {}
#: the elastic calibration pull's travel (small: the linear limit) and steps
CALIBRATION_TRAVEL = 1e-3


def elastic_calibration(scene) -> float:
    """E_A / G of an elastic, impermeable small-travel pull on ``scene``'s mesh and discretization: the geometry's
    force per unit displacement and unit shear modulus (Stokes–Kelvin's 3 for a sphere in an infinite medium, here
    with the container and the mesh; a flat punch's 8 a_c/π, Sneddon's incompressible stiffness, for indentation).  One Maxwell branch θ = 1, τ = ∞ (the maxwell arrangement), τ_pe = ∞, a ramp
    of CALIBRATION_TRAVEL in 10 steps; G from the energies (:func:`ngcyto.moduli.small_strain_moduli`)."""
    from .jsonio import dumps
    from .moduli import small_strain_moduli
    from .settings import FIELDS

    indentation = scene.experiment == "indentation"
    travel = "indentation_depth" if indentation else "displacement"
    defaults = {k: FIELDS[k][1].default for k in ("amplitude", "cycles", "frequency", "periods", "hold_time",
                                                   travel, "maxwell_branches", "relaxation",
                                                   "power_law_exponent", "creep_force", "creep_ramp", "force_trace")}
    # the force the protocol reports (a creep's is the total force, whatever the geometry's default; an indenter's
    # is its total force already)
    if not indentation:
        defaults["bead_force"] = scene.resolved_bead_force
    reference = scene.replace(**defaults).replace(
        loading="ramp-hold", **{travel: CALIBRATION_TRAVEL}, hold_time=0.0, dt=CALIBRATION_TRAVEL / 10,
        tau_ve=math.inf, theta_ve=1.0, viscoelastic_arrangement="maxwell", tau_pe=math.inf, tau_vis=None,
        output_times=(), hold_dt_growth=1.0)
    key = dumps(reference.identity())
    if key not in _CALIBRATIONS:
        r = simulate(reference)
        _CALIBRATIONS[key] = r.apparent_modulus / small_strain_moduli(reference)["G"]
    return _CALIBRATIONS[key]


def oscillation_moduli(scene, summary: dict) -> dict:
    """G′, G″ (units of c) from an oscillation's dynamic stiffness and the geometry's :func:`elastic_calibration`."""
    k = elastic_calibration(scene)
    return {"calibration": k, "storage_modulus": summary["dynamic_stiffness_storage"] / k,
            "loss_modulus": summary["dynamic_stiffness_loss"] / k}


class FieldSeries:
    """VTK files of p, p_fl, p_pore, u, J and φ, one per output time, with a ParaView collection
    ``fields.pvd`` that carries each file's time (NGSolve's ``VTKOutput`` writes it when one writer is reused:
    ``fields.vtu``, ``fields_step00001.vtu``, …)."""

    def __init__(self, problem: Problem, directory: str):
        os.makedirs(directory, exist_ok=True)
        self.base = os.path.join(directory, "fields")
        self.files: list[str] = []
        self._vtk = ngs.VTKOutput(problem.mesh, coefs=[problem.p_cf, problem.p_fl_cf, problem.p_pore_cf,
                                                       problem.u_cf, problem.J_cf, problem.phi_cf],
                                  names=["p", "p_fl", "p_pore", "u", "J", "phi"], filename=self.base,
                                  subdivision=problem.order_u - 1)

    def write(self, t: float) -> str:
        n = len(self.files)
        self._vtk.Do(time=t)
        name = self.base + (f"_step{n:05d}" if n else "") + ".vtu"
        self.files.append(name)
        return name

    @property
    def collection(self) -> str:
        return self.base + ".pvd"
