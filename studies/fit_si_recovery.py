# %% [markdown]
# # Recovering SI truth, before and after the length-unit fix (issue 19 item 1)
#
# **Question.** A recording made from SI truth with the model's own conventions: does the fit return the SI
# values?  And what did the convention before issue 19 (the bead *radius* as the unit of length) make of the same
# recording?
#
# Truth (the case of `tests/test_fit.py::test_si_truth_is_recovered`): a 1 µm bead pulled at 0.5 µm/s by 100 nm
# into a medium with t_ve = 0.6 s, c = 100 Pa, k = 1.67e-15 m²/(Pa s).  Table 1 with a the diameter gives
# τ_ve = V t_ve / a = 0.3, τ_pe = V a / (c k) = 3, Δx* = 0.1.  The recording is the model in SI (t = t* a/V,
# F = π a² c F*) on the coarse mesh of the fit tests, with 1 % white noise.
#
# "Radius as the unit" reproduces the former conversions exactly: the former code took the given radius R as the
# length unit (t* = t V / R, Δx* = travel / R, F = π R² c F*, k = V R / (c τ_pe)), which is what the current code
# does when told that the diameter is R.  The same recording then means Δx* = 0.2 and a hold twice as long in t*,
# so each convention gets a 5 × 5 surrogate of its own protocol.  **Expected:** t_ve (a pure time) right either
# way; k, c and k·c right only with the diameter.
#
# Run: `python studies/fit_si_recovery.py [--quick]` (~1.5 min on 2 cores; `--quick` skips the radius-input
# fit, which equals the diameter one); writes `studies/out/fit_si_recovery.csv`.
# %%
import csv
import math
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.interpolate import PchipInterpolator

from _coarse import COARSE_FIT_SCENE, small_surrogate
from _headline import output_folder, write_headline
from ngcyto import Scene, fit, simulate
from ngcyto.recording import nondimensional_parameters, write_recording

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # skip the radius-input fit (it equals the diameter-input one)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
TAG = "quick-" if QUICK else ""  # quick runs never overwrite the full results
OUT = output_folder(out)
A, V, TRAVEL, T_VE, C = 1e-6, 0.5e-6, 1e-7, 0.6, 100.0
K = V * A / (C * 3.0)


# %%
def main() -> list[dict]:
    groups = nondimensional_parameters(diameter=A, speed=V, stiffness=C, t_ve=T_VE, k=K)
    base = Scene(**COARSE_FIT_SCENE)
    truth = simulate(base.replace(**groups))
    t_star = np.linspace(-0.05, base.displacement + base.hold_time, 200)
    F_star = np.where(t_star > 0, PchipInterpolator(truth.time, truth.force)(np.clip(t_star, 0, truth.time[-1])), 0.0)
    F = F_star * math.pi * A ** 2 * C
    F = F + np.random.default_rng(11).normal(0, 0.01 * F.max(), F.size)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        recording = write_recording(tmp / "si.csv", t_star * A / V, F * 1e12, "pN")
        unit_is_radius = base.replace(displacement=TRAVEL / (A / 2), hold_time=base.hold_time * 2)
        surrogates = {"diameter": small_surrogate(base, tmp, "diameter-unit"),
                      "radius": small_surrogate(unit_is_radius, tmp, "radius-unit")}
        runs = {
            "diameter as the unit (diameter = 1 um given)": dict(diameter="1 um", surrogate=surrogates["diameter"]),
            "diameter as the unit (radius = 0.5 um given)": dict(radius="0.5 um", surrogate=surrogates["diameter"]),
            "radius as the unit (before issue 19)": dict(diameter="0.5 um", surrogate=surrogates["radius"]),
        }
        if QUICK:
            runs.pop("diameter as the unit (radius = 0.5 um given)")
        rows = []
        for label, kwargs in runs.items():
            res = fit(recording, speed="0.5 um/s", distance="100 nm", workers=2, lumped=False, compile="fast",
                      compare_geometries=False, **kwargs)
            d = res.dimensional
            rows.append(dict(convention=label, t_ve_s=d["t_ve"], k_m2_per_Pa_s=d["k"], c_Pa=d["c"],
                             kc_m2_per_s=d["k"] * d["c"], tau_ve=res.estimates["tau_ve"], tau_pe=res.estimates["tau_pe"]))
    truth_row = dict(convention="truth", t_ve_s=T_VE, k_m2_per_Pa_s=K, c_Pa=C, kc_m2_per_s=K * C,
                     tau_ve=groups["tau_ve"], tau_pe=groups["tau_pe"])
    with open(OUT / f"{TAG}fit_si_recovery.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(truth_row))
        w.writeheader()
        w.writerows([truth_row] + rows)
    print(f"{'convention':46s} {'t_ve [s]':>9s} {'k [m2/(Pa s)]':>14s} {'c [Pa]':>8s} {'k c [m2/s]':>11s}"
          f" {'k c / truth':>11s}")
    for r in [truth_row] + rows:
        print(f"{r['convention']:46s} {r['t_ve_s']:9.4g} {r['k_m2_per_Pa_s']:14.4g} {r['c_Pa']:8.4g} "
              f"{r['kc_m2_per_s']:11.4g} {r['kc_m2_per_s'] / (K * C):11.3f}")
    print(f"table: {OUT / f'{TAG}fit_si_recovery.csv'}")
    return [truth_row] + rows


rows = main()


# %%
def ratios(row):
    """Each SI estimate over its truth."""
    return dict(t_ve=row["t_ve_s"] / T_VE, k=row["k_m2_per_Pa_s"] / K, c=row["c_Pa"] / C, kc=row["kc_m2_per_s"] / (K * C))


write_headline("fit_si_recovery", QUICK, diameter=ratios(rows[1]), radius_as_unit=ratios(rows[-1]))
