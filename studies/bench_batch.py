"""Benchmark (issue 19, targets): a batch of 20 recordings fitted by `ngcyto fit FILES --out DIR` machinery
(`ngcyto.fitting.batch.fit_batch`) in <= 10 min on 2 cores, with the shipped surrogate of the geometry.

Run: python studies/bench_batch.py [--geometry axisymmetric|planar] [--recordings 20] [--samples 500] [--data DIR]

--data DIR keeps the simulated recordings (and their truths, truths.json) in DIR and reuses them when the same
command runs again (the 20 truths take minutes to simulate; they are not part of the timed batch).

The recordings are simulations of the shipped surrogate's base scene (finer time steps than the fit's: dt 0.005,
hold growth 1.1) at 20 (tau_ve, tau_pe) surrogate nodes drawn from [1e-2, 1e2]^2, a = 1 um, V = 1 um/s, c = 100 Pa, 2 % white noise and a
1 pN offset, written as CSV files into a temporary folder; the batch fits them two at a time (one process per
recording, the default), each with the default options of `ngcyto fit` (free tau_ve, tau_pe, stiffness; the
other geometry's comparison included).  Prints the wall time, the status of every recording and how many of
the 95 % intervals contain the truth.
"""
import csv
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import PchipInterpolator

from ngcyto import simulate
from ngcyto.fitting.batch import fit_batch
from ngcyto.recording import force_scale
from ngcyto.surrogate import default_surrogate


def arg(name, default, kind=str):
    return kind(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


GEOMETRY = arg("--geometry", "axisymmetric")
N_RECORDINGS = arg("--recordings", 20, int)
SAMPLES = arg("--samples", 500, int)
D, V, C, NOISE = 1e-6, 1e-6, 100.0, 0.02

sur = default_surrogate(GEOMETRY)
ve, pe = sur.axes["tau_ve"], sur.axes["tau_pe"]
inner = [(i, j) for i in range(len(ve)) for j in range(len(pe)) if 1e-2 <= ve[i] <= 1e2 and 1e-2 <= pe[j] <= 1e2]
rng = np.random.default_rng(19)
picked = [inner[k] for k in rng.choice(len(inner), size=N_RECORDINGS, replace=False)]
t = np.linspace(-0.1, sur.base.displacement + sur.base.hold_time, SAMPLES)  # a/V = 1 s: t* = t

folder = Path(arg("--data", "") or tempfile.mkdtemp(prefix="ngcyto-bench-batch-"))
folder.mkdir(parents=True, exist_ok=True)
stamp = dict(geometry=GEOMETRY, recordings=N_RECORDINGS, samples=SAMPLES)
known = json.loads((folder / "truths.json").read_text()) if (folder / "truths.json").exists() else {}
truths = known.get("truths", {}) if known.get("stamp") == stamp else {}
for n, (i, j) in enumerate([] if truths else picked):  # none to simulate when this command's are in the folder
    r = simulate(sur.base.replace(tau_ve=float(ve[i]), tau_pe=float(pe[j]), dt=0.005, hold_dt_growth=1.1))
    F = np.where(t > 0, PchipInterpolator(r.time, r.force)(np.clip(t, 0, r.time[-1])), 0.0) * force_scale(D, C)
    y = F + rng.normal(0, NOISE * F.max(), t.size) + 1e-12
    name = f"cell{n:02d}"
    truths[name] = dict(tau_ve=float(ve[i]), tau_pe=float(pe[j]), c=C)
    with open(folder / f"{name}.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time [s]", "force [pN]"])
        w.writerows(zip(t, y * 1e12))
if not known or known.get("stamp") != stamp:
    (folder / "truths.json").write_text(json.dumps(dict(stamp=stamp, truths=truths), indent=1))

out = Path(tempfile.mkdtemp(prefix="ngcyto-bench-batch-fits-"))  # fresh: a batch resumes finished fits
t0 = time.perf_counter()
rows = fit_batch([str(folder)], out, workers=2, diameter=f"{D * 1e6:g} um", speed=f"{V * 1e6:g} um/s",
                 distance=f"{sur.base.displacement * D * 1e9:g} nm", geometry=GEOMETRY)
wall = time.perf_counter() - t0
covered = {"tau_ve": 0, "tau_pe": 0, "c": 0}
for row in rows:
    truth = truths[row["name"]]
    line = f"{row['name']}: {row['status']}"
    if row["status"] == "done":
        for key, col in (("tau_ve", "tau_ve"), ("tau_pe", "tau_pe"), ("c", "c_Pa")):
            lo, hi = row[f"{col}_low"], row[f"{col}_high"]
            covered[key] += int((lo is None or lo <= truth[key]) and (hi is None or truth[key] <= hi))
        line += (f"  tau_ve {row['tau_ve']:.3g} (truth {truth['tau_ve']:.3g}), tau_pe {row['tau_pe']:.3g} "
                 f"(truth {truth['tau_pe']:.3g}), c {row['c_Pa']:.4g} Pa, regime {row['regime']}")
    else:
        line += f"  {row['error']}"
    print(line)
done = sum(r["status"] == "done" for r in rows)
print(f"geometry {GEOMETRY}: {len(rows)} recordings of {SAMPLES} samples, {done} fitted, in {wall:.0f} s "
      f"({wall / max(len(rows), 1):.1f} s per recording on 2 workers); 95 % intervals containing the truth: "
      + ", ".join(f"{k} {v}/{done}" for k, v in covered.items()))
print(f"target: 20 recordings <= 600 s: {'met' if wall <= 600 and done >= 20 else 'NOT met'} ({wall:.0f} s); "
      f"outputs in {out}")
