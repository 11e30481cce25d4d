"""Benchmark (issue 6 items 2 and 6): the cost of one Newton iteration against the bare factorization
+ solve of its Jacobian, over mesh sizes.

For each mesh (the draft, standard and publication presets — five-field in regime V — the reduced
form's presets and the reduced h/4 reference of ``studies/presets.py``), regime V (τ_ve = τ_pe = 1) is
loaded with the preset's adaptive steps by plain Newton (``jacobian_reuse=False``), and each linearized iteration (the Newton iterations and the tangent
predictor's linearize-and-solve) is timed in three parts: the linearization (``AssembleLinearization`` of the
energy — NGSolve's automatic Hessian of Ψ — and of the Darcy residual), the residual evaluations (``Apply``:
at each step's start, the predictor's, and one per iteration plus line-search trials), and the factorization
(UMFPACK/PARDISO refactorized in place) + solve.  Target: iteration / (factorization + solve) ≤ 1.5.
The same loading is then rerun with chord steps (``jacobian_reuse=True``, the default) and the nonlinear
solve time per step of the two is compared, with the difference of their E_A.

The *floor* is the linearization of a quadratic energy ½|∇u|² + ½p² on the same spaces and
quadrature — NGSolve's element loop with the cheapest possible integrand: no constitutive law can be
linearized faster than that by ``Variation``; *fl.ratio* is the ratio an iteration would reach with the
floor in place of the real linearization.  With MKL installed (``pip install mkl``) every mesh is run
with UMFPACK and PARDISO side by side.

    python studies/bench_newton.py [--compile real|fast|none] [--quick] [--threads 1] [--linear-solver auto]

One process, one NGSolve thread by default (as a sweep worker runs; ``--threads 2`` as a single run
on this machine's two cores: the assembly is parallel, UMFPACK's factorization is not), meshes side
by side in one run.
"""
import argparse
import time

import ngsolve as ngs
from threadpoolctl import threadpool_limits

from ngcyto import Scene, simulate
from ngcyto.solvers import resolve_linear_solver

parser = argparse.ArgumentParser()
parser.add_argument("--compile", default="real", choices=("none", "fast", "real"))
parser.add_argument("--quick", action="store_true", help="draft and standard meshes only")
parser.add_argument("--threads", type=int, default=1, help="NGSolve threads (TaskManager)")
parser.add_argument("--linear-solver", default="auto", choices=("auto", "umfpack", "pardiso"),
                    help="'auto' (default): UMFPACK and PARDISO side by side when MKL is installed, else UMFPACK")
args = parser.parse_args()

# the presets (formulation "auto": five-field in regime V), then the reduced form's presets (the presets
# until the fourth session of 2026-12-16) and the reduced h/4 reference of studies/presets.py
MESHES = {
    "draft": Scene.preset("draft"),
    "standard": Scene.preset("standard"),
    "publication": Scene.preset("publication"),
    "reduced draft": Scene.preset("draft", formulation="reduced"),
    "reduced standard": Scene.preset("standard", formulation="reduced"),
    "reduced h0.025": Scene.preset("standard", formulation="reduced", h_bead=0.025),
    "reduced public.": Scene.preset("publication", formulation="reduced"),
}
std = MESHES["reduced h0.025"]
MESHES["reduced ref h/4"] = std.replace(h_bead=std.h_bead / 4, h_far=std.h_far / 4)
if args.quick:
    MESHES = {k: MESHES[k] for k in ("draft", "standard", "reduced draft", "reduced h0.025")}


def floor_linearization(problem, repeats: int = 5) -> float:
    """Seconds per linearization of ½|∇u|² + ½p² on the problem's spaces and quadrature."""
    tr = problem.unknowns.trial
    # ½|∇u|² + ½ Σ q² over the scalar fields after u (p_pore; p and ΔV_f too in the five-field system)
    quad = 0.5 * ngs.InnerProduct(ngs.grad(tr["u"]), ngs.grad(tr["u"])) \
        + 0.5 * sum(tr[name] ** 2 for name in problem.unknowns.names if name != "u")
    if args.compile != "none":
        quad = quad.Compile(realcompile=args.compile == "real", wait=True)
    a = ngs.BilinearForm(problem.fes, symmetric=False)
    a += ngs.Variation(quad * problem.dxq)
    a.AssembleLinearization(problem.gf.vec)
    t0 = time.perf_counter()
    for _ in range(repeats):
        a.AssembleLinearization(problem.gf.vec)
    return (time.perf_counter() - t0) / repeats


def solvers() -> list[str]:
    if args.linear_solver != "auto":
        return [args.linear_solver]
    # both direct solvers side by side when MKL is installed (PARDISO), else UMFPACK alone
    return ["umfpack", "pardiso"] if resolve_linear_solver("auto") == "pardiso" else ["umfpack"]


if __name__ == "__main__":
    ngs.SetNumThreads(args.threads)
    print(f"compile={args.compile!r}, regime V, loading with the preset's adaptive steps, {args.threads} thread(s); "
          "ms per Newton iteration (plain Newton), then ms of nonlinear solving per step, plain Newton against chord "
          "steps (jacobian_reuse)")
    print(f"{'mesh':16s} {'solver':8s} {'DOFs':>6s} {'lins':>4s} {'linearize':>9s} {'residuals':>9s} "
          f"{'fact+solve':>10s} {'iteration':>9s} {'ratio':>6s} {'floor':>6s} {'fl.ratio':>8s} | {'step plain':>10s} "
          f"{'step chord':>10s} {'speed-up':>8s} {'E_A diff':>8s}")
    for name, scene in MESHES.items():
        scene = scene.replace(hold_time=0.0, output_times=(), tau_ve=1.0, tau_pe=1.0)
        for solver in solvers():
            kept = {}
            r = simulate(scene, compile=args.compile, jacobian_reuse=False, linear_solver=solver,
                         callback=lambda pb, t: kept.setdefault("pb", pb))
            st = r.stats
            # per linearized iteration: the Newton iterations and the predictor's linearization + solve
            it = max(st["newton_iterations"] + st["predictor_solves"], 1)
            lin = st["linearization_time"] / it
            res = (st["assembly_time"] - st["linearization_time"]) / it
            fs = st["solve_time"] / it
            total = lin + res + fs
            with ngs.TaskManager(), threadpool_limits(1):  # as simulate() runs its forms
                fl = floor_linearization(kept["pb"])
            rc = simulate(scene, compile=args.compile, jacobian_reuse=True, problem=kept["pb"], linear_solver=solver)
            step_plain = (st["assembly_time"] + st["solve_time"]) / st["nsteps"]
            step_chord = (rc.stats["assembly_time"] + rc.stats["solve_time"]) / rc.stats["nsteps"]
            dE = rc.apparent_modulus / r.apparent_modulus - 1
            print(f"{name:16s} {solver:8s} {st['ndof']:6d} {it:4d} {1e3 * lin:9.1f} {1e3 * res:9.1f} {1e3 * fs:10.1f} "
                  f"{1e3 * total:9.1f} {total / fs:6.2f} {1e3 * fl:6.1f} {(fl + res + fs) / fs:8.2f} | "
                  f"{1e3 * step_plain:10.1f} {1e3 * step_chord:10.1f} {step_plain / step_chord:8.2f} {dE:8.1e}",
                  flush=True)
    print("ratio = iteration / (factorization + solve), target <= 1.5; floor = linearization of a quadratic energy; "
          "fl.ratio = the ratio with the floor in place of the linearization (a constitutive law that cost nothing); "
          "a step includes the tangent predictor (one linearization + factorization)")
