"""Every study runs as a notebook in quick mode (papermill), and its test asserts the headline numbers it writes
(``studies/_headline.py``), as scikit-fem's tests do for its examples.  Quick mode runs coarse meshes: the
checks are the study's claims (a direction, an ordering, a label, convergence), with the tolerance a coarse
mesh allows stated where it is looser than the full study's."""
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

STUDIES = Path(__file__).parent.parent / "studies"
SCRIPTS = sorted(p.name for p in STUDIES.glob("*.py") if not p.name.startswith(("bench_", "_")))


def test_every_study_is_registered():
    assert set(SCRIPTS) == {"axisymmetric.py", "baseline_regimes.py", "brinkman_fig7b.py", "brinkman_walls.py", "custom_experiment.py",
                            "domain_size.py", "getting_started.py", "fit_correlated_noise.py", "fit_si_recovery.py",
                            "measure_arrangements.py", "p1_vs_taylor_hood.py", "prestretch.py",
                            "regime_diagram.py", "extremes.py", "fit_synthetic.py", "presets.py",
                            "mesh_convergence.py", "quadrature.py", "regime_diagram_3d.py", "prony_series.py",
                            "dynamic_moduli.py", "large_travel.py", "creep_regimes.py",
                            "cycles_regimes.py", "indentation_regimes.py", "filament_families.py"}


def _increasing(xs):
    return all(b > a for a, b in zip(xs, xs[1:]))


def check_axisymmetric(h):
    # a sphere's drag converges as the container grows: E_A(L) = E_inf + b/L within 1 % on the quick mesh, with
    # E_inf within 3 % of the Stokes–Kelvin 3G of the isotropic network at degree 11 (0.5248); the planar disc
    # keeps falling (1/ln L): its E_A changes more from L 20 to 40 than the sphere's does
    assert h["inverse_L_fit_error"] < 0.01, h
    assert abs(h["E_inf"] / 0.5248 - 1) < 0.03, h
    E3, E2 = h["E_A_axisymmetric"], h["E_A_planar"]
    assert E2[-2] / E2[-1] - 1 > 2 * (E3[-2] / E3[-1] - 1), h
    for row in h["baselines"]:  # the axisymmetric scene labels the baseline as its regime
        assert row["label_axisymmetric"] == row["regime"], row


def check_prony_series(h):
    # the default series meets its 1 % everywhere with 1–2 terms per decade and φ(0) = Σ g_i = 1 to it; one term per
    # decade misses 1 % somewhere (β ≥ 0.5 over long runs), two per decade never do
    assert all(d["error"] <= h["tolerance"] and d["per_decade"] in (1, 2) for d in h["defaults"]), h
    assert all(abs(d["weight_sum"] - 1) <= h["tolerance"] for d in h["defaults"]), h
    assert h["worst_error"]["1"] > h["tolerance"] > h["worst_error"]["2"], h


def check_filament_families(h):
    # the paper's axes network, impermeable, loses ellipticity ahead of the bead during the ramp on both quick meshes
    # (its shear stiffness along the axes is 0.0099 c); a diagonal pair stiffens the pull several-fold, less when
    # pre-compressed than when pre-stretched, and neither loses ellipticity; the isotropic network does not either,
    # and a family along the pull axis stiffens the sphere's pull even pre-compressed (its filaments' own stiffness)
    c = h["cases"]
    for row in h["paper_network_by_mesh"].values():
        assert row["non_elliptic_max"] > 0 and row["first_loss"] <= 0.1, h
    paper = c["planar, paper network, impermeable"]["E_A"]
    stretched = c["planar, + stretched diagonal pair, impermeable"]
    compressed = c["planar, + compressed diagonal pair, impermeable"]
    assert stretched["E_A"] > compressed["E_A"] > 2 * paper, h
    assert stretched["non_elliptic_max"] == compressed["non_elliptic_max"] == 0, h
    iso, axial = c["axisymmetric, isotropic network"], c["axisymmetric, + compressed axial family"]
    assert iso["non_elliptic_max"] == 0 and axial["E_A"] > iso["E_A"], h


def check_large_travel(h):
    # every case reaches the study's travel on the quick mesh (0.3); the elastic sphere stiffens with the strain (the
    # filaments' energy is superquadratic) while the elastic disc stays within 5 % of its small-travel secant; the
    # relaxing regime V softens over the longer ramp in both
    assert all(r["stopped"] is None and r["travel"] >= 0.999 * h["travel"] for r in h["reached"].values()), h
    assert h["secant_change"]["axisymmetric/elastic"] > 0 and abs(h["secant_change"]["planar/elastic"]) < 0.05, h
    assert all(h["secant_change"][f"{g}/regime V"] < -0.05 for g in ("planar", "axisymmetric")), h
    # the planar axes network loses ellipticity ahead of the bead past the paper's travel, the isotropic sphere's does not
    assert all(h["reached"][f"planar/{c}"]["non_elliptic_max"] > 0 for c in ("elastic", "regime V")), h
    assert all(h["reached"][f"axisymmetric/{c}"]["non_elliptic_max"] == 0 for c in ("elastic", "regime V")), h


def check_dynamic_moduli(h):
    # every oscillation converged; the elastic regime III is solid-like (tan δ < 0.05) at every frequency, the
    # viscous regime I liquid-like (tan δ > 5); II crosses over within 10 % of the Maxwell frequency 1/(2π τ_ve)
    assert h["converged"], h
    assert all(t < 0.05 for t in h["tan_delta"]["III"]) and all(t > 5 for t in h["tan_delta"]["I"]), h
    assert abs(h["crossover"]["II"] / h["maxwell_crossover"]["II"] - 1) < 0.1, h
    # the ramp-and-hold's Fourier transform gives the same G* within 2 % of |G*| where the steps resolve the response
    # (II, V; measured 1.1e-2 on the quick mesh, at f = 0.03), and in regime I differs by the oscillation's known
    # phase error, G′ = G″ π/40 at 40 steps a period (within 5 % of it)
    assert h["ft_difference"]["II"] < 0.02 and h["ft_difference"]["V"] < 0.02, h
    assert abs(h["ft_difference"]["I"] / (math.pi / 40) - 1) < 0.05, h


def check_creep_regimes(h):
    # under the held force the elastic regime III stops (within 1 % of the driven ramp's travel, and of it over the
    # hold), the Maxwell fluid of regime I flows on (more than 5× its travel at the end of the ramp), and regime V
    # creeps in between
    g = h["growth"]
    assert abs(h["travel_at_ramp_end_over_ramp"]["III"] - 1) < 0.01 and g["III"] < 1.01, h
    assert g["I"] > 5 and 1.05 < g["V"] < g["I"], h


def check_indentation_regimes(h):
    # every experiment (bead, flat punch, sphere) separates the quick study's three regimes at 2 %; III (elastic over
    # the hold) keeps 98 % of its force in each; V (τ_ve = τ_pe = 1) relaxes further than VII (τ_pe = 1e-4: drained,
    # the network alone) in each (measured 0.33/0.40, 0.29/0.53, 0.35/0.50)
    assert all(len(p) == 3 for p in h["separated"].values()), h
    for e in ("bead", "flat punch", "sphere"):
        assert h["relaxed"][f"{e} III"] > 0.98 and h["relaxed"][f"{e} V"] < h["relaxed"][f"{e} VII"], h


def check_cycles_regimes(h):
    # the second law: no cycle does negative work on the medium; the elastic regime III closes its loop (loss below
    # 1 % of the loading's elastic work) and repeats its peak force within 1 %; regime V dissipates (loss over 3 %,
    # ten times III's) and its peak force falls over the cycles; the work per cycle has converged in Δt (1 % at half
    # the step)
    reg = h["regimes"]
    assert all(w >= 0 for r in reg.values() for w in r["work"]), h
    assert max(reg["III"]["loss_fraction"]) < 0.01 and abs(reg["III"]["peak_ratio"] - 1) < 0.01, h
    assert min(reg["V"]["loss_fraction"]) > max(0.03, 10 * max(reg["III"]["loss_fraction"])), h
    assert reg["V"]["peak_ratio"] < 0.98, h
    assert all(r["work_change_half_dt"] < 0.01 for r in reg.values()), h


def check_baseline_regimes(h):
    # each Fig. 5 baseline is classified as its own regime by its force curve
    assert all(label == case.split("/")[0] for case, label in h["labels"].items()), h["labels"]


def check_brinkman_fig7b(h):
    darcy = h["apparent_modulus"]["darcy"]
    for method in ("strong", "nitsche"):
        brinkman = h["apparent_modulus"][f"{method}/0.0001"]
        assert _increasing(darcy) and _increasing(brinkman), h  # E_A rises from the drained to the undrained limit
        assert abs(brinkman[-1] / darcy[-1] - 1) < 0.01, h  # undrained: no flow, so no viscous drag on it


def check_brinkman_walls(h):
    rows = h["rows"]  # [part, tau_pe, tau_vis, method, mesh, E_A, E_A of Darcy on that mesh]
    limit = {(r[1], r[3]): r[5] / r[6] - 1 for r in rows if r[0] == "darcy-limit"}  # method: formulation/no_slip
    for tau_pe, method in limit:  # Nitsche's walls fade with τ_vis; the strong ones keep an unresolved layer
        formulation = method.split("/")[0]
        assert 0 < limit[tau_pe, f"{formulation}/nitsche"] < 0.6 * limit[tau_pe, f"{formulation}/strong"], limit
    # against the mixed Darcy run (Brinkman's space at τ_vis = 0) Nitsche's τ_vis = 1e-9 is Darcy to the target's
    # 0.3 %; the strong walls' layer is not
    mixed = {(r[1], r[3]): r[5] / r[6] - 1 for r in rows if r[0] == "darcy-limit-mixed"}
    for tau_pe, method in mixed:
        if method.endswith("/nitsche"):
            assert abs(mixed[tau_pe, method]) < 3e-3 < mixed[tau_pe, method.replace("nitsche", "strong")], mixed
    conv = {(r[1], r[2], r[3], r[4]): r[5] for r in rows if r[0] == "convergence"}
    for tau_pe, tau_vis, method, mesh in conv:
        if method == "five-field/nitsche/auto" and mesh == "h/1":  # the default moves less under h/2 than the former
            def change(m):
                return abs(conv[tau_pe, tau_vis, m, "h/2"] / conv[tau_pe, tau_vis, m, "h/1"] - 1)
            assert change("five-field/nitsche/auto") < 0.5 * change("reduced/strong/none"), (tau_pe, tau_vis)


def check_custom_experiment(h):
    assert 0 < h["shear_force_after_hold"] < h["peak_shear_force"], h  # the block relaxes during the hold


def check_domain_size(h):
    assert all(b < a for a, b in zip(h["apparent_modulus"], h["apparent_modulus"][1:])), h  # E_A falls with L
    # the planar 1/ln L law of a linear medium; 15 % on the quick mesh (h_bead 0.2, L ≤ 40)
    assert abs(h["ratio_measured"] / h["ratio_expected_2d_linear"] - 1) < 0.15, h


def check_extremes(h):
    assert h["points"] > 0 and h["not_converged"] == 0, h


def check_fit_synthetic(h):
    for line in h["summary"]:  # every draw's interval contains the truth, and the label is right
        assert line["tau_ve_coverage"] == 1 and line["tau_pe_coverage"] == 1 and line["c_coverage"] == 1, line
        assert line["c_median_error"] < 0.05 and line["label_correct"] == 1, line


def check_fit_correlated_noise(h):
    c = h["coverage"]
    assert c["ar1/auto"]["ar1_detected"] == 1 and c["ar1/iid"]["ar1_detected"] == 0, c  # detected, or not asked
    # the AR(1) correction widens the intervals and covers at least as often as the independent-noise ones
    assert c["ar1/auto"]["tau_ve_width_decades"] > 1.5 * c["ar1/iid"]["tau_ve_width_decades"], c
    assert all(c["ar1/auto"][k] >= c["ar1/iid"][k] for k in ("tau_ve", "tau_pe", "c")), c


def check_fit_si_recovery(h):
    # with the diameter as the unit every SI value comes back (the tolerances of tests/test_fit.py's SI test);
    # with the radius as the unit t_ve (a pure time) still does, while c and k·c are far off
    d, r = h["diameter"], h["radius_as_unit"]
    assert abs(d["t_ve"] - 1) < 0.1 and abs(d["k"] - 1) < 0.15 and abs(d["c"] - 1) < 0.05, h
    assert abs(r["t_ve"] - 1) < 0.1 and r["c"] > 1.5 and r["kc"] < 0.5, h


def check_getting_started(h):
    assert _increasing(h["E_A_against_tau_ve"]), h  # less relaxation during the ramp: stiffer
    # the fit of a 2 %-noise recording of the scene recovers t_ve and c (100 Pa)
    assert abs(h["t_ve_fitted"] / h["t_ve_true"] - 1) < 0.1 and abs(h["c_fitted"] / 100.0 - 1) < 0.05, h


def check_measure_arrangements(h):
    E, relaxed = h["apparent_modulus"], h["relaxed"]
    for regime in {k.split("/")[0] for k in E}:  # the standard linear solid keeps S_hyp: stiffer, relaxes less
        assert E[f"{regime}/sls"] > E[f"{regime}/maxwell"], h
        assert relaxed[f"{regime}/sls"] <= relaxed[f"{regime}/maxwell"], h


def check_mesh_convergence(h):
    for layer in {r["layer_refinement"] for r in h["rows"]}:
        E = [r["force"] for r in h["rows"] if r["layer_refinement"] == layer]
        assert all(abs(b / a - 1) < 0.05 for a, b in zip(E, E[1:])), h  # < 5 % per halving on the quick meshes


def check_p1_vs_taylor_hood(h):
    d = h["relative_to_taylor_hood"]
    for key in [k for k in d if k.endswith("/filament")]:  # Eq. 37 removes part of the locking of plain P1/P1
        assert abs(d[key]) < abs(d[key + "/alpha_s=0"]), d


def check_presets(h):
    s = h["summary"]
    assert s["standard"]["max_error"] < s["draft"]["max_error"], s  # the finer preset is the more accurate


def check_prestretch(h):
    for tau_pe in {r[0] for r in h["rows"]}:  # Fig. 8: pre-stretch stiffens, β = E_A / E_A(α = 1) > 1
        assert _increasing([r[2] for r in h["rows"] if r[0] == tau_pe]), h


def check_quadrature(h):
    # the default degree (2 × the displacement order) changes E_A by less than 1e-5 against the old one
    assert all(v < 1e-5 for v in h["max_relative_change"].values()), h


def check_regime_diagram(h):
    # the quick 4 × 4 grid cannot place the boundaries (its label agreement is ~20 %); it checks that every
    # point converged and that regime V's baseline lies in region V
    assert all(n == 0 for n in h["failed"].values()), h
    assert h["baseline_regions"]["darcy"]["V"] == "V", h


def check_regime_diagram_3d(h):
    # every point of both quick 5 × 5 sweeps converged, and the sphere's E_A exceeds the disc's everywhere (the
    # disc's carries the ln L far field: 3× to 15× on the baselines, docs/performance.md "The axisymmetric bead")
    assert h["failed"] == {"axisymmetric": 0, "planar": 0}, h
    assert h["E_A_ratio_range"][0] > 1.5, h
    assert h["baseline_regions_3d"]["V"] == "V", h


def _as_notebook(script: str, folder: Path) -> Path:
    """The study as an .ipynb (jupytext pairs the percent script with a notebook), with a Python 3 kernel."""
    jupytext = pytest.importorskip("jupytext")
    nb = jupytext.read(STUDIES / script)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    path = folder / f"{script[:-3]}.ipynb"
    jupytext.write(nb, path)
    return path


@pytest.mark.slow
@pytest.mark.parametrize("script", SCRIPTS)
def test_study_runs_quick_as_a_notebook_and_states_its_headline(script, tmp_path):
    """Each study executed as a notebook, as a user would in Jupyter, with papermill's parameters
    ``quick=True, out=<folder>`` (no ``__file__``, no command line); the headline it writes is checked."""
    papermill = pytest.importorskip("papermill")
    name = script[:-3]
    notebook = _as_notebook(script, tmp_path)
    papermill.execute_notebook(str(notebook), str(tmp_path / f"{name}-run.ipynb"), cwd=str(STUDIES),
                               parameters=dict(quick=True, out=str(tmp_path / "out")), kernel_name="python3",
                               progress_bar=False, execution_timeout=900)
    path = tmp_path / "out" / "quick-headlines" / f"{name}.json"
    assert path.exists(), f"{script} wrote no headline (studies/_headline.py)"
    globals()[f"check_{name}"](json.loads(path.read_text()))


def _readme_block(heading: str) -> list[str]:
    """The shell lines of the first ```bash block under ``heading`` in README.md, comments dropped."""
    text = (STUDIES.parent / "README.md").read_text()
    section = text.split(f"## {heading}\n", 1)[1]
    block = section.split("```bash\n", 1)[1].split("```", 1)[0]
    return [line.split("#", 1)[0].strip() for line in block.splitlines() if line.split("#", 1)[0].strip()]


@pytest.mark.slow
def test_the_readme_notebook_commands_run_as_written(tmp_path):
    """Issue 35 item 8: the README's Notebooks block, verbatim (the install line aside: the suite runs installed), in
    a fresh directory holding a copy of the studies — papermill used to stop with "No kernel name found in
    notebook", which the injected kernelspec of the notebook test above could not see."""
    pytest.importorskip("papermill")
    import shutil

    commands = _readme_block("Notebooks")
    assert commands[0].startswith("python3 -m pip install") and len(commands) == 3, commands
    (tmp_path / "studies").mkdir()
    for script in STUDIES.glob("*.py"):
        shutil.copy(script, tmp_path / "studies" / script.name)
    for command in commands[1:]:
        proc = subprocess.run(command, shell=True, cwd=tmp_path, capture_output=True, text=True, timeout=900)
        assert proc.returncode == 0, f"{command}\n{proc.stderr[-3000:]}"
    assert (tmp_path / "run.ipynb").exists()


def test_a_study_runs_as_a_script_too():
    """The command line of the docs: ``python studies/NAME.py --quick`` writes into studies/out."""
    path = STUDIES / "out" / "quick-headlines" / "custom_experiment.json"
    path.unlink(missing_ok=True)
    proc = subprocess.run([sys.executable, str(STUDIES / "custom_experiment.py"), "--quick"], capture_output=True,
                          text=True, timeout=900, cwd=STUDIES.parent)  # from the repository root, not studies/
    assert proc.returncode == 0, proc.stderr[-3000:]
    check_custom_experiment(json.loads(path.read_text()))


def test_every_study_has_a_parameters_cell_and_no_file_paths():
    jupytext = pytest.importorskip("jupytext")
    for script in SCRIPTS:
        nb = jupytext.read(STUDIES / script)
        tagged = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
        assert len(tagged) == 1 and "quick =" in tagged[0].source and "out =" in tagged[0].source, script
        assert "__file__" not in (STUDIES / script).read_text(), script
        assert "matplotlib.use" not in (STUDIES / script).read_text(), script


def test_every_study_has_a_headline_check():
    assert all(f"check_{s[:-3]}" in globals() for s in SCRIPTS)


def test_studies_are_jupytext_percent_scripts():
    jupytext = pytest.importorskip("jupytext")
    for script in SCRIPTS:
        nb = jupytext.read(STUDIES / script)
        assert any(c.cell_type == "markdown" for c in nb.cells), script
