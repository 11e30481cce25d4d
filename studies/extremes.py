# %% [markdown]
# # Numerical stability at the corners of the parameter space (issue 6, item 5)
#
# **Question.** Does every corner — τ_ve ∈ {1e-4, 5e3}, τ_pe ∈ {1e-4, 5e3}, Darcy or Brinkman with
# τ_vis ∈ {1e-6, 1e-4}, α ∈ {1, 1.1} — finish with converged Newton (or stop with a named error), and what
# does it cost?  θ_ve = 0 with the default Maxwell arrangement is refused up front by the Scene ("use
# 'sls' for a purely hyperelastic skeleton"), so θ_ve ∈ {0, 0.835} is run with the sls arrangement.
# Also: h_bead very small against h_far, and L from 10 to 200; and the Darcy corners with the quality presets'
# formulation = "auto" (five-field where α > 1).
#
# All points use adaptive steps (tolerance 1e-3, exact-linear weight), hold 0.5, and run as one sweep
# (resumable).  Run: `python studies/extremes.py [--quick]`; writes `studies/out/extremes.csv`.
# %%
import json
import sys

from ngcyto import Scene
from ngcyto.sweeps import Axis, Store, Sweep, sweep
from _headline import output_folder, write_headline  # noqa: E402

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # coarse meshes and short runs (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
OUT = output_folder(out)
OUT.mkdir(parents=True, exist_ok=True)
TAG = "quick-" if QUICK else ""
coarse = dict(domain_size=20.0, h_bead=0.25, h_far=5.0) if QUICK else {}
base = Scene(dt="adaptive", viscoelastic_weight="exact-linear", hold_time=0.5, output_times=(), **coarse)
corners = Sweep(base=base, axes=(Axis.parse("tau_ve", [1e-4, 5e3]), Axis.parse("tau_pe", [1e-4, 5e3]),
                                 Axis.parse("tau_vis", [None, 1e-6, 1e-4]), Axis.parse("alpha", [1.0, 1.1])),
                compile="fast")
theta = Sweep(base=base.replace(viscoelastic_arrangement="sls"),
              axes=(Axis.parse("tau_ve", [1e-4, 5e3]), Axis.parse("tau_pe", [1e-4, 5e3]),
                    Axis.parse("theta_ve", [0.0, 0.835])), compile="fast")
# the quality presets' formulation = "auto": five-field at the Darcy corners with α > 1, reduced at α = 1
auto = Sweep(base=base.replace(formulation="auto"),
             axes=(Axis.parse("tau_ve", [1e-4, 5e3]), Axis.parse("tau_pe", [1e-4, 5e3]),
                   Axis.parse("alpha", [1.0, 1.1])), compile="fast")
meshes = Sweep(base=base.replace(tau_ve=1.0, tau_pe=1.0, domain_size=100.0, h_bead=0.05, h_far=10.0),
               axes=(Axis.parse("h_bead", [0.05, 0.01] if QUICK else [0.05, 0.01, 0.005]),), compile="fast")
# h_far 2.5: the largest the smallest domain allows (L/4), kept for every L so that only L changes
sizes = Sweep(base=base.replace(tau_ve=1.0, tau_pe=1.0, h_far=2.0 if QUICK else 2.5),
              axes=(Axis.parse("domain_size", [10.0, 40.0] if QUICK else [10.0, 40.0, 100.0, 200.0]),),
              compile="fast")
if QUICK:  # CI: tests/test_extremes.py already runs every corner; here a Darcy subset
    corners = Sweep(base=base, axes=corners.axes[:2] + (Axis.parse("alpha", [1.0, 1.1]),), compile="fast")
    meshes = Sweep(base=meshes.base.replace(domain_size=20.0, h_far=5.0), axes=meshes.axes, compile="fast")
    sizes = Sweep(base=sizes.base.replace(h_far=2.0, h_bead=0.25), axes=sizes.axes, compile="fast")
# %%
rows = ["case,formulation,tau_ve,tau_pe,tau_vis,alpha,theta_ve,h_bead,domain_size,status,steps,rejected,newton,"
        "wall_s,E_A,error"]
failed = 0
store = Store(OUT / f"{TAG}extremes")
studied = (("corners", corners), ("theta", theta), ("auto", auto), ("h_bead", meshes), ("L", sizes))
if QUICK:  # CI: tests/test_extremes.py runs the θ_ve = 0 and the presets' formulation corners itself
    studied = tuple(kv for kv in studied if kv[0] not in ("theta", "auto"))
for name, sw in studied:
    ds = sweep(sw, store.root, progress=not QUICK)
    flat = ds.stack(point=list(ds["apparent_modulus"].dims))
    for i in range(flat.sizes["point"]):
        p = flat.isel(point=i)
        key = str(p["key"].values)
        sc = store.read(key)["scene"] if store.is_done(key) else store.read_failure(key)["scene"]
        status = str(p["status"].values)
        failed += status != "done"
        rej = ""
        if store.is_done(key):
            rej = json.loads((store.point_dir(key) / "summary.json").read_text())["stats"].get("rejected_steps", "")
        form = Scene.from_dict(sc).resolved_formulation
        rows.append(f"{name},{form},{sc['tau_ve']},{sc['tau_pe']},{sc.get('tau_vis')},{sc['alpha']},{sc['theta_ve']},"
                    f"{sc['h_bead']},{sc['domain_size']},{status},{float(p['nsteps']):.0f},{rej},"
                    f"{float(p['newton_iterations']):.0f},{float(p['wall_time']):.1f},{float(p['apparent_modulus']):.5g},"
                    f"\"{str(p['error'].values)[:120]}\"")
(OUT / f"{TAG}extremes.csv").write_text("\n".join(rows) + "\n")
print("\n".join(rows))
print(f"{len(rows) - 1} points, {failed} not converged")

# %%
write_headline("extremes", QUICK, points=len(rows) - 1, not_converged=failed)
