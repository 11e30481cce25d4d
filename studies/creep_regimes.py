# %% [markdown]
# # Creep under a held force in the seven regimes (issue 37 item 6)
#
# **Question.** Magnetic tweezers hold a force on the bead and record its path.  How does each of the paper's
# seven baseline scenes (Fig. 5) creep — which stop (solid-like), which flow on (liquid-like), and what does the
# pore fluid add?
#
# **Method.** Each regime's scene first runs the paper's ramp (to 0.05 a at unit speed) with the total force on
# the bead; its force at the end of that ramp, F₀, is then held (`loading = "creep"`, `creep_force = F₀`,
# `creep_ramp = 0.05`, `hold_time = HOLD`): the same force history for the first 0.05, then a held force instead of a
# held position.  The creep compliance J(t) = k x(t)/F (k: the elastic calibration E_A/G of the same mesh,
# `result.creep_compliance`) is plotted over t after the ramp, beside x(t)/x(0.05).
#
# **Expected.** The Maxwell arrangement's skeleton is a Maxwell fluid: with τ_ve ≪ the hold (I, II, V) the bead
# flows on at a speed ∝ F/(θ G τ_ve); with τ_ve = 200 (III, IV) it is an elastic solid over the hold and stops;
# pore flow (IV, V) adds a poroelastic creep near t ~ τ_pe, and the drained, compressible scenes (VI, VII) creep
# by the volume change as the fluid leaves.
#
# Run: `python studies/creep_regimes.py [--quick]` (quick: regimes I, III and V on a coarse mesh).  Writes
# `studies/out/creep-regimes/`: `creep.png`, `creep.csv` (quick mode: `studies/out/quick-creep-regimes/`).
# %%
import math
import sys
from importlib import resources

import numpy as np

from ngcyto import Scene, simulate
from ngcyto.plotting import subplots  # figures without pyplot: the backend is left alone
from ngcyto.settings import FIELDS
from _headline import output_folder, write_headline

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # a coarse mesh and three regimes (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
OUT = output_folder(out) / ("quick-creep-regimes" if QUICK else "creep-regimes")
OUT.mkdir(parents=True, exist_ok=True)
REGIMES = ("I", "III", "V") if QUICK else ("I", "II", "III", "IV", "V", "VI", "VII")
RAMP, HOLD = 0.05, 0.3 if QUICK else 0.5
MESH = dict(h_bead=0.2, h_far=10.0) if QUICK else {}


def regime_scene(regime: str) -> Scene:
    s = Scene.from_toml(resources.files("ngcyto") / "scenes" / f"regime-{regime}.toml")
    ramp = {k: FIELDS[k][1].default for k in ("hold_time", "displacement")}
    return s.replace(**ramp).replace(displacement=RAMP, hold_time=HOLD, dt=0.005, output_times=(),
                                     bead_force="total", **MESH)


# %% [markdown]
# ## Runs
# %%
curves = {}
for regime in REGIMES:
    driven = simulate(regime_scene(regime), compile="fast")
    F0 = float(driven.force[driven.loading_end])
    creep_scene = regime_scene(regime).replace(displacement=FIELDS["displacement"][1].default, loading="creep",
                                               creep_force=F0, creep_ramp=RAMP)
    r = simulate(creep_scene, compile="fast")
    curves[regime] = (r.time, r.bead_displacement, r.creep_compliance, F0, r.loading_end)
    x = r.bead_displacement
    print(f"regime {regime}: F0 = {F0:.4g}; x at the end of the force ramp {x[r.loading_end]:.4g} (the driven ramp's "
          f"0.05), at the end {x[-1]:.4g} (x {x[-1] / x[r.loading_end]:.3g}); J end {r.creep_compliance[-1]:.4g}",
          flush=True)

with open(OUT / "creep.csv", "w") as fh:
    fh.write("regime,time,bead_displacement,creep_compliance\n")
    for regime, (t, x, J, _, _) in curves.items():
        for row in zip(t, x, J):
            fh.write(f"{regime},{row[0]},{row[1]},{row[2]}\n")

# %% [markdown]
# ## Creep curves
# %%
fig, (ax, ax2) = subplots(1, 2, figsize=(10, 4))
for regime, (t, x, J, _, n) in curves.items():
    held = slice(n, None)
    ax.plot(t[held], x[held] / x[n], label=regime)
    ax2.loglog(t[held][1:] - RAMP, J[held][1:], label=regime)
ax.set(xlabel="time [a/V]", ylabel="x(t) / x(end of the force ramp)", title="bead travel under the held force")
ax2.set(xlabel="time after the ramp [a/V]", ylabel="J(t) [1/c]", title="creep compliance")
ax.legend(title="regime", fontsize=7)
ax2.legend(title="regime", fontsize=7)
fig.tight_layout()
fig.savefig(OUT / "creep.png", dpi=120)

# %% [markdown]
# ## Headline
# %%
growth = {reg: float(x[-1] / x[n]) for reg, (t, x, J, F0, n) in curves.items()}
loaded = {reg: float(x[n] / RAMP) for reg, (t, x, J, F0, n) in curves.items()}
write_headline("creep_regimes", QUICK, hold=HOLD, growth=growth, travel_at_ramp_end_over_ramp=loaded,
               compliance_end={reg: float(c[2][-1]) for reg, c in curves.items()})
