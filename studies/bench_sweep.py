# %% [markdown]
# # Benchmark: sweep throughput with 1 and 2 local workers and a Dask LocalCluster
#
# The same N points of the Darcy diagram (its resolution and settings, τ spread over the plane) are
# run side by side into fresh stores with: 1 local worker, 2 local workers, a Dask LocalCluster of
# 2 workers (all single-threaded), and 1 worker with 2 NGSolve threads.  Wall times include process
# start-up and form compilation (paid once per worker), as a user sees them.  Prints points/min, the
# scaling 2 vs 1 worker, the Dask overhead, and the projected wall time of the 400-point diagram.
#
# Run: `python studies/bench_sweep.py [N]` (N ≈ points, default 16: a 4 x 4 sub-grid).
# %%
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ngcyto.sweeps import Axis, Sweep, sweep

HERE = Path(__file__).parent
N = int(sys.argv[1]) if len(sys.argv) > 1 and sys.argv[1].isdigit() else 16
full = Sweep.from_toml(HERE / "sweeps" / "darcy-diagram.toml")
K = max(2, int(round(np.sqrt(N))))  # a K x K sub-grid of the diagram's 20 x 20 values
rng = np.random.default_rng(0)
grid = np.geomspace(1e-4, 5e3, 20)
AXES = (Axis.parse("tau_ve", sorted(float(x) for x in rng.choice(grid, K, replace=False))),
        Axis.parse("tau_pe", sorted(float(x) for x in rng.choice(grid, K, replace=False))))


def run(mode: str) -> tuple[float, int]:
    out = Path(tempfile.mkdtemp(prefix=f"ngcyto-bench-{mode}-"))
    sw = Sweep(base=full.base, axes=AXES, compile=full.compile)
    kw = {"local-1": dict(workers=1, threads_per_worker=1), "local-1x2t": dict(workers=1, threads_per_worker=2),
          "local-2": dict(workers=2, threads_per_worker=1), "dask-2": dict(dask_local=2)}[mode]
    t0 = time.perf_counter()
    ds = sweep(sw, out, progress=False, **kw)
    wall = time.perf_counter() - t0
    n = int((ds["status"] == "done").sum())
    shutil.rmtree(out, ignore_errors=True)
    return wall, n


print(f"{K} x {K} points: tau_ve {AXES[0].values}, tau_pe {AXES[1].values}")
results = {}
for mode in ("local-1", "local-2", "dask-2", "local-1x2t"):
    wall, n = run(mode)
    results[mode] = (wall, n)
    print(f"{mode:8s}: {n} points in {wall:6.1f} s  ->  {60 * n / wall:5.1f} points/min", flush=True)
w1, w2, wd = results["local-1"][0], results["local-2"][0], results["dask-2"][0]
n2 = results["local-2"][1]
print(f"scaling 2 vs 1 local worker : {w1 / w2:.2f}x (linear = 2; 1 NGSolve thread per worker)")
print(f"1 worker x 2 threads        : {results['local-1x2t'][0] / w2:.2f}x the wall time of 2 workers x 1 thread")
print(f"Dask LocalCluster vs local  : {wd / w2:.2f}x the wall time of 2 plain processes")
print(f"projected 400-point diagram : {400 * w2 / n2 / 60:.1f} min with 2 local workers (target <= 15 min)")
