"""Command line: ``ngcyto run``, ``ngcyto sweep``, ``ngcyto plot``, ``ngcyto fit``."""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from .extras import MissingExtra
from .settings import BATCH_COMPILE_MODES, COMPILE_MODES, GEOMETRIES, INDENTERS, LINEAR_SOLVERS
from .scene import Scene
from .version import __version__


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {v}")
    return v


class UsageError(Exception):
    """A user's mistake found by the CLI: printed as one line, exit status 2."""


def _output_directory(path: str, option: str = "--out", create: bool = True) -> Path:
    """``path`` as an output directory (created unless ``create`` is false); refused before any work if it
    cannot be one."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{option} {path}: exists and is not a directory; give a directory name")
    parent = out
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():  # "afile/sub": the file in the way, not a permission
        raise UsageError(f"{option} {path}: {parent} is a file, not a directory; give a directory name")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"{option} {path}: cannot write into {parent} (permission denied)")
    try:
        if create:
            out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot create it ({exc.strerror})") from None
    return out


def _run(args: argparse.Namespace) -> int:
    from .plotting import plot_forces
    from .problem import ConvergenceError
    from .scene import builtin_scenes, load_scene
    from .simulate import simulate
    from .stepping import StepSizeError

    try:
        scene = load_scene(args.scene) if args.scene else Scene()
    except (ValueError, OSError) as exc:
        print(f"ngcyto: invalid scene: {exc}", file=sys.stderr)
        return 2
    out = _output_directory(args.out)
    try:
        compile_mode = args.compile or (scene.compile if scene.compile != "none" else "fast")
        result = simulate(scene, progress=not args.quiet, compile=compile_mode, vtk_dir=str(out / "fields"),
                          threads=args.threads, linear_solver=args.linear_solver, keep_on_interrupt=True,
                          diagnostics=args.diagnostics)
    except (ConvergenceError, StepSizeError) as exc:
        print(f"ngcyto: {exc}", file=sys.stderr)
        return 3
    result.save(out)
    st = result.stats
    if result.interrupted:
        print(f"interrupted    : stopped at t* = {result.time[-1]:.4g} of "
              f"{scene.total_time:.4g}; the {st['nsteps']} finished steps are saved")
    name = args.scene if args.scene in builtin_scenes() else args.scene or "default (regime V)"
    relax = f"tau_ve={scene.tau_ve:g}" if not scene.maxwell_branches and scene.relaxation == "exponential" \
        else f"{len(scene.viscoelasticity.branches)} Maxwell branches"
    print(f"scene          : {name}  experiment={scene.experiment} {relax} tau_pe={scene.tau_pe:g}")
    if scene.maxwell_branches or scene.relaxation != "exponential":
        print(f"relaxation     : {scene.viscoelasticity.describe()}")
    if scene.experiment == "indentation":
        what = "flat punch" if scene.indenter == "flat" else "sphere"
        print(f"indentation    : {what} of radius {scene.indenter_radius:g} a on a layer {scene.sample_thickness:g} a "
              f"thick, {scene.sample_radius:g} a wide; force = total force on the indenter (compressive positive)")
    else:
        network = f"{len(scene.filament_families)} filament families" if scene.filament_families else \
            f"{scene.resolved_network} network"
        print(f"geometry       : {scene.geometry}, {network}, force = "
              f"{'total force on the bead' if scene.resolved_bead_force == 'total' else 'F_sk + F_pore (Eqs. 42-43)'}")
    if "non_elliptic_max" in st:  # the acoustic tensor's check ran (ellipticity_check)
        print(f"ellipticity    : lost at {100 * st['non_elliptic_max']:.3g} % of the points at most, a region of "
              f"{st['non_elliptic_volume_max']:.3g} a^{3 if scene.geometry == 'axisymmetric' else 2} (series "
              "non_elliptic_fraction, non_elliptic_volume; docs/model.md \"Filament families\")")
    form = scene.resolved_formulation + (" (auto)" if scene.formulation == "auto" else "")
    print(f"discretization : {scene.discretization}, {form} formulation, {st['nelements']} elements, {st['ndof']} DOFs")
    if scene.preset_note:
        print(f"preset         : {scene.preset_note}")
    print(f"steps          : {st['nsteps']} (dt={st['dt']:.3g}), Newton iterations {st['newton_iterations']} "
          f"(+ {st.get('chord_iterations', 0)} with a reused Jacobian), step halvings {st['step_halvings']}")
    physical = scene.physical()
    if not physical:  # a nondimensional scene: say what its numbers are in
        print("units          : nondimensional — lengths on the bead diameter a, time on a/V, stresses on c, forces "
              "on pi a^2 c (give bead_diameter, speed and stiffness, or a [physical] table, for SI)")
    if physical:
        times = ", ".join(f"{k} = {v:.4g} s" for k, v in physical.items() if k.startswith("t_ve"))
        print(f"physical       : a = {physical['bead_diameter'] * 1e6:.4g} um, V = {physical['speed'] * 1e6:.4g} um/s, "
              f"c = {physical['stiffness']:.4g} Pa, {times}, k = {physical['k'] * 1e12:.4g} "
              f"um^2/(Pa s), D_p = {physical['D_p'] * 1e12:.4g} um^2/s")
    if "force" in result.series:
        plot_forces(result, out / "forces.png")
        pN = physical.get("force_unit", 0.0) * 1e12

        def force(v: float) -> str:
            return f"{v:.6g}" + (f" = {v * pN:.4g} pN" if pN else "")

        if result.apparent_modulus is not None and scene.experiment == "indentation":
            k = result.apparent_modulus  # the loading slope dF/dh, force on pi a^2 c per a
            print(f"dF/dh loading  : {k:.6g}" + (f" = {k * physical['force_unit'] / physical['bead_diameter']:.4g} N/m"
                                                 if physical else ""))
        elif result.apparent_modulus is not None:
            E = result.apparent_modulus
            print(f"E_A (Eq. 45)   : {E:.6g}" + (f" = {E * physical['stiffness']:.4g} Pa" if physical else ""))
        if "contact_radius" in result.series:
            print(f"contact radius : {result.series['contact_radius'][-1]:.6g} a at the end")
        loaded = result.time[-1] >= scene.loading_time * (1 - 1e-9)
        if loaded:
            reaction = (f" (reaction {result.force_reaction[result.loading_end]:.6g})"
                        if "force_reaction" in result.series else "")
            print(f"F end loading  : {force(result.force[result.loading_end])}{reaction}")
        if not result.interrupted:
            end = "F end hold     " if scene.loading in ("ramp-hold", "trace", "creep") else "F end run      "
            print(f"{end}: {force(result.force[-1])}")
        else:  # a run stopped early has no end of hold (nor of loading, if it stopped within it)
            print(f"F last step    : {force(result.force[-1])} at t* = {result.time[-1]:.4g}")
        ps = result.protocol_summary
        if result.storage_modulus is not None:
            print(f"G', G'' (f={scene.frequency:g}): {result.storage_modulus:.6g}, {result.loss_modulus:.6g} (units of c; "
                  f"tan delta {result.loss_tangent:.4g}; {ps['transient_periods']} transient period(s) skipped"
                  + ("" if ps.get("oscillation_converged") else ", NOT converged: run more periods")
                  + f"; calibration E_A/G {ps['calibration']:.4g})")
        if "creep_displacement_end" in ps:
            J = result.creep_compliance
            print(f"bead travel    : {ps['creep_displacement_loaded']:.6g} at the end of loading, "
                  f"{ps['creep_displacement_end']:.6g} at the end (lengths on a; the force is held)"
                  + (f"; creep compliance J end {J[-1]:.6g} (units of 1/c; calibration E_A/G "
                     f"{ps['calibration']:.4g})" if J is not None else ""))
        if ps.get("cycle_dissipated_energy"):
            print("per cycle      : dissipated " + ", ".join(f"{w:.4g}" for w in ps["cycle_dissipated_energy"])
                  + "; peak force " + ", ".join(f"{f:.4g}" for f in ps["cycle_peak_force"]))
    if "settlement" in result.series:
        print(f"settlement end : {result.settlement[-1]:.6g}")
    print(f"wall time      : {st['wall_time']:.1f} s (assembly {st['assembly_time']:.1f} s, solve {st['solve_time']:.1f} s)")
    print(f"written to     : {out}/ (scene.toml, timeseries.csv, timeseries.nc, summary.json, forces.png, "
          "fields/fields.pvd)")
    return 130 if result.interrupted else 0


def _sweep(args: argparse.Namespace) -> int:
    from .sweeps import Sweep, status, sweep

    if args.status:
        directory = Path(args.status)
        if not (directory / "sweep.toml").exists():
            print(f"ngcyto: {directory} is not a sweep directory (no sweep.toml)", file=sys.stderr)
            return 2
        st = status(directory)
        print(f"{directory}: {st['total']} points — done {st['done']}, failed {st['failed']}, pending {st['pending']}")
        for f in st["failures"]:
            sc = f.get("scene", {})
            where = ", ".join(f"{k}={sc[k]!r}" for k in ("tau_ve", "tau_pe", "tau_vis") if sc.get(k) is not None)
            print(f"  failed [{f['key']}] {where}: {f.get('error', '?')}")
        return 0
    if not args.sweep_file:
        print("ngcyto: sweep needs SWEEP.toml (or --status DIR)", file=sys.stderr)
        return 2
    try:
        definition = Sweep.from_toml(args.sweep_file)
    except (ValueError, OSError) as exc:
        print(f"ngcyto: invalid sweep: {exc}", file=sys.stderr)
        return 2
    _output_directory(args.out)
    t0 = time.perf_counter()
    ds = sweep(definition, args.out, workers=args.workers, threads_per_worker=args.threads,
               scheduler=args.scheduler, dask_local=args.dask_local, compile=args.compile,
               retry_failed=args.retry_failed, progress=not args.quiet)
    counts = {k: int((ds["status"] == k).sum()) for k in ("done", "failed", "pending")}
    print(f"{definition.size} points ({' x '.join(f'{a.field}[{len(a.values)}]' for a in definition.axes)}): "
          f"done {counts['done']}, failed {counts['failed']}, pending {counts['pending']}; "
          f"{time.perf_counter() - t0:.1f} s; dataset {Path(args.out) / 'sweep.nc'}")
    return 0 if counts["failed"] == 0 and counts["pending"] == 0 else 1


def _plot(args: argparse.Namespace) -> int:
    from .diagram import plot_sweep

    directory = Path(args.directory)
    if not (directory / "sweep.toml").exists():
        print(f"ngcyto: {directory} is not a sweep directory (no sweep.toml)", file=sys.stderr)
        return 2
    if args.out:
        _output_directory(args.out, create=False)  # created with the first figure: a refused sweep leaves none
    try:
        files = plot_sweep(directory, out=args.out, darcy=args.darcy, log_base=args.log_base)
    except ValueError as exc:
        print(f"ngcyto: {exc}", file=sys.stderr)
        return 2
    for f in files:
        print(f"wrote {f}")
    return 0


def _fixed_fields(items: list[str] | None) -> dict:
    """``--fix NAME=VALUE`` options as scene fields (numbers where they parse, text otherwise)."""
    fixed = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep:
            raise UsageError(f"--fix {item!r}: expected NAME=VALUE (e.g. --fix alpha=1.05)")
        try:
            fixed[name.strip()] = float(value)
        except ValueError:
            fixed[name.strip()] = value.strip()
    return fixed


def _fit(args: argparse.Namespace) -> int:
    from .fitting import fit
    from .problem import ConvergenceError
    from .stepping import StepSizeError

    fixed = _fixed_fields(args.fix)
    surrogate = None if args.surrogate == "none" else args.surrogate
    _output_directory(args.out, create=False)  # checked before the fit (minutes of work); written after it
    from .instruments import is_instrument_file

    instrument = {k: v for k, v in (("force_channel", args.force_channel), ("position_channel", args.position_channel),
                                    ("marker", args.marker), ("window", args.window),
                                    ("sample_rate", args.sample_rate)) if v is not None}
    options = dict(diameter=args.diameter, radius=args.radius, speed=args.speed, distance=args.distance,
                   ramp_start=args.ramp_start if args.ramp_start is not None else 0.0,
                   time_unit=args.time_unit, force_unit=args.force_unit, displacement_unit=args.displacement_unit,
                   free=[f.strip() for f in args.free.split(",") if f.strip()], fixed=fixed,
                   stiffness=args.stiffness, surrogate=surrogate, local=not args.no_local,
                   max_simulations=args.max_simulations, geometry_factor=args.geometry_factor,
                   confidence=args.confidence, instrument=instrument or None, bead_path=args.bead_path,
                   trap_stiffness=args.trap_stiffness, noise=args.noise, geometry=args.geometry,
                   compare_geometries=False if args.no_geometry_comparison else None, drift=args.drift,
                   experiment=args.experiment, indenter=args.indenter, indenter_radius=args.indenter_radius,
                   depth=args.depth, ramp_time=args.ramp_time, sample_thickness=args.sample_thickness,
                   depth_unit=args.depth_unit)
    if not args.data and not args.manifest:
        print("ngcyto: fit needs a recording (DATA), several, or --manifest", file=sys.stderr)
        return 2
    if _is_batch(args):
        return _fit_batch(args, options)
    data = args.data[0]
    if args.experiment == "bead-pull" and not is_instrument_file(data) and args.diameter is None \
            and args.radius is None:
        print("ngcyto: fit needs the bead size: --diameter or --radius (an instrument file may carry it)",
              file=sys.stderr)
        return 2
    try:
        if args.compare_relaxation:
            from .fitting import compare_relaxation

            models = [m.strip() for m in args.compare_relaxation.split(",") if m.strip()]
            comparison = compare_relaxation(data, models=models, workers=args.workers, progress=not args.quiet,
                                            **options)
            print(comparison.best.table() + "\n")
            return _report(comparison, args.out)
        result = fit(data, workers=args.workers, progress=not args.quiet, **options)
    except ValueError as exc:  # bad input: nothing has been written
        print(f"ngcyto: {exc}", file=sys.stderr)
        return 2
    except (ConvergenceError, StepSizeError) as exc:  # a direct simulation failed: nothing has been written
        print(f"ngcyto: {exc}", file=sys.stderr)
        return 3
    return _report(result, args.out)


def _fit_creep(args: argparse.Namespace) -> int:
    """``ngcyto fit-creep``: the model fitted to a creep recording (ngcyto.fitting.creep)."""
    from .fitting.creep import fit_creep

    if args.diameter is None and args.radius is None:
        print("ngcyto: fit-creep needs the bead size: --diameter or --radius", file=sys.stderr)
        return 2
    fixed = _fixed_fields(args.fix)
    _output_directory(args.out, create=False)  # checked before the fit; written after it
    try:
        result = fit_creep(args.data, diameter=args.diameter, radius=args.radius, force=args.force,
                           force_ramp=args.force_ramp, force_start=args.force_start,
                           time_unit=args.time_unit, displacement_unit=args.displacement_unit,
                           force_unit=args.force_unit, free=[f.strip() for f in args.free.split(",") if f.strip()],
                           fixed=fixed, stiffness=args.stiffness, geometry=args.geometry,
                           geometry_factor=args.geometry_factor, confidence=args.confidence, noise=args.noise,
                           max_simulations=args.max_simulations, progress=not args.quiet)
    except ValueError as exc:  # bad input (FitError included): nothing has been written
        print(f"ngcyto: {exc}", file=sys.stderr)
        return 2
    print(result.table())
    out = result.save(args.out)
    print(f"\nwritten to {out}/: creep-fit.json, creep-fit.csv, creep-fit.png, scene.toml")
    return 0


def _report(result, out: str) -> int:
    """Print a fit's or a design's table and write its files into ``out``."""
    print(result.table())
    written = result.save(out)
    print(f"\nwritten to {out}/: " + ", ".join(written))
    return 0


def _design(args: argparse.Namespace) -> int:
    """``ngcyto design``: the predicted identifiability of a planned recording (ngcyto.fitting.design)."""
    from .fitting.design import design

    if args.diameter is None and args.radius is None:
        print("ngcyto: design needs the bead size: --diameter or --radius", file=sys.stderr)
        return 2
    _output_directory(args.out, create=False)
    try:
        result = design(diameter=args.diameter, radius=args.radius, speed=args.speed, distance=args.distance,
                        hold=args.hold, sample_rate=args.sample_rate, noise=args.noise,
                        noise_correlation=args.noise_correlation, geometry=args.geometry, progress=not args.quiet)
    except ValueError as exc:  # bad input: nothing has been written
        print(f"ngcyto: {exc}", file=sys.stderr)
        return 2
    return _report(result, args.out)


def _is_batch(args: argparse.Namespace) -> bool:
    """``ngcyto fit`` with several recordings, a folder, a pattern or a manifest (not one file)."""
    import glob

    data = args.data
    return len(data) != 1 or bool(args.manifest) or Path(data[0]).is_dir() or glob.has_magic(data[0])


def _fit_batch(args: argparse.Namespace, options: dict) -> int:
    """``ngcyto fit FILES… --out DIR``: one fit per recording, in parallel, resumable (ngcyto.fitting.batch)."""
    from .fitting.batch import fit_batch

    try:
        rows = fit_batch(args.data, args.out, manifest=args.manifest, workers=args.workers,
                         progress=not args.quiet, **options)
    except ValueError as exc:  # a missing file, an empty folder, a bad manifest: before any fit
        print(f"ngcyto: {exc}", file=sys.stderr)
        return 2
    failed = [r for r in rows if r["status"] != "done"]
    for r in rows:
        what = f"regime {r['regime']}, t_ve {r['t_ve_s']:.3g} s, c {r['c_Pa']:.3g} Pa" if r["status"] == "done" \
            else r["error"]
        print(f"{r['name']:<24} {r['status']:<7} {what}")
    print(f"\n{len(rows) - len(failed)} of {len(rows)} recordings fitted; table {args.out}/batch.csv (and .nc), "
          f"figure {args.out}/population.png")
    return 1 if failed else 0


def _window(text: str) -> tuple[float, float]:
    lo, sep, hi = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return float(lo), float(hi)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected T0:T1 in seconds (e.g. 2.5:12), got {text!r}") from None


def _ramp_start(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="ngcyto",
        description="Finite-strain poroviscoelastic cytoplasm: bead-pull (optical tweezers) simulations.",
    )
    parser.add_argument("--version", action="version", version=f"ngcyto {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one scene (default: regime V, tau_ve = tau_pe = 1)",
                         description="Run a scene (bead pull by default). Writes the scene as run, time series "
                                     "(CSV, NetCDF), summary.json, forces.png and VTK fields p, p_fl, p_pore into --out.",
                         formatter_class=argparse.RawDescriptionHelpFormatter,
                         epilog="Scene TOML: one table per group; omitted fields take the paper's defaults.\n"
                                "Fields: name = default [unit] (allowed): meaning\n\n" + Scene.describe())
    run.add_argument("scene", nargs="?", help="scene TOML file (fields of ngcyto.Scene; see docs/user-guide.md) or "
                                               "the name of a shipped scene (regime-I … regime-VII)")
    run.add_argument("--out", default="ngcyto-out", help="output directory (default: ngcyto-out)")
    run.add_argument("--compile", choices=COMPILE_MODES,
                     help="compile the forms (real needs ngscxx on PATH; default: the scene's [solver] compile, "
                          "fast if it says none)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--diagnostics", action="store_true",
                     help="also record the comparison-only series (boundary-integral forces, the mixture's traction, "
                          "the mean bead pressures); they cost a stress projection per step and never steer the steps")
    run.add_argument("--threads", type=_positive_int, default=os.cpu_count() or 1,
                     help="NGSolve threads (TaskManager; default: the number of cores)")
    run.add_argument("--linear-solver", choices=LINEAR_SOLVERS,
                     help="direct solver of the Newton systems (default auto: PARDISO when MKL is installed, "
                          "pip install 'ngcyto[pardiso]', else UMFPACK; default: the scene's [solver] linear_solver)")
    run.set_defaults(func=_run)

    sw = sub.add_parser("sweep", help="run a parameter sweep (regime diagram), resumable",
                        description="Run every point of SWEEP.toml into the content-addressed store --out "
                                    "(finished points are skipped, so re-running resumes). Local worker "
                                    "processes by default, or a Dask cluster.")
    sw.add_argument("sweep_file", nargs="?", metavar="SWEEP.toml")
    sw.add_argument("--out", default="ngcyto-sweep", help="sweep directory (default: ngcyto-sweep)")
    sw.add_argument("--status", metavar="DIR", help="report done / failed / pending points of DIR and exit")
    sw.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    sw.add_argument("--threads", type=int, help="NGSolve threads per worker (default: cores // workers)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="run on an existing Dask scheduler (tcp://host:8786)")
    sw.add_argument("--dask-local", type=int, metavar="N", help="start a Dask LocalCluster with N workers")
    sw.add_argument("--compile", choices=BATCH_COMPILE_MODES, help="override the file's compile mode")
    sw.add_argument("--retry-failed", action="store_true", help="recompute points recorded as failed")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    sw.set_defaults(func=_sweep)

    pl = sub.add_parser("plot", help="regime-diagram figures of a sweep directory (Figs. 4a, 6, 7a, 9)")
    pl.add_argument("directory", metavar="DIR")
    pl.add_argument("--out", help="figure directory (default: DIR/figures)")
    pl.add_argument("--darcy", metavar="DIR", help="a Darcy sweep whose boundaries are overlaid (Fig. 7a)")
    pl.add_argument("--log-base", type=float, default=10.0, help="log base of Eq. 46 (default 10)")
    pl.set_defaults(func=_plot)
    ft = sub.add_parser("fit", help="fit the model to a measured force-relaxation curve (optical tweezers)",
                        description="Fit tau_ve, tau_pe (and optionally tau_vis, alpha) and the stiffness to a "
                                    "recording: a CSV (or tab- / semicolon-separated) file 'time [s], force [pN]' "
                                    "(optional 'displacement [nm]'), or a LUMICKS Bluelake HDF5 file with "
                                    "--force-channel and --position-channel. Prints the "
                                    "parameters with profile-likelihood intervals, the regime I-VII with its "
                                    "probability, and lumped-model fits (SLS, Jeffreys, power law) with AIC/BIC; "
                                    "writes scene.toml, fit.json and fit.png into --out.")
    ft.add_argument("data", metavar="DATA", nargs="*",
                    help="a recording: CSV / tab- or semicolon-separated text with a header, or a LUMICKS Bluelake "
                         "HDF5 file (.h5; needs .[lumicks]); several files, folders or patterns fit a batch into "
                         "--out (one folder per recording, batch.csv/.nc, population.png; resumable)")
    ft.add_argument("--experiment", choices=("bead-pull", "indentation"), default="bead-pull",
                    help="bead-pull (default) or indentation: an AFM force relaxation at held depth (CSV 'time [s], "
                         "force [nN]' and optional 'depth [nm]'; give --indenter, --indenter-radius and, without a "
                         "depth column, --depth and --ramp-time or --speed)")
    ft.add_argument("--indenter", choices=INDENTERS, help="indentation: the indenter (default sphere)")
    ft.add_argument("--indenter-radius", help="indentation: the indenter's radius, e.g. 5um (its diameter is the "
                                              "model's unit of length)")
    ft.add_argument("--depth", help="indentation: the held depth, e.g. 1um (measured from a depth column if present)")
    ft.add_argument("--ramp-time", help="indentation: the approach's duration (number in the file's time unit, or "
                                        "a quantity such as 0.1s); or give --speed")
    ft.add_argument("--sample-thickness", help="indentation: the layer's thickness, e.g. 8um (default a half-space)")
    ft.add_argument("--depth-unit", help="indentation: unit of the depth column if the header has none")
    ft.add_argument("--manifest", help="a batch from a CSV with a 'file' column and optional per-file diameter, "
                                       "radius, speed, distance, ramp_start")
    size = ft.add_mutually_exclusive_group()
    size.add_argument("--diameter", help="bead diameter with unit, e.g. 1um (the model's unit of length; "
                                         "required unless an instrument file records it)")
    size.add_argument("--radius", help="bead radius with unit, e.g. 0.5um (converted to the diameter)")
    ft.add_argument("--speed", help="pulling speed, e.g. 0.5um/s (measured from a displacement column if present)")
    ft.add_argument("--distance", help="ramp travel, e.g. 50nm (measured from a displacement column if present)")
    ft.add_argument("--ramp-start", type=_ramp_start, help="time the ramp starts (number in the file's time unit, "
                                                          "or a quantity; default 0), or 'auto': the onset the force "
                                                          "shows (reported); a ramp start the curve contradicts stops "
                                                          "the fit before any simulation")
    ft.add_argument("--force-channel", help="HDF5: the force channel (default 'Force HF/Force 1x')")
    ft.add_argument("--position-channel", help="HDF5: a trap or bead position channel, e.g. 'Trap position/1X' "
                                               "(the measured ramp; else give --speed and --distance)")
    ft.add_argument("--marker", help="HDF5: fit the part of the recording inside this marker")
    ft.add_argument("--window", type=_window, metavar="T0:T1",
                    help="HDF5: fit from T0 to T1 seconds after the force channel's start")
    ft.add_argument("--sample-rate", type=float, help="HDF5: samples per second kept (averaged; default 200, "
                                                      "0 = all)")
    ft.add_argument("--trap-stiffness", help="the displacement column / position channel is the trap's: bead = "
                                             "trap - F/k_trap, e.g. 0.3pN/nm")
    ft.add_argument("--noise", choices=("auto", "iid", "ar1"), default="auto",
                    help="noise model of the intervals: ar1 widens them for correlated residuals (auto: when the "
                         "residuals' lag-1 autocorrelation is significant)")
    ft.add_argument("--bead-path", choices=("auto", "measured", "ideal"), default="auto",
                    help="the bead's motion in the simulations: the measured displacement record (auto, when there "
                         "is one) or the ideal constant-speed ramp")
    ft.add_argument("--time-unit", help="unit of the time column if the header has none")
    ft.add_argument("--force-unit", help="unit of the force column if the header has none")
    ft.add_argument("--displacement-unit", help="unit of the displacement column if the header has none")
    ft.add_argument("--free", default="tau_ve,tau_pe,scale",
                    help="comma-separated free parameters among tau_ve,tau_pe,tau_vis,alpha,scale and the "
                         "relaxation models' power_law_exponent (power-law relaxation) or tau_ve_2,theta_ve_2 (a second "
                         "Maxwell branch) (default tau_ve,tau_pe,scale)")
    ft.add_argument("--compare-relaxation", nargs="?", const="single,two-branch,power-law", default=None,
                    metavar="MODELS",
                    help="fit each relaxation model (default all: single,two-branch,power-law) and report which the "
                         "data support (AIC, BIC, residual whiteness on one likelihood); each model's fit is written "
                         "to OUT/<model>/")
    ft.add_argument("--fix", action="append", metavar="NAME=VALUE",
                    help="fix a scene field (nondimensional), e.g. --fix alpha=1.05 --fix tau_pe=inf")
    ft.add_argument("--stiffness", help="filament stiffness c when scale is not free, e.g. 100Pa")
    ft.add_argument("--surrogate", default="auto",
                    help="auto (default: shipped, or built and cached on first use), default, none, or a "
                         "surrogate .nc file")
    ft.add_argument("--no-local", action="store_true", help="surrogate only: no direct simulations (fast, approximate)")
    ft.add_argument("--max-simulations", type=int, default=60, help="budget of direct simulations (default 60)")
    ft.add_argument("--geometry", choices=GEOMETRIES,
                    help="the model fitted: axisymmetric (default: a spherical bead in 3D; c in Pa) or planar "
                         "(the paper's 2D disc; c up to the factor g); default: that of --surrogate if given")
    ft.add_argument("--drift", action="store_true",
                    help="fit a linear force drift beside the offset (slow trap or stage drift)")
    ft.add_argument("--no-geometry-comparison", action="store_true",
                    help="skip the other geometry's surrogate-only estimates beside the fit (a few seconds)")
    ft.add_argument("--geometry-factor", type=float, default=1.0,
                    help="2D-to-3D force factor g in F = pi a^2 c g F* of --geometry planar (default 1; unknown "
                         "to a 2D model)")
    ft.add_argument("--confidence", type=float, default=0.95, help="confidence level of the intervals (default 0.95)")
    ft.add_argument("--workers", type=int, help="processes for direct simulations (default: one per free timescale); "
                                                "in a batch: recordings fitted at a time (default: one per core)")
    ft.add_argument("--out", default="ngcyto-fit", help="output directory (default: ngcyto-fit)")
    ft.add_argument("--quiet", action="store_true", help="no progress output")
    ft.set_defaults(func=_fit)
    fc = sub.add_parser("fit-creep", help="fit the model to a creep recording (displacement under a held force: "
                                          "magnetic tweezers)",
                        description="Fit tau_ve, tau_pe and the stiffness to a creep recording: a CSV (or tab- / "
                                    "semicolon-separated) file 'time [s], displacement [nm]' (optional 'force [pN]'), "
                                    "the force raised over --force-ramp from --force-start and held. Prints t_ve, k "
                                    "and c with Wald intervals, whether the model describes the data, and lumped "
                                    "creep models (SLS, power law) by AIC; writes creep-fit.json, creep-fit.csv, "
                                    "creep-fit.png and scene.toml into --out.")
    fc.add_argument("data", metavar="DATA", help="the creep recording")
    csize = fc.add_mutually_exclusive_group()
    csize.add_argument("--diameter", help="bead diameter with unit, e.g. 4.5um (the model's unit of length)")
    csize.add_argument("--radius", help="bead radius with unit (converted to the diameter)")
    fc.add_argument("--force", help="the held force, e.g. 10pN (default: the force column's median over the hold)")
    fc.add_argument("--force-ramp", help="the time the force takes to rise (number in the file's time unit, or a "
                                         "quantity; default one sampling interval)")
    fc.add_argument("--force-start", default="0", help="the force's onset (number in the file's time unit, or a "
                                                       "quantity; default 0)")
    fc.add_argument("--time-unit", help="unit of the time column if the header has none")
    fc.add_argument("--displacement-unit", help="unit of the displacement column if the header has none")
    fc.add_argument("--force-unit", help="unit of the force column if the header has none")
    fc.add_argument("--free", default="tau_ve,tau_pe,scale",
                    help="comma-separated free parameters among tau_ve,tau_pe,scale (default all three)")
    fc.add_argument("--fix", action="append", metavar="NAME=VALUE",
                    help="fix a scene field (nondimensional), e.g. --fix theta_ve=0.5 --fix tau_pe=inf")
    fc.add_argument("--stiffness", help="filament stiffness c when scale is not free, e.g. 100Pa")
    fc.add_argument("--geometry", choices=GEOMETRIES, default="axisymmetric",
                    help="the model fitted: axisymmetric (default: a spherical bead, c in Pa) or planar")
    fc.add_argument("--geometry-factor", type=float, default=1.0, help="2D-to-3D factor g of --geometry planar")
    fc.add_argument("--noise", choices=("auto", "iid", "ar1"), default="auto", help="noise model of the intervals")
    fc.add_argument("--confidence", type=float, default=0.95, help="confidence level of the intervals")
    fc.add_argument("--max-simulations", type=int, default=80, help="budget of direct simulations (default 80)")
    fc.add_argument("--out", default="ngcyto-creep-fit", help="output directory (default: ngcyto-creep-fit)")
    fc.add_argument("--quiet", action="store_true", help="no progress output")
    fc.set_defaults(func=_fit_creep)
    ds = sub.add_parser("design", help="before the experiment: which parameters a planned recording can determine",
                        description="Predict, over the tau_ve x tau_pe plane, the 95 %% interval width a fit would "
                                    "give for tau_ve, tau_pe and c from a planned protocol (linearized, from the "
                                    "surrogate's sensitivities; no simulation when the shipped surrogate covers the "
                                    "protocol). Writes design.json and design.png into --out.")
    dsize = ds.add_mutually_exclusive_group()
    dsize.add_argument("--diameter", help="bead diameter with unit, e.g. 1um")
    dsize.add_argument("--radius", help="bead radius with unit, e.g. 0.5um")
    ds.add_argument("--speed", required=True, help="pulling speed, e.g. 1um/s")
    ds.add_argument("--distance", required=True, help="travel of the ramp, e.g. 100nm")
    ds.add_argument("--hold", required=True, help="duration of the hold, e.g. 2s")
    ds.add_argument("--sample-rate", default="200 Hz", help="samples per second (default 200 Hz)")
    ds.add_argument("--noise", type=float, default=0.02,
                    help="force noise (standard deviation) as a fraction of the peak force (default 0.02)")
    ds.add_argument("--noise-correlation", type=float, default=0.0,
                    help="lag-1 autocorrelation of the noise, [0, 1) (default 0: independent samples)")
    ds.add_argument("--geometry", choices=GEOMETRIES, default="axisymmetric",
                    help="the model (default axisymmetric, as ngcyto fit)")
    ds.add_argument("--out", default="ngcyto-design", help="output directory (default: ngcyto-design)")
    ds.add_argument("--quiet", action="store_true", help="no progress output")
    ds.set_defaults(func=_design)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (MissingExtra, UsageError) as exc:  # an optional dependency missing (names the extra), a bad option
        print(f"ngcyto: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # ngcyto run keeps its finished steps itself; sweeps keep their finished points
        kept = ""
        if args.command == "sweep":
            kept = "finished points are kept in the store: run the same command to resume"
        elif args.command == "fit":
            kept = "finished recordings are kept: run the same command to resume" if _is_batch(args) \
                else "nothing was written"
        print(f"ngcyto: interrupted{'; ' + kept if kept else ''}", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
