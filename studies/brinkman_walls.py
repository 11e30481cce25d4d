# %% [markdown]
# # Brinkman's no-slip walls: the Darcy limit and the convergence of the viscous correction (issue 22)
#
# **Questions.** (1) As τ_vis → 0, does the Brinkman bead pull join Darcy's on the default mesh, with the
# no-slip condition imposed strongly and by Nitsche's method?  (2) Is E_A(τ_vis) converged under h/2 — with
# and without the wall layers that resolve δ = sqrt(τ_vis/τ_pe) at the bead, and in the reduced form and the
# five-field system (the default, ``formulation = "auto"``)?
#
# The viscous correction is E_A / E_A(Darcy) − 1 with Darcy run on the same mesh (the wall layers included)
# and in the same formulation.  The Darcy limit is measured against two Darcy runs on the same mesh: the primal
# one (``darcy_flux = "primal"``, the default: the flux is the P1 pressure's elementwise gradient) and the mixed
# one (``darcy_flux = "mixed"``: w an unknown in Brinkman's P2 space, the Brinkman discretization at τ_vis = 0),
# which differ from each other by their own discretization error.
#
# Scenes: the Fig. 7b bead pull (τ_ve = 200, no hold, Δt = 0.01) on the default mesh (h_bead 0.05, h_far 10,
# layer_refinement 0.1, L = 100, Netgen's grading 0.3) and on the mesh halved everywhere (h_bead 0.025, h_far 5,
# the size h_bead + layer_refinement·|x| along the shear layers halved with them — layer_refinement 0.05 — and
# Netgen's grading halved too, 0.15: between bead and far field the graded size grows ≈ grading × the distance,
# so without it the mid field, where the pore pressure diffuses at τ_pe = 1e-2, would keep its elements).
# The Darcy limit's references: the Darcy runs on the same mesh, and (full run only) the primal and mixed Darcy
# runs and Nitsche's τ_vis = 1e-9 under uniform refinement (h/1, h/2, h/4, every size and the grading divided
# alike) at every τ_pe.
#
# Run: `python studies/brinkman_walls.py [--quick] [--parts darcy-limit,refinement,convergence]`; writes
# `studies/out/brinkman_walls.{csv,png}` (the CSV holds the rows of the parts run; the figure is part 2's).
# %%
import functools
import inspect
import sys

import numpy as np

from geometry import bead_domain
from ngcyto import Scene, simulate
from ngcyto.plotting import subplots  # figures without pyplot: the backend is left alone
from _headline import output_folder, write_headline  # noqa: E402

# %% tags=["parameters"]
quick = "--quick" in sys.argv  # coarse meshes, τ_pe = 1, the default against strong walls (what the tests run)
out = None  # output folder (None: studies/out)
parts = ((sys.argv[sys.argv.index("--parts") + 1:] or [""])[0] if "--parts" in sys.argv
         else "darcy-limit,refinement,convergence")  # which parts to run (refinement: full runs only)

# %%
QUICK = bool(quick)
PARTS = {p.strip() for p in parts.split(",") if p.strip()}
if not PARTS or not PARTS <= {"darcy-limit", "refinement", "convergence"}:
    raise SystemExit(f"--parts: expected a comma-separated subset of darcy-limit, refinement, convergence; "
                     f"got {parts!r}")
TAG = "quick-" if QUICK else ""
OUT = output_folder(out)
OUT.mkdir(parents=True, exist_ok=True)
TAU_PES = (1.0,) if QUICK else (1e-4, 1e-2, 1.0, 5e3)
TAU_VIS = (1e-4,) if QUICK else (1e-6, 1e-5, 1e-4)
GRADING = inspect.signature(bead_domain).parameters["grading"].default  # Netgen's, as every bead pull meshes
MESHES = ({"h/1": dict(h_bead=0.2, h_far=2.0, domain_size=20.0, grading=GRADING),
           "h/2": dict(h_bead=0.1, h_far=1.0, layer_refinement=0.05, domain_size=20.0, grading=GRADING / 2)}
          if QUICK else {"h/1": dict(h_bead=0.05, h_far=10.0, grading=GRADING),
                         "h/2": dict(h_bead=0.025, h_far=5.0, layer_refinement=0.05, grading=GRADING / 2)})
# (formulation, no_slip, wall_layers): the default (five-field, Nitsche's walls with layers where δ is within
# reach), the same without layers, Nitsche's walls in the reduced form, and the former default (reduced, strong)
DEFAULT, FORMER = ("five-field", "nitsche", "auto"), ("reduced", "strong", "none")
METHODS = (DEFAULT, FORMER) if QUICK else (DEFAULT, ("five-field", "nitsche", "none"), ("reduced", "nitsche", "auto"),
                                           FORMER)
FORMULATIONS = sorted({m[0] for m in METHODS})
BASE = Scene(tau_ve=200.0, hold_time=0.0, dt=0.01, output_times=())


def bead_mesh(scene: Scene, grading: float):
    """The mesh the bead pull builds for ``scene`` (its wall layers included), with Netgen's ``grading``."""
    return bead_domain(scene.domain_size, scene.h_bead, scene.h_far, scene.symmetric, order=scene.displacement_order,
                       grading=grading, layer_refinement=scene.layer_refinement,
                       wall_layers=scene.wall_layer_thicknesses)


def modulus(grading=GRADING, mesh_of=None, **fields) -> float:
    """E_A of BASE with ``fields``, on the mesh of the scene ``mesh_of`` (default: its own) at ``grading``."""
    scene = BASE.replace(**fields)
    return simulate(scene, compile="fast", mesh=bead_mesh(mesh_of or scene, grading)).apparent_modulus


def darcy_on_the_mesh_of(scene: Scene, grading: float) -> float:
    """Darcy's E_A on the mesh a Brinkman scene builds (its wall layers included), in its formulation: the
    reference its viscous correction is measured from, so that the rows' effect on the skeleton is not counted
    as viscous."""
    return modulus(grading, mesh_of=scene, **{k: v for k, v in scene.to_dict().items()
                                              if k in ("tau_pe", "h_bead", "h_far", "domain_size",
                                                       "layer_refinement", "formulation")})


def scene_fields(mesh: dict) -> dict:
    return {k: v for k, v in mesh.items() if k != "grading"}


def label(method) -> str:
    return "/".join(method)


rows = []  # (part, tau_pe, tau_vis, method, mesh, E_A, E_A of Darcy on that mesh and in that formulation)


@functools.cache
def darcy(formulation: str, tau_pe: float, mesh: str, flux: str = "primal") -> float:
    """Darcy's E_A on MESHES[mesh] in ``formulation`` with ``darcy_flux = flux``: each reference run once, and
    only for the parts that use it."""
    return modulus(formulation=formulation, tau_pe=tau_pe, darcy_flux=flux, **MESHES[mesh])


# %% [markdown]
# ## 1. The Darcy limit τ_vis = 1e-9 (δ ≤ 3e-4: no wall layers)
# %%
if "darcy-limit" in PARTS:
    print("Darcy limit, tau_vis = 1e-9, on the default mesh: E_A / E_A(Darcy) - 1 against the primal and the "
          "mixed Darcy run (Darcy in the same formulation)")
    for tp in TAU_PES:
        for f in FORMULATIONS:
            primal, mixed = darcy(f, tp, "h/1"), darcy(f, tp, "h/1", "mixed")
            for no_slip in ("strong", "nitsche"):
                E = modulus(formulation=f, tau_pe=tp, tau_vis=1e-9, no_slip=no_slip, **MESHES["h/1"])
                rows.append(("darcy-limit", tp, 1e-9, f"{f}/{no_slip}", "h/1", E, primal))
                rows.append(("darcy-limit-mixed", tp, 1e-9, f"{f}/{no_slip}", "h/1", E, mixed))
                print(f"  tau_pe={tp:8.3g} {f:10s} {no_slip:8s} primal {100 * (E / primal - 1):+.3f} %  "
                      f"mixed {100 * (E / mixed - 1):+.4f} %", flush=True)
if not QUICK and "refinement" in PARTS:  # the references: which Darcy discretization is nearer its converged value
    print("uniform refinement (the default formulation): primal and mixed Darcy, Nitsche's tau_vis = 1e-9")
    for tp in TAU_PES:
        for k in (1, 2, 4):
            fine = dict(tau_pe=tp, h_bead=0.05 / k, h_far=10.0 / k, layer_refinement=0.1 / k, grading=GRADING / k)
            Ed, Em, En = modulus(**fine), modulus(darcy_flux="mixed", **fine), modulus(tau_vis=1e-9, **fine)
            rows.append(("refinement", tp, 1e-9, "five-field/nitsche", f"h/{k}", En, Ed))
            rows.append(("refinement-mixed", tp, 0.0, "five-field/mixed", f"h/{k}", Em, Ed))
            print(f"  tau_pe={tp:8.3g} h/{k}: primal {Ed:.7f}  mixed {Em:.7f}  Nitsche {En:.7f}  "
                  f"(Nitsche - primal {100 * (En / Ed - 1):+.3f} %, - mixed {100 * (En / Em - 1):+.4f} %)", flush=True)

# %% [markdown]
# ## 2. E_A(τ_vis) under h/2, with and without wall layers
# %%
if "convergence" in PARTS:
    print("E_A(tau_vis) under h/2: change of E_A, and of the viscous correction E_A/E_A(Darcy) - 1")
    for tp in TAU_PES:
        for tv in TAU_VIS:
            for method in METHODS:
                f, no_slip, layers = method
                E, D, n_rows = {}, {}, {}
                for m, mesh in MESHES.items():
                    fields = dict(formulation=f, tau_pe=tp, tau_vis=tv, no_slip=no_slip, wall_layers=layers, **mesh)
                    scene = BASE.replace(**scene_fields(fields))
                    E[m] = modulus(**fields)
                    D[m] = (darcy_on_the_mesh_of(scene, mesh["grading"]) if scene.wall_layer_thicknesses
                            else darcy(f, tp, m))
                    n_rows[m] = len(scene.wall_layer_thicknesses)
                    rows.append(("convergence", tp, tv, label(method), m, E[m], D[m]))
                corr = {m: E[m] / D[m] - 1 for m in E}
                print(f"  tau_pe={tp:8.3g} tau_vis={tv:6.0e} {label(method):26s} ({n_rows['h/1']} rows) "
                      f"E_A {E['h/1']:.6f} -> {E['h/2']:.6f} ({100 * (E['h/2'] / E['h/1'] - 1):+.3f} %), "
                      f"correction {100 * corr['h/1']:+.3f} % -> {100 * corr['h/2']:+.3f} %", flush=True)

# %%
with open(OUT / f"{TAG}brinkman_walls.csv", "w") as fh:
    fh.write("part,tau_pe,tau_vis,method,mesh,apparent_modulus,darcy_apparent_modulus\n")
    for r in rows:
        fh.write(",".join(str(x) for x in r) + "\n")
if "convergence" in PARTS:  # the figure is part 2's: the viscous correction on both meshes
    fig, axes = subplots(1, len(TAU_PES), figsize=(3.2 * len(TAU_PES), 4.0), sharey=False)
    for ax, tp in zip(np.atleast_1d(axes), TAU_PES):
        for i, (method, marker) in enumerate(zip(METHODS, "osd^")):  # one colour per method, the line style per mesh
            for m, ls in zip(MESHES, ("-", "--")):
                corr = [100 * (E / Ed - 1) for part, p, tv, meth, mm, E, Ed in rows
                        if part == "convergence" and p == tp and meth == label(method) and mm == m]
                ax.semilogx(TAU_VIS, corr, marker + ls, color=f"C{i}", ms=4,
                            label=f"{method[0]}, {method[1]}, layers {method[2]}, {m}")
        ax.set(xlabel="τ_vis", title=f"τ_pe = {tp:g}")
    np.atleast_1d(axes)[0].set_ylabel("E_A / E_A(Darcy) − 1  [%]")
    handles, labels = np.atleast_1d(axes)[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=7)
    fig.tight_layout(rect=(0, 0.16, 1, 1))
    fig.savefig(OUT / f"{TAG}brinkman_walls.png", dpi=110)

# %%
write_headline("brinkman_walls", QUICK, rows=[list(r) for r in rows])
