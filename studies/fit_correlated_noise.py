# %% [markdown]
# # Interval coverage under white and correlated noise (issue 19 item 5)
#
# **Question.** Optical-trap force noise is correlated in time; do the fit's 95 % intervals still contain the
# truth?  Synthetic recordings of one regime-V scene (τ_ve = 0.3, τ_pe = 3, a = 1 µm, V = 1 µm/s, c = 100 Pa)
# with 2 % noise, white or AR(1) with ρ = 0.9 (same variance), fitted with the noise model `"auto"` (AR(1)
# widening when the residuals' lag-1 autocorrelation is significant) and, for comparison, `"iid"`.
# **Expected:** with independent-noise intervals the AR(1) draws are covered far less often than 95 %; the AR(1)
# correction should bring them to the white-noise coverage.  **Measured** (20 draws each, docs/performance.md
# "Interval coverage under correlated noise"): with the 0.2 intervals AR(1) coverage 40 % → 75–85 % and white
# 65–85 %; with the surrogate anchored in value and slope and the interval ends checked by simulation (0.3)
# white 90 % (τ_ve), 90 % (τ_pe), 85 % (c), AR(1) 85 %, 90 %, 85 % — the misses are likelihood valleys (docs);
# over 40 draws white 92.5 %, 90 %, 80 % and AR(1) 90 %, 90 %, 90 %; with the intervals widened to what the fit's
# simulations prove (0.3, `intervals.widen_by_witnesses`) white 92.5 %, 92.5 %, 92.5 % and AR(1) 95 %, 92.5 %, 95 %.
#
# The scene and surrogate are the coarse ones of `fit_synthetic.py --quick` (a 5 × 5 surrogate on an h_bead
# 0.25 mesh), so the study measures the statistics of the intervals, not the mesh.
#
# Run: `python studies/fit_correlated_noise.py [--quick] [--draws N] [--no-iid] [--resume]`; writes
# `studies/out/fit_correlated_noise.csv` (`--resume` keeps that file's fits and adds the missing draws: the noise of
# draw k is seeded by k, so `--draws 40 --resume` after a 20-draw run fits draws 20–39 only).
# %%
import csv
import math
import sys
import time

import numpy as np
from scipy.interpolate import PchipInterpolator

from ngcyto import Scene, simulate
from ngcyto.fitting import fit
from ngcyto.recording import Recording, force_scale
from _coarse import COARSE_FIT_SCENE, small_surrogate
from _headline import output_folder, write_headline

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # coarse meshes and short runs (what the tests run)
out = None  # output folder (None: studies/out)
draws = None  # draws per noise model (default 2 quick, 20 full; script: --draws N)
compare_iid = True  # also fit the AR(1) draws with independent-noise intervals (script: --no-iid skips them)
resume = False  # keep the fits of an earlier run's CSV (same noise, seed, intervals) and fit only the missing draws

# %%
QUICK = bool(quick)
DRAWS = int(draws) if draws is not None else int(sys.argv[sys.argv.index("--draws") + 1]) \
    if "--draws" in sys.argv else (2 if QUICK else 20)
OUT = output_folder(out)
TAG = "quick-" if QUICK else ""
COMPARE_IID = bool(compare_iid) and "--no-iid" not in sys.argv
RESUME = bool(resume) or "--resume" in sys.argv
D, V, C, NOISE = 1e-6, 1e-6, 100.0, 0.02
SURROGATE = small_surrogate(Scene(**COARSE_FIT_SCENE), OUT, "correlated-noise-surrogate")
TRUTH = dict(tau_ve=0.3, tau_pe=3.0)
# the truth on the fit's own mesh and steps: the study measures the noise statistics of the intervals, so the
# model must be able to reproduce the curve exactly (a discretization difference would bias every draw alike)
r = simulate(Scene(**COARSE_FIT_SCENE).replace(**TRUTH))
t = np.linspace(-0.05, 1.1, 240)  # a/V = 1 s: t* = t
F = np.where(t > 0, PchipInterpolator(r.time, r.force)(np.clip(t, 0, r.time[-1])), 0.0) * force_scale(D, C)


def noise(kind, seed):
    rng = np.random.default_rng(seed)
    e = rng.normal(size=t.size)
    if kind == "ar1":
        for i in range(1, t.size):  # stationary AR(1), unit variance
            e[i] = 0.9 * e[i - 1] + math.sqrt(1 - 0.81) * e[i]
    return NOISE * F.max() * e


# %% [markdown]
# ## Fits over noise draws

# %%
CSV_PATH = OUT / f"{TAG}fit_correlated_noise.csv"
INT_FIELDS, FLOAT_FIELDS = {"seed", "tau_ve_covered", "tau_pe_covered", "c_covered"}, {"rho", "wall_s", "tau_ve_width",
                                                                                      "tau_pe_width", "c_width"}
# (noise, seed, intervals) → row of an earlier run (--resume): the draws are seeded, so a row is reusable
earlier = {}
if RESUME and CSV_PATH.exists():
    with open(CSV_PATH, newline="") as fh:
        for r in csv.DictReader(fh):
            r = {k: int(v) if k in INT_FIELDS else float(v) if k in FLOAT_FIELDS else v for k, v in r.items()}
            earlier[r["noise"], r["seed"], r["model"]] = r


def write_rows(rows):
    if not rows:  # --draws 0: nothing to write, and an earlier run's file is kept
        return
    with open(CSV_PATH, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


rows = []
for kind in ("white", "ar1"):
    models = ("auto", "iid") if kind == "ar1" and COMPARE_IID else ("auto",)  # white: auto is iid
    for seed in range(DRAWS):
        if all((kind, seed, m) in earlier for m in models):
            rows += [earlier[kind, seed, m] for m in models]
            continue
        rec = Recording(time=t, force=F + noise(kind, 100 + seed), diameter=D, speed=V, distance=0.1 * D,
                        force_unit="pN", source=f"{kind} seed {seed}")
        for model in models:
            t0 = time.perf_counter()
            res = fit(rec, surrogate=SURROGATE, noise=model, free=("tau_ve", "tau_pe", "scale"), lumped=False,
                      workers=2, compare_geometries=False)  # the other geometry's estimates: not about intervals
            row = dict(noise=kind, seed=seed, model=model, method=res.noise_model["method"],
                       rho=res.noise_model["rho"], wall_s=time.perf_counter() - t0)
            for key, truth in (("tau_ve", TRUTH["tau_ve"]), ("tau_pe", TRUTH["tau_pe"]), ("c", C)):
                iv = res.intervals["scale" if key == "c" else key]
                lo, hi = (iv.get("c_low"), iv.get("c_high")) if key == "c" else (iv["low"], iv["high"])
                row[f"{key}_covered"] = int((lo is None or lo <= truth) and (hi is None or truth <= hi))
                row[f"{key}_width"] = math.log10(hi / lo) if lo and hi else math.nan
            rows.append(row)
            print(f"{kind:5s} seed {seed} {model:4s}: {row['method']} rho {row['rho']:.2f} covered "
                  f"{row['tau_ve_covered']}{row['tau_pe_covered']}{row['c_covered']} ({row['wall_s']:.0f} s)", flush=True)
            if RESUME:  # every fit on disk at once (with the earlier fits not yet reached): a stopped run resumes
                done = {(x["noise"], x["seed"]) for x in rows}
                write_rows(rows + [r for k, r in earlier.items() if k[:2] not in done])
write_rows(rows)

# %% [markdown]
# ## Coverage

# %%
coverage = {}
for kind, model in (("white", "auto"), ("ar1", "auto"), ("ar1", "iid")):
    rs = [r for r in rows if r["noise"] == kind and r["model"] == model]
    if not rs:
        continue
    cov = {k: float(np.mean([r[f"{k}_covered"] for r in rs])) for k in ("tau_ve", "tau_pe", "c")}
    width = float(np.nanmedian([r["tau_ve_width"] for r in rs]))
    coverage[f"{kind}/{model}"] = dict(cov, tau_ve_width_decades=width,
                                       ar1_detected=float(np.mean([r["method"] == "ar1" for r in rs])))
    print(f"{kind:5s} noise, {model:4s} intervals: coverage τ_ve {cov['tau_ve']:.0%}, τ_pe {cov['tau_pe']:.0%}, "
          f"c {cov['c']:.0%}; τ_ve width {width:.3f} decades")

# %%
write_headline("fit_correlated_noise", QUICK, draws=DRAWS, coverage=coverage)
