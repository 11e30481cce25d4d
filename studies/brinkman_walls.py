# %% [markdown]
# # Brinkman's no-slip walls: the Darcy limit and the convergence of the viscous correction (issue 22)
#
# **Questions.** (1) As τ_vis → 0, does the Brinkman bead pull join Darcy's on the default mesh, with the
# no-slip condition imposed strongly and by Nitsche's method?  (2) Is E_A(τ_vis) converged under h/2 — with
# and without the wall layers that resolve δ = sqrt(τ_vis/τ_pe) at the bead, and in the reduced form and the
# five-field system (the default, ``formulation = "auto"``)?
#
# The viscous correction is E_A / E_A(Darcy) − 1 with Darcy run on the same mesh (the wall layers included)
# and in the same formulation.
#
# Scenes: the Fig. 7b bead pull (τ_ve = 200, no hold, Δt = 0.01) on the default mesh (h_bead 0.05, h_far 10,
# layer_refinement 0.1, L = 100) and on the mesh halved everywhere (h_bead 0.025, h_far 5 and the grading
# h_bead + layer_refinement·|x| along the shear layers halved with them: layer_refinement 0.05).
# The Darcy limit's reference: the Darcy run on the same mesh, and (full run only) both Darcy and Nitsche's
# τ_vis = 1e-9 under uniform refinement (h/1 … h/8) at τ_pe = 1e-2, where the two differ most.
#
# Run: `python studies/brinkman_walls.py [--quick]`; writes `studies/out/brinkman_walls.{csv,png}`.
# %%
import sys

import numpy as np

from ngcyto import Scene, simulate
from ngcyto.experiments import BeadPull
from ngcyto.plotting import subplots  # figures without pyplot: the backend is left alone
from _headline import output_folder, write_headline  # noqa: E402

# %% tags=["parameters"]
quick = "--quick" in sys.argv  # coarse meshes, τ_pe = 1, the default against strong walls (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
TAG = "quick-" if QUICK else ""
OUT = output_folder(out)
OUT.mkdir(parents=True, exist_ok=True)
TAU_PES = (1.0,) if QUICK else (1e-4, 1e-2, 1.0, 5e3)
TAU_VIS = (1e-4,) if QUICK else (1e-6, 1e-5, 1e-4)
MESHES = ({"h/1": dict(h_bead=0.2, h_far=2.0, domain_size=20.0),
           "h/2": dict(h_bead=0.1, h_far=1.0, layer_refinement=0.05, domain_size=20.0)}
          if QUICK else {"h/1": dict(h_bead=0.05, h_far=10.0), "h/2": dict(h_bead=0.025, h_far=5.0, layer_refinement=0.05)})
# (formulation, no_slip, wall_layers): the default (five-field, Nitsche's walls with layers where δ is within
# reach), the same without layers, Nitsche's walls in the reduced form, and the former default (reduced, strong)
DEFAULT, FORMER = ("five-field", "nitsche", "auto"), ("reduced", "strong", "none")
METHODS = (DEFAULT, FORMER) if QUICK else (DEFAULT, ("five-field", "nitsche", "none"), ("reduced", "nitsche", "auto"),
                                           FORMER)
FORMULATIONS = sorted({m[0] for m in METHODS})
BASE = Scene(tau_ve=200.0, hold_time=0.0, dt=0.01, output_times=())


def modulus(mesh=None, **fields) -> float:
    return simulate(BASE.replace(**fields), compile="fast", mesh=mesh).apparent_modulus


def darcy_on_the_mesh_of(scene: Scene) -> float:
    """Darcy's E_A on the mesh a Brinkman scene builds (its wall layers included), in its formulation: the
    reference its viscous correction is measured from, so that the rows' effect on the skeleton is not counted
    as viscous."""
    return modulus(mesh=BeadPull().mesh(scene), **{k: v for k, v in scene.to_dict().items()
                                                   if k in ("tau_pe", "h_bead", "h_far", "domain_size",
                                                            "layer_refinement", "formulation")})


def label(method) -> str:
    return "/".join(method)


rows = []  # (part, tau_pe, tau_vis, method, mesh, E_A, E_A of Darcy on that mesh and in that formulation)
darcy = {(f, tp, m): modulus(formulation=f, tau_pe=tp, **mesh)
         for f in FORMULATIONS for tp in TAU_PES for m, mesh in MESHES.items()}

# %% [markdown]
# ## 1. The Darcy limit τ_vis = 1e-9 (δ ≤ 3e-4: no wall layers)
# %%
print("Darcy limit, tau_vis = 1e-9, on the default mesh: E_A / E_A(Darcy) - 1 (Darcy in the same formulation)")
for tp in TAU_PES:
    for f in FORMULATIONS:
        for no_slip in ("strong", "nitsche"):
            E = modulus(formulation=f, tau_pe=tp, tau_vis=1e-9, no_slip=no_slip, **MESHES["h/1"])
            rows.append(("darcy-limit", tp, 1e-9, f"{f}/{no_slip}", "h/1", E, darcy[(f, tp, "h/1")]))
            print(f"  tau_pe={tp:8.3g} {f:10s} {no_slip:8s} {100 * (E / darcy[(f, tp, 'h/1')] - 1):+.3f} %", flush=True)
if not QUICK:  # the reference itself: Darcy converges slowly at τ_pe = 1e-2 (its pressure reaches far out)
    print("uniform refinement at tau_pe = 1e-2 (the default formulation): Darcy and Nitsche's tau_vis = 1e-9")
    for k in (1, 2, 4, 8):
        fine = dict(tau_pe=1e-2, h_bead=0.05 / k, h_far=10.0 / k, layer_refinement=0.1 / k)
        Ed, En = modulus(**fine), modulus(tau_vis=1e-9, **fine)
        rows.append(("refinement", 1e-2, 1e-9, "five-field/nitsche", f"h/{k}", En, Ed))
        print(f"  h/{k}: Darcy {Ed:.6f}  Nitsche {En:.6f}  ({100 * (En / Ed - 1):+.3f} %)", flush=True)

# %% [markdown]
# ## 2. E_A(τ_vis) under h/2, with and without wall layers
# %%
print("E_A(tau_vis) under h/2: change of E_A, and of the viscous correction E_A/E_A(Darcy) - 1")
for tp in TAU_PES:
    for tv in TAU_VIS:
        for method in METHODS:
            f, no_slip, layers = method
            E, D = {}, {}
            for m, mesh in MESHES.items():
                fields = dict(formulation=f, tau_pe=tp, tau_vis=tv, no_slip=no_slip, wall_layers=layers, **mesh)
                scene = BASE.replace(**fields)
                E[m] = modulus(**fields)
                D[m] = darcy_on_the_mesh_of(scene) if scene.wall_layer_thicknesses else darcy[(f, tp, m)]
                rows.append(("convergence", tp, tv, label(method), m, E[m], D[m]))
            corr = {m: E[m] / D[m] - 1 for m in E}
            n_rows = len(BASE.replace(tau_pe=tp, tau_vis=tv, wall_layers=layers, **MESHES["h/1"]).wall_layer_thicknesses)
            print(f"  tau_pe={tp:8.3g} tau_vis={tv:6.0e} {label(method):26s} ({n_rows} rows) "
                  f"E_A {E['h/1']:.6f} -> {E['h/2']:.6f} ({100 * (E['h/2'] / E['h/1'] - 1):+.3f} %), "
                  f"correction {100 * corr['h/1']:+.3f} % -> {100 * corr['h/2']:+.3f} %", flush=True)

# %%
with open(OUT / f"{TAG}brinkman_walls.csv", "w") as fh:
    fh.write("part,tau_pe,tau_vis,method,mesh,apparent_modulus,darcy_apparent_modulus\n")
    for r in rows:
        fh.write(",".join(str(x) for x in r) + "\n")
fig, axes = subplots(1, len(TAU_PES), figsize=(3.2 * len(TAU_PES), 4.0), sharey=False)
for ax, tp in zip(np.atleast_1d(axes), TAU_PES):
    for method, marker in zip(METHODS, "osd^"):
        for m, ls in zip(MESHES, ("-", "--")):
            corr = [100 * (E / Ed - 1) for part, p, tv, meth, mm, E, Ed in rows
                    if part == "convergence" and p == tp and meth == label(method) and mm == m]
            ax.semilogx(TAU_VIS, corr, marker + ls, ms=4, label=f"{method[0]}, {method[1]}, layers {method[2]}, {m}")
    ax.set(xlabel="τ_vis", title=f"τ_pe = {tp:g}")
np.atleast_1d(axes)[0].set_ylabel("E_A / E_A(Darcy) − 1  [%]")
handles, labels = np.atleast_1d(axes)[0].get_legend_handles_labels()
fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=7)
fig.tight_layout(rect=(0, 0.16, 1, 1))
fig.savefig(OUT / f"{TAG}brinkman_walls.png", dpi=110)

# %%
write_headline("brinkman_walls", QUICK, rows=[list(r) for r in rows])
