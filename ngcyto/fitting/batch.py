"""Many recordings at once (issue 19 item 4): ``ngcyto fit FILES… --out DIR``.

Each recording is fitted into its own folder ``DIR/<name>/`` (scene.toml, fit.json, fit.png, as a single fit
writes them), in parallel worker processes; a recording whose ``fit.json`` exists is not refitted, so a batch
that was killed resumes.  A recording that fails is recorded with its error and the batch goes on.  The batch
writes one tidy table — ``DIR/batch.csv`` and ``DIR/batch.nc``, one row per recording: status and error, the
estimates with their intervals, the SI values (t_ve, k, c, D_p), the regime and its probability, the AIC of the
poroviscoelastic and of each lumped model — and the population figure ``DIR/population.png``: the cells on the
regime diagram with their intervals, and the distributions of t_ve, k and c.

Inputs: recording files, directories (their ``*.csv``, ``*.txt``, ``*.tsv``, ``*.h5``), glob patterns, or a
manifest CSV (``--manifest``) with a ``file`` column and optional per-file ``diameter``, ``radius``, ``speed``,
``distance``, ``ramp_start`` (quantities such as ``1um``), relative paths taken from the manifest's folder.
"""
from __future__ import annotations

import csv
import glob
import math
import os
from pathlib import Path
from typing import Any

RECORDING_SUFFIXES = (".csv", ".txt", ".tsv", ".h5", ".hdf5", ".jpk-force", ".jpk-force-map", ".jpk-qi-data")
#: direct simulations of a typical fit (free τ_ve, τ_pe, scale; the anchored local stage), for the compile choice
TYPICAL_SIMULATIONS_PER_FIT = 15
PER_FILE = ("diameter", "radius", "speed", "distance", "ramp_start")
#: the columns of the batch table, in order (SI values in their unit's name)
COLUMNS = ("name", "file", "status", "error", "geometry", "model_adequate", "regime", "regime_probability",
           "tau_ve", "tau_ve_low", "tau_ve_high", "tau_pe", "tau_pe_low", "tau_pe_high",
           "t_ve_s", "k_m4_per_N_s", "c_Pa", "c_Pa_low", "c_Pa_high", "D_p_m2_per_s", "D_p_low", "D_p_high",
           "E_A_Pa", "noise_N", "n", "aic_poroviscoelastic")


def collect(inputs: list[str], manifest: str | None = None) -> list[dict[str, Any]]:
    """The recordings of a batch as ``{"file": path, **per-file fit options}``, in a stable order; a name that is
    neither a file, a directory nor a matching pattern is an error naming it."""
    jobs: list[dict[str, Any]] = []
    if manifest is not None:
        mpath = Path(manifest)
        if not mpath.exists():
            raise ValueError(f"manifest {manifest!r}: no such file")
        with open(mpath, newline="") as fh:
            rows = list(csv.DictReader(fh))
        if not rows or "file" not in rows[0]:
            raise ValueError(f"manifest {manifest!r}: needs a header with a 'file' column (and optional "
                             f"{', '.join(PER_FILE)})")
        for i, row in enumerate(rows, start=2):
            f = Path(row["file"].strip())
            f = f if f.is_absolute() else mpath.parent / f
            if not f.exists():
                raise ValueError(f"manifest {manifest!r}, line {i}: {row['file']!r}: no such file")
            jobs.append({"file": str(f), **{k: row[k].strip() for k in PER_FILE if (row.get(k) or "").strip()}})
    for item in inputs:
        p = Path(item)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.suffix.lower() in RECORDING_SUFFIXES)
        elif p.exists():
            found = [p]
        else:
            found = sorted(Path(q) for q in glob.glob(item) if Path(q).suffix.lower() in RECORDING_SUFFIXES)
            if not found:
                raise ValueError(f"{item!r}: not a recording, a folder of recordings or a pattern that matches one")
        jobs += [{"file": str(q)} for q in found]
    seen, unique = set(), []
    for job in jobs:
        key = os.path.abspath(job["file"])
        if key not in seen:
            seen.add(key)
            unique.append(job)
    if not unique:
        raise ValueError("no recordings to fit")
    return unique


def _name(path: str, taken: set[str]) -> str:
    stem = Path(path).stem
    name, k = stem, 2
    while name in taken:
        name, k = f"{stem}-{k}", k + 1
    taken.add(name)
    return name


def _fit_one(job: dict[str, Any], folder: str, options: dict[str, Any]) -> dict[str, Any]:
    """Fit one recording into ``folder`` (in a worker process); never raises: a failure is a row."""
    from .api import fit

    per_file = {k: v for k, v in job.items() if k != "file"}
    if "ramp_start" in per_file:  # a number in the file's time unit, or a quantity
        try:
            per_file["ramp_start"] = float(per_file["ramp_start"])
        except ValueError:
            pass
    if "diameter" in per_file or "radius" in per_file:  # the manifest's bead size replaces the batch's
        options = {**options, "diameter": None, "radius": None}
    try:
        result = fit(job["file"], **{**options, **per_file})
        result.save(folder)
        return dict(status="done")
    except Exception as exc:  # recorded, not raised: one bad recording must not stop a batch
        return dict(status="failed", error=f"{type(exc).__name__}: {exc}")


def row_of(name: str, file: str, folder: Path, status: str = "done", error: str = "") -> dict[str, Any]:
    """The table row of a recording from its ``fit.json`` (or a failure)."""
    import json

    row: dict[str, Any] = {c: None for c in COLUMNS}
    row.update(name=name, file=file, status=status, error=error)
    if status != "done":
        return row
    fit = json.loads((folder / "fit.json").read_text())
    est, iv, dim = fit["estimates"], fit["intervals"], fit["dimensional"]

    def bounds(key):
        i = iv.get(key) or {}
        return i.get("low"), i.get("high")

    def number(v):
        return None if v is None or v == "inf" else float(v)

    row.update(geometry=fit.get("geometry", "planar"), model_adequate=fit.get("model_adequate"), regime=fit["regime"],
               regime_probability=fit["regime_probability"].get(fit["regime"]),
               tau_ve=number(est.get("tau_ve")), tau_pe=number(est.get("tau_pe")),
               t_ve_s=number(dim.get("t_ve")), k_m4_per_N_s=number(dim.get("k")), c_Pa=number(dim.get("c")),
               D_p_m2_per_s=number(dim.get("D_p")), E_A_Pa=number(dim.get("E_A")), noise_N=fit.get("noise"),
               n=fit.get("n"), aic_poroviscoelastic=fit["information_criteria"]["aic"])
    row["tau_ve_low"], row["tau_ve_high"] = bounds("tau_ve")
    row["tau_pe_low"], row["tau_pe_high"] = bounds("tau_pe")
    scale = iv.get("scale") or {}
    row["c_Pa_low"], row["c_Pa_high"] = scale.get("c_low"), scale.get("c_high")
    row["D_p_low"], row["D_p_high"] = (dim.get("D_p_interval") or [None, None])
    for lf in fit.get("lumped", []):
        row[f"aic_{lf['model']}"] = lf.get("aic")
    ind = fit.get("indentation") or {}
    if ind:  # an indentation fit: the skeleton's moduli and the labs' master-curve reading beside them
        inst, mc = ind["instantaneous"], ind.get("master_curve") or {}
        row.update(experiment="indentation", indenter=ind["indenter"], G_Pa=inst["G"], nu=inst["nu"],
                   E_drained_Pa=inst["E_drained"], E_undrained_Pa=inst["E_undrained"],
                   master_curve_G_Pa=mc.get("G"), master_curve_nu=mc.get("nu"), master_curve_D_m2_per_s=mc.get("D"))
    return row


def fit_batch(inputs: list[str], out: str | Path, *, manifest: str | None = None, workers: int | None = None,
              progress: bool = False, **options: Any) -> list[dict[str, Any]]:
    """Fit every recording of ``inputs`` (see :func:`collect`) into ``out`` and write the batch table and the
    population figure; returns the rows.  ``options`` are :func:`ngcyto.fit`'s (each fit runs its direct
    simulations in its own process: ``workers`` recordings at a time, default one per core); ``compile``
    defaults to ``"auto"``: C++-compiled forms when a worker will run at least
    :data:`ngcyto.workers.REAL_COMPILE_MIN_POINTS` simulations (``TYPICAL_SIMULATIONS_PER_FIT`` a recording)."""
    from concurrent.futures import ProcessPoolExecutor, as_completed
    import multiprocessing as mp

    from ..workers import main_hidden

    jobs = collect(list(inputs), manifest)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    taken: set[str] = set()
    named = [(_name(j["file"], taken), j) for j in jobs]
    options = {**options, "workers": 1, "progress": False}
    status: dict[str, dict[str, Any]] = {}
    todo = []
    for name, job in named:
        if (out / name / "fit.json").exists():
            status[name] = dict(status="done")  # finished in an earlier run: not refitted
        else:
            todo.append((name, job))
    n_workers = max(1, min(workers or os.cpu_count() or 1, len(todo) or 1))
    if options.get("compile", "auto") == "auto":
        # a worker process fits several recordings with one built Problem: C++-compiled forms pay for their build
        # once a worker runs enough simulations (ngcyto.workers.resolve_compile)
        from ..workers import resolve_compile

        if resolve_compile("auto", len(todo) / n_workers * TYPICAL_SIMULATIONS_PER_FIT) == "real":
            options["compile"] = "real"  # else each fit decides (ngcyto.workers.fit_compile)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(named), initial=len(named) - len(todo), desc="recordings", unit="fit")
    try:
        if n_workers == 1:
            for name, job in todo:
                status[name] = _fit_one(job, str(out / name), options)
                if bar is not None:
                    bar.update(1)
        elif todo:
            with main_hidden(), ProcessPoolExecutor(n_workers, mp_context=mp.get_context("spawn")) as pool:
                futures = {pool.submit(_fit_one, job, str(out / name), options): name for name, job in todo}
                for fut in as_completed(futures):
                    status[futures[fut]] = fut.result()
                    if bar is not None:
                        bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    rows = [row_of(name, job["file"], out / name, **status[name]) for name, job in named]
    write_table(rows, out)
    plot_population(rows, out / "population.png")
    return rows


def write_table(rows: list[dict[str, Any]], out: Path) -> None:
    """``batch.csv`` (one row per recording, empty cells for missing values) and ``batch.nc`` (xarray, one
    variable per column along ``recording``)."""
    columns = list(COLUMNS) + sorted({k for r in rows for k in r} - set(COLUMNS))
    with open(out / "batch.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r[k]) for k in columns})
    import numpy as np
    import xarray as xr

    data = {}
    for k in columns:
        values = [r.get(k) for r in rows]
        if all(v is None or isinstance(v, (int, float)) for v in values):
            data[k] = ("recording", np.array([np.nan if v is None else float(v) for v in values]))
        else:
            data[k] = ("recording", np.array(["" if v is None else str(v) for v in values]))
    ds = xr.Dataset(data, coords={"recording": [r["name"] for r in rows]})
    for k, unit in (("t_ve_s", "s"), ("k_m4_per_N_s", "m4 N-1 s-1"), ("c_Pa", "Pa"), ("D_p_m2_per_s", "m2 s-1"),
                    ("E_A_Pa", "Pa"), ("noise_N", "N")):
        ds[k].attrs["units"] = unit
    tmp = out / ".batch.nc.tmp"
    ds.to_netcdf(tmp)
    os.replace(tmp, out / "batch.nc")  # a reader never sees half a table


def plot_population(rows: list[dict[str, Any]], path: Path):
    """The fitted cells on the regime diagram (τ_ve, τ_pe with their intervals) and the distributions of t_ve,
    k and c; a panel with no finite value says so."""
    import numpy as np

    from ..plotting import subplots

    done = [r for r in rows if r["status"] == "done"]
    fig, axes = subplots(1, 4, figsize=(16, 3.8))
    ax = axes[0]
    for r in done:
        tv, tp = r["tau_ve"], r["tau_pe"]
        if tv is None or tp is None or not (math.isfinite(tv) and math.isfinite(tp)):
            continue
        xerr = [[tv - (r["tau_ve_low"] or tv)], [(r["tau_ve_high"] or tv) - tv]]
        yerr = [[tp - (r["tau_pe_low"] or tp)], [(r["tau_pe_high"] or tp) - tp]]
        ax.errorbar([tv], [tp], xerr=xerr, yerr=yerr, fmt="o", ms=4, capsize=2, alpha=0.8)
    ax.set(xscale="log", yscale="log", xlim=(1e-4, 5e3), ylim=(1e-4, 5e3), xlabel="τ_ve", ylabel="τ_pe",
           title=f"{len(done)} of {len(rows)} recordings fitted")
    for ax, key, label in zip(axes[1:], ("t_ve_s", "k_m4_per_N_s", "c_Pa"), ("t_ve (s)", "k (m⁴/(N s))", "c (Pa)")):
        v = np.array([r[key] for r in done if r[key] is not None and math.isfinite(r[key]) and r[key] > 0])
        if v.size:
            ax.hist(np.log10(v), bins=max(3, min(20, v.size)))
            ax.set(xlabel=f"log10 {label}", ylabel="recordings")
        else:
            ax.text(0.5, 0.5, f"no finite {label}", ha="center", va="center", transform=ax.transAxes)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return fig
