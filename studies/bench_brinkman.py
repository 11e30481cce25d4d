"""Cost of a Brinkman run against the Darcy run of the same scene (issue 4), and of the ways to build it
against each other (issue 22): the former default (reduced form, strong no-slip, plain mesh), Nitsche's walls
in the reduced form and in the five-field system on the same mesh, and the default (five-field, Nitsche's
walls, wall layers where δ = sqrt(τ_vis/τ_pe) is within reach: a different mesh); and the Darcy run with its
flux as an unknown in Brinkman's space (``darcy_flux = "mixed"``: the Brinkman discretization's Darcy limit)
against the primal Darcy run.

Prints DOFs, Newton iterations, wall time and their ratios, for both discretizations, run side by side in one
process.  Scene: τ_ve = 200, τ_pe = 1 (regime IV), default mesh, loading + a 0.2 hold.  "former, as filed" is the
former default with PARDISO's iterative refinement as NGSolve sets it (16 steps), as the run was when issue 22 was
filed; every other variant runs with :data:`ngcyto.newton.PARDISO_FLAGS`.

    python studies/bench_brinkman.py [--tau-vis 1e-6] [--repeat 2] [--discretization taylor-hood]
"""
import argparse

from ngcyto import Scene, simulate
from ngcyto import newton

AS_FILED = {"refinement": 16}  # NGSolve's own iparm[7] (ngsolve/solvers/mkl_pardiso.py), before PARDISO_FLAGS

parser = argparse.ArgumentParser()
parser.add_argument("--tau-vis", type=float, default=1e-6)
parser.add_argument("--repeat", type=int, default=2, help="rounds (each variant once per round); the fastest counts")
parser.add_argument("--discretization", choices=("taylor-hood", "p1-stabilized", "both"), default="both",
                    help="which discretization's variants to run (default both)")
args = parser.parse_args()


def its(r):
    return r.stats["newton_iterations"] + r.stats.get("chord_iterations", 0)


def fastest_of_rounds(variants):
    """Each variant once per round, the rounds one after another, and each variant's fastest run: the machine's
    load drifts over minutes (shared machines), so variants run in sequence would not see the same machine."""
    runs = {name: [] for name in variants}
    ours = dict(newton.PARDISO_FLAGS)
    for _ in range(args.repeat):
        for name, scene in variants.items():
            newton.PARDISO_FLAGS = AS_FILED if name.endswith("as filed") else ours
            try:
                runs[name].append(simulate(scene, compile="fast"))
            finally:
                newton.PARDISO_FLAGS = ours
    return {name: min(rs, key=lambda r: r.stats["wall_time"]) for name, rs in runs.items()}


for disc in ("taylor-hood", "p1-stabilized") if args.discretization == "both" else (args.discretization,):
    base = Scene(tau_ve=200.0, tau_pe=1.0, hold_time=0.2, discretization=disc)
    brinkman = base.replace(tau_vis=args.tau_vis)
    former = brinkman.replace(formulation="reduced", no_slip="strong", wall_layers="none")  # before issue 22
    variants = {"Darcy": base, "Darcy, mixed flux": base.replace(darcy_flux="mixed"), "former, as filed": former,
                "reduced, strong, plain": former, "reduced, Nitsche, plain": former.replace(no_slip="nitsche")}
    if disc == "taylor-hood":  # the five-field system needs Taylor–Hood
        variants["five-field, strong, plain"] = former.replace(formulation="five-field")
        variants["five-field, Nitsche, plain"] = brinkman.replace(formulation="five-field", wall_layers="none")
        variants["default"] = brinkman  # auto: five-field, Nitsche, wall layers where δ is in reach
    runs = fastest_of_rounds(variants)
    ref, filed = runs["reduced, strong, plain"], runs["former, as filed"]
    for name, r in runs.items():
        st = r.stats
        print(f"{disc:14s} {name:27s} {r.scene.resolved_formulation:10s} DOFs {st['ndof']:6d}  Newton "
              f"{st['newton_iterations']:4d} (+ {st.get('chord_iterations', 0)} chord)  wall {st['wall_time']:6.1f} s  "
              f"E_A {r.apparent_modulus:.5f}  wall / former {st['wall_time'] / ref.stats['wall_time']:.2f}  "
              f"/ as filed {st['wall_time'] / filed.stats['wall_time']:.2f}", flush=True)
    d = runs["Darcy"]
    print(f"{disc:14s} ratio former Brinkman/Darcy: DOFs {ref.stats['ndof'] / d.stats['ndof']:.2f}, "
          f"Newton + chord {its(ref) / its(d):.2f}, wall {ref.stats['wall_time'] / d.stats['wall_time']:.2f}")
    m = runs["Darcy, mixed flux"]
    print(f"{disc:14s} ratio mixed/primal Darcy: DOFs {m.stats['ndof'] / d.stats['ndof']:.2f}, "
          f"Newton + chord {its(m) / its(d):.2f}, wall {m.stats['wall_time'] / d.stats['wall_time']:.2f}, "
          f"E_A {100 * (m.apparent_modulus / d.apparent_modulus - 1):+.3f} %")
