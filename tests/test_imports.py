"""Importing ngcyto has no side effects (issue 18 item 5): no matplotlib backend switch, no environment change."""
import os
import subprocess
import sys

MODULES = ["ngcyto", "ngcyto.plotting", "ngcyto.diagram", "ngcyto.fields", "ngcyto.problem", "ngcyto.simulate",
           "ngcyto.sweeps", "ngcyto.fitting", "ngcyto.cli"]


def test_import_keeps_backend_and_environment():
    code = ("import os, matplotlib; before = matplotlib.get_backend(); env = dict(os.environ)\n"
            + "".join(f"import {m}\n" for m in MODULES)
            + "assert matplotlib.get_backend() == before, (before, matplotlib.get_backend())\n"
            "changed = sorted(k for k in set(env) | set(os.environ) if env.get(k) != os.environ.get(k))\n"
            "assert not changed, changed\n")
    env = {k: v for k, v in os.environ.items() if k != "MKL_THREADING_LAYER"}
    env["MPLBACKEND"] = "svg"
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]


def test_figures_are_made_without_pyplot(tmp_path):
    import numpy as np

    from ngcyto.plotting import subplots

    fig, ax = subplots(figsize=(3, 2))
    ax.plot(np.arange(3))
    fig.savefig(tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 1000
