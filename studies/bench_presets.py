"""Benchmark (issue 6 item 6): the seven Fig. 5 baselines at a quality preset, on 2 cores.

Runs the seven scenes (hold 1) as two worker processes with one NGSolve thread each — the way
``ngcyto sweep`` runs points — into a fresh temporary store, and prints the wall time of the whole
batch (process start-up and form compilation included) with the per-point wall times and E_A.
The E_A error of each preset against the h/4 reference is measured by ``studies/presets.py``.

    python studies/bench_presets.py [--quality standard] [--workers 2] [--compile auto|fast|real|none] [--h-bead H]
                                    [--formulation auto|reduced] [--geometry planar|axisymmetric]

``--formulation reduced`` runs the reduced form's preset (REDUCED_QUALITY_PRESETS, the presets until
2026-12-16) instead of the presets' ``auto`` (five-field on the baselines).

``--compile auto`` (default) compiles the forms to C++ where ngscxx exists (once per worker, included
in the wall time) — the way ``ngcyto sweep`` runs; ``fast`` is NGSolve's interpreted Compile.
"""
import argparse
import tempfile
import time

from ngcyto import Scene
from ngcyto.analysis import BASELINE_POINTS
from ngcyto.sweeps import point_key, run_scenes

parser = argparse.ArgumentParser()
parser.add_argument("--quality", default="standard", choices=("draft", "standard", "publication"))
parser.add_argument("--workers", type=int, default=2)
parser.add_argument("--compile", default="auto", choices=("auto", "fast", "real", "none"))
parser.add_argument("--h-bead", type=float, default=None, help="override the preset's h_bead (a candidate setting)")
parser.add_argument("--formulation", default=None, choices=("auto", "reduced", "five-field"),
                    help="override the preset's formulation (reduced: the reduced form's preset mesh)")
parser.add_argument("--geometry", default="planar", choices=("planar", "axisymmetric"),
                    help="axisymmetric: the spherical bead at its own presets (AXISYMMETRIC_QUALITY_PRESETS)")
args = parser.parse_args()

if __name__ == "__main__":
    extra = {} if args.h_bead is None else dict(h_bead=args.h_bead)
    extra["geometry"] = args.geometry
    if args.formulation is not None:
        extra["formulation"] = args.formulation
    scenes = {reg: Scene.preset(args.quality, tau_ve=tv, tau_pe=tp, hold_time=1.0, output_times=(), **extra)
              for reg, (tv, tp) in BASELINE_POINTS.items()}
    walls = {}
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        store = run_scenes(scenes.values(), tmp, workers=args.workers, threads=1, compile=args.compile,
                           report=lambda rec: walls.update({rec["key"]: rec.get("wall_time", 0.0)}))
        wall = time.perf_counter() - t0
        for reg, s in scenes.items():
            key = point_key(s)
            done = store.read(key) if store.is_done(key) else {}
            print(f"{reg:<4} {'done' if done else 'failed':<7} {walls.get(key, 0):7.1f} s  ndof {done.get('ndof', '-')}  "
                  f"steps {done.get('nsteps', '-')}  E_A {done.get('apparent_modulus', float('nan')):.5f}")
    form = next(iter(scenes.values())).resolved_formulation
    print(f"seven baselines at quality={args.quality!r} ({form}){'' if args.h_bead is None else f', h_bead={args.h_bead:g}'}, compile={args.compile!r}: {wall:.1f} s wall on {args.workers} workers "
          f"(target <= 120 s for 'standard')")
