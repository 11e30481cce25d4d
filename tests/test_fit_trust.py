"""A fit that is right or says why not, on recordings made as labs make them (issue 39).

The truth is ngcyto's 3D bead (τ_ve = τ_pe = 1: t_ve 1 s, k 1e-14 m⁴/(N s), c 100 Pa, a 1 µm bead at 1 µm/s over
100 nm, a 2 s hold) simulated on a finer mesh (h_bead 0.05) than the shipped axisymmetric surrogate and the fit's own
simulations use (0.1), then sampled as an instrument does: from t = 0 or with a baseline, dense, noisy, in
different units.  Recordings the model cannot describe (a power law, a double exponential relaxing to zero, a
pure dashpot) must come back ``model_adequate = False``.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from ngcyto import Scene, simulate
from ngcyto import fit as ngcyto_fit
from ngcyto.cli import main
from ngcyto.fitting import FitError
from ngcyto.fitting.guardrails import (adequacy, detect_ramp, information_criteria, ljung_box, protocol_mismatch,
                                       whitened)
from ngcyto.lumped import power_law_basis
from ngcyto.recording import Recording, force_scale, read_recording

D, V, C = 1e-6, 1e-6, 100.0  # a/V = 1 s, so t* = t in seconds
TRUTH = dict(tau_ve=1.0, tau_pe=1.0)


def fit(*args, **kwargs):
    kwargs.setdefault("compare_geometries", False)
    kwargs.setdefault("compile", "fast")
    return ngcyto_fit(*args, **kwargs)


@pytest.fixture(scope="module")
def truth_curve():
    """(t*, F*) of the truth on the finer mesh."""
    r = simulate(Scene(geometry="axisymmetric", h_bead=0.05, hold_time=2.0, output_times=(), **TRUTH),
                 compile="fast")
    return np.asarray(r.time), np.asarray(r.force)


def lab(curve, *, rate=1000.0, lead=0.0, noise=0.02, seed=0, hold=2.0, scale=1.0) -> tuple[np.ndarray, np.ndarray]:
    """Samples in s and N at ``rate`` Hz from t = 0, the ramp starting at ``lead`` s (zero force before it),
    Gaussian noise of ``noise`` × the peak; ``scale`` multiplies the force (a unit mistake)."""
    t_model, F_model = curve
    t = np.arange(0.0, lead + 0.1 + hold + 1e-12, 1.0 / rate)
    s = t - lead
    F = np.where(s > 0, PchipInterpolator(t_model, F_model)(np.clip(s, 0, t_model[-1])), 0.0) * force_scale(D, C)
    F = F + np.random.default_rng(seed).normal(0, noise * F.max(), t.size)
    return t, F * scale


def recording(t, F, ramp_start=0.0) -> Recording:
    return Recording(time=t, force=F, diameter=D, speed=V, distance=0.1 * D, ramp_start=ramp_start, source="lab")


def covers(res, name, truth):
    iv = res.intervals[name]
    lo = -math.inf if iv["low"] is None else iv["low"]
    hi = math.inf if iv["high"] is None else iv["high"]
    return lo <= truth <= hi


# ---------------------------------------------------------------------------- detection (no simulation)
@pytest.mark.parametrize("kw", [dict(), dict(rate=200.0), dict(noise=0.0), dict(lead=0.2), dict(lead=0.5, rate=200.0)])
def test_the_ramp_is_read_from_the_force(truth_curve, kw):
    t, F = lab(truth_curve, **kw)
    det = detect_ramp(t, F)
    lead = kw.get("lead", 0.0)
    assert det.sign == 1
    assert abs(det.onset - lead) < 0.01  # a tenth of the 0.1 s ramp
    assert lead + 0.08 < det.peak_time < lead + 0.12
    if lead == 0.0:  # no sample precedes the ramp: no baseline, none taken from the ramp
        assert det.baseline is None
    else:
        assert det.baseline_samples > 20 and abs(det.baseline) < 0.01 * det.rise
    assert protocol_mismatch(recording(t, F, lead), det) is None


def test_a_flip_needs_evidence(truth_curve):
    t, F = lab(truth_curve)
    assert detect_ramp(t, -F).sign == -1
    flat = np.random.default_rng(3).normal(0, 1e-13, t.size)
    assert detect_ramp(t, flat).sign == 0  # noise alone says nothing about the sign


def test_a_wrong_protocol_is_named(truth_curve):
    t, F = lab(truth_curve, lead=0.5)
    note = protocol_mismatch(recording(t, F), detect_ramp(t, F))
    assert re.search(r"starts to rise at t = 0\.(49|50)", note) and "--ramp-start auto" in note
    t, F = lab(truth_curve)
    slow = Recording(time=t, force=F, diameter=D, speed=V / 10, distance=0.1 * D)  # ramp said to last 1 s
    assert "--speed and --distance" in protocol_mismatch(slow, detect_ramp(t, F))
    fast = Recording(time=t, force=F, diameter=D, speed=V * 10, distance=0.1 * D)  # ramp said to last 0.01 s
    assert "keeps rising" in protocol_mismatch(fast, detect_ramp(t, F))


def test_a_forgotten_ramp_start_fails_before_any_simulation(truth_curve, monkeypatch):
    """The mismatch error comes in seconds: no surrogate is looked up and no simulation runs (both counted)."""
    import ngcyto.fitting.api as api
    import ngcyto.fitting.objective as objective

    calls = {"surrogate": 0, "simulate": 0}
    real_surrogate, real_simulate = api._surrogate_and_base, objective.simulate_force

    def count(kind, f):
        def wrapped(*a, **k):
            calls[kind] += 1
            return f(*a, **k)
        return wrapped

    monkeypatch.setattr(api, "_surrogate_and_base", count("surrogate", real_surrogate))
    monkeypatch.setattr(objective, "simulate_force", count("simulate", real_simulate))
    t, F = lab(truth_curve, lead=0.5)
    with pytest.raises(FitError, match=r"starts to rise at t = 0\.(49|50).*--ramp-start"):
        fit(recording(t, F))
    assert calls == {"surrogate": 0, "simulate": 0}


def test_decimal_commas_and_bad_cells_name_row_and_column(tmp_path):
    p = tmp_path / "comma.csv"
    p.write_text("time [s],force [pN]\n0,0,0,1\n0,1,2,5\n")
    with pytest.raises(ValueError, match=r"line 2: 4 values .* decimal commas"):
        read_recording(p, diameter="1 um", speed="1 um/s", distance="100 nm")
    p.write_text("# exported\ntime [s],force [pN]\n0,0.1\n0.1,n/a\n")
    with pytest.raises(ValueError, match=r"line 4, column 2 \('force \[pN\]'\): 'n/a' is not a number"):
        read_recording(p, diameter="1 um", speed="1 um/s", distance="100 nm")


# ---------------------------------------------------------------------------- adequacy statistics
def test_ljung_box_and_whitening_are_calibrated():
    """White noise passes (p-values uniform: 1 % below 0.01 over 400 draws, within binomial spread); AR(1) noise
    fails raw and passes once whitened with its coefficient; a smooth misfit under white noise fails."""
    rng = np.random.default_rng(0)
    p = np.array([ljung_box(rng.normal(size=500))[0] for _ in range(400)])
    assert 0.0 <= np.mean(p < 0.01) <= 0.03
    e = rng.normal(size=2000)
    ar = np.zeros(2000)
    for i in range(1, 2000):
        ar[i] = 0.9 * ar[i - 1] + e[i]
    assert ljung_box(ar)[0] < 1e-10 and ljung_box(whitened(ar, 0.9))[0] > 1e-3
    smooth = 0.3 * np.sin(np.linspace(0, 3 * np.pi, 2000))
    assert ljung_box(rng.normal(size=2000) + smooth)[0] < 1e-6


def test_aic_is_the_gaussian_likelihood():
    """The independent-noise AIC is n ln(2π RSS/n) + n + 2(k + 1); with AR(1) it is the exact likelihood of the
    whitened residuals, which prefers the true ρ."""
    r = np.random.default_rng(1).normal(0, 0.5, 300)
    n = r.size
    assert information_criteria(r, 3)["aic"] == pytest.approx(n * math.log(2 * math.pi * float(r @ r) / n) + n + 8)
    e = np.random.default_rng(2).normal(size=3000)
    ar = np.zeros(3000)
    for i in range(1, 3000):
        ar[i] = 0.7 * ar[i - 1] + e[i]
    aics = {rho: information_criteria(ar, 1, rho)["aic"] for rho in (0.0, 0.5, 0.7, 0.9)}
    assert min(aics, key=aics.get) == 0.7
    verdict = adequacy(e, 0.0, 2, {"other": (0.5 * e, 2)})
    assert not verdict["adequate"] and verdict["best_alternative"] == "other" and "does not describe" in \
        verdict["reasons"][0]


# ---------------------------------------------------------------------------- fits
@pytest.mark.slow
def test_a_dense_recording_from_t0_fits_with_the_truth_inside(truth_curve):
    """The recording the README describes: from t = 0 (no baseline), 1 kHz, 2 % noise — it failed before
    ("the fitted stiffness is not positive").  Now every truth is inside its interval and the model is adequate."""
    t, F = lab(truth_curve, rate=1000.0, seed=11)
    res = fit(recording(t, F), confidence=SINGLE_DRAW)
    print(res.table())
    assert res.model_adequate, res.adequacy
    assert not any("sign flipped" in w for w in res.warnings)
    assert covers(res, "tau_ve", 1.0) and covers(res, "tau_pe", 1.0)
    assert covers(res, "scale", force_scale(D, C))
    assert res.regime_probability  # assessed for an adequate model


#: single-draw recovery checks use the 99.9 % intervals: a 95 % interval misses in one draw in twenty (about one in
#: seven for three parameters), which a test of one draw must not call a failure; the 95 % coverage is measured over
#: 40 draws by studies/bench_fit_lab.py (docs/user-guide.md, "Model adequacy")
SINGLE_DRAW = 0.999


@pytest.mark.slow
@pytest.mark.parametrize("kw", [dict(rate=200.0, noise=0.01, seed=0), dict(rate=1000.0, lead=0.2, seed=5),
                                dict(rate=1000.0, lead=0.5, seed=6, auto=True)])
def test_lab_recordings_fit_with_the_truth_inside(truth_curve, kw):
    """At 200 Hz with 1 % noise, with a 0.2 s baseline, and with the ramp at 0.5 s found by ramp_start='auto'."""
    kw = dict(kw)
    auto = kw.pop("auto", False)
    t, F = lab(truth_curve, **kw)
    lead = kw.get("lead", 0.0)
    res = fit(recording(t, F), ramp_start="auto", confidence=SINGLE_DRAW) if auto else \
        fit(recording(t, F, lead), confidence=SINGLE_DRAW)
    print(res.table())
    if auto:
        assert any("detected from the force" in w for w in res.warnings)
        assert abs(res.recording.ramp_start - lead) < 0.01
    assert res.model_adequate, res.adequacy
    assert covers(res, "tau_ve", 1.0) and covers(res, "tau_pe", 1.0) and covers(res, "scale", force_scale(D, C))


def _nonmodel(kind: str, seed: int = 1) -> Recording:
    """Relaxations the model cannot make, as in issue 39: 15 pN peak, 0.1 s ramp, 2 s hold, 2 % noise, 1 kHz."""
    t = np.arange(0.0, 2.1 + 1e-12, 1e-3)
    if kind == "power-law":  # F ∝ (t/0.1)^-0.3 in the hold: the ramp convolved with G ∝ u^-0.3
        F = power_law_basis(t, 1.0, 0.1, 0.3)[:, 0]
    elif kind == "double-exponential":  # relaxes to zero with two times (no network left to hold a force)
        G = lambda u: 0.6 * np.exp(-u / 0.05) + 0.4 * np.exp(-u / 0.8)  # noqa: E731
        u = np.linspace(0, 2.1, 4201)
        Gi = np.concatenate([[0], np.cumsum(0.5 * (G(u[1:]) + G(u[:-1])) * np.diff(u))])
        I = lambda x: np.interp(x, u, Gi)  # noqa: E731
        F = I(np.clip(t, 0, None)) - I(np.clip(t - 0.1, 0, None))
    else:  # a pure dashpot: η V during the ramp, nothing in the hold
        F = ((t > 0) & (t <= 0.1)).astype(float)
    F = F / F.max() * 15e-12
    F = F + np.random.default_rng(seed).normal(0, 0.02 * 15e-12, t.size)
    return Recording(time=t, force=F, diameter=D, speed=V, distance=0.1 * D, source=kind)


@pytest.mark.parametrize("kind", ["power-law", "double-exponential", "viscous"])
def test_a_recording_the_model_cannot_describe_says_so(kind):
    """Surrogate only here (seconds); the power law with direct simulations is the slow test below."""
    res = fit(_nonmodel(kind), local=False)
    assert res.model_adequate is False, res.adequacy
    assert any("does not describe" in w for w in res.warnings)
    assert res.regime_probability == {}  # no "100 %" for a misfit
    assert res.table().startswith("MODEL INADEQUATE")


@pytest.mark.slow
def test_power_law_recording_with_direct_simulations_is_not_a_confident_single_time():
    """The issue's case: before, exit 0 with τ_ve 2.51 [2.14, 2.93], "regime: V (probability 100 %)", no warning."""
    res = fit(_nonmodel("power-law"))
    print(res.table())
    assert res.model_adequate is False and res.adequacy["best_alternative"] == "power-law"
    assert res.regime_probability == {}


def test_force_in_newtons_labelled_piconewtons_is_flagged(truth_curve):
    t, F = lab(truth_curve, rate=200.0, seed=2, scale=1e-12)  # N written into a pN column: 1e-12 too small
    res = fit(recording(t, F), local=False, lumped=False)
    assert any("implausible magnitude" in w and "in N labelled pN" in w for w in res.warnings)


def test_cli_prints_adequacy_first_and_exits_0_for_a_misfit(tmp_path, capsys):
    rec = _nonmodel("power-law")
    p = tmp_path / "pl.csv"
    np.savetxt(p, np.column_stack([rec.time, rec.force * 1e12]), delimiter=",", header="time [s],force [pN]",
               comments="")
    code = main(["fit", str(p), "--diameter", "1um", "--speed", "1um/s", "--distance", "100nm", "--no-local",
                 "--no-geometry-comparison", "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert code == 0 and out.lstrip().startswith("MODEL INADEQUATE"), out[:300]
    import json

    saved = json.loads((tmp_path / "out" / "fit.json").read_text())
    assert saved["model_adequate"] is False
    rows = {r["model"]: r for r in saved["model_comparison"]}
    assert rows["poroviscoelastic"]["delta_aic"] == 0.0
    assert {lf["model"]: lf["aic"] for lf in saved["lumped"]} == {k: rows[k]["aic"] for k in rows if k != "poroviscoelastic"}


def test_a_missing_compiler_falls_back_to_the_fast_compile(tmp_path):
    """compile='real' with no ngscxx on PATH (a virtual environment's python run without activating it): one
    warning, the same numbers as the fast compile, no failure."""
    import os
    import subprocess
    import sys

    code = ("import warnings, ngcyto\n"
            "from ngcyto import Scene, simulate\n"
            "s = Scene(domain_size=20.0, h_bead=0.25, h_far=5.0, hold_time=0.05, output_times=(), dt=0.02)\n"
            "with warnings.catch_warnings(record=True) as w:\n"
            "    warnings.simplefilter('always')\n"
            "    a = simulate(s, compile='real').apparent_modulus\n"
            "b = simulate(s, compile='fast').apparent_modulus\n"
            "msgs = [str(x.message) for x in w if 'C++ build failed' in str(x.message)]\n"
            "print(len(msgs), abs(a - b) / abs(b))\n")
    env = dict(os.environ, PATH="/usr/bin:/bin", NGCYTO_CACHE=str(tmp_path))
    env.pop("VIRTUAL_ENV", None)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    n, diff = out.stdout.split()
    assert int(n) == 1 and float(diff) < 1e-12


def test_a_surrogate_build_is_announced_with_its_size_and_cost(tmp_path, monkeypatch, capsys):
    """Before the first of its simulations: why the shipped one does not serve, how many simulations, how long."""
    import ngcyto.sweeps as sweeps
    from ngcyto.surrogate import default_surrogate, surrogate_for

    class Stop(Exception):
        pass

    def no_sweep(*a, **k):
        raise Stop

    monkeypatch.setenv("NGCYTO_CACHE", str(tmp_path))
    monkeypatch.setattr(sweeps, "sweep", no_sweep)
    base = default_surrogate("axisymmetric").base.replace(hold_time=5.0)  # longer than the shipped one holds
    with pytest.raises(Stop):
        surrogate_for(base, n=12, workers=2, progress=False)
    err = capsys.readouterr().err
    assert "holds up to 2" in err and "144 simulations on 2 worker(s)" in err and "expected about" in err


@pytest.mark.slow
def test_a_planar_recording_from_t0_fits_with_the_truth_inside():
    """The same lab recording of the paper's planar model (simulated at h_bead 0.025, finer than the planar
    surrogate's 0.05), fitted with --geometry planar: the truth inside every interval (c up to g = 1 by
    construction of the force scale)."""
    from ngcyto.surrogate import default_surrogate

    base = default_surrogate("planar").base
    r = simulate(base.replace(h_bead=0.025, hold_time=2.0, output_times=(), **TRUTH), compile="fast")
    t, F = lab((np.asarray(r.time), np.asarray(r.force)), rate=1000.0, seed=13)
    res = fit(recording(t, F), geometry="planar", confidence=SINGLE_DRAW)
    print(res.table())
    assert res.model_adequate, res.adequacy
    assert covers(res, "tau_ve", 1.0) and covers(res, "tau_pe", 1.0) and covers(res, "scale", force_scale(D, C))


def test_the_same_recording_in_other_units_reads_the_same(truth_curve, tmp_path):
    """s/pN, ms/N and (with a displacement column) nm and µm: the same SI recording, the same detected ramp."""
    t, F = lab(truth_curve, rate=500.0, seed=4)
    x = np.clip(t, 0, 0.1) * 1e-6  # the bead path (m): the ramp at 1 µm/s for 0.1 s, then the hold
    files = {"s-pN": ("time [s],force [pN]", np.column_stack([t, F * 1e12])),
             "ms-N": ("time [ms],force [N]", np.column_stack([t * 1e3, F])),
             "nm": ("time [s],force [pN],displacement [nm]", np.column_stack([t, F * 1e12, x * 1e9])),
             "um": ("time [s],force [pN],displacement [um]", np.column_stack([t, F * 1e12, x * 1e6]))}
    recs = {}
    for name, (header, data) in files.items():
        p = tmp_path / f"{name}.csv"
        np.savetxt(p, data, delimiter=",", header=header, comments="", fmt="%.12g")
        kw = dict(speed="1 um/s", distance="100 nm") if "displacement" not in header else {}
        recs[name] = read_recording(p, diameter="1 um", **kw)
    for name, rec in recs.items():
        np.testing.assert_allclose(rec.time, t, rtol=1e-10, atol=1e-15)
        np.testing.assert_allclose(rec.force, F, rtol=1e-10, atol=1e-25)
        assert rec.speed == pytest.approx(V, rel=1e-6) and rec.distance == pytest.approx(0.1 * D, rel=1e-6), name
        assert abs(rec.ramp_start) < 2e-3, name
        assert protocol_mismatch(rec, detect_ramp(rec.time, rec.force)) is None, name
