"""Benchmark (issue 38 items 3 and 6): the 3-parameter indentation fit's time and what it recovers.

For each indenter a truth is simulated on a finer mesh than the fit's (a punch at h_bead 0.025 against the fit's
0.05; a sphere at half the fit's automatic h_bead), with the default adaptive steps, in SI: a 5 µm radius pressed
0.5 µm in 0.1 s and held 5 s (a/V = 2 s), c = 1 kPa, t_ve = 1 s (τ_ve = 0.5), k = 5e-14 m⁴/(N s) (τ_pe = 1);
sampled at 500 Hz from 0.1 s before the approach with Gaussian noise of 1 % of the peak force, ``--draws`` noise
draws.  Each draw is fitted by ``ngcyto.fit(..., experiment="indentation")`` with its defaults (free τ_ve, τ_pe and
c; two worker processes) and timed; the table gives the estimates against the truth, whether each 95 % interval
covers it, the simulations and the wall time.

    python studies/bench_fit_indentation.py [--indenter flat sphere] [--draws 3]
"""
import argparse
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from ngcyto import Scene, fit, simulate
from ngcyto.indentation_recording import write_indentation_recording

A, C, T = 10e-6, 1e3, 2.0
TRUTH = dict(tau_ve=0.5, tau_pe=1.0)

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--indenter", nargs="+", default=["flat", "sphere"], choices=["flat", "sphere"])
parser.add_argument("--draws", type=int, default=3)
args = parser.parse_args()


def truth_curve(indenter: str):
    fit_mesh = Scene(experiment="indentation", indenter=indenter, indentation_depth=0.05).h_bead
    s = Scene(experiment="indentation", indenter=indenter, indentation_depth=0.05, hold_time=2.5, output_times=(),
              h_bead=fit_mesh / 2, **TRUTH)
    t0 = time.perf_counter()
    r = simulate(s, threads=2)
    print(f"{indenter}: truth at h_bead {s.h_bead:g} (the fit's {fit_mesh:g}) in {time.perf_counter() - t0:.0f} s",
          flush=True)
    return np.asarray(r.series["time"]) * T, np.asarray(r.series["force"]) * math.pi * A ** 2 * C


rows = []
with tempfile.TemporaryDirectory() as tmp:
    for indenter in args.indenter:
        tm, force = truth_curve(indenter)
        t = np.arange(-0.1, tm[-1], 1 / 500)
        clean = np.interp(t, tm, force, left=0.0)
        for draw in range(args.draws):
            path = Path(tmp) / f"{indenter}-{draw}.csv"
            noisy = clean + 0.01 * force.max() * np.random.default_rng(draw).standard_normal(t.size)
            write_indentation_recording(path, t + 0.1, noisy)
            t0 = time.perf_counter()
            r = fit(path, experiment="indentation", indenter=indenter, indenter_radius="5 um", depth="0.5 um",
                    ramp_time=0.1, ramp_start=0.1)
            wall = time.perf_counter() - t0
            covers = {k: r.intervals[k]["low"] <= TRUTH[k] <= r.intervals[k]["high"] for k in TRUTH}
            iv = r.intervals["scale"]
            covers["c"] = iv["c_low"] <= C <= iv["c_high"]
            rows.append(dict(indenter=indenter, draw=draw, wall=wall, sims=r.simulations, adequate=r.model_adequate,
                             tau_ve=r.estimates["tau_ve"], tau_pe=r.estimates["tau_pe"], c=r.dimensional["c"],
                             covers=covers))
            print(f"{indenter} draw {draw}: tau_ve {r.estimates['tau_ve']:.4f}, tau_pe {r.estimates['tau_pe']:.4f}, "
                  f"c {r.dimensional['c']:.1f} Pa ({r.dimensional['c'] / C - 1:+.2%}); covered "
                  f"{[k for k, v in covers.items() if v]}; adequate {r.model_adequate}; {r.simulations} simulations, "
                  f"{wall:.0f} s", flush=True)

print("\n| indenter | draws | median wall (s) | max wall (s) | simulations | tau_ve | tau_pe | c error | covered (ve, pe, c) |")
print("|---|---|---|---|---|---|---|---|---|")
for indenter in args.indenter:
    rs = [r for r in rows if r["indenter"] == indenter]
    walls = [r["wall"] for r in rs]
    cov = [sum(r["covers"][k] for r in rs) for k in ("tau_ve", "tau_pe", "c")]
    print(f"| {indenter} | {len(rs)} | {statistics.median(walls):.0f} | {max(walls):.0f} | "
          f"{min(r['sims'] for r in rs)}–{max(r['sims'] for r in rs)} | "
          f"{min(r['tau_ve'] for r in rs):.4f}–{max(r['tau_ve'] for r in rs):.4f} | "
          f"{min(r['tau_pe'] for r in rs):.3f}–{max(r['tau_pe'] for r in rs):.3f} | "
          f"{min(r['c'] / C - 1 for r in rs):+.2%}…{max(r['c'] / C - 1 for r in rs):+.2%} | "
          f"{cov[0]}/{len(rs)}, {cov[1]}/{len(rs)}, {cov[2]}/{len(rs)} |")
