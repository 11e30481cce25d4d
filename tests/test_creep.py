"""Creep under a held force (issue 37 item 4): the bead's translation is an unknown, the total force its conjugate
(ngcyto.force_control).  Closed forms: Stokes–Kelvin's elastic sphere in a spherical container, the standard linear
solid's creep compliance (ratio 1 + θ, retardation time τ(1 + θ)); and a force trace recorded from a
displacement-driven run gives back that run's path."""
import math

import numpy as np
import pytest

from conftest import fitted_order
from orders import assert_order
from ngcyto import Scene, simulate
from ngcyto.loading import Creep, ForceTrace, check_force_trace
from ngcyto.moduli import small_strain_moduli

# the linear, impermeable regime on a small coarse disc (as tests/test_protocols.py)
LINEAR = dict(tau_pe=math.inf, output_times=(), h_over_r=1e-6, viscoelastic_weight="exact-linear", domain_size=10.0,
              h_bead=0.1, h_far=2.5)


def test_creep_protocols_and_their_marks():
    c = Creep(0.2, 0.05, 1.0)
    assert [c.force(t) for t in (0.0, 0.025, 0.05, 0.7)] == pytest.approx([0.0, 0.1, 0.2, 0.2])
    assert c.loading_end == 0.05 and c.duration == 1.05 and c.kinks == (0.05,) and c.force_driven
    f = ForceTrace([0, 1, 2, 3], [0, 0.3, 0.1, 0.1])
    assert f.loading_end == 1.0 and f.duration == 3.0 and f.force(1.5) == pytest.approx(0.2)


@pytest.mark.parametrize("table, match", [
    ([[0, 0], [1, 0.1], [0.5, 0.2]], "times must increase"),
    ([[0, 0], [1, float("nan")]], "must be finite"),
    ([[0, 0.1], [1, 0.2]], "must start at"),
    ([[0, 0], [1, -0.1]], "positive maximum"),
    ([[0, 0]], "at least 2"),
    ("abc", "expected a list"),
])
def test_a_bad_force_trace_names_the_field(table, match):
    with pytest.raises(ValueError, match=f"^force_trace: .*{match}"):
        check_force_trace("force_trace", table)
    with pytest.raises(ValueError, match="^force_trace"):
        Scene(loading="force-trace", force_trace=table)


@pytest.mark.parametrize("fields, match", [
    (dict(loading="creep", creep_force=0.0), r"^creep_force=0.0: allowed range"),
    (dict(loading="creep", creep_force=-0.1), r"^creep_force=-0.1: allowed range"),
    (dict(loading="creep", creep_ramp=0.0), r"^creep_ramp=0.0: allowed range"),
    (dict(creep_force=0.2), r"^creep_force=0.2: is the force held by loading='creep'"),
    (dict(creep_ramp=0.2), r"^creep_ramp=0.2: is the force ramp"),
    (dict(loading="creep", displacement=0.2), r"^displacement=0.2: .*holds a force"),
    (dict(loading="force-trace", force_trace=[[0, 0], [1, 0.1]], hold_time=2.0), r"^hold_time=2.0"),
    (dict(loading="creep", bead_force="paper"), r"^bead_force='paper'"),
    (dict(loading="force-trace"), r"^loading='force-trace': needs the force"),
    (dict(force_trace=[[0, 0], [1, 0.1]]), r"^force_trace: given with loading='ramp-hold'"),
    (dict(loading="creep", experiment="confined-compression"), "a bead's path"),
])
def test_bad_creep_input_is_refused_naming_the_field(fields, match):
    with pytest.raises(ValueError, match=match):
        Scene(**fields)


def test_creep_reports_the_total_force():
    assert Scene(loading="creep").resolved_bead_force == "total"  # planar too: the held force is the total one
    assert Scene().resolved_bead_force == "paper"
    s = Scene.from_toml_text('[protocol]\nloading = "creep"\ncreep_force = 0.3\ncreep_ramp = 0.2\n')
    assert (s.creep_force, s.bead_path.loading_end) == (0.3, 0.2)


def test_an_elastic_sphere_creeps_as_stokes_kelvin_in_its_container():
    """Incompressible (τ_pe = ∞), elastic (τ_ve = ∞), small force: the bead comes to rest at x = F/(3 G K(R/b))
    (K: Haberman–Sayre's wall factor, R = a/2, b = L/2), as the displacement-driven pull's E_A (measured 0.43 % at
    h_bead 0.2: the mesh's error, tests/test_axisymmetric.py); the force is held to Newton's tolerance."""
    from test_axisymmetric import AXI, haberman_sayre

    L = 10.0
    sc = Scene(outer_shape="sphere", tau_ve=math.inf, tau_pe=math.inf, loading="creep", creep_force=1e-3,
               creep_ramp=1e-3, hold_time=1e-3, domain_size=L, h_bead=0.2, h_far=2.0, dt=2e-4, **AXI)
    r = simulate(sc, compile="fast")
    stiffness = 3 * small_strain_moduli(sc)["G"] * haberman_sayre(0.5 / (L / 2))
    assert r.bead_displacement[-1] == pytest.approx(sc.creep_force / stiffness, rel=0.01)
    assert r.force[-1] == pytest.approx(sc.creep_force, rel=1e-7)
    assert r.bead_displacement[r.loading_end] == pytest.approx(r.bead_displacement[-1], rel=1e-9)  # elastic: no creep
    J = r.creep_compliance  # the calibration's elastic pull on the same mesh: J = 1/G to Newton's tolerance
    assert J[-1] == pytest.approx(1 / small_strain_moduli(sc)["G"], rel=1e-6)


def _sls_creep(geometry: str, dt: float):
    """A standard linear solid (a spring G in parallel with a Maxwell branch θG, τ) under a force ramped over t_r and
    held: the run and the closed form x(t) = (F/k∞) ∫₀ᵗ J̃(t − s) dF̂(s) with J̃(t) = 1 − θ/(1+θ) e^(−t/τ_r),
    τ_r = τ(1 + θ), k∞ the relaxed stiffness of the same mesh (θ = 0)."""
    base = dict(geometry=geometry, viscoelastic_arrangement="sls", **LINEAR)
    relaxed = simulate(Scene(displacement=0.002, hold_time=0.0, dt=2e-4, tau_ve=math.inf, theta_ve=0.0,
                             bead_force="total", **base))
    k_inf = relaxed.force[-1] / 0.002
    theta, tau, t_r = 1.0, 0.05, 0.01
    F = 0.002 * k_inf
    r = simulate(Scene(loading="creep", creep_force=F, creep_ramp=t_r, hold_time=0.4, dt=dt, tau_ve=tau,
                       theta_ve=theta, **base))
    tau_r, c, t = tau * (1 + theta), theta / (1 + theta), r.time
    ramp = F / (k_inf * t_r) * (t - c * tau_r * (1 - np.exp(-t / tau_r)))
    held = F / k_inf * (1 - c * tau_r / t_r * np.exp(-t / tau_r) * np.expm1(t_r / tau_r))
    exact = np.where(t <= t_r, ramp, held)
    return r, exact


@pytest.mark.parametrize("geometry", ["planar", "axisymmetric"])
def test_a_standard_linear_solid_creeps_with_its_closed_form_compliance(geometry):
    """The bead's path within 0.1 % of the closed form over the whole run (measured 1.4e-4 planar, 4.4e-5
    axisymmetric at Δt 0.004): the instantaneous response 1/(1 + θ) of the relaxed one, the retardation τ(1 + θ)."""
    r, exact = _sls_creep(geometry, 0.004)
    x = r.bead_displacement
    assert np.max(np.abs(x - exact)) < 1e-3 * np.max(exact)
    assert np.allclose(r.force[r.loading_end:], r.scene.creep_force, rtol=1e-7)


@pytest.mark.slow
def test_the_creep_error_converges_in_the_time_step():
    """Axisymmetric SLS creep at Δt 0.004, 0.002, 0.001: the largest error against the closed form falls at the order
    of tests/orders.py (measured 4.4e-5, 1.7e-5, 5.2e-6: 1.4, 1.7 per halving — the force ramp's kink sits on a
    step, the strain history is not linear within the first steps, so the exact-linear update is not exact)."""
    errors, steps = [], (0.004, 0.002, 0.001)
    for dt in steps:
        r, exact = _sls_creep("axisymmetric", dt)
        errors.append(np.max(np.abs(r.bead_displacement - exact)) / np.max(exact))
    assert errors[0] > errors[1] > errors[2], errors
    assert_order("sls creep, axisymmetric: displacement", fitted_order(steps, errors))


def test_a_recorded_force_trace_gives_back_the_displacement_driven_path():
    """The poroviscoelastic default physics (finite τ_ve, τ_pe), nonlinear: the total force of a ramp-and-hold run,
    as a force trace on the same time grid, drives the bead along the ramp-and-hold path (the same discrete
    equations: to Newton's tolerance, measured 1.5e-11 of the travel)."""
    common = dict(domain_size=10.0, h_bead=0.2, h_far=2.5, output_times=(), bead_force="total", dt=0.01)
    driven = simulate(Scene(displacement=0.05, hold_time=0.1, newton_rtol=1e-10, **common))
    table = [[float(t), float(f)] for t, f in zip(driven.time, driven.force)]
    held = simulate(Scene(loading="force-trace", force_trace=table, newton_rtol=1e-10, **common))
    assert np.allclose(held.time, driven.time)
    assert np.max(np.abs(held.bead_displacement - driven.bead_displacement)) < 1e-6 * 0.05
    assert np.allclose(held.force, driven.force, rtol=1e-6, atol=1e-9)


def test_a_force_that_carries_the_bead_off_its_range_is_refused():
    """A Maxwell fluid (one branch, no parallel spring) creeps on without bound: once the bead has travelled past
    one diameter the run stops with a one-line error naming creep_force (the mesh around the bead is not built for
    more), nothing written."""
    sc = Scene(loading="creep", creep_force=0.02, creep_ramp=0.01, hold_time=5.0, tau_ve=0.01, dt=0.02,
               **{**LINEAR, "h_bead": 0.2})
    with pytest.raises(ValueError, match=r"^creep_force: the bead travelled 1\.\d+ a by t = "):
        simulate(sc)


def test_adaptive_creep_steps_judge_the_bead_path(tmp_path, capsys):
    """With dt='adaptive' the step size listens to the bead's displacement (the force is given), lands on the end
    of the ramp, and `ngcyto run` reports the travel and the compliance."""
    from ngcyto.cli import main

    sc = Scene(loading="creep", creep_force=0.002, creep_ramp=0.02, hold_time=0.3, tau_ve=0.05, dt="adaptive",
               **{**LINEAR, "h_bead": 0.2})
    r = simulate(sc)
    assert np.any(np.isclose(r.time, 0.02, rtol=0, atol=1e-12)) and r.time[-1] == pytest.approx(0.32)
    assert np.all(np.diff(r.bead_displacement) > 0)  # a Maxwell fluid creeps on under the held force
    path = tmp_path / "creep.toml"
    sc.replace(dt=0.02).to_toml(path)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "bead travel    :" in out and "creep compliance J end" in out
