"""Viscoelasticity as one component: the scene's Maxwell branches, their step coefficients and moduli.

The paper has one nonlinear Maxwell branch (Eqs. 17, 22–24, 39–40): S_ve relaxes with e^(−t/τ_ve) towards
zero and is driven by θ_ve dS_hyp/dt.  ngcyto carries any number of such branches, all driven by the same
network stress S_hyp = 2 ∂Ψ_hyp/∂C, each with its own ratio θ_i and time τ_i; the skeleton stress is their
sum (plus S_hyp itself under the ``"sls"`` arrangement).  Because every branch shares Ψ_hyp, one step's
energy stays (base + Σ w_i θ_i) Ψ_hyp + ½ H : C with H = Σ_i (e^(−Δt/τ_i) S_ve,i − w_i θ_i S_hyp^n): the forms
see two numbers whatever the number of branches, and only the history (:mod:`ngcyto.history`) holds one
S_ve per branch (docs/model.md, "Relaxation spectra").

A scene gives its branches in one of three ways (:meth:`Viscoelasticity.from_scene`):

- ``tau_ve``, ``theta_ve`` (the paper's single branch; the default);
- ``maxwell_branches``: a list of ``{theta, tau}`` (a discrete relaxation spectrum);
- ``relaxation = "power-law"`` with ``power_law_exponent`` β: the relaxation function e^(−t/τ_ve) becomes
  φ(t) = (1 + t/τ_ve)^(−β), carried by a Prony series Σ g_i e^(−t/τ_i) with log-spaced times fitted to φ
  over the times the run can see (:func:`power_law_prony`), so that θ_ve keeps its meaning (Σ g_i = φ(0) = 1
  to the series' error) and the relaxation is a power law t^(−β) for t ≫ τ_ve.

Of ngcyto this module imports only :mod:`ngcyto.entries` (the scene is read by its attribute names).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .entries import table_entries

#: the largest relative error of a power law's Prony series over the run's times (issue 36 item 3)
PRONY_TOLERANCE = 0.01
#: below this fraction of min(τ_ve, run duration) φ(t) = (1 + t/τ_ve)^(−β) differs from 1 by less than
#: β·PRONY_SHORTEST < 1 %: the series needs no term faster than it (its times start there)
PRONY_SHORTEST = 1e-2
#: the slowest term is this many run durations long: it decays by 0.1 % over the run, as the slowest part of a
#: power law must (with β = 0.1, φ falls by 1 % from t = τ to 1.1 τ; faster terms alone cannot hold it)
PRONY_LONGEST = 1e3
#: terms per decade tried, fewest first (the first whose measured error is ≤ PRONY_TOLERANCE is used)
PRONY_DENSITIES = (1, 2, 3, 4, 6, 8)
#: the most branches a scene may list (each costs one history array; more than a few per decade is not identifiable)
MAX_MAXWELL_BRANCHES = 64
#: the allowed range of β (open at both ends: β = 0 is no relaxation, β ≥ 1 is not integrable)
POWER_LAW_RANGE = (0.0, 1.0)


class MaxwellBranch(NamedTuple):
    """One Maxwell branch (Eq. 17): stress ratio θ (nondimensional, like ``theta_ve``) and time τ (on a/V, like
    ``tau_ve``).  A tuple, so that a scene holding branches stays hashable and writes them plainly."""

    theta: float
    tau: float


def check_maxwell_branches(name: str, value) -> tuple[MaxwellBranch, ...]:
    """A scene's ``maxwell_branches``: a list of ``{theta, tau}`` tables (or ``[theta, tau]`` pairs, as JSON
    records write them), θ in (0, 1000], τ in (0, inf]; ``()`` when there are none."""
    value = table_entries(name, value, most=MAX_MAXWELL_BRANCHES, noun="branches",
                          example="[{theta = 0.5, tau = 1e-3}, {theta = 0.3, tau = 1.0}]")
    out = []
    for i, entry in enumerate(value, start=1):
        if isinstance(entry, dict):
            keys = set(entry)
            if keys != {"theta", "tau"}:
                raise ValueError(f"{name}: branch {i} has keys {sorted(keys)}; each branch has exactly 'theta' "
                                 "and 'tau'")
            theta, tau = entry["theta"], entry["tau"]
        else:
            try:
                theta, tau = entry
            except (TypeError, ValueError):
                raise ValueError(f"{name}: branch {i} is {entry!r}; expected a {{theta, tau}} table") from None
        if isinstance(tau, str) and tau.strip().lower() in ("inf", "+inf", "infinity"):
            tau = math.inf
        for key, v in (("theta", theta), ("tau", tau)):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or math.isnan(v):
                raise ValueError(f"{name}: branch {i} {key}={v!r}: expected a number")
        theta, tau = float(theta), float(tau)
        if not 0 < theta <= 1e3 or math.isinf(theta):
            raise ValueError(f"{name}: branch {i} theta={theta!r}: allowed range (0, 1000]")
        if not tau > 0:
            raise ValueError(f"{name}: branch {i} tau={tau!r}: allowed range (0, inf]")
        out.append(MaxwellBranch(theta, tau))
    return tuple(out)


check_maxwell_branches.allowed = "a list of up to 64 {theta in (0, 1000], tau in (0, inf]} tables, or empty"


def power_law(t, beta: float, tau: float) -> np.ndarray:
    """The power-law relaxation function φ(t) = (1 + t/τ)^(−β) (φ(0) = 1; ∝ t^(−β) for t ≫ τ)."""
    return (1.0 + np.asarray(t, float) / tau) ** (-beta)


@dataclass(frozen=True)
class PronySeries:
    """Σ_i g_i e^(−t/τ_i) fitted to a relaxation function, with the measured error that chose its density."""

    weights: tuple[float, ...]
    times: tuple[float, ...]
    terms_per_decade: int
    max_relative_error: float  # over {0} ∪ [PRONY_SHORTEST·min(τ, T)/1e3, T], measured on 2000 log-spaced times
    t_end: float

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, float)
        return np.sum([g * np.exp(-t / tau) for g, tau in zip(self.weights, self.times)], axis=0)


def _error_grid(tau: float, t_end: float) -> np.ndarray:
    lo = PRONY_SHORTEST * min(tau, t_end) * 1e-3
    return np.concatenate([[0.0], np.geomspace(lo, t_end, 2000)])


def power_law_prony(beta: float, tau: float, t_end: float, terms_per_decade: int | None = None) -> PronySeries:
    """A Prony series of φ(t) = (1 + t/τ)^(−β) over the times [0, t_end] a run sees.

    Relaxation times log-spaced from PRONY_SHORTEST·min(τ, t_end) to PRONY_LONGEST·t_end at
    ``terms_per_decade``; non-negative weights (each branch a physical, dissipative Maxwell element) by
    non-negative least squares on the relative error at log-spaced times and t = 0.  With
    ``terms_per_decade=None`` the densities of PRONY_DENSITIES are tried in turn and the first whose measured
    largest relative error is ≤ PRONY_TOLERANCE is returned (docs/model.md, "Relaxation spectra", has the
    table, studies/prony_series.py: one term per decade meets 1 % for β ≤ 0.1, or β ≤ 0.7 over a run of 2 τ_ve; two
    per decade meet it for every β in (0.05, 0.95) and runs up to 1e4 τ_ve, to 0.22 %).
    """
    from scipy.optimize import nnls

    if not (POWER_LAW_RANGE[0] < beta < POWER_LAW_RANGE[1]):
        raise ValueError(f"power_law_exponent={beta!r}: allowed range (0, 1)")
    if not (tau > 0 and math.isfinite(tau)):
        raise ValueError(f"tau_ve={tau!r}: a power law needs a finite crossover time tau_ve > 0")
    if not (t_end > 0 and math.isfinite(t_end)):
        raise ValueError(f"the run's duration {t_end!r}: must be finite and positive for a power law's series")
    densities = (terms_per_decade,) if terms_per_decade is not None else PRONY_DENSITIES
    grid = _error_grid(tau, t_end)
    target = power_law(grid, beta, tau)
    best = None
    for m in densities:
        lo, hi = PRONY_SHORTEST * min(tau, t_end), PRONY_LONGEST * t_end
        n = max(2, int(math.ceil(m * math.log10(hi / lo))) + 1)
        times = np.geomspace(lo, hi, n)
        fit_t = np.concatenate([[0.0], np.geomspace(lo / 10, t_end, 8 * n)])
        A = np.exp(-fit_t[:, None] / times[None, :]) / power_law(fit_t, beta, tau)[:, None]
        g, _ = nnls(A, np.ones(fit_t.size))
        approx = np.exp(-grid[:, None] / times[None, :]) @ g
        err = float(np.max(np.abs(approx / target - 1)))
        keep = g > 0
        best = PronySeries(tuple(float(x) for x in g[keep]), tuple(float(x) for x in times[keep]), m, err,
                           float(t_end))
        if err <= PRONY_TOLERANCE:
            return best
    if terms_per_decade is None:
        raise ValueError(f"power_law_exponent={beta!r}: no Prony series of up to {PRONY_DENSITIES[-1]} terms per "
                         f"decade meets {PRONY_TOLERANCE:.0%} (best {best.max_relative_error:.2%})")
    return best


def increment_weight(dt: float, tau: float, kind: str = "paper") -> float:
    """Weight w(Δt) of the hyperelastic increment in Eq. 40.

    ``"paper"``: w = exp(−Δt/2τ), second order while Δt ≲ τ (Eq. 40).
    ``"exact-linear"``: w = (τ/Δt)(1 − exp(−Δt/τ)), exact when S_hyp varies linearly
    within the step and accurate for Δt ≫ τ (docs/model.md, note 8).
    """
    if not math.isfinite(tau):
        return 1.0
    x = dt / tau
    if kind == "paper":
        return math.exp(-0.5 * x)
    if kind == "exact-linear":
        return -math.expm1(-x) / x if x > 1e-12 else 1.0 - 0.5 * x
    raise ValueError(f"viscoelastic_weight={kind!r}; allowed: 'paper', 'exact-linear'")


def decay_factor(dt: float, tau: float) -> float:
    """exp(−Δt/τ) of Eq. 40 (1 for τ = ∞)."""
    return math.exp(-dt / tau) if math.isfinite(tau) else 1.0


@dataclass(frozen=True)
class Viscoelasticity:
    """The Maxwell branches of a scene under its arrangement and increment weight (Eqs. 17, 22, 40).

    branches : the (θ_i, τ_i); arrangement : ``"maxwell"`` (the skeleton stress is the branches alone) or
    ``"sls"`` (S_hyp plus the branches, Eq. 22 read literally); weight : ``viscoelastic_weight``;
    relaxation : how the scene gave them (``"exponential"`` scalar or list, ``"power-law"``); prony : the
    power law's series (``None`` otherwise).
    """

    branches: tuple[MaxwellBranch, ...]
    arrangement: str = "maxwell"
    weight: str = "exact-linear"
    relaxation: str = "exponential"
    prony: PronySeries | None = None

    @classmethod
    def from_scene(cls, scene) -> "Viscoelasticity":
        """The branches a scene asks for: ``maxwell_branches`` when given; the power law's Prony series of
        ``tau_ve``, ``theta_ve``, ``power_law_exponent`` over the run's duration; else the single branch
        (``tau_ve``, ``theta_ve``), dropped when θ_ve = 0."""
        common = dict(arrangement=scene.viscoelastic_arrangement, weight=scene.viscoelastic_weight,
                      relaxation=scene.relaxation)
        if scene.maxwell_branches:
            return cls(tuple(MaxwellBranch(*b) for b in scene.maxwell_branches), **common)
        if scene.relaxation == "power-law":
            series = power_law_prony(scene.power_law_exponent, scene.tau_ve, scene.total_time)
            theta = scene.theta_ve
            return cls(tuple(MaxwellBranch(theta * g, t) for g, t in zip(series.weights, series.times)),
                       prony=series, **common)
        branches = (MaxwellBranch(scene.theta_ve, scene.tau_ve),) if scene.theta_ve > 0 else ()
        return cls(branches, **common)

    @property
    def relaxing(self) -> tuple[MaxwellBranch, ...]:
        """The branches that relax (finite τ): those the history carries."""
        return tuple(b for b in self.branches if math.isfinite(b.tau))

    @property
    def has_history(self) -> bool:
        """True when some branch relaxes (finite τ, θ > 0): history at the integration points."""
        return bool(self.relaxing)

    @property
    def total_theta(self) -> float:
        """Σ θ_i: the branches' unrelaxed stress ratio (θ_ve for one branch or a power law)."""
        return float(sum(b.theta for b in self.branches))

    @property
    def elastic_theta(self) -> float:
        """Σ θ_i of the branches that do not relax (τ = ∞): elastic, θ_i S_hyp at all times."""
        return float(sum(b.theta for b in self.branches if not math.isfinite(b.tau)))

    @property
    def unrelaxed_factor(self) -> float:
        """k of the instantaneous small-strain skeleton k Ψ_hyp: Σ θ_i (maxwell) or 1 + Σ θ_i (sls)."""
        return self.total_theta + (1.0 if self.arrangement == "sls" else 0.0)

    @property
    def relaxed_factor(self) -> float:
        """k after every relaxing branch has relaxed: the non-relaxing branches' θ (+ 1 under sls)."""
        return self.elastic_theta + (1.0 if self.arrangement == "sls" else 0.0)

    def modulus_factor(self, t) -> np.ndarray:
        """k(t) = Σ θ_i e^(−t/τ_i) (+ 1 under sls): the skeleton's small-strain relaxation modulus on the
        network's (a step strain at t = 0)."""
        t = np.asarray(t, float)
        out = np.full(t.shape, 1.0 if self.arrangement == "sls" else 0.0)
        for b in self.branches:
            out = out + b.theta * (np.exp(-t / b.tau) if math.isfinite(b.tau) else 1.0)
        return out

    def step_coefficients(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(e^(−Δt/τ_i), w_i θ_i) of Eq. 40 for each relaxing branch, in branch order."""
        rel = self.relaxing
        decays = np.array([decay_factor(dt, b.tau) for b in rel])
        wthetas = np.array([increment_weight(dt, b.tau, self.weight) * b.theta for b in rel])
        return decays, wthetas

    def step_weight(self, dt: float) -> float:
        """Σ w_i θ_i over every branch (non-relaxing ones with w = 1): the weight of Ψ_hyp's increment in the
        step energy (:func:`ngcyto.viscoelastic.step_energy`)."""
        _, wthetas = self.step_coefficients(dt)
        return float(wthetas.sum()) + self.elastic_theta if wthetas.size else self.elastic_theta

    def describe(self) -> str:
        """One line for a run's header."""
        if self.relaxation == "power-law" and self.prony is not None:
            p = self.prony
            return (f"power-law relaxation (1 + t/tau_ve)^-beta: {len(self.branches)} Maxwell branches "
                    f"({p.terms_per_decade}/decade, error {p.max_relative_error:.2%} over the run)")
        if len(self.branches) == 1:
            b = self.branches[0]
            return f"one Maxwell branch theta {b.theta:g}, tau {b.tau:g}"
        return f"{len(self.branches)} Maxwell branches: " + ", ".join(f"(theta {b.theta:g}, tau {b.tau:g})"
                                                                     for b in self.branches)
