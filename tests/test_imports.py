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


# ---------------------------------------------------------------------------- layering (issue 18 item 8)
import ast  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).parent.parent
#: bottom to top; a module may import only from its own layer or below (docs/architecture.md)
LAYERS = [
    # 0: settings, pure physics and numerics with no ngcyto dependency
    {"settings", "presets", "loading", "relaxation", "filaments", "laws", "entries", "extras", "version", "jsonio", "kinematics", "viscoelastic", "darcy", "brinkman", "boundary", "history",
     "newton", "unknowns", "lumped", "analysis", "geometry", "coordinates", "force_control", "contact", "indentation_scene"},
    # 1: laws, the scene, recordings, solver helpers
    {"materials", "damage", "network_points", "seven_field", "stabilization", "scene", "solvers", "pressure_level", "reactions", "recording",
     "terzaghi", "moduli", "physical", "instruments", "creep_recording", "master_curves", "indentation_recording"},
    {"formulations"},  # 2
    {"problem"},  # 3: the composer
    {"observables", "ellipticity", "experiments", "stepping", "result", "plotting", "fields"},  # 4
    {"simulate", "workers"},  # 5
    {"sweeps", "diagram", "surrogate"},  # 6
    {"fitting"},  # 7
    {"cli", "ngcyto"},  # 8: the user's entry points
]


def _unit(module: str) -> str:
    """The layer unit of a dotted module name: a subpackage counts as one unit."""
    parts = module.split(".")
    if parts[0] == "geometry":
        return "geometry"
    return parts[1] if len(parts) > 1 else "ngcyto"


def import_graph() -> dict[str, set[str]]:
    graph = {}
    for path in sorted((ROOT / "ngcyto").rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        package = parts if is_pkg else parts[:-1]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level > 0:
                base = package[:len(package) - (node.level - 1)]
                deps.add(".".join(base + ([node.module] if node.module else [])))
            elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] in ("ngcyto", "geometry"):
                deps.add(node.module)
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name.split(".")[0] in ("ngcyto", "geometry"))
        graph[".".join(parts)] = deps
    return graph


def test_modules_import_only_their_layer_or_below():
    layer = {unit: i for i, units in enumerate(LAYERS) for unit in units}
    graph = import_graph()
    unknown = sorted({_unit(m) for m in graph} - set(layer))
    assert not unknown, f"modules without a layer in LAYERS: {unknown}"
    upward = [f"{m} (layer {layer[_unit(m)]}) imports {d} (layer {layer[_unit(d)]})"
              for m, deps in graph.items() for d in deps if layer[_unit(d)] > layer[_unit(m)]]
    assert not upward, upward


def test_no_import_cycles_between_modules():
    graph = import_graph()
    # a module importing its own package (``from . import x`` in ngcyto.sweeps) closes a cycle through the
    # package's __init__, which imports the module
    edges = {m: {d for d in deps if d in graph and d != m} for m, deps in graph.items()}
    state, cycles = {}, []

    def visit(m, stack):
        state[m] = "open"
        for d in edges[m]:
            if state.get(d) == "open":
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d, stack + [d])
        state[m] = "done"

    for m in edges:
        if m not in state:
            visit(m, [m])
    assert not cycles, cycles


def test_no_module_over_600_lines():
    long = {str(p.relative_to(ROOT)): n for p in (ROOT / "ngcyto").rglob("*.py")
            if (n := len(p.read_text().splitlines())) > 600}
    assert not long, long


def test_a_missing_extra_names_what_to_install(monkeypatch):
    from ngcyto import extras

    monkeypatch.setitem(extras.EXTRAS, "ngcyto_no_such_module", ("units", "reading a recording"))
    import pytest

    with pytest.raises(extras.MissingExtra, match=r"reading a recording needs ngcyto_no_such_module: "
                                                  r"pip install 'ngcyto\[units\]'"):
        extras.require("ngcyto_no_such_module")
