"""Benchmark and check (issue 36 item 4): a 3D power-law recording fitted with each relaxation model.

The recording: the axisymmetric model with power-law relaxation (β = --beta, default 0.3; τ_ve = 0.03, τ_pe = 1;
a = 1 µm, V = 1 µm/s, c = 100 Pa, 100 nm travel, 2 s hold) simulated at h_bead 0.05 — finer than the shipped 3D
surrogate's base (0.1), which the fit's direct simulations use — sampled at 1 kHz from t = 0 (2101 samples) with
2 % Gaussian noise (seed 5).  ngcyto.fitting.compare_relaxation fits the models of --models (default single,
power-law, two-branch) with free tau_ve, tau_pe, scale and the model's own parameters on 2 workers; printed: the
comparison table, each model's simulations, stage times and adequacy, and β's error against the truth.

Run: python studies/bench_fit_relaxation.py [--beta 0.3] [--models single,power-law] [--compile auto|fast]
"""
import sys
import time

import numpy as np
from scipy.interpolate import PchipInterpolator

from ngcyto import Scene, simulate
from ngcyto.fitting import compare_relaxation
from ngcyto.recording import Recording, force_scale


def arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


BETA = float(arg("--beta", 0.3))
MODELS = tuple(arg("--models", "single,power-law,two-branch").split(","))
COMPILE = arg("--compile", "auto")
D, V, C = 1e-6, 1e-6, 100.0


def main() -> None:
    truth = Scene(geometry="axisymmetric", h_bead=0.05, hold_time=2.0, output_times=(), tau_ve=0.03, tau_pe=1.0,
                  relaxation="power-law", power_law_exponent=BETA)
    r = simulate(truth, compile="fast")
    t = np.arange(0.0, 0.1 + 2.0 + 1e-12, 1e-3)
    F = np.where(t > 0, PchipInterpolator(r.time, r.force)(np.clip(t, 0, r.time[-1])), 0.0) * force_scale(D, C)
    F = F + np.random.default_rng(5).normal(0, 0.02 * F.max(), t.size)
    rec = Recording(time=t, force=F, diameter=D, speed=V, distance=0.1 * D, source="power-law 3D")
    t0 = time.perf_counter()
    cmp = compare_relaxation(rec, models=MODELS, workers=2, compile=COMPILE)
    print(f"{t.size} samples, beta {BETA}, compile {COMPILE}: compared in {time.perf_counter() - t0:.0f} s")
    print(cmp.table())
    for m, f in cmp.fits.items():
        print(f"  {m:<11} {f.simulations:>3} simulations, total {f.timings['total']:.0f} s (global "
              f"{f.timings['global_stage']:.0f}, local {f.timings['local_stage']:.0f}), adequate {f.model_adequate}")
    if "power-law" in cmp.fits:
        est = cmp.fits["power-law"].estimates["power_law_exponent"]
        iv = cmp.fits["power-law"].intervals["power_law_exponent"]
        print(f"beta {est:.4f} [{iv['low']:.3f}, {iv['high']:.3f}] against {BETA}: error {est - BETA:+.4f}")


if __name__ == "__main__":
    main()
