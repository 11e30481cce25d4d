"""Cost of a Brinkman run against the Darcy run of the same scene (issue 4).

Prints DOFs, Newton iterations, wall time and their ratios, for both discretizations, run side by
side.  Scene: τ_ve = 200, τ_pe = 1 (regime IV), default mesh, loading + a 0.2 hold.

    python studies/bench_brinkman.py [--tau-vis 1e-6]
"""
import argparse

from ngcyto import Scene, simulate

parser = argparse.ArgumentParser()
parser.add_argument("--tau-vis", type=float, default=1e-6)
args = parser.parse_args()
def its(r):
    return r.stats["newton_iterations"] + r.stats.get("chord_iterations", 0)


for disc in ("taylor-hood", "p1-stabilized"):
    base = Scene(tau_ve=200.0, tau_pe=1.0, hold_time=0.2, discretization=disc)
    d = simulate(base, compile="fast")
    b = simulate(base.replace(tau_vis=args.tau_vis), compile="fast")
    for name, r in (("Darcy", d), (f"Brinkman {args.tau_vis:g}", b)):
        st = r.stats
        print(f"{disc:14s} {name:16s} DOFs {st['ndof']:6d}  Newton {st['newton_iterations']:4d} "
              f"(+ {st.get('chord_iterations', 0)} chord)  "
              f"wall {st['wall_time']:6.1f} s  E_A {r.apparent_modulus:.5f}")
    print(f"{disc:14s} ratio Brinkman/Darcy: DOFs {b.stats['ndof'] / d.stats['ndof']:.2f}, "
          f"Newton + chord {its(b) / its(d):.2f}, "
          f"wall {b.stats['wall_time'] / d.stats['wall_time']:.2f}")
