# %% [markdown]
# # The seven baseline regimes of Fig. 5 (paper Section 5.1.2)
#
# **Question.** Does one model give the seven rheological responses of Fig. 5 — viscous (I),
# viscoelastic (II), elastic (III), poroelastic (IV), poroviscoelastic (V), compressible elastic (VI)
# and compressible viscoelastic (VII) — and which viscoelastic reading (docs/model.md, note 3) does it?
#
# **Expected** (docs/model.md, "Expected signatures"): I has E_A ≈ 0 and relaxes at once; II relaxes to
# ≈ 0 over O(1); III does not relax; IV relaxes through F_pore only; V faster than II or IV;
# VI and VII have low E_A and p_pore ≈ 0.
#
# For each scene: F, F_sk, F_pore against time (Fig. 5g), the fields p, p_fl, p_pore near the bead at
# t = 0.1 and 0.2 (Fig. 5a–f), E_A with its change under h/2 and Δt/2, the signature metrics and the
# automatic label of `ngcyto.analysis`.  Both arrangements are run; refinement only for the default.
#
# Resolution (full mode): h_bead = 0.025, h_far = 5 with the shear-layer refinement 0.1, fixed
# Δt = 0.00625 (16 loading steps; regime I keeps its Δt = 1e-3 with the exact-linear weight) and hold
# steps growing by 5 % — the midpoint rule needs Δt ≲ 0.006 at τ_pe = 1e-4 (at Δt = 0.025, 0.0125 it
# rings: E_A +2.8 %, +2.4 % per halving; measured in docs/performance.md "Mesh convergence").  The h/2 and Δt/2
# runs stop at the end of loading: E_A (Eq. 45) is a property of the loading phase only.
#
# Run: `python studies/baseline_regimes.py [--quick]` (quick: coarse mesh, short hold, no refinement).
# Writes `studies/out/baseline/`: `forces_<regime>_<arrangement>.png`, `fields_<regime>.png`,
# `baseline.csv`, `baseline.nc` (quick mode: `studies/out/quick-baseline/`).
# %%
import sys
from importlib import resources

from ngcyto.plotting import subplots  # figures without pyplot: the backend is left alone
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from ngcyto import Scene, simulate  # noqa: E402
from ngcyto.analysis import REGIMES, classify  # noqa: E402
from ngcyto.fields import FieldSnapshots  # noqa: E402
from ngcyto.observables import apparent_modulus  # noqa: E402
from _headline import output_folder, write_headline  # noqa: E402

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # coarse meshes and short runs (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
OUT = output_folder(out) / ("quick-baseline" if QUICK else "baseline")  # quick runs never overwrite the full one
OUT.mkdir(parents=True, exist_ok=True)
ARRANGEMENTS = ("maxwell",) if QUICK else ("maxwell", "sls")
REGIME_LIST = ("II", "VI") if QUICK else REGIMES


def baseline(regime: str, arrangement: str) -> Scene:
    s = Scene.from_toml(resources.files("ngcyto") / "scenes" / f"regime-{regime}.toml")
    s = s.replace(viscoelastic_arrangement=arrangement)
    if QUICK:
        s = s.replace(h_bead=0.2, h_far=10.0, hold_time=0.2, dt=0.02 if regime != "I" else 2e-3)
    else:
        s = s.replace(h_bead=0.025, h_far=5.0, layer_refinement=0.1, hold_dt_growth=1.05, dt=6.25e-3 if regime != "I" else s.dt)
    return s


def dt_of(scene: Scene) -> float:
    return scene.time_step(scene.h_bead)


def e_a(result, series: str = "force") -> float:
    return apparent_modulus(result.series["bead_displacement"], result.series[series], result.loading_end)


# %% [markdown]
# ## Runs
# %%
rows = []
for arrangement in ARRANGEMENTS:
    for regime in REGIME_LIST:
        scene = baseline(regime, arrangement)
        snaps = FieldSnapshots((0.1, 0.2))
        r = simulate(scene, compile="fast", callback=snaps, diagnostics=True)  # pressures, force_integral
        label, sig = classify(r)
        row = dict(regime=regime, arrangement=arrangement, label=label, ndof=r.stats["ndof"],
                   nsteps=r.stats["nsteps"], wall_time=r.stats["wall_time"], **sig)
        # F_sk as the plain boundary integral of Eq. 42 instead of the residual functional
        row["E_A_integral"] = e_a(r, "force_integral")
        if arrangement == "maxwell" and not QUICK:
            loading = scene.replace(hold_time=0.0, hold_dt_growth=1.0, output_times=())
            r_h = simulate(loading.replace(h_bead=scene.h_bead / 2, h_far=scene.h_far / 2), compile="fast",
                           diagnostics=True)
            r_t = simulate(loading.replace(dt=dt_of(scene) / 2), compile="fast")
            row["E_A_change_h2"] = (r_h.apparent_modulus - r.apparent_modulus) / r.apparent_modulus
            row["E_A_change_dt2"] = (r_t.apparent_modulus - r.apparent_modulus) / r.apparent_modulus
            row["E_A_integral_change_h2"] = (e_a(r_h, "force_integral") - row["E_A_integral"]) / row["E_A_integral"]
        rows.append(row)
        print({k: (round(v, 5) if isinstance(v, float) else v) for k, v in row.items()}, flush=True)
        fig, ax = subplots(figsize=(5, 3.5))
        ax.plot(r.time, r.force, "k-", label="F")
        ax.plot(r.time, r.force_skeleton, "b--", label="F_sk")
        ax.plot(r.time, r.force_pore, "r-.", label="F_pore")
        ax.axvline(r.time[r.loading_end], color="0.7", lw=0.8)
        ax.set_xlabel("t*")
        ax.set_ylabel("force per unit bead surface")
        ax.set_title(f"regime {regime} ({arrangement}): label {label}, E_A = {r.apparent_modulus:.4g}")
        ax.legend()
        fig.tight_layout()
        fig.savefig(OUT / f"forces_{regime}_{arrangement}.png", dpi=110)
        if arrangement == "maxwell":
            snaps.plot(OUT / f"fields_{regime}.png", title=f"regime {regime}: tau_ve={scene.tau_ve:g}, "
                                                           f"tau_pe={scene.tau_pe:g}")

# %% [markdown]
# ## Table
# %%
keys = sorted({k for row in rows for k in row})
with open(OUT / "baseline.csv", "w") as fh:
    fh.write(",".join(keys) + "\n")
    for row in rows:
        fh.write(",".join(str(row.get(k, "")) for k in keys) + "\n")
ds = xr.Dataset({k: ("case", [row.get(k, np.nan) for row in rows]) for k in keys if k not in ("regime", "arrangement", "label")},
                coords={"regime": ("case", [r["regime"] for r in rows]),
                        "arrangement": ("case", [r["arrangement"] for r in rows]),
                        "label": ("case", [r["label"] for r in rows])})
ds.to_netcdf(OUT / "baseline.nc")
print(f"{'regime':6s} {'arr':8s} {'label':5s} {'E_A':>9s} {'relaxed':>8s} {'sk_rel':>7s} {'p_pore/p':>8s} "
      f"{'p_fl/p':>7s} {'dE h/2':>8s} {'dE dt/2':>8s}")
for row in rows:
    print(f"{row['regime']:6s} {row['arrangement']:8s} {row['label']:5s} {row['apparent_modulus']:9.5f} "
          f"{row['fraction_relaxed']:8.3f} {row['skeleton_relaxed']:7.3f} {row['pore_pressure_ratio']:8.3f} "
          f"{row['fluid_pressure_ratio']:7.3f} {row.get('E_A_change_h2', np.nan):8.4f} {row.get('E_A_change_dt2', np.nan):8.4f}")

# %%
write_headline("baseline_regimes", QUICK, labels={f"{r['regime']}/{r['arrangement']}": r["label"] for r in rows},
               apparent_modulus={f"{r['regime']}/{r['arrangement']}": r["apparent_modulus"] for r in rows})
