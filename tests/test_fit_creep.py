"""The creep fit (issue 37 item 4): a creep recording (displacement under a held force) read with units, bad input
refused naming the field, the lumped creep models against their closed forms, and the poroviscoelastic model
recovered from a record simulated on a finer mesh and finer steps than the fit uses."""
import math

import numpy as np
import pytest

from ngcyto import Scene
from ngcyto.experiments import EXPERIMENTS
from ngcyto.creep_recording import creep_recording_from_si, read_creep_recording, write_creep_recording
from ngcyto.fitting import FitError
from ngcyto.fitting.creep import CreepObjective, _lumped_alternatives, fit_creep, hold_growth

A = 1e-6  # bead diameter (m)
SMALL = dict(domain_size=10.0, h_far=2.5, h_over_r=1e-6)  # a small planar disc (as tests/test_creep.py)


def _record(t_end=4.0, rate=500.0, t0=0.2, ramp=0.02, force=1e-12, x=None):
    t = np.arange(0.0, t_end + 1e-12, 1.0 / rate)
    x = np.zeros_like(t) if x is None else x(t)
    return creep_recording_from_si(t, x, diameter=A, force=force, force_ramp=ramp, force_start=t0)


def test_a_creep_recording_reads_with_its_units(tmp_path):
    t = np.linspace(0.0, 2.0, 201)
    x = 20e-9 * (1 - np.exp(-np.clip(t - 0.5, 0, None)))
    f = np.where(t > 0.55, 3e-12, 0.0) + 1e-14 * np.cos(40 * t)
    path = write_creep_recording(tmp_path / "creep.csv", t, x, f)
    rec = read_creep_recording(path, radius="0.5 um", force_ramp=0.05, force_start=0.5)
    assert rec.diameter == pytest.approx(1e-6) and rec.force == pytest.approx(3e-12, rel=1e-2)  # the hold's median
    assert np.allclose(rec.displacement, x, atol=1e-17) and rec.time_scale == pytest.approx(1.5)
    # a file in ms and um, the force given: numbers for the protocol are in the file's time unit
    (tmp_path / "ms.txt").write_text("time [ms]\tposition [um]\n" +
                                     "\n".join(f"{a * 1e3:.6f}\t{b * 1e6:.9f}" for a, b in zip(t, x)))
    rec2 = read_creep_recording(tmp_path / "ms.txt", diameter="1 um", force="3 pN", force_ramp=50, force_start=500)
    assert (rec2.force_ramp, rec2.force_start, rec2.force) == pytest.approx((0.05, 0.5, 3e-12))
    assert np.allclose(rec2.displacement, x, atol=1e-15)
    assert rec2.nondimensional_force(100.0) == pytest.approx(3e-12 / (math.pi * 1e-12 * 100.0))


@pytest.mark.parametrize("text, options, match", [
    ("time [s],force [pN]\n" + "\n".join(f"{i},1" for i in range(30)), {}, "no 'displacement' column"),
    ("time [s],displacement [nm]\n" + "\n".join(f"{i},1" for i in range(30)), {}, "the held force is unknown"),
    ("time [s],displacement [nm]\n" + "\n".join(f"{i},1" for i in range(30)), dict(force="2 pN", force_ramp=40),
     "force_ramp=40 s: the force would still be rising"),
    ("time [s],displacement [nm]\n" + "\n".join(f"{i},1" for i in range(30)), dict(force="2 um"),
     "force .*expected a quantity of dimension \\[force\\]"),
    ("time [s],displacement [nm]\n" + "\n".join(f"{i},1" for i in range(30)), dict(force="2 pN", force_start=40),
     "force_start=40 s: outside the record"),
    ("time [s],displacement [nm]\n" + "\n".join(f"{i},1" for i in range(5)), dict(force="2 pN"), "at least 20"),
])
def test_a_bad_creep_recording_is_refused_naming_what(tmp_path, text, options, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        read_creep_recording(path, diameter="1 um", **options)


@pytest.mark.parametrize("options, match", [
    (dict(free=("tau_ve", "theta_ve")), r"free=\['tau_ve', 'theta_ve'\]: each of"),
    (dict(free=("tau_ve",)), "scale is not free: give the stiffness"),
    (dict(stiffness="100 Pa"), "stiffness is given and scale is free"),
    (dict(noise="white"), "noise='white'"),
    (dict(confidence=1.5), "confidence=1.5"),
    (dict(hold_steps=2), "hold_steps=2"),
    (dict(geometry="planar", base=Scene(geometry="axisymmetric")), "contradicts the base scene's geometry"),
    (dict(geometry="planar", geometry_factor=-1.0), "geometry_factor=-1.0"),
    (dict(fixed={"creep_force": 0.2}), r"\['creep_force'\] are free or set from the recording"),
    (dict(base=Scene(bead_force="paper")), "cannot run on the base scene: bead_force='paper'"),
])
def test_bad_fit_requests_are_refused_before_any_simulation(options, match):
    rec = _record(x=lambda t: 20e-9 * np.clip(t - 0.2, 0, 1))
    with pytest.raises(FitError, match=match):
        fit_creep(rec, **options)


def test_a_record_past_the_models_travel_or_without_motion_is_refused():
    with pytest.raises(FitError, match=r"creeps 2 bead diameters: past the model's range \(1 a\)"):
        fit_creep(_record(x=lambda t: 2e-6 * (t > 0.2)), geometry="planar")
    with pytest.raises(FitError, match="does not change under the force"):
        fit_creep(_record(), geometry="planar")


def test_hold_steps_grow_geometrically_onto_the_hold():
    g = hold_growth(1e-3, 1.0, 60)
    assert g > 1 and 1e-3 * (g ** 60 - 1) / (g - 1) == pytest.approx(1.0, rel=1e-9)
    assert hold_growth(0.1, 1.0, 60) == 1.0  # uniform steps already cover it
    obj = CreepObjective(_record(), Scene(**SMALL), ["tau_ve"], "fast", 1.0, 8, 60, 10, False)
    scene = obj.scene(np.array([0.0]), 100.0)
    times, n_load = EXPERIMENTS["bead-pull"].time_grid(scene)
    assert n_load == 8 and times[-1] == pytest.approx(1.0) and len(times) == 8 + 60 + 1
    assert times[n_load] == pytest.approx(0.02 / 3.8)


def test_the_lumped_creep_models_match_their_closed_forms():
    """Boltzmann superposition of a compliance over the force ramp (ngcyto.lumped's bases with J for G): a standard
    linear solid's creep x = F/t_r ∫ J and a power-law creep J = K u^β are fitted back to rounding."""
    F, t_r, t0, tau = 2e-12, 0.05, 0.2, 0.4
    j0, j1 = 1e4, -6e3  # m/N: J = j0 + j1 e^(−u/τ), rising from j0 + j1 to j0

    def sls(t):
        u = t - t0
        ub, ua = np.clip(u, 0, None), np.clip(u - t_r, 0, None)
        return 3e-9 + F / t_r * (j0 * (ub - ua) + j1 * tau * (np.exp(-ua / tau) - np.exp(-ub / tau)))

    rec = _record(x=sls, force=F, ramp=t_r, t0=t0)
    alts = _lumped_alternatives(rec, rec.displacement)
    assert np.max(np.abs(alts["standard linear solid"]["residuals"])) < 1e-6 * np.ptp(rec.displacement)
    assert alts["standard linear solid"]["parameters"]["tau"] == pytest.approx(tau, rel=1e-4)
    beta, K = 0.3, 1e4

    def power(t):
        ub, ua = np.clip(t - t0, 0, None), np.clip(t - t0 - t_r, 0, None)
        return F / t_r * K * (ub ** (1 + beta) - ua ** (1 + beta)) / (1 + beta)

    rec = _record(x=power, force=F, ramp=t_r, t0=t0)
    alts = _lumped_alternatives(rec, rec.displacement)
    assert alts["power law"]["parameters"]["beta"] == pytest.approx(beta, abs=1e-4)
    assert np.max(np.abs(alts["power law"]["residuals"])) < 1e-5 * np.ptp(rec.displacement)


def _synthetic(seed: int, noise: float, t_ve=1.0, c=100.0, k=5e-15, force=1e-12):
    """A planar creep record simulated on a finer mesh (h_bead 0.1 against the fit's 0.2) with finer steps (16 over
    the ramp and 200 over the hold against 8 and 60), sampled at 500 Hz with Gaussian noise and an offset."""
    rec0 = _record(force=force)
    T = rec0.time_scale
    obj = CreepObjective(rec0, Scene(h_bead=0.1, **SMALL), ["tau_ve", "tau_pe"], "fast", 1.0, 16, 200, 1, False)
    m = obj.curve(np.log10([t_ve / T, A * A / (T * c * k)]), c)
    rng = np.random.default_rng(seed)
    x = A * m + 5e-9 + noise * rng.standard_normal(m.size)
    return creep_recording_from_si(rec0.time, x, diameter=A, force=force, force_ramp=rec0.force_ramp,
                                   force_start=rec0.force_start)


@pytest.mark.slow
def test_the_creep_fit_recovers_a_finer_meshs_material():
    """t_ve, k and c of the truth (1 s, 5e-15 m²/(Pa s), 100 Pa) from a record with 0.5 nm noise on a 56 nm creep,
    fitted on h_bead 0.2 against the truth's 0.1: within the coarse mesh's bias — measured t_ve +2.1 %, k −6.8 %,
    c −3.2 % (8 + 60 steps), outside the Wald intervals: 2001 samples at this noise resolve the h 0.2 curve's misfit
    to the h 0.1 one (7.5e-4 of the rise rms; the fit's RSS is 26 σ̂² below the RSS at the truth), and the fit
    spends it on the three parameters (docs/user-guide.md "Fitting a creep recording").  The model is judged
    adequate and the lumped models worse by AIC (they miss the poroelastic part)."""
    rec = _synthetic(seed=3, noise=0.5e-9)
    r = fit_creep(rec, base=Scene(h_bead=0.2, **SMALL), ramp_steps=8, hold_steps=60)
    d = r.dimensional
    assert d["t_ve"] == pytest.approx(1.0, rel=0.03), r.table()
    assert d["c"] == pytest.approx(100.0, rel=0.05), r.table()
    assert d["k"] == pytest.approx(5e-15, rel=0.10), r.table()
    assert r.model_adequate, r.table()
    assert all(alt["delta_aic"] > 10 for alt in r.alternatives.values()), r.table()
    assert r.estimates["offset"] == pytest.approx(5e-9, abs=0.5e-9)


def test_fit_creep_from_the_command_line(tmp_path, capsys):
    """``ngcyto fit-creep`` on a CSV: the stiffness alone free (the timescales fixed), the report printed, the files
    written; a forgotten bead size or a malformed --fix is a one-line error."""
    from ngcyto.cli import main

    F, G_c = 1e-12, 50.0
    noise = np.random.default_rng(0).standard_normal(2001) * 0.2e-9
    rec = _record(x=lambda t: 4e-9 + F / (3 * math.pi * A * G_c) * np.clip((t - 0.2) / 0.02, 0, 1) + noise, force=F)
    path = write_creep_recording(tmp_path / "creep.csv", rec.time, rec.displacement)
    assert main(["fit-creep", str(path), "--force", "1pN", "--force-ramp", "0.02", "--force-start", "0.2"]) == 2
    assert "needs the bead size" in capsys.readouterr().err
    assert main(["fit-creep", str(path), "--diameter", "1um", "--force", "1pN", "--fix", "h_bead"]) == 2
    assert "--fix 'h_bead': expected NAME=VALUE" in capsys.readouterr().err
    out = tmp_path / "out"
    code = main(["fit-creep", str(path), "--diameter", "1um", "--force", "1pN", "--force-ramp", "0.02",
                 "--force-start", "0.2", "--free", "scale", "--fix", "tau_ve=inf", "--fix", "tau_pe=inf",
                 "--geometry", "planar", "--fix", "h_bead=0.25", "--fix", "domain_size=10", "--fix", "h_far=2.5",
                 "--quiet", "--out", str(out)])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "c    :" in printed and "model describes the data" in printed
    for name in ("creep-fit.json", "creep-fit.csv", "creep-fit.png", "scene.toml"):
        assert (out / name).exists()
    import json

    saved = json.loads((out / "creep-fit.json").read_text())
    assert saved["dimensional"]["c"] > 0 and saved["free"] == ["scale"]
