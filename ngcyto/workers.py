"""Worker processes shared by sweeps and fits: spawning them safely and keeping a built Problem in each.

A worker is a spawned process running one NGSolve thread; it keeps the :class:`~ngcyto.problem.Problem`
(mesh, forms, compiled code) of the scenes it computed (:func:`cached_problem`) so that a sweep or a fit
compiles once per structure, not once per point.
"""
from __future__ import annotations

import os
import shutil
import sys
from contextlib import contextmanager
from pathlib import Path

from .scene import Scene, structure_key

THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
#: per-process cache: structure_key → Problem (forms and compiled code reused)
_PROBLEMS: dict = {}
MAX_CACHED_PROBLEMS = 4


#: ``compile = "auto"`` compiles to C++ only for at least this many points per worker: on the default mesh a
#: cold C++ build took 22.9 s and saved 0.48 s per point (1.08 → 0.60 s; docs/performance.md "Compiled forms"),
#: so it pays from ~48 points a worker on; below, NGSolve's fast Compile costs nothing up front.
REAL_COMPILE_MIN_POINTS = 50


def fit_compile(mode: str, geometry: str) -> str:
    """The compile mode of a fit's direct simulations: ``auto`` → ``real`` (C++) for the axisymmetric geometry when
    ngscxx is available and runs through ccache (NGSolve's ngscxx uses /usr/bin/ccache when it exists), else
    ``fast``.  An axisymmetric simulation of the shipped surrogate's scene ran 3.4× faster with C++ forms
    (7 s against 24 s, the machine busy) and the build took 15.6 s with ccache's cache warm, 136 s cold (once
    per machine and form set); without ccache every fit would pay the cold build, and the planar forms gain
    too little to pay for it (docs/performance.md "Fit time")."""
    if mode != "auto":
        return mode
    if geometry == "axisymmetric" and Path("/usr/bin/ccache").exists() and resolve_compile("auto") == "real":
        return "real"
    return "fast"


def resolve_compile(mode: str, points_per_worker: float | None = None) -> str:
    """``auto`` → ``real`` when the ngscxx compiler wrapper is available and the work per process is long
    enough to pay for the compilation (``points_per_worker`` ≥ :data:`REAL_COMPILE_MIN_POINTS`, or unknown),
    else ``fast``."""
    if mode != "auto":
        return mode
    if points_per_worker is not None and points_per_worker < REAL_COMPILE_MIN_POINTS:
        return "fast"
    # NGSolve runs "ngscxx" through the shell: it must be on PATH, not only beside the interpreter (an environment
    # that was not activated has it there but not on PATH; the build would fail)
    return "real" if shutil.which("ngscxx") else "fast"


def cached_problem(scene: Scene, compile: str = "fast"):
    """This process's built :class:`~ngcyto.problem.Problem` for ``scene``'s structure (built on first
    use, then reused: mesh, forms and compiled code).  At most 4 are kept — a swept or fitted α builds
    one per value."""
    import ngsolve as ngs

    from .experiments import EXPERIMENTS
    from .problem import Problem

    scene = scene.replace(compile=compile)
    skey = structure_key(scene)
    problem = _PROBLEMS.get(skey)
    if problem is None:
        exp = EXPERIMENTS[scene.experiment]
        with ngs.TaskManager():
            problem = Problem(scene, exp.mesh(scene), exp.boundary_spec(scene))
        if len(_PROBLEMS) >= MAX_CACHED_PROBLEMS:
            _PROBLEMS.pop(next(iter(_PROBLEMS)))
        _PROBLEMS[skey] = problem
    return problem


def forget_problem(scene: Scene, compile: str) -> None:
    """Drop the cached Problem of ``scene`` (after a failure its state is not to be trusted)."""
    _PROBLEMS.pop(structure_key(scene.replace(compile=compile)), None)


def die_with_parent() -> None:
    """Worker initializer: on Linux, SIGKILL this worker when the parent dies (no orphans that
    keep computing points a resumed sweep will compute again)."""
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        try:
            ctypes.CDLL("libc.so.6").prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except OSError:
            pass


class worker_threads:
    """Set the BLAS/OpenMP thread counts that spawned workers inherit (the sparse direct solver's
    BLAS otherwise starts one thread per core in every worker and oversubscribes the machine:
    measured 7× slower factorizations with 2 workers on 2 cores)."""

    def __init__(self, threads: int):
        self.threads, self.saved = str(threads), {}

    def __enter__(self):
        for k in THREAD_ENV:
            self.saved[k] = os.environ.get(k)
            os.environ[k] = self.threads

    def __exit__(self, *exc):
        for k, v in self.saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class main_hidden:
    """Spawned workers re-execute the parent's ``__main__`` file unless it is guarded by
    ``if __name__ == "__main__"`` — a study script (or notebook export) calling a sweep would
    run again in every worker.  The workers only need functions importable from ngcyto, so
    while they start the main module's ``__file__`` and ``__spec__`` are hidden from
    ``multiprocessing`` (which then skips re-running it)."""

    def __enter__(self):
        self.main = sys.modules.get("__main__")
        self.saved = {a: getattr(self.main, a) for a in ("__file__", "__spec__") if hasattr(self.main, a)}
        if "__file__" in self.saved:
            del self.main.__file__
        if self.main is not None:
            self.main.__spec__ = None

    def __exit__(self, *exc):
        for a, v in self.saved.items():
            setattr(self.main, a, v)


@contextmanager
def spawning(threads: int = 1):
    """Within this context, spawned worker processes get ``threads`` BLAS/OpenMP threads each and do not re-run
    the parent's script; yields the ``spawn`` multiprocessing context.  Create the pool *and submit to it*
    inside: :class:`~concurrent.futures.ProcessPoolExecutor` starts its processes on submission."""
    import multiprocessing as mp

    with worker_threads(threads), main_hidden():
        yield mp.get_context("spawn")
