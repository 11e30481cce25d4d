"""Benchmark (issue 6 item 2): what each form-level choice costs, side by side in one process.

At one loaded state of regime V on the h_bead 0.025 mesh ("standard" until 2026-12-15), compiled forms, the median
time of ``AssembleLinearization`` and of one residual evaluation (``Apply``) for

* the volume quadrature: degree 8 (25 points per Taylor–Hood triangle, the default until 2026-12-16) against the
  default degree 4 (6 points);
* the pressure level: the Lagrange multiplier (``pressure_level="multiplier"``) against the pinned-and-shifted level;
* the step energy written as one ``Variation`` term against the two terms the Problem builds (same Jacobian, checked);
* the skeleton energy's history tensor H read from two GridFunctions (S_ve^n, S_hyp^n, combined in the expression)
  against the one GridFunction the Problem keeps (same Jacobian, checked);

and then the default scene run with 1 and 2 NGSolve threads, with OpenBLAS held to one thread (as ``simulate`` runs)
and left to its default pool (``ngcyto.simulate._simulate``, the unwrapped run).

    python studies/bench_forms.py [--threads 1]
"""
import sys
import time

import numpy as np
import ngsolve as ngs
from threadpoolctl import threadpool_limits

from ngcyto import Scene, simulate
from ngcyto.experiments import EXPERIMENTS
from ngcyto.kinematics import deformation_gradient
from ngcyto.formulations import mixture_step_energy, skeleton_step_energy
from ngcyto.history import as_matrix
from ngcyto.problem import Problem

THREADS = int(sys.argv[sys.argv.index("--threads") + 1]) if "--threads" in sys.argv else 1


def median_ms(f, n=9):
    f()
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts))


def loaded(scene, **kw):
    """A compiled Problem at the end of a short loading (history and pore pressure non-trivial)."""
    exp = EXPERIMENTS[scene.experiment]
    scene = scene.replace(compile="real", **kw)
    pb = Problem(scene, exp.mesh(scene), exp.boundary_spec(scene))
    simulate(scene, problem=pb)
    return pb


def timing(pb, a=None):
    a = a or pb.a
    with ngs.TaskManager(), threadpool_limits(1):
        return median_ms(lambda: a.AssembleLinearization(pb.gf.vec)), median_ms(lambda: a.Apply(pb.gf.vec, pb.res))


if __name__ == "__main__":
    ngs.SetNumThreads(THREADS)
    base = Scene.preset("standard", formulation="reduced", h_bead=0.025, tau_ve=1.0, tau_pe=1.0, hold_time=0.0, output_times=(),
                        displacement=0.02)
    print(f"regime V, h_bead 0.025, compiled, {THREADS} thread(s); median ms per call")
    print(f"{'variant':44s} {'DOFs':>6s} {'linearize':>9s} {'residual':>8s}")
    rows = {}
    rows["quadrature degree 8 (25 points)"] = loaded(base.replace(quadrature_degree=8))
    rows["quadrature degree 4 (6 points, default)"] = loaded(base)
    rows["pressure level: multiplier"] = loaded(base, pressure_level="multiplier")
    for name, pb in rows.items():
        lin, res = timing(pb)
        print(f"{name:44s} {pb.ndof:6d} {lin:9.1f} {res:8.1f}", flush=True)
    # one Variation term for the whole step energy (plus the multiplier) against the Problem's two terms
    pb = rows["pressure level: multiplier"]
    trial = pb.unknowns.trial
    F = deformation_gradient(ngs.grad(trial["u"]))
    H = float(pb.decays[0]) * as_matrix(pb.Sve_old, pb.d) - pb.p_wtheta * as_matrix(pb.Shyp_old, pb.d)
    whole_cf = mixture_step_energy(F, trial["p_pore"], pb.scene, H, pb.p_wtheta) + trial["level"] * trial["p_pore"]
    whole = ngs.BilinearForm(pb.fes, symmetric=False)
    whole += ngs.Variation(whole_cf.Compile(realcompile=True, wait=True) * pb.dxq)
    split = ngs.BilinearForm(pb.fes, symmetric=False)
    for integrator in list(pb.a.integrators)[:2]:
        split += integrator
    for name, a in (("energy as one Variation term (multiplier)", whole), ("energy as two terms (multiplier)", split)):
        lin, res = timing(pb, a)
        print(f"{name:44s} {pb.ndof:6d} {lin:9.1f} {res:8.1f}", flush=True)
    m1, m2 = whole.mat.AsVector().FV().NumPy(), split.mat.AsVector().FV().NumPy()
    print(f"  one term vs two terms: max |Jacobian difference| {np.max(np.abs(m1 - m2)):.1e} of {np.max(np.abs(m1)):.1e}")
    # the skeleton energy with the history tensor H read from two GridFunctions (the expression
    # p_decay·S_ve − p_wtheta·S_hyp, until 2026-12-16) against the one GridFunction the Problem keeps
    pb = rows["quadrature degree 4 (6 points, default)"]
    F = deformation_gradient(ngs.grad(pb.unknowns.trial["u"]))
    H_two = float(pb.decays[0]) * as_matrix(pb.Sve_old, pb.d) - pb.p_wtheta * as_matrix(pb.Shyp_old, pb.d)
    hist = {}
    for name, H in (("history from two GridFunctions", H_two), ("history from one GridFunction (default)",
                                                                 as_matrix(pb.history_tensor, pb.d))):
        hist[name] = ngs.BilinearForm(pb.fes, symmetric=False)
        hist[name] += ngs.Variation(skeleton_step_energy(F, pb.scene, H, pb.p_wtheta).Compile(realcompile=True,
                                                                                              wait=True) * pb.dxq)
    for name, a in hist.items():  # skeleton energy term alone
        lin, res = timing(pb, a)
        print(f"{name:44s} {pb.ndof:6d} {lin:9.1f} {res:8.1f}", flush=True)
    m1, m2 = (a.mat.AsVector().FV().NumPy() for a in hist.values())
    print(f"  two vs one GridFunction: max |Jacobian difference| {np.max(np.abs(m1 - m2)):.1e} of {np.max(np.abs(m1)):.1e}")

    from ngcyto.simulate import _simulate

    print("\ndefault scene (ngcyto run), compile='fast': wall time of the run")
    for n in (1, 2):
        ngs.SetNumThreads(n)
        for limited in (True, False):
            t0 = time.perf_counter()
            if limited:
                r = simulate(Scene(output_times=()), compile="fast")
            else:  # OpenBLAS with its default pool (what simulate() ran before it held it to one thread)
                r = _simulate(scene=Scene(output_times=(), compile="fast"), experiment=None, progress=False, mesh=None,
                              vtk_dir=None, callback=None, problem=None)
            print(f"  {n} NGSolve thread(s), OpenBLAS {'1 thread ' if limited else 'default  '}: "
                  f"{time.perf_counter() - t0:5.1f} s  E_A {r.apparent_modulus:.7f}", flush=True)
