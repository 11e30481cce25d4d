"""Results of a simulation: plain numpy arrays with save/load.

A :class:`Result` holds named time series (all aligned with ``time``) in ``series``
and exposes each as an attribute: ``result.force``, ``result.settlement``, ...  Which
series exist depends on the experiment (bead pull: the forces of Eqs. 42–43;
confined compression: the settlement).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .scene import Scene


@dataclass
class Result:
    """Time series of one run.

    Bead pull: ``force`` is the paper's F = F_sk + F_pore (Eqs. 42–43) per unit bead surface
    (units of c); ``force_reaction`` and ``force_traction`` are the mixture's total force
    (docs/model.md, note 7); ``apparent_modulus`` is E_A of Eq. 45 computed from ``force``.
    Confined compression: ``settlement`` (top displacement into the column).
    """

    scene: Scene
    series: dict[str, np.ndarray]
    loading_end: int
    apparent_modulus: float | None = None
    stats: dict[str, Any] = field(default_factory=dict)
    field_files: list[str] = field(default_factory=list)

    def __getattr__(self, name: str) -> np.ndarray:
        series = self.__dict__.get("series", {})
        if name in series:
            return series[name]
        raise AttributeError(f"Result has no series {name!r}; available: {sorted(series)}")

    def to_xarray(self):
        import xarray as xr

        data = {k: ("time", v) for k, v in self.series.items() if k != "time"}
        ds = xr.Dataset(data, coords={"time": self.series["time"]})
        ds.attrs.update(loading_end=self.loading_end, scene_toml=self.scene.to_toml(),
                        stats_json=json.dumps(self.stats))
        if self.apparent_modulus is not None:
            ds.attrs["apparent_modulus"] = self.apparent_modulus
        return ds

    def save(self, directory: str | Path) -> Path:
        """Write scene.toml, timeseries.csv, timeseries.nc and summary.json into ``directory``."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        self.scene.to_toml(out / "scene.toml")
        names = ["time"] + [k for k in self.series if k != "time"]
        cols = np.column_stack([self.series[k] for k in names])
        np.savetxt(out / "timeseries.csv", cols, delimiter=",", header=",".join(names), comments="")
        self.to_xarray().to_netcdf(out / "timeseries.nc")
        summary = dict(apparent_modulus=self.apparent_modulus, loading_end=self.loading_end, stats=self.stats,
                       field_files=self.field_files)
        (out / "summary.json").write_text(json.dumps(summary, indent=2))
        return out

    @classmethod
    def load(cls, directory: str | Path) -> "Result":
        d = Path(directory)
        scene = Scene.from_toml(d / "scene.toml")
        with open(d / "timeseries.csv") as fh:
            names = fh.readline().strip().split(",")
        arr = np.loadtxt(d / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)
        series = {k: arr[:, i] for i, k in enumerate(names)}
        if "newton_iterations" in series:
            series["newton_iterations"] = series["newton_iterations"].astype(int)
        summary = json.loads((d / "summary.json").read_text())
        return cls(scene=scene, series=series, apparent_modulus=summary["apparent_modulus"],
                   loading_end=summary["loading_end"], stats=summary["stats"],
                   field_files=summary.get("field_files", []))
