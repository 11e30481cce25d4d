"""Benchmark (issue 20 item 8): what an axisymmetric run costs beside a planar one at the same E_A accuracy.

For each geometry — planar (the paper's axes network) and axisymmetric (the isotropic network) — the seven Fig. 5
baselines run at a ladder of settings and at that geometry's own h/4 reference (the "standard" preset's mesh at a
quarter of its h_bead and h_far, a sixteenth of its step tolerance — second order in Δt: ≈ Δt/4 — and no hold:
E_A, Eq. 45, is a property of the loading phase).  Every point is a run of the sweep machinery (content-addressed
store ``studies/out/bench-axisymmetric/``, resumable), two worker processes with one NGSolve thread each, so the
wall times of both geometries are measured side by side in one run.  Prints, per setting, the largest |E_A error|
over II–VII against its own geometry's reference (I: E_A ≈ 0, a relative error compares round-off) and the
wall time of the seven runs (the paper's hold, 1.0); then the cost ratio axisymmetric / planar of the settings
that reach the same accuracy.

    python studies/bench_axisymmetric.py [--quick]
    python studies/bench_axisymmetric.py --compiled [--quality draft]

``--compiled``: the seven baselines at one preset of each geometry with the forms compiled to C++
(``compile = "real"``, what a sweep of ≥ 50 points per worker uses), in this process with one NGSolve thread,
each geometry's Problem built (and compiled) once and reused by its seven runs; prints the compilation time and
the wall time of the seven runs of each, and their ratio.
"""
import json
import sys

import numpy as np

from ngcyto import Scene
from ngcyto.analysis import BASELINE_POINTS
from ngcyto.scene import AXISYMMETRIC_QUALITY_PRESETS, QUALITY_PRESETS
from ngcyto.sweeps import point_key, run_scenes

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from _headline import output_folder  # noqa: E402

QUICK = "--quick" in sys.argv
OUT = output_folder(None)
TAG = "quick-" if QUICK else ""

std = QUALITY_PRESETS["standard"]
AXI = AXISYMMETRIC_QUALITY_PRESETS
LADDER = {
    "planar": {name: dict(p) for name, p in QUALITY_PRESETS.items()},
    "axisymmetric": {**{name: dict(p) for name, p in AXI.items()},
                     "h0.3-q11": dict(AXI["draft"], h_bead=0.3),
                     "planar-standard": dict(std)},
}
GEOMETRY = {"planar": dict(geometry="planar"), "axisymmetric": dict(geometry="axisymmetric")}
reference = dict(std, h_bead=std["h_bead"] / 4, h_far=std["h_far"] / 4, dt_tolerance=std["dt_tolerance"] / 16,
                 hold_time=0.0)
REGIMES = dict(BASELINE_POINTS)
base = dict(hold_time=1.0, output_times=())
if QUICK:
    REGIMES = {k: REGIMES[k] for k in ("II", "VI")}
    base.update(domain_size=20.0)
    LADDER = {g: {k: dict(v, h_bead=0.4, h_far=5.0) for k, v in lad.items() if k in ("draft", "standard")}
              for g, lad in LADDER.items()}
    reference.update(h_bead=0.2, h_far=2.5)

points = []
for geo, ladder in LADDER.items():
    for name, setting in {**ladder, "reference": reference}.items():
        for regime, (tv, tp) in REGIMES.items():
            points.append((geo, name, regime, Scene(**{**base, **setting, **GEOMETRY[geo]}, tau_ve=tv, tau_pe=tp)))
names = {point_key(s): (g, n, r) for g, n, r, s in points}


def report(rec: dict) -> None:
    g, n, r = names[rec["key"]]
    print(f"{g:<13} {n:<20} {r:<4} {rec['status']} {rec.get('wall_time', 0):7.1f} s {rec.get('error', '')}",
          flush=True)


def compiled_ratio(quality: str) -> None:
    import time

    import ngsolve as ngs

    from ngcyto import simulate
    from ngcyto.experiments import EXPERIMENTS
    from ngcyto.problem import Problem

    ngs.SetNumThreads(1)
    walls = {}
    for geo in LADDER:
        scenes = [Scene.preset(quality, geometry=geo, tau_ve=tv, tau_pe=tp, compile="real", **base)
                  for tv, tp in REGIMES.values()]
        exp = EXPERIMENTS[scenes[0].experiment]
        t0 = time.perf_counter()
        problem = Problem(scenes[0], exp.mesh(scenes[0]), exp.boundary_spec(scenes[0]))
        simulate(scenes[1], problem=problem)  # compiles the forms (and warms the caches)
        build = time.perf_counter() - t0
        t0 = time.perf_counter()
        E = [simulate(sc, problem=problem).apparent_modulus for sc in scenes]
        walls[geo] = time.perf_counter() - t0
        print(f"{geo:<13} {quality}: build + compile + one run {build:.1f} s; seven runs {walls[geo]:.1f} s; E_A "
              + ", ".join(f"{r} {e:.5f}" for r, e in zip(REGIMES, E)), flush=True)
    print(f"axisymmetric / planar, seven runs with compiled forms at '{quality}': "
          f"{walls['axisymmetric'] / walls['planar']:.2f}")


if __name__ == "__main__" and "--compiled" in sys.argv:
    compiled_ratio(sys.argv[sys.argv.index("--quality") + 1] if "--quality" in sys.argv else "draft")
elif __name__ == "__main__":
    # the references first (the most expensive), so that the two workers finish together
    # (the references in a store of their own: the ladder's store can be deleted to time it again, side by side)
    todo = sorted(points, key=lambda p: (p[1] != "reference", p[3].h_bead))
    stores = {}
    for part, selected in (("references", [p for p in todo if p[1] == "reference"]),
                           ("ladder", [p for p in todo if p[1] != "reference"])):
        stores[part] = run_scenes([p[3] for p in selected], OUT / f"{TAG}bench-axisymmetric-{part}", workers=2,
                                  threads=1, compile="fast", report=report)
    E, wall = {}, {}
    for g, n, r, s in points:
        key = point_key(s)
        store = stores["references" if n == "reference" else "ladder"]
        if store.is_done(key):
            rec = store.read(key)
            E[g, n, r], wall[g, n, r] = rec["apparent_modulus"], rec["wall_time"]
    summary = {}
    print(f"\n{'geometry':<13} {'setting':<20} {'max |err| % II-VII':>18} {'wall s (7 runs)':>16}  per-regime error %")
    for geo, ladder in LADDER.items():
        for name in ladder:
            graded = [r for r in REGIMES if r != "I"]
            if not all((geo, name, r) in E and (geo, "reference", r) in E for r in REGIMES):
                print(f"{geo:<13} {name:<20} (not all runs done)")
                continue
            err = {r: 100 * (E[geo, name, r] / E[geo, "reference", r] - 1) for r in REGIMES}
            worst = max(abs(err[r]) for r in graded)
            total = sum(wall[geo, name, r] for r in REGIMES)
            summary[f"{geo}/{name}"] = dict(max_error=worst, wall=total, errors=err,
                                            E_A={r: E[geo, name, r] for r in REGIMES})
            print(f"{geo:<13} {name:<20} {worst:>18.2f} {total:>16.1f}  "
                  + ", ".join(f"{r} {e:+.2f}" for r, e in err.items()))
    if "planar/standard" in summary and "axisymmetric/standard" in summary:
        ratio = summary["axisymmetric/standard"]["wall"] / summary["planar/standard"]["wall"]
        print(f"\naxisymmetric 'standard' / planar 'standard' wall time: {ratio:.2f} "
              f"(max |E_A error| {summary['axisymmetric/standard']['max_error']:.2f} % vs "
              f"{summary['planar/standard']['max_error']:.2f} %)")

    # the Fig. 5 analogue at L = 100: the seven baselines' force curves, E_A and force-curve labels of both
    # geometries at their "standard" preset (read from the ladder's store; nothing is recomputed)
    from ngcyto.plotting import subplots
    from ngcyto.result import Result

    fig, axes = subplots(1, 2, figsize=(10, 3.8))
    print(f"\n{'regime':<7}" + "".join(f"{g + ' E_A':>20}{'label':>7}" for g in LADDER))
    table = {}
    for regime in REGIMES:
        row = []
        for ax, geo in zip(axes, LADDER):
            scene = next(s for g, n, r, s in points if (g, n, r) == (geo, "standard", regime))
            key = point_key(scene)
            if not stores["ladder"].is_done(key):
                row.append((float("nan"), "-"))
                continue
            rec, res = stores["ladder"].read(key), Result.load(stores["ladder"].point_dir(key))
            ax.plot(res.time, res.force / max(abs(res.force).max(), 1e-300), label=regime)
            row.append((rec["apparent_modulus"], rec["label"]))
        table[regime] = row
        print(f"{regime:<7}" + "".join(f"{E:>20.5f}{lab:>7}" for E, lab in row))
    for ax, geo in zip(axes, LADDER):
        ax.set(xlabel="t* (time on a/V)", ylabel="F* / max F*", title=f"{geo} (\"standard\", L = 100)")
        ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(OUT / f"{TAG}bench-axisymmetric-baselines.png", dpi=120)
    (OUT / f"{TAG}bench-axisymmetric.json").write_text(json.dumps(dict(settings=summary, baselines=table), indent=2,
                                                                default=float))
