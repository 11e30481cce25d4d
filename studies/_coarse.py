"""The coarse scene and the small fitting surrogate of the studies that fit synthetic recordings (quick runs, the
statistics of intervals, the SI recovery): 5 × 5 points over τ_ve, τ_pe ∈ [1e-2, 1e2], built once and cached beside
the outputs."""
from __future__ import annotations

from pathlib import Path

from ngcyto import Scene
from ngcyto.scene import LEGACY_DEFAULTS
from ngcyto.surrogate import Surrogate
from ngcyto.sweeps import Axis, Sweep, sweep

#: the coarse scene of the fit tests (tests/test_fit.py TINY): ~0.5 s a simulation, a hold of ten ramp durations
COARSE_FIT_SCENE = dict(LEGACY_DEFAULTS, domain_size=20.0, h_bead=0.25, h_far=5.0, hold_time=1.0, dt=0.02,
                        hold_dt_growth=1.3, viscoelastic_weight="exact-linear", output_times=())


def small_surrogate(base: Scene, folder: Path, name: str) -> Surrogate:
    """The surrogate of ``base`` on the 5 × 5 grid, from ``folder/name.nc`` if it exists, else swept (2 workers)
    into ``folder/name`` and packed there."""
    packed = Path(folder) / f"{name}.nc"
    if not packed.exists():
        sw = Sweep(base=base, axes=(Axis.parse("tau_ve", {"log": [1e-2, 1e2], "n": 5}),
                                    Axis.parse("tau_pe", {"log": [1e-2, 1e2], "n": 5})), compile="fast")
        sweep(sw, Path(folder) / name, workers=2, progress=False)
        Surrogate.from_sweep(Path(folder) / name).save(packed)
    return Surrogate.load(packed)
