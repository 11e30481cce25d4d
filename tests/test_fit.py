"""Fitting a force-relaxation recording (issue 7): input validation and units, lumped models,
surrogates, and recovery of known parameters from synthetic recordings (coarse settings)."""
import json
import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from ngcyto import Scene, simulate
from ngcyto import fit as ngcyto_fit
from ngcyto.cli import main
from ngcyto.fitting import FitError
from ngcyto.lumped import MODELS, fit_lumped, sls_basis
from ngcyto.scene import LEGACY_DEFAULTS
from ngcyto.recording import (Recording, dimensional_parameters, force_scale, nondimensional_parameters,
                              read_recording, write_recording)
from ngcyto.surrogate import Surrogate
from ngcyto.sweeps import Axis, Sweep, sweep

# coarse points (~0.5 s each) with a hold of 1.0 (ten ramp durations)
TINY = dict(LEGACY_DEFAULTS, domain_size=20.0, h_bead=0.25, h_far=5.0, hold_time=1.0, dt=0.02, hold_dt_growth=1.3,
            viscoelastic_weight="exact-linear", output_times=())
def fit(*args, **kwargs):
    """``ngcyto.fit`` without the other geometry's comparison unless asked for: it is tested once (the SI-truth
    recovery of the spherical bead), and skipping it elsewhere keeps the suite a minute shorter."""
    kwargs.setdefault("compare_geometries", False)
    kwargs.setdefault("compile", "fast")  # a C++ build per form set would cost minutes on a fresh CI machine
    return ngcyto_fit(*args, **kwargs)


D, V, C = 1e-6, 1e-6, 100.0  # bead diameter a (m; the model's unit of length), speed (m/s), stiffness (Pa): a/V = 1 s


def tiny_surrogate_of(base: Scene, root) -> Surrogate:
    """A 5 × 5 surrogate over τ_ve, τ_pe ∈ [1e-2, 1e2] of ``base`` (swept into ``root``, packed, reloaded)."""
    definition = Sweep(base=base, axes=(Axis.parse("tau_ve", {"log": [1e-2, 1e2], "n": 5}),
                                        Axis.parse("tau_pe", {"log": [1e-2, 1e2], "n": 5})), compile="fast")
    sweep(definition, root / "store", workers=2, progress=False)
    Surrogate.from_sweep(root / "store").save(root / "tiny.nc")
    return Surrogate.load(root / "tiny.nc")


@pytest.fixture(scope="module")
def tiny_surrogate(tmp_path_factory):
    return tiny_surrogate_of(Scene(**TINY), tmp_path_factory.mktemp("surrogate"))


#: the truth of a synthetic recording is simulated on meshes this much finer than the scene the fit uses
#: (h_bead and h_far both): a fit is never tested on its own discretization
TRUTH_REFINEMENT = 2.0


def refined(scene: Scene, refinement: float = TRUTH_REFINEMENT) -> Scene:
    """``scene`` on meshes ``refinement`` times finer (h_bead and h_far)."""
    return scene.replace(h_bead=scene.h_bead / refinement, h_far=scene.h_far / refinement)


def synthetic(scene: Scene, noise: float = 0.02, seed: int = 0, offset: float = 2e-12, n: int = 200,
              refinement: float = TRUTH_REFINEMENT) -> Recording:
    """A recording of ``scene`` (a = 1 µm, V = 1 µm/s, c = 100 Pa), simulated on meshes ``refinement`` times
    finer than the scene's, with Gaussian noise of ``noise`` × peak force and a force offset.  ``refinement=1``
    only where a test says why (the scene is already finer than the fit's, or the test is of the machinery on the
    fit's own discretization)."""
    r = simulate(refined(scene, refinement))
    t = np.linspace(-0.05, scene.displacement + scene.hold_time, n)  # a/V = 1 s, so t* = t
    F = np.where(t > 0, PchipInterpolator(r.time, r.force)(np.clip(t, 0, r.time[-1])), 0.0) * force_scale(D, C)
    y = F + np.random.default_rng(seed).normal(0, noise * F.max(), t.size) + offset
    return Recording(time=t, force=y, diameter=D, speed=V, distance=scene.displacement * D, force_unit="pN",
                     source="synthetic")


def within(iv, truth):
    lo = iv["low"] if iv["low"] is not None else -math.inf
    hi = iv["high"] if iv["high"] is not None else math.inf
    return lo <= truth <= hi


# ---------------------------------------------------------------------------- input
def _csv(tmp_path, header, rows):
    p = tmp_path / "rec.csv"
    p.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return p


def _ramp_rows(n=60, t_end=1.2):
    t = np.linspace(0, t_end, n)
    return [(ti, 10 * min(ti, 0.1) * math.exp(-max(ti - 0.1, 0))) for ti in t]


@pytest.mark.parametrize("size", [dict(diameter="1 um"), dict(radius="0.5 um")])
def test_units_and_nondimensional_groups(tmp_path, size):
    rows = [(1e3 * t, 1e-3 * f) for t, f in _ramp_rows()]  # ms and nN
    rec = read_recording(_csv(tmp_path, "time (ms), force [nN]", rows), speed="1 um/s", distance="100 nm", **size)
    assert rec.diameter == pytest.approx(1e-6) and rec.radius == pytest.approx(0.5e-6)
    assert rec.time[-1] == pytest.approx(1.2)
    assert rec.force.max() == pytest.approx(1e-12, rel=1e-6)  # 1 pN
    assert rec.nondimensional_displacement == pytest.approx(0.1)  # 100 nm on a 1 µm bead diameter
    assert rec.nondimensional_time[-1] == pytest.approx(1.2 * V / D)
    assert rec.nondimensional_hold == pytest.approx(1.1)
    d = dimensional_parameters(diameter=D, speed=V, stiffness=C, tau_ve=0.3, tau_pe=2.0, tau_vis=1e-6)
    assert d["t_ve"] == pytest.approx(0.3 * D / V)
    assert d["k"] == pytest.approx(V * D / (C * 2.0))
    assert dimensional_parameters(radius=D / 2, speed=V, stiffness=C, tau_ve=0.3, tau_pe=2.0, tau_vis=1e-6) \
        == pytest.approx(d)
    back = nondimensional_parameters(diameter=D, speed=V, stiffness=C, t_ve=d["t_ve"], k=d["k"], mu=d["mu"])
    assert back == pytest.approx(dict(tau_ve=0.3, tau_pe=2.0, tau_vis=1e-6))


@pytest.mark.parametrize("size,match", [({}, "neither"), (dict(diameter="1um", radius="0.5um"), "both"),
                                        (dict(diameter="1 s"), "dimension"), (dict(radius=-1e-6), "positive")])
def test_bead_size_is_exactly_one_of_diameter_and_radius(tmp_path, size, match):
    p = _csv(tmp_path, "time [s], force [pN]", _ramp_rows())
    with pytest.raises(ValueError, match=match):
        read_recording(p, speed="1um/s", distance="100nm", **size)


def test_recording_and_geometry_agree_on_the_bead():
    """The bead the mesh carries, measured in metres through the recording's length scale, is the bead
    the recording names (its perimeter π a in the planar cross-section)."""
    import ngsolve as ngs

    from geometry import BEAD, BEAD_DIAMETER, bead_domain

    mesh = bead_domain(10.0, 0.05, 2.0, symmetric=False, order=2)
    perimeter = ngs.Integrate(1.0, mesh, ngs.BND, definedon=mesh.Boundaries(BEAD))
    assert perimeter == pytest.approx(math.pi * BEAD_DIAMETER, rel=1e-5)
    rec = Recording(time=np.linspace(0, 1.0, 50), force=np.ones(50), diameter=0.8e-6, speed=V, distance=0.08e-6)
    assert perimeter * rec.length_scale == pytest.approx(math.pi * 0.8e-6, rel=1e-5)
    assert rec.nondimensional_displacement == pytest.approx(0.1)


@pytest.mark.slow
@pytest.mark.parametrize("size", ["diameter", "radius"])
def test_si_truth_is_recovered(tiny_surrogate, tmp_path, size):
    """From SI truth: a 1 µm bead pulled at 0.5 µm/s by 100 nm into a medium with t_ve = 0.6 s,
    c = 100 Pa, k = 1.67e-15 m²/(Pa s).  Table 1 with a the bead diameter gives τ_ve = 0.3, τ_pe = 3,
    Δx* = 0.1; the recording is built from the model in SI (t = t* a/V, F = π a² c F*) and the fit must
    return the SI values.  With the bead radius as the unit (the convention before issue 19) the same
    recording asks for Δx* = 0.2, and k, c come out wrong."""
    a, v, travel, t_ve, c = 1e-6, 0.5e-6, 1e-7, 0.6, 100.0
    k = v * a / (c * 3.0)
    groups = nondimensional_parameters(diameter=a, speed=v, stiffness=c, t_ve=t_ve, k=k)
    assert groups == pytest.approx(dict(tau_ve=0.3, tau_pe=3.0))
    scene = Scene(**TINY).replace(**groups)
    r = simulate(scene)
    t_star = np.linspace(-0.05, scene.displacement + scene.hold_time, 200)
    F_star = np.where(t_star > 0, PchipInterpolator(r.time, r.force)(np.clip(t_star, 0, r.time[-1])), 0.0)
    F = F_star * math.pi * a ** 2 * c
    F = F + np.random.default_rng(11).normal(0, 0.01 * F.max(), F.size)
    csv = write_recording(tmp_path / "si.csv", t_star * a / v, F * 1e12, "pN")
    bead = {"diameter": "1 um", "radius": "0.5 um"}[size]
    res = fit(csv, **{size: bead}, speed="0.5 um/s", distance="100 nm", surrogate=tiny_surrogate, workers=2,
              lumped=False)
    dim = res.dimensional
    assert dim["t_ve"] == pytest.approx(t_ve, rel=0.1)
    assert dim["k"] == pytest.approx(k, rel=0.15)
    assert dim["c"] == pytest.approx(c, rel=0.05)
    for name, truth in (("tau_ve", 0.3), ("tau_pe", 3.0)):
        assert within(res.intervals[name], truth), (name, res.intervals[name])
    assert "bead diameter a = 1 µm" in res.table()


def test_ramp_from_displacement_column(tmp_path):
    t = np.linspace(-0.2, 1.5, 120)
    x = 50 * np.clip((t - 0.1) / 0.1, 0, 1)  # nm: ramp from t = 0.1 s at 500 nm/s
    p = write_recording(tmp_path / "d.csv", t, np.ones_like(t), "pN", displacement_m=x * 1e-9)
    rec = read_recording(p, diameter="1um")
    assert rec.speed == pytest.approx(5e-7, rel=0.02)
    assert rec.distance == pytest.approx(5e-8, rel=0.01)
    assert rec.ramp_start == pytest.approx(0.1, abs=0.01)
    with pytest.raises(ValueError, match="speed"):
        read_recording(p, diameter="1um", speed="2 um/s")


@pytest.mark.parametrize("header,rows,kwargs,match", [
    ("time [s], force [pN]", [(t, f) for t, f in _ramp_rows()][::-1], {}, "not strictly increasing"),
    ("time [s], force [pN]", [(t, f if i != 7 else "nan") for i, (t, f) in enumerate(_ramp_rows())], {}, "non-finite"),
    ("time [s], force [pN]", _ramp_rows(n=10), {}, "at least 20"),
    ("time [s], force [pN]", _ramp_rows(t_end=0.09), {}, "no hold phase"),
    ("time, force [pN]", _ramp_rows(), {}, "column 'time' has no unit"),
    ("time [s], force [um]", _ramp_rows(), {}, "dimension"),
    ("time [s], force [pN]", _ramp_rows(), dict(distance=None), "distance"),
    ("t [s], signal [pN]", _ramp_rows(), {}, "no 'force' column"),
])
def test_bad_recordings_are_named(tmp_path, header, rows, kwargs, match):
    args = dict(diameter="1um", speed="1um/s", distance="100nm")
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        read_recording(_csv(tmp_path, header, rows), **args)


def test_bad_input_writes_nothing(tmp_path, capsys):
    p = _csv(tmp_path, "time [s], force [pN]", _ramp_rows(t_end=0.09))
    out = tmp_path / "out"
    code = main(["fit", str(p), "--diameter", "1um", "--speed", "1um/s", "--distance", "100nm", "--out", str(out)])
    assert code == 2
    assert "no hold phase" in capsys.readouterr().err
    assert not out.exists()


# ---------------------------------------------------------------------------- lumped models
def test_lumped_models_recover_their_parameters_and_aic_prefers_the_true_one():
    t = np.linspace(-0.1, 3.0, 300)
    y = sls_basis(t, V, 0.1, 0.4) @ np.array([2e-5, 5e-5]) + 1e-13
    y = y + np.random.default_rng(3).normal(0, 0.005 * y.max(), t.size)
    fits = {m: fit_lumped(m, t, y, V, 0.1) for m in MODELS}
    p = fits["sls"].parameters
    assert p["tau"] == pytest.approx(0.4, rel=0.03)
    assert p["k_inf"] == pytest.approx(2e-5, rel=0.03)
    assert p["k_1"] == pytest.approx(5e-5, rel=0.03)
    assert fits["sls"].aic < fits["jeffreys"].aic - 10
    assert fits["sls"].aic < fits["power-law"].aic - 10


# ---------------------------------------------------------------------------- surrogate
def test_surrogate_reproduces_its_nodes(tiny_surrogate, tmp_path):
    s = tiny_surrogate
    i, j = 2, 3
    node = s.curve(tau_ve=s.axes["tau_ve"][i], tau_pe=s.axes["tau_pe"][j])
    assert np.allclose(node, s.curves["force"][i, j], rtol=1e-10, atol=1e-14)
    assert s.covers(0.1, 0.9) and not s.covers(0.1, 1.5) and not s.covers(0.2, 0.5)
    path = s.save(tmp_path / "again.nc")
    assert np.array_equal(Surrogate.load(path).curves["force"], s.curves["force"])


@pytest.mark.parametrize("shape", [(5, 4, 6), (4, 7)])
def test_surrogate_interpolation_is_scipys_tensor_pchip(shape):
    """The batched PCHIP of Surrogate.evaluate gives RegularGridInterpolator(method="pchip")'s values at points
    inside, on and outside (clipped to) the grid, for 2 and 3 axes and several points at once."""
    from scipy.interpolate import RegularGridInterpolator

    from ngcyto.surrogate import to_coordinate

    rng = np.random.default_rng(3)
    names = ("tau_ve", "tau_pe", "alpha")[:len(shape)]
    axes = {k: (np.logspace(-2, 2, n) if k != "alpha" else np.linspace(1.0, 1.2, n)) for k, n in zip(names, shape)}
    curves = rng.lognormal(size=shape + (9,)) * np.linspace(0, 1, 9)  # rough data: PCHIP's limiter is active
    s = Surrogate(base=Scene(**TINY), axes=axes, time=np.linspace(0, 1, 9), curves={"force": curves},
                  apparent_modulus=np.ones(shape), boundaries={})
    grid = [to_coordinate(k, v) for k, v in axes.items()]
    X = np.column_stack([rng.uniform(g[0] - 0.3, g[-1] + 0.3, 40) for g in grid])
    X[0] = [g[1] for g in grid]  # a node
    expected = RegularGridInterpolator(grid, curves, method="pchip")(np.clip(X, [g[0] for g in grid],
                                                                          [g[-1] for g in grid]))
    assert np.allclose(s.evaluate(X), expected, rtol=1e-12, atol=1e-13 * np.abs(curves).max())
    assert np.allclose(s.evaluate(X[0]), curves[(1,) * len(shape)], rtol=1e-12)


def test_surrogate_protocol_mismatch_is_an_error(tiny_surrogate):
    t = np.linspace(0, 1.0, 50)  # a ramp of 0.2 and a relaxation: the protocol is consistent, the surrogate's is not
    rec = Recording(time=t, force=np.minimum(t, 0.2) * np.exp(-np.maximum(t - 0.2, 0)), diameter=D, speed=V,
                    distance=0.2 * D)
    with pytest.raises(FitError, match="displacement"):
        fit(rec, surrogate=tiny_surrogate)
    with pytest.raises(FitError, match="stiffness"):
        fit(rec, surrogate=tiny_surrogate, free=("tau_ve", "tau_pe"))
    with pytest.raises(FitError, match="choose among"):
        fit(rec, surrogate=tiny_surrogate, free=("tau_ve", "theta"))


# ---------------------------------------------------------------------------- recovery
@pytest.mark.slow
def test_fit_recovers_a_poroviscoelastic_scene(tiny_surrogate):
    """The truth simulated on meshes twice as fine as the fit's: τ_ve and τ_pe inside their intervals; c off by
    the fit mesh's own discretization error, which its interval (noise only) does not include — on TINY's coarse
    mesh E_A moves 4.0 % from h_bead 0.25 to 0.125 (measured), so c comes back low by that ratio (within 1.5 %);
    the production meshes' coverage of c is tested in test_fit_trust.py."""
    truth = Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0)
    rec = synthetic(truth, noise=0.02, seed=1)
    res = fit(rec, surrogate=tiny_surrogate, workers=2)
    for k, v in (("tau_ve", 0.3), ("tau_pe", 3.0)):
        iv = res.intervals[k]
        assert iv["status"] == "identified", (k, iv)
        assert within(iv, v), (k, iv)
        assert math.log10(iv["high"] / iv["low"]) < 1.0, (k, iv)  # not absurdly wide
    c = res.dimensional["c"]
    assert c == pytest.approx(C, rel=0.05)
    mesh_ratio = simulate(refined(truth)).apparent_modulus / simulate(truth).apparent_modulus
    assert c / C == pytest.approx(mesh_ratio, rel=0.015), (c, mesh_ratio)
    assert res.estimates["offset"] == pytest.approx(2e-12, abs=0.1 * rec.force.max())
    assert res.regime == "V" and res.regime_probability["V"] > 0.9
    assert {f.model for f in res.lumped} == set(MODELS)
    # residuals at the noise level: the fitted curve is the measured one up to noise
    assert res.noise == pytest.approx(0.02 * (rec.force.max() - 2e-12), rel=0.3)


def test_unidentifiable_timescale_gets_a_bound(tiny_surrogate):
    """τ_ve = 100 ≫ hold: the Maxwell branch never relaxes, so the curve only bounds τ_ve below.  A test of the
    machinery on the fit's own discretization (``refinement=1``): with the truth on a twice finer mesh, TINY's 4 %
    mesh error is read as relaxation and τ_ve comes back identified in [7, 27] (measured) — a coarse fit mesh
    mistakes its own discretization error for a time constant."""
    truth = Scene(**TINY).replace(tau_ve=100.0, tau_pe=1.0)
    rec = synthetic(truth, noise=0.02, seed=2, refinement=1.0)
    res = fit(rec, surrogate=tiny_surrogate, workers=2)
    iv = res.intervals["tau_ve"]
    assert iv["status"] == "lower bound", iv
    assert within(iv, 100.0) and iv["low"] > 1.0
    assert res.intervals["tau_pe"]["status"] == "identified" and within(res.intervals["tau_pe"], 1.0)


def test_cli_fit_writes_scene_report_and_plot(tiny_surrogate, tmp_path):
    truth = Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0)
    rec = synthetic(truth, noise=0.02, seed=4)
    csv = write_recording(tmp_path / "rec.csv", rec.time, rec.force * 1e12, "pN")
    out = tmp_path / "fit"
    code = main(["fit", str(csv), "--radius", "0.5um", "--speed", "1um/s", "--distance", "100nm",
                 "--no-geometry-comparison",
                 "--surrogate", tiny_surrogate.source, "--no-local", "--out", str(out), "--quiet"])
    assert code == 0
    scene = Scene.from_toml(out / "scene.toml")
    report = json.loads((out / "fit.json").read_text())
    assert scene.tau_ve == pytest.approx(report["estimates"]["tau_ve"])
    assert report["regime"] in ("IV", "V")
    assert (out / "fit.png").stat().st_size > 10_000
    assert "2D-to-3D" in report["note"]
    # the fitted scene keeps the recording's scales and the fitted c: `ngcyto run` of it reports SI
    assert scene.bead_diameter == pytest.approx(1e-6) and scene.bead_speed == pytest.approx(1e-6)
    assert scene.stiffness == pytest.approx(report["dimensional"]["c"]) and report["dimensional"]["D_p"] > 0


def test_fit_figure_labels_every_axis(tiny_surrogate):
    from ngcyto.plotting import plot_fit

    rec = synthetic(Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0), noise=0.02, seed=4)
    fig = plot_fit(fit(rec, surrogate=tiny_surrogate, local=False, lumped=False))
    data_axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert all(ax.get_ylabel() for ax in data_axes)
    assert any(ax.get_ylabel().startswith("residual (pN)") for ax in data_axes)


def test_free_alpha_gets_a_wald_interval(tiny_surrogate):
    # alpha is not an axis of the surrogate: held in the global stage, fitted by direct simulations,
    # Wald interval from the Jacobian
    # the fit's own discretization (refinement=1): α sets the stiffness, so a finer truth's 4 % mesh error moves
    # it (measured [1.021, 1.038] against 1.05); the interval's method is what this test checks
    truth = Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0, alpha=1.05)
    rec = synthetic(truth, noise=0.01, seed=5, refinement=1.0)
    res = fit(rec, surrogate=tiny_surrogate, free=("alpha", "scale"), fixed={"tau_ve": 0.3, "tau_pe": 3.0},
              initial={"alpha": 1.02}, workers=1, lumped=False)
    iv = res.intervals["alpha"]
    assert iv["method"] == "wald"
    assert within(iv, 1.05) and iv["high"] - iv["low"] < 0.05, iv
    assert any("not surrogate axes" in w for w in res.warnings)


@pytest.mark.slow
def test_surrogate_built_on_first_use_is_cached(tmp_path, monkeypatch):
    from ngcyto import surrogate as sg

    monkeypatch.setenv("NGCYTO_CACHE", str(tmp_path))
    base = Scene(**TINY).replace(displacement=0.05, hold_time=0.5)  # a protocol the shipped one does not cover
    s = sg.surrogate_for(base, n=4, progress=False)
    assert s.covers(0.05, 0.5) and s.curves["force"].shape[:2] == (4, 4)
    packed = list(tmp_path.glob("surrogates/*/surrogate.nc"))
    assert len(packed) == 1
    monkeypatch.setattr("ngcyto.sweeps.sweep", lambda *a, **k: pytest.fail("rebuilt a cached surrogate"))
    again = sg.surrogate_for(base, n=4, progress=False)
    assert np.array_equal(again.curves["force"], s.curves["force"])


def test_free_tau_vis_switches_to_brinkman_and_reports_it(tiny_surrogate):
    truth = Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0, tau_vis=1e-4)
    rec = synthetic(truth, noise=0.01, seed=6)
    res = fit(rec, surrogate=tiny_surrogate, free=("tau_vis", "scale"), fixed={"tau_ve": 0.3, "tau_pe": 3.0},
              workers=1, lumped=False, max_simulations=12)
    assert res.scene.tau_vis is not None and res.scene.has_brinkman
    # tau_vis = 1e-4 changes F by 0.06 % from Darcy (measured): far below 1 % noise, so the curve cannot
    # identify it and the report must say so rather than give a (zero-width) interval
    iv = res.intervals["tau_vis"]
    assert iv["method"] == "wald" and within(iv, 1e-4), iv
    assert iv["status"] in ("not identifiable", "upper bound"), iv
    assert "mu" in res.dimensional and math.isfinite(res.dimensional["mu"])


@pytest.mark.slow
def test_measured_bead_path_drives_the_fit(tiny_surrogate):
    """A recording whose stage lags behind the ideal ramp (x = Δx (t/T)^1.3 over the ramp, then held): with its
    displacement record the direct simulations follow the measured path (a trace), the report compares the ideal
    ramp at the same parameters, which fits worse; bead_path='ideal' fits the ideal ramp."""
    t_path = np.linspace(0, 0.1, 21)
    pairs = tuple(zip(t_path.tolist(), (0.1 * (t_path / 0.1) ** 1.3).tolist())) + ((1.0, 0.1),)
    truth = Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0, loading="trace", trace=pairs)
    r = simulate(truth)
    t = np.linspace(-0.05, 1.0, 200)  # a/V = 1 s
    F = np.where(t > 0, PchipInterpolator(r.time, r.force)(np.clip(t, 0, r.time[-1])), 0.0) * force_scale(D, C)
    x = np.interp(t, [p[0] for p in pairs], [p[1] for p in pairs], left=0.0) * D
    y = F + np.random.default_rng(7).normal(0, 0.01 * F.max(), t.size)
    rec = Recording(time=t, force=y, diameter=D, speed=V, distance=0.1 * D, force_unit="pN", displacement=x,
                    source="lagging stage")
    kw = dict(surrogate=tiny_surrogate, free=("tau_ve", "scale"), fixed={"tau_pe": 3.0}, lumped=False, workers=1)
    measured = fit(rec, **kw)
    assert measured.scene.loading == "trace" and measured.path_comparison["rss_ratio"] > 1.5
    assert "the ideal ramp at the same parameters fits" in measured.table()
    ideal = fit(rec, bead_path="ideal", **kw)
    print("measured path:", measured.estimates["tau_ve"], measured.path_comparison, "ideal:", ideal.estimates["tau_ve"],
          ideal.rss / measured.rss)
    assert ideal.scene.loading == "ramp-hold" and not ideal.path_comparison
    assert ideal.rss > measured.rss  # the measured path explains the curve better


def _shifted(rec: Recording, shift: float) -> Recording:
    """The same curve with the ramp starting ``shift`` seconds into the recording (a flat lead-in)."""
    t = np.concatenate([np.linspace(rec.time[0] - shift, rec.time[0], 40, endpoint=False), rec.time]) + shift
    f = np.concatenate([np.full(40, rec.force[0]), rec.force])
    return Recording(time=t, force=f, diameter=rec.diameter, speed=rec.speed, distance=rec.distance,
                     ramp_start=0.0, force_unit="pN", source="shifted")


def test_guardrails_sign_ramp_start_and_residuals():
    from ngcyto.fitting.guardrails import detect_ramp, oriented, protocol_mismatch, residual_warnings

    t = np.linspace(-0.05, 1.1, 200)
    f = np.where(t > 0, np.minimum(t, 0.1) * 4e-10 * np.exp(-np.maximum(t - 0.1, 0) / 0.5), 0.0)
    f = f + np.random.default_rng(1).normal(0, 2e-13, t.size)
    rec = Recording(time=t, force=f, diameter=D, speed=V, distance=0.1 * D, force_unit="pN")
    flipped, notes = oriented(dataclasses.replace(rec, force=-f))
    assert np.array_equal(flipped.force, f) and "sign flipped" in notes[0]
    assert oriented(rec) == (rec, [])
    assert protocol_mismatch(rec, detect_ramp(rec.time, rec.force)) is None  # the ramp starts where the force rises
    late = _shifted(rec, 0.3)  # the ramp really starts at 0.3 s, the recording says 0
    note = protocol_mismatch(late, detect_ramp(late.time, late.force))
    assert re.search(r"starts to rise at t = 0\.(29|30)", note) and "--ramp-start" in note
    rng = np.random.default_rng(2)
    white = rng.normal(size=2000)
    ar1 = np.zeros(2000)
    for i in range(1, 2000):
        ar1[i] = 0.9 * ar1[i - 1] + white[i]
    assert residual_warnings(white) == [] and "lag-1 autocorrelation 0.8" in residual_warnings(ar1)[0]  # ρ̂ = 0.86


def test_a_flipped_curve_is_fitted_with_a_positive_stiffness(tiny_surrogate):
    rec = synthetic(Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0), noise=0.02, seed=4)
    res = fit(dataclasses.replace(rec, force=-rec.force), surrogate=tiny_surrogate, local=False, lumped=False)
    assert res.dimensional["c"] > 0 and res.estimates["apparent_modulus"] > 0
    assert any("sign flipped" in w for w in res.warnings) and "sign flipped" in res.table()


def test_point_estimates_without_intervals_are_the_fits(tiny_surrogate):
    """fit(intervals=False) (what the geometry comparison runs) stops before the profiles: the same estimate as the
    full surrogate-only fit when its profiles find no better point, no intervals, and a report that says so."""
    rec = synthetic(Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0), noise=0.02, seed=4)
    full = fit(rec, surrogate=tiny_surrogate, local=False, lumped=False)
    quick = fit(rec, surrogate=tiny_surrogate, local=False, lumped=False, intervals=False)
    assert not any(w.startswith("restart") for w in full.warnings) and full.intervals
    for k in ("tau_ve", "tau_pe", "scale"):
        assert quick.estimates[k] == pytest.approx(full.estimates[k], rel=1e-12)
    assert quick.intervals == {} and quick.regime_probability == {} and quick.regime == full.regime
    table = quick.table()
    assert "no interval (intervals=False)" in table and "probability not assessed" in table
    from ngcyto.plotting import plot_fit

    plot_fit(quick)


@pytest.mark.slow
def test_surrogate_only_fits_say_their_intervals_are_not_trustworthy_and_d_p_has_one(tiny_surrogate):
    rec = synthetic(Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0), noise=0.02, seed=4)
    res = fit(rec, surrogate=tiny_surrogate, local=False, lumped=False)
    assert any("not a result to report" in w for w in res.warnings)
    lo, hi = res.dimensional["D_p_interval"]
    iv = res.intervals["tau_pe"]
    assert iv["status"] == "identified", iv  # D_p = V a M*/τ_pe: the interval of τ_pe, reversed
    assert lo < res.dimensional["D_p"] < hi
    assert lo * iv["high"] == pytest.approx(hi * iv["low"], rel=1e-9)
    assert "D_p" in res.table()


@pytest.mark.slow
def test_a_batch_fits_every_recording_resumes_and_records_failures(tiny_surrogate, tmp_path, capsys):
    """`ngcyto fit A.csv B.csv BAD.csv --out DIR`: one folder per recording (two worker processes), a failing
    recording recorded with its error while the others are fitted, the tidy table and the population figure; run
    again, nothing is refitted."""
    import csv as csv_module
    import xarray as xr

    files = []
    for name, tv in (("cell-a", 0.3), ("cell-b", 3.0)):
        rec = synthetic(Scene(**TINY).replace(tau_ve=tv, tau_pe=3.0), noise=0.02, seed=4)
        files.append(str(write_recording(tmp_path / f"{name}.csv", rec.time, rec.force * 1e12, "pN")))
    (tmp_path / "bad.csv").write_text("time [s], force [pN]\n0,1\n1,2\n")
    files.append(str(tmp_path / "bad.csv"))
    out = tmp_path / "batch"
    argv = ["fit", *files, "--diameter", "1um", "--speed", "1um/s", "--distance", "100nm", "--no-geometry-comparison",
            "--surrogate", tiny_surrogate.source, "--no-local", "--out", str(out), "--quiet", "--workers", "2"]
    assert main(argv) == 1  # one recording failed
    printed = capsys.readouterr().out
    assert "2 of 3 recordings fitted" in printed
    with open(out / "batch.csv") as fh:
        rows = {r["name"]: r for r in csv_module.DictReader(fh)}
    assert rows["cell-a"]["status"] == rows["cell-b"]["status"] == "done"
    assert rows["bad"]["status"] == "failed" and "points" in rows["bad"]["error"]
    assert float(rows["cell-a"]["t_ve_s"]) < float(rows["cell-b"]["t_ve_s"])  # 0.3 s and 3 s
    assert float(rows["cell-a"]["c_Pa"]) > 0 and rows["cell-a"]["regime"]
    with xr.open_dataset(out / "batch.nc") as ds:
        assert list(ds["recording"].values) == ["cell-a", "cell-b", "bad"] and ds["c_Pa"].attrs["units"] == "Pa"
    assert (out / "population.png").stat().st_size > 10_000 and (out / "cell-a" / "fit.json").exists()
    stamp = (out / "cell-a" / "fit.json").stat().st_mtime_ns
    assert main(argv[:-2] + ["--workers", "1"]) == 1  # resumes: the two finished fits are not redone
    assert (out / "cell-a" / "fit.json").stat().st_mtime_ns == stamp


def test_batch_inputs_folder_pattern_manifest_and_errors(tmp_path):
    from ngcyto.fitting.batch import collect

    for name in ("a.csv", "b.txt", "notes.md"):
        (tmp_path / name).write_text("x")
    assert [Path(j["file"]).name for j in collect([str(tmp_path)])] == ["a.csv", "b.txt"]
    assert [Path(j["file"]).name for j in collect([str(tmp_path / "*.csv"), str(tmp_path / "a.csv")])] == ["a.csv"]
    (tmp_path / "m.csv").write_text("file,diameter,speed\na.csv,2um,0.5um/s\n")
    assert collect([], manifest=str(tmp_path / "m.csv")) == [{"file": str(tmp_path / "a.csv"), "diameter": "2um",
                                                             "speed": "0.5um/s"}]
    (tmp_path / "m2.csv").write_text("file\nmissing.csv\n")
    with pytest.raises(ValueError, match="line 2: 'missing.csv': no such file"):
        collect([], manifest=str(tmp_path / "m2.csv"))
    with pytest.raises(ValueError, match="not a recording, a folder"):
        collect([str(tmp_path / "nothing*.h5")])


@pytest.mark.slow
def test_correlated_noise_widens_the_intervals(tiny_surrogate):
    """AR(1) noise (ρ = 0.9) on a synthetic curve: the residuals' lag-1 autocorrelation is detected, the
    intervals widen by the effective sample size (σ² × (1 + ρ̂)/(1 − ρ̂)) and the report says so; white noise
    keeps the independent-noise intervals."""
    from ngcyto.fitting.guardrails import correlated_noise

    rng = np.random.default_rng(3)
    white = rng.normal(size=400)
    assert correlated_noise(white)["method"] == "iid"
    ar1 = np.zeros(400)
    for i in range(1, 400):
        ar1[i] = 0.9 * ar1[i - 1] + np.sqrt(1 - 0.81) * white[i]
    nm = correlated_noise(ar1)
    assert nm["method"] == "ar1" and 0.8 < nm["rho"] < 0.95 and nm["inflation"] == pytest.approx(
        (1 + nm["rho"]) / (1 - nm["rho"]))
    assert correlated_noise(ar1, "iid")["inflation"] == 1.0
    rec = synthetic(Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0), noise=0.0, seed=4)
    noisy = dataclasses.replace(rec, force=rec.force + 0.02 * rec.force.max() * ar1[:rec.force.size])
    kw = dict(surrogate=tiny_surrogate, local=False, lumped=False)
    wide, narrow = fit(noisy, **kw), fit(noisy, noise="iid", **kw)
    assert wide.noise_model["method"] == "ar1" and narrow.noise_model["method"] == "iid"
    for name in ("tau_ve", "scale"):
        w, n = wide.intervals[name], narrow.intervals[name]
        assert w["high"] - w["low"] > 1.5 * (n["high"] - n["low"]), (name, w, n)
    assert "widened for correlated residuals" in wide.table()
    assert any("residuals are correlated" in w for w in narrow.warnings)


def test_anchored_surrogate_has_the_direct_models_slope(tiny_surrogate):
    """At an off-node point, 0.05 decade away from the anchor along each τ, the surrogate anchored in value and
    slope is closer to a direct simulation there than the value-only correction (the curve error that set the
    profile intervals' curvature), by at least 3× (measured 7× and 15×: the value-only surrogate's change over
    the 0.05 decade is 16 % and 25 % off the direct one)."""
    from ngcyto.fitting.objective import Objective

    rec = synthetic(Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0), noise=0.0)
    obj = Objective(rec, tiny_surrogate.base.replace(hold_time=1.0), ["tau_ve", "tau_pe"], None, tiny_surrogate,
                    {k: tiny_surrogate.bounds(k) for k in ("tau_ve", "tau_pe")}, "fast")
    x = np.log10([0.3, 3.0])
    m = obj.direct_curve(x)
    obj.anchor(x, m, [0, 1])
    assert np.allclose(obj.surrogate_curves(x[None, :])[0], m, atol=1e-12)
    for i in range(2):
        xo = x.copy()
        xo[i] += 0.05
        direct = obj.direct_curve(xo)
        anchored = obj.surrogate_curves(xo[None, :])[0]
        value_only = obj.surrogate_curves(xo[None, :], corrected=False)[0] + obj.correction
        assert np.abs(anchored - direct).max() < np.abs(value_only - direct).max() / 3, i


def _direct_profile_delta(res, rec, name, value, sur):
    """ΔRSS/σ² of the direct model's profile at ``name`` = ``value`` (the other timescale by least squares on
    direct simulations, scale and offset projected), against the fit's RSS and σ²."""
    from scipy.optimize import least_squares

    from ngcyto.fitting.objective import Objective

    names = ["tau_ve", "tau_pe"]
    obj = Objective(rec, res.scene.replace(tau_ve=sur.base.tau_ve, tau_pe=sur.base.tau_pe), names, None, sur,
                    {k: sur.bounds(k) for k in names}, "fast")
    i, other = names.index(name), 1 - names.index(name)
    x = np.log10([res.estimates["tau_ve"], res.estimates["tau_pe"]])
    x[i] = math.log10(value)

    def fun(z):
        xx = x.copy()
        xx[other] = z[0]
        return obj.residual(obj.direct_curve(xx))

    rss = 2 * least_squares(fun, [x[other]], diff_step=0.01, xtol=1e-4).cost
    m = obj.direct_curve(np.log10([res.estimates["tau_ve"], res.estimates["tau_pe"]]))
    rss_hat = float(obj.project(m[None, :])[2][0])
    return (rss - rss_hat) / (rss_hat / (rec.time.size - res.n_parameters))


@pytest.mark.slow
def test_interval_ends_are_checked_by_direct_simulation(tiny_surrogate, monkeypatch):
    """A draw whose likelihood trades τ_pe against τ_ve (regime V, 2 % noise, 240 samples; seed 2 of
    studies/fit_correlated_noise.py): the surrogate profile's upper τ_pe end lies where the direct profile is
    only ~2.5 (q = 3.84); after the ends are checked by simulation the direct profile at the reported end is
    within 15 % of q, and every finite end says it was checked."""
    from scipy.stats import chi2

    import ngcyto.fitting.api as api

    q = chi2.ppf(0.95, 1)
    rec = synthetic(Scene(**TINY).replace(tau_ve=0.3, tau_pe=3.0), noise=0.02, seed=102, n=240)
    kw = dict(surrogate=tiny_surrogate, free=("tau_ve", "tau_pe", "scale"), lumped=False, workers=2)
    checked = fit(rec, **kw)
    for k in ("tau_ve", "tau_pe", "scale"):
        iv = checked.intervals[k]
        assert all(side in iv["checked"] for side in ("low", "high") if iv[side] is not None), (k, iv)
    monkeypatch.setattr(api, "check_ends", lambda *a, **k: (None, math.inf))
    unchecked = fit(rec, **kw)
    d_checked = _direct_profile_delta(checked, rec, "tau_pe", checked.intervals["tau_pe"]["high"], tiny_surrogate)
    d_unchecked = _direct_profile_delta(unchecked, rec, "tau_pe", unchecked.intervals["tau_pe"]["high"],
                                        tiny_surrogate)
    assert abs(d_checked - q) < 0.15 * q < abs(d_unchecked - q), (d_checked, d_unchecked)


def test_intervals_widen_to_what_direct_simulations_prove():
    """Every simulated curve is a witness: a timescale whose curve fits within q σ² of the estimate's RSS moves its
    interval's end out to it, one that fits worse does not, an unbounded end stays unbounded, and the scale's end
    moves to the largest scale that any witness fits within the level — checked against a brute-force scan of
    the scale (the offset projected at each) on a fine grid."""
    from ngcyto.fitting.intervals import widen_by_witnesses
    from ngcyto.fitting.objective import Objective

    t = np.linspace(0.0, 1.0, 120)
    rng = np.random.default_rng(3)
    shape = 1 - np.exp(-t / 0.2)
    rec = Recording(time=t, force=1e-12 * (shape + 0.01 * rng.normal(size=t.size)), diameter=D, speed=V,
                    distance=0.1 * D)
    names = ["tau_ve", "tau_pe"]
    obj = Objective(rec, Scene(**TINY), names, None, None, {"tau_ve": (1e-2, 1e2), "tau_pe": (1e-2, 1e2)}, "fast")
    x_hat = np.log10([0.3, 3.0])
    witnesses = {(math.log10(0.3), math.log10(3.0)): shape,  # the estimate
                 (math.log10(0.2), math.log10(3.0)): 1 - np.exp(-t / 0.202),  # fits within the level
                 (math.log10(0.1), math.log10(2.5)): 1 - np.exp(-t / 0.4)}  # fits far worse
    obj._cache = {k: (m, 0.1) for k, m in witnesses.items()}
    S, _, rss = obj.project(np.array(list(witnesses.values())))
    rss_hat, q = float(rss[0]), 3.84
    sigma2 = {k: rss_hat / (t.size - 4) for k in ("tau_ve", "tau_pe", "scale")}
    assert rss[1] < rss_hat + q * sigma2["tau_ve"] < rss[2], "the witnesses do not straddle the level"
    y_unit = obj.y_unit
    intervals = {"tau_ve": dict(low=0.25, high=0.35), "tau_pe": dict(low=2.0, high=None),
                 "scale": dict(low=0.999 * S[0] * y_unit, high=1.001 * S[0] * y_unit)}
    widen_by_witnesses(obj, names, [0, 1], intervals, rss_hat, sigma2, q)
    assert intervals["tau_ve"]["low"] == pytest.approx(0.2) and intervals["tau_ve"]["high"] == 0.35
    assert intervals["tau_ve"]["widened"]["low"]["witnesses"] == 2
    assert intervals["tau_pe"] == dict(low=2.0, high=None)  # 2.5 fits worse; None stays unbounded
    scan = np.linspace(0.9, 1.1, 200001) * S[0]
    best = max(float(scan[obj.project(np.repeat(m[None, :], scan.size, 0), scan)[2] <= rss_hat + q * sigma2["scale"]]
                     .max(initial=-np.inf)) for m in witnesses.values())
    assert intervals["scale"]["high"] == pytest.approx(best * y_unit, rel=2e-6)
    assert intervals["scale"]["high"] > 1.001 * S[0] * y_unit and "high" in intervals["scale"]["widened"]


def test_ar1_correlation_product_is_the_dense_one():
    from ngcyto.fitting.guardrails import ar1_correlation_times

    X = np.random.default_rng(0).normal(size=(50, 3))
    R = 0.7 ** np.abs(np.subtract.outer(np.arange(50), np.arange(50)))
    assert np.allclose(ar1_correlation_times(X, 0.7), R @ X, atol=1e-12)


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.9])
def test_correlated_noise_intervals_cover_a_linear_fit(rho):
    """Least squares on smooth columns (a relaxation, a ramp, an offset) with AR(1) noise: the 95 % intervals σ²ᵢ
    (AᵀA)⁻¹ᵢᵢ of the noise model "auto" cover the true coefficients in ≥ 90 % of 400 draws for ρ = 0, 0.5 and
    0.9 — the AR(1) coefficient found from the residuals (a fit makes them less correlated than the noise) and
    each parameter widened by its sandwich variance.  At ρ = 0.9 no widening covers < 60 %, and the bare
    effective-sample-size factor (1 + ρ̂)/(1 − ρ̂) of the residuals' ρ̂ covers the relaxation's coefficient
    less (measured 89 % against 94 %)."""
    from ngcyto.fitting.guardrails import correlated_noise

    rng = np.random.default_rng(7)
    n = 240
    t = np.linspace(0, 1, n)
    A = np.column_stack([np.exp(-t / 0.3), np.minimum(t / 0.1, 1), np.ones(n)])
    diag = np.diag(np.linalg.inv(A.T @ A))[:2]
    covered = {"auto": [], "bare": [], "iid": []}
    for _ in range(400):
        e = rng.normal(size=n)
        for i in range(1, n):
            e[i] = rho * e[i - 1] + math.sqrt(1 - rho ** 2) * e[i]
        beta = np.linalg.lstsq(A, e, rcond=None)[0]
        r = e - A @ beta
        s2 = r @ r / (n - 3)
        nm = correlated_noise(r, "auto", A, ("a", "b"))
        bare = correlated_noise(r, "auto")["inflation"]
        for key, f in (("auto", np.array([nm["inflations"]["a"], nm["inflations"]["b"]])), ("bare", bare), ("iid", 1)):
            covered[key].append(np.abs(beta[:2]) <= 1.96 * np.sqrt(s2 * f * diag))
    coverage = {k: np.mean(v, axis=0) for k, v in covered.items()}
    assert (coverage["auto"] >= 0.90).all(), coverage
    if rho == 0.9:
        assert coverage["bare"].min() < coverage["auto"].min() - 0.03 and (coverage["iid"] < 0.6).all(), coverage


# ---------------------------------------------------------------------------- the spherical bead (issue 20 item 7)
TINY_AXI = dict(TINY, geometry="axisymmetric", network_quadrature=11, domain_size=10.0, h_bead=0.3, h_far=2.5)


def test_fit_geometry_is_checked_before_any_work(tiny_surrogate):
    rec = Recording(time=np.linspace(0, 1.0, 50), force=np.linspace(0, 1, 50), diameter=D, speed=V, distance=0.1 * D)
    with pytest.raises(FitError, match="geometry='spherical': allowed"):
        fit(rec, geometry="spherical")
    with pytest.raises(FitError, match="geometry factor .planar only. given is 'planar'"):
        fit(rec, geometry="axisymmetric", geometry_factor=2.0)
    from ngcyto.fitting.api import _resolve_geometry
    assert _resolve_geometry(None, None, "auto", 2.0) == "planar"  # only a planar model has a geometry factor
    assert _resolve_geometry(None, None, "auto", 1.0) == "axisymmetric"  # the default
    with pytest.raises(FitError, match="but the surrogate given is 'planar'"):
        fit(rec, geometry="axisymmetric", surrogate=tiny_surrogate)
    with pytest.raises(FitError, match="but the surrogate given is .planar."):
        fit(rec, geometry="axisymmetric", surrogate=tiny_surrogate.source)


@pytest.mark.parametrize("geometry", ["planar", "axisymmetric"])
def test_each_geometry_ships_a_surrogate_that_reproduces_a_direct_simulation(geometry):
    """The shipped surrogate of each geometry is of that geometry and holds the force of its own base scene: one
    node recomputed here (the packing and the model agree to the solver's tolerance)."""
    from ngcyto.surrogate import default_surrogate

    s = default_surrogate(geometry)
    assert s.base.geometry == geometry and s.covers(0.1, 2.0)
    i, j = 9, 6  # τ_ve ≈ 3.5, τ_pe ≈ 0.1: a point inside the diagram, both relaxations under way
    scene = s.base.replace(tau_ve=float(s.axes["tau_ve"][i]), tau_pe=float(s.axes["tau_pe"][j]))
    r = simulate(scene, compile="fast")
    stored = s.curves["force"][i, j]
    assert np.allclose(PchipInterpolator(r.time, r.force)(s.time), stored, rtol=1e-6, atol=1e-6 * stored.max())
    assert r.apparent_modulus == pytest.approx(s.apparent_modulus[i, j], rel=1e-6)


@pytest.mark.slow
def test_axisymmetric_fit_recovers_si_truth_with_c_in_pascals(tmp_path_factory, tmp_path):
    """The spherical-bead fit from SI truth (a 1 µm bead at 0.5 µm/s, 100 nm, t_ve 0.6 s, c 100 Pa, k for τ_pe = 3):
    the recording is the axisymmetric model's force in newtons, F = π a² c F* with no geometry factor, and the fit
    returns t_ve, k and c in SI; the report and fit.json name the geometry."""
    sur = tiny_surrogate_of(Scene(**TINY_AXI), tmp_path_factory.mktemp("axi-surrogate"))
    a, v, travel, t_ve, c = 1e-6, 0.5e-6, 1e-7, 0.6, 100.0
    k = v * a / (c * 3.0)
    groups = nondimensional_parameters(diameter=a, speed=v, stiffness=c, t_ve=t_ve, k=k)
    r = simulate(Scene(**TINY_AXI).replace(**groups))
    t_star = np.linspace(-0.05, 0.1 + TINY_AXI["hold_time"], 200)
    F = np.where(t_star > 0, PchipInterpolator(r.time, r.force)(np.clip(t_star, 0, r.time[-1])), 0.0)
    F = F * math.pi * a ** 2 * c
    F = F + np.random.default_rng(11).normal(0, 0.01 * F.max(), F.size)
    csv = write_recording(tmp_path / "si.csv", t_star * a / v, F * 1e12, "pN")
    res = fit(csv, diameter="1 um", speed="0.5 um/s", distance="100 nm", surrogate=sur, workers=2, lumped=False,
              geometry="axisymmetric", compare_geometries=True)
    assert res.geometry == "axisymmetric" and res.scene.geometry_factor == 1.0
    dim = res.dimensional
    assert dim["t_ve"] == pytest.approx(t_ve, rel=0.1)
    assert dim["k"] == pytest.approx(k, rel=0.15)
    assert dim["c"] == pytest.approx(c, rel=0.05)
    assert "axisymmetric 3D" in res.table() and "no geometry factor" in res.table()
    # the planar model on the same recording (issue 19 item 8): its disc needs a far stiffer c for the same force
    gc = res.geometry_comparison
    assert gc["geometry"] == "planar" and gc["method"] == "surrogate only", gc
    assert gc["c_SI"] > 3 * dim["c"], gc
    assert "the planar model on the same recording" in res.table()
    written = res.save(tmp_path / "fit")
    report = json.loads(written["fit.json"].read_text())
    assert report["geometry"] == "axisymmetric" and "2D-to-3D" not in report["note"]


# ---------------------------------------------------------------------------- design (issue 19 item 7)
def test_design_widths_scale_with_the_noise_and_the_samples_and_bad_input_is_named(tiny_surrogate, tmp_path):
    from ngcyto.fitting.design import design

    kw = dict(diameter=D, speed=V, distance=0.1 * D, hold=1.0, surrogate=tiny_surrogate, points=9)
    base, noisier = design(noise=0.02, **kw), design(noise=0.04, **kw)
    for k in ("tau_ve", "tau_pe", "c"):  # linearized widths are proportional to σ
        finite = np.isfinite(base.width[k])
        assert np.allclose(noisier.width[k][finite], 2 * base.width[k][finite], rtol=1e-10)
    dense = design(noise=0.02, sample_rate=800.0, **{**kw})  # 4× the samples: about half the width
    ratio = np.nanmedian(dense.width["tau_ve"] / design(noise=0.02, sample_rate=200.0, **kw).width["tau_ve"])
    assert 0.45 < ratio < 0.55, ratio
    correlated = design(noise=0.02, noise_correlation=0.9, **kw)
    for k in ("tau_ve", "tau_pe", "c"):  # wider, by the sandwich of each point's curve, not one common factor
        finite = np.isfinite(base.width[k]) & np.isfinite(correlated.width[k])
        factor = correlated.width[k][finite] / base.width[k][finite]
        assert (factor > 1.5).all() and factor.max() - factor.min() > 0.05, (k, factor.min(), factor.max())
    for bad, match in ((dict(noise=1.5), "noise=1.5: allowed"), (dict(noise_correlation=1.0), "noise_correlation"),
                       (dict(points=2), "points=2"), (dict(speed="1 um"), "speed")):
        with pytest.raises(ValueError, match=match):
            design(**{**kw, **bad})
    written = base.save(tmp_path / "d")
    assert json.loads(written["design.json"].read_text())["protocol"]["samples"] == base.protocol["samples"]
    assert written["design.png"].stat().st_size > 10_000


def test_linearized_sd_is_the_spread_of_least_squares_under_ar1_noise():
    """The design's standard deviations against Monte Carlo: 4000 least-squares fits of a relaxation, a ramp and an
    offset to AR(1) noise (ρ = 0, 0.9) — the sandwich matches the spread of the coefficients within 6 % (the Monte
    Carlo error of a standard deviation over 4000 draws is ~1.1 %), where the bare factor sqrt((1 + ρ)/(1 − ρ)) is
    off by more than 6 % for at least one column."""
    from ngcyto.fitting.design import linearized_sd

    n = 200
    t = np.linspace(0, 1, n)
    J = np.column_stack([np.exp(-t / 0.3), np.minimum(t / 0.1, 1), np.ones(n)])
    rng = np.random.default_rng(11)
    for rho in (0.0, 0.9):
        e = rng.normal(size=(4000, n))
        for i in range(1, n):
            e[:, i] = rho * e[:, i - 1] + math.sqrt(1 - rho ** 2) * e[:, i]
        beta = np.linalg.lstsq(J, 0.5 * e.T, rcond=None)[0]
        spread, predicted = beta.std(axis=1), linearized_sd(J, 0.5, rho)
        assert np.allclose(predicted, spread, rtol=0.06), (rho, predicted, spread)
        if rho:
            bare = linearized_sd(J, 0.5) * math.sqrt((1 + rho) / (1 - rho))
            assert np.max(np.abs(bare / spread - 1)) > 0.06, (bare, spread)


def test_design_predicts_the_interval_a_fit_then_gives(tiny_surrogate):
    """The predicted 95 % widths against the profile-likelihood intervals of a fit of a recording with that protocol
    and noise, built from the surrogate's own curve (the model the prediction linearizes, so the surrogate-only
    fit has no model error) at a point inside the diagram where both timescales are identified.  Measured over
    three noise draws: ratios 1.22–1.30 (τ_ve) and 0.97–1.30 (τ_pe); asserted within 1.4 (the profile is not the
    linearization, and the draw moves the interval)."""
    from ngcyto.fitting.design import design

    s = tiny_surrogate
    t = np.linspace(-0.05, 1.1, 200)
    F = np.where(t > 0, PchipInterpolator(s.time, s.curve(tau_ve=0.3, tau_pe=3.0))(np.clip(t, 0, None)), 0.0)
    F = F * force_scale(D, C)
    rec = Recording(time=t, force=F + np.random.default_rng(5).normal(0, 0.02 * F.max(), t.size), diameter=D,
                    speed=V, distance=0.1 * D, force_unit="pN", source="surrogate curve")
    res = fit(rec, surrogate=s, local=False, lumped=False, noise="iid", compare_geometries=False)
    predicted = design(diameter=D, speed=V, distance=0.1 * D, hold=1.0, sample_rate=199 / 1.15, noise=0.02,
                       surrogate=s, points=41).at(0.3, 3.0)
    for name in ("tau_ve", "tau_pe"):
        iv = res.intervals[name]
        measured = math.log10(iv["high"] / iv["low"])
        assert 1 / 1.4 < predicted[name] / measured < 1.4, (name, predicted[name], measured)


def test_cli_design_writes_the_maps_and_refuses_bad_input(tmp_path, capsys):
    out = tmp_path / "plan"
    plan = ["design", "--diameter", "1um", "--speed", "1um/s", "--distance", "100nm", "--hold", "2s", "--quiet"]
    assert main([*plan, "--out", str(out)]) == 0
    report = json.loads((out / "design.json").read_text())
    assert report["geometry"] == "axisymmetric" and report["protocol"]["samples"] == 420  # (0.1 s + 2 s) × 200 Hz
    assert "identified over" in capsys.readouterr().out
    assert main([*plan, "--noise", "1.5", "--out", str(tmp_path / "bad")]) == 2
    assert "noise=1.5: allowed (0, 1)" in capsys.readouterr().err and not (tmp_path / "bad").exists()
    assert main(["design", "--speed", "1um/s", "--distance", "100nm", "--hold", "2s"]) == 2


def test_a_linear_drift_is_fitted_beside_the_offset(tiny_surrogate):
    """A recording of the surrogate's own curve plus a force drift of 10 % of the peak per second.  The drift term is
    eliminated exactly, like the offset: with ``drift=True`` the estimates are those of the same recording without
    the drift, and the reported rate differs between the two by exactly the drift added (N/s); without the term the
    misfit is far above the noise, with it the noise level comes back."""
    s = tiny_surrogate
    t = np.linspace(-0.05, 1.1, 200)
    F = np.where(t > 0, PchipInterpolator(s.time, s.curve(tau_ve=0.3, tau_pe=3.0))(np.clip(t, 0, None)), 0.0)
    F = F * force_scale(D, C)
    rate = 0.1 * F.max()  # N/s (a/V = 1 s)
    clean = F + np.random.default_rng(8).normal(0, 0.01 * F.max(), t.size) + 1e-12

    def recording(y):
        return Recording(time=t, force=y, diameter=D, speed=V, distance=0.1 * D, force_unit="pN", source="drifting")

    kw = dict(surrogate=s, local=False, lumped=False, noise="iid", compare_geometries=False)
    plain, drifting = fit(recording(clean + rate * t), **kw), fit(recording(clean + rate * t), drift=True, **kw)
    reference = fit(recording(clean), drift=True, **kw)
    assert "drift" not in plain.estimates and plain.noise > 1.5 * drifting.noise
    assert drifting.noise == pytest.approx(0.01 * F.max(), rel=0.2)
    for name in ("tau_ve", "tau_pe", "scale"):
        assert drifting.estimates[name] == pytest.approx(reference.estimates[name], rel=1e-6), name
    assert drifting.estimates["drift"] - reference.estimates["drift"] == pytest.approx(rate, rel=1e-6)
    assert "drift" in drifting.table()


def test_a_fits_own_simulations_run_on_one_ngsolve_thread(monkeypatch):
    """A fit that simulates in its own process (workers=1: every fit of a batch) must not start NGSolve's
    TaskManager on every core: two batch fits side by side then spun each other's threads and ran 6–10× slower."""
    import ngsolve as ngs

    from ngcyto.fitting.objective import simulate_force
    from ngcyto.problem import Problem

    seen = []
    advance = Problem.advance

    def spy(self, *args, **kwargs):
        seen.append(ngs.GetNumThreads())  # the TaskManager's active threads during the step
        return advance(self, *args, **kwargs)

    monkeypatch.setattr(Problem, "advance", spy)
    saved = ngs.GetNumThreads()
    try:
        ngs.SetNumThreads(2)  # a caller's setting (or NGSolve's default of one per core) must not leak in
        simulate_force(Scene(**TINY).replace(hold_time=0.1).to_dict(), "none")
    finally:
        ngs.SetNumThreads(saved)
    assert seen and set(seen) == {1}, seen


# ---------------------------------------------------------------------------- relaxation models (issue 36 item 4)
def test_relaxation_model_parameters_map_onto_the_scene():
    from ngcyto.fitting.objective import parameter_of, single_branch_scene, two_branch_scene, with_parameters

    base = Scene(**TINY, tau_ve=0.3)
    two = two_branch_scene(base, {"tau_ve_2": 0.01})
    assert [tuple(b) for b in two.maxwell_branches] == [(0.835, 0.3), (0.5 * 0.835, 0.01)]
    assert parameter_of(two, "tau_ve") == 0.3 and parameter_of(two, "tau_ve_2") == 0.01
    moved = with_parameters(two, {"tau_ve_2": 0.05, "tau_ve": 2.0, "tau_pe": 3.0})
    assert [b.tau for b in moved.maxwell_branches] == [2.0, 0.05] and moved.tau_pe == 3.0
    assert single_branch_scene(moved) == base.replace(tau_ve=2.0, tau_pe=3.0)
    power = base.replace(relaxation="power-law", power_law_exponent=0.4)
    assert single_branch_scene(power) == base
    with pytest.raises(FitError, match="no second Maxwell branch"):
        with_parameters(base, {"tau_ve_2": 1.0})


def test_relaxation_model_requests_are_checked_before_any_simulation():
    from ngcyto.fitting import compare_relaxation

    rec = Recording(time=np.linspace(0, 1, 50), force=np.linspace(0, 1, 50) * 1e-12, diameter=D, speed=V,
                    distance=0.1 * D)
    with pytest.raises(FitError, match="two relaxation models"):
        fit(rec, free=("tau_ve", "scale", "power_law_exponent", "tau_ve_2"), surrogate=None)
    with pytest.raises(FitError, match="belong to a relaxation model"):
        compare_relaxation(rec, free=("tau_ve", "power_law_exponent", "scale"))
    with pytest.raises(FitError, match="choose among"):
        compare_relaxation(rec, models=("single", "stretched"))


class _FakeFit:
    """What :func:`ngcyto.fitting.relaxation_models.judge` reads of a FitResult: residuals, k, noise model."""

    def __init__(self, residuals, k, rho=0.0):
        self._res, self._k, self.likelihood_rho = np.asarray(residuals), k, rho
        self.recording = Recording(time=np.linspace(0.0, 2.0, len(residuals)), force=np.zeros(len(residuals)),
                                   diameter=D, speed=V, distance=0.1 * D)
        self.warnings, self.model_adequate, self.regime_probability = [], True, {"V": 1.0}
        self.estimates, self.intervals, self.free = {"tau_ve": 1.0}, {}, ("tau_ve", "scale")

    def residuals(self):
        return [("poroviscoelastic", self._k, self._res)]


def test_the_judge_picks_least_aic_and_names_the_misfits():
    from ngcyto.fitting.relaxation_models import judge

    rng = np.random.default_rng(3)
    n = 800
    noise = rng.normal(0, 1.0, n)
    structure = 0.6 * np.sin(np.linspace(0, 6 * np.pi, n))
    fits = {"single": _FakeFit(noise + structure, 4), "power-law": _FakeFit(noise, 5),
            "two-branch": _FakeFit(noise * 0.999, 6)}
    cmp = judge(fits)
    assert cmp.chosen == "power-law" and cmp.adequate  # one parameter more buys less than 2 units of AIC
    single = next(r for r in cmp.rows if r["model"] == "single")
    assert single["delta_aic"] > 10 and not single["white"]
    assert fits["single"].model_adequate is False and fits["single"].regime_probability == {}
    assert "does not describe the data as well as the power-law model" in fits["single"].warnings[0]
    assert fits["two-branch"].model_adequate is True  # within ΔAIC 10 of the chosen one: not called a misfit
    assert "power-law" in cmp.table() and cmp.to_dict()["chosen"] == "power-law"
    # when every model leaves structure, the comparison says none describes the data
    none = judge({"single": _FakeFit(noise + structure, 4), "power-law": _FakeFit(noise + 0.9 * structure, 5)})
    assert not none.adequate and any("none of the models" in s for s in none.notes)


def test_a_power_law_recording_is_fitted_with_its_model_and_chosen_over_one_time(tiny_surrogate):
    """Issue 36 item 4: power-law data (β = 0.3, simulated at h_bead 0.1, finer than the fit's 0.15; 2000 samples,
    1 % noise): the power-law model recovers β within 0.03 and its interval covers it; the comparison chooses it
    over one time by ΔAIC > 10, and the single-time fit is then not adequate."""
    from ngcyto.fitting import compare_relaxation

    fit_base = Scene(**{**TINY, "h_bead": 0.15})
    truth = fit_base.replace(h_bead=0.1, tau_ve=0.03, tau_pe=3.0, relaxation="power-law", power_law_exponent=0.3)
    rec = synthetic(truth, noise=0.01, seed=2, n=2000, refinement=1.0)  # h_bead 0.1: finer than the fit's already
    cmp = compare_relaxation(rec, models=("single", "power-law"), surrogate=tiny_surrogate, base=fit_base,
                             workers=2, compile="fast")
    print(cmp.table())
    power = cmp.fits["power-law"]
    assert abs(power.estimates["power_law_exponent"] - 0.3) <= 0.03, power.estimates
    assert within(power.intervals["power_law_exponent"], 0.3), power.intervals["power_law_exponent"]
    assert cmp.chosen == "power-law" and power.model_adequate
    single = next(r for r in cmp.rows if r["model"] == "single")
    assert single["delta_aic"] > 10 and cmp.fits["single"].model_adequate is False
    assert power.regime_probability == {}  # the diagram's regions are of one exponential branch


def test_cli_compares_relaxation_models_and_writes_each_fit(tiny_surrogate, tmp_path, capsys):
    truth = Scene(**TINY).replace(tau_ve=0.03, tau_pe=3.0, relaxation="power-law", power_law_exponent=0.3, h_bead=0.2)
    rec = synthetic(truth, noise=0.01, seed=4, n=400)
    csv = write_recording(tmp_path / "rec.csv", rec.time, rec.force * 1e12, "pN")
    out = tmp_path / "cmp"
    args = ["fit", str(csv), "--diameter", "1um", "--speed", "1um/s", "--distance", "100nm",
            "--no-geometry-comparison", "--surrogate", tiny_surrogate.source, "--out", str(out), "--quiet"]
    assert main(args + ["--no-local", "--free", "tau_ve,tau_pe,scale,power_law_exponent"]) == 2
    assert "drop --no-local" in capsys.readouterr().err and not out.exists()
    assert main(args + ["--compare-relaxation", "single,power-law"]) == 0
    printed = capsys.readouterr().out
    assert "relaxation models compared on one likelihood" in printed and "chosen: power-law" in printed
    report = json.loads((out / "comparison.json").read_text())
    assert report["chosen"] == "power-law" and {r["model"] for r in report["rows"]} == {"single", "power-law"}
    for model in ("single", "power-law"):
        assert (out / model / "fit.json").exists() and (out / model / "scene.toml").exists()
    fitted = Scene.from_toml(out / "power-law" / "scene.toml")
    assert fitted.relaxation == "power-law"
    assert fitted.power_law_exponent == pytest.approx(report["estimates"]["power-law"]["power_law_exponent"])


@pytest.mark.slow
def test_two_branch_and_single_time_recordings_choose_their_models(tiny_surrogate):
    """Two exponentials (θ 0.6 at τ 0.02, 0.4 at 0.5) choose the two-branch model, and its branch ratio θ_2/θ_1 is
    recovered within 10 %; a single-time recording chooses one time (the richer models buy no ΔAIC > 10)."""
    from ngcyto.fitting import compare_relaxation

    fit_base = Scene(**{**TINY, "h_bead": 0.15})
    two = fit_base.replace(h_bead=0.1, tau_pe=3.0, maxwell_branches=[{"theta": 0.6, "tau": 0.02},
                                                                    {"theta": 0.4, "tau": 0.5}])
    # the truths are simulated at h_bead 0.1, finer than the fit's 0.15 already (refinement=1)
    cmp = compare_relaxation(synthetic(two, noise=0.01, seed=2, n=2000, refinement=1.0), models=("single", "two-branch"),
                             surrogate=tiny_surrogate, base=fit_base, workers=2, compile="fast")
    print(cmp.table())
    est = cmp.fits["two-branch"].estimates
    assert cmp.chosen == "two-branch" and cmp.adequate and not cmp.fits["single"].model_adequate
    fast, slow = sorted([(est["tau_ve"], 0.835), (est["tau_ve_2"], est["theta_ve_2"])])
    assert fast[0] == pytest.approx(0.02, rel=0.15) and slow[0] == pytest.approx(0.5, rel=0.15)
    assert fast[1] / slow[1] == pytest.approx(1.5, rel=0.10)
    one = fit_base.replace(h_bead=0.1, tau_ve=0.3, tau_pe=3.0)
    cmp = compare_relaxation(synthetic(one, noise=0.01, seed=2, n=2000, refinement=1.0),
                             models=("single", "two-branch"),
                             surrogate=tiny_surrogate, base=fit_base, workers=2, compile="fast")
    assert cmp.chosen == "single" or next(r for r in cmp.rows if r["model"] == "single")["delta_aic"] < 10
    assert cmp.fits["single"].model_adequate
