"""Benchmark (issue 35 item 3): what the comparison-only diagnostics cost, and what judging every observable did to
the adaptive steps.

Three runs of each scene, interleaved (--repeat rounds), in this process:
  * "judged all" — the behaviour before issue 35: the diagnostics (boundary-integral forces, the mixture's traction,
    the mean bead pressures) computed at every trial step and judged by the step-size controller with the forces;
  * "diagnostics" — today's run with simulate(diagnostics=True): the same series, computed after a step is
    accepted, the controller judging the force only;
  * "default" — today's default run: the force judged, no diagnostics.
Reported: steps, rejected steps, wall time and E_A of each, and the ratios to "judged all".

Run: python studies/bench_diagnostics.py [--repeat 3] [--geometry planar|axisymmetric|both]
"""
import sys
import time

from ngcyto import Scene, simulate
from ngcyto.experiments import BeadPull

REPEAT = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 3
GEOMETRY = sys.argv[sys.argv.index("--geometry") + 1] if "--geometry" in sys.argv else "both"


class JudgedAll(BeadPull):
    """The bead pull as it was: every observable, diagnostics included, at every trial step, all judged."""

    controlled = None

    def observe(self, problem, scene, t):
        out = super().observe(problem, scene, t)
        out.update(super().diagnose(problem, scene, t))
        return out

    def diagnose(self, problem, scene, t):
        return {}


def main() -> None:
    scenes = {"planar": Scene(output_times=()), "axisymmetric": Scene(geometry="axisymmetric", output_times=())}
    if GEOMETRY != "both":
        scenes = {GEOMETRY: scenes[GEOMETRY]}
    variants = {"judged all": dict(experiment=JudgedAll()), "diagnostics": dict(diagnostics=True), "default": {}}
    for name, scene in scenes.items():
        simulate(scene, compile="fast")  # build and compile once: the rounds below time the runs, not the build
        times = {v: [] for v in variants}
        last = {}
        for _ in range(REPEAT):
            for v, kw in variants.items():
                t0 = time.perf_counter()
                r = simulate(scene, compile="fast", **kw)
                times[v].append(time.perf_counter() - t0)
                last[v] = r
        ref = min(times["judged all"])
        print(f"{name} (Scene({'' if name == 'planar' else 'geometry=axisymmetric'}), {REPEAT} interleaved rounds, "
              "best wall time):")
        for v in variants:
            r = last[v]
            print(f"  {v:<12} steps {r.stats['nsteps']:>3} (rejected {r.stats.get('rejected_steps', 0)}), "
                  f"{min(times[v]):6.2f} s (x{min(times[v]) / ref:.2f}), E_A {r.apparent_modulus:.6g}")


if __name__ == "__main__":
    main()
