"""Benchmark (issue 36 item 2): what each further Maxwell branch costs.

Every branch shares the network stress, so the forms see Σ w_i θ_i and one history tensor whatever the number of
branches (ngcyto.relaxation): one Problem is built and compiled once and retargeted to scenes with 1, 2, 4, 8, 16
and 32 branches (log-spaced times from 1e-3 to 10, θ summing to the default θ_ve), and a power-law scene; runs are
interleaved over --repeat rounds at a fixed Δt (equal step counts).  Reported: s per step (best round), the ratio
to one branch and the linearizations (the physics differs between the scenes, so Newton's work does too); and,
isolated from Newton, the history's own work per step (Problem.commit and the history tensor's update, timed over
200 calls at the run's last state): what grows with the number of branches.

Run: python studies/bench_branches.py [--repeat 3] [--geometry planar|axisymmetric]
"""
import sys
import time

import numpy as np

from ngcyto import Scene, simulate
from ngcyto.experiments import EXPERIMENTS
from ngcyto.problem import Problem

REPEAT = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 3
GEOMETRY = sys.argv[sys.argv.index("--geometry") + 1] if "--geometry" in sys.argv else "planar"
COUNTS = (1, 2, 4, 8, 16, 32)


def branches(n: int) -> list[dict]:
    taus = np.geomspace(1e-3, 10.0, n) if n > 1 else [1.0]
    return [{"theta": 0.835 / n, "tau": float(t)} for t in taus]


def main() -> None:
    base = dict(geometry=GEOMETRY, output_times=(), dt=0.01, hold_time=0.4)
    scenes = {f"{n} branch{'es' if n > 1 else ''}": Scene(**base, maxwell_branches=branches(n)) for n in COUNTS}
    power = Scene(**base, relaxation="power-law", power_law_exponent=0.3)
    scenes[f"power law beta 0.3 ({len(power.viscoelasticity.branches)} branches)"] = power
    first = next(iter(scenes.values()))
    exp = EXPERIMENTS[first.experiment]
    pb = Problem(first, exp.mesh(first), exp.boundary_spec(first))
    simulate(first, problem=pb)  # build and compile once: the rounds time the runs
    times = {k: [] for k in scenes}
    hist = {k: [] for k in scenes}
    steps = {}
    for _ in range(REPEAT):
        for name, sc in scenes.items():
            pb.retarget(sc)
            t0 = time.perf_counter()
            r = simulate(sc, problem=pb)
            times[name].append(time.perf_counter() - t0)
            steps[name] = r.stats["nsteps"], r.stats["linearizations"]
            hist[name].append(history_work(pb))
    per_step = {k: min(v) / steps[k][0] for k, v in times.items()}
    ref = per_step[next(iter(scenes))]
    href = min(hist[next(iter(scenes))])
    print(f"{GEOMETRY} default scene, dt 0.01, {pb.ndof} DOFs, {pb.irs.ndof} quadrature points, {REPEAT} interleaved "
          "rounds (best):")
    for name, s in per_step.items():
        n = len(scenes[name].viscoelasticity.branches)
        h = min(hist[name])
        marginal = (h - href) / (n - 1) if n > 1 else 0.0
        print(f"  {name:<38} {steps[name][0]:>3} steps {steps[name][1]:>3} linearizations {s * 1e3:8.2f} ms/step "
              f"(x{s / ref:.3f}) | history {h * 1e3:6.3f} ms/step, per further branch {marginal * 1e3:.3f} ms "
              f"({100 * marginal / ref:.2f} % of a one-branch step)")


def history_work(pb, calls: int = 200) -> float:
    """Seconds per step of the history's own work: commit (S_hyp at the points, each branch's update, the sum, the
    tensor) at the current state, repeated; the state is restored after."""
    saved = pb.history.checkpoint()
    t0 = time.perf_counter()
    for _ in range(calls):
        pb.history.commit(pb.decays, pb.wthetas)
    dt = (time.perf_counter() - t0) / calls
    pb.history.restore(saved, pb.decays, pb.wthetas)
    return dt


if __name__ == "__main__":
    main()
