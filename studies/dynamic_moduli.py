# %% [markdown]
# # The seven regimes in frequency space: G′(f), G″(f) (issue 37)
#
# **Question.** Active microrheology drives the bead sinusoidally and reports G′ and G″.  Where do the paper's
# seven baseline scenes (Fig. 5) sit in frequency space — which are solid-like (G′ > G″), which liquid-like, and
# where do they cross over?
#
# **Expected.** With the Maxwell arrangement (the skeleton stress is the branch alone) and no pore flow, one branch
# gives G′ = θG (ωτ)²/(1 + (ωτ)²), G″ = θG ωτ/(1 + (ωτ)²): liquid-like (G″ > G′) below the crossover ωτ_ve = 1,
# i.e. f = 1/(2π τ_ve), solid-like above.  Regime III (τ_ve = 200) is then solid-like at every frequency run here;
# regime I (τ_ve = 1e-3) liquid-like; II and V cross near f ≈ 0.16.  Pore flow (finite τ_pe) adds a poroelastic
# dissipation near f ~ 1/τ_pe (IV, V), and the compressible scenes (VI, VII: drained, τ_pe = 1e-4) lose the
# undrained stiffness.
#
# Each point is `loading = "oscillation"` (amplitude 0.005, 40 steps per period, `periods` periods; the transient
# skipped by convergence, `ngcyto.loading.Oscillation.summarize`) with the total force on the bead (what a trap
# measures), G′ and G″ calibrated by the elastic pull on the same mesh (docs/user-guide.md "Cycles and
# oscillation").  Where a branch relaxes within a step (τ_ve ≪ Δt: regime I) the step's Maxwell stress is that of
# the step's mean strain rate, half a step behind: a phase error ωΔt/2, so G′ of a liquid reads G″·π/40 here
# (it halves with Δt; measured 1.46e-6, 7.3e-7, 3.6e-7 at 40, 80, 160 steps per period, G″ 1.86e-5).
#
# **Cross-check.** Where linear response holds, the ramp-and-hold carries the same information: with the relaxed
# stiffness K∞ = F(t_end)/D and F_Δ(t) = F(t) − K∞ x(t) (which decays to 0 in the hold), Boltzmann superposition
# gives the dynamic stiffness K*(ω) = K∞ + (iω)² F̂_Δ(ω) / (V (1 − e^(−iω t_r))) for a ramp of duration t_r at speed V
# (F̂_Δ exact for F_Δ linear between the steps).  A ramp of 0.005 a (the oscillation's amplitude) held for
# `FT_HOLD` = 20 is run for the regimes whose relaxation is over by then (τ_ve ≤ 1; τ_pe either ≤ 1 or ≫ the hold,
# the latter frozen over it: an error of order 1/(ω τ_pe)), and G*(ω) = K*(ω)/k with the oscillation's calibration k
# is compared with the oscillation's at every frequency.
#
# Run: `python studies/dynamic_moduli.py [--quick]` (quick: regimes I–III and V, three frequencies, a coarse mesh).
# Writes `studies/out/dynamic-moduli/`: `moduli.png`, `moduli.csv` (quick mode: `studies/out/quick-dynamic-moduli/`).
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
quick = "--quick" in sys.argv  # coarse meshes and few points (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
OUT = output_folder(out) / ("quick-dynamic-moduli" if QUICK else "dynamic-moduli")
OUT.mkdir(parents=True, exist_ok=True)
REGIMES = ("I", "II", "III", "V") if QUICK else ("I", "II", "III", "IV", "V", "VI", "VII")
FREQUENCIES = (0.03, 0.3, 3.0) if QUICK else tuple(float(f) for f in np.geomspace(0.01, 100.0, 9))
PERIODS = 4 if QUICK else 5


def scene_at(regime: str, f: float) -> Scene:
    s = Scene.from_toml(resources.files("ngcyto") / "scenes" / f"regime-{regime}.toml")
    ramp = {k: FIELDS[k][1].default for k in ("hold_time", "displacement")}  # the ramp's: not an oscillation's
    # the total force on the bead, as a trap measures it: the paper's φ-weighted split F_sk + F_pore (model note 7)
    # is not a force balance, and its phase is not a modulus's (in regime V at f = 0.03 its G′ came out negative,
    # −3e-5 against G″ 9e-4, converged in Δt; the total force's is 4e-4)
    s = s.replace(**ramp, loading="oscillation", amplitude=0.005, frequency=f, periods=PERIODS, dt=1 / (40 * f),
                  viscoelastic_weight="exact-linear", output_times=(), bead_force="total")
    return s.replace(h_bead=0.2, h_far=10.0) if QUICK else s.replace(h_bead=0.1, h_far=10.0)


# %% [markdown]
# ## Runs
# %%
rows = []
for regime in REGIMES:
    for f in FREQUENCIES:
        r = simulate(scene_at(regime, f), compile="fast")
        ps = r.protocol_summary
        rows.append(dict(regime=regime, frequency=f, G1=r.storage_modulus, G2=r.loss_modulus,
                         tan_delta=r.loss_tangent, transient=ps["transient_periods"],
                         converged=ps["oscillation_converged"], calibration=ps["calibration"]))
        print(f"{regime:>4} f={f:<8.3g} G'={r.storage_modulus:.4g} G''={r.loss_modulus:.4g} "
              f"tan d={r.loss_tangent:.3g} (transient {ps['transient_periods']}, converged {ps['oscillation_converged']})",
              flush=True)

with open(OUT / "moduli.csv", "w") as fh:
    fh.write("regime,frequency,storage_modulus,loss_modulus,loss_tangent,transient_periods,converged\n")
    for row in rows:
        fh.write(f"{row['regime']},{row['frequency']},{row['G1']},{row['G2']},{row['tan_delta']},{row['transient']},"
                 f"{row['converged']}\n")

# %% [markdown]
# ## Cross-check: the Fourier transform of the ramp-and-hold
# %%
FT_HOLD, FT_TRAVEL = 20.0, 0.005
FT_REGIMES = [reg for reg in REGIMES if reg in ("I", "II", "V", "VII")]  # relaxed within FT_HOLD (see above)


def transform_piecewise_linear(t: np.ndarray, g: np.ndarray, omega: float) -> complex:
    """∫ g(t) e^(−iωt) dt over the samples, g linear between them (exact for that g)."""
    s = -1j * omega
    t0, t1, g0, g1 = t[:-1], t[1:], g[:-1], g[1:]
    m = (g1 - g0) / (t1 - t0)
    return complex(np.sum(np.exp(s * t1) * (g1 / s - m / s ** 2) - np.exp(s * t0) * (g0 / s - m / s ** 2)))


ft_difference, ft_rows = {}, []
for regime in FT_REGIMES:
    ramp_scene = scene_at(regime, 1.0).replace(loading="ramp-hold", amplitude=FIELDS["amplitude"][1].default,
                                               frequency=FIELDS["frequency"][1].default,
                                               periods=FIELDS["periods"][1].default, displacement=FT_TRAVEL,
                                               hold_time=FT_HOLD, dt="adaptive")
    r = simulate(ramp_scene, compile="fast")
    t, x, F = r.time, r.bead_displacement, r.force
    K_inf = F[-1] / x[-1]
    worst = 0.0
    for f in FREQUENCIES:
        w = 2 * math.pi * f
        K = K_inf + (1j * w) ** 2 * transform_piecewise_linear(t, F - K_inf * x, w) / (1 - np.exp(-1j * w * FT_TRAVEL))
        row = next(q for q in rows if q["regime"] == regime and q["frequency"] == f)
        G_ft, G_osc = K / row["calibration"], complex(row["G1"], row["G2"])
        worst = max(worst, abs(G_ft - G_osc) / abs(G_osc))
        ft_rows.append(dict(regime=regime, frequency=f, G1=G_ft.real, G2=G_ft.imag))
        print(f"{regime:>4} f={f:<8.3g} from the ramp-and-hold: G'={G_ft.real:.4g} G''={G_ft.imag:.4g} "
              f"(|difference| / |G*| {abs(G_ft - G_osc) / abs(G_osc):.2e})", flush=True)
    ft_difference[regime] = worst

# %% [markdown]
# ## G′ and G″ against frequency
# %%
fig, (ax, ax2) = subplots(1, 2, figsize=(10, 4))
colors = dict(zip(("I", "II", "III", "IV", "V", "VI", "VII"), ("C0", "C1", "C2", "C3", "C4", "C5", "C6")))
crossover = {}
for regime in REGIMES:
    mine = [r for r in rows if r["regime"] == regime]
    f = np.array([r["frequency"] for r in mine])
    g1, g2 = np.array([r["G1"] for r in mine]), np.array([r["G2"] for r in mine])
    ax.loglog(f, np.abs(g1), "-o", color=colors[regime], ms=3, label=f"{regime} G'")
    ax.loglog(f, np.abs(g2), "--", color=colors[regime], label=f"{regime} G''")
    ax2.semilogx(f, g2 / g1, "-o", color=colors[regime], ms=3, label=regime)
    ft = [q for q in ft_rows if q["regime"] == regime]
    if ft:  # the ramp-and-hold's transform: crosses on the oscillation's curves
        ax.loglog([q["frequency"] for q in ft], [abs(q["G1"]) for q in ft], "x", color=colors[regime], ms=5)
        ax.loglog([q["frequency"] for q in ft], [abs(q["G2"]) for q in ft], "+", color=colors[regime], ms=6)
    tan = np.log(g2 / g1)
    change = np.nonzero(np.sign(tan[:-1]) != np.sign(tan[1:]))[0]
    if change.size:  # log-linear interpolation of the first crossing tan δ = 1
        i = int(change[0])
        lf = np.log(f[i]) + (np.log(f[i + 1]) - np.log(f[i])) * tan[i] / (tan[i] - tan[i + 1])
        crossover[regime] = float(np.exp(lf))
ax.set(xlabel="frequency f [V/a]", ylabel="G', G'' [c]")
ax.set_title("G' (solid), G'' (dashed); x, +: from the ramp-and-hold", fontsize=8)
ax2.axhline(1.0, color="k", lw=0.5)
ax2.set(xlabel="frequency f [V/a]", ylabel="tan delta = G''/G'", yscale="log", title="loss tangent")
ax.legend(fontsize=6, ncol=2)
ax2.legend(fontsize=7)
fig.tight_layout()
fig.savefig(OUT / "moduli.png", dpi=120)
print("crossovers (tan delta = 1):", crossover)

# %% [markdown]
# ## Headline
# %%
by = {(r["regime"], r["frequency"]): r for r in rows}
write_headline("dynamic_moduli", QUICK, frequencies=list(FREQUENCIES), regimes=list(REGIMES),
               tan_delta={reg: [by[reg, f]["tan_delta"] for f in FREQUENCIES] for reg in REGIMES},
               storage={reg: [by[reg, f]["G1"] for f in FREQUENCIES] for reg in REGIMES},
               converged=all(r["converged"] for r in rows), crossover=crossover, ft_difference=ft_difference,
               maxwell_crossover={reg: 1 / (2 * math.pi * Scene.from_toml(
                   resources.files("ngcyto") / "scenes" / f"regime-{reg}.toml").tau_ve) for reg in REGIMES})
