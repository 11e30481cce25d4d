"""Protocols beyond the ramp (issue 37): triangular cycles and sinusoidal oscillation as protocol components, with
G′, G″ against the Maxwell branch's closed form and the cycles' dissipated energy against the correspondence
principle."""
import math

import numpy as np
import pytest

from conftest import fitted_order
from orders import assert_order
from ngcyto import Scene, simulate
from ngcyto.loading import Cycles, Oscillation
from ngcyto.moduli import small_strain_moduli

# the linear, impermeable regime on a small coarse disc (every stiffness a Maxwell branch's; the pore shell negligible)
LINEAR = dict(tau_pe=math.inf, output_times=(), h_over_r=1e-6, viscoelastic_weight="exact-linear", domain_size=10.0,
              h_bead=0.1, h_far=2.5)
TAU = 0.05


def test_protocol_paths_and_marks():
    c = Cycles(0.02, 2)
    assert c.duration == pytest.approx(0.08) and c.kinks == pytest.approx((0.02, 0.04, 0.06, 0.08))
    assert [c.position(t) for t in (0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.08)] == pytest.approx(
        [0, 0.01, 0.02, 0.01, 0, 0.01, 0])
    assert [c.velocity(t) for t in (0.01, 0.03, 0.09)] == [1.0, -1.0, 0.0]
    o = Oscillation(0.01, 2.0, 3)
    assert o.duration == 1.5 and o.loading_end == 0.125 and len(o.must_hit) == 12 and o.kinks == ()
    assert o.position(0.125) == pytest.approx(0.01) and o.max_step == pytest.approx(1 / 80)
    t = np.linspace(0, 1.5, 601)
    a, b, _ = o.fundamental(t, 3 * np.sin(4 * np.pi * t) + 2 * np.cos(4 * np.pi * t) + 1, skip=1)
    assert (a, b) == pytest.approx((3, 2))


@pytest.mark.parametrize("fields,bad", [(dict(amplitude=0.1), "amplitude"), (dict(cycles=2), "cycles"),
                                        (dict(loading="cycles", frequency=2.0), "frequency"),
                                        (dict(loading="cycles", periods=4), "periods"),
                                        (dict(loading="oscillation", hold_time=2.0), "hold_time"),
                                        (dict(loading="cycles", displacement=0.2), "displacement")])
def test_options_of_another_protocol_are_refused(fields, bad):
    with pytest.raises(ValueError, match=f"^{bad}="):
        Scene(**fields)


def test_bad_protocol_values_name_the_field():
    for fields, match in ((dict(loading="oscillation", frequency=0.0), r"frequency=0.0: allowed range"),
                          (dict(loading="cycles", amplitude=0.5), r"amplitude=0.5: allowed range"),
                          (dict(loading="cycles", cycles=0), r"cycles=0: allowed range"),
                          (dict(loading="oscillation", periods=1.5), r"periods=1.5: expected an integer"),
                          (dict(loading="cycles", experiment="confined-compression"), "a bead's path")):
        with pytest.raises(ValueError, match=match):
            Scene(**fields)


@pytest.mark.parametrize("geometry", ["planar", "axisymmetric"])
@pytest.mark.parametrize("omega_tau", [0.3, 3.0])
def test_storage_and_loss_moduli_match_the_maxwell_branch(geometry, omega_tau):
    """Small amplitude, one Maxwell branch (τ_pe = ∞): G′ = θG (ωτ)²/(1 + (ωτ)²), G″ = θG ωτ/(1 + (ωτ)²), within 1 %
    (measured 0.03-0.6 %); the calibration E_A/G of the geometry comes from an elastic pull on the same mesh."""
    f = omega_tau / (2 * math.pi * TAU)
    scene = Scene(geometry=geometry, tau_ve=TAU, loading="oscillation", amplitude=0.002, frequency=f, periods=6,
                  dt=1 / (80 * f), **LINEAR)
    r = simulate(scene)
    theta_g = 0.835 * small_strain_moduli(scene.replace(theta_ve=1.0))["G"]
    wt2 = omega_tau ** 2
    assert r.storage_modulus == pytest.approx(theta_g * wt2 / (1 + wt2), rel=0.01)
    assert r.loss_modulus == pytest.approx(theta_g * omega_tau / (1 + wt2), rel=0.01)
    assert r.loss_tangent == pytest.approx(1 / omega_tau, rel=0.015)
    assert r.protocol_summary["oscillation_converged"] and 1 <= r.protocol_summary["transient_periods"] <= 3
    if geometry == "axisymmetric":  # Stokes–Kelvin's 3 in an infinite medium; the container of L = 10 a stiffens it
        assert 3.0 < r.protocol_summary["calibration"] < 4.5


def test_an_elastic_material_stores_and_a_maxwell_branch_dissipates():
    """Cycles: the work ∮F dx per cycle is ~0 for an elastic skeleton and, for one branch, equals the work of the
    elastic run's force convolved with the relaxation function (correspondence principle) to 1 %."""
    base = dict(loading="cycles", amplitude=0.002, cycles=3, dt=0.0002, **LINEAR)
    elastic = simulate(Scene(**base, tau_ve=math.inf, theta_ve=1.0))
    visco = simulate(Scene(**base, tau_ve=0.002))
    t, F = np.asarray(elastic.time), np.asarray(elastic.force)
    assert np.allclose(visco.time, t)
    for kink in Scene(**base).bead_path.kinks:  # every turn is a step
        assert np.min(np.abs(t - kink)) < 1e-12
    w_el = elastic.protocol_summary["cycle_dissipated_energy"]
    scale = np.max(np.abs(F)) * 0.002  # the work of the peak force over the amplitude
    assert len(w_el) == 3 and max(abs(w) for w in w_el) < 1e-6 * scale
    # the correspondence principle: θ ∫ e^(−(t − s)/τ) dF_el(s), exact for the piecewise-linear F_el
    dF, dt = np.diff(F), np.diff(t)
    pred = np.zeros_like(F)
    for n in range(1, len(t)):
        w = 0.002 / dt[:n] * (np.exp(-(t[n] - t[1:n + 1]) / 0.002) - np.exp(-(t[n] - t[:n]) / 0.002))
        pred[n] = 0.835 * np.sum(w * dF[:n])
    path = Scene(**base).bead_path
    expected = path.summarize(t, np.asarray(visco.bead_displacement), pred)["cycle_dissipated_energy"]
    got = visco.protocol_summary["cycle_dissipated_energy"]
    assert all(g > 0 for g in got)
    np.testing.assert_allclose(got, expected, rtol=0.01)
    assert visco.protocol_summary["cycle_peak_force"][0] == pytest.approx(np.max(pred[t <= 0.004]), rel=0.01)


def test_adaptive_steps_land_on_every_turn_and_quarter_period():
    sc = Scene(loading="cycles", amplitude=0.01, cycles=2, dt="adaptive", tau_ve=0.01, **LINEAR)
    r = simulate(sc)
    for mark in sc.bead_path.must_hit:
        assert np.min(np.abs(r.time - mark)) < 1e-12
    assert np.max(np.diff(r.time)) <= sc.bead_path.max_step * (1 + 1e-9)
    osc = Scene(loading="oscillation", amplitude=0.005, frequency=5.0, periods=3, dt="adaptive", tau_ve=0.05, **LINEAR)
    r = simulate(osc)
    for mark in osc.bead_path.must_hit:
        assert np.min(np.abs(r.time - mark)) < 1e-12
    assert r.storage_modulus > 0 and r.loss_modulus > 0


def test_a_ramp_hold_keeps_its_grid_and_no_protocol_summary():
    r = simulate(Scene(dt=0.02, hold_time=0.1, **LINEAR))
    assert r.protocol_summary == {} and r.storage_modulus is None
    np.testing.assert_allclose(r.time, np.linspace(0, 0.2, 11))


def test_ngcyto_run_reports_the_moduli_and_the_cycles(tmp_path, capsys):
    from ngcyto.cli import main

    for loading, extra, expect in (("oscillation", dict(frequency=2.0, periods=3), "G', G'' (f=2)"),
                                   ("cycles", dict(cycles=2), "per cycle      : dissipated")):
        scene = Scene(loading=loading, amplitude=0.01, tau_ve=0.1, **extra, **{**LINEAR, "h_bead": 0.2})
        scene.to_toml(tmp_path / f"{loading}.toml")
        assert main(["run", str(tmp_path / f"{loading}.toml"), "--out", str(tmp_path / loading)]) == 0
        out = capsys.readouterr().out
        assert expect in out and "F end run" in out and "F last step" not in out
        from ngcyto import Result

        again = Result.load(tmp_path / loading)
        assert again.protocol_summary.keys() == Result.load(tmp_path / loading).protocol_summary.keys()
        if loading == "oscillation":
            assert again.storage_modulus > 0 and again.loss_modulus > 0
        else:
            assert len(again.protocol_summary["cycle_dissipated_energy"]) == 2


def test_homogeneous_shear_under_a_sinusoid_has_the_branch_s_complex_modulus():
    """Issue 37 item 5: u = γ(t) (Y, 0) on the unit square with γ = A sin ωt (the Oscillation protocol's path), one
    Maxwell branch, incompressible: P_xy follows the exact Eq. 24 convolution (< 0.5 %), and its fundamental gives
    G′ = θG (ωτ)²/(1 + (ωτ)²), G″ = θG ωτ/(1 + (ωτ)²) with G the network's small-strain shear modulus (< 1 %)."""
    import ngsolve as ngs
    from netgen.geom2d import unit_square

    from ngcyto import BoundarySpec, Prescribed, Problem
    from ngcyto.materials import network_energy
    from ngcyto.viscoelastic import second_piola_kirchhoff

    walls, tau, theta, alpha, amp, omega_tau = "bottom|right|top|left", 0.2, 0.835, 1.05, 0.005, 1.0
    f = omega_tau / (2 * math.pi * tau)
    path = Oscillation(amp, f, 5)
    mesh = ngs.Mesh(unit_square.GenerateMesh(maxh=0.5))
    scene = Scene(tau_ve=tau, tau_pe=math.inf, theta_ve=theta, alpha=alpha, viscoelastic_weight="exact-linear",
                  discretization="taylor-hood", h_bead=0.1, h_far=1.0)
    bc = BoundarySpec(displacement_dirichlet=(walls, walls), mean_zero_pressure=True,
                      prescribed=[Prescribed(0, walls, path.position, ngs.y)])
    pb = Problem(scene, mesh, bc)
    pb.initialize()
    times = np.linspace(0.0, path.duration, 5 * 80 + 1)
    pxy = [0.0]
    for t0, t1 in zip(times[:-1], times[1:]):
        pb.advance(t0, t1)
        pxy.append(ngs.Integrate(pb.total_first_piola()[0, 1], mesh))
    pxy = np.array(pxy)
    # the exact convolution: S_ve(T) = θ ∫ e^(−(T−s)/τ) dS_hyp(γ(s)), P_xy = [F S_ve]_xy
    g = ngs.Parameter(0.0)
    S = second_piola_kirchhoff(lambda C: network_energy(C, alpha), ngs.CF((1, g, 0, 1), dims=(2, 2)).trans
                               * ngs.CF((1, g, 0, 1), dims=(2, 2)))
    mip = mesh(0.5, 0.5)

    def s_hyp(gv):
        g.Set(gv)
        return np.array(S(mip)).reshape(2, 2)

    fine = np.linspace(0.0, path.duration, 20001)
    hyp = np.array([s_hyp(path.position(t)) for t in fine])
    dhyp = np.gradient(hyp, fine, axis=0)
    exact = []
    for T in times:
        m = fine <= T + 1e-12
        sve = theta * np.trapezoid(np.exp(-(T - fine[m]) / tau)[:, None, None] * dhyp[m], fine[m], axis=0)
        exact.append((np.array([[1, path.position(T)], [0, 1]]) @ sve)[0, 1])
    exact = np.array(exact)
    assert np.abs(pxy - exact).max() < 5e-3 * np.abs(exact).max()
    a, b, _ = path.fundamental(times, pxy, skip=2)
    shear = small_strain_moduli(scene.replace(theta_ve=1.0), dim=2)["G"]
    assert a / amp == pytest.approx(theta * shear * omega_tau ** 2 / (1 + omega_tau ** 2), rel=0.01)
    assert b / amp == pytest.approx(theta * shear * omega_tau / (1 + omega_tau ** 2), rel=0.01)


def test_one_built_problem_runs_every_frequency_travel_and_force():
    """The protocol's fields are runtime (issue 37 item 7): a Problem built for one frequency runs another (the path
    is the new scene's), and gives exactly the numbers of a Problem built for it; so do a ramp's travel and a held
    force.  The loading kind itself (a path or a held force) is structural: a retarget across it is refused."""
    from ngcyto.experiments import EXPERIMENTS
    from ngcyto.problem import Problem

    def built(scene):
        exp = EXPERIMENTS[scene.experiment]
        return Problem(scene, exp.mesh(scene), exp.boundary_spec(scene))

    base = Scene(tau_ve=TAU, **{**LINEAR, "h_bead": 0.2})
    cases = [(base.replace(loading="oscillation", amplitude=0.005, frequency=1.0, periods=2, dt=0.025),
              dict(frequency=3.0, amplitude=0.004, dt=1 / 120)),
             (base.replace(displacement=0.01, hold_time=0.05, dt=0.005), dict(displacement=0.02, hold_time=0.02)),
             (base.replace(loading="creep", creep_force=0.001, creep_ramp=0.01, hold_time=0.05, dt=0.005),
              dict(creep_force=0.002, creep_ramp=0.02))]
    for first, changes in cases:
        problem = built(first)
        simulate(first, problem=problem)
        second = first.replace(**changes)
        reused, fresh = simulate(second, problem=problem), simulate(second)
        assert np.array_equal(reused.time, fresh.time)
        assert np.allclose(reused.force, fresh.force, rtol=1e-9, atol=1e-14), first.loading
        assert np.allclose(reused.bead_displacement, fresh.bead_displacement, rtol=1e-9, atol=1e-14)
    creep = cases[2][0]
    with pytest.raises(ValueError, match="retarget: scene differs from the built problem in .*loading"):
        simulate(base.replace(displacement=0.01, hold_time=0.05, dt=0.005), problem=built(creep))


def _cycle_energy_imbalance(dt_fraction: float) -> tuple[float, float]:
    """Triangular cycles of a standard linear solid (a spring in parallel with one Maxwell branch θG, τ; τ_pe = ∞:
    incompressible, no flow) at an amplitude small enough to be linear: at the end of each cycle, the work done on
    the bead W = ∮ R dx (R the total reaction, F/force_scale) against the energy the medium holds and lost,
    ΔΨ_hyp + ∫ |S_ve|²/(4θG) dV (the spring and the branch's elastic part; S_ve is deviatoric at J = 1) plus the
    branch's dissipation ∫∫ |S_ve|²/(2θGτ) dV dt (the trapezoidal rule over the steps).  Returns the largest
    imbalance over the cycle ends relative to the total work, and the work of the last cycle."""
    import ngsolve as ngs

    from ngcyto.coordinates import COORDINATES
    from ngcyto.history import as_matrix
    from ngcyto.kinematics import deformation_gradient, right_cauchy_green

    A, tau, theta = 1e-5, 2e-5, 1.0
    sc = Scene(loading="cycles", amplitude=A, cycles=2, dt=A * dt_fraction, tau_ve=tau, theta_ve=theta,
               viscoelastic_arrangement="sls", newton_rtol=1e-11, bead_force="total", network="isotropic",
               **{**LINEAR, "h_bead": 0.2})
    # the spring's shear modulus: S_hyp = 2G E on the deviatoric strains of the isotropic network (the axes network's
    # tangent is anisotropic, its complementary energy not |S|²/4G)
    G = small_strain_moduli(sc)["G"] / sc.viscoelasticity.unrelaxed_factor
    log = []

    def record(problem, t):
        S = as_matrix(problem.history.Sve_old, problem.d)
        C = right_cauchy_green(deformation_gradient(problem.coords.grad(problem.unknowns.current["u"])))

        def integral(cf):
            return ngs.Integrate(problem.coords.weighted(cf) * problem.dxq, problem.mesh)

        if not log:  # Ψ_hyp of the rest state (not 0: the pre-stretched network holds energy at C = I)
            log.append((0.0, 0.0, integral(problem.psi_hyp(ngs.Id(problem.d)))))
        log.append((t, integral(ngs.InnerProduct(S, S)), integral(problem.psi_hyp(C))))

    r = simulate(sc, callback=record)
    t_log, s2, psi = (np.array(v) for v in zip(*log))
    D = np.concatenate([[0.0], np.cumsum(0.5 * (s2[1:] + s2[:-1]) * np.diff(t_log))]) / (2 * theta * G * tau)
    R = r.force / COORDINATES[sc.geometry].force_scale(sc.symmetric)
    worst = 0.0
    for c in (1, 2):
        t_end = 2 * A * c
        j = int(np.argmin(np.abs(t_log - t_end)))
        m = r.time <= t_end * (1 + 1e-9)
        work = np.trapezoid(R[m], r.bead_displacement[m])
        held = psi[j] - psi[0] + s2[j] / (4 * theta * G)
        worst = max(worst, abs(work - held - D[j]) / abs(work))
    return worst, work


@pytest.mark.slow
def test_the_cycles_work_is_stored_plus_dissipated_and_converges_in_the_step():
    """Issue 37 item 5: the work done on the bead up to the end of each of two cycles equals the energy stored plus
    dissipated, the imbalance falling with Δt at second order (the trapezoidal work and dissipation against the
    step's exact-linear update): measured 1.26e-2, 3.14e-3, 7.7e-4 of the work at Δt = A/10, A/20, A/40 — orders
    2.00, 2.02 (the medium ends each cycle holding a quarter of the work in the branch, the rest dissipated)."""
    steps = (0.1, 0.05, 0.025)
    errors = [_cycle_energy_imbalance(f)[0] for f in steps]
    assert errors[-1] < 1e-3 and errors[0] > errors[1] > errors[2], errors
    assert_order("two cycles: energy imbalance", fitted_order(steps, errors))
