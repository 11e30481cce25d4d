"""Fitting an AFM indentation held at depth (issue 38 item 3): the recording, the lumped models on a sphere's δ^(3/2),
the refusals, the command line and batches, and the recovery of a truth simulated on a finer mesh than the fit's.

The measured numbers are in docs/verification.md "Indentation" and docs/performance.md "Indentation fit"."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from ngcyto import Scene, simulate
from ngcyto.fitting import FitError, fit
from ngcyto.indentation_recording import (indentation_recording_from_si, read_indentation_recording,
                                          write_indentation_recording)
from ngcyto.lumped import jeffreys_basis, power_law_basis, sls_basis

A, C, T = 10e-6, 1e3, 2.0  # indenter diameter (R = 5 µm), c (Pa), a/V (s): 0.5 µm in 0.1 s
TRUTH = dict(tau_ve=0.5, tau_pe=1.0)  # t_ve = 1 s, k = a²/(T c τ_pe) = 5e-14 m⁴/(N s)
PROTOCOL = ["--indenter-radius", "5um", "--depth", "0.5um", "--ramp-time", "0.1", "--ramp-start", "0.1"]


def synthetic(path, *, indenter="flat", h_bead=None, noise=0.01, seed=1, depth_column=False, **physics):
    """A recording simulated by ngcyto: 0.5 µm (h/a = 0.05) in 0.1 s, held 5 s, c = 1 kPa; sampled at 500 Hz from
    0.1 s before the approach, with Gaussian noise of ``noise`` × the peak force.  Returns the peak force (N)."""
    mesh = {} if h_bead is None else dict(h_bead=h_bead)
    s = Scene(experiment="indentation", indenter=indenter, indentation_depth=0.05, hold_time=2.5, output_times=(),
              **{**TRUTH, **physics}, **mesh)
    r = simulate(s)
    force = np.asarray(r.series["force"]) * math.pi * A ** 2 * C
    t_model = np.asarray(r.series["time"]) * T
    t = np.arange(-0.1, t_model[-1], 1 / 500)
    f = np.interp(t, t_model, force, left=0.0)
    f += noise * force.max() * np.random.default_rng(seed).standard_normal(t.size)
    depth = np.clip(t / 0.1, 0.0, 1.0) * 0.5e-6 if depth_column else None
    write_indentation_recording(path, t + 0.1, f, depth)
    return float(force.max())


@pytest.fixture(scope="module")
def punch_csv(tmp_path_factory):
    """A punch recording at the default mesh (h_bead 0.05): the quick fits below run on a coarser one (0.1)."""
    path = tmp_path_factory.mktemp("indentation") / "punch.csv"
    synthetic(path)
    return path


# ---------------------------------------------------------------------------------------------- lumped models
@pytest.mark.parametrize("basis, arg", [(sls_basis, 0.3), (jeffreys_basis, 0.3), (power_law_basis, 0.4)])
def test_lumped_bases_on_depth_to_a_power_reduce_to_the_closed_forms_at_power_one(basis, arg):
    t = np.linspace(-0.1, 3.0, 3000)
    exact, general = basis(t, 2.0, 0.5, arg), basis(t, 2.0, 0.5, arg, 1.0 + 1e-7)
    assert np.max(np.abs(general - exact)) < 1e-5 * np.max(np.abs(exact))


@pytest.mark.parametrize("basis, kernel", [(sls_basis, lambda u: math.exp(-u / 0.3)),
                                           (power_law_basis, lambda u: u ** -0.4)])
def test_lumped_bases_of_a_sphere_are_the_superposition_integral_on_depth_to_three_halves(basis, kernel):
    """F(t) = ∫ G(t − s) d(δ(s)^(3/2)) (Ting 1966) by quadrature, at times in the ramp and in the hold."""
    from scipy.integrate import quad

    V, tr, p = 2.0, 0.5, 1.5
    t = np.array([0.2, 0.5, 0.8, 2.5])
    got = basis(t, V, tr, 0.3 if basis is sls_basis else 0.4, p)[:, -1]
    ref = [quad(lambda s: kernel(ti - s) * p * V ** p * s ** (p - 1), 0, min(ti, tr), limit=200)[0] for ti in t]
    assert np.allclose(got, ref, rtol=2e-4), (got, ref)


# ---------------------------------------------------------------------------------------------- the recording
def test_an_indentation_recording_measures_its_approach_from_the_depth_column(tmp_path):
    t = np.linspace(0, 3, 1501)
    depth = np.clip((t - 0.2) / 0.1, 0, 1) * 0.5e-6
    write_indentation_recording(tmp_path / "r.csv", t, 1e-9 * depth / 0.5e-6, depth)
    rec = read_indentation_recording(tmp_path / "r.csv", indenter="sphere", radius="5 um")
    assert rec.depth == pytest.approx(0.5e-6, rel=1e-3)
    assert rec.ramp_time == pytest.approx(0.1, rel=0.02)
    assert rec.ramp_start == pytest.approx(0.2, abs=2e-3)
    assert rec.diameter == pytest.approx(10e-6) and rec.loading_exponent == 1.5
    assert rec.nondimensional_displacement == pytest.approx(0.05, rel=1e-3)


@pytest.mark.parametrize("kw, says", [
    (dict(indenter="sphere", depth="5 um", ramp_time=0.1), "below its radius"),
    (dict(indenter="flat", depth="0.5 um", ramp_time=3.5), "no hold phase"),
    (dict(indenter="cone", depth="0.5 um", ramp_time=0.1), "indenter='cone'"),
    (dict(indenter="flat", depth="0.5 um"), "ramp_time or speed"),
    (dict(indenter="flat", depth="0.5 um", ramp_time=0.1, speed="5 um/s"), "give one"),
])
def test_bad_indentation_recordings_are_refused_naming_the_field(kw, says):
    t = np.linspace(0, 3, 300)
    with pytest.raises(ValueError, match=says):
        indentation_recording_from_si(t, np.ones_like(t), radius="5 um", **kw)


def test_bad_indentation_fits_are_refused_before_any_simulation(punch_csv):
    opts = dict(experiment="indentation", indenter="flat", indenter_radius="5 um", depth="0.5 um", ramp_time=0.1,
                ramp_start=0.1)
    with pytest.raises(FitError, match="sample_thickness"):  # 0.5 µm deep in a 0.8 µm layer: beyond its half
        fit(punch_csv, sample_thickness="0.8 um", **opts)
    with pytest.raises(FitError, match="options of the bead pull"):
        fit(punch_csv, diameter="1 um", **opts)
    with pytest.raises(FitError, match="no surrogate"):
        fit(punch_csv, local=False, **opts)
    with pytest.raises(FitError, match="experiment='indentation'"):  # indenter fields on a bead pull
        fit(punch_csv, indenter="flat", indenter_radius="5 um", diameter="1 um", speed="1 um/s", distance="50 nm")
    with pytest.raises(FitError, match="allowed 'bead-pull', 'indentation'"):
        fit(punch_csv, experiment="afm")


# ---------------------------------------------------------------------------------------------- command line, batch
def test_ngcyto_fit_experiment_indentation_reads_c_and_reports_the_master_curve_beside_it(punch_csv, tmp_path):
    """τ's fixed at the truth, only c free, on a mesh twice as coarse as the truth's: c within 1 % (measured −0.3 %),
    the report shows the moduli and the master-curve fit, fit.json says it is an indentation."""
    out = tmp_path / "fit"
    run = subprocess.run([sys.executable, "-m", "ngcyto.cli", "fit", str(punch_csv), "--experiment", "indentation",
                          "--indenter", "flat", *PROTOCOL, "--free", "scale", "--fix", "tau_ve=0.5", "--fix",
                          "tau_pe=1.0", "--fix", "h_bead=0.1", "--out", str(out), "--quiet"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "master-curve fit of the hold" in run.stdout and "E_undrained" in run.stdout
    got = json.loads((out / "fit.json").read_text())
    assert got["experiment"] == "indentation" and got["indentation"]["indenter"] == "flat"
    assert got["dimensional"]["c"] == pytest.approx(C, rel=0.01)
    assert {"G", "nu", "D"} <= set(got["indentation"]["master_curve"])
    assert (out / "fit.png").stat().st_size > 10_000


def test_ngcyto_fit_experiment_indentation_without_the_indenter_size_is_a_one_line_error(punch_csv):
    run = subprocess.run([sys.executable, "-m", "ngcyto.cli", "fit", str(punch_csv), "--experiment", "indentation",
                          "--depth", "0.5um", "--ramp-time", "0.1"], capture_output=True, text=True)
    assert run.returncode == 2 and "indenter's radius" in run.stderr and "Traceback" not in run.stderr


def test_a_batch_of_indentations_tabulates_the_moduli(punch_csv, tmp_path):
    from ngcyto.fitting.batch import fit_batch

    rows = fit_batch([str(punch_csv)], tmp_path / "batch", experiment="indentation", indenter="flat",
                     indenter_radius="5 um", depth="0.5 um", ramp_time=0.1, ramp_start=0.1, free=("scale",),
                     fixed={**TRUTH, "h_bead": 0.1})
    assert rows[0]["status"] == "done", rows[0]["error"]
    assert rows[0]["experiment"] == "indentation" and rows[0]["E_drained_Pa"] > 0
    assert "master_curve_D_m2_per_s" in (tmp_path / "batch" / "batch.csv").read_text().splitlines()[0]


# ---------------------------------------------------------------------------------------------- recovery
@pytest.mark.slow
def test_a_punch_fit_recovers_a_truth_simulated_on_a_finer_mesh(tmp_path):
    """Truth at h_bead 0.025 with adaptive steps, 1 % noise; the fit's default mesh (0.05) and fixed steps: measured
    τ_ve 0.4999 [0.497, 0.503], τ_pe 1.027 [0.989, 1.07], c 994 Pa (−0.6 %: the fit's discretization, which the
    interval of ±0.3 % does not carry — docs/verification.md "Indentation"), 15 simulations, 45 s on 2 cores."""
    synthetic(tmp_path / "punch.csv", h_bead=0.025)
    r = fit(tmp_path / "punch.csv", experiment="indentation", indenter="flat", indenter_radius="5 um",
            depth="0.5 um", ramp_time=0.1, ramp_start=0.1)
    for k in ("tau_ve", "tau_pe"):
        iv = r.intervals[k]
        assert iv["low"] <= TRUTH[k] <= iv["high"], (k, r.estimates[k], iv)
    assert r.dimensional["c"] == pytest.approx(C, rel=0.015)
    assert r.model_adequate, r.warnings
    # the labs' master curve reads the same hold as poroelastic only: its D is of the order of the model's D_p
    mc = r.indentation["master_curve"]
    assert 0.3 < mc["D"] / r.dimensional["D_p"] < 3


def test_a_reused_sphere_problem_gives_the_fresh_problems_curve():
    """The fit's workers reuse a built Problem (ngcyto.workers.cached_problem): the sphere must start each run at
    depth 0 (it stood at the last run's depth, and the first sample read 76 in units of c instead of 4e-5)."""
    from ngcyto.workers import cached_problem

    s = Scene(experiment="indentation", indenter="sphere", indentation_depth=0.05, hold_time=0.1, dt=0.01,
              tau_ve=0.5, tau_pe=1.0, output_times=())
    fresh = simulate(s).force
    problem = cached_problem(s, "fast")
    simulate(s.replace(tau_pe=2.0), problem=cached_problem(s.replace(tau_pe=2.0), "fast"))  # leaves it at depth
    again = simulate(s, problem=problem).force
    assert np.allclose(again, fresh, rtol=1e-8, atol=1e-12), (again[:3], fresh[:3])


def test_an_afm_stress_relaxation_curve_becomes_a_recording_with_its_contact_and_approach():
    """The afmformats dataset of a JPK file (segments: approach 1, hold at height 2, retract 3): the retract is
    dropped, the approach ends where its segment ends, the contact is where the force rises."""
    pytest.importorskip("afmformats")
    from afmformats.mod_stress_relaxation import AFMStressRelaxation

    from ngcyto.indentation_recording import indentation_recording_from_afm

    t = np.linspace(0.0, 3.0, 3001)
    contact, end = 0.3, 0.4  # the tip touches at 0.3 s and stops 0.1 s later
    force = np.where(t < contact, 0.0, 1e-9 * np.clip((t - contact) / (end - contact), 0, 1) ** 1.5
                     * np.where(t > end, 0.5 + 0.5 * np.exp(-(t - end)), 1.0))
    segment = np.where(t <= end, 1, np.where(t <= 2.5, 2, 3))
    data = AFMStressRelaxation(dict(time=t, force=force, segment=segment),
                               dict(path="cell.jpk-force", enum=0, **{"spring constant": 0.1}))
    rec = indentation_recording_from_afm(data, indenter="sphere", radius="5 um", depth="0.5 um")
    assert rec.time[-1] == pytest.approx(2.5)  # no retract
    assert rec.ramp_start == pytest.approx(contact, abs=0.02)
    assert rec.ramp_start + rec.ramp_time == pytest.approx(end, abs=1e-3)
    with pytest.raises(ValueError, match="tip position"):  # no depth given, none measurable
        indentation_recording_from_afm(data, indenter="sphere", radius="5 um")


def test_a_failed_simulation_reaches_the_fit_as_a_recorded_point_not_a_broken_pool(monkeypatch):
    """A sphere's simulation that does not converge (found in a worker: its ConvergenceError could not be unpickled
    and broke the process pool) is a failed point: a zero curve that the search steps around, named in the report."""
    import pickle

    from ngcyto.fitting import objective
    from ngcyto.newton import ConvergenceError

    err = pickle.loads(pickle.dumps(ConvergenceError(1.5, 1e-4, [1.0, 0.5], None, "a hint")))
    assert (err.time, err.dt, err.residuals, err.hint) == (1.5, 1e-4, [1.0, 0.5], "a hint")

    t = np.linspace(0, 3, 200)
    rec = indentation_recording_from_si(t, np.where(t > 0.1, 1e-9, 0.0), indenter="flat", radius="5 um",
                                        depth="0.5 um", ramp_time=0.1)
    base = Scene(experiment="indentation", indentation_depth=0.05, hold_time=rec.nondimensional_hold)
    obj = objective.Objective(rec, base, ["tau_ve"], None, None, {"tau_ve": (1e-4, 5e3)}, "none")
    monkeypatch.setattr(objective, "simulate_force", lambda scene, compile: "ConvergenceError: Newton did not converge")
    curve = obj.direct_curve(np.array([0.0]))
    assert not curve.any() and obj.failures[0][0] == {"tau_ve": 1.0} and obj.key(np.array([0.0])) in obj.failed


def test_the_master_curve_times_a_prony_term_recovers_both_times():
    """The start of an indentation fit: the poroelastic curve times 1 − θ(1 − e^(−t/τ)) separates drainage from the
    skeleton's relaxation where the curve alone cannot (a sphere's D read 7.6x too small)."""
    from ngcyto.fitting import fit_master_curve
    from ngcyto.master_curves import master_curve

    t = np.linspace(0.01, 5.0, 2000)
    true = dict(G=175.0, nu=0.2, D=16e-12)
    f = master_curve("sphere", t, radius=5e-6, depth=0.5e-6, **true) * (1 - 0.6 * (1 - np.exp(-t / 1.0)))
    f += 0.002 * f.max() * np.random.default_rng(0).standard_normal(t.size)
    got = fit_master_curve(t, f, indenter="sphere", radius=5e-6, depth=0.5e-6, viscoelastic=True)
    assert got.D == pytest.approx(true["D"], rel=0.1) and got.tau == pytest.approx(1.0, rel=0.05)
    assert got.theta == pytest.approx(0.6, abs=0.03) and got.G == pytest.approx(true["G"], rel=0.05)
    plain = fit_master_curve(t, f, indenter="sphere", radius=5e-6, depth=0.5e-6)
    assert abs(math.log(plain.D / true["D"])) > abs(math.log(got.D / true["D"]))  # the relaxation read as drainage


def test_an_indentation_fit_with_a_depth_column_drives_the_simulations_by_the_measured_depth(tmp_path):
    """With a depth column the approach is measured and (bead_path 'auto') the simulations follow it as a trace; c
    comes back from the recording simulated with the ideal approach (τ's fixed at the truth, only c free)."""
    synthetic(tmp_path / "r.csv", depth_column=True)  # at h_bead 0.05; fitted at 0.1
    r = fit(tmp_path / "r.csv", experiment="indentation", indenter="flat", indenter_radius="5 um", free=("scale",),
            fixed={**TRUTH, "h_bead": 0.1})
    assert r.scene.loading == "trace" and r.recording.depth == pytest.approx(0.5e-6, rel=1e-3)
    assert r.dimensional["c"] == pytest.approx(C, rel=0.01)
