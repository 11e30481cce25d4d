# %% [markdown]
# # Several filament families: what they change in E_A, and where the network loses ellipticity (issue 36 item 5)
#
# **Question.** The paper's network is three families along the coordinate axes, all pre-stretched (α = 1.012).
# Cytoskeletons mix stretched actin with compressed microtubules.  What do a pre-stretched or a pre-compressed
# family beside the paper's network change in the regime-V bead pull's apparent modulus E_A, and where does the
# skeleton lose ellipticity (an acoustic tensor that is not positive definite: docs/model.md "Filament families")?
#
# **Method.** The default bead pull (regime V, Δx = 0.1) with `ellipticity_check = "on"`: planar, the paper's
# network (and impermeable, τ_pe = ∞), alone and with a diagonal pair of families ([1, 1], [1, −1], stiffness
# 0.5) pre-stretched (α 1.05) or pre-compressed (α 0.95); axisymmetric (the "standard" preset), the isotropic
# network alone and with a pre-compressed family along the pull axis (α 0.95, stiffness 0.5).  The impermeable
# paper network on two meshes.
#
# Run: `python studies/filament_families.py [--quick]` (quick: coarser meshes).  Writes
# `studies/out/filament-families/`: `filament_families.png` (force and non-elliptic fraction against time),
# `filament_families.csv` (quick mode: `studies/out/quick-filament-families/`).
# %%
import sys
import warnings

from ngcyto import Scene, simulate
from ngcyto.ellipticity import EllipticityWarning
from ngcyto.plotting import subplots  # figures without pyplot: the backend is left alone
from _headline import output_folder, write_headline

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # coarser meshes (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
OUT = output_folder(out) / ("quick-filament-families" if QUICK else "filament-families")
OUT.mkdir(parents=True, exist_ok=True)
H_PLANAR = (0.2, 0.1) if QUICK else (0.1, 0.05)  # the paper's network on two meshes; the families on the first
AXIS = dict(h_bead=0.2, h_far=4.0) if QUICK else {}
HOLD = dict(hold_time=0.2) if QUICK else {}  # E_A is read at the ramp's end; the hold only shows the relaxation
DIAGONAL = [[1, 1], [1, -1]]
PAPER = {"directions": "axes", "prestretch": 1.012}
INF = float("inf")
CASES = {
    "planar, paper network": dict(),
    "planar, paper network, impermeable": dict(tau_pe=INF),
    "planar, + stretched diagonal pair, impermeable": dict(tau_pe=INF, filament_families=[
        PAPER, {"directions": DIAGONAL, "prestretch": 1.05, "stiffness": 0.5}]),
    "planar, + compressed diagonal pair, impermeable": dict(tau_pe=INF, filament_families=[
        PAPER, {"directions": DIAGONAL, "prestretch": 0.95, "stiffness": 0.5}]),
    "axisymmetric, isotropic network": dict(geometry="axisymmetric"),
    "axisymmetric, + compressed axial family": dict(geometry="axisymmetric", filament_families=[
        {"directions": "isotropic", "prestretch": 1.012}, {"directions": [[0, 0, 1]], "prestretch": 0.95,
                                                           "stiffness": 0.5}]),
}


def scene_of(fields, h):
    if fields.get("geometry") == "axisymmetric":
        return Scene.preset("standard", ellipticity_check="on", **{**fields, **AXIS, **HOLD})
    return Scene(ellipticity_check="on", h_bead=h, **fields, **HOLD)


def run(scene):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", EllipticityWarning)  # the series says it; the table below reports it
        r = simulate(scene)
    f = r.series["non_elliptic_fraction"]
    lost = f > 0
    return r, dict(E_A=r.apparent_modulus, non_elliptic_max=float(f.max()),
                   non_elliptic_volume=float(r.series["non_elliptic_volume"].max()),
                   first_loss=float(r.series["time"][lost.argmax()]) if lost.any() else None,
                   check_share=r.stats["ellipticity_time"] / r.stats["wall_time"], steps=r.stats["nsteps"])


# %% [markdown]
# ## E_A and the loss of ellipticity
# %%
rows, results = {}, {}
for name, fields in CASES.items():
    results[name], rows[name] = run(scene_of(fields, H_PLANAR[0]))
mesh_rows = {H_PLANAR[0]: rows["planar, paper network, impermeable"]}
for h in H_PLANAR[1:]:
    mesh_rows[h] = run(scene_of(dict(tau_pe=INF), h))[1]
lines = ["case,h_bead,E_A,non_elliptic_max,non_elliptic_volume,first_loss,check_share"]


def when(t):
    return "-" if t is None else f"{t:.3g}"


print(f"{'case':50} {'E_A':>8} {'non-elliptic max':>17} {'first loss t':>13} {'check share':>12}")
for name, row in rows.items():
    h = results[name].scene.h_bead
    print(f"{name:50} {row['E_A']:8.4f} {100 * row['non_elliptic_max']:16.3f}% {when(row['first_loss']):>13} "
          f"{100 * row['check_share']:11.1f}%")
    lines.append(f"{name},{h},{row['E_A']:.6g},{row['non_elliptic_max']:.4g},{row['non_elliptic_volume']:.4g},"
                 f"{row['first_loss']},{row['check_share']:.3g}")
for h, row in mesh_rows.items():
    print(f"paper network, impermeable, at h_bead {h}: non-elliptic max {100 * row['non_elliptic_max']:.3f} % of "
          f"the points, a region of {row['non_elliptic_volume']:.3g} a^2; first loss at t = {when(row['first_loss'])}, "
          f"E_A {row['E_A']:.4f}")
    lines.append(f"planar paper network (mesh),{h},{row['E_A']:.6g},{row['non_elliptic_max']:.4g},"
                 f"{row['non_elliptic_volume']:.4g},{row['first_loss']},{row['check_share']:.3g}")
(OUT / "filament_families.csv").write_text("\n".join(lines) + "\n")

# %% [markdown]
# ## Force and non-elliptic fraction against time
# %%
fig, (ax, ax2) = subplots(1, 2, figsize=(10, 3.6))
for name, r in results.items():
    t = r.series["time"]
    ax.plot(t, r.series["force"] / max(r.series["force"].max(), 1e-300), label=name)
    ax2.plot(t, 100 * r.series["non_elliptic_fraction"], label=name)
ax.set(xlabel="t [a/V]", ylabel="force / its peak", title="bead force (regime V)")
ax2.set(xlabel="t [a/V]", ylabel="non-elliptic points [%]", title="quadrature points with Q(N) not positive definite")
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(OUT / "filament_families.png", dpi=120)

# %% [markdown]
# ## Headline
# %%
write_headline("filament_families", QUICK, cases=rows, paper_network_by_mesh={str(h): r for h, r in mesh_rows.items()})
