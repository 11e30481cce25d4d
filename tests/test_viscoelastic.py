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
from orders import assert_order
from ngcyto import BoundarySpec, Prescribed, Problem, Scene
from ngcyto.materials import network_energy
from ngcyto.relaxation import increment_weight
from ngcyto.viscoelastic import second_piola_kirchhoff

WALLS = "bottom|right|top|left"
RATE, T_LOAD, T_END, TAU, THETA, ALPHA = 1.0, 0.1, 0.6, 0.2, 0.835, 1.05


def gamma(t):
    return RATE * min(t, T_LOAD)


def reference(times, arrangement, mesh, kernel=None):
    """Exact Eq. 24 by quadrature on a fine grid, P_xy at ``times``; ``kernel(s)`` is θ × the relaxation function at
    lag s (default θ e^(−s/τ), the one branch)."""
    kernel = kernel or (lambda lag: THETA * np.exp(-lag / TAU))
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
        w = kernel(T - tf[m])[:, None, None]
        Sve = np.trapezoid(w * dSh[m], tf[m], axis=0)
        Stot = S_hyp(gamma(T)) + Sve if arrangement == "sls" else Sve
        Fm = np.array([[1, gamma(T)], [0, 1]])
        out.append((Fm @ Stot)[0, 1])
    return np.array(out)


def run(arrangement, dt, weight="paper", **relaxation):
    """P_xy(t) of the FE solution; ``relaxation``: scene fields that replace the single branch (τ_ve = TAU, θ_ve =
    THETA), e.g. ``maxwell_branches=[...]``."""
    mesh = ngs.Mesh(unit_square.GenerateMesh(maxh=0.5))
    branch = {} if "maxwell_branches" in relaxation else dict(tau_ve=TAU, theta_ve=THETA)
    scene = Scene(**branch, tau_pe=math.inf, alpha=ALPHA, viscoelastic_arrangement=arrangement,
                  viscoelastic_weight=weight, discretization="taylor-hood", h_bead=0.1, h_far=1.0,
                  hold_time=T_END - T_LOAD, **relaxation)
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
    assert_order(f"maxwell update, {weight} weight: stress", fitted_order(dts, errs))


def test_exact_linear_weight_is_robust_for_large_steps():
    """docs/model.md, note 8: at Δt = 5τ the paper weight exp(−Δt/2τ) is far off, the exact-linear one is not."""
    assert abs(increment_weight(1.0, 0.2, "exact-linear") - 0.2 * (1 - math.exp(-5))) < 1e-15
    assert increment_weight(1.0, 0.2, "paper") < 0.5 * increment_weight(1.0, 0.2, "exact-linear")
    assert increment_weight(1e-9, 1.0, "exact-linear") == pytest.approx(1.0)


# ---------------------------------------------------------------- several branches and power-law relaxation (issue 36)
BRANCHES = [{"theta": 0.5, "tau": 0.02}, {"theta": 0.3, "tau": 0.5}]


def two_branch_kernel(lag):
    return sum(b["theta"] * np.exp(-lag / b["tau"]) for b in BRANCHES)


@pytest.mark.parametrize("arrangement", ["sls", "maxwell"])
def test_two_branches_match_the_sum_of_their_convolutions(arrangement):
    """Eq. 24 for each branch, summed: the two histories are carried separately (a shared one could not relax
    with two times)."""
    times, pxy, mesh = run(arrangement, 0.005, "exact-linear", maxwell_branches=BRANCHES)
    ref = reference(times, arrangement, mesh, kernel=two_branch_kernel)
    err = np.abs(pxy - ref).max() / np.abs(ref).max()
    assert err < 5e-3, err
    # the wrong model (one branch of the summed θ at either time) is far off: the test can tell them apart
    for tau in (0.02, 0.5):
        one = reference(times, arrangement, mesh, kernel=lambda lag, tau=tau: 0.8 * np.exp(-lag / tau))
        assert np.abs(one - ref).max() / np.abs(ref).max() > 10 * err


def test_two_branches_are_second_order_in_dt():
    errs, dts = [], (0.02, 0.01, 0.005)
    for dt in dts:
        times, pxy, mesh = run("maxwell", dt, "exact-linear", maxwell_branches=BRANCHES)
        errs.append(np.abs(pxy - reference(times, "maxwell", mesh, kernel=two_branch_kernel)).max())
    assert_order("two maxwell branches: stress", fitted_order(dts, errs))


def test_one_entry_list_is_the_scalar_branch():
    """maxwell_branches = [{theta_ve, tau_ve}] runs exactly the scalar scene's numbers."""
    _, scalar, _ = run("maxwell", 0.01)
    _, listed, _ = run("maxwell", 0.01, maxwell_branches=[{"theta": THETA, "tau": TAU}])
    np.testing.assert_array_equal(listed, scalar)


@pytest.mark.parametrize("beta", [0.2, 0.5])
def test_power_law_relaxation_follows_its_convolution(beta):
    """relaxation='power-law': S_ve = θ ∫ φ(T − t) dS_hyp, φ = (1 + s/τ_ve)^(−β) exactly (the Prony series that
    carries it is within 1 % of φ); an exponential of the same τ_ve is far off."""
    from ngcyto.relaxation import power_law

    times, pxy, mesh = run("maxwell", 0.005, "exact-linear", relaxation="power-law", power_law_exponent=beta)
    ref = reference(times, "maxwell", mesh, kernel=lambda lag: THETA * power_law(lag, beta, TAU))
    err = np.abs(pxy - ref).max() / np.abs(ref).max()
    assert err < 0.01, err
    expo = reference(times, "maxwell", mesh)
    assert np.abs(expo - ref).max() / np.abs(ref).max() > 5 * err


def test_a_problem_retargeted_to_another_number_of_branches_runs_the_new_scene():
    from ngcyto.simulate import simulate

    base = dict(tau_pe=math.inf, h_bead=0.1, h_far=2.0, domain_size=10.0, hold_time=0.2, dt=0.02,
                geometry="planar", output_times=())
    one = Scene(**base)
    two = Scene(**base, maxwell_branches=BRANCHES)
    from ngcyto.experiments import EXPERIMENTS

    exp = EXPERIMENTS[one.experiment]
    pb = Problem(one, exp.mesh(one), exp.boundary_spec(one))
    first = simulate(one, problem=pb).force
    pb.retarget(two)
    reused = simulate(two, problem=pb).force
    fresh = simulate(two).force
    np.testing.assert_allclose(reused, fresh, rtol=1e-10, atol=1e-14)
    assert np.abs(reused - first).max() > 1e-2 * np.abs(first).max()


# ---------------------------------------------------------------- the bead: correspondence principle (issue 36)
def _convolved(t, F_elastic, branches):
    """Σ_i θ_i ∫ e^(−(t − s)/τ_i) dF_el(s) for the piecewise-linear F_el of the elastic run (exact per step)."""
    out = np.zeros_like(F_elastic)
    dF, dt = np.diff(F_elastic), np.diff(t)
    for n in range(1, len(t)):
        for theta, tau in branches:
            w = tau / dt[:n] * (np.exp(-(t[n] - t[1:n + 1]) / tau) - np.exp(-(t[n] - t[:n]) / tau))
            out[n] += theta * np.sum(w * dF[:n])
    return out


@pytest.mark.parametrize("geometry", ["planar", "axisymmetric"])
def test_bead_pull_obeys_the_correspondence_principle(geometry):
    """In the linear, impermeable regime (travel 0.002, τ_pe = ∞, a negligible pore shell) every stiffness is a Maxwell
    branch's, so the bead force is the elastic run's force convolved with the relaxation function: for two branches,
    and for the power law (with the Prony series the scene carries, and within its 1 % of the exact φ)."""
    from ngcyto import simulate
    from ngcyto.relaxation import power_law

    base = dict(geometry=geometry, tau_pe=math.inf, displacement=0.002, hold_time=0.03, dt=0.001, output_times=(),
                h_over_r=1e-6, viscoelastic_weight="exact-linear", domain_size=10.0, h_bead=0.1, h_far=2.5)
    elastic = simulate(Scene(**base, tau_ve=math.inf, theta_ve=1.0))
    t, F = np.asarray(elastic.time), np.asarray(elastic.force)
    two = simulate(Scene(**base, maxwell_branches=BRANCHES))
    expected = _convolved(t, F, [(b["theta"], b["tau"]) for b in BRANCHES])
    np.testing.assert_allclose(two.time, t)
    assert np.abs(two.force - expected).max() < 1e-4 * np.abs(expected).max()
    # the wrong spectrum (one branch of the summed θ) is far off: the comparison can fail
    assert np.abs(_convolved(t, F, [(0.8, 0.02)]) - expected).max() > 0.05 * np.abs(expected).max()
    power_scene = Scene(**base, relaxation="power-law", power_law_exponent=0.4, tau_ve=0.002)
    power = simulate(power_scene)
    series = [(b.theta, b.tau) for b in power_scene.viscoelasticity.branches]
    expected = _convolved(t, F, series)
    assert np.abs(power.force - expected).max() < 1e-4 * np.abs(expected).max()
    # with the exact φ (fine quadrature of θ ∫ φ(t − s) dF_el; dF_el/dt is constant in the ramp, 0 in the hold)
    rate = F[np.argmax(t >= 0.002)] / 0.002
    s = np.linspace(0, 0.002, 4001)
    exact = np.array([0.835 * rate * np.trapezoid(power_law(tn - s[s <= tn], 0.4, 0.002), s[s <= tn])
                      if tn > 0 else 0.0 for tn in t])
    assert np.abs(power.force - exact).max() < 0.02 * np.abs(exact).max()
