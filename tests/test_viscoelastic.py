"""Maxwell branch (Eqs. 23, 40) on a homogeneous ramp-and-hold simple shear.

u = γ(t) (Y, 0) on the whole boundary of the unit square, incompressible (τ_pe = ∞):
the FE state is homogeneous, so the shear stress P_xy must follow the exact solution
of Eq. 23, S_ve(T) = θ ∫_0^T e^{−(T−t)/τ} dS_hyp/dt dt (Eq. 24), computed here by
fine quadrature.  P_xy = [F (S_hyp + S_ve)]_xy (sls) or [F S_ve]_xy (maxwell); the
pressure does not enter because (F^{-T})_xy = 0 in simple shear.
"""
import math

import numpy as np
import ngsolve as ngs
import pytest
from netgen.geom2d import unit_square

from conftest import fitted_order
from ngcyto import BoundarySpec, Prescribed, Problem, Scene
from ngcyto.materials import network_energy
from ngcyto.viscoelastic import increment_weight, second_piola_kirchhoff

WALLS = "bottom|right|top|left"
RATE, T_LOAD, T_END, TAU, THETA, ALPHA = 1.0, 0.1, 0.6, 0.2, 0.835, 1.05


def gamma(t):
    return RATE * min(t, T_LOAD)


def reference(times, arrangement, mesh):
    """Exact Eq. 24 by quadrature on a fine grid, P_xy at ``times``."""
    g = ngs.Parameter(0.0)
    F = ngs.CF((1, g, 0, 1), dims=(2, 2))
    S = second_piola_kirchhoff(lambda C: network_energy(C, ALPHA), F.trans * F)
    mip = mesh(0.5, 0.5)

    def S_hyp(gv):
        g.Set(gv)
        return np.array(S(mip)).reshape(2, 2)

    # dS_hyp/dt = dS_hyp/dγ · RATE while loading and 0 in the hold, so the convolution
    # runs over [0, min(T, T_LOAD)] only (no quadrature panel straddles the kink)
    tf = np.linspace(0, T_LOAD, 8001)
    e = 1e-6
    dSh = np.array([(S_hyp(gamma(t) + e) - S_hyp(gamma(t) - e)) / (2 * e) * RATE for t in tf])
    out = []
    for T in times:
        m = tf <= T + 1e-14
        w = np.exp(-(T - tf[m]) / TAU)[:, None, None]
        Sve = THETA * np.trapezoid(w * dSh[m], tf[m], axis=0)
        Stot = S_hyp(gamma(T)) + Sve if arrangement == "sls" else Sve
        Fm = np.array([[1, gamma(T)], [0, 1]])
        out.append((Fm @ Stot)[0, 1])
    return np.array(out)


def run(arrangement, dt, weight="paper"):
    mesh = ngs.Mesh(unit_square.GenerateMesh(maxh=0.5))
    scene = Scene(tau_ve=TAU, tau_pe=math.inf, theta_ve=THETA, alpha=ALPHA, viscoelastic_arrangement=arrangement,
                  viscoelastic_weight=weight, discretization="taylor-hood", h_bead=0.1, h_far=1.0)
    bc = BoundarySpec(displacement_dirichlet=(WALLS, WALLS), mean_zero_pressure=True,
                      prescribed=[Prescribed(0, WALLS, gamma, ngs.y)])
    pb = Problem(scene, mesh, bc)
    pb.initialize()
    n_load = round(T_LOAD / dt)
    times = np.concatenate([np.linspace(0, T_LOAD, n_load + 1), np.linspace(T_LOAD, T_END, round((T_END - T_LOAD) / dt) + 1)[1:]])
    pxy = [0.0]
    for t0, t1 in zip(times[:-1], times[1:]):
        pb.advance(t0, t1)
        pxy.append(ngs.Integrate(pb.total_first_piola()[0, 1], mesh))
    return times, np.array(pxy), mesh


@pytest.mark.parametrize("arrangement", ["sls", "maxwell"])
def test_ramp_hold_matches_analytical(arrangement):
    times, pxy, mesh = run(arrangement, 0.01)
    ref = reference(times, arrangement, mesh)
    scale = np.abs(ref).max()
    err = np.abs(pxy - ref).max() / scale
    assert err < 5e-3, err
    if arrangement == "maxwell":  # a Maxwell fluid relaxes to zero
        assert abs(pxy[-1]) < 0.1 * scale
    else:  # a standard linear solid relaxes to the hyperelastic stress
        assert pxy[-1] > 0.5 * scale


@pytest.mark.parametrize("weight", ["paper", "exact-linear"])
def test_update_is_second_order_in_dt(weight):
    errs, dts = [], (0.02, 0.01, 0.005)
    for dt in dts:
        times, pxy, mesh = run("maxwell", dt, weight)
        ref = reference(times, "maxwell", mesh)
        errs.append(np.abs(pxy - ref).max())
    order = fitted_order(dts, errs)
    assert order > 1.8, (order, errs)


def test_exact_linear_weight_is_robust_for_large_steps():
    """docs/model.md, note 8: at Δt = 5τ the paper weight exp(−Δt/2τ) is far off, the exact-linear one is not."""
    assert abs(increment_weight(1.0, 0.2, "exact-linear") - 0.2 * (1 - math.exp(-5))) < 1e-15
    assert increment_weight(1.0, 0.2, "paper") < 0.5 * increment_weight(1.0, 0.2, "exact-linear")
    assert increment_weight(1e-9, 1.0, "exact-linear") == pytest.approx(1.0)
