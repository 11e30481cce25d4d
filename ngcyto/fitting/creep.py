"""Fit the poroviscoelastic model to a creep recording: the bead's displacement under a held force (issue 37 item 4).

Model of the data: x(t) = S · x*(t*; θ, F*) + b, with x* the model bead's displacement (in bead diameters) under
``loading = "creep"`` — the force F* = F/(π a² c_ref g) raised over the recording's ramp and held — θ the free
timescales (τ_ve, τ_pe in log10), S = a c_ref / c the displacement scale and b the bead's position before the force
(offset).  For a fixed reference stiffness c_ref the displacement is nearly proportional to the force (exactly in
the linear regime), so S and b are eliminated in closed form for every θ (variable projection, as the relaxation
fit, :mod:`ngcyto.fitting`), and c = a c_ref / S.  Finite strain makes x* not quite proportional to F*: the fit is
repeated with c_ref moved (a secant in log c) until the curve simulated at c_ref needs no scaling, S = a within
:data:`STIFFNESS_SELF_CONSISTENCY` (one extra simulation in the linear regime).

Stages: a start from the record's own half-rise time (τ = t_½ / T), a 3-point-per-decade look around it
(a decade either side, every free τ), then ``scipy.optimize.least_squares`` (trust-region reflective) over θ with
forward differences of :data:`FD_STEP` decade, each residual a direct simulation (at most ``max_simulations``).
Intervals: Wald, from the Jacobian of the curve in (log10 τ, S, b), σ̂² = RSS/(n − q), widened under AR(1) noise
(:func:`~ngcyto.fitting.guardrails.correlated_noise`).  The report says whether the model describes the data
(:func:`~ngcyto.fitting.guardrails.adequacy`: Ljung–Box of the whitened residuals, and the lumped creep models labs
fit — a standard linear solid and a power law J ∝ t^β, each under the same force ramp, compared by AIC).
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..creep_recording import CreepRecording, read_creep_recording
from ..jsonio import dumps
from ..loading import MAX_CREEP_TRAVEL, hold_growth  # noqa: F401 (hold_growth: also this module's)
from ..lumped import power_law_basis, sls_basis
from ..scene import Scene
from ..settings import FIELDS, GEOMETRIES
from .intervals import _wald_variances
from .guardrails import NOISE_MODELS, adequacy, correlated_noise, correlation_warnings, information_criteria
from .objective import DEFAULT_BOUNDS, FitError

#: what a creep fit can free: the two timescales and the stiffness c (the displacement scale)
CREEP_FREE = ("tau_ve", "tau_pe", "scale")
#: forward-difference step of the timescales (decades), as the relaxation fit's
FD_STEP = 0.01
#: c_ref is accepted when the curve simulated at c_ref needs a scale S within this of a (relative): c to about this
STIFFNESS_SELF_CONSISTENCY = 1e-3
MAX_STIFFNESS_PASSES = 4
#: the scene fields the creep fit sets from the recording (a base scene's values are replaced)
PROTOCOL_FIELDS = ("loading", "creep_force", "creep_ramp", "hold_time", "dt", "hold_dt_growth", "output_times",
                   "displacement")


@dataclass
class CreepFitResult:
    """What a creep fit found.  ``estimates`` are nondimensional (τ's on the record's time scale T,
    :mod:`ngcyto.creep_recording`) plus ``scale`` (S, m per bead diameter) and ``offset`` (m); ``dimensional`` holds
    t_ve (s), k (m²/(Pa s)) and c (Pa; planar: c·g); ``intervals`` are Wald intervals at ``confidence`` in each
    parameter's own units (the SI names too)."""

    recording: CreepRecording
    scene: Scene
    free: tuple[str, ...]
    estimates: dict[str, float]
    intervals: dict[str, dict[str, Any]]
    dimensional: dict[str, float]
    model_displacement: np.ndarray
    rss: float
    noise: float
    n_parameters: int
    simulations: int = 0
    warnings: list[str] = field(default_factory=list)
    noise_model: dict[str, Any] = field(default_factory=dict)
    adequacy: dict[str, Any] = field(default_factory=dict)
    alternatives: dict[str, dict[str, Any]] = field(default_factory=dict)
    model_adequate: bool = True
    geometry_factor: float = 1.0
    confidence: float = 0.95
    elapsed: float = 0.0

    @property
    def residuals(self) -> np.ndarray:
        return self.recording.displacement - self.model_displacement

    def table(self) -> str:
        """The report: estimates with intervals, the noise, the model check, the lumped models compared."""
        rec = self.recording
        lines = [f"creep fit of {rec.describe()}", f"  model: {self.scene.geometry}, {self.scene.viscoelastic_arrangement}"
                 f" arrangement, free {', '.join(self.free)}; {self.simulations} simulations, {self.elapsed:.0f} s"]
        units = {"t_ve": "s", "k": "m^2/(Pa s)", "c": "Pa"}
        for key in ("t_ve", "k", "c"):
            v = self.dimensional.get(key)
            if v is None:
                continue
            iv = self.intervals.get(key)
            shown = f"{v:.4g} {units[key]}"
            if iv:
                shown += f"  [{_bound(iv['low'])}, {_bound(iv['high'])}] ({iv['method']}, {self.confidence:.0%})"
            else:
                shown += "  (fixed)"
            lines.append(f"  {key:5s}: {shown}")
        lines.append(f"  nondimensional: tau_ve = {self.estimates['tau_ve']:.4g}, tau_pe = {self.estimates['tau_pe']:.4g}"
                     f" (T = {rec.time_scale:.4g} s)")
        nm = self.noise_model
        lines.append(f"  noise: {self.noise * 1e9:.3g} nm rms, {nm.get('method', 'iid')} (lag-1 {nm.get('rho', 0):.2f})")
        lines.append(f"  model describes the data: {'yes' if self.model_adequate else 'NO'} (Ljung-Box p = "
                     f"{self.adequacy.get('ljung_box_p', float('nan')):.2g})")
        for name, alt in self.alternatives.items():
            lines.append(f"  lumped {name}: dAIC {alt['delta_aic']:+.1f} against the fit ({alt['description']})")
        lines.extend(f"  warning: {w}" for w in self.warnings)
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None):
        """The record and the fitted curve against time, with the residuals below; returns the figure."""
        from ..plotting import subplots

        rec = self.recording
        fig, (ax1, ax2) = subplots(2, 1, figsize=(7, 6), sharex=True, gridspec_kw=dict(height_ratios=(3, 1)))
        ax1.plot(rec.time, rec.displacement * 1e9, ".", ms=2, color="0.6", label="record")
        ax1.plot(rec.time, self.model_displacement * 1e9, "k-", label="poroviscoelastic fit")
        ax1.axvline(rec.force_start, color="0.8", lw=0.8)
        ax1.set_ylabel("bead displacement (nm)")
        d = self.dimensional
        ax1.set_title(f"creep under {rec.force * 1e12:.3g} pN: t_ve {d['t_ve']:.3g} s, c {d['c']:.3g} Pa"
                      + ("" if self.model_adequate else " — the model does not describe the data"), fontsize=9)
        ax1.legend(fontsize=8)
        ax2.plot(rec.time, self.residuals * 1e9, ".", ms=2, color="0.3")
        ax2.axhline(0, color="k", lw=0.6)
        ax2.set_xlabel("time (s)")
        ax2.set_ylabel("residual (nm)")
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig

    def to_dict(self) -> dict:
        return dict(free=list(self.free), estimates=self.estimates, intervals=self.intervals,
                    dimensional=self.dimensional, rss=self.rss, noise=self.noise, n_parameters=self.n_parameters,
                    simulations=self.simulations, warnings=self.warnings, noise_model=self.noise_model,
                    adequacy=self.adequacy, alternatives=self.alternatives, model_adequate=self.model_adequate,
                    geometry_factor=self.geometry_factor, confidence=self.confidence, elapsed=self.elapsed,
                    force=self.recording.force, force_ramp=self.recording.force_ramp,
                    force_start=self.recording.force_start, diameter=self.recording.diameter,
                    time_scale=self.recording.time_scale, source=self.recording.source)

    def save(self, directory: str | Path) -> Path:
        """``creep-fit.json`` (everything above), ``creep-fit.csv`` (time, record, fit, residual in SI units),
        ``creep-fit.png`` and ``scene.toml`` (the fitted scene) in ``directory``."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        (out / "creep-fit.json").write_text(dumps(self.to_dict(), indent=1))
        rec = self.recording
        np.savetxt(out / "creep-fit.csv", np.column_stack([rec.time, rec.displacement, self.model_displacement,
                                                            self.residuals]), delimiter=",", comments="", fmt="%.9g",
                   header="time [s],displacement [m],model displacement [m],residual [m]")
        self.plot(out / "creep-fit.png")
        self.scene.to_toml(out / "scene.toml")
        return out


def _bound(v) -> str:
    return "-" if v is None else f"{v:.4g}"


# ---------------------------------------------------------------------------- the objective
class CreepObjective:
    """Direct simulations of a creep recording: the model curve at the samples for θ (log10 τ's) and c_ref, cached."""

    def __init__(self, rec: CreepRecording, base: Scene, names: list[str], compile: str, geometry_factor: float,
                 ramp_steps: int, hold_steps: int, max_simulations: int, progress: bool):
        self.rec, self.base, self.names = rec, base, names
        self.compile, self.g = compile, geometry_factor
        self.t_star = rec.nondimensional_time
        ramp = rec.force_ramp / rec.time_scale
        self.dt = ramp / ramp_steps
        self.hold = 1.0 - ramp
        self.growth = hold_growth(self.dt, self.hold, hold_steps)
        self.ramp = ramp
        self.cache: dict[tuple, np.ndarray | None] = {}
        self.simulations, self.failures = 0, 0
        self.max_simulations = max_simulations
        self.progress = progress

    def scene(self, x: np.ndarray, c_ref: float) -> Scene:
        taus = {k: 10.0 ** float(v) for k, v in zip(self.names, x)}
        return self.base.replace(loading="creep", creep_force=self.rec.nondimensional_force(c_ref, self.g),
                                 creep_ramp=self.ramp, hold_time=self.hold, dt=self.dt, hold_dt_growth=self.growth,
                                 output_times=(), **taus)

    def curve(self, x: np.ndarray, c_ref: float) -> np.ndarray | None:
        """x*(t*) at the samples (0 before the force), or None where the simulation failed (counted, reported)."""
        key = (tuple(np.round(np.asarray(x, float), 12)), float(c_ref))
        if key in self.cache:
            return self.cache[key]
        if self.simulations >= self.max_simulations:
            raise _Budget()
        from ..newton import ConvergenceError
        from ..simulate import simulate
        from ..stepping import StepSizeError
        from ..workers import cached_problem, forget_problem

        scene = self.scene(x, c_ref)
        self.simulations += 1
        try:
            r = simulate(scene, problem=cached_problem(scene, self.compile))
            m = np.interp(self.t_star, r.time, r.bead_displacement, left=0.0)
        except (ConvergenceError, StepSizeError, ValueError) as exc:
            if isinstance(exc, ValueError) and not str(exc).startswith("creep_force: the bead travelled"):
                raise  # only the bead leaving its range (experiments.BeadPull.observe) is a failed point
            forget_problem(scene, self.compile)
            self.failures += 1
            self.last_failure = f"{type(exc).__name__}: {exc}"
            m = None
        if self.progress:
            shown = ", ".join(f"{k}={10 ** v:.4g}" for k, v in zip(self.names, x))
            print(f"  creep simulation {self.simulations}: {shown or 'fixed timescales'}, c_ref {c_ref:.4g} Pa"
                  + (" (failed)" if m is None else ""), flush=True)
        self.cache[key] = m
        return m


class _Budget(Exception):
    """The fit's max_simulations is spent."""


def _project(y: np.ndarray, m: np.ndarray, S_fixed: float | None) -> tuple[float, float, np.ndarray]:
    """(S, b, residual) of the least-squares fit y ≈ S m + b (S fixed when given)."""
    if S_fixed is not None:
        b = float(np.mean(y - S_fixed * m))
        return S_fixed, b, y - S_fixed * m - b
    A = np.column_stack([m, np.ones_like(m)])
    (S, b), *_ = np.linalg.lstsq(A, y, rcond=None)
    return float(S), float(b), y - S * m - b


# ---------------------------------------------------------------------------- the fit
def fit_creep(data: CreepRecording | str | Path, *, diameter=None, radius=None, force=None, force_ramp=None,
              force_start=0.0, time_unit: str | None = None, displacement_unit: str | None = None,
              force_unit: str | None = None, free=("tau_ve", "tau_pe", "scale"), fixed: dict | None = None,
              stiffness=None, base: Scene | None = None, geometry: str | None = None,
              geometry_factor: float = 1.0, confidence: float = 0.95,
              initial: dict[str, float] | None = None, noise: str = "auto", ramp_steps: int = 8,
              hold_steps: int = 60, max_simulations: int = 80, compile: str = "auto",
              progress: bool = False) -> CreepFitResult:
    """Fit the model to a creep recording (the bead's displacement under a held force; module docstring).

    data : a :class:`~ngcyto.creep_recording.CreepRecording` or a file path (then ``diameter``/``radius``,
        ``force``, ``force_ramp``, ``force_start`` and the ``*_unit`` arguments go to
        :func:`~ngcyto.creep_recording.read_creep_recording`).
    free : among ``tau_ve``, ``tau_pe`` (nondimensional on the record's time scale T) and ``scale`` (the
        stiffness c); the others are the base scene's (``fixed`` sets scene fields, nondimensional).
    stiffness : c (a quantity such as ``"100 Pa"``), required when ``scale`` is not free.
    base : the scene supplying mesh, geometry and fixed physics (default ``Scene(geometry=geometry)``); its
        protocol fields (:data:`PROTOCOL_FIELDS`) are the recording's.
    geometry : ``"axisymmetric"`` (a spherical bead in 3D, c in pascals; the default, as :func:`ngcyto.fit`) or
        ``"planar"`` (the paper's disc: c up to the 2D-to-3D factor ``geometry_factor``); default: the base's.
    initial : starting τ's (nondimensional); default: the record's half-rise time over T.
    ramp_steps, hold_steps : time steps over the force ramp, and geometric steps over the hold.
    compile : the simulations' forms (:func:`ngcyto.workers.fit_compile`).
    """
    started = _time.perf_counter()
    if isinstance(data, CreepRecording):
        if diameter is not None or radius is not None or force is not None:
            raise FitError("the CreepRecording carries its diameter and force: drop diameter/radius/force")
        rec = data
    else:
        try:
            rec = read_creep_recording(data, diameter=diameter, radius=radius, force=force, force_ramp=force_ramp,
                                       force_start=force_start, time_unit=time_unit,
                                       displacement_unit=displacement_unit, force_unit=force_unit)
        except ValueError as exc:
            raise FitError(str(exc)) from None
    free = tuple(free)
    bad = [k for k in free if k not in CREEP_FREE]
    if bad or len(set(free)) != len(free):
        raise FitError(f"free={list(free)!r}: each of {CREEP_FREE} at most once")
    if noise not in NOISE_MODELS:
        raise FitError(f"noise={noise!r}: allowed {NOISE_MODELS}")
    if not 0 < confidence < 1:
        raise FitError(f"confidence={confidence!r}: allowed range (0, 1)")
    for name, v, lo in (("ramp_steps", ramp_steps, 2), ("hold_steps", hold_steps, 5), ("max_simulations",
                                                                                       max_simulations, 1)):
        if not (isinstance(v, int) and v >= lo):
            raise FitError(f"{name}={v!r}: an integer >= {lo}")
    from .api import DEFAULT_GEOMETRY

    if base is not None and geometry is not None and geometry != base.geometry:
        raise FitError(f"geometry={geometry!r} contradicts the base scene's geometry {base.geometry!r}: give one")
    if geometry is not None and geometry not in GEOMETRIES:
        raise FitError(f"geometry={geometry!r}: allowed {GEOMETRIES}")
    base = Scene(geometry=geometry or DEFAULT_GEOMETRY) if base is None else base
    if base.geometry == "axisymmetric" and geometry_factor != 1.0:
        raise FitError(f"geometry_factor={geometry_factor!r}: must be 1 with the axisymmetric geometry (a sphere's "
                       "force)")
    if not (math.isfinite(geometry_factor) and geometry_factor > 0):
        raise FitError(f"geometry_factor={geometry_factor!r}: must be positive")
    fixed = dict(fixed or {})
    clash = sorted(set(fixed) & (set(free) | set(PROTOCOL_FIELDS)))
    if clash:
        raise FitError(f"fixed={fixed!r}: {clash} are free or set from the recording")
    a = rec.diameter
    if "scale" in free:
        if stiffness is not None:
            raise FitError("stiffness is given and scale is free: drop one (stiffness fixes c)")
        c_fixed = None
    else:
        if stiffness is None:
            raise FitError("scale is not free: give the stiffness c (e.g. stiffness='100 Pa')")
        from ..recording import quantity

        c_fixed = float(quantity(stiffness, name="stiffness", dimension="[pressure]").to("Pa").magnitude) \
            if not isinstance(stiffness, (int, float)) else float(stiffness)
        if not c_fixed > 0:
            raise FitError(f"stiffness={stiffness!r}: must be positive")
    names = [k for k in free if k != "scale"]
    warnings: list[str] = []
    y = rec.displacement.astype(float)
    x0_level, rise = _rise(rec)
    if rise < 0:
        warnings.append("the displacement falls under the force: read as the bead moving along it (sign flipped); "
                        "check the sign of the displacement column")
        y = -y
        x0_level, rise = -x0_level, -rise
        rec = _with_displacement(rec, y)
    if not rise / a <= MAX_CREEP_TRAVEL:  # past the travel the mesh around the bead is built for
        raise FitError(f"the bead creeps {rise / a:.3g} bead diameters: past the model's range ({MAX_CREEP_TRAVEL:g} "
                       "a); check the displacement unit and the bead size")
    if not rise > 0:
        raise FitError("the displacement does not change under the force: nothing to fit")
    try:
        base = base.replace(**{k: FIELDS[k][1].default for k in ("displacement", "hold_time")}, **fixed)
    except ValueError as exc:
        raise FitError(f"fixed={fixed!r}: {exc}") from None
    from ..moduli import small_strain_moduli
    from ..workers import fit_compile

    # an elastic guess of c from the rise (Stokes–Kelvin: F = 3π G a x, G in units of c): the passes correct it
    G = small_strain_moduli(base)["G"]
    c_ref = c_fixed if c_fixed is not None else rec.force / (3 * math.pi * a * rise * G * geometry_factor)
    obj = CreepObjective(rec, base, names, fit_compile(compile, base.geometry), geometry_factor, ramp_steps,
                         hold_steps, max_simulations, progress)
    lo = np.array([math.log10(DEFAULT_BOUNDS[k][0]) for k in names])
    hi = np.array([math.log10(DEFAULT_BOUNDS[k][1]) for k in names])
    start = dict(initial or {})
    t_half = _half_rise_time(rec, y, x0_level, rise)
    x = np.clip(np.array([math.log10(float(start.get(k, t_half))) for k in names]), lo, hi)
    S_of = (lambda c: a) if c_fixed is not None else (lambda c: None)
    try:  # the scene the recording implies, checked before any simulation (a base field it contradicts is named)
        obj.scene(x, c_ref)
    except ValueError as exc:
        raise FitError(f"the recording's creep cannot run on the base scene: {exc}") from None

    def residual(xv: np.ndarray, c: float) -> np.ndarray:
        m = obj.curve(xv, c)
        if m is None:  # a failed simulation: the fit with no creep at all (worse than any curve that runs)
            return y - np.mean(y)
        return _project(y, m, S_of(c))[2]

    scale_y = abs(rise)  # residuals in units of the rise: least_squares' tolerances are absolute

    def settle(xv: np.ndarray, c: float) -> tuple[float, bool]:
        """c_ref made self-consistent at fixed θ (one simulation a pass): the c at which the simulated curve needs
        no scaling, S(c) = a within STIFFNESS_SELF_CONSISTENCY — a secant in log c on log(a/S(c)) after the first
        fixed-point step c ← a c / S (finite strain makes x* not proportional to F*: the fixed point alone
        converged by a factor 0.13 a pass at 0.06 a of creep)."""
        seen: list[tuple[float, float]] = []
        for _ in range(MAX_STIFFNESS_PASSES + 2):
            m = obj.curve(xv, c)
            if m is None:
                raise FitError(f"the simulation at the best point failed ({obj.last_failure}); the record may be "
                               "outside the model's range")
            S, _, _ = _project(y, m, None)
            if not S > 0:
                raise FitError(f"the fitted displacement scale is not positive ({S:.3g} m): the bead does not move "
                               "with the force as the model's does; check the force onset (force_start)")
            f = math.log(a / S)
            if abs(f) < STIFFNESS_SELF_CONSISTENCY:
                return c, True
            seen.append((math.log(c), f))
            (l0, f0), (l1, f1) = seen[-2] if len(seen) > 1 else (None, None), seen[-1]
            step = f if l0 is None or f1 == f0 else -f1 * (l1 - l0) / (f1 - f0)
            c = math.exp(math.log(c) + float(np.clip(step, -2.0, 2.0)))
        return c, False

    try:
        if names and not start:  # a look a decade either side of the half-rise time (3 points per free τ)
            trial = np.stack(np.meshgrid(*[np.clip(x[i] + np.array([-1.0, 0.0, 1.0]), lo[i], hi[i])
                                           for i in range(len(names))], indexing="ij"), -1).reshape(-1, len(names))
            rss = [float(residual(p, c_ref) @ residual(p, c_ref)) for p in trial]
            x = trial[int(np.argmin(rss))]
        settled = c_fixed is not None
        for _ in range(MAX_STIFFNESS_PASSES):
            if not settled:
                c_ref, settled = settle(x, c_ref)
            if not names:
                break
            x_new = _least_squares(lambda xv, c: residual(xv, c) / scale_y, x, c_ref, lo, hi)
            moved = float(np.max(np.abs(x_new - x))) > FD_STEP
            x = x_new
            if c_fixed is not None or not moved:
                break
            settled = False  # θ moved: c_ref is checked again at the new θ
        if not settled and c_fixed is None:  # θ moved in the last pass
            c_ref, settled = settle(x, c_ref)
        if not settled:
            warnings.append(f"the stiffness did not settle in {MAX_STIFFNESS_PASSES} passes (the response is far from "
                            "proportional to the force): c carries the last pass's error")
    except _Budget:
        raise FitError(f"max_simulations={max_simulations} spent before the fit converged; raise it") from None
    m = obj.curve(x, c_ref)
    S, b, r = _project(y, m, S_of(c_ref))
    return _assemble(rec, obj, names, free, x, c_ref, S, b, m, r, warnings, confidence, noise, geometry_factor,
                     c_fixed, started)


def _least_squares(residual, x0, c_ref, lo, hi) -> np.ndarray:
    from scipy.optimize import least_squares

    def jac(xv):
        r0 = residual(xv, c_ref)
        cols = []
        for i in range(len(xv)):
            xp = np.array(xv, float)
            h = FD_STEP if xp[i] + FD_STEP <= hi[i] else -FD_STEP
            xp[i] += h
            cols.append((residual(xp, c_ref) - r0) / h)
        return np.column_stack(cols)

    sol = least_squares(lambda xv: residual(xv, c_ref), x0, jac=jac, bounds=(lo, hi), method="trf",
                        xtol=1e-4, ftol=1e-8, x_scale=1.0)
    return sol.x


def _rise(rec: CreepRecording) -> tuple[float, float]:
    """(level before the force, rise at the end): the median of the samples before the onset (or the first sample)
    and the median of the last tenth minus it."""
    x, t = rec.displacement, rec.time
    before = x[t <= rec.force_start]
    level = float(np.median(before)) if before.size else float(x[0])
    end = float(np.median(x[-max(3, x.size // 10):]))
    return level, end - level


def _half_rise_time(rec: CreepRecording, y: np.ndarray, level: float, rise: float) -> float:
    """The time (over T) after which the displacement first passes half its rise: the start of τ."""
    t_star = rec.nondimensional_time
    above = np.flatnonzero((y - level) >= 0.5 * rise)
    t = t_star[above[0]] if above.size else 0.5
    return float(min(max(t, rec.force_ramp / rec.time_scale, 1e-3), 1.0))


def _with_displacement(rec: CreepRecording, y: np.ndarray) -> CreepRecording:
    import dataclasses

    return dataclasses.replace(rec, displacement=y)


def _lumped_alternatives(rec: CreepRecording, y: np.ndarray) -> dict[str, dict[str, Any]]:
    """The creep models labs fit, under the recording's force ramp (Boltzmann superposition of a compliance J over
    the linear rise: x = (F/t_r) ∫ J(u) du over the window, :mod:`ngcyto.lumped`'s bases with J for G):
    a standard linear solid J = j₀ + j₁ e^(−u/τ) and a power law J = K u^β; each with the offset b."""
    from scipy.optimize import minimize_scalar

    t = rec.time - rec.force_start
    rate = rec.force / rec.force_ramp

    def rss_of(A: np.ndarray):
        A = np.column_stack([A, np.ones_like(y)])
        norms = np.where(np.linalg.norm(A, axis=0) > 0, np.linalg.norm(A, axis=0), 1.0)  # SI columns differ by 1e12
        coef, *_ = np.linalg.lstsq(A / norms, y, rcond=None)
        r = y - (A / norms) @ coef
        return float(r @ r), r, coef / norms

    out = {}
    T = rec.time_scale
    for name, basis, lo, hi, k, desc, key in (
            ("standard linear solid", lambda p: sls_basis(t, rate, rec.force_ramp, 10.0 ** p), math.log10(T) - 4,
             math.log10(T) + 2, 4, "J = j0 + j1 exp(-u/tau)", "tau"),
            ("power law", lambda p: power_law_basis(t, rate, rec.force_ramp, -p), 0.0, 0.99, 3, "J = K u^beta",
             "beta")):
        grid = np.linspace(lo, hi, 41)
        vals = [rss_of(basis(p))[0] for p in grid]
        i = int(np.argmin(vals))
        sol = minimize_scalar(lambda p: rss_of(basis(p))[0], bounds=(grid[max(i - 1, 0)], grid[min(i + 1, 40)]),
                              method="bounded", options=dict(xatol=1e-6))
        p = float(sol.x) if sol.fun <= vals[i] else float(grid[i])
        _, r, _ = rss_of(basis(p))
        out[name] = dict(residuals=r, k=k, description=desc, parameters={key: 10.0 ** p if key == "tau" else p})
    return out


def _assemble(rec, obj, names, free, x, c_ref, S, b, m, r, warnings, confidence, noise, g, c_fixed,
              started) -> CreepFitResult:
    from scipy.stats import norm

    y = rec.displacement  # oriented along the force (fit_creep)
    a, T = rec.diameter, rec.time_scale
    n = y.size
    # the curve's Jacobian in (log10 τ..., S, b): forward differences of the simulations
    cols = []
    for i in range(len(names)):
        xp = np.array(x, float)
        h = FD_STEP if xp[i] + FD_STEP <= math.log10(DEFAULT_BOUNDS[names[i]][1]) else -FD_STEP
        xp[i] += h
        mp = obj.curve(xp, c_ref)
        if mp is None:
            raise FitError(f"the simulation next to the best point failed ({obj.last_failure})")
        cols.append(S * (mp - m) / h)
    pnames = list(names)
    if c_fixed is None:
        cols.append(m)
        pnames.append("scale")
    cols.append(np.ones(n))
    A = np.column_stack(cols)
    q = A.shape[1]
    rss = float(r @ r)
    sigma2 = rss / max(n - q, 1)
    nm = correlated_noise(r, noise, design=A, parameters=pnames)
    z = float(norm.ppf(0.5 + confidence / 2))
    # the columns span metres per decade to 1: scaled to unit norm before inverting, an unconstrained direction infinite
    var = _wald_variances(A) * sigma2
    se = {k: math.sqrt(var[j] * nm["inflations"].get(k, 1.0)) if math.isfinite(var[j]) else math.inf
          for j, k in enumerate(pnames)}
    est = {k: 10.0 ** float(v) for k, v in zip(names, x)}
    for k in ("tau_ve", "tau_pe"):
        est.setdefault(k, float(getattr(obj.base, k)))
    c = a * c_ref / S if c_fixed is None else c_fixed
    est.update(scale=S, offset=b, stiffness=c)
    dim = dict(t_ve=est["tau_ve"] * T, k=a * a / (T * c * est["tau_pe"]) if math.isfinite(est["tau_pe"]) else 0.0,
               c=c)
    intervals: dict[str, dict[str, Any]] = {}
    for k in names:
        bounded = math.isfinite(se[k])  # else not identifiable: no bounds (None), as the relaxation fit's Wald
        lo_ = 10.0 ** (math.log10(est[k]) - z * se[k]) if bounded else None
        hi_ = 10.0 ** (math.log10(est[k]) + z * se[k]) if bounded else None
        intervals[k] = dict(low=lo_, high=hi_, method="wald")
        si = "t_ve" if k == "tau_ve" else "k"
        intervals[si] = dict(low=lo_ * T if bounded else None, high=hi_ * T if bounded else None, method="wald") \
            if si == "t_ve" else dict(low=a * a / (T * c * hi_) if bounded else None,
                                      high=a * a / (T * c * lo_) if bounded else None, method="wald")
        if se[k] > 1.0:
            warnings.append(f"{k} is not determined by the record (its interval spans more than two decades): the "
                            "curve hardly depends on it over this record")
    if c_fixed is None:
        rel = se["scale"] / S
        ok = math.isfinite(rel)
        intervals["scale"] = dict(low=S - z * se["scale"] if ok else None, high=S + z * se["scale"] if ok else None,
                                  method="wald")
        intervals["c"] = dict(low=c * math.exp(-z * rel) if ok else None, high=c * math.exp(z * rel) if ok else None,
                              method="wald")
    if nm["method"] == "iid":
        warnings.extend(correlation_warnings(nm["rho"], n))
    alts = _lumped_alternatives(rec, y)
    rho = float(nm.get("rho_noise", 0.0))
    ad = adequacy(r, rho, q, {k: (v["residuals"], v["k"]) for k, v in alts.items()})
    own_aic = information_criteria(r, q, rho)["aic"]
    alternatives = {k: dict(description=v["description"], parameters=v["parameters"], k=v["k"],
                            delta_aic=information_criteria(v["residuals"], v["k"], rho)["aic"] - own_aic)
                    for k, v in alts.items()}
    warnings.extend(ad["reasons"])
    if obj.failures:
        warnings.append(f"{obj.failures} of {obj.simulations} simulations failed (last: {obj.last_failure}); the "
                        "search stepped around them")
    if not 1e-3 <= c <= 1e6:
        warnings.append(f"implausible magnitude: c = {c:.3g} Pa (cells: 10-10^4 Pa); check the force and displacement "
                        "units and the bead size")
    scene = obj.scene(x, c_ref)
    return CreepFitResult(recording=rec, scene=scene,
                          free=tuple(free), estimates=est, intervals=intervals, dimensional=dim,
                          model_displacement=S * m + b, rss=rss, noise=math.sqrt(sigma2), n_parameters=q,
                          simulations=obj.simulations, warnings=warnings,
                          noise_model={k: v for k, v in nm.items()}, adequacy=ad, alternatives=alternatives,
                          model_adequate=bool(ad["adequate"]), geometry_factor=g, confidence=confidence,
                          elapsed=_time.perf_counter() - started)
