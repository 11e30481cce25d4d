"""Benchmark (issue 7 item 8, issue 19): a 3-parameter fit (tau_ve, tau_pe, stiffness) of a 200-point curve with
the shipped surrogate; target <= 2 min on 2 cores (issue 19: a 2000-sample recording in <= 1 min, --samples 2000).
Also the surrogate-only fit (--no-local path).

Run: python studies/bench_fit.py [--geometry planar|axisymmetric] [--samples N]
The curve is regime V (tau_ve = tau_pe = 1) simulated on the default mesh with a finer time grid than
the fit uses, a = V = 0.5 um(/s), 2 % noise, 1 pN offset.  Both fits run in this process, one after
the other, on the same recording.
"""
import sys
import time

import numpy as np
from scipy.interpolate import PchipInterpolator

from ngcyto import fit, simulate
from ngcyto.recording import Recording, force_scale
from ngcyto.surrogate import default_surrogate

D, V, C = 1e-6, 1e-6, 100.0  # bead diameter a (the model's unit of length), speed, stiffness: a/V = 1 s
GEOMETRY = sys.argv[sys.argv.index("--geometry") + 1] if "--geometry" in sys.argv else "planar"
SAMPLES = int(sys.argv[sys.argv.index("--samples") + 1]) if "--samples" in sys.argv else 200
sur = default_surrogate(GEOMETRY)  # the shipped surrogate of that geometry; its base scene is the model simulated
truth = simulate(sur.base.replace(tau_ve=1.0, tau_pe=1.0, dt=0.005, hold_dt_growth=1.1))
t = np.linspace(-0.1, sur.base.displacement + sur.base.hold_time, SAMPLES)
F = np.where(t > 0, PchipInterpolator(truth.time, truth.force)(np.clip(t, 0, truth.time[-1])), 0.0) * force_scale(D, C)
y = F + np.random.default_rng(0).normal(0, 0.02 * F.max(), t.size) + 1e-12
rec = Recording(time=t, force=y, diameter=D, speed=V, distance=sur.base.displacement * D, force_unit="pN")

rows = []
for label, kwargs in (("full (surrogate + direct + profiles)", dict(local=True)),
                      ("surrogate only (--no-local)", dict(local=False))):
    t0 = time.perf_counter()
    res = fit(rec, surrogate=sur, **kwargs)
    wall = time.perf_counter() - t0
    tm = res.timings
    rows.append((label, wall, res.simulations, tm, res))
    print(f"{label:<38} {wall:6.1f} s  (global {tm['global_stage']:.1f}, local {tm['local_stage']:.1f} with "
          f"{res.simulations} simulations, profiles {tm['uncertainty']:.1f}, regime+lumped "
          f"{tm['regime_and_lumped']:.1f})  tau_ve {res.estimates['tau_ve']:.4g} tau_pe {res.estimates['tau_pe']:.4g} "
          f"c {res.dimensional['c']:.4g} Pa; 95 % intervals "
          + ", ".join(f"{k} [{res.intervals[k]['low'] or 0:.3g}, {res.intervals[k]['high'] or float('inf'):.3g}]"
                      for k in ("tau_ve", "tau_pe") if k in res.intervals))
full = rows[0][1]
target = 60 if SAMPLES >= 2000 else 120
print(f"geometry {GEOMETRY}, {SAMPLES} samples; target: full 3-parameter fit <= {target} s: {full:.1f} s -> "
      f"{'met' if full <= target else 'NOT met'}")
