"""Stage 3 and 4 of a fit: profile-likelihood and Wald intervals, the regime's probability, E_A at the fit."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..surrogate import from_coordinate, to_coordinate
from .objective import BudgetExhausted, Objective, fd_points, points_on_grid, regime_labels, surrogate_rss
from .stages import polish_surrogate

PROFILE_POINTS = 25
_STATUS = {(True, True): "identified", (False, True): "upper bound", (True, False): "lower bound",
           (False, False): "not identifiable"}
SCALE_SPAN = 1.0  # decades either side of Ŝ explored by the scale profile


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


def profiles(obj, names, sur_idx, x_hat, S_hat, rss_hat, sigma2, q, scale_free):
    """Profile-likelihood intervals of every surrogate-axis parameter (and of the scale), and the best
    full parameter vector any profile met (a better fit than ``x_hat`` means the local stage stopped
    early).  ``sigma2`` maps each parameter (and ``"scale"``) to the σ² of its interval."""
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
        iv, delta = _profile_interval(at, grid, coarse, x_hat[i], rss_hat, sigma2[k], q)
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
        iv, delta = _profile_interval(at_scale, grid, np.array([at_scale(g) for g in grid]), s_hat, rss_hat,
                                      sigma2["scale"], q)
        conv = (lambda v: None if v is None else float(sign * 10 ** v * obj.y_unit))
        intervals["scale"] = dict(low=conv(iv["low"]), high=conv(iv["high"]), status=iv["status"],
                                  range=[conv(iv["range"][0]), conv(iv["range"][1])], method="profile likelihood")
        profiles["scale"] = dict(value=[conv(g) for g in grid], delta=delta.tolist())
    return intervals, profiles, best["x"], best["rss"]


#: an end checked by simulation moves at most this many times its distance from the estimate outwards per round
END_REACH = 2.0
#: rounds of end checks, and the |Δ_d − q| / q below which an end is accepted
END_ROUNDS, END_TOLERANCE = 4, 0.05


def check_ends(obj, names, sur_idx, x_hat, S_hat, rss_hat, sigma2, q, intervals, max_simulations):
    """Check every finite profile-interval end with direct simulations and rescale the profile there.

    An end is where the profile ΔRSS/σ² of the anchored surrogate reaches q, often half a decade or more from
    the estimate, beyond what the correction at the estimate describes (one white-noise draw: the surrogate's
    τ_pe end 3.28 where the direct profile is 2.47).  Each round simulates the profile's full parameter vector at
    every unsettled end (the other parameters re-optimized on the surrogate; for the scale, the scale held), side
    by side, giving the direct Δ_d.  The direct profile at the end is at most Δ_d (the other parameters are the
    surrogate's optimum, not the direct one), so only a Δ_d below q proves something — that the end lies further
    out — and only then does the end move (checks only widen an interval; Δ_d within :data:`END_TOLERANCE` of q
    or above it keeps the end).  In the first round the end moves to where the anchored surrogate's profile
    reaches q Δ_s / Δ_d — the surrogate's profile shape scaled to the direct level there, exact when its
    sensitivities are off by a factor, its commonest error; from the second round on by a secant through the
    last two direct points in ζ = √Δ (linear in the parameter for a quadratic profile; it follows a valley that
    the surrogate sees too steep) — outwards at most :data:`END_REACH` times the end's distance from the
    estimate.  At most :data:`END_ROUNDS` rounds; an end moved past the range becomes a bound.  Each interval
    records ``checked``:
    {side: {"delta_surrogate" (at the first end), "delta_direct" (at the last simulated end), "moved" (fit
    coordinates, decades), "rounds"}}.  Returns the best (x, direct RSS) met — a lower RSS than ``rss_hat``
    means the local stage stopped early — or (None, rss_hat); a round that would exceed ``max_simulations`` is
    not run.  Last, every interval is widened to the values its direct simulations prove inside it
    (:func:`widen_by_witnesses`)."""
    from scipy.optimize import brentq

    sign = float(np.sign(S_hat)) or 1.0

    def profile(k, v):
        """(x, surrogate RSS) of the profile of ``k`` held at ``v`` (for the scale: log10 |S|)."""
        if k == "scale":
            return _profile_point(obj, sur_idx, {}, x_hat, scale=sign * 10 ** v)
        i = names.index(k)
        return _profile_point(obj, [j for j in sur_idx if j != i], {i: v}, x_hat)

    ends = {}
    for k in _profiled(obj, names, sur_idx, intervals):
        for side in ("low", "high"):
            end = intervals[k].get(side)
            if end is None or (k == "scale" and end * sign <= 0):
                continue
            if k == "scale":
                v, centre, lo, hi = math.log10(abs(end / obj.y_unit)), math.log10(abs(S_hat)), -math.inf, math.inf
            else:
                i = names.index(k)
                v, centre, lo, hi = float(to_coordinate(k, end)), float(x_hat[i]), obj.lo[i], obj.hi[i]
            x_e, r_e = profile(k, v)
            ends[(k, side)] = dict(v=v, v0=v, x=x_e, centre=centre, lo=lo, hi=hi, out=-1.0 if side == "low" else 1.0,
                                   delta=(r_e - rss_hat) / sigma2[k], delta_surrogate=(r_e - rss_hat) / sigma2[k],
                                   seen=[])
    best = (None, rss_hat)
    active = list(ends)
    for rounds in range(1, END_ROUNDS + 1):
        if not active:
            break
        try:
            curves = obj.direct_curves_within([ends[e]["x"] for e in active], max_simulations)
        except BudgetExhausted:
            break
        still = []
        for (k, side), m in zip(active, curves):
            e = ends[(k, side)]
            free_rss = float(obj.project(m[None, :])[2][0])
            if free_rss < best[1]:
                best = (np.array(e["x"], float), free_rss)
            s2 = sigma2[k]
            rss_d = free_rss if k != "scale" else float(obj.project(m[None, :], sign * 10 ** e["v"])[2][0])
            delta_d = (rss_d - rss_hat) / s2
            e["delta_direct"], e["rounds"] = delta_d, rounds
            e["seen"].append((e["v"], delta_d))
            if delta_d >= (1 - END_TOLERANCE) * q or delta_d <= 0:
                # only a direct Δ below q proves something: the direct profile at v is at most Δ_d (the other
                # parameters are the surrogate's optimum, not the direct one), so the end lies further out; a Δ_d
                # above q may be that suboptimality alone, and the end is kept
                continue
            reach = END_REACH * abs(e["v"] - e["centre"])
            v_new = None
            if len(e["seen"]) >= 2:
                (v0, d0), (v1, d1) = e["seen"][-2], e["seen"][-1]
                z0, z1 = math.sqrt(max(d0, 0.0)), math.sqrt(max(d1, 0.0))
                if (z1 - z0) * (v1 - v0) * e["out"] > 0:
                    v_new = v1 + (math.sqrt(q) - z1) * (v1 - v0) / (z1 - z0)
            if v_new is None and e["delta"] > 0:
                # Δ_d < q: the surrogate level that corresponds to q lies above Δ_s, so the end lies further out
                level = q * e["delta"] / delta_d
                f = (lambda u, k=k, level=level, s2=s2: (profile(k, u)[1] - rss_hat) / s2 - level)
                far = float(np.clip(e["v"] + e["out"] * reach, e["lo"], e["hi"]))
                try:
                    v_new = brentq(f, e["v"], far, xtol=1e-4) if f(far) > 0 else far
                except ValueError:
                    v_new = None
            if v_new is None or (v_new - e["v"]) * e["out"] <= 0:
                continue
            v_new = float(np.clip(v_new, e["centre"] - reach, e["centre"] + reach))
            v_new = float(np.clip(v_new, e["lo"], e["hi"]))
            if v_new == e["v"]:
                continue
            x_new, r_new = profile(k, v_new)
            e.update(v=v_new, x=x_new, delta=(r_new - rss_hat) / s2)
            if e["lo"] < v_new < e["hi"]:
                still.append((k, side))
        active = still
    for (k, side), e in ends.items():
        iv = intervals[k]
        if k == "scale":
            iv[side] = float(sign * 10 ** e["v"] * obj.y_unit)
        else:
            iv[side] = float(from_coordinate(k, e["v"])) if e["lo"] < e["v"] < e["hi"] else None
            iv["status"] = _STATUS[(iv["low"] is not None, iv["high"] is not None)]
        if "delta_direct" in e:
            iv.setdefault("checked", {})[side] = dict(delta_surrogate=float(e["delta_surrogate"]),
                                                      delta_direct=float(e["delta_direct"]),
                                                      moved=float(e["v"] - e["v0"]), rounds=e["rounds"])
    widen_by_witnesses(obj, names, sur_idx, intervals, rss_hat, sigma2, q)
    return best


def _profiled(obj, names, sur_idx, intervals) -> list[str]:
    """The parameters with profile intervals: the surrogate-axis timescales, and the scale when it is free."""
    return [names[i] for i in sur_idx] + (["scale"] if "scale" in intervals and obj.fixed_scale is None else [])


def widen_by_witnesses(obj, names, sur_idx, intervals, rss_hat, sigma2, q) -> None:
    """Widen each profile interval to every value that a direct simulation of the fit proves to lie inside it.

    Every direct curve m_j the fit has simulated (at x_j: the local stage's points and slopes, the end checks)
    is a witness.  For a timescale: its direct profile at x_j's value is at most the RSS of m_j with the scale
    and offset projected, so x_j's value lies in the confidence set {Δ ≤ q} if that RSS is within q σ² of
    ``rss_hat``.  For the scale: the RSS of m_j is quadratic in the scale S, RSS_j + a_j (S − S_j)², so every S
    with RSS_j + a_j (S − S_j)² ≤ RSŜ + q σ² lies in the scale's confidence set.  The interval becomes the hull
    of itself and its witnesses.  Like the end checks, this can only widen an interval, and only with a proof;
    it costs no simulation.  It matters along a likelihood valley, where the profile on the anchored surrogate
    misses a direct optimum that the fit has already simulated: the scale's profile re-optimizes every
    timescale on the surrogate, and on one white-noise draw (docs/performance.md, "Interval coverage under
    correlated noise") its interval ended at c = 99.6 Pa while a simulated point of the valley proves c up to
    102.0 Pa (the truth: 100 Pa).  Each widened interval records ``widened``: {side: {"witnesses" (simulations
    inside the level), "moved" (fit coordinates, decades)}}."""
    X, M = obj.simulated()
    if not len(X):
        return
    S, _, rss = obj.project(M)
    for k in _profiled(obj, names, sur_idx, intervals):
        iv, limit = intervals[k], rss_hat + q * sigma2[k]
        inside = rss <= limit
        if not inside.any():
            continue
        if k == "scale":
            curvature = obj.project(M[inside], S[inside] + 1.0)[2] - rss[inside]
            half = np.sqrt(np.maximum(limit - rss[inside], 0.0) / np.maximum(curvature, 1e-300))
            values = {"low": float(np.min(S[inside] - half)) * obj.y_unit,
                      "high": float(np.max(S[inside] + half)) * obj.y_unit}
            coordinate = (lambda v: math.log10(abs(v / obj.y_unit)))
        else:
            i = names.index(k)
            vals = from_coordinate(k, X[inside, i])
            values = {"low": float(np.min(vals)), "high": float(np.max(vals))}
            coordinate = (lambda v, k=k: float(to_coordinate(k, v)))
        for side, further in (("low", min), ("high", max)):
            end = iv.get(side)
            if end is None or further(end, values[side]) == end or (k == "scale" and values[side] <= 0):
                continue
            iv.setdefault("widened", {})[side] = dict(witnesses=int(inside.sum()),
                                                      moved=coordinate(values[side]) - coordinate(end))
            iv[side] = values[side]


def _profile_point(obj, idx: list[int], fixed: dict[int, float], x_hat: np.ndarray, scale=None):
    """(x, RSS) of the profile with ``fixed`` held: the best of a 7-point-per-axis grid over ``idx`` and the
    estimate itself, polished by least squares on the corrected surrogate."""
    x = np.array(x_hat, float)
    for i, v in fixed.items():
        x[i] = v
    if idx:
        X = np.vstack([x[None, :], points_on_grid(x, idx, obj.lo[idx], obj.hi[idx], 7)])
        x = X[int(np.argmin(surrogate_rss(obj, X, scale)))]
    return polish_surrogate(obj, x, idx, fixed, scale)


def _warm_profile(obj, grid, i, others, x_hat) -> np.ndarray:
    """Profile by continuation from the optimum outwards (catches what a coarse grid start misses)."""
    out = np.full(grid.size, np.inf)
    xs = [None] * grid.size
    i_hat = int(np.argmin(np.abs(grid - x_hat[i])))
    for order in (range(i_hat, grid.size), range(i_hat, -1, -1)):
        x = x_hat.copy()
        for j in order:
            x, r = polish_surrogate(obj, x, others, {i: grid[j]})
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


def wald(obj, x_hat, m_hat, S_hat, names, wanted, sigma2, confidence) -> dict[str, dict[str, Any]]:
    """Wald intervals from the Jacobian of the residual in (θ, S, b, and the drift d if fitted) (θ by forward differences of
    0.01 in the fit coordinates, with direct simulations); ``sigma2`` is one σ² or a map parameter → σ²."""
    from scipy.stats import norm

    anchored = obj.anchored_jacobian(x_hat)
    if anchored is not None:
        J = S_hat * anchored.T  # the anchor's forward differences at x̂ (simulated already)
    else:
        pts = fd_points(obj, x_hat)
        J = np.column_stack([S_hat * (c - m_hat) / (p[i] - x_hat[i])
                             for i, (c, p) in enumerate(zip(obj.direct_curves(pts), pts))]) if pts \
            else np.empty((obj.t.size, 0))
    cols = [J]
    full_names = list(names)
    if obj.fixed_scale is None:
        cols.append(m_hat[:, None])
        full_names.append("scale")
    cols.append(np.ones((obj.t.size, 1)))
    if obj.drift:
        cols.append(obj.t[:, None])
    A = np.hstack(cols)
    var = _wald_variances(A) * np.array([sigma2.get(k, max(sigma2.values())) if isinstance(sigma2, dict) else sigma2
                                         for k in full_names + [None] * (A.shape[1] - len(full_names))])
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


def regime_probability(obj, x_hat, names, sigma2, boundaries, scene, intervals):
    """P(label) ∝ ∫ exp(−ΔRSS/2σ²) d log τ over each region (other parameters at their estimates).

    The integration box spans each identified τ's interval widened threefold about the estimate
    (beyond it the weight is < e^(−8)), the whole surrogate range for a τ that is only bounded."""
    from ..analysis import boundary_label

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
    X = points_on_grid(x_hat, idx, lo, hi, n)
    rss = surrogate_rss(obj, X)
    logw = -(rss - rss.min()) / (2 * sigma2)
    w = np.exp(logw - logw.max())
    w /= w.sum()
    probs: dict[str, float] = {}
    for lab, wi in zip(regime_labels(obj, names, X, boundaries), w):
        probs[lab] = probs.get(lab, 0.0) + float(wi)
    grid = dict(names=[names[i] for i in idx], axes=[np.linspace(a, b, n).tolist() for a, b in zip(lo, hi)],
                delta=((rss - rss.min()) / sigma2).reshape([n] * len(idx)).tolist())
    s = obj.surrogate
    if "tau_ve" in s.axes and "tau_pe" in s.axes and s.apparent_modulus.ndim == 2:
        grid["map"] = dict(tau_ve=s.axes["tau_ve"].tolist(), tau_pe=s.axes["tau_pe"].tolist(),
                           apparent_modulus=s.apparent_modulus.tolist(),
                           order=[k for k in s.axes if k in ("tau_ve", "tau_pe")])
    return {k: v for k, v in sorted(probs.items())}, grid


def fitted_apparent_modulus(obj: Objective, x_hat: np.ndarray) -> float:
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

