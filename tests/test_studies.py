"""Every study runs as a script in quick mode and writes its outputs (dolfinx/PorePy style)."""
import subprocess
import sys
from pathlib import Path

import pytest

STUDIES = Path(__file__).parent.parent / "studies"
SCRIPTS = sorted(p.name for p in STUDIES.glob("*.py") if not p.name.startswith("bench_"))


def test_every_study_is_registered():
    assert set(SCRIPTS) == {"baseline_regimes.py", "brinkman_fig7b.py", "custom_experiment.py", "domain_size.py",
                            "measure_arrangements.py", "p1_vs_taylor_hood.py", "prestretch.py",
                            "regime_diagram.py", "extremes.py", "fit_synthetic.py", "presets.py",
                            "mesh_convergence.py", "quadrature.py"}


@pytest.mark.parametrize("script", SCRIPTS)
def test_study_runs_quick(script):
    proc = subprocess.run([sys.executable, str(STUDIES / script), "--quick"], capture_output=True, text=True,
                          timeout=900, cwd=STUDIES)
    assert proc.returncode == 0, proc.stderr[-3000:]


def test_studies_are_jupytext_percent_scripts():
    jupytext = pytest.importorskip("jupytext")
    for script in SCRIPTS:
        nb = jupytext.read(STUDIES / script)
        assert any(c.cell_type == "markdown" for c in nb.cells), script
