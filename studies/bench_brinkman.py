"""Cost of a Brinkman run against the Darcy run of the same scene (issue 4), and of the ways to impose
Brinkman's no-slip against each other (issue 22): strong on the plain mesh (the former default),
Nitsche's on the same mesh, and the default (Nitsche's with wall layers where δ = sqrt(τ_vis/τ_pe) is within
reach: a different mesh).

Prints DOFs, Newton iterations, wall time and their ratios, for both discretizations, run side by side in one
process.  Scene: τ_ve = 200, τ_pe = 1 (regime IV), default mesh, loading + a 0.2 hold.

    python studies/bench_brinkman.py [--tau-vis 1e-6] [--repeat 2]
"""
import argparse

from ngcyto import Scene, simulate

parser = argparse.ArgumentParser()
parser.add_argument("--tau-vis", type=float, default=1e-6)
parser.add_argument("--repeat", type=int, default=2, help="runs of each variant; the fastest counts")
args = parser.parse_args()


def its(r):
    return r.stats["newton_iterations"] + r.stats.get("chord_iterations", 0)


def fastest(scene):
    runs = [simulate(scene, compile="fast") for _ in range(args.repeat)]
    return min(runs, key=lambda r: r.stats["wall_time"])


for disc in ("taylor-hood", "p1-stabilized"):
    base = Scene(tau_ve=200.0, tau_pe=1.0, hold_time=0.2, discretization=disc)
    brinkman = base.replace(tau_vis=args.tau_vis)
    variants = {"Darcy": base, "strong, plain mesh": brinkman.replace(no_slip="strong", wall_layers="none"),
                "Nitsche, plain mesh": brinkman.replace(no_slip="nitsche", wall_layers="none")}
    if brinkman.wall_layer_thicknesses:  # Taylor–Hood only
        variants["Nitsche + wall layers"] = brinkman
    runs = {name: fastest(scene) for name, scene in variants.items()}
    ref = runs["strong, plain mesh"]
    for name, r in runs.items():
        st = r.stats
        print(f"{disc:14s} {name:22s} DOFs {st['ndof']:6d}  Newton {st['newton_iterations']:4d} "
              f"(+ {st.get('chord_iterations', 0)} chord)  wall {st['wall_time']:6.1f} s  E_A {r.apparent_modulus:.5f}  "
              f"wall / strong {st['wall_time'] / ref.stats['wall_time']:.2f}", flush=True)
    d = runs["Darcy"]
    print(f"{disc:14s} ratio strong Brinkman/Darcy: DOFs {ref.stats['ndof'] / d.stats['ndof']:.2f}, "
          f"Newton + chord {its(ref) / its(d):.2f}, wall {ref.stats['wall_time'] / d.stats['wall_time']:.2f}")
