"""Benchmark (issue 6 item 4): the paper's seven-field system and the five-field one against the reduced one.

The paper solves Eqs. 36a–e / 37 for u, p, ΔV_f, p_pore and w monolithically; ngcyto eliminates ΔV_f = J − 1,
p = p_pore − p_fl(J) and Darcy's w exactly and solves for (u, p_pore) (``Scene.formulation``).  For regime V
(τ_ve = τ_pe = 1, hold 1) at the draft and standard presets, Taylor–Hood and P1-stabilized, each formulation is
run as ``simulate`` runs it (compiled forms, chord steps, the preset's adaptive steps) and the table gives DOFs,
the nonzeros of the Jacobian, one linearization and one factorization + solve (median ms at the final state),
the run's wall time (without meshing, form construction and compilation), its steps and E_A, and the ratios
seven-field / reduced and five-field / reduced (the seven without Darcy's w, Taylor–Hood only).

    python studies/bench_formulation.py [--quick] [--threads 1] [--compile real|fast|none]

One process; configurations side by side in one run, ratios from the same run.
"""
import argparse
import time
import timeit

import numpy as np
import ngsolve as ngs
from threadpoolctl import threadpool_limits

from ngcyto import Scene, simulate
from ngcyto.scene import REDUCED_QUALITY_PRESETS
from ngcyto.experiments import EXPERIMENTS
from ngcyto.problem import Problem

parser = argparse.ArgumentParser()
parser.add_argument("--quick", action="store_true", help="draft mesh only")
parser.add_argument("--threads", type=int, default=1, help="NGSolve threads (TaskManager)")
parser.add_argument("--compile", default="real", choices=("none", "fast", "real"))
args = parser.parse_args()


def median_ms(f, n=7):
    f()  # warm-up: first-call allocations
    return 1e3 * float(np.median(timeit.repeat(f, number=1, repeat=n)))


def measure(scene):
    exp = EXPERIMENTS[scene.experiment]
    scene = scene.replace(compile=args.compile)
    pb = Problem(scene, exp.mesh(scene), exp.boundary_spec(scene))
    t0 = time.perf_counter()  # the run alone: meshing, form construction and compilation are outside
    r = simulate(scene, problem=pb)
    wall = time.perf_counter() - t0
    with ngs.TaskManager(), threadpool_limits(1):  # as simulate() runs its forms
        lin = median_ms(lambda: pb.a.AssembleLinearization(pb.gf.vec))
        inv = pb.jacobian.factor()
        fs = median_ms(lambda: (inv.Update(), inv * pb.res))
    nnz = pb.a.mat.nze
    return dict(ndof=pb.ndof, nnz=nnz, lin=lin, fs=fs, wall=wall, steps=r.stats["nsteps"], E_A=r.apparent_modulus)


if __name__ == "__main__":
    ngs.SetNumThreads(args.threads)
    qualities = ("draft",) if args.quick else ("draft", "standard")
    print(f"regime V (tau_ve = tau_pe = 1), hold 1, compile={args.compile!r}, chord steps, {args.threads} thread(s)")
    print(f"{'preset':9s} {'discretization':14s} {'formulation':12s} {'DOFs':>6s} {'nnz':>8s} {'lin ms':>7s} "
          f"{'f+s ms':>7s} {'wall s':>7s} {'steps':>5s} {'E_A':>9s} | {'DOFs':>5s} {'nnz':>5s} {'lin':>5s} "
          f"{'f+s':>5s} {'wall':>5s} {'E_A diff':>8s}")
    for q in qualities:
        for disc in ("taylor-hood", "p1-stabilized"):
            res = {}
            # five-field: Taylor–Hood only (Scene refuses it with P1)
            for form in ("reduced", "five-field", "seven-field") if disc == "taylor-hood" else ("reduced", "seven-field"):
                # the same mesh for every formulation: the reduced form's preset of that name
                sc = Scene(**REDUCED_QUALITY_PRESETS[q], tau_ve=1.0, tau_pe=1.0, hold_time=1.0, output_times=(),
                           discretization=disc, formulation=form)
                m = res[form] = measure(sc)
                line = (f"{q:9s} {disc:14s} {form:12s} {m['ndof']:6d} {m['nnz']:8d} {m['lin']:7.1f} {m['fs']:7.1f} "
                        f"{m['wall']:7.2f} {m['steps']:5d} {m['E_A']:9.6f}")
                if form != "reduced":
                    a, b = res["reduced"], m
                    line += (f" | {b['ndof'] / a['ndof']:5.2f} {b['nnz'] / a['nnz']:5.2f} {b['lin'] / a['lin']:5.2f} "
                             f"{b['fs'] / a['fs']:5.2f} {b['wall'] / a['wall']:5.2f} {b['E_A'] / a['E_A'] - 1:+8.2%}")
                print(line, flush=True)
    print("ratios = against reduced; E_A diff = against reduced on the same mesh "
          "(the error against a reference: studies/presets.py)")
