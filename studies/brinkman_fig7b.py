# %% [markdown]
# # Brinkman flow shifts the phase boundaries (paper Fig. 7b, Section 5.2)
#
# **Question.** How does the cytosol viscosity (τ_vis) change E_A(τ_pe) at τ_ve = 200, and where do the
# III→IV and IV→VI transitions move?  **Expected** (Section 5.2): Brinkman and Darcy agree at long τ_pe;
# at moderate τ_pe Brinkman gives a larger E_A and the transitions move to shorter τ_pe.
#
# On a 1D cut the gradient threshold of Eq. 46 (gE_pe = 10^-3) is sensitive to the sampling, so per
# curve we report the τ_pe where E_A has fallen 5 % of its range below the incompressible plateau
# (III→IV) and where it is 5 % of the range above the compressible plateau (IV→VI).
#
# Both ways of imposing Brinkman's no-slip on the walls side by side (docs/model.md "No-slip"), in the default
# formulation (five-field) for Darcy and Brinkman alike: the strong condition on the plain mesh
# (`no_slip = "strong"`, `wall_layers = "none"`: the former default's walls),
# which leaves an unresolved layer as τ_vis → 0, and the default, Nitsche's weak condition with wall layers
# where the layer δ = sqrt(τ_vis/τ_pe) is within reach (`no_slip = "nitsche"`, `wall_layers = "auto"`).
#
# Run: `python studies/brinkman_fig7b.py [--quick]`; writes `studies/out/brinkman_fig7b.{png,csv}`.
# %%
import sys

from ngcyto.plotting import subplots  # figures without pyplot: the backend is left alone
import numpy as np  # noqa: E402

from ngcyto import Scene, simulate  # noqa: E402
from _headline import output_folder, write_headline  # noqa: E402

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # coarse meshes and short runs (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
TAG = "quick-" if QUICK else ""  # quick runs never overwrite the full results
OUT = output_folder(out)
OUT.mkdir(parents=True, exist_ok=True)
TAU_PES = np.logspace(-4, 3, 4 if QUICK else 11)
TAU_VIS = (1e-4,) if QUICK else (1e-6, 1e-5, 1e-4)
# how Brinkman's no-slip is imposed on the walls: label → (Scene.no_slip, Scene.wall_layers)
METHODS = {"strong": ("strong", "none"), "nitsche": ("nitsche", "auto")}
# Darcy and Brinkman in the same formulation (the default's, five-field), so that the curves differ by the flow
# and the walls alone, not by the formulations' discretization difference
mesh = dict(h_bead=0.2, domain_size=20.0, h_far=2.0) if QUICK else {}
BASE = Scene(tau_ve=200.0, hold_time=0.0, dt=0.01, output_times=(), **mesh)
# %%
curves = {}
for key, fields in [("darcy", {})] + [(f"{m}/{tv:g}", dict(tau_vis=tv, no_slip=ns, wall_layers=wl))
                                      for m, (ns, wl) in METHODS.items() for tv in TAU_VIS]:
    E = []
    for tp in TAU_PES:
        r = simulate(BASE.replace(tau_pe=float(tp), **fields), compile="fast")
        E.append(r.apparent_modulus)
        print(f"{key:16s} tau_pe={tp:9.3g} E_A={E[-1]:.5f} ndof={r.stats['ndof']}", flush=True)
    curves[key] = np.array(E)


def transitions(E):
    hi, lo = E[-1], E[0]
    span = hi - lo
    lt = np.log10(TAU_PES)
    # E_A increases with τ_pe: III→IV where E drops 5 % of the span below the plateau, IV→VI 5 % above the floor
    t34 = 10 ** np.interp(hi - 0.05 * span, E, lt)
    t46 = 10 ** np.interp(lo + 0.05 * span, E, lt)
    return t34, t46


with open(OUT / f"{TAG}brinkman_fig7b.csv", "w") as fh:
    fh.write("tau_pe," + ",".join(curves) + "\n")
    for i, tp in enumerate(TAU_PES):
        fh.write(f"{tp}," + ",".join(str(curves[k][i]) for k in curves) + "\n")
fig, axes = subplots(1, 2, figsize=(11, 4), sharey=True)
for ax, method in zip(axes, METHODS):
    for key in ["darcy"] + [k for k in curves if k.startswith(method + "/")]:
        t34, t46 = transitions(curves[key])
        label = "Darcy" if key == "darcy" else f"Brinkman τ_vis = {key.split('/')[1]}"
        print(f"{method:8s} {label:24s}: III→IV at τ_pe ≈ {t34:.3g}, IV→VI at τ_pe ≈ {t46:.3g}")
        ax.semilogx(TAU_PES, curves[key], "o-", ms=3, label=label)
    ax.set(xlabel="τ_pe", ylabel="E_A", title=f"τ_ve = 200 (Fig. 7b): no-slip {METHODS[method][0]}, "
           f"wall layers {METHODS[method][1]}")
    ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(OUT / f"{TAG}brinkman_fig7b.png", dpi=110)

# %%
write_headline("brinkman_fig7b", QUICK, tau_pe=list(TAU_PES), apparent_modulus={k: list(v) for k, v in curves.items()})
