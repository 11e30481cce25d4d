"""Stages 1 and 2 of a fit: the global start on the surrogate and the local least-squares with simulations."""
from __future__ import annotations

import math

import numpy as np

from .objective import BudgetExhausted, Objective, fd_points, points_on_grid, regime_labels, surrogate_rss

CANDIDATE_WINDOW = 25.0  # regime candidates within this many σ² of the best surrogate RSS are simulated


def polish_surrogate(obj: Objective, x0: np.ndarray, idx: list[int], fixed: dict[int, float],
                      scale=None) -> tuple[np.ndarray, float]:
    """Minimize the (corrected) surrogate RSS over coordinates ``idx`` with the others at ``fixed``."""
    from scipy.optimize import least_squares

    x = np.array(x0, float)
    for i, v in fixed.items():
        x[i] = v
    if not idx:
        return x, float(surrogate_rss(obj, x[None, :], scale)[0])

    def fun(z):
        xx = x.copy()
        xx[idx] = z
        return obj.residual(obj.surrogate_curves(xx[None, :])[0], scale)

    z0 = np.clip(x[idx], obj.lo[idx], obj.hi[idx])
    sol = least_squares(fun, z0, bounds=(obj.lo[idx], obj.hi[idx]), diff_step=1e-4, xtol=1e-8, ftol=1e-10,
                        max_nfev=200)
    x[idx] = sol.x
    return x, float(2 * sol.cost)


def global_start(obj, names, sur_idx, x0, per_axis, local, n_params) -> np.ndarray:
    """Start of the local stage: the best surrogate point of every regime region (I–VII, by the
    surrogate's boundaries) whose RSS is within ``CANDIDATE_WINDOW`` σ² of the best, each polished on
    the surrogate, then simulated directly (side by side) — the best direct RSS wins.

    Where the RSS is flat across a boundary (e.g. τ_pe from 30 to 5000 in regime II moves the curve
    by less than the noise) the surrogate's interpolation error alone would decide the start, and a
    local search from the wrong side stalls; one candidate per region removes that."""
    X = points_on_grid(x0, sur_idx, obj.lo[sur_idx], obj.hi[sur_idx], per_axis)
    rss = surrogate_rss(obj, X)
    best = int(np.argmin(rss))
    sigma2 = rss[best] / max(obj.t.size - n_params, 1)
    labels = regime_labels(obj, names, X, obj.surrogate.boundaries)
    candidates = []
    for lab in sorted(set(labels)):
        sel = np.flatnonzero(labels == lab)
        j = sel[np.argmin(rss[sel])]
        if rss[j] <= rss[best] + CANDIDATE_WINDOW * sigma2:
            candidates.append(polish_surrogate(obj, X[j], sur_idx, {})[0])
    if not local or len(candidates) == 1:
        return candidates[0] if len(candidates) == 1 else polish_surrogate(obj, X[best], sur_idx, {})[0]
    curves = obj.direct_curves(candidates)
    direct = [obj.project(c[None, :])[2][0] for c in curves]
    return candidates[int(np.argmin(direct))]


def local_stage(obj: Objective, x0: np.ndarray, max_simulations: int):
    """Least squares with direct simulations; returns (x, converged within the budget).

    The Jacobian is by forward differences of ``FD_STEP`` (in the fit coordinates: 0.01 decade for a
    timescale) whose simulations run side by side in the worker processes."""
    from scipy.optimize import least_squares

    best = {"x": np.array(x0, float), "rss": math.inf}

    def fun(z):
        r = obj.residual(obj.direct_curves_within([z], max_simulations)[0])
        rss = float(r @ r)
        if rss < best["rss"]:
            best.update(x=np.array(z, float), rss=rss)
        return r

    def jac(z):
        pts = fd_points(obj, z)
        curves = obj.direct_curves_within([z] + pts, max_simulations)
        r0 = obj.residual(curves[0])
        return np.column_stack([(obj.residual(c) - r0) / (p[i] - z[i]) for i, (c, p) in enumerate(zip(curves[1:], pts))])

    z0 = np.clip(x0, obj.lo + 1e-9, obj.hi - 1e-9)
    try:
        sol = least_squares(fun, z0, jac=jac, bounds=(obj.lo, obj.hi), xtol=2e-3, ftol=1e-6, gtol=1e-10)
        return sol.x, sol.status > 0
    except BudgetExhausted:
        return best["x"], False



ANCHORED_XTOL = 2e-3  # the anchored stage stops when its next step is shorter (fit coordinates: decades)
ANCHORED_ITERATIONS = 20
#: ... or when the anchored surrogate promises less than this many σ² of RSS (a change of ΔRSS/σ² by 0.01 moves
#: no interval end that the χ² threshold 3.84 sets)
ANCHORED_GAIN = 0.01


def anchored_stage(obj: Objective, x0: np.ndarray, max_simulations: int, axes: list[int]):
    """The local stage on the anchored surrogate; returns (x, converged within the budget).

    Each iteration anchors the surrogate at the current point x in value and slope (:meth:`Objective.anchor`)
    and takes the step s to the anchored surrogate's least-squares minimum; x + s and x + g s are simulated side
    by side and the better of them is kept if the direct RSS decreases, else the step is quartered.  g starts
    at 2 and doubles each time the longer step wins: along a valley that the surrogate sees too steeply curved
    the anchored steps are short, and the reach grows geometrically instead of needing one iteration per
    short step.  The slopes are forward differences at the start and
    secant (Broyden) updates from each simulated step after it, so an iteration costs one round of simulations;
    the stage ends only where the anchored step is shorter than :data:`ANCHORED_XTOL`, or promises less than
    :data:`ANCHORED_GAIN` σ², with forward-difference slopes at that point.  At such a fixed point the direct RSS gradient vanishes (the anchored surrogate has the
    direct slopes), so the result is the direct least-squares estimate; the surrogate supplies the curvature a
    Gauss–Newton step on differences would take iterations to learn (space mapping: Bandler et al., IEEE Trans.
    MTT 52, 337, 2004; Broyden, Math. Comp. 19, 577, 1965).  Every free parameter must be a surrogate axis; the
    first-order correction reaches one node spacing, which bounds a step."""

    def direct_rss(m):
        r = obj.residual(m)
        return float(r @ r)

    def differences(x, m):
        pts = fd_points(obj, x)
        curves = obj.direct_curves_within(pts, max_simulations)
        return np.array([(c - m) / (p[i] - x[i]) for i, (c, p) in enumerate(zip(curves, pts))])

    x = np.clip(np.asarray(x0, float), obj.lo, obj.hi)
    try:
        m = obj.direct_curves_within([x] + fd_points(obj, x), max_simulations)[0]
        rss_x, J, exact = direct_rss(m), differences(x, m), True
        shrink, reach = 1.0, 2.0
        for _ in range(ANCHORED_ITERATIONS):
            obj.anchor(x, m, axes, jacobian=None if exact else J)
            proposal, rss_predicted = polish_surrogate(obj, x, axes, {})
            step = shrink * np.clip(proposal - x, -obj._span, obj._span)
            sigma2 = rss_x / max(obj.t.size - len(x) - 2, 1)
            if np.max(np.abs(step)) < ANCHORED_XTOL or rss_x - rss_predicted < ANCHORED_GAIN * sigma2:
                if exact:
                    return x, True
                J, exact, shrink = differences(x, m), True, 1.0  # confirm with forward differences at x
                continue
            cands = [np.clip(x + f * step, obj.lo, obj.hi) for f in (1.0, reach)]
            curves = obj.direct_curves_within(cands, max_simulations)
            for c, mc in zip(cands, curves):  # Broyden: J ← J + (Δm − J s) sᵀ / sᵀs for each simulated step
                d = c - x
                if d @ d > 0:
                    J = J + np.outer(d, (mc - m) - d @ J) / (d @ d)
            rss = [direct_rss(mc) for mc in curves]
            k = int(np.argmin(rss))
            if rss[k] < rss_x:
                x, m, rss_x, exact, shrink = cands[k], curves[k], rss[k], False, 1.0
                reach = 2 * reach if k == 1 else 2.0
            else:
                shrink, reach = shrink / 4, 2.0
        return x, False
    except BudgetExhausted:
        return x, False


def relaxation_start(obj: Objective, names: list[str], x: np.ndarray, ramp: float, hold: float,
                     lumped_beta: float | None = None) -> np.ndarray:
    """A start for a relaxation model's own parameters (issue 36 item 4), screened by one direct simulation each.

    The global stage's surrogate is of one exponential branch, so it cannot place a power law's exponent or a second
    branch, and the τ_pe it finds is biased by the wrong relaxation.  A power law with its crossover τ_ve far beyond
    the run hardly relaxes (φ ≈ 1 − β t/τ_ve), so β has no gradient there and the local stage stays put.  The screen
    is the product of: τ_ve at the global stage's value and at a third to a hundredth of the ramp in half decades
    (``ramp``, ``hold`` in units of a/V), with β at the lumped power law's exponent (``lumped_beta``, else 0.3) — for a power law; a second
    branch's time at a tenth of the ramp, the ramp, ten ramps and half the hold — for two branches; and τ_pe at the
    global value, ten times and a tenth of it.  The candidates are simulated side by side; the one of least RSS
    (scale and offset projected) starts the local stage.  Without a relaxation model's parameter free, ``x`` is
    returned unchanged."""
    from itertools import product

    from ..surrogate import to_coordinate

    options: dict[str, list[float]] = {}
    if "power_law_exponent" in names:
        options["power_law_exponent"] = [float(np.clip(lumped_beta if lumped_beta is not None else 0.3, 0.05, 0.9))]
        if "tau_ve" in names:
            options["tau_ve"] = [None, ramp / 3, ramp / 10, ramp / 30, ramp / 100]  # None: the global stage's
    if "tau_ve_2" in names:
        options["tau_ve_2"] = [ramp / 10, ramp, 10 * ramp, hold / 2]
    if not options:
        return np.array(x, float)
    if "tau_pe" in names:
        options["tau_pe"] = [None, 10.0, 0.1]  # factors of the global value
    cands = []
    for combo in product(*options.values()):
        c = np.array(x, float)
        for name, value in zip(options, combo):
            i = names.index(name)
            if value is None:
                continue
            if name == "tau_pe":
                c[i] = x[i] + np.log10(value)  # a factor of the global stage's τ_pe (log coordinate)
            else:
                c[i] = float(to_coordinate(name, value))
        cands.append(np.clip(c, obj.lo, obj.hi))
    curves = obj.direct_curves(cands)
    _, _, rss = obj.project(np.array(curves))
    return cands[int(np.argmin(rss))]
