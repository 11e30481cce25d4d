"""Confined compression against Terzaghi's series solution (small-strain limit).

Step load q0 = 1e-4 (strains ~2e-4) on a drained top, τ_ve = ∞, τ_pe = M so that c_v = 1.
Backward Euler: the step load is a discontinuous initial condition, on which the implicit
midpoint rule rings.  Both Darcy fluxes: the primal one (the default) and the mixed one (w an unknown in
Brinkman's space, ``darcy_flux = "mixed"``; no wall condition but no-penetration, imposed weakly).
"""
import math

import numpy as np
import ngsolve as ngs
import pytest

from conftest import fitted_order
from orders import assert_order
from ngcyto import Scene, simulate, terzaghi
from ngcyto.experiments import ConfinedCompression
from ngcyto.kinematics import jacobian
from ngcyto.materials import network_energy, pore_fluid_energy

TIMES = (0.05, 0.2, 0.5)
# h and Δt refined together (Δt ∝ h², so the backward-Euler error keeps pace with the mesh's)
MESHES = ((0.2, 0.04), (0.1, 0.01), (0.05, 0.0025))


def base_scene(h, dt, **kw):
    s = Scene(experiment="confined-compression", tau_ve=math.inf, load=1e-4, hold_time=0.5, dt=dt, h_bead=h,
              h_far=1.0, time_integrator="backward-euler", output_times=(), **kw)
    return s.replace(tau_pe=terzaghi.constrained_modulus(s))


def pressure_profile(scene, h, dt):
    """Run and sample p_pore along the column axis at TIMES."""
    exp = ConfinedCompression()
    samples = {}

    class Sampling(ConfinedCompression):
        def observe(self, problem, scene_, t):
            out = exp.observe(problem, scene_, t)
            for T in TIMES:
                if abs(t - T) < 0.5 * dt:
                    ys = np.linspace(0.0, scene_.column_height * 0.999, 21)
                    samples[T] = np.array([problem.p_pore_cf(problem.mesh(0.05 * scene_.column_height, y)) for y in ys])
            return out

    r = simulate(scene, experiment=Sampling())
    return r, samples


@pytest.fixture(scope="module", params=["primal", "mixed"])
def runs(request):
    return request.param, [(h, dt, *pressure_profile(base_scene(h, dt, darcy_flux=request.param), h, dt))
                           for h, dt in MESHES]


def test_constrained_modulus_matches_energy_second_derivative():
    """M from the closed form equals d²Ψ/dε² of the energies in confined compression."""
    s = Scene(tau_ve=math.inf)
    from netgen.geom2d import unit_square
    mesh = ngs.Mesh(unit_square.GenerateMesh(maxh=0.5))
    eps = 1e-4

    def psi(e):
        F = ngs.CF((1, 0, 0, 1 + e), dims=(2, 2))
        C = F.trans * F
        return s.theta_ve * network_energy(C, s.alpha) + pore_fluid_energy(jacobian(F), s.h_over_r)

    d2 = (psi(eps)(mesh(0.5, 0.5)) - 2 * psi(0.0)(mesh(0.5, 0.5)) + psi(-eps)(mesh(0.5, 0.5))) / eps**2
    assert d2 == pytest.approx(terzaghi.constrained_modulus(s), rel=1e-5)


def test_settlement_within_one_percent_and_converging(runs):
    flux, runs = runs
    errs = []
    for h, dt, r, _ in runs:
        scene = r.scene
        s_ex = terzaghi.settlement(r.time, scene)
        s_inf = scene.load * scene.column_height / terzaghi.constrained_modulus(scene)
        err = np.abs(r.settlement - s_ex)[1:].max() / s_inf
        errs.append(err)
    # on the finer run: every sampled time within 1 % of the series value itself
    h, dt, r, _ = runs[-1]
    s_ex = terzaghi.settlement(r.time, r.scene)
    for T in TIMES:
        i = int(np.argmin(abs(r.time - T)))
        assert abs(r.settlement[i] - s_ex[i]) / s_ex[i] < 0.01, (h, T)
    print("settlement: max error / final settlement per mesh", errs)
    assert errs[-1] < 0.01 and errs[0] > errs[1] > errs[2], errs
    assert_order(f"terzaghi {flux}: settlement", fitted_order([h for h, *_ in runs], errs))


def test_pore_pressure_profile_within_one_percent_and_converging(runs):
    flux, runs = runs
    errs = []
    for h, dt, r, samples in runs:
        ys = np.linspace(0.0, r.scene.column_height * 0.999, 21)
        worst = 0.0
        for T in TIMES:
            p_ex = terzaghi.pore_pressure(ys, T, r.scene)
            worst = max(worst, np.abs(samples[T] - p_ex).max() / r.scene.load)
        errs.append(worst)
    print("pore pressure: max error / load per mesh", errs)
    assert errs[-1] < 0.01 and errs[0] > errs[1] > errs[2], errs
    assert_order(f"terzaghi {flux}: pore pressure", fitted_order([h for h, *_ in runs], errs))
