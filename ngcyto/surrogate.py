"""Surrogates: precomputed force histories over a grid of scene parameters, interpolated.

A surrogate is packed from a finished sweep store (:mod:`ngcyto.sweeps`): every point's bead force
F*(t*) (Eqs. 42–43) resampled onto one time grid, plus E_A (Eq. 45) and the straight-line regime
boundaries of that grid (Eq. 46).  Timescale axes (τ_ve, τ_pe, τ_vis) are interpolated in log10,
others (α, θ_ve) linearly; along each axis the interpolation is monotone piecewise cubic (PCHIP),
so a sigmoidal transition between regimes is not overshot.  In time, curves are resampled with
PCHIP as well (the graded hold has long late steps).

``ngcyto`` ships two, each 16 × 16 points over τ_ve, τ_pe ∈ [1e-4, 5e3] (Darcy, the paper's material) for
the paper's ramp Δx* = 0.1 and a hold of 2.0: ``surrogates/default.nc`` (planar; built by
``ngcyto sweep studies/sweeps/fit-surrogate.toml --out DIR`` and ``python -m ngcyto.surrogate pack DIR OUT``)
and ``surrogates/axisymmetric.nc`` (the spherical bead; ``studies/sweeps/fit-surrogate-axisymmetric.toml``, packed
the same way).
Other protocols get their own surrogate on first use (:func:`surrogate_for`), cached under
``$NGCYTO_CACHE`` (default ``~/.cache/ngcyto``).
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .scene import LEGACY_DEFAULTS, Scene, toml_tables
from .settings import field_names, meta

#: the fields a surrogate may vary (``sweepable`` in their metadata); the timescales among them are log axes
AXIS_FIELDS = field_names(sweepable=True)
LOG_AXES = tuple(f for f in AXIS_FIELDS if meta(f).unit == "a/V")
#: the protocol a surrogate answers for at evaluation (travel and hold are inputs of the recording, not the model)
PROTOCOL_FIELDS = ("displacement", "hold_time", "output_times")
SERIES = ("force", "force_skeleton", "force_pore")
# Boundaries of the 20 x 20 Darcy diagram (studies/sweeps/darcy-diagram.toml, docs/user-guide.md "Sweeps"); used
# when a surrogate's own grid cannot give them (fewer than both timescale axes).
DARCY_BOUNDARIES = dict(ve_low=2.2e-3, ve_high=6.8, pe_low=5.1e-3, pe_high=379.0)


#: fit parameters that are timescales but not scene fields (a second Maxwell branch's time, ngcyto.fitting)
LOG_PARAMETERS = LOG_AXES + ("tau_ve_2",)


def to_coordinate(name: str, value):
    """Interpolation coordinate of a parameter value: log10 for timescales, the value otherwise."""
    return np.log10(value) if name in LOG_PARAMETERS else np.asarray(value, float)


def from_coordinate(name: str, coord):
    return 10.0 ** np.asarray(coord, float) if name in LOG_PARAMETERS else np.asarray(coord, float)


@dataclass
class Surrogate:
    """Force histories on a parameter grid.

    base : the scene every point shares apart from the axes (protocol, material, mesh, steps).
    axes : {field: ascending values}.
    time : nondimensional times t* of the curves.
    curves : {"force": array (*axis lengths, n_time), "force_skeleton": ..., "force_pore": ...}.
    apparent_modulus : E_A* (Eq. 45) on the grid.
    boundaries : straight-line regime boundaries {"ve_low", "ve_high", "pe_low", "pe_high"}.
    """

    base: Scene
    axes: dict[str, np.ndarray]
    time: np.ndarray
    curves: dict[str, np.ndarray]
    apparent_modulus: np.ndarray
    boundaries: dict[str, float]
    source: str = ""
    _interp: dict = field(default_factory=dict, repr=False)

    # ------------------------------------------------------------------ queries
    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.axes)

    def bounds(self, name: str) -> tuple[float, float]:
        v = self.axes[name]
        return float(v[0]), float(v[-1])

    def covers(self, displacement: float, hold_time: float) -> bool:
        """True if the surrogate's protocol is this ramp (same Δx*) and its hold lasts at least ``hold_time``."""
        return (math.isclose(self.base.displacement, displacement, rel_tol=1e-6)
                and self.base.hold_time >= hold_time * (1 - 1e-9))

    def _interpolator(self, series: str):
        """The interpolant of one series: PCHIP along the last axis built once (the whole grid's work), or
        scipy's linear grid interpolator where an axis has fewer than four nodes."""
        from scipy.interpolate import PchipInterpolator, RegularGridInterpolator

        if series not in self._interp:
            grid = tuple(to_coordinate(k, v) for k, v in self.axes.items())
            if all(len(v) >= 4 for v in self.axes.values()):
                self._interp[series] = ("pchip", grid, PchipInterpolator(grid[-1], self.curves[series],
                                                                         axis=len(grid) - 1))
            else:
                self._interp[series] = ("linear", grid, RegularGridInterpolator(grid, self.curves[series]))
        return self._interp[series]

    def evaluate(self, coords: np.ndarray, series: str = "force") -> np.ndarray:
        """Curves at interpolation coordinates ``coords`` (shape (m, n_axes), ordered as :attr:`axes`),
        on :attr:`time`; coordinates are clipped to the grid.

        Tensor-product PCHIP in the order of ``scipy.interpolate.RegularGridInterpolator(method="pchip")`` (the
        last axis first, then folding towards the first), so the values are that interpolator's; but the first
        pass reuses one interpolant of the whole grid and each later pass is one PCHIP build for all m points
        (PCHIP's slopes are computed column by column, so stacking points changes nothing) — a fit evaluates the
        surrogate thousands of times, where scipy's per-point loop cost 4 ms a call."""
        from scipy.interpolate import PchipInterpolator

        kind, grid, interp = self._interpolator(series)
        c = np.clip(np.atleast_2d(np.asarray(coords, float)), [g[0] for g in grid], [g[-1] for g in grid])
        if kind == "linear":
            return interp(c)
        n = len(grid)
        folded = np.moveaxis(interp(c[:, -1]), n - 1, 0)  # (m, n_0, …, n_{n-2}, time)
        rows = np.arange(c.shape[0])
        for i in range(n - 2, -1, -1):  # fold axis i (position i + 1 of `folded`) at each point's own coordinate
            pp = PchipInterpolator(grid[i], folded, axis=i + 1)
            coef = pp.c  # (4, intervals, m, n_0, …, n_{i-1}, time): the folded axis was the last grid axis left
            seg = np.clip(np.searchsorted(grid[i], c[:, i], side="right") - 1, 0, len(grid[i]) - 2)
            dx = (c[:, i] - grid[i][seg]).reshape((-1,) + (1,) * (coef.ndim - 3))
            k = coef[:, seg, rows]  # (4, m, …): the cubic of each point's interval, PPoly's local power basis
            folded = ((k[0] * dx + k[1]) * dx + k[2]) * dx + k[3]
        return folded

    def curve(self, series: str = "force", **params) -> np.ndarray:
        """One curve on :attr:`time` at parameter values (every axis must be given)."""
        missing = [k for k in self.axes if k not in params]
        if missing:
            raise ValueError(f"surrogate axes {missing} need values")
        return self.evaluate(np.array([[float(to_coordinate(k, params[k])) for k in self.axes]]), series)[0]

    # ------------------------------------------------------------------ I/O
    def save(self, path: str | Path) -> Path:
        import xarray as xr

        dims = list(self.axes)
        coords = {k: v for k, v in self.axes.items()}
        coords["time"] = self.time
        ds = xr.Dataset({k: (dims + ["time"], v) for k, v in self.curves.items()}, coords=coords)
        ds["apparent_modulus"] = (dims, self.apparent_modulus)
        ds.attrs.update(base_scene_toml=self.base.to_toml(), boundaries_json=json.dumps(self.boundaries),
                        ngcyto_surrogate=1)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + f".tmp{os.getpid()}")
        ds.to_netcdf(tmp)
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Surrogate":
        import tomllib

        import xarray as xr

        path = Path(path)
        if not path.exists():
            raise ValueError(f"surrogate {str(path)!r}: no such file")
        with xr.open_dataset(path) as ds:
            ds = ds.load()
        if "ngcyto_surrogate" not in ds.attrs:
            raise ValueError(f"{str(path)!r} is not an ngcyto surrogate (pack a sweep with `python -m ngcyto.surrogate pack`)")
        tables = tomllib.loads(ds.attrs["base_scene_toml"])
        base_data = toml_tables(tables)
        if "scene" in tables:
            # the flat [scene] table of 0.2 and earlier: a field it lacks did not exist when it was packed, so the
            # surrogate was computed with that version's behaviour — the reduced form, Netgen's plain grading, …
            # (LEGACY_DEFAULTS) — not today's defaults, which a missing key would read as
            for name, value in LEGACY_DEFAULTS.items():
                base_data.setdefault(name, value)
        # execution settings (compile, linear solver, …) change no number: the ones of today, not the packer's
        defaults = Scene()
        base = Scene.from_dict(base_data)
        base = base.replace(**{name: getattr(defaults, name) for name in field_names(execution=True)})
        axes = {k: np.asarray(ds[k].values, float) for k in ds["force"].dims if k != "time"}
        return cls(base=base, axes=axes, time=np.asarray(ds["time"].values, float),
                   curves={k: np.asarray(ds[k].values, float) for k in SERIES if k in ds},
                   apparent_modulus=np.asarray(ds["apparent_modulus"].values, float),
                   boundaries=json.loads(ds.attrs["boundaries_json"]), source=str(path))

    @classmethod
    def from_sweep(cls, directory: str | Path) -> "Surrogate":
        """Pack a finished sweep store (every point done) into a surrogate."""
        from scipy.interpolate import PchipInterpolator

        from .result import Result
        from .sweeps import Store, Sweep, load_sweep

        directory = Path(directory)
        definition = Sweep.from_toml(directory / "sweep.toml")
        bad = [a.field for a in definition.axes if a.field not in AXIS_FIELDS]
        if bad:
            raise ValueError(f"surrogate axes must be among {AXIS_FIELDS}; the sweep also varies {bad}")
        ds = load_sweep(directory)
        status = ds["status"].values
        if (status != "done").any():
            raise ValueError(f"{directory}: {int((status != 'done').sum())} of {status.size} points are not done "
                             f"(`ngcyto sweep --status {directory}`); a surrogate needs every point")
        store = Store(directory)
        axes = {a.field: np.asarray(ds[a.field].values, float) for a in definition.axes}
        for k, v in axes.items():
            if np.any(np.diff(v) <= 0):
                raise ValueError(f"surrogate axis {k} must be strictly ascending")
        keys = ds["key"].values
        ref_time = None
        out: dict[str, np.ndarray] = {}
        for idx in np.ndindex(keys.shape):
            res = Result.load(store.point_dir(str(keys[idx])))
            if ref_time is None:
                ref_time = res.time
                out = {k: np.empty(keys.shape + (ref_time.size,)) for k in SERIES}
            for k in SERIES:
                y = res.series[k]
                out[k][idx] = y if (res.time.size == ref_time.size and np.allclose(res.time, ref_time)) \
                    else PchipInterpolator(res.time, y)(ref_time)
        E = np.asarray(ds["apparent_modulus"].values, float)
        boundaries = dict(DARCY_BOUNDARIES)
        if "tau_ve" in axes and "tau_pe" in axes and len(axes) == 2:
            from .analysis import simplified_boundaries

            b = simplified_boundaries(ds)
            boundaries = {k: float(b[k]) for k in ("ve_low", "ve_high", "pe_low", "pe_high")}
        return cls(base=definition.base, axes=axes, time=ref_time, curves=out, apparent_modulus=E,
                   boundaries=boundaries, source=str(directory))


# ---------------------------------------------------------------------------- default / on first use
#: the shipped surrogate of each geometry (``ngcyto/surrogates/``; how each was built: the module docstring)
SHIPPED = {"planar": "default.nc", "axisymmetric": "axisymmetric.nc"}


def default_path(geometry: str = "planar") -> Path:
    """The shipped surrogate of ``geometry`` (:data:`SHIPPED`)."""
    from importlib import resources

    if geometry not in SHIPPED:
        raise ValueError(f"geometry={geometry!r}: the shipped surrogates are for {tuple(SHIPPED)}")
    return Path(str(resources.files("ngcyto") / "surrogates" / SHIPPED[geometry]))


def default_surrogate(geometry: str = "planar") -> Surrogate:
    return Surrogate.load(default_path(geometry))


def cache_dir() -> Path:
    return Path(os.environ.get("NGCYTO_CACHE", Path.home() / ".cache" / "ngcyto"))


def surrogate_sweep(base: Scene, n: int = 12, tau_range=(1e-4, 5e3)):
    """The sweep whose store packs into a surrogate for ``base``'s protocol (τ_ve × τ_pe, n × n)."""
    from .sweeps import Axis, Sweep

    values = tuple(float(f"{v:.12g}") for v in np.geomspace(tau_range[0], tau_range[1], n))
    return Sweep(base=base, axes=(Axis("tau_ve", values), Axis("tau_pe", values)), compile="auto")


#: seconds one surrogate point takes on one core for a 2-unit hold, by geometry (the shipped bases at τ_ve = τ_pe = 1
#: took 1.9 s planar and 5.4 s axisymmetric on this project's 2-core machine, 2026-12-24, loaded; points at other
#: timescales take up to twice as many steps): for the estimate a surrogate build prints before it starts
SECONDS_PER_POINT = {"planar": 3.0, "axisymmetric": 10.0}


def surrogate_for(base: Scene, *, n: int = 12, progress: bool = True, workers: int | None = None,
                  default: Surrogate | None = None) -> Surrogate:
    """A surrogate for ``base``'s protocol: the shipped default (``default``, loaded if not given) if it
    covers it, else one from the cache, else built now (an n × n sweep with a progress bar) and cached."""
    try:
        default = default or default_surrogate(base.geometry)
        if default.covers(base.displacement, base.hold_time) and same_model(default.base, base):
            return default
        why = (f"it was built for displacement {default.base.displacement:g} and holds up to "
               f"{default.base.hold_time:g}" if not default.covers(base.displacement, base.hold_time) else
               "its fixed physics or numerics differ from this scene's: "
               + ", ".join(k for k in base.identity() if k not in set(AXIS_FIELDS) | set(PROTOCOL_FIELDS)
                           and base.identity()[k] != default.base.identity()[k]))
    except ValueError as exc:  # said, not swallowed (issue 35 item 5)
        why = f"it cannot be read ({exc})"
    definition = surrogate_sweep(base, n)
    digest = hashlib.sha256(definition.to_toml().encode()).hexdigest()[:16]
    root = cache_dir() / "surrogates" / digest
    packed = root / "surrogate.nc"
    if packed.exists():
        return Surrogate.load(packed)
    from .sweeps import sweep

    # said first, even without progress output (--quiet): n² simulations are minutes of work the user did not ask for
    n_workers = workers or max(1, min(2, os.cpu_count() or 1))
    minutes = n * n * SECONDS_PER_POINT.get(base.geometry, 10.0) * max(base.hold_time, 1.0) / 2.0 / n_workers / 60
    print(f"ngcyto: the shipped {base.geometry} surrogate does not serve this recording ({why}); building one for "
          f"displacement {base.displacement:g}, hold {base.hold_time:g}: {n} x {n} = {n * n} simulations on "
          f"{n_workers} worker(s), expected about {minutes:.0f} min (once: cached in {root})", file=sys.stderr)
    sweep(definition, root / "store", workers=workers, progress=progress)
    surrogate = Surrogate.from_sweep(root / "store")
    surrogate.save(packed)
    return Surrogate.load(packed)


def same_model(a: Scene, b: Scene) -> bool:
    """Same scene apart from the protocol and the surrogate's axes."""
    skip = set(AXIS_FIELDS) | set(PROTOCOL_FIELDS)
    da, db = a.identity(), b.identity()
    return all(da[k] == db[k] for k in da if k not in skip)


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m ngcyto.surrogate")
    sub = parser.add_subparsers(dest="command", required=True)
    pack = sub.add_parser("pack", help="pack a finished sweep store into a surrogate NetCDF")
    pack.add_argument("store")
    pack.add_argument("output")
    args = parser.parse_args(argv)
    s = Surrogate.from_sweep(args.store)
    s.save(args.output)
    print(f"wrote {args.output}: axes {{{', '.join(f'{k}[{len(v)}]' for k, v in s.axes.items())}}}, "
          f"{s.time.size} times, boundaries {s.boundaries}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
