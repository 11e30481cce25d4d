"""Results of a simulation: plain numpy arrays with save/load."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .scene import Scene

#: time series stored per step (all aligned with ``time``)
SERIES = ("time", "bead_displacement", "force", "force_skeleton", "force_pore", "force_reaction",
          "force_traction", "newton_iterations")


@dataclass
class Result:
    """Time series of one bead-pull run.

    ``force`` is the paper's F = F_sk + F_pore (Eqs. 42–43), per unit bead surface, in units of c.
    ``force_reaction`` and ``force_traction`` are the mixture's total force (MODEL-NOTES 7).
    ``apparent_modulus`` is E_A of Eq. 45 computed from ``force``.
    """

    scene: Scene
    time: np.ndarray
    bead_displacement: np.ndarray
    force: np.ndarray
    force_skeleton: np.ndarray
    force_pore: np.ndarray
    force_reaction: np.ndarray
    force_traction: np.ndarray
    newton_iterations: np.ndarray
    apparent_modulus: float
    loading_end: int
    stats: dict[str, Any] = field(default_factory=dict)
    field_files: list[str] = field(default_factory=list)

    def to_xarray(self):
        import xarray as xr

        data = {k: ("time", getattr(self, k)) for k in SERIES if k != "time"}
        ds = xr.Dataset(data, coords={"time": self.time})
        ds.attrs.update(apparent_modulus=self.apparent_modulus, loading_end=self.loading_end,
                        scene_toml=self.scene.to_toml(), stats_json=json.dumps(self.stats))
        for k, unit in (("force", "c"), ("force_skeleton", "c"), ("force_pore", "c")):
            ds[k].attrs["units"] = unit
        return ds

    def save(self, directory: str | Path) -> Path:
        """Write scene.toml, timeseries.csv, timeseries.nc and summary.json into ``directory``."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        self.scene.to_toml(out / "scene.toml")
        cols = np.column_stack([getattr(self, k) for k in SERIES])
        np.savetxt(out / "timeseries.csv", cols, delimiter=",", header=",".join(SERIES), comments="")
        self.to_xarray().to_netcdf(out / "timeseries.nc")
        summary = dict(apparent_modulus=self.apparent_modulus, loading_end=self.loading_end, stats=self.stats,
                       field_files=self.field_files)
        (out / "summary.json").write_text(json.dumps(summary, indent=2))
        return out

    @classmethod
    def load(cls, directory: str | Path) -> "Result":
        d = Path(directory)
        scene = Scene.from_toml(d / "scene.toml")
        arr = np.loadtxt(d / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)
        series = {k: arr[:, i] for i, k in enumerate(SERIES)}
        series["newton_iterations"] = series["newton_iterations"].astype(int)
        summary = json.loads((d / "summary.json").read_text())
        return cls(scene=scene, apparent_modulus=summary["apparent_modulus"], loading_end=summary["loading_end"],
                   stats=summary["stats"], field_files=summary.get("field_files", []), **series)
