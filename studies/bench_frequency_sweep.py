"""Benchmark (issue 37 item 7): a 20-frequency G′(f), G″(f) sweep of one axisymmetric (3D) scene, reusing the built
problem across frequencies.

The protocol's fields (frequency, amplitude, periods; a ramp's travel; a held force) are runtime: one Problem — its
mesh, forms and compiled code — runs every frequency (``simulate(scene, problem=p)``; the path is the new scene's,
``BoundaryData.retarget``), and the elastic calibration of G′, G″ is computed once per mesh.  Reported: the build,
the calibration, each frequency's run (steps, Newton iterations) and the total against the target of 5 minutes; with
``--rebuild`` also the cost when every frequency builds its own Problem (as before the fields were runtime), measured
on the first ``--rebuild-count`` frequencies in the same process.

The scene: regime V's physics (τ_ve = τ_pe = 1) on the axisymmetric default mesh, amplitude 0.005, ``--periods``
periods (default 3: one transient, two fitted — the estimate's convergence test needs two), 40 steps a period (the
protocol's largest step), f = 0.01 … 100 log-spaced.

Run: python studies/bench_frequency_sweep.py [--periods 3] [--count 20] [--rebuild] [--rebuild-count 3]
"""
import sys
import time

import numpy as np

from ngcyto import Scene, simulate
from ngcyto.experiments import EXPERIMENTS
from ngcyto.problem import Problem


def _option(name: str, default: int) -> int:
    return int(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


PERIODS = _option("--periods", 3)
COUNT = _option("--count", 20)
REBUILD_COUNT = _option("--rebuild-count", 3)


def scene_at(f: float) -> Scene:
    return Scene(geometry="axisymmetric", tau_ve=1.0, tau_pe=1.0, loading="oscillation", amplitude=0.005, frequency=f,
                 periods=PERIODS, dt=1 / (40 * f), viscoelastic_weight="exact-linear", output_times=(),
                 compile="fast")


def main() -> None:
    from ngcyto.simulate import elastic_calibration

    freqs = np.geomspace(0.01, 100.0, COUNT)
    t0 = time.perf_counter()
    first = scene_at(freqs[0])
    exp = EXPERIMENTS[first.experiment]
    problem = Problem(first, exp.mesh(first), exp.boundary_spec(first))
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    k = elastic_calibration(first)
    calibration = time.perf_counter() - t0
    print(f"axisymmetric, regime V physics, {PERIODS} periods of 40 steps, {COUNT} frequencies 0.01-100; "
          f"{problem.fes.ndof} DOFs")
    print(f"  build {build:.1f} s, elastic calibration {calibration:.1f} s (k = {k:.4g}; once per mesh)")
    total = build + calibration
    for f in freqs:
        t0 = time.perf_counter()
        r = simulate(scene_at(f), problem=problem)
        dt = time.perf_counter() - t0
        total += dt
        st = r.stats
        print(f"  f = {f:8.4g}: {dt:6.1f} s, {st['nsteps']} steps, {st['newton_iterations']} Newton + "
              f"{st['chord_iterations']} chord; G' {r.storage_modulus:.4g}, G'' {r.loss_modulus:.4g} "
              f"(transient {r.protocol_summary['transient_periods']})", flush=True)
    print(f"  total {total:.1f} s for {COUNT} frequencies (target <= 300 s)")
    if "--rebuild" in sys.argv:
        spent = []
        for f in freqs[:REBUILD_COUNT]:
            t0 = time.perf_counter()
            sc = scene_at(f)
            simulate(sc, problem=Problem(sc, exp.mesh(sc), exp.boundary_spec(sc)))
            spent.append(time.perf_counter() - t0)
        print(f"  rebuilding per frequency: {np.mean(spent):.1f} s a frequency over the first {REBUILD_COUNT} "
              f"(build and run), against the reused problem's run above")


if __name__ == "__main__":
    main()
