"""Results of a simulation: plain numpy arrays with save/load.

A :class:`Result` holds named time series (all aligned with ``time``) in ``series``
and exposes each as an attribute: ``result.force``, ``result.settlement``, ...  Which
series exist depends on the experiment (bead pull: the forces of Eqs. 42–43;
confined compression: the settlement).
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .jsonio import dumps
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
    #: what the protocol derived from the force (:mod:`ngcyto.loading`): per-cycle energies and peaks
    #: (``cycle_dissipated_energy``, ``cycle_peak_force``), an oscillation's dynamic stiffness and its calibration
    protocol_summary: dict[str, Any] = field(default_factory=dict)

    # ------------------------------------------------------------------ oscillation (loading = "oscillation")
    def _moduli(self) -> tuple[float, float] | None:
        ps = self.protocol_summary
        if "storage_modulus" not in ps:
            return None
        return ps["storage_modulus"], ps["loss_modulus"]

    @property
    def storage_modulus(self) -> float | None:
        """G′ at the scene's frequency, in units of c: the in-phase part of the force's fundamental per unit
        amplitude over the steady periods, divided by the geometry's elastic stiffness per unit shear modulus
        (``protocol_summary["calibration"]``: E_A / G of an elastic small-travel pull on the same mesh — 3 for
        Stokes–Kelvin's sphere in an infinite medium; docs/user-guide.md "Cycles and oscillation").  ``None``
        unless ``loading = "oscillation"``."""
        m = self._moduli()
        return None if m is None else m[0]

    @property
    def loss_modulus(self) -> float | None:
        """G″ at the scene's frequency (units of c), the quadrature part (see :attr:`storage_modulus`)."""
        m = self._moduli()
        return None if m is None else m[1]

    @property
    def complex_modulus(self) -> float | None:
        """|G*| = sqrt(G′² + G″²) (units of c)."""
        m = self._moduli()
        return None if m is None else float(np.hypot(*m))

    @property
    def loss_tangent(self) -> float | None:
        """tan δ = G″/G′."""
        m = self._moduli()
        return None if m is None else (m[1] / m[0] if m[0] != 0 else float("inf"))

    # ------------------------------------------------------------------ creep (loading = "creep")
    @property
    def creep_compliance(self) -> np.ndarray | None:
        """J(t) = k x(t) / F (units of 1/c) along the run, k the geometry's elastic calibration E_A/G (as for
        :attr:`storage_modulus`): the material's creep compliance once the force is held (t ≥ ``creep_ramp``; an
        elastic medium gives 1/G, a standard linear solid rises from 1/(G(1 + θ)) to 1/G with the retardation time
        τ(1 + θ)).  ``None`` unless ``loading = "creep"``."""
        ps = self.protocol_summary
        if "creep_force" not in ps or "calibration" not in ps:
            return None
        return ps["calibration"] * np.asarray(self.series["bead_displacement"], float) / ps["creep_force"]

    def __getattr__(self, name: str) -> np.ndarray:
        series = self.__dict__.get("series", {})
        if name in series:
            return series[name]
        raise AttributeError(f"Result has no series {name!r}; available: {sorted(series)}")

    @property
    def interrupted(self) -> bool:
        """True if the run was stopped (Ctrl-C) before its end: the series hold the steps finished."""
        return bool(self.stats.get("interrupted", False))

    def si_series(self) -> dict[str, tuple[np.ndarray, str, str]]:
        """The series with a physical dimension in SI units, ``{"force_N": (values, "N", long name), …}``, for a
        scene with physical scales (``Scene.from_physical``); empty otherwise (:mod:`ngcyto.physical`)."""
        from .physical import si_series

        return si_series(self.scene, self.series)

    def to_xarray(self):
        """The series as an xarray Dataset with CF-style ``units`` and ``long_name`` on every variable; SI
        variables (``force_N``, ``time_s``, …) beside the nondimensional ones when the scene has physical
        scales; the scene, the statistics and the SI values of the scene in the attributes."""
        import xarray as xr

        from .physical import NONDIMENSIONAL_UNITS, PHYSICAL_UNITS

        ds = xr.Dataset(coords={"time": self.series["time"]})
        for k, v in self.series.items():
            unit, long_name = NONDIMENSIONAL_UNITS.get(k, ("1", k.replace("_", " ")))
            attrs = dict(units=unit, long_name=long_name)
            ds[k] = ("time", v, attrs) if k != "time" else ds[k].assign_attrs(attrs)
        for k, (v, unit, long_name) in self.si_series().items():
            ds[k] = ("time", v, dict(units=unit, long_name=long_name))
        ds.attrs.update(loading_end=self.loading_end, scene_toml=self.scene.to_toml(),
                        stats_json=dumps(self.stats), interrupted=int(self.interrupted))
        if self.apparent_modulus is not None:
            ds.attrs["apparent_modulus"] = self.apparent_modulus
        if self.protocol_summary:
            ds.attrs["protocol_summary_json"] = dumps(self.protocol_summary)
        physical = self.scene.physical()
        for k, v in physical.items():  # NetCDF attribute names allow no brackets: the units in one more attribute
            ds.attrs[f"physical_{k}"] = v
        if physical:
            ds.attrs["physical_units"] = "; ".join(f"physical_{k}: {PHYSICAL_UNITS[k][0]} ({PHYSICAL_UNITS[k][1]})"
                                                   for k in physical)
        return ds

    def save(self, directory: str | Path) -> Path:
        """Write scene.toml, timeseries.csv (SI columns added for a scene with physical scales), timeseries.nc
        and summary.json (strict JSON, ``ngcyto.jsonio``: NaN as null, inf as "inf") into ``directory``."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        self.scene.to_toml(out / "scene.toml")
        names = ["time"] + [k for k in self.series if k != "time"]
        columns = [self.series[k] for k in names]
        for k, (v, unit, _) in self.si_series().items():
            names.append(f"{k.rsplit('_', 1)[0]} [{unit}]")
            columns.append(v)
        np.savetxt(out / "timeseries.csv", np.column_stack(columns), delimiter=",", header=",".join(names),
                   comments="")
        self.to_xarray().to_netcdf(out / "timeseries.nc")
        summary = dict(apparent_modulus=self.apparent_modulus, loading_end=self.loading_end,
                       interrupted=self.interrupted, stats=self.stats,
                       # relative to the directory written (the --out of ngcyto run), not to the working directory
                       field_files=[os.path.relpath(f, out) for f in self.field_files],
                       physical=self.scene.physical(), preset=self.scene.preset_note,
                       protocol_summary=self.protocol_summary)
        (out / "summary.json").write_text(dumps(summary, indent=2))
        return out

    @classmethod
    def load(cls, directory: str | Path) -> "Result":
        d = Path(directory)
        scene = Scene.from_toml(d / "scene.toml")
        with open(d / "timeseries.csv") as fh:
            names = fh.readline().strip().split(",")
        arr = np.loadtxt(d / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)
        # the SI columns ("force [N]") are derived from the scene's scales: not stored twice
        series = {k: arr[:, i] for i, k in enumerate(names) if "[" not in k}
        if "newton_iterations" in series:
            series["newton_iterations"] = series["newton_iterations"].astype(int)
        summary = json.loads((d / "summary.json").read_text())
        return cls(scene=scene, series=series, apparent_modulus=summary["apparent_modulus"],
                   loading_end=summary["loading_end"], stats=summary["stats"],
                   field_files=[str(d / f) for f in summary.get("field_files", [])],
                   protocol_summary=summary.get("protocol_summary", {}))

