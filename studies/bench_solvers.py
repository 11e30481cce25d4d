"""Benchmark (issue 6 item 2): UMFPACK against PARDISO on whole runs, and MKL's threading layer.

MKL reads ``MKL_THREADING_LAYER`` when it is loaded, so every configuration is its own process: ``ngcyto
run`` (default scene, 2 NGSolve threads, compiled with NGSolve's ``Compile``) and a "standard" regime-V run
(hold 1), interleaved over rounds; the median wall, assembly and solve times of each are printed
(the ``ngcyto run`` summary's figures: the run without start-up, form construction included).

* ``umfpack`` — MKL never loaded;
* ``pardiso, MKL intel threading`` — MKL with its OpenMP runtime (libiomp5), what NGSolve got by
  default before 2026-12-16;
* ``pardiso, MKL sequential`` — ``MKL_THREADING_LAYER=SEQUENTIAL``, what ngcyto sets (``setdefault``)
  before MKL is loaded: a run holds MKL to one thread anyway, and the OpenMP runtime's idle pool
  slowed the TaskManager's assembly.

    python studies/bench_solvers.py [--rounds 3]

Needs MKL (``pip install -e ".[pardiso]"``).
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile

parser = argparse.ArgumentParser()
parser.add_argument("--rounds", type=int, default=3)
args = parser.parse_args()

CONFIGS = {
    "umfpack": ("umfpack", {}),
    "pardiso, MKL intel threading": ("pardiso", {"MKL_THREADING_LAYER": "INTEL"}),
    "pardiso, MKL sequential": ("pardiso", {"MKL_THREADING_LAYER": "SEQUENTIAL"}),
}
STANDARD_V = 'quality = "standard"\nformulation = "reduced"\ntau_ve = 1.0\ntau_pe = 1.0\noutput_times = []\n'


def run(solver: str, env: dict, scene_file: str | None) -> tuple[float, float, float]:
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "ngcyto.cli", "run", "--quiet", "--threads", "2", "--linear-solver", solver,
               "--out", out] + ([scene_file] if scene_file else [])
        text = subprocess.run(cmd, env={**os.environ, **env}, capture_output=True, text=True, check=True).stdout
    m = re.search(r"wall time\s*:\s*([\d.]+) s \(assembly ([\d.]+) s, solve ([\d.]+) s\)", text)
    return tuple(float(g) for g in m.groups())


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        std = os.path.join(tmp, "standard-V.toml")
        with open(std, "w") as f:
            f.write(STANDARD_V)
        scenes = {"default scene": None, "standard, regime V": std}
        times = {(s, c): [] for s in scenes for c in CONFIGS}
        for _ in range(args.rounds):
            for sname, sfile in scenes.items():
                for cname, (solver, env) in CONFIGS.items():
                    times[(sname, cname)].append(run(solver, env, sfile))
    print(f"2 NGSolve threads, median of {args.rounds} interleaved rounds; seconds")
    print(f"{'scene':20s} {'configuration':32s} {'wall':>6s} {'assembly':>8s} {'solve':>6s}")
    for (sname, cname), ts in times.items():
        med = [statistics.median(t[i] for t in ts) for i in range(3)]
        print(f"{sname:20s} {cname:32s} {med[0]:6.2f} {med[1]:8.2f} {med[2]:6.2f}")
