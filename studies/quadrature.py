"""Study (issue 6 item 2): what the volume quadrature costs and what it changes.

Until 2026-12-16 every volume form and the history used ``IntegrationRuleSpace(order=2·order_u)``,
which carries the rule of degree 4·order_u — degree 8, 25 points per triangle, for Taylor–Hood,
degree 4 (6 points) for P1-stabilized.  The default is now degree 2·order_u (6 and 3 points;
``Scene.quadrature_degree``).  This study runs the seven Fig. 5 baselines (hold 1) at both degrees
for both discretizations on one mesh, as a sweep runs them (2 workers × 1 thread, compiled forms),
and prints E_A, its relative change, and the time spent in linearizations per linearized iteration.

    python studies/quadrature.py [--quality standard] [--h-bead H] [--workers 2]

Results are stored in ``studies/out/quadrature`` (resumable, content-addressed); the table is
printed and written to ``studies/out/quadrature.csv``.
"""
import argparse
import csv
from pathlib import Path

from ngcyto import Scene
from ngcyto.analysis import BASELINE_POINTS
from ngcyto.sweeps import point_key, run_scenes

parser = argparse.ArgumentParser()
parser.add_argument("--quality", default="standard", choices=("draft", "standard", "publication"))
parser.add_argument("--h-bead", type=float, default=None)
parser.add_argument("--workers", type=int, default=2)
parser.add_argument("--out", default=str(Path(__file__).parent / "out" / "quadrature"))
args = parser.parse_args()

# (discretization, old degree, new degree)
CASES = (("taylor-hood", 8, 4), ("p1-stabilized", 4, 2))

if __name__ == "__main__":
    extra = {} if args.h_bead is None else dict(h_bead=args.h_bead)
    scenes = {}
    for disc, old, new in CASES:
        for reg, (tv, tp) in BASELINE_POINTS.items():
            for deg in (old, new):
                scenes[(disc, reg, deg)] = Scene.preset(args.quality, tau_ve=tv, tau_pe=tp, hold_time=1.0,
                                                        output_times=(), discretization=disc,
                                                        quadrature_degree=deg, **extra)
    store = run_scenes(scenes.values(), args.out, workers=args.workers, threads=1, compile="auto",
                       report=lambda rec: print(f"  done {rec['key']} {rec.get('wall_time', 0):.1f} s", flush=True))
    rows = []
    print(f"quality={args.quality!r}{'' if args.h_bead is None else f', h_bead={args.h_bead:g}'}; "
          "E_A at the old and the new default quadrature degree, hold 1, 2 workers")
    print(f"{'discretization':14s} {'reg':4s} {'deg':>3s} {'E_A':>10s} {'deg':>3s} {'E_A':>10s} {'rel. change':>11s} "
          f"{'wall old':>8s} {'wall new':>8s} {'speed-up':>8s}")
    for disc, old, new in CASES:
        for reg in BASELINE_POINTS:
            a, b = (store.read(point_key(scenes[(disc, reg, g)])) for g in (old, new))
            rel = b["apparent_modulus"] / a["apparent_modulus"] - 1
            rows.append(dict(discretization=disc, regime=reg, degree_old=old, degree_new=new,
                             E_A_old=a["apparent_modulus"], E_A_new=b["apparent_modulus"], relative_change=rel,
                             wall_old=a["wall_time"], wall_new=b["wall_time"], ndof=a["ndof"],
                             nsteps_old=a["nsteps"], nsteps_new=b["nsteps"]))
            print(f"{disc:14s} {reg:4s} {old:3d} {a['apparent_modulus']:10.6f} {new:3d} {b['apparent_modulus']:10.6f} "
                  f"{rel:11.2e} {a['wall_time']:8.1f} {b['wall_time']:8.1f} {a['wall_time'] / b['wall_time']:8.2f}")
        sub = [r for r in rows if r["discretization"] == disc]
        print(f"{disc}: max |relative change| {max(abs(r['relative_change']) for r in sub):.2e}; "
              f"wall {sum(r['wall_old'] for r in sub):.1f} s -> {sum(r['wall_new'] for r in sub):.1f} s "
              f"(x{sum(r['wall_old'] for r in sub) / sum(r['wall_new'] for r in sub):.2f})")
    out_csv = Path(args.out).with_suffix(".csv")
    with open(out_csv, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"written {out_csv}")
