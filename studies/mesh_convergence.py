# %% [markdown]
# # Mesh convergence of E_A at α = 1.012: shear layers and the skeleton force (issues 3, 5, 6)
#
# **Question.** Why did E_A converge slowly under refinement (≈ 2 % per halving of h at the old
# default mesh), and what fixes it?
#
# **Two causes, two fixes** (both switchable, both measured here; the residual F_sk is the default, the
# layer refinement is set by the "standard" and "publication" presets):
#
# 1. The network's shear stiffness along the filament axes (1 − 1/α ≈ 0.012 c) is two orders below its
#    axial stiffness, so the moving bead drags a thin shear layer along the filaments tangent to it,
#    y = ±a, far into the domain.  Netgen's grading coarsens the mesh away from the bead and the layer is
#    under-resolved there: `layer_refinement = 0.1` restricts the element size along y = ±a to
#    h_bead + 0.1 |x| (`layer_refinement = 0` is the plain grading).
# 2. F_sk of Eq. 42 as a boundary integral of the stress is only as good as the gradient trace of u_h at
#    the bead, which is singular where the layers start; as the residual functional weighted by (1 − φ)
#    (`force_skeleton`, the default) it converges like the energy.  `force_integral` keeps the plain
#    boundary-integral F for comparison.
#
# Loading only (E_A of Eq. 45 is a property of the loading phase), 10 uniform steps, regimes III
# (incompressible), V (poroviscoelastic) and VI (drained), h_bead = 0.1, 0.05, 0.025, 0.0125 with
# h_far = 10, 10, 5, 2.5.
#
# Run: `python studies/mesh_convergence.py [--quick]`; writes `studies/out/mesh_convergence.{csv,png}`.
# %%
import sys
import time

from ngcyto.plotting import subplots  # figures without pyplot: the backend is left alone
import numpy as np  # noqa: E402

from ngcyto import Scene, simulate  # noqa: E402
from ngcyto.analysis import BASELINE_POINTS  # noqa: E402
from ngcyto.observables import apparent_modulus  # noqa: E402
from _headline import output_folder, write_headline  # noqa: E402

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # coarse meshes and short runs (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
TAG = "quick-" if QUICK else ""
OUT = output_folder(out)
OUT.mkdir(parents=True, exist_ok=True)
REGIMES = ("III",) if QUICK else ("III", "V", "VI")
MESHES = [(0.2, 5.0), (0.1, 5.0)] if QUICK else [(0.1, 10.0), (0.05, 10.0), (0.025, 5.0), (0.0125, 2.5)]
LAYERS = (0.0, 0.1)
SERIES = {"force": "F (residual F_sk)", "force_integral": "F (boundary-integral F_sk)",
          "force_reaction": "mixture reaction"}
base = dict(hold_time=0.0, dt=0.01, output_times=(), domain_size=20.0 if QUICK else 100.0)

# %%
rows = []
for regime in REGIMES:
    tv, tp = BASELINE_POINTS[regime]
    for layer in LAYERS:
        for h_bead, h_far in MESHES:
            t0 = time.perf_counter()
            r = simulate(Scene(tau_ve=tv, tau_pe=tp, h_bead=h_bead, h_far=h_far, layer_refinement=layer, **base),
                         compile="fast", diagnostics=True)  # force_integral
            row = dict(regime=regime, layer_refinement=layer, h_bead=h_bead, h_far=h_far, ndof=r.stats["ndof"],
                       wall_s=time.perf_counter() - t0)
            for key in SERIES:
                row[key] = apparent_modulus(r.series["bead_displacement"], r.series[key], r.loading_end)
            rows.append(row)
            print({k: (round(v, 6) if isinstance(v, float) else v) for k, v in row.items()}, flush=True)

# %% [markdown]
# ## Change per halving of h
# %%
keys = list(rows[0])
with open(OUT / f"{TAG}mesh_convergence.csv", "w") as fh:
    fh.write(",".join(keys) + "\n")
    for row in rows:
        fh.write(",".join(str(row[k]) for k in keys) + "\n")
print(f"\n{'regime':<7}{'layers':<8}{'series':<16}{'E_A per mesh':<44}{'change per halving, %'}")
for regime in REGIMES:
    for layer in LAYERS:
        sel = [r for r in rows if r["regime"] == regime and r["layer_refinement"] == layer]
        for key in SERIES:
            v = np.array([r[key] for r in sel])
            ch = 100 * np.diff(v) / v[:-1]
            print(f"{regime:<7}{layer:<8}{key:<16}{' '.join(f'{x:.5f}' for x in v):<44}"
                  f"{' '.join(f'{c:+.2f}' for c in ch)}")

fig, axs = subplots(1, len(REGIMES), figsize=(4.2 * len(REGIMES), 3.8), squeeze=False)
for ax, regime in zip(axs[0], REGIMES):
    for layer, ls in zip(LAYERS, ("--", "-")):
        sel = [r for r in rows if r["regime"] == regime and r["layer_refinement"] == layer]
        h = [r["h_bead"] for r in sel]
        for key, color in zip(("force", "force_integral"), ("k", "r")):
            ax.plot(h, [r[key] for r in sel], ls, color=color, marker="o", ms=4,
                    label=f"{SERIES[key]}, layer_refinement={layer}")
    ax.set_xscale("log")
    ax.set_xlabel("h_bead (h_far refined with it)")
    ax.set_ylabel("E_A")
    ax.set_title(f"regime {regime}", fontsize=10)
axs[0][0].legend(fontsize=6)
fig.tight_layout()
fig.savefig(OUT / f"{TAG}mesh_convergence.png", dpi=120)
print(f"wrote {OUT / f'{TAG}mesh_convergence.csv'}, {OUT / f'{TAG}mesh_convergence.png'}")

# %%
write_headline("mesh_convergence", QUICK, rows=rows)
