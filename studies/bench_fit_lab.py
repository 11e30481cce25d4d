"""Benchmark and coverage of the fit on recordings made as labs make them (issue 39).

The truth is the 3D bead of issue 39 (t_ve 1 s, k 1e-14 m^4/(N s), c 100 Pa, a 1 um bead at 1 um/s over 100 nm, a 2 s
hold: tau_ve = tau_pe = 1) simulated at h_bead 0.05 — finer than the shipped axisymmetric surrogate and the fit's
direct simulations (0.1) — and sampled as an instrument does: from t = 0 (no baseline), at --rate Hz (default
1000: 2101 samples), with Gaussian noise of 2 % of the peak, one draw per seed 0 .. N-1 (no chosen seeds).  Each
draw is fitted as `ngcyto fit` does by default (3D, free tau_ve, tau_pe, scale; the other geometry's comparison
off); the coverage of the 95 % intervals of tau_ve, tau_pe and c, the model-adequacy verdicts and the wall time of
each fit are written to studies/out/bench_fit_lab.csv and summarized.  --nonmodel also fits the power-law,
double-exponential and dashpot recordings of tests/test_fit_trust.py once each.

--onset only measures the ramp onset detect_ramp reads (what --ramp-start auto uses) over 30 draws per case: the
ramp at 0, 0.2 and 0.5 s, 1 kHz and 200 Hz (seconds; no fit).

Run: python studies/bench_fit_lab.py [--draws N] [--rate HZ] [--nonmodel] [--onset]   (about 1 min a draw on 2 cores)
"""
import csv
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.stats import binom

from ngcyto import Scene, fit, simulate
from ngcyto.lumped import power_law_basis
from ngcyto.recording import Recording, force_scale

D, V, C = 1e-6, 1e-6, 100.0
DRAWS = int(sys.argv[sys.argv.index("--draws") + 1]) if "--draws" in sys.argv else 40
RATE = float(sys.argv[sys.argv.index("--rate") + 1]) if "--rate" in sys.argv else 1000.0
OUT = Path(__file__).parent / "out"


def inside(iv, truth):
    lo = -math.inf if iv.get("low") is None else iv["low"]
    hi = math.inf if iv.get("high") is None else iv["high"]
    return lo <= truth <= hi


def nonmodel(kind: str) -> Recording:
    t = np.arange(0.0, 2.1 + 1e-12, 1e-3)
    if kind == "power-law":
        F = power_law_basis(t, 1.0, 0.1, 0.3)[:, 0]
    elif kind == "double-exponential":
        u = np.linspace(0, 2.1, 4201)
        G = 0.6 * np.exp(-u / 0.05) + 0.4 * np.exp(-u / 0.8)
        Gi = np.concatenate([[0], np.cumsum(0.5 * (G[1:] + G[:-1]) * np.diff(u))])
        F = np.interp(np.clip(t, 0, None), u, Gi) - np.interp(np.clip(t - 0.1, 0, None), u, Gi)
    else:
        F = ((t > 0) & (t <= 0.1)).astype(float)
    F = F / F.max() * 15e-12 + np.random.default_rng(1).normal(0, 0.02 * 15e-12, t.size)
    return Recording(time=t, force=F, diameter=D, speed=V, distance=0.1 * D, source=kind)


def onset_errors(truth) -> None:
    """Mean and spread of the detected onset minus the true ramp start (2 % noise, 30 seeded draws per case)."""
    from ngcyto.fitting.guardrails import detect_ramp

    for lead, rate in ((0.0, 1000.0), (0.2, 1000.0), (0.5, 1000.0), (0.2, 200.0)):
        t = np.arange(0.0, lead + 2.1 + 1e-12, 1.0 / rate)
        s = t - lead
        F = np.where(s > 0, PchipInterpolator(truth.time, truth.force)(np.clip(s, 0, truth.time[-1])), 0.0)
        e = [detect_ramp(t, F + np.random.default_rng(seed).normal(0, 0.02 * F.max(), t.size)).onset - lead
             for seed in range(30)]
        print(f"ramp at {lead:g} s, {rate:g} Hz: onset error mean {np.mean(e) * 1e3:+.2f} ms, sd "
              f"{np.std(e) * 1e3:.2f} ms (ramp 100 ms)")


def main() -> None:
    OUT.mkdir(exist_ok=True)
    truth = simulate(Scene(geometry="axisymmetric", h_bead=0.05, hold_time=2.0, output_times=(), tau_ve=1.0,
                           tau_pe=1.0), compile="fast")
    if "--onset" in sys.argv:
        onset_errors(truth)
        return
    t = np.arange(0.0, 2.1 + 1e-12, 1.0 / RATE)
    F = np.where(t > 0, PchipInterpolator(truth.time, truth.force)(np.clip(t, 0, truth.time[-1])), 0.0)
    F = F * force_scale(D, C)
    rows = []
    for seed in range(DRAWS):
        y = F + np.random.default_rng(seed).normal(0, 0.02 * F.max(), t.size)
        rec = Recording(time=t, force=y, diameter=D, speed=V, distance=0.1 * D, source=f"draw {seed}")
        t0 = time.perf_counter()
        res = fit(rec, compare_geometries=False)
        wall = time.perf_counter() - t0
        iv = res.intervals
        row = dict(seed=seed, samples=t.size, wall_s=round(wall, 1), simulations=res.simulations,
                   tau_ve=res.estimates["tau_ve"], tau_pe=res.estimates["tau_pe"], c=res.dimensional["c"],
                   tau_ve_in=inside(iv["tau_ve"], 1.0), tau_pe_in=inside(iv["tau_pe"], 1.0),
                   c_in=iv["scale"]["c_low"] <= C <= iv["scale"]["c_high"], adequate=res.model_adequate,
                   noise=res.noise_model["method"], warnings=len(res.warnings))
        rows.append(row)
        print(row, flush=True)
        with open(OUT / "bench_fit_lab.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    n = len(rows)
    lo = int(binom.ppf(0.01, n, 0.95))
    print(f"{n} draws at {RATE:g} Hz ({t.size} samples): coverage tau_ve {sum(r['tau_ve_in'] for r in rows)}/{n}, "
          f"tau_pe {sum(r['tau_pe_in'] for r in rows)}/{n}, c {sum(r['c_in'] for r in rows)}/{n} (95 % nominal: "
          f"{lo} or more is consistent at the 1 % level); adequate {sum(r['adequate'] for r in rows)}/{n}; fit wall "
          f"time median {np.median([r['wall_s'] for r in rows]):.0f} s, max {max(r['wall_s'] for r in rows):.0f} s")
    if "--nonmodel" in sys.argv:
        for kind in ("power-law", "double-exponential", "viscous"):
            t0 = time.perf_counter()
            res = fit(nonmodel(kind), compare_geometries=False)
            print(f"{kind}: model_adequate {res.model_adequate}, tau_ve {res.estimates['tau_ve']:.3g}, "
                  f"regime {res.regime} {res.regime_probability or '(not assessed)'}, Ljung-Box p "
                  f"{res.adequacy['ljung_box_p']:.2g}, best alternative {res.adequacy['best_alternative']} "
                  f"(dAIC {res.adequacy['delta_aic']:.0f}), {time.perf_counter() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    main()
