# %% [markdown]
# # Three triangular cycles: hysteresis loops, dissipated energy and peak force per cycle (issue 37 item 6)
#
# **Question.** The FEniCS cytoplasm model of other groups drives three out-and-back cycles.  What do the loops of
# the poroviscoelastic regime V look like beside an elastic (III) and a viscous (I) scene — how much of the work
# done on the bead is dissipated in each cycle, and does the peak force change from cycle to cycle?
#
# **Method.** `loading = "cycles"` (amplitude 0.05 a at unit speed, three cycles: out to 0.05 in 0.05 a/V and back),
# the total force on the bead (what a trap measures).  Per cycle (`result.protocol_summary`): the work ∮ F dx done on
# the bead over the cycle — the bead returns to x = 0, so this is what the medium dissipated or stored over the cycle
# — and the peak force.  Each cycle's work is reported over the elastic work of the loading, ½ F_peak A of the first
# cycle (a loss fraction), and repeated at half the time step to show it has converged in Δt.
#
# **Expected.** The second law: no cycle does negative work on the medium.  Regime III (τ_ve = 200, τ_pe = 1e4) is
# elastic over the cycles: its loop closes (loss fraction ≈ 0) and the peak force repeats.  Regime I (τ_ve = 1e-3) is
# a viscous fluid at this speed: the force follows the velocity, a loop of area ≈ 2·F·2A, the loss fraction ≈ 4.  In
# regime V (τ_ve = τ_pe = 1, cycles 0.1 a/V long) the branch relaxes partly within a cycle: a loop in between, and a
# peak force that falls from the first cycle (the branch starts unstrained) to the later ones.
#
# Run: `python studies/cycles_regimes.py [--quick]` (quick: regimes III and V on a coarse mesh).  Writes
# `studies/out/cycles-regimes/`: `loops.png`, `cycles.csv` (quick mode: `studies/out/quick-cycles-regimes/`).
# %%
import sys
from importlib import resources

import numpy as np

from ngcyto import Scene, simulate
from ngcyto.plotting import subplots  # figures without pyplot: the backend is left alone
from ngcyto.settings import FIELDS
from _headline import output_folder, write_headline

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # a coarse mesh and two regimes (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
OUT = output_folder(out) / ("quick-cycles-regimes" if QUICK else "cycles-regimes")
OUT.mkdir(parents=True, exist_ok=True)
REGIMES = ("III", "V") if QUICK else ("I", "III", "V")
AMPLITUDE, CYCLES = 0.05, 3
DT = 0.0025  # 20 steps a stroke; halved for the convergence check
MESH = dict(h_bead=0.2, h_far=10.0) if QUICK else {}


def regime_scene(regime: str, dt: float) -> Scene:
    s = Scene.from_toml(resources.files("ngcyto") / "scenes" / f"regime-{regime}.toml")
    ramp = {k: FIELDS[k][1].default for k in ("hold_time", "displacement")}  # the ramp's: not a cycle's
    return s.replace(**ramp).replace(loading="cycles", amplitude=AMPLITUDE, cycles=CYCLES, dt=dt, output_times=(),
                                     bead_force="total", **MESH)


# %% [markdown]
# ## Runs
# %%
runs, summary = {}, {}
for regime in REGIMES:
    per_dt = {}
    for dt in (DT, DT / 2):
        r = simulate(regime_scene(regime, dt), compile="fast")
        per_dt[dt] = r
    r, fine = per_dt[DT], per_dt[DT / 2]
    ps, ps_fine = r.protocol_summary, fine.protocol_summary
    work, peak = np.array(ps["cycle_dissipated_energy"]), np.array(ps["cycle_peak_force"])
    elastic = 0.5 * peak[0] * AMPLITUDE
    change = float(np.max(np.abs(np.array(ps_fine["cycle_dissipated_energy"]) - work)) / max(np.max(np.abs(work)),
                                                                                               1e-300))
    runs[regime] = r
    summary[regime] = dict(work=work.tolist(), peak=peak.tolist(), loss_fraction=(work / elastic).tolist(),
                           peak_ratio=float(peak[-1] / peak[0]), work_change_half_dt=change)
    print(f"regime {regime}: work per cycle {np.array2string(work, precision=4)}, loss fraction "
          f"{np.array2string(work / elastic, precision=3)}, peak force {np.array2string(peak, precision=4)} "
          f"(last/first {peak[-1] / peak[0]:.3f}); the work changes by {change:.2e} at half the step", flush=True)

with open(OUT / "cycles.csv", "w") as fh:
    fh.write("regime,time,bead_displacement,force\n")
    for regime, r in runs.items():
        for row in zip(r.time, r.bead_displacement, r.force):
            fh.write(f"{regime},{row[0]},{row[1]},{row[2]}\n")

# %% [markdown]
# ## Loops
# %%
fig, axes = subplots(1, len(REGIMES), figsize=(4.2 * len(REGIMES), 3.8))
period = 2 * AMPLITUDE
for ax, (regime, r) in zip(np.atleast_1d(axes), runs.items()):
    t, x, f = r.time, r.bead_displacement, r.force
    for c in range(CYCLES):
        m = (t >= c * period - 1e-12) & (t <= (c + 1) * period + 1e-12)
        ax.plot(x[m], f[m], label=f"cycle {c + 1}: loss {summary[regime]['loss_fraction'][c]:.2f}")
    ax.set(xlabel="bead displacement [a]", ylabel="total force [π a² c]", title=f"regime {regime}")
    ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(OUT / "loops.png", dpi=120)

# %% [markdown]
# ## Headline
# %%
write_headline("cycles_regimes", QUICK, amplitude=AMPLITUDE, cycles=CYCLES, dt=DT, regimes=summary)
