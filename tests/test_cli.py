"""`ngcyto run` on a tiny scene writes every output."""
import json
import subprocess
import sys

import numpy as np

from ngcyto import Result, Scene


def test_cli_run_writes_every_output(tmp_path):
    scene = Scene(domain_size=10.0, h_bead=0.2, h_far=2.0, hold_time=0.1, dt=0.02, output_times=(0.1, 0.2))
    scene.to_toml(tmp_path / "tiny.toml")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "ngcyto.cli", "run", str(tmp_path / "tiny.toml"), "--out", str(out),
                           "--quiet", "--compile", "none"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "E_A" in proc.stdout and "five-field (auto) formulation" in proc.stdout  # the unknowns the run built
    for name in ("scene.toml", "timeseries.csv", "timeseries.nc", "summary.json", "forces.png"):
        assert (out / name).stat().st_size > 0, name
    vtus = sorted((out / "fields").glob("*.vtu"))
    assert len(vtus) == 2 and (out / "fields" / "fields.pvd").exists()
    assert b"p_pore" in vtus[0].read_bytes()[:5000]
    r = Result.load(out)
    assert r.scene == scene.replace(compile="none")  # the scene, run with the --compile given
    assert r.time[-1] == np.float64(0.2) or abs(r.time[-1] - 0.2) < 1e-12
    assert json.loads((out / "summary.json").read_text())["apparent_modulus"] == r.apparent_modulus
    import xarray as xr
    ds = xr.open_dataset(out / "timeseries.nc")
    assert np.allclose(ds["force"].values, r.force)


def test_cli_rejects_bad_scene(tmp_path):
    (tmp_path / "bad.toml").write_text("[scene]\nphi0 = 1.5\n")
    proc = subprocess.run([sys.executable, "-m", "ngcyto.cli", "run", str(tmp_path / "bad.toml"), "--out",
                           str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "phi0" in proc.stderr


def test_cli_rejects_bad_thread_count(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "ngcyto.cli", "run", "--threads", "0", "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "--threads" in proc.stderr and not (tmp_path / "o").exists()


def test_cli_rejects_unknown_linear_solver(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "ngcyto.cli", "run", "--linear-solver", "mumps", "--out",
                           str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "--linear-solver" in proc.stderr and "umfpack" in proc.stderr
    assert not (tmp_path / "o").exists()


def test_simulate_threads_is_validated_and_restored():
    import ngsolve as ngs
    import pytest

    from ngcyto import simulate

    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="threads"):
            simulate(Scene(), threads=bad)
    before = ngs.GetNumThreads()
    simulate(Scene(domain_size=10.0, h_bead=0.25, h_far=2.0, hold_time=0.0, dt=0.05, output_times=()), threads=2)
    assert ngs.GetNumThreads() == before


def test_cli_help_documents_run():
    proc = subprocess.run([sys.executable, "-m", "ngcyto.cli", "run", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "--out" in proc.stdout


def test_result_save_load_round_trip(tmp_path):
    from ngcyto import simulate
    r = simulate(Scene(domain_size=10.0, h_bead=0.2, h_far=2.0, hold_time=0.0, dt=0.02))
    r.save(tmp_path / "r")
    q = Result.load(tmp_path / "r")
    assert np.array_equal(q.force, r.force) and q.apparent_modulus == r.apparent_modulus
    assert q.stats["ndof"] == r.stats["ndof"]
