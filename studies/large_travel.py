# %% [markdown]
# # Large travel: how far the bead can be pulled, and where the force leaves the small-travel E_A (issue 36 item 7)
#
# **Question.** The paper stops at Δx = 0.1 bead diameters; users pull 0.5–1.  How far do the planar and the
# axisymmetric scenes run on their default meshes, how does F/Δx change along the way, and what stops a run?
#
# **Method.** An elastic, impermeable skeleton (τ_ve = τ_pe = ∞: no relaxation, so F/Δx changes only by the finite
# strain) and the default regime V (τ_ve = τ_pe = 1) are pulled at unit speed to `TRAVEL` on the default mesh with
# adaptive steps; F/Δx, the smallest J at the quadrature points and the fraction of points whose acoustic tensor
# is not positive definite (`ngcyto.ellipticity`; docs/model.md "Filament families") are recorded each step.  A run that stops is
# caught: the travel reached and the error are the result.  The mesh is Lagrangian (the reference configuration), so
# the elements at the bead shear with it.
#
# Run: `python studies/large_travel.py [--quick]` (quick: travel 0.3 on a coarse mesh).  Writes
# `studies/out/large-travel/`: `large_travel.png`, `large_travel.csv` (quick mode: `studies/out/quick-large-travel/`).
# %%
import math
import sys

import numpy as np

from ngcyto import ConvergenceError, Scene, simulate
from ngcyto.ellipticity import EllipticityCheck
from ngcyto.experiments import BeadPull
from ngcyto.plotting import subplots  # figures without pyplot: the backend is left alone
from ngcyto.stepping import StepSizeError
from _headline import output_folder, write_headline

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # a coarse mesh and a shorter travel (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
OUT = output_folder(out) / ("quick-large-travel" if QUICK else "large-travel")
OUT.mkdir(parents=True, exist_ok=True)
TRAVEL = 0.3 if QUICK else 1.0
MESH = dict(h_bead=0.2, h_far=10.0) if QUICK else {}
CASES = {"elastic": dict(tau_ve=math.inf, tau_pe=math.inf), "regime V": dict(tau_ve=1.0, tau_pe=1.0)}

# %% [markdown]
# ## Runs
# %%
curves, reached = {}, {}
for geometry in ("planar", "axisymmetric"):
    for case, physics in CASES.items():
        # the check is made here, step by step, so that a run that stops keeps it (the scene's own is off)
        scene = Scene(geometry=geometry, displacement=TRAVEL, hold_time=0.0, output_times=(), ellipticity_check="off",
                      **physics, **MESH)
        steps = []  # (travel, force, smallest J, non-elliptic fraction) of every accepted step, kept when one fails
        checks = {}

        def record(problem, t, steps=steps, scene=scene, checks=checks):
            force = BeadPull().observe(problem, scene, t)["force"]
            check = checks.setdefault("check", EllipticityCheck(problem))
            lost = check.measures()
            steps.append((scene.bead_path.position(t), force, problem.min_jacobian(), lost["non_elliptic_fraction"],
                          lost["non_elliptic_volume"]))

        key = f"{geometry}/{case}"
        try:
            simulate(scene, callback=record, compile="fast")
            reached[key] = dict(travel=steps[-1][0], stopped=None)
        except (ConvergenceError, StepSizeError) as exc:  # the travel it reached is the answer
            reached[key] = dict(travel=steps[-1][0] if steps else 0.0, stopped=str(exc).split(";")[0])
        x, F, jmin, lost, region = (np.array(c) for c in zip(*steps))
        curves[key] = (x, F / x, jmin)
        reached[key].update(non_elliptic_max=float(lost.max()), non_elliptic_volume=float(region.max()),
                            first_loss_travel=float(x[lost > 0][0]) if (lost > 0).any() else None)
        print(f"{key}: travel {x[-1]:.3f} in {len(x)} steps" + (f" (then: {reached[key]['stopped']})"
              if reached[key]["stopped"] else "") + f"; F/x from {F[0] / x[0]:.4g} to {F[-1] / x[-1]:.4g} "
              f"({F[-1] / x[-1] / np.interp(0.1, x, F / x) - 1:+.1%} against 0.1 a); min J {jmin.min():.3f}; "
              f"non-elliptic points: at most {lost.max():.3%} (a region of {region.max():.3g} a^"
              f"{3 if geometry == 'axisymmetric' else 2})" + (f", from travel {x[lost > 0][0]:.3f}"
                                                                   if (lost > 0).any() else ""), flush=True)

with open(OUT / "large_travel.csv", "w") as fh:
    fh.write("case,travel,force_per_travel,min_jacobian\n")
    for key, (x, s, j) in curves.items():
        for row in zip(x, s, j):
            fh.write(f"{key},{row[0]},{row[1]},{row[2]}\n")

# %% [markdown]
# ## F/Δx along the travel
# %%
fig, (ax, ax2) = subplots(1, 2, figsize=(10, 4))
for key, (x, s, j) in curves.items():
    ref = np.interp(0.1, x, s) if x[-1] >= 0.1 else s[-1]
    ax.plot(x, s / ref, label=key)
    ax2.plot(x, j, label=key)
ax.set(xlabel="bead travel [a]", ylabel="F/x relative to its value at 0.1 a", title="secant stiffness along the pull")
ax2.set(xlabel="bead travel [a]", ylabel="smallest J at the quadrature points", title="element distortion")
ax.legend(fontsize=7)
ax2.legend(fontsize=7)
fig.tight_layout()
fig.savefig(OUT / "large_travel.png", dpi=120)


# %% [markdown]
# ## Headline
# %%
def secant_change(key, at):
    x, s, _ = curves[key]
    return float(np.interp(at, x, s) / np.interp(min(0.1, at), x, s) - 1)


write_headline("large_travel", QUICK, travel=TRAVEL, reached=reached,
               secant_change={k: secant_change(k, curves[k][0][-1]) for k in curves},
               min_jacobian={k: float(curves[k][2].min()) for k in curves})
