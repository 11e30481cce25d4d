"""Benchmark (issue 35 item 4): how far the default planar scene's E_A is from its own mesh halved, and what each
mesh size buys at what cost.

For τ_ve = 200 and each τ_pe, the default scene and variants of its mesh, one after another in this process:
  * "halved" — every size halved (h_bead, h_far and the shear lines' growth rate layer_refinement);
  * one size halved at a time (h_far, h_bead, layer_refinement);
  * "quartered" (with --quartered: the extrapolation's third mesh, ~7× the cost).
Reported: E_A, its change against the default, wall time and its ratio to the default's, DOFs.

Run: python studies/bench_default_mesh.py [--tau-pe 5e3,1e-2,1,1e-4] [--quartered]
"""
import sys
import time

from ngcyto import Scene, simulate

TAU_PE = [float(v) for v in (sys.argv[sys.argv.index("--tau-pe") + 1].split(",") if "--tau-pe" in sys.argv
                             else ("5e3", "1e-2", "1", "1e-4"))]
VARIANTS = {"default": {}, "halved": dict(h_bead=0.025, h_far=5.0, layer_refinement=0.05),
            "h_far 5": dict(h_far=5.0), "h_bead 0.025": dict(h_bead=0.025), "layer 0.05": dict(layer_refinement=0.05)}
if "--quartered" in sys.argv:
    VARIANTS["quartered"] = dict(h_bead=0.0125, h_far=2.5, layer_refinement=0.025)


def main() -> None:
    print("| τ_pe | mesh | E_A | change | wall s | × default | DOFs |")
    print("|---:|---|---:|---:|---:|---:|---:|")
    for tau_pe in TAU_PE:
        ref = None
        for name, sizes in VARIANTS.items():
            start = time.perf_counter()
            r = simulate(Scene(tau_ve=200.0, tau_pe=tau_pe, output_times=(), **sizes))
            wall = time.perf_counter() - start
            ref = ref or (r.apparent_modulus, wall)
            print(f"| {tau_pe:g} | {name} | {r.apparent_modulus:.6f} | {r.apparent_modulus / ref[0] - 1:+.2%} | "
                  f"{wall:.1f} | {wall / ref[1]:.2f} | {r.stats['ndof']} |", flush=True)


if __name__ == "__main__":
    main()
