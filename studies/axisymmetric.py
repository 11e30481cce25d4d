# %% [markdown]
# # The bead in three dimensions: axisymmetric against planar (issue 20)
#
# **Questions.** (1) Does E_A converge as the container grows, as a sphere's drag must (Stokes–Kelvin:
# E_A(L) − E_A(∞) ∝ 1/L), where the planar model drifts like 1/ln L?  (2) What do the seven Fig. 5 baselines
# give in 3D beside the planar ones (E_A, labels)?  (3) What does an axisymmetric run cost beside a planar one
# on the same mesh settings?
#
# The axisymmetric scene uses the isotropic network (the coordinate-axis families are not symmetric about the
# pull axis) and the total force on the bead (`bead_force = "total"`); the planar scene the paper's network
# and force.  So the two E_A differ by the network as well as by the geometry: the planar column repeats the
# planar scene with the isotropic network to separate the two.
#
# Run: `python studies/axisymmetric.py [--quick]`; writes `studies/out/axisymmetric*.csv`, `.png`.
# %%
import sys
import time

import numpy as np

from ngcyto import Scene, simulate
from ngcyto.analysis import BASELINE_POINTS, classify
from ngcyto.plotting import subplots
from _headline import output_folder, write_headline  # noqa: E402

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # coarse meshes and short runs (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
TAG = "quick-" if QUICK else ""
OUT = output_folder(out)
MESH = dict(h_bead=0.2, h_far=2.0) if QUICK else dict(h_bead=0.05, h_far=5.0)
SIZES = (10.0, 20.0, 40.0) if QUICK else (10.0, 20.0, 40.0, 80.0, 160.0)
REGIMES = ("II", "V") if QUICK else tuple(BASELINE_POINTS)
AXI = dict(geometry="axisymmetric", network_quadrature=11 if QUICK else 27)

# %% [markdown]
# ## Domain size: E_A(L) at τ_ve = τ_pe = ∞ (elastic, incompressible), hold 0
# %%
size_rows = []
for L in SIZES:
    common = dict(tau_ve=np.inf, tau_pe=np.inf, hold_time=0.0, dt=0.01, output_times=(), domain_size=L,
                  h_bead=MESH["h_bead"], h_far=min(MESH["h_far"], L / 8))
    axi = simulate(Scene(**common, **AXI), compile="fast").apparent_modulus
    planar = simulate(Scene(**common), compile="fast").apparent_modulus
    size_rows.append((L, axi, planar))
    print(f"L = {L:6g}: E_A axisymmetric {axi:.5f}, planar {planar:.5f}", flush=True)
L = np.array([r[0] for r in size_rows])
E3 = np.array([r[1] for r in size_rows])
# E_A(L) = E_inf + b/L fitted to the three largest containers; the residual says whether 1/L is the law
A = np.column_stack([np.ones(3), 1 / L[-3:]])
(E_inf, b), *_ = np.linalg.lstsq(A, E3[-3:], rcond=None)
fit_error = float(np.max(np.abs(A @ [E_inf, b] - E3[-3:])) / E_inf)
print(f"axisymmetric: E_A(inf) = {E_inf:.5f}, b = {b:.4f}; largest deviation from E_inf + b/L: {fit_error:.1e}")
np.savetxt(OUT / f"{TAG}axisymmetric_domain.csv", np.array(size_rows), delimiter=",", header="L,E_A_axi,E_A_planar",
           comments="")

# %% [markdown]
# ## The seven baselines: planar (axes network), planar (isotropic network), axisymmetric
# %%
rows = []
BASE_MESH = dict(h_bead=0.2, h_far=2.0, domain_size=20.0) if QUICK else dict(h_bead=0.1, h_far=5.0, domain_size=40.0)
ISO = dict(network="isotropic", network_quadrature=AXI["network_quadrature"])
for regime in REGIMES:
    tv, tp = BASELINE_POINTS[regime]
    common = dict(tau_ve=tv, tau_pe=tp, hold_time=0.2 if QUICK else 1.0, dt=(0.02 if regime != "I" else 1e-3),
                  output_times=(), hold_dt_growth=1.3, viscoelastic_weight="exact-linear", **BASE_MESH)
    out = dict(regime=regime)
    for name, extra in (("planar", {}), ("planar-isotropic", ISO), ("axisymmetric", AXI)):
        t0 = time.perf_counter()
        r = simulate(Scene(**common, **extra), compile="fast", diagnostics=True)  # classify needs the pressures
        out[f"E_A_{name}"] = r.apparent_modulus
        out[f"label_{name}"] = classify(r)[0]
        out[f"wall_{name}"] = time.perf_counter() - t0
        out[f"ndof_{name}"] = r.stats["ndof"]
    rows.append(out)
    print({k: (round(v, 5) if isinstance(v, float) else v) for k, v in out.items()}, flush=True)
with open(OUT / f"{TAG}axisymmetric_baselines.csv", "w") as fh:
    fh.write(",".join(rows[0]) + "\n")
    for row in rows:
        fh.write(",".join(str(v) for v in row.values()) + "\n")
cost = sum(r["wall_axisymmetric"] for r in rows) / sum(r["wall_planar"] for r in rows)
print(f"wall time axisymmetric / planar over the baselines (same mesh settings, one process): {cost:.2f}")

# %%
fig, ax = subplots(1, 1, figsize=(5, 3.8))
ax.semilogx(L, E3 / E3[-1], "o-", label="axisymmetric (sphere)")
ax.semilogx(L, np.array([r[2] for r in size_rows]) / size_rows[-1][2], "s--", label="planar (disc)")
ax.set_xlabel("container size L (bead diameters)")
ax.set_ylabel("E_A(L) / E_A(largest L)")
ax.legend()
fig.tight_layout()
fig.savefig(OUT / f"{TAG}axisymmetric_domain.png", dpi=110)

# %%
write_headline("axisymmetric", QUICK, sizes=list(L), E_A_axisymmetric=list(E3),
               E_A_planar=[r[2] for r in size_rows], E_inf=E_inf, inverse_L_fit_error=fit_error,
               baselines=rows, cost_ratio=cost)
