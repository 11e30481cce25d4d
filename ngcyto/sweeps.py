"""Parameter sweeps: regime diagrams from many scenes, in parallel, resumable, on one machine or Dask.

A sweep is a base :class:`~ngcyto.scene.Scene` and axes (scene fields with lists of values); its
points are the Cartesian product.  Each finished point is written atomically into a
content-addressed store, so a sweep that is killed resumes where it stopped::

    DIR/sweep.toml             the resolved sweep (base scene and every axis value)
    DIR/points/<key>/          one finished point: point.json (metrics) + the Result files
    DIR/failed/<key>.json      a point that raised (error and traceback); skipped on re-runs
    DIR/log.jsonl              one line per point computed (key, pid, wall time)
    DIR/sweep.nc               the xarray Dataset (one dimension per axis)

``key`` is a hash of the scene, the ngcyto version and the model-behaviour version: a point is computed once per scene, whatever
sweep asks for it.  A point is first written to ``DIR/tmp/`` and then renamed into ``points/``
(atomic on POSIX), so ``points/`` never holds half a result.

Sweep TOML::

    [sweep]
    base = "regime-V"           # shipped scene name or scene TOML path (relative to this file)
    compile = "auto"            # "none" | "fast" | "real" | "auto" (real when ngscxx is available)
    # dask_scheduler = "tcp://host:8786"
    [base]                      # scene fields overriding the base scene
    hold_time = 0.5
    [axes]
    tau_ve = {log = [1e-4, 5e3], n = 20}     # also {linear = [a, b], n = N}, {values = [...]}, [...]
    tau_pe = {log = [1e-4, 5e3], n = 20}
    # tau_vis = ["none", 1e-6, 1e-4]        # "none": Darcy (TOML has no null)
"""
from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
import shutil
import time
import tomllib
import traceback
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .scene import Scene, load_scene
from .settings import BATCH_COMPILE_MODES, FIELDS, default
from .extras import require
from .jsonio import dumps
from .workers import cached_problem, die_with_parent, forget_problem, main_hidden, resolve_compile, worker_threads

#: per-point scalars stored in point.json and in the Dataset (besides ``label``)
METRICS = ("apparent_modulus", "force_end_loading", "force_end_hold", "force_skeleton_end_loading",
           "force_pore_end_loading", "fraction_relaxed", "skeleton_relaxed", "pore_relaxed", "relaxation_time",
           "loading_linearity", "stiffness_fraction", "pore_force_fraction", "pore_pressure_ratio",
           "fluid_pressure_ratio", "newton_iterations", "chord_iterations", "nsteps", "step_halvings", "ndof",
           "min_jacobian", "wall_time")


# ---------------------------------------------------------------------------- definition
@dataclass(frozen=True)
class Axis:
    """One sweep axis: a scene field and its values (in order)."""

    field: str
    values: tuple

    @classmethod
    def parse(cls, field: str, spec: Any) -> "Axis":
        """``[v, ...]``, ``{values = [...]}``, ``{log = [a, b], n = N}`` or ``{linear = [a, b], n = N}``."""
        if field not in FIELDS:
            raise ValueError(f"axis {field!r}: not a scene field; known fields: {sorted(FIELDS)}")
        if isinstance(spec, dict):
            kinds = [k for k in ("values", "log", "linear") if k in spec]
            extra = sorted(set(spec) - {"values", "log", "linear", "n"})
            if len(kinds) != 1 or extra:
                raise ValueError(f"axis {field!r}: give exactly one of values / log / linear (with n); got {spec!r}")
            kind = kinds[0]
            if kind == "values":
                values = list(spec["values"])
            else:
                rng, n = spec[kind], spec.get("n")
                if not (isinstance(rng, (list, tuple)) and len(rng) == 2):
                    raise ValueError(f"axis {field!r}: {kind} needs [start, stop]; got {rng!r}")
                if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                    raise ValueError(f"axis {field!r}: n={n!r}: allowed an integer ≥ 1")
                a, b = float(rng[0]), float(rng[1])
                if kind == "log":
                    if not (a > 0 and b > 0 and math.isfinite(a) and math.isfinite(b)):
                        raise ValueError(f"axis {field!r}: log range {rng!r}: both ends must be finite and > 0")
                    values = list(np.geomspace(a, b, n)) if n > 1 else [a]
                else:
                    values = list(np.linspace(a, b, n)) if n > 1 else [a]
                values = [float(f"{v:.12g}") for v in values]  # stable keys: no 1e-16 noise in the hash
        elif isinstance(spec, (list, tuple)):
            values = list(spec)
        else:
            raise ValueError(f"axis {field!r}: expected a list or a table (values / log / linear); got {spec!r}")
        if not values:
            raise ValueError(f"axis {field!r}: empty range")
        # TOML has no null: "none" stands for None in fields whose default is None (tau_vis = Darcy)
        if default(field) is None:
            values = [None if isinstance(v, str) and v.lower() == "none" else v for v in values]
        if len(set(map(repr, values))) != len(values):
            raise ValueError(f"axis {field!r}: repeated values {values!r}")
        return cls(field, tuple(values))


@dataclass(frozen=True)
class Sweep:
    """A base scene and axes; ``points()`` is their Cartesian product (last axis fastest)."""

    base: Scene
    axes: tuple[Axis, ...]
    compile: str = "auto"
    dask_scheduler: str | None = None

    def __post_init__(self) -> None:
        if not self.axes:
            raise ValueError("sweep: at least one axis is needed")
        names = [a.field for a in self.axes]
        if len(set(names)) != len(names):
            raise ValueError(f"sweep: repeated axis in {names}")
        if self.compile not in BATCH_COMPILE_MODES:
            raise ValueError(f"compile={self.compile!r}: allowed values {BATCH_COMPILE_MODES}")
        # every value on its own first, so the error names the axis that is wrong
        for ax in self.axes:
            for v in ax.values:
                try:
                    self.base.replace(**{ax.field: v})
                except (ValueError, TypeError) as exc:
                    raise ValueError(f"axis {ax.field!r}, value {v!r}: {exc}") from None
        for idx, coords in self._combinations():
            try:
                self.base.replace(**coords)
            except (ValueError, TypeError) as exc:
                raise ValueError(f"sweep point {coords}: {exc}") from None

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.values) for a in self.axes)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def _combinations(self):
        for idx in itertools.product(*(range(len(a.values)) for a in self.axes)):
            yield idx, {a.field: a.values[i] for a, i in zip(self.axes, idx)}

    def points(self) -> list[tuple[tuple[int, ...], Scene]]:
        """(index, scene) for every point."""
        return [(idx, self.base.replace(**coords)) for idx, coords in self._combinations()]

    # -------------------------------------------------------------- TOML
    @classmethod
    def from_dict(cls, data: dict[str, Any], base_dir: str | Path | None = None) -> "Sweep":
        data = dict(data)
        head = dict(data.pop("sweep", {}))
        overrides = dict(data.pop("base", {}))
        axes_spec = data.pop("axes", None)
        if data:
            raise ValueError(f"sweep file: unknown table(s) {sorted(data)}; allowed [sweep], [base], [axes]")
        unknown = sorted(set(head) - {"base", "compile", "dask_scheduler"})
        if unknown:
            raise ValueError(f"[sweep]: unknown key(s) {unknown}; allowed base, compile, dask_scheduler")
        if not axes_spec:
            raise ValueError("sweep file: an [axes] table with at least one axis is needed")
        base = load_scene(head["base"], base_dir) if "base" in head else Scene()
        if overrides:
            merged = base.to_dict()
            merged.update(overrides)
            base = Scene.from_dict(merged)
        axes = tuple(Axis.parse(k, v) for k, v in axes_spec.items())
        return cls(base=base, axes=axes, compile=head.get("compile", "auto"),
                   dask_scheduler=head.get("dask_scheduler"))

    @classmethod
    def from_toml(cls, path: str | Path) -> "Sweep":
        path = Path(path)
        with open(path, "rb") as fh:
            return cls.from_dict(tomllib.load(fh), base_dir=path.parent)

    def to_toml(self) -> str:
        """The resolved sweep: the full base scene and every axis value (reloads to an equal Sweep)."""
        from .jsonio import toml_value

        lines = ["[sweep]", f"compile = {toml_value(self.compile)}"]
        if self.dask_scheduler:
            lines.append(f"dask_scheduler = {toml_value(self.dask_scheduler)}")
        lines.append("\n[base]")
        for k, v in self.base.to_dict().items():
            if v is not None:
                lines.append(f"{k} = {toml_value(v)}")
        lines.append("\n[axes]")
        for ax in self.axes:
            vals = ["none" if v is None else v for v in ax.values]
            lines.append(f"{ax.field} = {{values = {toml_value(vals)}}}")
        return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------- store
def point_key(scene: Scene) -> str:
    """Content address of a point: SHA-256 of the fields that decide its numbers (:meth:`Scene.identity`: not
    the solver's execution settings), the ngcyto version and the model-behaviour version
    (:data:`ngcyto.version.MODEL_VERSION`, bumped with every change of a number: a point computed before it is
    computed again)."""
    from .version import MODEL_VERSION, __version__

    payload = json.dumps({"scene": scene.identity(), "ngcyto": __version__, "model": MODEL_VERSION}, sort_keys=True,
                         default=list)
    return hashlib.sha256(payload.encode()).hexdigest()[:20]


class Store:
    """The on-disk store of a sweep directory (layout in the module docstring)."""

    def __init__(self, directory: str | Path):
        self.root = Path(directory)
        for sub in ("points", "failed", "tmp"):
            (self.root / sub).mkdir(parents=True, exist_ok=True)

    def point_dir(self, key: str) -> Path:
        return self.root / "points" / key

    def is_done(self, key: str) -> bool:
        return (self.point_dir(key) / "point.json").exists()

    def is_failed(self, key: str) -> bool:
        return (self.root / "failed" / f"{key}.json").exists()

    def read(self, key: str) -> dict:
        return json.loads((self.point_dir(key) / "point.json").read_text())

    def read_failure(self, key: str) -> dict:
        return json.loads((self.root / "failed" / f"{key}.json").read_text())

    def write_point(self, key: str, result, record: dict) -> bool:
        """Write a finished point atomically; False if another process got there first."""
        tmp = self.root / "tmp" / f"{key}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        result.save(tmp)
        (tmp / "point.json").write_text(dumps(record, indent=1))
        try:
            os.rename(tmp, self.point_dir(key))  # atomic; fails if the target exists
        except OSError:  # computed twice (a race between sweeps sharing a store): keep the first
            shutil.rmtree(tmp, ignore_errors=True)
            self._log(dict(key=key, event="duplicate", pid=os.getpid()))
            return False
        (self.root / "failed" / f"{key}.json").unlink(missing_ok=True)
        self._log(dict(key=key, event="done", pid=os.getpid(), wall_time=record.get("wall_time")))
        return True

    def write_failure(self, key: str, record: dict) -> None:
        tmp = self.root / "tmp" / f"{key}-{os.getpid()}-{uuid.uuid4().hex[:8]}.json"
        tmp.write_text(dumps(record, indent=1))
        os.replace(tmp, self.root / "failed" / f"{key}.json")
        self._log(dict(key=key, event="failed", pid=os.getpid(), error=record.get("error")))

    def _log(self, entry: dict) -> None:
        # one short line per write with O_APPEND: lines from concurrent workers do not interleave
        with open(self.root / "log.jsonl", "a") as fh:
            fh.write(dumps(entry) + "\n")

    def log(self) -> list[dict]:
        path = self.root / "log.jsonl"
        if not path.exists():
            return []
        return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


# ---------------------------------------------------------------------------- one point (runs in a worker)


def point_record(result, scene: Scene) -> dict:
    """The scalars of one finished point (``METRICS`` and ``label``)."""
    st = result.stats
    rec: dict[str, Any] = {k: st.get(k) for k in ("newton_iterations", "chord_iterations", "nsteps", "step_halvings",
                                                  "ndof", "min_jacobian", "wall_time")}
    rec["apparent_modulus"] = result.apparent_modulus
    if "force" in result.series:
        from .analysis import classify

        n = result.loading_end
        rec.update(force_end_loading=float(result.force[n]), force_end_hold=float(result.force[-1]),
                   force_skeleton_end_loading=float(result.force_skeleton[n]),
                   force_pore_end_loading=float(result.force_pore[n]))
        try:
            label, sig = classify(result)
            rec["label"] = label
            rec.update({k: sig[k] for k in sig if k in METRICS})
        except ValueError as exc:  # e.g. no hold phase: metrics that need it stay NaN
            rec["label"] = ""
            rec["label_error"] = str(exc)
    rec["scene"] = scene.to_dict()
    return rec


def run_point(scene_data: dict, directory: str, threads: int = 1, compile: str = "fast") -> dict:
    """Compute one point into the store (skipped if already there); returns its status record.

    Runs inside a worker process (local pool or Dask); exceptions of the simulation are recorded as a
    failed point and never propagate (only a dying process stops a point).
    """
    import ngsolve as ngs

    from .simulate import simulate

    ngs.SetNumThreads(max(1, int(threads)))
    scene = Scene.from_dict(scene_data)
    store = Store(directory)
    key = point_key(scene)
    if store.is_done(key):
        return dict(key=key, status="done", skipped=True)
    t0 = time.perf_counter()
    try:
        problem = cached_problem(scene, compile)
        # diagnostics: the regime signature of every point needs the bead pressures (analysis.classify)
        result = simulate(scene, problem=problem, diagnostics=True)  # takes the built problem's compile mode
        record = point_record(result, scene)
        record["wall_time"] = time.perf_counter() - t0
        record["key"] = key
        store.write_point(key, result, record)
        return dict(key=key, status="done", skipped=False, wall_time=record["wall_time"])
    except Exception as exc:  # recorded, not raised: one bad point must not stop a sweep
        forget_problem(scene, compile)
        record = dict(key=key, status="failed", error=f"{type(exc).__name__}: {exc}",
                      traceback=traceback.format_exc(), scene=scene.to_dict(), wall_time=time.perf_counter() - t0)
        store.write_failure(key, record)
        return dict(key=key, status="failed", error=record["error"])


def status(directory: str | Path) -> dict[str, Any]:
    """Counts of done / failed / pending points of the sweep in ``directory`` (and the failures)."""
    sw = Sweep.from_toml(Path(directory) / "sweep.toml")
    store = Store(directory)
    done, failed, pending = [], [], []
    for idx, scene in sw.points():
        key = point_key(scene)
        (done if store.is_done(key) else failed if store.is_failed(key) else pending).append(key)
    return dict(total=sw.size, done=len(done), failed=len(failed), pending=len(pending),
                failures=[store.read_failure(k) for k in failed])


def sweep(definition: "Sweep | str | Path | None" = None, out: str | Path = "ngcyto-sweep", *,
          base: Scene | None = None, axes: dict[str, Any] | None = None, workers: int | None = None,
          threads_per_worker: int | None = None, scheduler: str | None = None, dask_local: int | None = None,
          compile: str | None = None, retry_failed: bool = False, progress: bool = True,
          max_pool_restarts: int = 5):
    """Run a sweep and return its :class:`xarray.Dataset` (also written to ``out/sweep.nc``).

    definition : a :class:`Sweep`, a sweep TOML path, or None with ``base`` and ``axes``
        (``axes={"tau_ve": {"log": [1e-4, 5e3], "n": 20}}``).
    workers : local worker processes (default: one per core); ``threads_per_worker`` NGSolve threads
        each (default: cores // workers, so the machine is not oversubscribed).
    scheduler : address of an existing Dask scheduler (overrides the file's ``dask_scheduler``);
        ``dask_local=N`` starts a Dask LocalCluster with N single-threaded workers instead.
    retry_failed : recompute points recorded as failed (default: keep their error, skip them).
    """
    if definition is None:
        if base is None and axes is None:
            raise ValueError("sweep: give a definition (Sweep or TOML path) or base and axes")
        definition = Sweep(base=base or Scene(), axes=tuple(Axis.parse(k, v) for k, v in (axes or {}).items()))
    elif not isinstance(definition, Sweep):
        definition = Sweep.from_toml(definition)
    sw = definition
    if compile is not None:
        sw = dataclasses.replace(sw, compile=compile)
    scheduler = scheduler or sw.dask_scheduler
    out = Path(out)
    store = Store(out)
    (out / "sweep.toml").write_text(sw.to_toml())

    todo = []
    for idx, scene in sw.points():
        key = point_key(scene)
        if store.is_done(key) or (store.is_failed(key) and not retry_failed):
            continue
        todo.append((key, scene))
    ncores = os.cpu_count() or 1
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=sw.size, initial=sw.size - len(todo), desc="sweep points", unit="pt")

    counts = dict(done=sw.size - len(todo), failed=0)

    def report(rec: dict) -> None:
        counts["done" if rec.get("status") == "done" else "failed"] += 1
        if bar is not None:
            bar.update(1)
            bar.set_postfix(done=counts["done"], failed=counts["failed"])

    # C++ compilation only where each worker has enough points to pay for it (ngcyto.workers.resolve_compile)
    nw = dask_local or max(1, min(workers or ncores, len(todo) or 1))
    mode = resolve_compile(sw.compile, points_per_worker=None if scheduler else len(todo) / nw)
    try:
        if todo and (scheduler or dask_local):
            _run_dask(todo, out, scheduler, dask_local, threads_per_worker or 1, mode, report)
        elif todo:
            threads = threads_per_worker or max(1, ncores // nw)
            _run_local(todo, out, nw, threads, mode, report, store, max_pool_restarts)
    finally:
        if bar is not None:
            bar.close()
    ds = sweep_dataset(out)
    return ds


def run_scenes(scenes, out: str | Path, *, workers: int = 2, threads: int = 1, compile: str = "fast",
               report=None, retry_failed: bool = False, max_pool_restarts: int = 5) -> Store:
    """Compute a list of scenes — any set, not a product of axes — into the store ``out`` the way
    :func:`sweep` computes its points (local worker processes, atomic and resumable, a failing point
    recorded with its error), in the order given.  ``report(record)`` is called as each point finishes.
    Returns the :class:`Store`; read a point with ``store.read(point_key(scene))``."""
    out = Path(out)
    store = Store(out)
    todo = {}
    for scene in scenes:
        key = point_key(scene)
        if not (store.is_done(key) or (store.is_failed(key) and not retry_failed)):
            todo.setdefault(key, scene)
    if todo:
        _run_local(list(todo.items()), out, max(1, min(workers, len(todo))), threads, resolve_compile(compile),
                   report or (lambda rec: None), store, max_pool_restarts)
    return store


def _run_local(todo, out, nworkers, threads, mode, report, store, max_restarts) -> None:
    with worker_threads(threads), main_hidden():
        _run_local_pool(todo, out, nworkers, threads, mode, report, store, max_restarts)


def _run_local_pool(todo, out, nworkers, threads, mode, report, store, max_restarts) -> None:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    restarts = 0
    while todo:
        broken = False
        with ProcessPoolExecutor(max_workers=nworkers, mp_context=mp.get_context("spawn"),
                                 initializer=die_with_parent) as pool:
            futs = {pool.submit(run_point, s.to_dict(), str(out), threads, mode): k for k, s in todo}
            answered = set()
            for f in as_completed(futs):
                try:
                    report(f.result())
                    answered.add(futs[f])
                except BrokenProcessPool:
                    broken = True  # a worker died (killed, out of memory): restart the pool below
        # a point is settled once its worker answered (done, or failed with its error recorded); only points
        # whose worker died are run again — also with retry_failed, whose failures were retried just now
        todo = [(k, s) for k, s in todo if k not in answered and not store.is_done(k)]
        if broken:
            restarts += 1
            if restarts > max_restarts:
                raise RuntimeError(f"sweep: worker processes died {restarts} times; {len(todo)} points pending "
                                   f"(finished points are safe in {out}; re-run to resume)")
        elif todo:  # every future returned, yet points are missing: only a lost write can do that
            raise RuntimeError(f"sweep: {len(todo)} points neither stored nor failed in {out}")


def _run_dask(todo, out, scheduler, dask_local, threads, mode, report) -> None:
    distributed = require("dask.distributed")
    Client, LocalCluster, as_completed = distributed.Client, distributed.LocalCluster, distributed.as_completed

    cluster = None
    if scheduler:  # remote workers: start them with OMP_NUM_THREADS etc. set (docs/user-guide.md, "Sweeps")
        client = Client(scheduler)
    else:
        with worker_threads(threads), main_hidden():
            cluster = LocalCluster(n_workers=int(dask_local), threads_per_worker=1, processes=True,
                                   dashboard_address=None)
        client = Client(cluster)
    try:
        futs = [client.submit(run_point, s.to_dict(), str(out), threads, mode, key=f"ngcyto-point-{k}", pure=False,
                              retries=1) for k, s in todo]
        for f in as_completed(futs):
            try:
                report(f.result())
            except Exception as exc:  # KilledWorker etc.: the point is recorded as failed
                key = f.key.rsplit("-", 1)[-1]
                Store(out).write_failure(key, dict(key=key, status="failed", error=f"{type(exc).__name__}: {exc}"))
                report(dict(key=key, status="failed"))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---------------------------------------------------------------------------- results
def sweep_dataset(directory: str | Path, write: bool = True):
    """The :class:`xarray.Dataset` of a sweep directory: one dimension per axis, the ``METRICS``,
    ``label``, ``status`` (done / failed / pending) and ``key`` (per-point directory name)."""
    import xarray as xr

    directory = Path(directory)
    sw = Sweep.from_toml(directory / "sweep.toml")
    store = Store(directory)
    shape = sw.shape
    data = {m: np.full(shape, np.nan) for m in METRICS}
    label = np.full(shape, "", dtype=object)
    state = np.full(shape, "pending", dtype=object)
    keys = np.full(shape, "", dtype=object)
    errors = np.full(shape, "", dtype=object)
    for idx, scene in sw.points():
        key = point_key(scene)
        keys[idx] = key
        if store.is_done(key):
            rec = store.read(key)
            state[idx] = "done"
            label[idx] = rec.get("label", "")
            for m in METRICS:
                v = rec.get(m)
                data[m][idx] = np.nan if v is None else float(v)
        elif store.is_failed(key):
            state[idx] = "failed"
            errors[idx] = store.read_failure(key).get("error", "")
    dims = [a.field for a in sw.axes]
    coords = {a.field: list(a.values) for a in sw.axes}
    ds = xr.Dataset({m: (dims, v) for m, v in data.items()}, coords=coords)
    for name, arr in (("label", label), ("status", state), ("key", keys), ("error", errors)):
        ds[name] = (dims, arr.astype(str))
    ds.attrs.update(sweep_toml=sw.to_toml(), base_scene_toml=sw.base.to_toml())
    if write:
        tmp = directory / "tmp" / f"sweep-{uuid.uuid4().hex[:8]}.nc"
        ds.to_netcdf(tmp)
        os.replace(tmp, directory / "sweep.nc")
    return ds


def load_sweep(directory: str | Path):
    """The Dataset of a sweep directory (rebuilt from the store, so it is never stale)."""
    return sweep_dataset(directory, write=False)


def point_result(directory: str | Path, **coords):
    """The full :class:`~ngcyto.result.Result` (force histories) of one point, e.g.
    ``point_result(DIR, tau_ve=1.0, tau_pe=1.0)`` (nearest axis values)."""
    from .result import Result

    ds = load_sweep(directory)
    sel = ds.sel(**coords, method="nearest") if coords else ds
    key = str(sel["key"].values)
    path = Store(directory).point_dir(key)
    if not (path / "point.json").exists():
        raise KeyError(f"point {coords} (key {key}) is not finished: status {str(sel['status'].values)}")
    return Result.load(path)
