# %% [markdown]
# # The regime diagram of the spherical bead against the planar disc's (issue 20 item 6)
#
# **Question.** Over τ_ve, τ_pe ∈ [1e-4, 5e3] (16 × 16 log-spaced points, the paper's ramp Δx* = 0.1 and a hold
# of 2.0), where do the straight-line regime boundaries of Section 5.1.3 (|gE| = 10⁻³, Eq. 46) fall for the
# axisymmetric bead — a sphere in 3D, the isotropic network — and how far do they move from the planar disc's
# computed the same way (same grid, protocol, formulation and steps; each geometry on its "standard" mesh)?  Do
# the force-curve labels agree with the straight-line regions in 3D as they do in 2D?
#
# The axisymmetric sweep is also the shipped surrogate of `ngcyto fit --geometry axisymmetric`
# (`ngcyto/surrogates/axisymmetric.nc`).  Both sweeps are plain CLI calls:
# `ngcyto sweep studies/sweeps/fit-surrogate-axisymmetric.toml --out studies/out/fit-surrogate-axisymmetric` and
# `ngcyto sweep studies/sweeps/axisymmetric-planar-twin.toml --out studies/out/axisymmetric-planar-twin`.
#
# Run: `python studies/regime_diagram_3d.py [--quick]`; writes `studies/out/regime_diagram_3d.{json,png}` and
# each sweep's figures (`ngcyto plot`) in `studies/out/<sweep>/figures/`.
# %%
import json
import sys

import numpy as np

from ngcyto.analysis import BASELINE_POINTS, boundary_label
from ngcyto.diagram import REGIME_COLOURS, diagram_summary, plot_sweep
from ngcyto.plotting import subplots
from ngcyto.sweeps import Axis, Sweep, load_sweep, sweep
from _headline import STUDIES, output_folder, write_headline  # noqa: E402

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # coarse meshes and short runs (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
OUT = output_folder(out)
OUT.mkdir(parents=True, exist_ok=True)
TAG = "quick-" if QUICK else ""
SWEEPS = {"axisymmetric": "fit-surrogate-axisymmetric", "planar": "axisymmetric-planar-twin"}


def definition(name: str) -> Sweep:
    sw = Sweep.from_toml(STUDIES / "sweeps" / f"{name}.toml")
    if QUICK:  # CI: a coarse 5 x 5 version on a small domain with a short hold
        base = sw.base.replace(domain_size=20.0, h_bead=0.3, h_far=5.0, layer_refinement=0.0, hold_time=0.5,
                               dt=0.02, **({"network_quadrature": 11} if sw.base.geometry == "axisymmetric" else {}))
        sw = Sweep(base=base, axes=tuple(Axis.parse(a.field, {"log": [1e-4, 5e3], "n": 5}) for a in sw.axes),
                   compile="fast")
    return sw


# %% [markdown]
# ## The two sweeps (resumable stores)
# %%
stores, summaries = {}, {}
for geometry, name in SWEEPS.items():
    stores[geometry] = OUT / f"{TAG}{name}"
    sweep(definition(name), stores[geometry], workers=2, progress=False)
for geometry in SWEEPS:
    other = stores["planar" if geometry == "axisymmetric" else "axisymmetric"]
    plot_sweep(stores[geometry], darcy=other, overlay_label=f"{'planar' if geometry == 'axisymmetric' else '3D'} "
               "boundaries")
    summaries[geometry] = diagram_summary(load_sweep(stores[geometry]))
    b = summaries[geometry]["boundaries"]
    print(f"{geometry:<13} boundaries: τ_ve {b['ve_low']:.3g} | {b['ve_high']:.3g}, τ_pe {b['pe_low']:.3g} | "
          f"{b['pe_high']:.3g}; force-curve labels agreeing with the regions: "
          f"{summaries[geometry]['label_agreement']:.0%}")

# %% [markdown]
# ## The boundaries side by side, and E_A along the diagonal
# %%
moved = {k: float(np.log10(summaries["axisymmetric"]["boundaries"][k] / summaries["planar"]["boundaries"][k]))
         for k in ("ve_low", "ve_high", "pe_low", "pe_high")}
print("3D boundary / planar boundary, decades: " + ", ".join(f"{k} {v:+.2f}" for k, v in moved.items()))
fig, axes = subplots(1, 2, figsize=(11, 4.6))
for ax, geometry in zip(axes, SWEEPS):
    ds = load_sweep(stores[geometry])
    tv, tp = np.asarray(ds["tau_ve"], float), np.asarray(ds["tau_pe"], float)
    labels = ds["label"].transpose("tau_pe", "tau_ve").values
    for i, y in enumerate(tp):
        for j, x in enumerate(tv):
            ax.plot(x, y, "s", ms=7, color=REGIME_COLOURS.get(str(labels[i, j]), "w"), mec="none")
    for geo, style in (("axisymmetric", "-"), ("planar", "--")):
        b = summaries[geo]["boundaries"]
        for k in ("ve_low", "ve_high"):
            ax.axvline(b[k], color="k", ls=style, lw=1.2, label=f"{geo} boundaries" if k == "ve_low" else None)
        for k in ("pe_low", "pe_high"):
            ax.axhline(b[k], color="k", ls=style, lw=1.2)
    for reg, (x, y) in BASELINE_POINTS.items():
        if tv.min() <= x <= tv.max() and tp.min() <= y <= tp.max():
            ax.text(x, y, reg, ha="center", va="center", fontsize=8, weight="bold")
    ax.set(xscale="log", yscale="log", xlabel="τ_ve", ylabel="τ_pe",
           title=f"{geometry}: force-curve labels (colours) and boundaries")
    ax.legend(fontsize=7, loc="lower right")
for reg, colour in REGIME_COLOURS.items():
    axes[1].plot([], [], "s", color=colour, label=reg)
axes[1].legend(fontsize=7, loc="lower right", ncol=2)
fig.tight_layout()
fig.savefig(OUT / f"{TAG}regime_diagram_3d.png", dpi=120)

# the 3D baseline points' regions by the 3D boundaries
regions = {reg: boundary_label(x, y, summaries["axisymmetric"]["boundaries"]) for reg, (x, y) in BASELINE_POINTS.items()}
print("baseline points in the 3D regions: " + ", ".join(f"{k}→{v}" for k, v in regions.items()))
# every point converged, and the sphere's E_A against the disc's at the same point (the 3D / planar contrast)
failed = {g: int((load_sweep(stores[g])["status"].values != "done").sum()) for g in SWEEPS}
E3, E2 = (load_sweep(stores[g])["apparent_modulus"].transpose("tau_ve", "tau_pe").values for g in SWEEPS)
solid = E2 > 1e-2 * np.nanmax(E2)  # outside regime I, where E_A ≈ 0 (a viscous medium) and a ratio compares round-off
ratio = E3[solid] / E2[solid]
print(f"failed points: {failed}; E_A 3D / planar where the planar E_A > 1 % of its largest: "
      f"{np.nanmin(ratio):.3g} … {np.nanmax(ratio):.3g}")
result = dict(failed=failed, E_A_ratio_range=[float(np.nanmin(ratio)), float(np.nanmax(ratio))], boundaries={g: {k: float(summaries[g]["boundaries"][k]) for k in moved} for g in SWEEPS},
              label_agreement={g: float(summaries[g]["label_agreement"]) for g in SWEEPS}, moved_decades=moved,
              baseline_regions_3d=regions)
(OUT / f"{TAG}regime_diagram_3d.json").write_text(json.dumps(result, indent=2))
print(f"wrote {OUT / f'{TAG}regime_diagram_3d.png'}, {OUT / f'{TAG}regime_diagram_3d.json'}")

# %%
write_headline("regime_diagram_3d", QUICK, **result)
