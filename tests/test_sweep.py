"""Sweeps: definition and bad input, the store (atomic, content-addressed, resumable), local pool
and Dask LocalCluster execution, killed workers and parents, and the diagram analysis."""
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ngcyto import Scene, simulate
from ngcyto.analysis import (boundary_label, fit_exponential, log_gradients, relaxation_factor,
                             simplified_boundaries)
from ngcyto.experiments import uniform_grid
from ngcyto.sweeps import Axis, Store, Sweep, load_sweep, point_key, point_result, status, sweep

# tiny points (~0.5 s each): coarse mesh, small domain, short graded hold
TINY = dict(domain_size=20.0, h_bead=0.25, h_far=5.0, hold_time=0.3, dt=0.02, hold_dt_growth=1.3,
            viscoelastic_weight="exact-linear", output_times=())


def tiny_sweep(n_ve=2, n_pe=2, **extra) -> Sweep:
    return Sweep(base=Scene(**TINY, **extra),
                 axes=(Axis.parse("tau_ve", {"log": [1e-2, 1e2], "n": n_ve}),
                       Axis.parse("tau_pe", {"log": [1e-3, 1e1], "n": n_pe})), compile="fast")


# ---------------------------------------------------------------------------- definition
def test_axis_specs():
    assert Axis.parse("tau_ve", {"log": [1e-4, 1e2], "n": 4}).values == (1e-4, 1e-2, 1.0, 100.0)
    assert Axis.parse("alpha", {"linear": [1.0, 1.1], "n": 3}).values == (1.0, 1.05, 1.1)
    assert Axis.parse("discretization", ["taylor-hood", "p1-stabilized"]).values == ("taylor-hood", "p1-stabilized")
    assert Axis.parse("tau_pe", {"values": [1.0]}).values == (1.0,)


@pytest.mark.parametrize("field,spec,match", [
    ("tau_vee", [1.0], "axis 'tau_vee': not a scene field"),
    ("tau_ve", [], "axis 'tau_ve': empty range"),
    ("tau_ve", {"log": [1e-4, 1.0], "n": 0}, "axis 'tau_ve': n=0"),
    ("tau_ve", {"log": [-1.0, 1.0], "n": 3}, "axis 'tau_ve': log range"),
    ("tau_ve", {"log": [1e-4, 1.0]}, "axis 'tau_ve': n=None"),
    ("tau_ve", {"geom": [1, 2], "n": 2}, "axis 'tau_ve': give exactly one"),
    ("tau_ve", [1.0, 1.0], "repeated values"),
])
def test_bad_axes_are_rejected_naming_the_axis(field, spec, match):
    with pytest.raises(ValueError, match=match):
        Axis.parse(field, spec)


def test_values_a_scene_rejects_fail_before_any_point_runs(tmp_path):
    with pytest.raises(ValueError, match=r"axis 'tau_pe', value -1.0: tau_pe=-1.0: allowed range"):
        Sweep(base=Scene(**TINY), axes=(Axis.parse("tau_pe", [1.0, -1.0]),))
    path = tmp_path / "bad.toml"
    path.write_text('[sweep]\nbase = "regime-V"\n[axes]\nalpha = [1.0, 3.0]\n')
    with pytest.raises(ValueError, match="axis 'alpha', value 3.0"):
        sweep(path, tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()  # nothing was started


def test_sweep_toml_round_trip_and_base_overrides(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nbase = "regime-IV"\ncompile = "fast"\n[base]\nhold_time = 0.5\n'
                    '[axes]\ntau_ve = {log = [1e-4, 5e3], n = 20}\ntau_pe = [1e-4, 1.0]\n')
    sw = Sweep.from_toml(path)
    assert sw.shape == (20, 2) and sw.base.tau_ve == 200.0 and sw.base.hold_time == 0.5
    again = tmp_path / "again.toml"
    again.write_text(sw.to_toml())
    sw2 = Sweep.from_toml(again)
    assert sw2 == sw and [point_key(s) for _, s in sw2.points()] == [point_key(s) for _, s in sw.points()]
    # Darcy and Brinkman on one axis: "none" in TOML is None (Darcy)
    mixed = Sweep(base=Scene(), axes=(Axis.parse("tau_vis", ["none", 1e-6]),))
    assert mixed.axes[0].values == (None, 1e-6)
    again.write_text(mixed.to_toml())
    assert Sweep.from_toml(again) == mixed
    with pytest.raises(ValueError, match=r"unknown table\(s\) \['axis'\]"):
        Sweep.from_dict({"axis": {"tau_ve": [1.0]}})


def test_point_key_is_content_addressed():
    a, b = Scene(tau_ve=1.0), Scene(tau_ve=1.0)
    assert point_key(a) == point_key(b) and point_key(a) != point_key(Scene(tau_ve=2.0))


# ---------------------------------------------------------------------------- reuse and graded steps
# Brinkman: both layers δ = sqrt(τ_vis/τ_pe) below WALL_LAYER_MIN_DELTA, so both scenes have the same mesh
@pytest.mark.parametrize("tau_vis, formulation", [(None, "reduced"), ((1e-4, 1e-7), "reduced"), (None, "auto")],
                         ids=["darcy", "brinkman", "darcy-five-field"])
def test_reused_problem_gives_the_same_result_as_a_fresh_one(tau_vis, formulation):
    from ngcyto.experiments import BeadPull
    from ngcyto.problem import Problem

    v1, v2 = tau_vis or (None, None)
    s1 = Scene(tau_ve=200.0, tau_pe=5e3, tau_vis=v1, formulation=formulation, **TINY)
    s2 = Scene(tau_ve=1.0, tau_pe=1.0, tau_vis=v2, formulation=formulation, **TINY)
    fresh = simulate(s2)
    ex = BeadPull()
    problem = Problem(s1, ex.mesh(s1), ex.boundary_spec(s1))
    simulate(s1, problem=problem)
    reused = simulate(s2, problem=problem)
    np.testing.assert_allclose(reused.force, fresh.force, rtol=1e-10, atol=1e-14)
    assert reused.stats["newton_iterations"] == fresh.stats["newton_iterations"]
    with pytest.raises(ValueError, match=r"retarget: scene differs .* \['alpha'\]"):
        simulate(s2.replace(alpha=1.05), problem=problem)


def test_graded_hold_grid():
    t, n = uniform_grid(0.1, 0.5, 0.01, 1.3)
    steps = np.diff(t)
    assert n == 10 and np.allclose(steps[:10], 0.01) and t[-1] == pytest.approx(0.6, abs=1e-15)
    np.testing.assert_allclose(steps[11:] / steps[10:-1], 1.3)
    assert len(steps) - n < 15  # vs 50 uniform hold steps
    t1, _ = uniform_grid(0.1, 0.5, 0.01, 1.0)
    assert len(t1) - 1 == 60


# ---------------------------------------------------------------------------- execution and store
def test_local_sweep_store_resume_and_dataset(tmp_path):
    sw = tiny_sweep()
    ds = sweep(sw, tmp_path, workers=2, progress=False)
    assert (ds["status"] == "done").all() and ds["apparent_modulus"].shape == (2, 2)
    assert np.isfinite(ds["apparent_modulus"]).all() and set(np.unique(ds["label"].values)) <= set("I II III IV V VI VII".split())
    # a point equals a direct simulation of its scene
    # (to the Newton tolerance: the worker's thread count changes the assembly's summation order)
    r = simulate(sw.base.replace(tau_ve=100.0, tau_pe=10.0), compile="fast")
    assert float(ds["apparent_modulus"].sel(tau_ve=100.0, tau_pe=10.0)) == pytest.approx(r.apparent_modulus, rel=1e-6)
    hist = point_result(tmp_path, tau_ve=100.0, tau_pe=10.0)
    np.testing.assert_allclose(hist.force, r.force, rtol=1e-6, atol=1e-12)
    # re-running computes nothing; the dataset reloads from sweep.nc and from the store alike
    n_log = len(Store(tmp_path).log())
    sweep(sw, tmp_path, workers=2, progress=False)
    assert len(Store(tmp_path).log()) == n_log == 4
    import xarray as xr

    on_disk = xr.open_dataset(tmp_path / "sweep.nc")
    np.testing.assert_array_equal(on_disk["apparent_modulus"].values, load_sweep(tmp_path)["apparent_modulus"].values)
    assert status(tmp_path)["done"] == 4


def test_dask_local_cluster_runs_the_same_points(tmp_path):
    pytest.importorskip("dask.distributed")
    sw = tiny_sweep(n_ve=2, n_pe=1)
    ds = sweep(sw, tmp_path / "dask", dask_local=2, progress=False)
    ref = sweep(sw, tmp_path / "local", workers=1, progress=False)
    assert (ds["status"] == "done").all()
    np.testing.assert_allclose(ds["apparent_modulus"].values, ref["apparent_modulus"].values, rtol=1e-6)


def test_a_failing_point_is_recorded_and_does_not_stop_the_sweep(tmp_path):
    # one Newton iteration after the tangent predictor does not reach rtol 1e-12 and, with no step halving,
    # fails; 25 succeed
    sw = Sweep(base=Scene(**TINY, newton_rtol=1e-12, max_step_halvings=0),
               axes=(Axis.parse("tau_ve", [1.0]), Axis.parse("newton_max_iterations", [1, 25])), compile="fast")
    ds = sweep(sw, tmp_path, workers=1, progress=False)
    st = status(tmp_path)
    assert st["failed"] == 1 and st["done"] == 1 and st["pending"] == 0
    assert str(ds["status"].sel(newton_max_iterations=25).item()) == "done"
    from ngcyto.diagram import plot_sweep

    files = plot_sweep(tmp_path)  # not a (τ_ve, τ_pe) plane: E_A against the first axis
    assert [f.name for f in files] == ["apparent_modulus.png"] and files[0].stat().st_size > 0
    assert "ConvergenceError" in st["failures"][0]["error"]
    assert (ds["status"] == "failed").sum() == st["failed"]
    cli = subprocess.run([sys.executable, "-m", "ngcyto.cli", "sweep", "--status", str(tmp_path)],
                         capture_output=True, text=True)
    assert cli.returncode == 0 and "failed" in cli.stdout and "ConvergenceError" in cli.stdout
    # retrying the failure runs it again; failing again it stays recorded (it used to raise "neither
    # stored nor failed", the pool loop counting a fresh failure as a lost point)
    ds = sweep(sw, tmp_path, workers=1, progress=False, retry_failed=True)
    st = status(tmp_path)
    assert st["failed"] == 1 and st["done"] == 1 and st["pending"] == 0


def _start_cli_sweep(sweep_file, out, workers=2):
    return subprocess.Popen([sys.executable, "-m", "ngcyto.cli", "sweep", str(sweep_file), "--out", str(out),
                             "--workers", str(workers), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)


def _children(pid):
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout.split()
    return [int(p) for p in out]


def _wait_for_points(out, n, proc, timeout=240):
    t0 = time.time()
    while time.time() - t0 < timeout:
        done = len(list((Path(out) / "points").glob("*/point.json"))) if (Path(out) / "points").exists() else 0
        if done >= n:
            return done
        if proc.poll() is not None:
            raise AssertionError(f"sweep ended early: {proc.stderr.read().decode()[-2000:]}")
        time.sleep(0.2)
    raise AssertionError("timeout waiting for points")


def _write_tiny_file(path, n_ve=3, n_pe=2):
    sw = tiny_sweep(n_ve, n_pe)
    path.write_text(sw.to_toml())
    return sw


@pytest.mark.slow
def test_killing_a_worker_and_the_parent_loses_nothing_and_computes_nothing_twice(tmp_path):
    sweep_file = tmp_path / "s.toml"
    sw = _write_tiny_file(sweep_file, n_ve=4, n_pe=2)
    out = tmp_path / "out"
    # 1. kill one worker mid-sweep: the pool restarts and the sweep completes
    proc = _start_cli_sweep(sweep_file, out)
    _wait_for_points(out, 1, proc)
    workers = [p for p in _children(proc.pid) if p != proc.pid]
    victims = [p for p in workers if "resource_tracker" not in Path(f"/proc/{p}/cmdline").read_text()]
    assert victims, "no worker process found"
    os.kill(victims[-1], signal.SIGKILL)
    # 2. kill the parent once more points exist: its workers die with it (PR_SET_PDEATHSIG)
    done_before = _wait_for_points(out, 3, proc)
    workers = _children(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(1.0)
    assert not any(Path(f"/proc/{p}").exists() and "zombie" not in Path(f"/proc/{p}/status").read_text().lower()
                   for p in workers if "resource_tracker" not in _cmdline(p)), "orphaned workers survived"
    assert status(out)["done"] >= done_before
    # 3. resume: every point ends done, each computed exactly once
    rerun = subprocess.run([sys.executable, "-m", "ngcyto.cli", "sweep", str(sweep_file), "--out", str(out),
                            "--quiet"], capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    st = status(out)
    assert st["done"] == sw.size and st["failed"] == 0
    log = Store(out).log()
    done_events = [e["key"] for e in log if e["event"] == "done"]
    assert sorted(done_events) == sorted(point_key(s) for _, s in sw.points())  # each exactly once
    assert not [e for e in log if e["event"] == "duplicate"]
    for d in (out / "points").iterdir():
        assert (d / "point.json").exists() and (d / "timeseries.csv").exists()


def _cmdline(pid):
    try:
        return Path(f"/proc/{pid}/cmdline").read_text()
    except OSError:
        return ""


@pytest.mark.slow
def test_cli_sweep_and_plot(tmp_path):
    sweep_file = tmp_path / "s.toml"
    _write_tiny_file(sweep_file, n_ve=3, n_pe=3)
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "ngcyto.cli", "sweep", str(sweep_file), "--out", str(out), "--quiet"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "done 9, failed 0, pending 0" in run.stdout
    plot = subprocess.run([sys.executable, "-m", "ngcyto.cli", "plot", str(out)], capture_output=True, text=True)
    assert plot.returncode == 0, plot.stderr[-2000:]
    for name in ("fig4a_apparent_modulus.png", "fig6_log_gradients.png", "regime_labels.png",
                 "fig9_exponential_fits.png", "diagram.json"):
        assert (out / "figures" / name).stat().st_size > 0
    summary = json.loads((out / "figures" / "diagram.json").read_text())
    assert set(summary["boundaries"]) >= {"ve_low", "ve_high", "pe_low", "pe_high"}
    bad = subprocess.run([sys.executable, "-m", "ngcyto.cli", "sweep", "--status", str(tmp_path)],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "not a sweep directory" in bad.stderr


# ---------------------------------------------------------------------------- diagram analysis
def _synthetic(E_fn, n=25):
    import xarray as xr

    tv, tp = np.geomspace(1e-4, 5e3, n), np.geomspace(1e-4, 5e3, n)
    TV, TP = np.meshgrid(tv, tp, indexing="ij")
    return xr.Dataset({"apparent_modulus": (("tau_ve", "tau_pe"), E_fn(TV, TP))}, coords={"tau_ve": tv, "tau_pe": tp})


def test_log_gradients_of_a_known_field():
    ds = _synthetic(lambda v, p: 0.01 * np.log10(v) + 0.002 * np.log10(p) ** 2)
    g = log_gradients(ds)
    np.testing.assert_allclose(g["gE_ve"].values, 0.01, rtol=1e-10)
    lp = np.log10(ds["tau_pe"].values)
    expected = np.broadcast_to((0.004 * lp)[None, 1:-1], g["gE_pe"].values[:, 1:-1].shape)
    np.testing.assert_allclose(g["gE_pe"].values[:, 1:-1], expected, rtol=1e-6, atol=1e-12)
    ge = log_gradients(ds, log_base=math.e)
    np.testing.assert_allclose(ge["gE_ve"].values, 0.01 / math.log(10), rtol=1e-10)


def test_simplified_boundaries_recover_known_transitions():
    # E = f(τ_ve) (a + b f(τ_pe)) with sigmoids in log τ: the 1e-3 gradient contours are known in closed form
    s = lambda x, c, w: 1 / (1 + np.exp(-(np.log10(x) - c) / w))  # noqa: E731
    ds = _synthetic(lambda v, p: s(v, -2.0, 0.3) * (0.01 + 0.04 * s(p, 0.0, 0.3)), n=60)
    b = simplified_boundaries(ds)

    # analytic crossings for the II/III row (τ_pe large: amplitude 0.05) and the τ_pe column at τ_ve ≫ 1
    def crossing(amp, c, w, side):
        # amp * s'(x) = 1e-3 with s' = s(1-s)/w: solve s(1-s) = 1e-3 w / amp
        q = 1e-3 * w / amp
        s_val = (1 - math.sqrt(1 - 4 * q)) / 2
        z = math.log(s_val / (1 - s_val)) * w
        return 10 ** (c + (z if side == "low" else -z))

    assert math.log10(b["ve_low"]) == pytest.approx(math.log10(crossing(0.01 + 0.04 * 0.5, -2, 0.3, "low")), abs=0.15)
    assert math.log10(b["pe_low"]) == pytest.approx(math.log10(crossing(0.04, 0, 0.3, "low")), abs=0.1)
    assert math.log10(b["pe_high"]) == pytest.approx(math.log10(crossing(0.04, 0, 0.3, "high")), abs=0.1)
    assert not np.isfinite(b["ve_high"]) or b["ve_high"] > 1e-1  # the τ_ve sigmoid only has a lower side
    assert boundary_label(1e-3 * b["ve_low"], 1.0, b) == "I"
    assert boundary_label(1e3, 10 * b["pe_high"], dict(b, ve_high=10.0)) == "III"
    assert boundary_label(1e3, 0.1 * b["pe_low"], dict(b, ve_high=10.0)) == "VI"
    assert boundary_label(1.0, 1.0, dict(b, ve_high=10.0)) == "V"


def test_exponential_fit_recovers_its_parameters():
    tau = np.geomspace(1e-4, 5e3, 20)
    E = 0.003 + 0.05 * relaxation_factor(tau, 0.2)
    f = fit_exponential(tau, E)
    assert f["E0"] == pytest.approx(0.003, abs=1e-6) and f["E1"] == pytest.approx(0.05, rel=1e-4)
    assert f["T"] == pytest.approx(0.2, rel=1e-3) and f["r2"] > 0.999999
    with pytest.raises(ValueError, match="need ≥ 4"):
        fit_exponential(tau[:3], E[:3])


def test_an_unguarded_script_can_sweep_with_worker_processes(tmp_path):
    # studies are scripts without `if __name__ == "__main__"`: spawned workers must not re-run them
    sweep_file = tmp_path / "s.toml"
    _write_tiny_file(sweep_file, n_ve=2, n_pe=1)
    script = tmp_path / "study.py"
    script.write_text("import sys\nfrom ngcyto.sweeps import sweep\nprint('MAIN RUN', flush=True)\n"
                      f"ds = sweep({str(sweep_file)!r}, {str(tmp_path / 'out')!r}, workers=2, progress=False)\n"
                      "print('DONE', int((ds.status == 'done').sum()))\n")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.count("MAIN RUN") == 1 and "DONE 2" in proc.stdout


def test_a_sweep_over_the_power_law_exponent(tmp_path):
    """Sweeps can vary β (issue 36 item 3): one structure for every β (the series' length changes with it, the forms
    do not); more relaxation with a larger β, and each point is a direct simulation of its scene."""
    base = Scene(**TINY, relaxation="power-law", power_law_exponent=0.3, tau_ve=0.01)
    sw = Sweep(base=base, axes=(Axis.parse("power_law_exponent", [0.1, 0.3, 0.6]),), compile="fast")
    ds = sweep(sw, tmp_path, workers=1, progress=False)
    assert (ds["status"] == "done").all()
    ea = ds["apparent_modulus"].values
    assert ea[0] > ea[1] > ea[2] > 0, ea
    r = simulate(base.replace(power_law_exponent=0.6), compile="fast")
    assert float(ea[2]) == pytest.approx(r.apparent_modulus, rel=1e-6)
