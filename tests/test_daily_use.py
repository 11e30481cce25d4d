"""Daily use (issue 21): physical units end to end, strict files, figures that read right, CLI errors that help,
Ctrl-C that keeps the work."""
import json
import math
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from ngcyto import Result, Scene, simulate
from ngcyto.cli import main
from ngcyto.physical import SERIES_UNITS

TINY = dict(domain_size=10.0, h_bead=0.2, h_far=2.0, hold_time=0.1, dt=0.02, output_times=())


# ---------------------------------------------------------------------------------------- physical units
def test_from_physical_gives_table_1_groups_exactly():
    pytest.importorskip("pint")
    # a = 1 µm, V = 0.5 µm/s, c = 200 Pa, t_ve = 4 s, k = 2e-14 m^4/(N s), μ = 3 mPa s, D = 80 nm, hold 6 s
    s = Scene.from_physical(bead_diameter="1 um", speed="0.5 um/s", stiffness="200 Pa", t_ve="4 s",
                            k="2e-14 m^4/(N s)", mu="3 mPa*s", travel="80 nm", hold_time="6 s", alpha=1.05)
    a, V, c = 1e-6, 0.5e-6, 200.0
    assert s.tau_ve == pytest.approx(V * 4 / a, rel=1e-14)  # 2
    assert s.tau_pe == pytest.approx(V * a / (c * 2e-14), rel=1e-14)  # 0.125
    assert s.tau_vis == pytest.approx(V * 3e-3 / (c * a), rel=1e-14)
    assert s.displacement == pytest.approx(0.08, rel=1e-14) and s.hold_time == pytest.approx(3.0, rel=1e-14)
    assert (s.bead_diameter, s.bead_speed, s.stiffness, s.alpha) == (a, V, c, 1.05)
    # the radius is half the unit of length, not the unit (issue 19 item 1)
    r = Scene.from_physical(bead_radius="0.5 um", speed="0.5 um/s", stiffness="200 Pa", t_ve="4 s")
    assert r.tau_ve == s.tau_ve and r.bead_diameter == a
    # back to SI: every value recovered, D_p = k M with M the drained constrained modulus
    from ngcyto.moduli import small_strain_moduli

    ph = s.physical()
    for name, value in dict(t_ve=4.0, k=2e-14, mu=3e-3, travel=80e-9, hold_time=6.0, time_unit=2.0,
                            force_unit=math.pi * a * a * c).items():
        assert ph[name] == pytest.approx(value, rel=1e-12), name
    assert ph["D_p"] == pytest.approx(2e-14 * small_strain_moduli(s)["M"] * c, rel=1e-12)


def test_physical_table_in_toml_round_trips(tmp_path):
    pytest.importorskip("pint")
    text = ('[physical]\nbead_diameter = "2 um"\nspeed = "1 um/s"\nstiffness = "1 kPa"\nt_ve = "inf"\n'
            'k = "5e-15 m^4/(N s)"\n\n[material]\nalpha = 1.1\n')
    s = Scene.from_toml_text(text)
    assert s.tau_ve == math.inf and s.tau_pe == pytest.approx(1e-6 * 2e-6 / (1e3 * 5e-15)) and s.alpha == 1.1
    s.to_toml(tmp_path / "s.toml")
    assert Scene.from_toml(tmp_path / "s.toml") == s  # the scales are stored in SI: exact round trip
    assert s.identity() == s.replace(bead_diameter=None, bead_speed=None, stiffness=None).identity()


@pytest.mark.parametrize("physical, match", [
    (dict(speed="1 um/s", stiffness="100 Pa"), "exactly one of diameter and radius"),
    (dict(bead_diameter="1 um", stiffness="100 Pa"), "speed"),
    (dict(bead_diameter="1 um", speed="1 um/s", stiffness="100 nm"), r"stiffness .*\[pressure\]"),
    (dict(bead_diameter="1 um", speed="-1 um/s", stiffness="1 Pa"), "speed="),
    (dict(bead_diameter="1 um", speed="1 um/s", stiffness="1 Pa", viscosity="1 Pa s"), "'viscosity'"),
])
def test_physical_bad_input_is_named(physical, match):
    pytest.importorskip("pint")
    with pytest.raises(ValueError, match=match):
        Scene.from_physical(**physical)


def test_physical_and_nondimensional_given_twice_is_refused():
    pytest.importorskip("pint")
    with pytest.raises(ValueError, match="tau_ve is given twice"):
        Scene.from_dict({"physical": dict(bead_diameter="1 um", speed="1 um/s", stiffness="1 Pa", t_ve="1 s"),
                         "material": {"tau_ve": 2.0}})


def test_results_of_a_physical_scene_carry_si_columns(tmp_path):
    pytest.importorskip("pint")
    xr = pytest.importorskip("xarray")
    scene = Scene.from_physical(bead_diameter="1 um", speed="1 um/s", stiffness="100 Pa", t_ve="1 s",
                                k="1e-14 m^4/(N s)", **TINY)
    r = simulate(scene, diagnostics=True)  # the bead pressures carry Pa
    r.save(tmp_path)
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert {"time [s]", "force [N]", "force_skeleton [N]", "force_pore [N]", "bead_displacement [m]",
            "pore_pressure_bead [Pa]"} <= set(header)
    assert not [k for k in r.series if k not in SERIES_UNITS and k != "newton_iterations"]  # every series has a unit
    table = np.loadtxt(tmp_path / "timeseries.csv", delimiter=",", skiprows=1)
    assert np.allclose(table[:, header.index("force [N]")], r.force * math.pi * 1e-12 * 100, rtol=1e-12)
    assert np.allclose(table[:, header.index("time [s]")], r.time * 1.0, rtol=1e-12)
    ds = xr.open_dataset(tmp_path / "timeseries.nc")
    assert ds["force_N"].attrs["units"] == "N" and "F_sk + F_pore" in ds["force_N"].attrs["long_name"]
    assert ds["force"].attrs["units"] == "1" and ds["time"].attrs["long_name"]
    assert ds.attrs["physical_D_p"] == pytest.approx(scene.physical()["D_p"])
    assert "physical_D_p: m^2/s" in ds.attrs["physical_units"]
    assert Result.load(tmp_path).series.keys() == r.series.keys()  # SI columns derived, not stored twice


def test_cli_run_reports_piconewtons_for_a_physical_scene(tmp_path, capsys):
    pytest.importorskip("pint")
    (tmp_path / "s.toml").write_text(
        '[physical]\nbead_diameter = "1 um"\nspeed = "1 um/s"\nstiffness = "100 Pa"\nt_ve = "1 s"\n'
        'k = "1e-14 m^4/(N s)"\n\n[mesh]\nh_bead = 0.2\nh_far = 2.0\n\n'
        '[protocol]\ndomain_size = 10.0\nhold_time = 0.1\noutput_times = []\n\n[time]\ndt = 0.02\n')
    assert main(["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"), "--quiet", "--compile", "none"]) == 0
    out = capsys.readouterr().out
    assert " pN" in out and "D_p" in out and " Pa" in out and "nondimensional" not in out
    refit = Scene.from_toml(tmp_path / "o" / "scene.toml")  # the scene as run keeps its scales
    assert refit.stiffness == 100.0 and refit.bead_diameter == 1e-6


# ---------------------------------------------------------------------------------------- strict files
def test_json_files_are_strict():
    from ngcyto.jsonio import dumps

    text = dumps({"a": float("nan"), "b": np.float64(float("inf")), "c": np.arange(2), "d": (1.5,)})
    assert json.loads(text) == {"a": None, "b": "inf", "c": [0, 1], "d": [1.5]}
    assert Scene.from_dict(json.loads(dumps({"tau_pe": math.inf}))).tau_pe == math.inf


def test_fields_are_a_time_series_with_a_pvd(tmp_path):
    r = simulate(Scene(**{**TINY, "output_times": (0.04, 0.1)}), vtk_dir=str(tmp_path))
    pvd = ET.parse(tmp_path / "fields.pvd").getroot()
    steps = [(float(d.get("timestep")), d.get("file")) for d in pvd.iter("DataSet")]
    assert [t for t, _ in steps] == pytest.approx([0.04, 0.1])
    assert all((tmp_path / f).exists() for _, f in steps) and len(r.field_files) == 2


def test_summary_names_the_field_files_relative_to_its_directory(tmp_path, monkeypatch):
    """summary.json's field_files open from the output directory (they were relative to the working directory);
    Result.load gives paths that open from where it was called."""
    monkeypatch.chdir(tmp_path)
    r = simulate(Scene(**{**TINY, "output_times": (0.04,)}), vtk_dir="run/fields")
    r.save("run")
    listed = json.loads((tmp_path / "run" / "summary.json").read_text())["field_files"]
    assert listed and all(not f.startswith("run") and (tmp_path / "run" / f).exists() for f in listed)
    assert all(Path(f).exists() for f in Result.load("run").field_files)


def test_numpy_numbers_are_stored_and_shown_plain():
    s = Scene(tau_ve=np.float64(0.39))
    assert type(s.tau_ve) is float and repr(s) == "Scene(tau_ve=0.39)"
    with pytest.raises(ValueError, match=r"^tau_ve=-1\.0: allowed range"):
        Scene(tau_ve=np.float64(-1.0))


# ---------------------------------------------------------------------------------------- figures
def _label_grid(tv, tp, label="V"):
    xr = pytest.importorskip("xarray")
    return xr.Dataset({"label": (("tau_ve", "tau_pe"), np.full((len(tv), len(tp)), label))},
                      coords={"tau_ve": tv, "tau_pe": tp})


def test_regime_label_cells_meet_at_geometric_midpoints():
    from ngcyto.diagram import log_cell_edges, plot_regime_labels

    tv, tp = [0.1, 1.0, 10.0], [1e-4, 1e-2, 1.0, 100.0]
    assert np.allclose(log_cell_edges(tv), [10 ** -1.5, 10 ** -0.5, 10 ** 0.5, 10 ** 1.5])
    fig = plot_regime_labels(_label_grid(tv, tp), dict(ve_low=np.nan, ve_high=np.nan, pe_low=np.nan,
                                                        pe_high=np.nan), 1.0)
    mesh = fig.axes[0].collections[0].get_coordinates()  # (ny + 1, nx + 1, 2) cell corners
    assert np.allclose(mesh[0, :, 0], log_cell_edges(tv)) and np.allclose(mesh[:, 0, 1], log_cell_edges(tp))
    assert np.isclose(mesh[0, 1, 0], 10 ** -0.5)  # ≈ 0.32, not the linear midpoint 0.55


def test_fig9_panels_without_a_fit_say_so_and_warn_nothing():
    from ngcyto.diagram import plot_fits

    ds = _label_grid([0.1, 1.0, 10.0], [0.1, 1.0, 10.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # "No artists with labels found to put in legend" was one
        fig = plot_fits(ds, {"fits": {}})
    for ax in fig.axes:
        assert ax.lines or any("no " in t.get_text() for t in ax.texts)


def test_fig4a_labels_only_regions_inside_the_sweep():
    from ngcyto.diagram import _region_centres

    tv, tp = np.array([1e-2, 1e2]), np.array([1e-2, 1e2])
    # the high-τ_ve boundary lies beyond the sweep: regions III, IV, VI are not in the figure
    centres = _region_centres(dict(ve_low=0.1, ve_high=1e4, pe_low=0.1, pe_high=10.0), tv, tp)
    assert set(centres) == {"I", "II", "V", "VII"}
    assert all(tv[0] < x < tv[-1] and tp[0] < y < tp[-1] for x, y in centres.values())


def test_plot_refuses_a_sweep_too_small_for_the_diagram(tmp_path, monkeypatch, capsys):
    import ngcyto.diagram as diagram

    (tmp_path / "sweep.toml").write_text("")
    ds = _label_grid([0.1, 1.0], [0.1, 1.0, 10.0])
    ds["apparent_modulus"] = (("tau_ve", "tau_pe"), np.ones((2, 3)))
    monkeypatch.setattr(diagram, "load_sweep", lambda d: ds)
    assert main(["plot", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "at least 3 values" in err and "2 on tau_ve" in err
    assert not (tmp_path / "figures").exists()  # a refused sweep leaves no empty figures/
    assert main(["plot", str(tmp_path), "--out", str(tmp_path / "figs")]) == 2 and not (tmp_path / "figs").exists()


def test_force_plots_label_every_axis():
    from ngcyto.plotting import plot_forces

    fig = plot_forces(simulate(Scene(**TINY)))
    assert all(ax.get_xlabel() and ax.get_ylabel() for ax in fig.axes)
    # the unit the NetCDF names, and the reaction curve (2-5x F) said to be the mixture's total force
    assert all(ax.get_ylabel() == "force (π a² c)" for ax in fig.axes)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("total force" in t and "0.2–0.6" in t for t in labels) and any("F_sk + F_pore" in t for t in labels)


# ---------------------------------------------------------------------------------------- CLI
def test_version(capsys):
    from ngcyto import __version__

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"ngcyto {__version__}"


@pytest.mark.parametrize("command", [["run"], ["run", "regime-IV"], ["sweep", "SWEEP"],
                                     ["fit", "DATA", "--diameter", "1um", "--speed", "1um/s", "--distance", "50nm"]])
def test_out_naming_a_file_is_refused_before_any_work(tmp_path, capsys, command):
    (tmp_path / "taken").write_text("x")
    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text('[axes]\ntau_ve = [1.0]\n')
    data = tmp_path / "d.csv"
    data.write_text("time [s], force [pN]\n" + "\n".join(f"{0.1 * i},{i}" for i in range(30)) + "\n")
    argv = [str(sweep_file) if c == "SWEEP" else str(data) if c == "DATA" else c for c in command]
    assert main(argv + ["--out", str(tmp_path / "taken")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out" in err and "not a directory" in err
    # a directory below a file: the file is named, not a permission
    assert main(argv + ["--out", str(tmp_path / "taken" / "sub")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a file, not a directory" in err and "permission" not in err


def test_recording_messages_count_from_one_and_do_not_dump_columns(tmp_path):
    pytest.importorskip("pint")
    from ngcyto.recording import Recording, read_recording

    t = np.linspace(0, 1, 30)
    t[5] = t[4]
    with pytest.raises(ValueError, match=r"sample 6 \(counting from 1, t=0\.137931 s\) follows t=0\.137931 s"):
        Recording(time=t, force=np.ones(30), diameter=1e-6, speed=1e-6, distance=5e-8)
    (tmp_path / "w.csv").write_text("time [s], force [nm]\n" + "\n".join(f"{i},{i}" for i in range(200)) + "\n")
    with pytest.raises(ValueError) as exc:
        read_recording(tmp_path / "w.csv", diameter="1 um", speed="1 um/s", distance="50 nm")
    assert "values in nm" in str(exc.value) and "199" not in str(exc.value) and "[force]" in str(exc.value)
    # a semicolon-separated file is read (tests/test_instruments.py); a header without a force column says which
    # separators are understood
    (tmp_path / "s.csv").write_text("time [s];strain [1]\n0;1\n1;2\n")
    with pytest.raises(ValueError, match="has no 'force' column .*separated by commas, tabs or semicolons"):
        read_recording(tmp_path / "s.csv", diameter="1 um", speed="1 um/s", distance="50 nm")


def test_interrupted_run_keeps_its_finished_steps(tmp_path):
    def stop_after_three(problem, t, count=[0]):
        count[0] += 1
        if count[0] == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):  # the library default: an interrupt is an interrupt
        simulate(Scene(**TINY), callback=lambda p, t: stop_after_three(p, t, [2]))
    r = simulate(Scene(**TINY), callback=stop_after_three, keep_on_interrupt=True)
    assert r.interrupted and r.time.size == 4 and all(v.size == 4 for v in r.series.values())
    assert r.apparent_modulus is None  # stopped inside the loading (5 steps of 0.02): no E_A to report
    r.save(tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["interrupted"] is True


def test_cli_run_on_ctrl_c_saves_what_it_has(tmp_path, monkeypatch, capsys):
    import sys

    sim = sys.modules["ngcyto.simulate"]  # the module (the package exports the function under its name)

    real = sim.simulate

    def interrupted_after_two_steps(scene, **kw):
        def stop(problem, t, n=[0]):
            n[0] += 1
            if n[0] == 2:
                raise KeyboardInterrupt
        return real(scene, callback=stop, **kw)

    monkeypatch.setattr(sim, "simulate", interrupted_after_two_steps)
    Scene(**TINY).to_toml(tmp_path / "s.toml")
    code = main(["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"), "--quiet", "--compile", "none"])
    assert code == 130
    out = capsys.readouterr().out
    assert "interrupted" in out and "2 finished steps are saved" in out
    assert "units          : nondimensional" in out and "pi a^2 c" in out  # the default output says its units
    # stopped inside the loading: neither an end of loading nor an end of hold is reported, the last step is
    assert "F end loading" not in out and "F end hold" not in out and "F last step" in out
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["interrupted"] is True
    assert Result.load(tmp_path / "o").time.size == 3


@pytest.mark.parametrize("command", ["sweep", "fit", "batch"])
def test_ctrl_c_in_a_sweep_or_a_fit_ends_in_one_line(tmp_path, monkeypatch, capsys, command):
    import sys

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    if command == "sweep":
        monkeypatch.setattr(sys.modules["ngcyto.sweeps"], "sweep", interrupted)
        (tmp_path / "s.toml").write_text('[axes]\ntau_ve = [1.0, 2.0]\n')
        argv = ["sweep", str(tmp_path / "s.toml")]
    elif command == "fit":
        import ngcyto.fitting

        monkeypatch.setattr(ngcyto.fitting, "fit", interrupted)
        (tmp_path / "d.csv").write_text("time [s], force [pN]\n0,1\n")
        argv = ["fit", str(tmp_path / "d.csv"), "--diameter", "1um"]
    else:  # a batch keeps the recordings it finished (each in its folder): it resumes
        import ngcyto.fitting.batch

        monkeypatch.setattr(ngcyto.fitting.batch, "fit_batch", interrupted)
        argv = ["fit", str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "--diameter", "1um"]
    assert main(argv + ["--out", str(tmp_path / "o")]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "interrupted" in err
    assert ("nothing was written" in err) if command == "fit" else ("run the same command to resume" in err)
