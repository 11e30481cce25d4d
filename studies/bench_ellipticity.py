"""Benchmark (issue 36 item 5): the cost of the ellipticity check, a run with it beside the same run without.

Runs, interleaved in one process (each repeated ``--repeat`` times; medians reported): the default planar bead pull
and the axisymmetric one at ``Scene.preset("standard")``, each with ``ellipticity_check = "on"`` and ``"off"``,
forms compiled ("fast"), ``threads`` NGSolve threads.  Prints wall time, the check's own time and the ratio.

    python studies/bench_ellipticity.py [--repeat 2] [--threads 2]
"""
import argparse
import statistics

from ngcyto import Scene, simulate

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--repeat", type=int, default=2)
parser.add_argument("--threads", type=int, default=2)
args = parser.parse_args()

CASES = {"planar": lambda check: Scene(ellipticity_check=check, output_times=()),
         "axisymmetric (standard)": lambda check: Scene.preset("standard", geometry="axisymmetric",
                                                               ellipticity_check=check, output_times=())}
walls = {(name, check): [] for name in CASES for check in ("on", "off")}
spent = {name: [] for name in CASES}
steps = {}
for k in range(args.repeat):
    for name, make in CASES.items():
        # interleaved, the order alternating: the machine's load (and the process's first-run costs) fall alike
        for check in (("on", "off") if k % 2 else ("off", "on")):
            r = simulate(make(check), compile="fast", threads=args.threads)
            walls[name, check].append(r.stats["wall_time"])
            if check == "on":
                spent[name].append(r.stats["ellipticity_time"])
            steps[name, check] = r.stats["nsteps"]
for name in CASES:
    on, off = statistics.median(walls[name, "on"]), statistics.median(walls[name, "off"])
    check = statistics.median(spent[name])
    n = steps[name, "on"] + 1
    print(f"{name:24s}: on {on:6.1f} s, off {off:6.1f} s ({on / off:.2f}x; steps {steps[name, 'on']}, "
          f"{steps[name, 'off']}); the check {check:.1f} s over {n} states ({check / n:.3f} s each, {check / on:.0%} "
          "of the run)")
    print(f"{'':24s}  all runs: on {[round(w, 1) for w in walls[name, 'on']]}, off {[round(w, 1) for w in walls[name, 'off']]}")
