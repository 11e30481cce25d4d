# %% [markdown]
# # Benchmark: adaptive steps against the paper's rule (Eq. 41) for fast-relaxing skeletons
#
# For τ_ve ≤ 1e-2 Eq. 41 gives Δt = 0.01 τ_ve: 1000 loading steps at τ_ve = 1e-2, 10⁴ at 1e-3.
# Side by side in one run, on the same mesh: the paper's rule (paper weight, as published),
# `dt = "adaptive"` (tolerance 1e-3, exact-linear weight), and in the first case the paper's rule
# with the exact-linear weight.  Printed: steps, Newton iterations (linearized + chord), wall time, E_A and F at the end
# of the hold, the E_A difference against the paper's rule, and the speed-up.  Target (issue 6): ≥ 10× faster at the
# same E_A (≤ 1 %).
#
# Run: `python studies/bench_adaptive.py [--quick]` (default mesh, hold 0.1; --quick: coarse mesh).
# %%
import sys
import time

from ngcyto import Scene, simulate

QUICK = "--quick" in sys.argv
mesh = dict(domain_size=20.0, h_bead=0.25, h_far=5.0) if QUICK else {}
cases = [(1e-2, 5e3), (1e-2, 1.0)]
print(f"{'tau_ve':>7} {'tau_pe':>7} {'stepping':>22} {'steps':>6} {'Newton':>6} {'wall s':>7} {'E_A':>11} "
      f"{'F_end':>11} {'dE_A %':>7} {'speed-up':>8}")
for tv, tp in cases:
    base = Scene(tau_ve=tv, tau_pe=tp, hold_time=0.1, output_times=(), **mesh)
    runs = {"paper (Eq. 41)": base, "adaptive 1e-3": base.replace(dt="adaptive", viscoelastic_weight="exact-linear")}
    if tp == cases[0][1]:  # separates the weight's share of the difference from the steps'
        runs["paper, exact-linear"] = base.replace(viscoelastic_weight="exact-linear")
    ref = None
    for name, sc in runs.items():
        t0 = time.perf_counter()
        r = simulate(sc, compile="fast")
        wall = time.perf_counter() - t0
        if ref is None:
            ref = (r, wall)
        dE = 100 * (r.apparent_modulus / ref[0].apparent_modulus - 1)
        print(f"{tv:7.0e} {tp:7.0e} {name:>22} {r.stats['nsteps']:6d} {r.stats['newton_iterations'] + r.stats.get('chord_iterations', 0):6d} {wall:7.1f} "
              f"{r.apparent_modulus:11.4e} {r.force[-1]:11.4e} {dE:+7.2f} {ref[1] / wall:7.1f}x", flush=True)
