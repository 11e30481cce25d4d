"""Fit the poroviscoelastic model to a measured force-relaxation curve (the inverse of :func:`simulate`).

Model of the data: F(t) = S · F*(t*; θ) + b, with F* the model's bead force (Eqs. 42–43) for the
ramp-and-hold of the recording in nondimensional time t* = (t − t_start) V / a, θ the free
nonlinear parameters (τ_ve, τ_pe, τ_vis in log10, α), S the force scale (S = π a² c g, see
:mod:`ngcyto.recording`) and b an unknown force offset.  S and b enter linearly and are eliminated
in closed form for every θ (variable projection), so the searches below run over θ only.

Stages
------
1. **Global** — on a surrogate (:mod:`ngcyto.surrogate`): every θ on a grid 4× finer than the
   surrogate's; the best point of each regime region within 25 σ² of the best is polished on the
   surrogate and simulated directly, and the best direct fit starts the local stage.
   If a profile (stage 3) later meets a better point, the local stage restarts there.
2. **Local** — ``scipy.optimize.least_squares`` (trust-region reflective, finite differences of
   0.01 decade) with direct simulations, from the global optimum; removes the interpolation error.
3. **Uncertainty** — profile likelihood: for each free parameter, the best RSS with that parameter
   held on a grid and the others re-optimized; the 95 % interval is where
   (RSS − RSS_min) / σ̂² ≤ χ²₁(0.95), σ̂² = RSS_min / (n − p).  Profiles are computed on the
   surrogate *corrected* by the direct simulation at the optimum (m_s(θ) + [m_d(θ̂) − m_s(θ̂)]),
   which is exact at θ̂ and carries the surrogate's shape elsewhere.  An interval that reaches the end
   of the explored range is reported as a one-sided bound, or as "not identifiable" if both ends are
   reached (e.g. τ_ve deep in the elastic regime, where the curve does not depend on it).
   Without a surrogate: Wald intervals from the local Jacobian (flagged in the report).
4. **Regime** — the label I–VII of the fitted (τ_ve, τ_pe) from the surrogate's straight-line
   boundaries (Eq. 46 / Fig. 6), and its probability: the profile likelihood
   exp(−ΔRSS / 2σ̂²) integrated over each region with a flat prior in log τ.
5. **Lumped models** — standard linear solid, Jeffreys and power law (:mod:`ngcyto.lumped`) fitted
   to the same curve, compared by AIC/BIC with the poroviscoelastic fit.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import sys
import tempfile
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .recording import Recording, dimensional_parameters, force_scale, read_recording, units
from .scene import Scene
from .surrogate import DARCY_BOUNDARIES, Surrogate, default_surrogate, from_coordinate, surrogate_for, to_coordinate

FREE_CHOICES = ("tau_ve", "tau_pe", "tau_vis", "alpha", "scale")
DEFAULT_BOUNDS = {"tau_ve": (1e-4, 5e3), "tau_pe": (1e-4, 5e3), "tau_vis": (1e-8, 1e-2), "alpha": (1.0, 1.1)}
PROFILE_POINTS = 25
_STATUS = {(True, True): "identified", (False, True): "upper bound", (True, False): "lower bound",
           (False, False): "not identifiable"}
CANDIDATE_WINDOW = 25.0  # regime candidates within this many σ² of the best surrogate RSS are simulated
MAX_RESTARTS = 2  # local-stage restarts from a better point found by the profiles
FD_STEP = 0.01  # forward-difference step of the local Jacobian (fit coordinates)
SCALE_SPAN = 1.0  # decades either side of Ŝ explored by the scale profile


class FitError(ValueError):
    """A fit that cannot be set up (bad combination of free/fixed parameters, surrogate mismatch)."""


# ---------------------------------------------------------------------------- the objective
class _Objective:
    """Data, protocol and the two model evaluators (surrogate and direct simulation)."""

    def __init__(self, rec: Recording, base: Scene, names: list[str], fixed_scale: float | None,
                 surrogate: Surrogate | None, bounds: dict[str, tuple[float, float]], compile: str,
                 workers: int = 1):
        self.rec = rec
        self.base = base
        self.names = names
        self.t = rec.nondimensional_time
        self.y_unit = float(np.max(np.abs(rec.force))) or 1.0
        self.y = rec.force / self.y_unit
        self.fixed_scale = None if fixed_scale is None else fixed_scale / self.y_unit
        self.surrogate = surrogate
        self.lo = np.array([to_coordinate(k, bounds[k][0]) for k in names], float)
        self.hi = np.array([to_coordinate(k, bounds[k][1]) for k in names], float)
        self.compile = compile
        self.correction = np.zeros_like(self.t)
        self.simulations = 0
        self.simulation_time = 0.0
        self._cache: dict[tuple, tuple[np.ndarray, float]] = {}
        self.workers = workers
        self._pool = None

    # ------------------------------------------------------------------ evaluation
    def _to_data_times(self, model_t: np.ndarray, curves: np.ndarray) -> np.ndarray:
        from scipy.interpolate import PchipInterpolator

        out = np.zeros(curves.shape[:-1] + self.t.shape)
        inside = self.t > 0
        tt = np.minimum(self.t[inside], model_t[-1])
        out[..., inside] = PchipInterpolator(model_t, curves, axis=-1)(tt)
        return out

    def surrogate_coords(self, X: np.ndarray) -> np.ndarray:
        """Surrogate coordinates of fit points X (m, len(names)); fixed axes at the base's value."""
        s = self.surrogate
        X = np.atleast_2d(X)
        cols = []
        for k in s.axes:
            if k in self.names:
                cols.append(X[:, self.names.index(k)])
            else:
                cols.append(np.full(X.shape[0], float(to_coordinate(k, getattr(self.base, k)))))
        return np.column_stack(cols)

    def surrogate_curves(self, X: np.ndarray, corrected: bool = True) -> np.ndarray:
        """Surrogate curves at the data times for fit points X (m, len(names)).

        Interpolated in parameter space on the surrogate's own time grid, then in time: PCHIP on the
        few model times is 3x cheaper than on the data times, and a spline in parameter space would
        overshoot where E_A changes by decades between nodes (measured: up to 12x the peak force)."""
        s = self.surrogate
        curves = self._to_data_times(s.time, s.evaluate(self.surrogate_coords(X)))
        return curves + self.correction if corrected else curves

    def scene_at(self, x: np.ndarray) -> Scene:
        changes = {k: float(from_coordinate(k, v)) for k, v in zip(self.names, x)}
        return self.base.replace(**changes)

    def start_workers(self) -> None:
        """Start the worker processes (one NGSolve/BLAS thread each) and let them build the Problem
        (mesh, forms, compiled code) while the parent runs the global stage."""
        if self.workers <= 1 or self._pool is not None:
            return
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        from .sweeps import _die_with_parent, _main_hidden, _worker_threads

        with _worker_threads(1), _main_hidden():
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=mp.get_context("spawn"),
                                             initializer=_die_with_parent)
            for _ in range(self.workers):
                self._pool.submit(_build_problem, self.base.to_dict(), self.compile)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None

    def direct_curves(self, X) -> list[np.ndarray]:
        """Model curves at the data times for the fit points X, simulated (in parallel if workers > 1)
        unless cached."""
        X = [np.asarray(x, float) for x in X]
        todo = []
        for x in X:
            if self.key(x) not in self._cache and all(self.key(x) != self.key(y) for y in todo):
                todo.append(x)
        if todo:
            t0 = _time.perf_counter()
            scenes = [self.scene_at(x).to_dict() for x in todo]
            if self._pool is not None:  # the workers hold the built Problem: use them even for one point
                outs = list(self._pool.map(_simulate_force, scenes, [self.compile] * len(scenes)))
            else:
                outs = [_simulate_force(sc, self.compile) for sc in scenes]
            for x, (tm, force, E) in zip(todo, outs):
                self._cache[self.key(x)] = (self._to_data_times(tm, force[None, :])[0], E)
            self.simulations += len(todo)
            self.simulation_time += _time.perf_counter() - t0
        return [self._cache[self.key(x)][0] for x in X]

    def direct_curve(self, x: np.ndarray) -> np.ndarray:
        return self.direct_curves([x])[0]

    @staticmethod
    def key(x) -> tuple:
        return tuple(np.round(np.asarray(x, float), 10))

    def simulated_modulus(self, x) -> float | None:
        """E_A* (Eq. 45) of a point already simulated, else None."""
        hit = self._cache.get(self.key(x))
        return None if hit is None else float(hit[1])

    # ------------------------------------------------------------------ variable projection
    def project(self, M: np.ndarray, scale: np.ndarray | None = None):
        """(S, b, rss) of y ≈ S m + b for each row m of M (S fixed to ``scale`` or self.fixed_scale if given)."""
        M = np.atleast_2d(M)
        y = self.y
        ym = y.mean()
        mm = M.mean(axis=1)
        fixed = self.fixed_scale if scale is None else scale
        if fixed is None:
            dm = M - mm[:, None]
            var = np.einsum("ij,ij->i", dm, dm)
            cov = dm @ (y - ym)
            S = np.where(var > 1e-300, cov / np.where(var > 1e-300, var, 1.0), 0.0)
        else:
            S = np.broadcast_to(np.asarray(fixed, float), mm.shape).copy()
        b = ym - S * mm
        R = y[None, :] - S[:, None] * M - b[:, None]
        return S, b, np.einsum("ij,ij->i", R, R)

    def residual(self, m: np.ndarray, scale=None) -> np.ndarray:
        S, b, _ = self.project(m[None, :], scale)
        return self.y - S[0] * m - b[0]


def _build_problem(scene_data: dict, compile: str) -> bool:
    import ngsolve as ngs

    from .sweeps import cached_problem

    ngs.SetNumThreads(1)
    cached_problem(Scene.from_dict(scene_data), compile)
    return True


def _simulate_force(scene_data: dict, compile: str) -> tuple[np.ndarray, np.ndarray, float]:
    """(t*, F*, E_A*) of one scene (runs in a worker process or in the parent)."""
    from .simulate import simulate
    from .sweeps import cached_problem

    scene = Scene.from_dict(scene_data)
    result = simulate(scene, problem=cached_problem(scene, compile))
    return result.time, result.force, float(result.apparent_modulus)


# ---------------------------------------------------------------------------- stages
def _grid(lo: np.ndarray, hi: np.ndarray, per_axis: int) -> np.ndarray:
    axes = [np.linspace(a, b, per_axis) for a, b in zip(lo, hi)]
    return np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)


def _polish_surrogate(obj: _Objective, x0: np.ndarray, idx: list[int], fixed: dict[int, float],
                      scale=None) -> tuple[np.ndarray, float]:
    """Minimize the (corrected) surrogate RSS over coordinates ``idx`` with the others at ``fixed``."""
    from scipy.optimize import least_squares

    x = np.array(x0, float)
    for i, v in fixed.items():
        x[i] = v
    if not idx:
        return x, float(_surrogate_rss(obj, x[None, :], scale)[0])

    def fun(z):
        xx = x.copy()
        xx[idx] = z
        return obj.residual(obj.surrogate_curves(xx[None, :])[0], scale)

    z0 = np.clip(x[idx], obj.lo[idx], obj.hi[idx])
    sol = least_squares(fun, z0, bounds=(obj.lo[idx], obj.hi[idx]), diff_step=1e-4, xtol=1e-8, ftol=1e-10,
                        max_nfev=200)
    x[idx] = sol.x
    return x, float(2 * sol.cost)


def _points_on_grid(x_ref: np.ndarray, idx: list[int], lo: np.ndarray, hi: np.ndarray, per_axis: int) -> np.ndarray:
    """Copies of ``x_ref`` with coordinates ``idx`` on a regular grid over [lo, hi] (per_axis points each)."""
    G = _grid(lo, hi, per_axis)
    X = np.repeat(np.asarray(x_ref, float)[None, :], G.shape[0], axis=0)
    X[:, idx] = G
    return X


def _surrogate_rss(obj: _Objective, X: np.ndarray, scale=None) -> np.ndarray:
    """Projected RSS of the (corrected) surrogate at every row of X, in chunks that bound the memory."""
    return np.concatenate([obj.project(obj.surrogate_curves(X[s:s + 2048]), scale)[2] for s in range(0, len(X), 2048)])


def _regime_labels(obj: _Objective, names: list[str], X: np.ndarray, boundaries: dict[str, float]) -> np.ndarray:
    """Regime I–VII of every row of X (fit coordinates; a τ that is not fitted is the base's)."""
    from .analysis import boundary_label

    cols = {k: from_coordinate(k, X[:, names.index(k)]) if k in names else np.full(len(X), getattr(obj.base, k))
            for k in ("tau_ve", "tau_pe")}
    return np.array([boundary_label(a, b, boundaries) for a, b in zip(cols["tau_ve"], cols["tau_pe"])])


def _fd_points(obj: _Objective, x: np.ndarray) -> list[np.ndarray]:
    """x + FD_STEP e_i for each coordinate (− FD_STEP where + would leave the bounds)."""
    pts = []
    for i in range(len(x)):
        xp = np.array(x, float)
        xp[i] += FD_STEP if xp[i] + FD_STEP <= obj.hi[i] else -FD_STEP
        pts.append(xp)
    return pts


def _global_start(obj, names, sur_idx, x0, per_axis, local, n_params) -> np.ndarray:
    """Start of the local stage: the best surrogate point of every regime region (I–VII, by the
    surrogate's boundaries) whose RSS is within ``CANDIDATE_WINDOW`` σ² of the best, each polished on
    the surrogate, then simulated directly (side by side) — the best direct RSS wins.

    Where the RSS is flat across a boundary (e.g. τ_pe from 30 to 5000 in regime II moves the curve
    by less than the noise) the surrogate's interpolation error alone would decide the start, and a
    local search from the wrong side stalls; one candidate per region removes that."""
    X = _points_on_grid(x0, sur_idx, obj.lo[sur_idx], obj.hi[sur_idx], per_axis)
    rss = _surrogate_rss(obj, X)
    best = int(np.argmin(rss))
    sigma2 = rss[best] / max(obj.t.size - n_params, 1)
    labels = _regime_labels(obj, names, X, obj.surrogate.boundaries)
    candidates = []
    for lab in sorted(set(labels)):
        sel = np.flatnonzero(labels == lab)
        j = sel[np.argmin(rss[sel])]
        if rss[j] <= rss[best] + CANDIDATE_WINDOW * sigma2:
            candidates.append(_polish_surrogate(obj, X[j], sur_idx, {})[0])
    if not local or len(candidates) == 1:
        return candidates[0] if len(candidates) == 1 else _polish_surrogate(obj, X[best], sur_idx, {})[0]
    curves = obj.direct_curves(candidates)
    direct = [obj.project(c[None, :])[2][0] for c in curves]
    return candidates[int(np.argmin(direct))]


def _local(obj: _Objective, x0: np.ndarray, max_simulations: int):
    """Least squares with direct simulations; returns (x, converged within the budget).

    The Jacobian is by forward differences of ``FD_STEP`` (in the fit coordinates: 0.01 decade for a
    timescale) whose simulations run side by side in the worker processes."""
    from scipy.optimize import least_squares

    class _Budget(Exception):
        pass

    best = {"x": np.array(x0, float), "rss": math.inf}

    def check(points):
        new = [p for p in points if obj.key(p) not in obj._cache]
        if new and obj.simulations + len(new) > max_simulations:
            raise _Budget

    def fun(z):
        check([z])
        r = obj.residual(obj.direct_curve(z))
        rss = float(r @ r)
        if rss < best["rss"]:
            best.update(x=np.array(z, float), rss=rss)
        return r

    def jac(z):
        pts = _fd_points(obj, z)
        check([z] + pts)
        curves = obj.direct_curves([z] + pts)
        r0 = obj.residual(curves[0])
        return np.column_stack([(obj.residual(c) - r0) / (p[i] - z[i]) for i, (c, p) in enumerate(zip(curves[1:], pts))])

    z0 = np.clip(x0, obj.lo + 1e-9, obj.hi - 1e-9)
    try:
        sol = least_squares(fun, z0, jac=jac, bounds=(obj.lo, obj.hi), xtol=2e-3, ftol=1e-6, gtol=1e-10)
        return sol.x, sol.status > 0
    except _Budget:
        return best["x"], False


def _profile_interval(at, grid: np.ndarray, coarse: np.ndarray, x_hat: float, rss_hat: float, sigma2: float,
                      q: float) -> tuple[dict[str, Any], np.ndarray]:
    """Confidence interval from a profile: the connected set {ΔRSS/σ² ≤ q} around ``x_hat``.

    ``coarse`` is the profile RSS on ``grid``; each crossing found between two grid points is then
    solved to 1e-4 (Brent) with the profile function ``at``, so the interval does not depend on the
    grid spacing.  A side that reaches the end of the grid is unbounded (None)."""
    from scipy.optimize import brentq

    rss_min = min(rss_hat, float(np.nanmin(coarse)))
    delta = (np.asarray(coarse, float) - rss_min) / sigma2
    g, d = grid, np.where(np.isfinite(delta), delta, np.inf)
    i0 = int(np.argmin(d))  # the profile's best point (== the estimate unless the local stage stopped early)
    lo_i = i0
    while lo_i > 0 and d[lo_i - 1] <= q:
        lo_i -= 1
    hi_i = i0
    while hi_i < len(g) - 1 and d[hi_i + 1] <= q:
        hi_i += 1

    def crossing(inside: int, outside: int) -> float:
        f = (lambda v: (at(v) - rss_min) / sigma2 - q)
        a, b = g[inside], g[outside]
        try:
            if f(a) < 0 < f(b):
                return float(brentq(f, a, b, xtol=1e-4))
        except ValueError:
            pass
        if d[inside] <= q < d[outside] and np.isfinite(d[outside]):
            return float(a + (q - d[inside]) * (b - a) / (d[outside] - d[inside]))
        return float(a)

    low = crossing(lo_i, lo_i - 1) if lo_i > 0 else None
    high = crossing(hi_i, hi_i + 1) if hi_i < len(g) - 1 else None
    iv = dict(low=low, high=high, status=_STATUS[(low is not None, high is not None)], range=(float(g[0]), float(g[-1])))
    return iv, delta


# ---------------------------------------------------------------------------- result
@dataclass
class FitResult:
    """Everything a fit found.  Nondimensional values are the scene's (Table 1); ``dimensional`` holds
    the SI values; intervals are at ``confidence``.

    estimates : {"tau_ve", "tau_pe", ("tau_vis"), "alpha", "scale" (N per unit F*), "offset" (N)}.
    intervals : {free name: {"low", "high", "status", "method"}} in the parameter's own units (None =
        unbounded on that side within the explored range, which ``range`` gives).
    regime, regime_probability : label I–VII of the estimate and the probability of each label.
    """

    recording: Recording
    scene: Scene
    free: tuple[str, ...]
    estimates: dict[str, float]
    intervals: dict[str, dict[str, Any]]
    dimensional: dict[str, float]
    regime: str
    regime_probability: dict[str, float]
    model_force: np.ndarray
    rss: float
    noise: float
    n_parameters: int
    lumped: list = field(default_factory=list)
    profiles: dict[str, dict[str, list]] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    simulations: int = 0
    warnings: list[str] = field(default_factory=list)
    geometry_factor: float = 1.0
    confidence: float = 0.95
    boundaries: dict[str, float] = field(default_factory=dict)
    surrogate_source: str = ""
    regime_grid: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def information_criteria(self) -> dict[str, float]:
        from .lumped import information_criteria

        return information_criteria(self.rss, self.recording.time.size, self.n_parameters)

    # ------------------------------------------------------------------ report
    def table(self) -> str:
        ureg = units()
        fu = self.recording.force_unit
        lines = [f"ngcyto fit — {self.recording.source or 'recording'}: {self.recording.describe()}",
                 f"model: 2D poroviscoelastic bead pull, free {', '.join(self.free)}; "
                 f"{self.simulations} direct simulations; RSS-based noise σ = "
                 f"{ureg.Quantity(self.noise, 'N').to(fu).magnitude:.3g} {fu}",
                 f"units: lengths on the bead diameter a = {ureg.Quantity(self.recording.diameter, 'm').to_compact():~.4g}, "
                 f"times on a/V = {self.recording.time_scale:.4g} s, stresses on c", ""]
        lines.append(f"{'parameter':<11}{'estimate':>12}  {int(round(self.confidence * 100))} % interval"
                     f"{'':<14}{'dimensional':<}")
        dims = self.dimensional
        rows = [("tau_ve", "t_ve", "s"), ("tau_pe", "k", "m^2/(Pa s)"), ("tau_vis", "mu", "Pa s"),
                ("alpha", None, None), ("scale", "c", "Pa")]
        for name, dname, dunit in rows:
            if name not in self.estimates:
                continue
            est = self.estimates[name]
            iv = self.intervals.get(name)
            if iv is None:
                rng = "fixed"
            else:
                lo = "" if iv["low"] is None else f"{iv['low']:.3g}"
                hi = "" if iv["high"] is None else f"{iv['high']:.3g}"
                rng = {"identified": f"[{lo}, {hi}]", "lower bound": f"> {lo}", "upper bound": f"< {hi}",
                       "not identifiable": "not identifiable"}[iv["status"]]
            dim = ""
            if dname:
                q = ureg.Quantity(dims[dname], dunit)
                q = q.to("um**2/(Pa*s)") if dname == "k" else q.to_compact()
                dim = f"{dname} = {q:~.3gP}"
            shown = est if name != "scale" else ureg.Quantity(est, "N").to(fu).magnitude
            if name == "scale" and iv and iv["status"] == "identified":
                f = ureg.Quantity(1.0, "N").to(fu).magnitude
                rng = f"[{iv['low'] * f:.3g}, {iv['high'] * f:.3g}] {fu}"
            if iv is not None and iv["status"] != "identified":
                # the curve only bounds this parameter: the point estimate is not a result
                lines.append(f"{name:<11}{'(' + format(shown, '.3g') + ')':>12}  {rng:<26}{dim} "
                             "[bound: estimate not meaningful]")
                continue
            lines.append(f"{name:<11}{shown:>12.4g}  {rng:<26}{dim}")
        off = ureg.Quantity(self.estimates["offset"], "N").to(fu).magnitude
        lines.append(f"{'offset':<11}{off:>12.4g}  {fu}")
        lines.append(f"{'E_A':<11}{self.estimates['apparent_modulus']:>12.4g}  (model units; "
                     f"E_A = {ureg.Quantity(dims['E_A'], 'Pa').to_compact():~.3g})")
        probs = ", ".join(f"{k} {v:.0%}" for k, v in sorted(self.regime_probability.items(), key=lambda kv: -kv[1])
                          if v >= 0.005)
        lines += ["", f"regime: {self.regime}  (probability {self.regime_probability.get(self.regime, 0):.0%}; {probs})"]
        ic = self.information_criteria
        lines += ["", f"{'model':<22}{'k':>3}{'RSS/n':>12}{'AIC':>11}{'ΔAIC':>8}{'BIC':>11}"]
        entries = [("poroviscoelastic", self.n_parameters, self.rss, ic["aic"], ic["bic"])]
        entries += [(f.model, f.k, f.rss, f.aic, f.bic) for f in self.lumped]
        best = min(e[3] for e in entries)
        f2 = ureg.Quantity(1.0, "N").to(fu).magnitude ** 2
        for name, k, rss, aic, bic in entries:
            lines.append(f"{name:<22}{k:>3}{rss * f2 / self.recording.time.size:>12.3g}{aic:>11.1f}"
                         f"{aic - best:>8.1f}{bic:>11.1f}")
        lines += ["", "note: the model is 2D; t_ve and the curve shape are quantitative, the stiffness c (and k, mu, "
                  f"E_A, which use it) only up to the 2D-to-3D geometry factor g = {self.geometry_factor:g} "
                  "(paper Section 6.1)."]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return dict(source=self.recording.source, free=list(self.free), estimates=self.estimates,
                    intervals=self.intervals, dimensional=self.dimensional, regime=self.regime,
                    regime_probability=self.regime_probability, boundaries=self.boundaries,
                    rss=self.rss, noise=self.noise, n=int(self.recording.time.size), k=self.n_parameters,
                    information_criteria=self.information_criteria, lumped=[f.to_dict() for f in self.lumped],
                    profiles=self.profiles, timings=self.timings, simulations=self.simulations,
                    confidence=self.confidence, geometry_factor=self.geometry_factor, warnings=self.warnings,
                    surrogate=self.surrogate_source,
                    length_unit="bead diameter",
                    protocol=dict(diameter_m=self.recording.diameter, radius_m=self.recording.radius, speed_m_per_s=self.recording.speed,
                                  distance_m=self.recording.distance, ramp_start_s=self.recording.ramp_start),
                    note="2D model: absolute stiffness only up to the 2D-to-3D geometry factor (Section 6.1)")

    def save(self, directory: str | Path) -> dict[str, Path]:
        """Write ``scene.toml`` (the fitted scene), ``fit.json`` and ``fit.png`` into ``directory``.

        Everything is rendered first into a temporary directory next to it and then moved into place
        file by file (atomic renames), so a failure never leaves a half-written report."""
        out = Path(directory)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".fit-", dir=out.parent))
        try:
            header = (f"# fitted by ngcyto fit to {self.recording.source or 'a recording'}\n"
                      f"# free: {', '.join(self.free)}; regime {self.regime}\n")
            (tmp / "scene.toml").write_text(header + self.scene.to_toml())
            (tmp / "fit.json").write_text(json.dumps(self.to_dict(), indent=2, default=_json_default))
            from .plotting import plot_fit

            plot_fit(self, tmp / "fit.png")
            out.mkdir(parents=True, exist_ok=True)
            written = {}
            for name in ("scene.toml", "fit.json", "fit.png"):
                os.replace(tmp / name, out / name)
                written[name] = out / name
            return written
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"not JSON serializable: {type(o)}")


# ---------------------------------------------------------------------------- the fit
def fit(data: Recording | str | Path, *, diameter=None, radius=None, speed=None, distance=None, ramp_start=0.0,
        time_unit: str | None = None, force_unit: str | None = None, displacement_unit: str | None = None,
        free: tuple[str, ...] | list[str] = ("tau_ve", "tau_pe", "scale"), fixed: dict[str, Any] | None = None,
        stiffness=None, base: Scene | None = None, surrogate: Surrogate | str | Path | None = "auto",
        local: bool = True, max_simulations: int = 40, geometry_factor: float = 1.0, confidence: float = 0.95,
        lumped: bool = True, initial: dict[str, float] | None = None, compile: str = "fast",
        workers: int | None = None, progress: bool = False) -> FitResult:
    """Fit the model to a force-relaxation recording (see the module docstring for the method).

    data : a :class:`~ngcyto.recording.Recording` or a CSV path (then the bead size — exactly one of
        ``diameter`` and ``radius``; the model's unit of length is the diameter — ``speed``,
        ``distance``, ``ramp_start`` and the ``*_unit`` arguments are passed to
        :func:`~ngcyto.recording.read_recording`).
    free : parameters to fit, among ``tau_ve, tau_pe, tau_vis, alpha, scale`` (``scale`` = the force
        scale, i.e. the stiffness c); the others are fixed at ``fixed`` / ``base``.
    fixed : scene fields to fix (nondimensional, e.g. ``{"alpha": 1.05, "theta_ve": 0.5}``).
    stiffness : c (a quantity such as ``"100 Pa"``), required when ``scale`` is not free.
    base : the scene supplying mesh, steps and fixed physics (default: the surrogate's base).
    surrogate : ``"auto"`` (the shipped default if it covers the recording's protocol, else one built
        on first use and cached), a path or :class:`~ngcyto.surrogate.Surrogate`, or ``None`` (no global
        stage: start from ``initial`` and use Wald intervals).
    local : refine with direct simulations (``max_simulations`` at most); ``False`` = surrogate only
        (seconds instead of a minute; the estimate then carries the surrogate's interpolation error).
    workers : processes for the direct simulations (default: one per free timescale, at most one per
        core; each runs one NGSolve thread, which is faster than threads at this problem size).
    geometry_factor : g in F = π a² c g F* (2D-to-3D; unknown to a 2D model, 1 by default).
    """
    t_start = _time.perf_counter()
    warnings: list[str] = []

    def say(msg: str) -> None:
        if progress:
            print(f"ngcyto fit: {msg} ({_time.perf_counter() - t_start:.0f} s)", file=sys.stderr, flush=True)
    rec = data if isinstance(data, Recording) else read_recording(
        data, diameter=diameter, radius=radius, speed=speed, distance=distance, ramp_start=ramp_start,
        time_unit=time_unit, force_unit=force_unit, displacement_unit=displacement_unit)
    if isinstance(data, Recording) and (diameter is not None or radius is not None):
        raise FitError("the bead size is given twice: the Recording carries its diameter; drop diameter/radius")
    free = tuple(dict.fromkeys(free))
    bad = [p for p in free if p not in FREE_CHOICES]
    if bad or not free:
        raise FitError(f"free={list(free)!r}: choose among {FREE_CHOICES}")
    if not (0.5 <= confidence < 1):
        raise FitError(f"confidence={confidence!r}: allowed range [0.5, 1)")
    if not (math.isfinite(geometry_factor) and geometry_factor > 0):
        raise FitError(f"geometry_factor={geometry_factor!r}: must be positive and finite")
    if isinstance(max_simulations, bool) or not isinstance(max_simulations, int) or max_simulations < 1:
        raise FitError(f"max_simulations={max_simulations!r}: expected an integer ≥ 1")
    fixed = dict(fixed or {})
    clash = sorted(set(fixed) & set(free))
    if clash:
        raise FitError(f"{clash} are both free and fixed")
    area = force_scale(rec.diameter, 1.0, geometry_factor)  # S per unit stiffness c
    fixed_scale = None
    if "scale" not in free:
        if stiffness is None:
            raise FitError("the force scale is fixed (scale not in free) but no stiffness c was given "
                           "(e.g. stiffness='100 Pa')")
        from .recording import quantity

        c = quantity(stiffness, name="stiffness", dimension="[pressure]").to("Pa").magnitude
        fixed_scale = c * area
    elif stiffness is not None:
        raise FitError("stiffness is given but scale is free: drop one of them")

    dx = rec.nondimensional_displacement
    hold = rec.nondimensional_hold
    # --- surrogate and base scene
    sur = None
    if isinstance(surrogate, Surrogate):
        sur = surrogate
    elif isinstance(surrogate, (str, Path)) and str(surrogate) not in ("auto", "default"):
        sur = Surrogate.load(surrogate)
    elif surrogate == "default":
        sur = default_surrogate()
    # the shipped surrogate, loaded once: the default base and the first candidate of "auto"
    shipped = default_surrogate() if sur is None and (base is None or surrogate == "auto") else None
    proto_base = base or (sur.base if sur is not None else shipped.base)
    try:
        proto_base = proto_base.replace(displacement=dx, hold_time=hold, output_times=(), **fixed)
    except ValueError as exc:
        raise FitError(f"the recording's protocol or a fixed value is outside the model's range: {exc} "
                       f"(displacement = distance/diameter = {dx:.4g}, hold = {hold:.4g} in units of a/V, "
                       "a the bead diameter)") from None
    if "tau_vis" in free and proto_base.tau_vis is None:
        # a free τ_vis means Brinkman flow (Section 5.2): start from ``initial`` or 1e-6
        proto_base = proto_base.replace(tau_vis=float((initial or {}).get("tau_vis", 1e-6)))
    if surrogate == "auto":
        sur_base = proto_base.replace(hold_time=_nice_ceiling(hold), tau_vis=None)
        sur = surrogate_for(sur_base, progress=progress, default=shipped)
    fit_base = proto_base
    if sur is not None and not sur.covers(dx, hold):
        raise FitError(f"surrogate {sur.source!r} was built for displacement {sur.base.displacement:g} and hold "
                       f"{sur.base.hold_time:g}; the recording needs displacement {dx:.4g} and hold ≥ {hold:.4g} "
                       "(use surrogate='auto' to build a matching one)")
    names = [p for p in free if p != "scale"]
    bounds = {}
    for k in names:
        bounds[k] = sur.bounds(k) if (sur is not None and k in sur.axes) else DEFAULT_BOUNDS[k]
    if sur is not None:
        from .surrogate import _same_model

        if not _same_model(sur.base, fit_base.replace(**{k: getattr(sur.base, k) for k in names})):
            warnings.append("the surrogate's fixed physics or numerics differ from the fitted scene: the global stage "
                            "and the profiles are approximate away from the optimum")
        missing = [k for k in names if k not in sur.axes]
        if missing:
            warnings.append(f"{missing} are not surrogate axes: held at their initial values in the global stage; "
                            "their intervals are Wald intervals")
    if workers is None:
        workers = max(1, min(len(names), os.cpu_count() or 1))
    obj = _Objective(rec, fit_base, names, fixed_scale, sur, bounds, compile, workers=workers)
    if local and names:
        obj.start_workers()
    try:
        initial = dict(initial or {})
        x0 = np.array([float(to_coordinate(k, initial.get(k, getattr(fit_base, k)))) for k in names])
        x0 = np.clip(x0, obj.lo, obj.hi)

        # --- 1. global
        t1 = _time.perf_counter()
        sur_idx = [i for i, k in enumerate(names) if sur is not None and k in sur.axes]
        if sur_idx:
            per_axis = int(np.clip(4 * max(len(sur.axes[names[i]]) for i in sur_idx), 5,
                                   61 if len(sur_idx) <= 2 else 15))
            x_glob = _global_start(obj, names, sur_idx, x0, per_axis, local, n_params=len(names) + 2)
        else:
            x_glob = x0
        t2 = _time.perf_counter()
        # --- 2. local, 3. uncertainty; repeated from a better point if a profile finds one
        converged = None
        say(f"global stage done: {', '.join(f'{k}={from_coordinate(k, v):.4g}' for k, v in zip(names, x_glob))}")
        n = rec.time.size
        p = len(names) + (1 if fixed_scale is None else 0) + 1
        if n - p < 5:
            raise FitError(f"{n} samples for {p} parameters: too few to estimate the noise")
        from scipy.stats import chi2

        q = float(chi2.ppf(confidence, 1))
        x_start = x_glob
        t_unc = 0.0
        for attempt in range(MAX_RESTARTS + 1):
            if local and names:
                say(f"local stage: direct simulations (at most {max_simulations - obj.simulations} more, "
                    f"{obj.workers} worker(s))")
                x_hat, converged = _local(obj, x_start, max_simulations)
            else:
                x_hat = x_start
            m_hat = obj.direct_curve(x_hat) if (local or sur is None or not names) \
                else obj.surrogate_curves(x_hat[None])[0]
            obj.correction = np.zeros_like(obj.t)
            if local and sur is not None:
                obj.correction = m_hat - obj.surrogate_curves(x_hat[None, :], corrected=False)[0]
            S_hat, b_hat, rss_arr = obj.project(m_hat[None, :])
            S_hat, b_hat, rss_hat = float(S_hat[0]), float(b_hat[0]), float(rss_arr[0])
            sigma2 = rss_hat / (n - p)
            t_u = _time.perf_counter()
            say(f"{obj.simulations} simulations so far; profile likelihoods")
            intervals, profiles, x_better, rss_better = {}, {}, None, rss_hat
            if sur is not None and sigma2 > 0:
                intervals, profiles, x_better, rss_better = _profiles(obj, names, sur_idx, x_hat, S_hat, rss_hat,
                                                                      sigma2, q, fixed_scale is None)
            t_unc += _time.perf_counter() - t_u
            if x_better is None or rss_better > rss_hat - 0.5 * sigma2:
                break
            if attempt == MAX_RESTARTS or (local and obj.simulations >= max_simulations):
                warnings.append("a profile found a better fit than the estimate "
                                f"(ΔRSS/σ² = {(rss_better - rss_hat) / sigma2:.1f}) and no restart is left; "
                                "the intervals are centred on the profile's best point")
                break
            say(f"a profile found a better point ({', '.join(f'{k}={from_coordinate(k, v):.4g}' for k, v in zip(names, x_better))}); "
                "restarting the local stage there")
            warnings.append(f"restart {attempt + 1}: the local stage stopped in a flat or local minimum; "
                            "restarted from the best point of the profiles")
            x_start = x_better
        if local and names and not converged:
            warnings.append(f"the local stage stopped at its budget of {max_simulations} simulations "
                            "(max_simulations); the estimate is the best point found")
        t3 = _time.perf_counter()
        wald_names = [k for k in free if k not in intervals]
        if wald_names and sigma2 > 0:
            intervals.update(_wald(obj, x_hat, m_hat, S_hat, names, wald_names, sigma2, confidence))
        t4 = _time.perf_counter()

        # --- 4. regime
        est = {k: float(from_coordinate(k, v)) for k, v in zip(names, x_hat)}
        scene = fit_base.replace(**est)
        boundaries = sur.boundaries if sur is not None else DARCY_BOUNDARIES
        from .analysis import boundary_label

        regime = boundary_label(scene.tau_ve, scene.tau_pe, boundaries)
        regime_probability, regime_grid = {regime: 1.0}, {}
        if sur is not None and sigma2 > 0:
            regime_probability, regime_grid = _regime_probability(obj, x_hat, names, sigma2, boundaries, scene,
                                                                      intervals)
        # --- 5. lumped
        lumped_fits = []
        if lumped:
            from .lumped import MODELS, fit_lumped

            tt = rec.time - rec.ramp_start
            lumped_fits = [fit_lumped(mdl, tt, rec.force, rec.speed, rec.loading_duration) for mdl in MODELS]
        t5 = _time.perf_counter()

        # --- assemble
        S_phys = S_hat * obj.y_unit
        estimates = dict(est)
        for k in ("tau_ve", "tau_pe", "alpha") + (("tau_vis",) if scene.tau_vis is not None else ()):
            estimates.setdefault(k, getattr(scene, k))
        estimates["scale"] = fixed_scale if fixed_scale is not None else S_phys
        estimates["offset"] = b_hat * obj.y_unit
        E_star = _apparent_modulus(obj, x_hat)
        estimates["apparent_modulus"] = E_star
        c = estimates["scale"] / area
        dimensional = dict(c=c, E_A=c * E_star, **dimensional_parameters(
            diameter=rec.diameter, speed=rec.speed, stiffness=c, tau_ve=scene.tau_ve, tau_pe=scene.tau_pe,
            tau_vis=scene.tau_vis))
        if "scale" in intervals:
            iv = intervals["scale"]
            intervals["scale"]["c_low"] = None if iv["low"] is None else iv["low"] / area
            intervals["scale"]["c_high"] = None if iv["high"] is None else iv["high"] / area
        return FitResult(recording=rec, scene=scene, free=free, estimates=estimates, intervals=intervals,
                         dimensional=dimensional, regime=regime, regime_probability=regime_probability,
                         model_force=(S_hat * m_hat + b_hat) * obj.y_unit, rss=rss_hat * obj.y_unit ** 2,
                         noise=math.sqrt(sigma2) * obj.y_unit, n_parameters=p, lumped=lumped_fits, profiles=profiles,
                         timings=dict(global_stage=t2 - t1, local_stage=t3 - t2 - t_unc,
                                      uncertainty=t_unc + t4 - t3,
                                      regime_and_lumped=t5 - t4, total=_time.perf_counter() - t_start,
                                      simulation=obj.simulation_time),
                         simulations=obj.simulations, warnings=warnings, geometry_factor=geometry_factor,
                         confidence=confidence, boundaries=dict(boundaries),
                         surrogate_source=sur.source if sur is not None else "", regime_grid=regime_grid)
    finally:
        obj.close()


def _nice_ceiling(x: float) -> float:
    """Smallest of 1, 2, 5 × 10^k that is ≥ x (so nearby holds share a cached surrogate)."""
    k = math.floor(math.log10(x))
    for m in (1, 2, 5, 10):
        if m * 10 ** k >= x * (1 - 1e-12):
            return float(f"{m * 10 ** k:.12g}")
    return float(10 ** (k + 1))


def _profiles(obj, names, sur_idx, x_hat, S_hat, rss_hat, sigma2, q, scale_free):
    """Profile-likelihood intervals of every surrogate-axis parameter (and of the scale), and the best
    full parameter vector any profile met (a better fit than ``x_hat`` means the local stage stopped
    early)."""
    intervals: dict[str, dict[str, Any]] = {}
    profiles: dict[str, dict[str, list]] = {}
    best = {"x": None, "rss": rss_hat}

    def keep(x, r):
        if r < best["rss"]:
            best.update(x=np.array(x, float), rss=float(r))
        return r

    for i in sur_idx:
        others = [j for j in sur_idx if j != i]
        k = names[i]

        def at(v, i=i, others=others):
            return keep(*_profile_point(obj, others, {i: v}, x_hat))

        grid = np.unique(np.r_[np.linspace(obj.lo[i], obj.hi[i], PROFILE_POINTS), x_hat[i]])
        coarse = np.array([at(g) for g in grid])
        warm, xs = _warm_profile(obj, grid, i, others, x_hat)
        for x, r in zip(xs, warm):
            keep(x, r)
        coarse = np.minimum(coarse, warm)
        iv, delta = _profile_interval(at, grid, coarse, x_hat[i], rss_hat, sigma2, q)
        conv = (lambda v, k=k: None if v is None else float(from_coordinate(k, v)))
        intervals[k] = dict(low=conv(iv["low"]), high=conv(iv["high"]), status=iv["status"],
                            range=[conv(iv["range"][0]), conv(iv["range"][1])], method="profile likelihood")
        profiles[k] = dict(value=[conv(g) for g in grid], delta=delta.tolist())
    if scale_free:
        sign = float(np.sign(S_hat)) or 1.0

        def at_scale(v):
            return keep(*_profile_point(obj, sur_idx, {}, x_hat, scale=sign * 10 ** v))

        s_hat = math.log10(abs(S_hat))
        grid = np.unique(np.r_[s_hat + np.linspace(-SCALE_SPAN, SCALE_SPAN, PROFILE_POINTS), s_hat])
        iv, delta = _profile_interval(at_scale, grid, np.array([at_scale(g) for g in grid]), s_hat, rss_hat, sigma2, q)
        conv = (lambda v: None if v is None else float(sign * 10 ** v * obj.y_unit))
        intervals["scale"] = dict(low=conv(iv["low"]), high=conv(iv["high"]), status=iv["status"],
                                  range=[conv(iv["range"][0]), conv(iv["range"][1])], method="profile likelihood")
        profiles["scale"] = dict(value=[conv(g) for g in grid], delta=delta.tolist())
    return intervals, profiles, best["x"], best["rss"]


def _profile_point(obj, idx: list[int], fixed: dict[int, float], x_hat: np.ndarray, scale=None):
    """(x, RSS) of the profile with ``fixed`` held: the best of a 7-point-per-axis grid over ``idx`` and the
    estimate itself, polished by least squares on the corrected surrogate."""
    x = np.array(x_hat, float)
    for i, v in fixed.items():
        x[i] = v
    if idx:
        X = np.vstack([x[None, :], _points_on_grid(x, idx, obj.lo[idx], obj.hi[idx], 7)])
        x = X[int(np.argmin(_surrogate_rss(obj, X, scale)))]
    return _polish_surrogate(obj, x, idx, fixed, scale)


def _warm_profile(obj, grid, i, others, x_hat) -> np.ndarray:
    """Profile by continuation from the optimum outwards (catches what a coarse grid start misses)."""
    out = np.full(grid.size, np.inf)
    xs = [None] * grid.size
    i_hat = int(np.argmin(np.abs(grid - x_hat[i])))
    for order in (range(i_hat, grid.size), range(i_hat, -1, -1)):
        x = x_hat.copy()
        for j in order:
            x, r = _polish_surrogate(obj, x, others, {i: grid[j]})
            if r < out[j]:
                out[j], xs[j] = r, x.copy()
    return out, xs


def _wald_variances(A: np.ndarray, rcond: float = 1e-8) -> np.ndarray:
    """diag((AᵀA)⁻¹) with columns scaled to unit norm first; a direction the data do not constrain
    (singular value below ``rcond`` × the largest) gives an infinite variance to every parameter it
    involves — a pseudo-inverse would silently give it zero, i.e. a zero-width interval."""
    norms = np.linalg.norm(A, axis=0)
    out = np.full(A.shape[1], np.inf)
    ok = norms > 0
    if not ok.any():
        return out
    U, sv, Vt = np.linalg.svd(A[:, ok] / norms[ok], full_matrices=False)
    weak = sv < rcond * sv.max()
    with np.errstate(divide="ignore"):
        inv2 = np.where(weak, np.inf, 1.0 / sv ** 2)
    V2 = Vt.T ** 2
    diag = np.where((V2[:, weak] > 1e-12).any(axis=1), np.inf, V2[:, ~weak] @ inv2[~weak]) if weak.any() \
        else V2 @ inv2
    out[ok] = diag / norms[ok] ** 2
    return out


def _wald(obj, x_hat, m_hat, S_hat, names, wanted, sigma2, confidence) -> dict[str, dict[str, Any]]:
    """Wald intervals from the Jacobian of the residual in (θ, S, b) (θ by forward differences of
    0.01 in the fit coordinates, with direct simulations)."""
    from scipy.stats import norm

    pts = _fd_points(obj, x_hat)
    J = np.column_stack([S_hat * (c - m_hat) / (p[i] - x_hat[i])
                         for i, (c, p) in enumerate(zip(obj.direct_curves(pts), pts))]) if pts else np.empty((obj.t.size, 0))
    cols = [J]
    full_names = list(names)
    if obj.fixed_scale is None:
        cols.append(m_hat[:, None])
        full_names.append("scale")
    cols.append(np.ones((obj.t.size, 1)))
    A = np.hstack(cols)
    var = sigma2 * _wald_variances(A)
    z = float(norm.ppf(0.5 + confidence / 2))
    out = {}
    for k in wanted:
        i = full_names.index(k)
        sd = math.sqrt(var[i]) if math.isfinite(var[i]) else math.inf
        if k == "scale":
            c = S_hat * obj.y_unit
            ok = math.isfinite(sd)
            out[k] = dict(low=c - z * sd * obj.y_unit if ok else None, high=c + z * sd * obj.y_unit if ok else None,
                          status="identified" if ok else "not identifiable", method="wald", range=[None, None])
            continue
        lo, hi = x_hat[i] - z * sd, x_hat[i] + z * sd
        low = None if lo <= obj.lo[i] else float(from_coordinate(k, lo))
        high = None if hi >= obj.hi[i] else float(from_coordinate(k, hi))
        out[k] = dict(low=low, high=high, status=_STATUS[(low is not None, high is not None)], method="wald",
                      range=[float(from_coordinate(k, obj.lo[i])), float(from_coordinate(k, obj.hi[i]))])
    return out


def _regime_probability(obj, x_hat, names, sigma2, boundaries, scene, intervals):
    """P(label) ∝ ∫ exp(−ΔRSS/2σ²) d log τ over each region (other parameters at their estimates).

    The integration box spans each identified τ's interval widened threefold about the estimate
    (beyond it the weight is < e^(−8)), the whole surrogate range for a τ that is only bounded."""
    from .analysis import boundary_label

    idx = [names.index(k) for k in ("tau_ve", "tau_pe") if k in names and k in obj.surrogate.axes]
    if not idx:
        return {boundary_label(scene.tau_ve, scene.tau_pe, boundaries): 1.0}, {}
    n = 81 if len(idx) == 2 else 401
    lo, hi = obj.lo[idx].copy(), obj.hi[idx].copy()
    for j, i in enumerate(idx):
        iv = intervals.get(names[i], {})
        if iv.get("status") == "identified":
            a, b = np.log10(iv["low"]), np.log10(iv["high"])
            lo[j] = max(lo[j], min(x_hat[i], a) - 3 * abs(x_hat[i] - a) - 0.05)
            hi[j] = min(hi[j], max(x_hat[i], b) + 3 * abs(b - x_hat[i]) + 0.05)
    X = _points_on_grid(x_hat, idx, lo, hi, n)
    rss = _surrogate_rss(obj, X)
    logw = -(rss - rss.min()) / (2 * sigma2)
    w = np.exp(logw - logw.max())
    w /= w.sum()
    probs: dict[str, float] = {}
    for lab, wi in zip(_regime_labels(obj, names, X, boundaries), w):
        probs[lab] = probs.get(lab, 0.0) + float(wi)
    grid = dict(names=[names[i] for i in idx], axes=[np.linspace(a, b, n).tolist() for a, b in zip(lo, hi)],
                delta=((rss - rss.min()) / sigma2).reshape([n] * len(idx)).tolist())
    s = obj.surrogate
    if "tau_ve" in s.axes and "tau_pe" in s.axes and s.apparent_modulus.ndim == 2:
        grid["map"] = dict(tau_ve=s.axes["tau_ve"].tolist(), tau_pe=s.axes["tau_pe"].tolist(),
                           apparent_modulus=s.apparent_modulus.tolist(),
                           order=[k for k in s.axes if k in ("tau_ve", "tau_pe")])
    return {k: v for k, v in sorted(probs.items())}, grid


def _apparent_modulus(obj: _Objective, x_hat: np.ndarray) -> float:
    """E_A* (Eq. 45) at the estimate: from its direct simulation, else interpolated on the surrogate."""
    E = obj.simulated_modulus(x_hat)
    if E is not None:
        return float(E)
    s = obj.surrogate
    if s is not None:
        from scipy.interpolate import RegularGridInterpolator

        grid = tuple(to_coordinate(k, v) for k, v in s.axes.items())
        c = np.clip(obj.surrogate_coords(x_hat[None, :])[0], [g[0] for g in grid], [g[-1] for g in grid])
        return float(RegularGridInterpolator(grid, s.apparent_modulus, method="linear")([c])[0])
    obj.direct_curve(x_hat)
    return float(obj.simulated_modulus(x_hat))
