"""Loading protocols: the bead's prescribed path Δx*(t*), one interface for every protocol.

A protocol answers what the experiment and the time loop need and nothing else: ``position(t)`` and
``velocity(t)`` of the bead (nondimensional: lengths on a, times on a/V), ``loading_end`` (where the loading
phase of Eq. 45 ends), ``duration`` and ``must_hit`` (times the steps must land on).  The experiment prescribes
``position`` on the bead, the stepper hits ``must_hit``; neither asks which protocol it is, so a cyclic or an
oscillating protocol plugs in by writing one more class.

* :class:`RampHold` — the paper's: constant unit speed to the travel Δx*, then held (``loading = "ramp-hold"``).
* :class:`Trace` — a measured path: (t*, Δx*) samples interpolated linearly (monotone: no overshoot between
  samples, a monotone record stays monotone, and a piecewise-linear path such as the ramp-and-hold is reproduced
  exactly, kink included — a cubic such as PCHIP rounds the kink), ``loading = "trace"`` with the scene's
  ``trace`` table.
* :class:`Cycles` — triangular cycles at unit speed, out to ``amplitude`` and back to 0 (``loading = "cycles"``).
* :class:`Oscillation` — x(t) = A sin(2π f t) for a number of periods (``loading = "oscillation"``).
* :class:`Creep` — a force, not a path: the total force on the bead raised linearly to ``creep_force`` over
  ``creep_ramp`` and held (magnetic tweezers, ``loading = "creep"``); the bead's displacement is an unknown.
* :class:`ForceTrace` — a recorded force: (t*, F) samples interpolated linearly (``loading = "force-trace"``).

A force-driven protocol has ``force(t)`` (``force_driven = True``) instead of ``position(t)``: the experiment holds
the bead's total force at it and solves for the bead's rigid translation (:mod:`ngcyto.force_control`).

Besides the path, a protocol names its ``kinks`` (where the velocity jumps: the adaptive stepper lands on them and
restarts its error estimate there), its ``max_step`` (the largest step its path allows, or ``None``) and what it
derives from the force it drove (``summarize``: per-cycle energies and peaks, the fundamental of an oscillation).
"""
from __future__ import annotations

import math

import numpy as np


class RampHold:
    """Δx*(t) = min(t, travel): unit speed (the unit of time is a/V) to ``travel``, then held for ``hold``."""

    name = "ramp-hold"
    force_driven = False

    def __init__(self, travel: float, hold: float):
        self.travel, self.hold = float(travel), float(hold)
        self.loading_end = self.travel
        self.duration = self.travel + self.hold
        self.must_hit = (self.loading_end, self.duration)
        self.kinks = (self.loading_end,)

    max_step = None

    def position(self, t: float) -> float:
        return min(t, self.travel)

    def velocity(self, t: float) -> float:
        return 1.0 if t < self.travel else 0.0

    def summarize(self, time, displacement, force) -> dict:
        return {}


class Trace:
    """A measured bead path: ``times`` (from 0, increasing) and ``displacements`` (from 0), interpolated linearly;
    the loading phase ends at ``loading_end`` (default: where the path first reaches its largest displacement —
    give it for a path that creeps on in the hold), the run ends with the last sample."""

    name = "trace"
    force_driven = False

    def __init__(self, times, displacements, loading_end: float | None = None):
        t, x = np.asarray(times, float), np.asarray(displacements, float)
        self.table = (t, x)
        self._slopes = np.diff(x) / np.diff(t)
        self.loading_end = float(t[int(np.argmax(x))]) if loading_end is None else float(loading_end)
        self.duration = float(t[-1])
        self.travel = float(x.max())
        self.must_hit = (self.loading_end, self.duration)
        self.kinks = (self.loading_end,)  # the loading phase's end, as the ramp's (a measured path is not smoothed)

    max_step = None

    def summarize(self, time, displacement, force) -> dict:
        return {}

    def position(self, t: float) -> float:
        return float(np.interp(t, *self.table))

    def velocity(self, t: float) -> float:
        t_s = self.table[0]
        i = int(np.clip(np.searchsorted(t_s, t, side="right") - 1, 0, self._slopes.size - 1))
        return float(self._slopes[i]) if 0 <= t < self.duration else 0.0


def _check_table(name: str, value, what: str) -> tuple[np.ndarray, np.ndarray, tuple]:
    """A (t*, value) table from [0, 0], t* strictly increasing, every entry finite: the times, the values and the
    pairs (``()`` for an empty table: both arrays empty)."""
    try:
        pairs = tuple((float(t), float(x)) for t, x in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a list of [t, {what}] pairs (nondimensional)") from None
    if not pairs:
        return np.zeros(0), np.zeros(0), ()
    t = np.array([p[0] for p in pairs])
    x = np.array([p[1] for p in pairs])
    if len(pairs) < 2:
        raise ValueError(f"{name}: at least 2 [t, {what}] pairs are needed, got {len(pairs)}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise ValueError(f"{name}: every time and {what} must be finite (no NaN or inf)")
    if t[0] != 0.0 or x[0] != 0.0:
        raise ValueError(f"{name}: must start at [0, 0] (the bead at rest at t = 0), got [{t[0]:g}, {x[0]:g}]")
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{name}: times must increase; pair {i + 2} (counting from 1, t = {t[i + 1]:g}) follows "
                         f"t = {t[i]:g}")
    return t, x, pairs


def check_trace(name: str, value) -> tuple[tuple[float, float], ...]:
    """A scene's ``trace``: (t*, Δx*) pairs, t* from 0 and strictly increasing, Δx* from 0, finite, within the
    bead travel a scene allows (1 a, as ``displacement``); ``()`` when there is none."""
    t, x, pairs = _check_table(name, value, "displacement")
    if not pairs:
        return ()
    if x.max() <= 0 or x.max() > 1.0 or x.min() < -1.0:
        raise ValueError(f"{name}: the displacement must reach a positive maximum within 1 (bead diameter), "
                         f"got the range [{x.min():g}, {x.max():g}]")
    return pairs


check_trace.allowed = "[[0, 0], [t, Δx], …] (t increasing)"

#: the largest |force| a creep protocol may hold (units of result.force): far beyond what keeps the bead's travel
#: within the bead diameter; the travel itself is checked during the run (:data:`MAX_CREEP_TRAVEL`)
MAX_CREEP_FORCE = 1e3
#: a force-driven run stops with a ValueError once the bead has travelled this far (the travel a scene's path may
#: reach, as ``displacement``: beyond it the bead leaves the range the mesh around it was built for)
MAX_CREEP_TRAVEL = 1.0


def check_force_trace(name: str, value) -> tuple[tuple[float, float], ...]:
    """A scene's ``force_trace``: (t*, F) pairs, t* from 0 and strictly increasing, F from 0, finite, reaching a
    positive largest force of at most :data:`MAX_CREEP_FORCE`; ``()`` when there is none."""
    t, f, pairs = _check_table(name, value, "force")
    if not pairs:
        return ()
    if f.max() <= 0 or np.abs(f).max() > MAX_CREEP_FORCE:
        raise ValueError(f"{name}: the force must reach a positive maximum and stay within ±{MAX_CREEP_FORCE:g} "
                         f"(units of result.force), got the range [{f.min():g}, {f.max():g}]")
    return pairs


check_force_trace.allowed = "[[0, 0], [t, F], …] (t increasing)"


#: the fewest steps per half cycle (cycles) and per period (oscillation): a protocol's ``max_step``
STEPS_PER_HALF_CYCLE = 10
STEPS_PER_PERIOD = 40
#: the oscillation's transient is skipped until G′ and G″ change by less than this fraction of |G*| from one more
#: skipped period to the next
OSCILLATION_CONVERGENCE = 1e-3


class Cycles:
    """Triangular cycles at unit speed: out to ``amplitude`` in a time A, back to 0 in A, ``cycles`` times (period
    2A).  The loading phase of Eq. 45 is the first out-stroke (a ramp at unit speed)."""

    name = "cycles"
    force_driven = False

    def __init__(self, amplitude: float, cycles: int):
        self.amplitude, self.cycles = float(amplitude), int(cycles)
        self.travel = self.amplitude
        self.loading_end = self.amplitude
        self.duration = 2 * self.amplitude * self.cycles
        self.kinks = tuple(self.amplitude * k for k in range(1, 2 * self.cycles + 1))
        self.must_hit = self.kinks
        self.max_step = self.amplitude / STEPS_PER_HALF_CYCLE

    def position(self, t: float) -> float:
        s = float(np.clip(t, 0.0, self.duration)) % (2 * self.amplitude)
        if t >= self.duration:
            return 0.0
        return s if s <= self.amplitude else 2 * self.amplitude - s

    def velocity(self, t: float) -> float:
        if not 0 <= t < self.duration:
            return 0.0
        return 1.0 if (t % (2 * self.amplitude)) < self.amplitude else -1.0

    def summarize(self, time, displacement, force) -> dict:
        """Per cycle: the work ∮ F dx done on the bead over the cycle (dissipated: the bead returns to 0; in the
        force's normalization × a) and the peak force."""
        t, x, f = (np.asarray(v, float) for v in (time, displacement, force))
        period = 2 * self.amplitude
        work, peak = [], []
        for c in range(self.cycles):
            m = (t >= c * period - 1e-9 * period) & (t <= (c + 1) * period + 1e-9 * period)
            if m.sum() < 3 or t[m][-1] < (c + 1) * period * (1 - 1e-9):
                break
            work.append(float(np.trapezoid(f[m], x[m])))
            peak.append(float(np.max(f[m])))
        return {"cycle_dissipated_energy": work, "cycle_peak_force": peak}


class Oscillation:
    """x(t) = A sin(2π f t) for ``periods`` periods from rest at x = 0; the loading phase of Eq. 45 is the first
    quarter period (out to the first peak).  Its ``summarize`` fits the force's fundamental over the steady periods."""

    name = "oscillation"
    force_driven = False

    def __init__(self, amplitude: float, frequency: float, periods: int):
        self.amplitude, self.frequency, self.periods = float(amplitude), float(frequency), int(periods)
        self.travel = self.amplitude
        quarter = 0.25 / self.frequency
        self.loading_end = quarter
        self.duration = self.periods / self.frequency
        self.kinks = ()  # smooth; the quarter periods are hit so that every period is sampled alike
        self.must_hit = tuple(quarter * k for k in range(1, 4 * self.periods + 1))
        self.max_step = 1.0 / (self.frequency * STEPS_PER_PERIOD)

    def position(self, t: float) -> float:
        return self.amplitude * math.sin(2 * math.pi * self.frequency * min(t, self.duration))

    def velocity(self, t: float) -> float:
        if not 0 <= t < self.duration:
            return 0.0
        return 2 * math.pi * self.frequency * self.amplitude * math.cos(2 * math.pi * self.frequency * t)

    def fundamental(self, time, force, skip: int) -> tuple[float, float, float]:
        """(in-phase, quadrature, mean) amplitudes of F = a sin ωt + b cos ωt + c fitted by least squares over the
        periods after the first ``skip``."""
        t, f = np.asarray(time, float), np.asarray(force, float)
        period = 1.0 / self.frequency
        m = t >= skip * period * (1 - 1e-9)
        w = 2 * math.pi * self.frequency
        A = np.column_stack([np.sin(w * t[m]), np.cos(w * t[m]), np.ones(int(m.sum()))])
        (a, b, c), *_ = np.linalg.lstsq(A, f[m], rcond=None)
        return float(a), float(b), float(c)

    def summarize(self, time, displacement, force) -> dict:
        """The dynamic stiffness F̂/A (in-phase: storage, quadrature: loss; the force's normalization per a) from the
        fundamental over the steady periods: the transient periods skipped are the fewest after which one more
        skipped period changes it by less than OSCILLATION_CONVERGENCE of its magnitude (at least one period is
        fitted; ``oscillation_converged`` says whether that was reached)."""
        t = np.asarray(time, float)
        done = int(math.floor(t[-1] * self.frequency + 1e-9)) if t.size else 0
        if done < 2:
            return {"oscillation_converged": False, "transient_periods": 0}
        est = [self.fundamental(t, force, k)[:2] for k in range(done)]
        chosen, converged = done - 1, False
        for k in range(done - 1):
            a, b = est[k]
            a2, b2 = est[k + 1]
            if math.hypot(a2 - a, b2 - b) <= OSCILLATION_CONVERGENCE * math.hypot(a2, b2):
                chosen, converged = k, True
                break
        a, b = est[chosen]
        return {"dynamic_stiffness_storage": a / self.amplitude, "dynamic_stiffness_loss": b / self.amplitude,
                "transient_periods": chosen, "oscillation_converged": converged}


class Creep:
    """A held force (magnetic tweezers): the total force on the bead (the normalization of ``result.force``) rises
    linearly to ``force`` over ``ramp`` and is held for ``hold``.  The loading phase of Eq. 45 is the ramp."""

    name = "creep"
    force_driven = True
    max_step = None

    def __init__(self, force: float, ramp: float, hold: float):
        self.force_held, self.ramp, self.hold = float(force), float(ramp), float(hold)
        self.loading_end = self.ramp
        self.duration = self.ramp + self.hold
        self.must_hit = (self.loading_end, self.duration)
        self.kinks = (self.loading_end,)  # the force rate jumps: the displacement rate does too

    def force(self, t: float) -> float:
        return self.force_held * min(max(t, 0.0) / self.ramp, 1.0)

    def summarize(self, time, displacement, force) -> dict:
        """The bead's displacement at the end of the ramp and of the run (lengths on a)."""
        t, x = np.asarray(time, float), np.asarray(displacement, float)
        i = int(np.argmin(np.abs(t - self.loading_end)))
        return {"creep_force": self.force_held, "creep_displacement_loaded": float(x[i]),
                "creep_displacement_end": float(x[-1])}


class ForceTrace:
    """A recorded force: ``times`` (from 0, increasing) and ``forces`` (from 0), interpolated linearly; the loading
    phase ends where the force first reaches its largest value, the run with the last sample."""

    name = "force-trace"
    force_driven = True
    max_step = None

    def __init__(self, times, forces):
        t, f = np.asarray(times, float), np.asarray(forces, float)
        self.table = (t, f)
        self.loading_end = float(t[int(np.argmax(f))])
        self.duration = float(t[-1])
        self.must_hit = (self.loading_end, self.duration)
        self.kinks = (self.loading_end,)

    def force(self, t: float) -> float:
        return float(np.interp(t, *self.table))

    def summarize(self, time, displacement, force) -> dict:
        t, x = np.asarray(time, float), np.asarray(displacement, float)
        i = int(np.argmin(np.abs(t - self.loading_end)))
        return {"creep_displacement_loaded": float(x[i]), "creep_displacement_end": float(x[-1])}


def loading_protocol(scene) -> RampHold | Trace | Cycles | Oscillation | Creep | ForceTrace:
    """The scene's protocol object (``scene.loading``)."""
    if scene.loading == "creep":
        return Creep(scene.creep_force, scene.creep_ramp, scene.hold_time)
    if scene.loading == "force-trace":
        t, f = zip(*scene.force_trace)
        return ForceTrace(t, f)
    if scene.loading == "trace":
        t, x = zip(*scene.trace)
        return Trace(t, x, scene.trace_loading_end)
    if scene.loading == "cycles":
        return Cycles(scene.amplitude, scene.cycles)
    if scene.loading == "oscillation":
        return Oscillation(scene.amplitude, scene.frequency, scene.periods)
    travel = {"bead-pull": scene.displacement, "indentation": scene.indentation_depth}.get(scene.experiment, 0.0)
    return RampHold(travel, scene.hold_time)


def ramp_hold_trace(travel: float, hold: float, n: int = 50) -> tuple[tuple[float, float], ...]:
    """The ramp-and-hold path as a trace table (for tests and comparisons): the kink at the end of the ramp is
    a sample, so the linear interpolation reproduces the path exactly."""
    ramp = [(float(t), float(t)) for t in np.linspace(0.0, travel, n + 1)]
    hold_t = np.linspace(travel, travel + hold, max(2, n // 2) + 1)[1:]
    return tuple(ramp + [(float(t), float(travel)) for t in hold_t])


def hold_growth(dt: float, hold: float, steps: int) -> float:
    """The factor g > 1 with dt (g^steps − 1)/(g − 1) = hold (geometric hold steps from dt), or 1 when ``steps``
    uniform steps of dt already cover the hold."""
    if steps * dt >= hold:
        return 1.0
    from scipy.optimize import brentq

    top = min(1e3, math.exp(600.0 / steps))  # g^steps stays finite
    return float(brentq(lambda g: dt * math.expm1(steps * math.log(g)) / (g - 1) - hold, 1 + 1e-12, top))
