"""Command line: ``ngcyto run [SCENE.toml] [--out DIR]``."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .scene import Scene


def _run(args: argparse.Namespace) -> int:
    from .plotting import plot_forces
    from .problem import ConvergenceError
    from .simulate import simulate

    try:
        scene = Scene.from_toml(args.scene) if args.scene else Scene()
    except (ValueError, OSError) as exc:
        print(f"ngcyto: invalid scene: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        result = simulate(scene, progress=not args.quiet, compile=args.compile, vtk_dir=str(out / "fields"))
    except ConvergenceError as exc:
        print(f"ngcyto: {exc}", file=sys.stderr)
        return 3
    result.save(out)
    st = result.stats
    print(f"scene          : {args.scene or 'default (regime V)'}  experiment={scene.experiment} "
          f"tau_ve={scene.tau_ve:g} tau_pe={scene.tau_pe:g}")
    print(f"discretization : {scene.discretization}, {st['nelements']} elements, {st['ndof']} DOFs")
    print(f"steps          : {st['nsteps']} (dt={st['dt']:.3g}), Newton iterations {st['newton_iterations']}, "
          f"step halvings {st['step_halvings']}")
    if "force" in result.series:
        plot_forces(result, out / "forces.png")
        print(f"E_A (Eq. 45)   : {result.apparent_modulus:.6g}")
        print(f"F end loading  : {result.force[result.loading_end]:.6g} "
              f"(reaction {result.force_reaction[result.loading_end]:.6g})")
        print(f"F end hold     : {result.force[-1]:.6g}")
    if "settlement" in result.series:
        print(f"settlement end : {result.settlement[-1]:.6g}")
    print(f"wall time      : {st['wall_time']:.1f} s (assembly {st['assembly_time']:.1f} s, solve {st['solve_time']:.1f} s)")
    print(f"written to     : {out}/ (scene.toml, timeseries.csv, timeseries.nc, summary.json, forces.png, fields/*.vtu)")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="ngcyto",
        description="Finite-strain poroviscoelastic cytoplasm: bead-pull (optical tweezers) simulations.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one scene (default: regime V, tau_ve = tau_pe = 1)",
                         description="Run a scene (bead pull by default). Writes the scene as run, time series "
                                     "(CSV, NetCDF), summary.json, forces.png and VTK fields p, p_fl, p_pore into --out.",
                         formatter_class=argparse.RawDescriptionHelpFormatter,
                         epilog="Scene TOML fields (a [scene] table; omitted fields take the paper's defaults):\n"
                                + (Scene.__doc__ or ""))
    run.add_argument("scene", nargs="?", help="scene TOML file (fields of ngcyto.Scene; see README)")
    run.add_argument("--out", default="ngcyto-out", help="output directory (default: ngcyto-out)")
    run.add_argument("--compile", choices=("none", "fast", "real"), default="fast",
                     help="compile the forms (real needs ngscxx on PATH; default: fast)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=_run)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
