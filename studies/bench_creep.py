"""Benchmark (issue 37 item 7): a creep run against the ramp-and-hold of the same scene.

The held force's translation is solved by a bordered Newton system on the factorization the displacement-driven pull
makes anyway (ngcyto.force_control): per factorization one more triangular solve, per iteration one more solve and
two matrix–vector products.  The creep scene holds the force the ramp-and-hold reached at the end of its loading
(same loading time, same hold, same Δt: equal step counts), so the two runs do comparable work.  Runs are
interleaved over --repeat rounds on one process; reported: the best wall time of each, their ratio (target ≤ 1.3),
the Newton and chord iterations.

Run: python studies/bench_creep.py [--repeat 3] [--geometry planar|axisymmetric]
"""
import sys
import time

from ngcyto import Scene, simulate

REPEAT = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 3
GEOMETRY = sys.argv[sys.argv.index("--geometry") + 1] if "--geometry" in sys.argv else "planar"


def main() -> None:
    base = dict(geometry=GEOMETRY, output_times=(), dt=0.01, bead_force="total")
    driven = Scene(**base, hold_time=1.0)
    reference = simulate(driven)  # also warms the caches (meshes, compiled forms) before the timed rounds
    force = float(reference.force[reference.loading_end])
    creep = Scene(**base, loading="creep", creep_force=force, creep_ramp=driven.displacement, hold_time=1.0)
    scenes = {"ramp-hold": driven, "creep": creep}
    simulate(creep)
    best = {k: float("inf") for k in scenes}
    runs = {}
    for _ in range(REPEAT):
        for name, sc in scenes.items():
            t0 = time.perf_counter()
            runs[name] = simulate(sc)
            best[name] = min(best[name], time.perf_counter() - t0)
    print(f"{GEOMETRY} default scene, dt 0.01, hold 1, bead_force total; creep holds F = {force:.5g} (the ramp's "
          f"force at the end of loading); {REPEAT} interleaved rounds (best):")
    for name, r in runs.items():
        st = r.stats
        print(f"  {name:<10} {best[name]:7.2f} s  {st['nsteps']} steps, {st['newton_iterations']} Newton + "
              f"{st['chord_iterations']} chord iterations, {st['linearizations']} linearizations; bead travel "
              f"{r.bead_displacement[r.loading_end]:.4g} at the end of loading, {r.bead_displacement[-1]:.4g} at the end")
    print(f"  creep / ramp-hold = {best['creep'] / best['ramp-hold']:.3f} (target <= 1.3)")


if __name__ == "__main__":
    main()
