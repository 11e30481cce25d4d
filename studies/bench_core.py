"""Benchmark of the core solver (issue 2): regime V (τ_ve = τ_pe = 1) at the default mesh.

Prints, for both discretizations run side by side: DOFs, steps, Newton iterations, wall
time, and per Newton iteration the assembly time (residual + Jacobian) and the
factorization + solve time.

    python studies/bench_core.py [--quick] [--compile fast|real|none] [--quality standard]

The last column is the time per Newton iteration (assembly of residual and Jacobian + factorization +
solve) over the factorization + solve alone (issue 6 target: <= 1.5).
"""
import argparse

from ngcyto import Scene, simulate

parser = argparse.ArgumentParser()
parser.add_argument("--quick", action="store_true", help="loading only (10 steps)")
parser.add_argument("--compile", default="fast", choices=("none", "fast", "real"))
parser.add_argument("--quality", default=None, choices=("draft", "standard", "publication"),
                    help="a quality preset instead of the default mesh and Eq. 41 steps")
args = parser.parse_args()

print(f"{'discretization':15s} {'DOFs':>6s} {'steps':>5s} {'Newton':>6s} {'wall s':>7s} {'asm/it ms':>9s} "
      f"{'fact+solve/it ms':>16s} {'E_A':>9s} {'it/(fact+solve)':>15s}")
for disc in ("taylor-hood", "p1-stabilized"):
    fields = dict(discretization=disc, hold_time=0.0 if args.quick else 1.0, output_times=())
    scene = Scene.preset(args.quality, **fields) if args.quality else Scene(**fields)
    r = simulate(scene, compile=args.compile, jacobian_reuse=False)  # plain Newton: every iteration linearized
    st = r.stats
    it = max(st["newton_iterations"], 1)
    print(f"{disc:15s} {st['ndof']:6d} {st['nsteps']:5d} {st['newton_iterations']:6d} {st['wall_time']:7.1f} "
          f"{1e3 * st['assembly_time'] / it:9.1f} {1e3 * st['solve_time'] / it:16.1f} {r.apparent_modulus:9.5f} "
          f"{(st['assembly_time'] + st['solve_time']) / max(st['solve_time'], 1e-12):15.2f}",
          flush=True)
