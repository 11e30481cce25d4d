"""Cost of the axisymmetric bead beside the planar one, side by side in one process (issue 20 item 8).

Regime V (τ_ve = τ_pe = 1) on the same mesh settings: the planar scene (axes network), the planar scene with the
isotropic network (degree 27), and the axisymmetric scene at network_quadrature 11 and 27.  Prints DOFs, steps,
Newton iterations, wall time, E_A and the wall-time ratios to the planar run (forms compiled with "fast"; the
compilation is inside the wall time of each first run, so each scene runs twice and the second is reported).

Run: ``python studies/bench_axisymmetric.py [--h-bead 0.1]``.
"""
import sys
import time

from ngcyto import Scene, simulate

H = float(sys.argv[sys.argv.index("--h-bead") + 1]) if "--h-bead" in sys.argv else 0.1
base = dict(tau_ve=1.0, tau_pe=1.0, domain_size=20.0, h_bead=H, h_far=2.0, hold_time=0.5, dt=0.01,
            hold_dt_growth=1.3, viscoelastic_weight="exact-linear", output_times=())
cases = {"planar (axes)": {}, "planar (isotropic 27)": dict(network="isotropic", network_quadrature=27),
         "axisymmetric (isotropic 11)": dict(geometry="axisymmetric", network_quadrature=11),
         "axisymmetric (isotropic 27)": dict(geometry="axisymmetric", network_quadrature=27)}
rows = {}
for name, extra in cases.items():
    scene = Scene(**base, **extra)
    simulate(scene, compile="fast")  # warm-up: meshing and compilation
    t0 = time.perf_counter()
    r = simulate(scene, compile="fast")
    rows[name] = (r.stats["ndof"], r.stats["nsteps"], r.stats["newton_iterations"], time.perf_counter() - t0,
                  r.apparent_modulus)
ref = rows["planar (axes)"][3]
print(f"regime V, h_bead {H}, L 20, hold 0.5; second run of each (compiled)")
print(f"{'scene':30s} {'DOFs':>6s} {'steps':>5s} {'Newton':>6s} {'wall s':>7s} {'ratio':>6s} {'E_A':>9s}")
for name, (ndof, nsteps, its, wall, E) in rows.items():
    print(f"{name:30s} {ndof:6d} {nsteps:5d} {its:6d} {wall:7.2f} {wall / ref:6.2f} {E:9.5f}")
