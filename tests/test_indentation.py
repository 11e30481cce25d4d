"""AFM indentation (experiment = "indentation"): the scene's rules, the elastic limits (Sneddon, Hertz), mesh
convergence, and the poroelastic master curves of Lai & Hu (flat punch) and Hu et al. (sphere).

The measured numbers these tests check are in docs/verification.md "Indentation"."""
import math

import numpy as np
import pytest

from orders import assert_order
from ngcyto import Scene, simulate
from ngcyto.master_curves import (flat_punch_relaxation, master_curve, skeleton_constants, sphere_relaxation,
                                  undrained_force)

INF = math.inf


def indentation(**kw):
    return Scene(**{**dict(experiment="indentation", tau_ve=INF), **kw})


def total_force(result):
    """The indenter's total force (units of c a²): a result's force is the total divided by π."""
    return np.asarray(result.series["force"]) * math.pi


# ---------------------------------------------------------------------------------------------- scene rules
def test_an_indentation_scene_is_axisymmetric_and_its_far_size_follows_the_sample():
    s = Scene(experiment="indentation")
    assert s.geometry == "axisymmetric"
    assert s.h_far == min(10.0, min(s.sample_radius, s.sample_thickness) / 4)
    assert Scene(experiment="indentation", sample_radius=20, sample_thickness=8).h_far == 2.0
    assert Scene.from_toml_text(s.to_toml()) == s
    sphere = Scene(experiment="indentation", indenter="sphere", indentation_depth=5e-4)
    assert sphere.h_bead == pytest.approx(math.sqrt(0.5 * 5e-4) / 10, rel=1e-2)  # ten elements over the contact


@pytest.mark.parametrize("fields, says", [
    (dict(indenter="sphere", indentation_depth=0.6), "reaches its radius"),
    (dict(indenter_radius=30.0), "smaller than half the sample"),
    (dict(geometry="planar"), "axisymmetric"),
    (dict(tau_vis=1e-3), "Darcy flow"),
    (dict(displacement=0.2), "field of the bead pull"),
    (dict(indenter="sphere", loading="cycles"), "not linear in its depth"),
    (dict(indenter="sphere", indentation_depth=1e-3, h_bead=0.05), "fewer than two elements"),
    (dict(indenter="sphere", indenter_contact="bonded"), "frictionless"),
    (dict(contact_penalty=10.0), "flat punch's face is prescribed"),
    (dict(indentation_depth=3.0, sample_thickness=5.0, sample_radius=5.0), "exceeds half the layer"),
    (dict(h_bead=0.3), "resolve the indenter"),
])
def test_bad_indentation_input_is_refused_naming_the_field(fields, says):
    with pytest.raises(ValueError, match=says):
        indentation(**fields)


def test_indentation_fields_are_refused_in_a_bead_pull():
    with pytest.raises(ValueError, match="indenter=.*field of experiment='indentation'"):
        Scene(indenter="sphere")


def test_a_flat_punch_under_a_held_force_creeps_from_the_undrained_to_the_drained_depth():
    """loading = "creep" on the punch: its depth is solved for.  The force of an undrained depth δ (Sneddon) sinks
    the punch to δ at once and creeps towards 2(1 − ν) δ drained, slowly under a held force (measured: 1.007 δ at
    the end of the ramp; 0.966 and 0.980 of the drained depth at t = 40 and 200, τ = D t/a² = 54 and 270)."""
    s = indentation(tau_pe=1.0, loading="creep", creep_ramp=1e-3, hold_time=40.0, h_bead=0.025)
    c = skeleton_constants(s)
    depth = 1e-3
    s = s.replace(creep_force=undrained_force("flat", c["G"], 0.5, depth) / math.pi)
    r = simulate(s)
    d = r.series["indentation_depth"]
    assert d[r.loading_end] == pytest.approx(depth, rel=0.02)
    assert np.all(np.diff(d[r.loading_end:]) > 0)
    assert 0.95 < d[-1] / (2 * (1 - c["nu"]) * depth) < 1.0


# ---------------------------------------------------------------------------------------------- elastic limits
@pytest.mark.parametrize("tau_pe, limit", [(INF, "undrained"), (1e-7, "drained")])
def test_flat_punch_meets_sneddon_in_both_elastic_limits(tau_pe, limit):
    """Incompressible constituents: undrained F = 8 G h a (ν_u = ½); drained F = 4 G h a / (1 − ν).  A layer 100
    a thick is a half-space to 0.1 % (docs/verification.md); measured 1.0035 and 1.0080."""
    s = indentation(tau_pe=tau_pe, indentation_depth=1e-3, hold_time=0.0, dt=2.5e-4, h_bead=0.0125,
                    sample_thickness=100.0, sample_radius=100.0)
    c = skeleton_constants(s)
    expected = undrained_force("flat", c["G"], 0.5, 1e-3) * (1.0 if limit == "undrained" else 1 / (2 * (1 - c["nu"])))
    assert total_force(simulate(s))[-1] == pytest.approx(expected, rel=0.01)


def test_flat_punch_force_converges_under_refinement_at_the_rate_of_its_edge_singularity():
    """Undrained force on four meshes (not nested: Netgen meshes each h anew); the differences of successive
    meshes fall as h^p with p ≥ 1 for the punch's square-root edge singularity (measured 1.6)."""
    forces = []
    for h in (0.05, 0.025, 0.0125, 0.00625):
        s = indentation(tau_pe=INF, indentation_depth=1e-3, hold_time=0.0, dt=2.5e-4, h_bead=h)
        forces.append(total_force(simulate(s))[-1])
    d = np.abs(np.diff(forces))
    assert_order("flat punch, undrained: force differences", float(np.polyfit(np.log([0.05, 0.025, 0.0125]), np.log(d), 1)[0]))


def test_sphere_meets_hertz_undrained_and_its_contact_radius_is_sqrt_rh():
    """F(0) = (16/3) G h sqrt(R h), a_c = sqrt(R h); a/R = 0.03 (measured 0.998 and 0.999)."""
    s = indentation(indenter="sphere", tau_pe=INF, indentation_depth=5e-4, hold_time=0.0, dt=5e-5, h_bead=0.0015,
                    contact_penalty=100.0)
    r = simulate(s)
    c = skeleton_constants(s)
    assert total_force(r)[-1] == pytest.approx(undrained_force("sphere", c["G"], 0.5, 5e-4), rel=0.01)
    assert r.series["contact_radius"][-1] == pytest.approx(math.sqrt(0.5 * 5e-4), rel=0.02)


def test_sphere_drained_limit_approaches_hertz_as_the_contact_shrinks_against_the_radius():
    """Drained F = F(0)/(2(1 − ν)) holds for a/R → 0; the finite-strain correction ~ (1 − 2ν) a/R measured +4.5 % at
    a/R = 0.1 and +1.7 % at a/R = 0.03: the excess must fall with a/R."""
    excess = []
    for depth, h in ((5e-3, 0.005), (5e-4, 0.0015)):
        s = indentation(indenter="sphere", tau_pe=1e-7, indentation_depth=depth, hold_time=0.0, dt=depth / 10,
                        h_bead=h, contact_penalty=100.0)
        c = skeleton_constants(s)
        drained = undrained_force("sphere", c["G"], 0.5, depth) / (2 * (1 - c["nu"]))
        excess.append(total_force(simulate(s))[-1] / drained - 1)
    assert excess[1] < 0.02 and excess[1] < 0.5 * excess[0], excess


# ---------------------------------------------------------------------------------------------- master curves
def relaxation_error(indenter, h_bead, depth, **kw):
    """max |F/F_master − 1| over τ ∈ [0.01, 3] of a fast ramp to ``depth`` held (the step taken at mid-ramp)."""
    s = indentation(indenter=indenter, tau_pe=10.0, indentation_depth=depth, h_bead=h_bead, **kw)
    c = skeleton_constants(s)
    a_c = 0.5 if indenter == "flat" else math.sqrt(0.5 * depth)
    s = s.replace(hold_time=3.2 * a_c ** 2 / c["D"])
    r = simulate(s)
    n = r.loading_end
    t = r.series["time"][n:] - 0.5 * r.series["time"][n]
    ref = master_curve(indenter, t, G=c["G"], nu=c["nu"], D=c["D"], radius=0.5, depth=depth)
    tau = c["D"] * t / a_c ** 2
    window = (tau >= 0.01) & (tau <= 3)
    assert window.sum() >= 15  # the window is sampled, not skipped by long steps
    return float(np.max(np.abs(total_force(r)[n:][window] / ref[window] - 1)))


def test_flat_punch_relaxation_follows_lai_and_hu_within_3_percent():
    """τ_ve = ∞, small depth (h/a = 0.002), incompressible constituents: measured 0.67 % (h_bead 0.025)."""
    assert relaxation_error("flat", 0.025, 1e-3) < 0.03


def test_sphere_relaxation_follows_hu_et_al_within_3_percent_at_a_poisson_ratio_of_0_3():
    """a/R = 0.03, ν = 0.30 (h_over_r 0.284): measured 3.2 % at h_bead 0.0015, 2.75 % at 0.00075 (asserted here); at
    the default skeleton (ν = −0.043, outside the range Hu et al. fitted) 7.0 % (docs/verification.md
    "Indentation")."""
    assert relaxation_error("sphere", 0.00075, 5e-4, contact_penalty=100.0, h_over_r=0.284) < 0.03


def test_master_curves_start_at_one_and_relax_to_zero():
    for g in (flat_punch_relaxation, sphere_relaxation):
        assert g(0.0) == pytest.approx(1.0, abs=2e-3)
        assert g(1e5) == pytest.approx(0.0, abs=1e-3)  # the punch's tau^(1/4) term relaxes slowly
        assert np.all(np.diff(g(np.geomspace(1e-4, 1e2, 200))) < 0)


# ---------------------------------------------------------------------------------------------- units and outputs
def test_physical_indentation_scene_reports_si_series(tmp_path):
    s = Scene.from_physical(experiment="indentation", bead_diameter="10 um", speed="1 um/s", stiffness="1 kPa",
                            depth="100 nm", t_ve="inf", k="1e-15 m^4/(N s)", hold_time="0.5 s", h_bead=0.05)
    assert s.indentation_depth == pytest.approx(0.01)
    r = simulate(s)
    si = s.physical()
    assert si["travel"] == pytest.approx(1e-7)
    r.save(tmp_path)
    text = (tmp_path / "timeseries.csv").read_text().splitlines()[0]
    assert "indentation_depth [m]" in text and "force [N]" in text and "contact_radius [m]" in text


# ---------------------------------------------------------------------------------------------- the labs' fit
def test_master_curve_fit_reads_g_nu_and_d_of_a_simulated_punch_relaxation():
    """The labs' master-curve fit on a ngcyto punch relaxation simulated on a finer mesh (h_bead 0.0125) than the
    tests above: G, ν and D of the skeleton come back (measured G +0.9 %, ν −0.005, D +3.9 %): the simulation is the
    linear limit the curve describes, and the curve's own fit error is of this order."""
    from ngcyto.fitting import fit_master_curve

    s = indentation(tau_pe=10.0, indentation_depth=1e-3, h_bead=0.0125)
    c = skeleton_constants(s)
    s = s.replace(hold_time=3.2 * 0.25 / c["D"])
    r = simulate(s)
    n = r.loading_end
    t = r.series["time"][n + 1:] - 0.5 * r.series["time"][n]
    got = fit_master_curve(t, total_force(r)[n + 1:], indenter="flat", radius=0.5, depth=1e-3)
    assert got.G == pytest.approx(c["G"], rel=0.02)
    assert got.nu == pytest.approx(c["nu"], abs=0.03)
    assert got.D == pytest.approx(c["D"], rel=0.05)


def test_master_curve_fit_refuses_a_recording_without_a_hold():
    from ngcyto.fitting import fit_master_curve

    with pytest.raises(ValueError, match="without a hold"):
        fit_master_curve([0.0, 0.1, 0.2, 0.3, 0.4], [1, 2, 3, 4, 5], indenter="flat", radius=0.5, depth=1e-3)


def test_ngcyto_run_of_an_indentation_scene_prints_its_force_in_piconewtons(tmp_path):
    import subprocess
    import sys

    scene = Scene.from_physical(experiment="indentation", bead_diameter="10 um", speed="1 um/s", stiffness="1 kPa",
                                depth="100 nm", k="1e-15 m^4/(N s)", hold_time="0.2 s", h_bead=0.1)
    scene.to_toml(tmp_path / "afm.toml")
    proc = subprocess.run([sys.executable, "-m", "ngcyto.cli", "run", str(tmp_path / "afm.toml"), "--out",
                           str(tmp_path / "out"), "--quiet"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "flat punch of radius 0.5 a" in proc.stdout and "pN" in proc.stdout and "dF/dh loading" in proc.stdout
    assert "D_p" in proc.stdout and "contact radius" in proc.stdout
