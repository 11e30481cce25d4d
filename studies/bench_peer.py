"""Benchmark (issue 40): the cost of a time step on the problem matched to the public FEniCS bead model, and on the
default planar scene, before and after the per-step levers, side by side in one process.

The matched problem (the peer: GuoLab-CellMechanics/Interpenetrating-Network-Cytoplasm, cut down to what ngcyto also
models; its numbers are the reference in docs/performance.md "Against the FEniCS peer"): an axisymmetric 1 µm bead
pulled 0.4 µm out and back at 1 µm/s in 50 steps of 0.016 s, isotropic network with one SLS branch (equilibrium
G 0.8 Pa, θ_ve 3/0.8, t_ve 4 s), impermeable, a 20 µm box, h_bead 0.1, h_far 0.75: 4386 DOFs.

Configurations, each run ``--repeat`` times interleaved (medians reported):
  * "before"  — the evaluation of issue 35: the network's 71 directions inside NGSolve's dual numbers
    (``network_evaluation="direct"``) and one linearization per step (``jacobian_across_steps=False``);
  * "points"  — the network held at the quadrature points (ngcyto.network_points), one linearization per step;
  * "after"   — points and the factorization kept across steps of equal Δt (today's default);
  * "after, degree 15" — as "after" with the direction rule of degree 15 (43 → 25 directions folded);
and the default planar ``Scene()`` (coordinate-axis network: the points do not apply) before and after.

Reported per run: s per step, ms per step per 1000 DOFs, linearizations and residual evaluations per step, and the
split of a step into linearization, residual evaluation, factorization, solve, observables and the rest, with the
peak force and its relative change from "before".

``--baselines``: instead, the seven Fig. 5 baselines at ``Scene(geometry="axisymmetric")`` (what ``ngcyto run``
does with an axisymmetric scene; adaptive steps), before and after, each run once, interleaved point by point; prints
the wall time of each and the largest relative change of E_A.

``--forms``: one linearization and one residual evaluation of the matched problem at a loaded state (a random
displacement of 1e-2, a random history), direct against points, interleaved, medians of 7; the points' refresh
split into the packed C̄, ψ′ and ψ″ evaluations; and the largest difference of residual and Jacobian.

``--real``: the matched run with ``compile="real"`` (the forms built as C++ by ``ngscxx``), once, in this process:
the build time (the Problem's construction: what a single run pays), s per step and the peak force against a
fast-compiled run; run it with ``CCACHE_DISABLE=1`` for a cold build, twice without for a warm compiler cache.

Run: python studies/bench_peer.py [--threads 1] [--repeat 3] [--quick]   (--quick: one repeat, no degree-15 run)
     python studies/bench_peer.py --baselines
     python studies/bench_peer.py --forms
     CCACHE_DISABLE=1 python studies/bench_peer.py --real
"""
from __future__ import annotations

import json
import sys
import time

import numpy as np

from ngcyto import Scene, simulate
from ngcyto.experiments import EXPERIMENTS
from ngcyto.problem import Problem

THREADS = int(sys.argv[sys.argv.index("--threads") + 1]) if "--threads" in sys.argv else 1
QUICK = "--quick" in sys.argv
REPEAT = 1 if QUICK else (int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 3)

#: the peer's loop wall time for its 50 steps, one thread, measured beside ngcyto on this machine (../shared/peer)
PEER_STEP_SECONDS = (0.10, 0.12)


def matched_scene(**extra) -> Scene:
    """The matched problem in ngcyto (the driver of ../shared/peer, ``--mode matched --h_far 0.75``)."""
    g_eq, g_neq, t_ve = 0.8, 3.0, 4.0  # Pa, Pa, s: the peer's Gshear, Gneq_1, tau_1
    g_per_c = 0.20948616600785755  # small-strain G of the isotropic network over c at alpha = 1.012 (sls, theta 0)
    trace = [(0.0, 0.0), (0.4, 0.4), (0.8, 0.0)]  # µm against s: 1 µm/s out and back
    fields = dict(bead_diameter="1 um", speed="1 um/s", stiffness=f"{g_eq / g_per_c} Pa", t_ve=f"{t_ve} s", k=0,
                  geometry="axisymmetric", network="isotropic", viscoelastic_arrangement="sls",
                  theta_ve=g_neq / g_eq, domain_size=20.0, outer_shape="box", loading="trace", trace=trace,
                  output_times=(), h_bead=0.1, h_far=0.75, layer_refinement=0.0, dt=0.016, network_quadrature=27)
    fields.update(extra)
    return Scene.from_physical(**fields)


def run(scene: Scene, **problem_options) -> dict:
    exp = EXPERIMENTS[scene.experiment]
    t0 = time.perf_counter()
    problem = Problem(scene, exp.mesh(scene), exp.boundary_spec(scene), **problem_options)
    build = time.perf_counter() - t0
    r = simulate(scene, problem=problem, threads=THREADS)
    st = r.stats
    n = st["nsteps"]
    lin, res_total = st["linearization_time"], st["assembly_time"] - st["linearization_time"]
    fact, solve = st["factorization_time"], st["solve_time"] - st["factorization_time"]
    residuals = st["residual_evaluations"]
    other = st["wall_time"] - st["assembly_time"] - st["solve_time"] - st["observe_time"]
    return dict(build_s=build, wall_s=st["wall_time"], s_per_step=st["wall_time"] / n,
                ms_per_step_per_kdof=1e3 * st["wall_time"] / n / (st["ndof"] / 1000), ndof=st["ndof"], steps=n,
                linearizations_per_step=st["linearizations"] / n, residuals_per_step=residuals / n,
                linearization_ms=1e3 * lin / n, residual_ms=1e3 * res_total / n, factorization_ms=1e3 * fact / n,
                solve_ms=1e3 * solve / n, observe_ms=1e3 * st["observe_time"] / n, other_ms=1e3 * other / n,
                peak_force=float(np.max(np.abs(r.force))), force=r.force)


def main() -> None:
    configs = {
        "matched, before": (matched_scene(), dict(network_evaluation="direct", jacobian_across_steps=False)),
        "matched, points": (matched_scene(), dict(network_evaluation="points", jacobian_across_steps=False)),
        "matched, after": (matched_scene(), dict()),
        "planar Scene(), before": (Scene(output_times=()), dict(jacobian_across_steps=False)),
        "planar Scene(), after": (Scene(output_times=()), dict()),
    }
    if not QUICK:
        configs["matched, after, degree 15"] = (matched_scene(network_quadrature=15), dict())
    rows: dict[str, list[dict]] = {k: [] for k in configs}
    for _ in range(REPEAT):
        for name, (scene, options) in configs.items():
            rows[name].append(run(scene, **options))
    keys = [k for k in rows[next(iter(rows))][0] if k != "force"]
    med = {name: {k: float(np.median([r[k] for r in rs])) for k in keys} for name, rs in rows.items()}
    reference = {"matched": rows["matched, before"][0], "planar": rows["planar Scene(), before"][0]}
    print(f"threads {THREADS}, {REPEAT} interleaved repeat(s), medians; peer: {PEER_STEP_SECONDS[0]}–"
          f"{PEER_STEP_SECONDS[1]} s per step (one thread)\n")
    print("| run | s/step | ms/step/kDOF | lin/step | res/step | lin ms | res ms | fact ms | solve ms | observe ms | "
          "other ms | × before | peak force change |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, m in med.items():
        ref = reference["matched" if name.startswith("matched") else "planar"]
        base = med["matched, before" if name.startswith("matched") else "planar Scene(), before"]
        change = rows[name][0]["peak_force"] / ref["peak_force"] - 1
        print(f"| {name} | {m['s_per_step']:.3f} | {m['ms_per_step_per_kdof']:.1f} | {m['linearizations_per_step']:.2f} | "
              f"{m['residuals_per_step']:.1f} | {m['linearization_ms']:.0f} | {m['residual_ms']:.0f} | "
              f"{m['factorization_ms']:.1f} | {m['solve_ms']:.1f} | {m['observe_ms']:.1f} | {m['other_ms']:.1f} | "
              f"{base['s_per_step'] / m['s_per_step']:.2f} | {change:+.1e} |")
    for name in rows:
        ref = reference["matched" if name.startswith("matched") else "planar"]["force"]
        f = rows[name][0]["force"]
        print(f"{name}: max |ΔF| / max |F| against before = {np.max(np.abs(f - ref)) / np.max(np.abs(ref)):.1e}, "
              f"{med[name]['ndof']:.0f} DOFs, {med[name]['steps']:.0f} steps, build {med[name]['build_s']:.2f} s")
    with open("bench_peer.json", "w") as fh:
        json.dump(med, fh, indent=1)


def baselines() -> None:
    from ngcyto.analysis import BASELINE_POINTS

    walls = {"before": 0.0, "after": 0.0}
    worst = 0.0
    print("| point | τ_ve | τ_pe | before s | after s | × | E_A before | E_A relative change |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, (tau_ve, tau_pe) in BASELINE_POINTS.items():
        scene = Scene(geometry="axisymmetric", tau_ve=tau_ve, tau_pe=tau_pe, output_times=())
        out = {}
        for label, options in (("before", dict(network_evaluation="direct", jacobian_across_steps=False)),
                               ("after", dict())):
            exp = EXPERIMENTS[scene.experiment]
            t0 = time.perf_counter()
            problem = Problem(scene, exp.mesh(scene), exp.boundary_spec(scene), **options)
            r = simulate(scene, problem=problem, threads=THREADS)
            out[label] = (time.perf_counter() - t0, r.apparent_modulus)
            walls[label] += out[label][0]
        (tb, eb), (ta, ea) = out["before"], out["after"]
        change = abs(ea / eb - 1) if name != "I" else abs(ea - eb)  # I: E_A ≈ 0, an absolute change
        worst = max(worst, change if name != "I" else 0.0)
        print(f"| {name} | {tau_ve:g} | {tau_pe:g} | {tb:.1f} | {ta:.1f} | {tb / ta:.2f} | {eb:.6g} | "
              f"{change:.1e}{' (absolute)' if name == 'I' else ''} |")
    print(f"\nseven runs: before {walls['before']:.1f} s, after {walls['after']:.1f} s "
          f"(× {walls['before'] / walls['after']:.2f}); largest relative E_A change II–VII {worst:.1e}")


def forms() -> None:
    import ngsolve as ngs

    ngs.SetNumThreads(THREADS)
    scene = matched_scene()
    exp = EXPERIMENTS[scene.experiment]
    mesh = exp.mesh(scene)
    rng = np.random.default_rng(0)
    problems = {}
    for evaluation in ("direct", "points"):
        pb = Problem(scene, mesh, exp.boundary_spec(scene), network_evaluation=evaluation)
        x = pb.gf.vec.FV().NumPy()
        n = pb.unknowns.range("u").stop
        x[:n] = 0.01 * np.random.default_rng(0).standard_normal(n)
        h = pb.history.history_tensor.vec.FV().NumPy()
        h[:] = 0.01 * np.random.default_rng(1).standard_normal(h.size)
        problems[evaluation] = pb
    times = {k: ([], []) for k in problems}
    with ngs.TaskManager():
        for _ in range(7):
            for name, pb in problems.items():
                if pb.network is not None:
                    pb.network.forget()  # every evaluation pays its refresh
                t0 = time.perf_counter()
                pb.jacobian.assemble(pb.gf)
                t1 = time.perf_counter()
                if pb.network is not None:
                    pb.network.forget()
                pb.residual.apply(pb.res)
                times[name][0].append(t1 - t0)
                times[name][1].append(time.perf_counter() - t1)
        out = {}
        for name, pb in problems.items():
            pb.jacobian.assemble(pb.gf)
            pb.residual.apply(pb.res)
            out[name] = pb.a.mat.ToDense().NumPy().copy(), pb.res.FV().NumPy().copy()
        nw = problems["points"].network
        split = {}
        for label, cf in (("packed C̄", nw._c_cf), ("ψ′", nw._d1_cf), ("ψ″", nw._d2_cf)):
            ts = []
            for _ in range(7):
                t0 = time.perf_counter()
                cf(nw._mips)
                ts.append(time.perf_counter() - t0)
            split[label] = 1e3 * float(np.median(ts))
    for name, (lin, res) in times.items():
        print(f"{name}: linearization {1e3 * np.median(lin):.1f} ms, residual {1e3 * np.median(res):.1f} ms")
    print("points refresh: " + ", ".join(f"{k} {v:.1f} ms" for k, v in split.items())
          + f" ({nw.rule.size} directions, {nw._mips.size} points)")
    (m0, r0), (m1, r1) = out["direct"], out["points"]
    print(f"points against direct: residual {np.max(np.abs(r1 - r0)) / np.max(np.abs(r0)):.1e}, "
          f"Jacobian {np.max(np.abs(m1 - m0)) / np.max(np.abs(m0)):.1e} of their largest entries")


def real() -> None:
    fast, compiled = run(matched_scene(compile="fast")), run(matched_scene(compile="real"))
    for name, r in (("fast", fast), ("real", compiled)):
        print(f"{name}: build {r['build_s']:.1f} s, {r['s_per_step']:.3f} s per step "
              f"({r['linearization_ms']:.0f} ms linearizing, {r['residual_ms']:.0f} ms residuals), "
              f"50 steps + build {r['wall_s'] + r['build_s']:.1f} s")
    print(f"peak force real / fast − 1 = {compiled['peak_force'] / fast['peak_force'] - 1:+.1e}")


if __name__ == "__main__":
    if "--baselines" in sys.argv:
        baselines()
    elif "--forms" in sys.argv:
        forms()
    elif "--real" in sys.argv:
        real()
    else:
        main()
