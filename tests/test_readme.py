"""The README as written (issue 35 item 8): its command blocks run verbatim in a fresh directory.

The Notebooks block is run by ``tests/test_studies.py::test_the_readme_notebook_commands_run_as_written``; the
test command itself (``pytest``) is what runs this; the Command line block is a synopsis with placeholders
(``SCENE.toml``, ``curve.csv``), each of its commands tested with real files in ``tests/test_cli.py`` and
``tests/test_fit*.py``.
"""
import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"


def readme_blocks(heading: str, language: str) -> list[str]:
    """Every ```language block under the ``## heading`` of README.md, as written."""
    section = README.read_text().split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(rf"```{language}\n(.*?)```", section, flags=re.S)


@pytest.mark.slow  # the default scene once: ~20 s
def test_the_readme_run_command_runs_as_written(tmp_path):
    """"Two commands", the first: the install step aside (the suite runs installed), ``ngcyto run --out
    ngcyto-out`` in a fresh directory writes what the README says it writes."""
    first = readme_blocks("Two commands", "bash")[0].strip()
    install, run = (part.strip() for part in first.split("&&"))
    assert install == "python3 -m pip install -e ." and run == "ngcyto run --out ngcyto-out", first
    proc = subprocess.run(run, shell=True, cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = tmp_path / "ngcyto-out"
    for name in ("scene.toml", "timeseries.csv", "timeseries.nc", "summary.json", "forces.png"):
        assert (out / name).exists(), name
    assert any(out.rglob("*.vtu")), "no VTK fields"
    assert "E_A" in proc.stdout


@pytest.mark.slow  # one default simulation: ~20 s
def test_the_readme_python_block_runs_as_written(tmp_path):
    """The Python block, verbatim, as a script in a fresh directory."""
    (block,) = readme_blocks("Python", "python")
    script = tmp_path / "readme_example.py"
    script.write_text(block)
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    printed = proc.stdout.split()
    assert float(printed[0]) > 0 and len(printed) == 4, proc.stdout  # E_A, then F, F_sk, F_pore at the loading end
    assert (tmp_path / "copy.toml").exists() and any(tmp_path.glob("run-V*"))
