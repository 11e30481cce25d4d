"""Lumped linear-viscoelastic models that bead-pulling studies fit today, for a ramp-and-hold.

For a relaxation function G(u) (force per bead displacement) and a ramp x(s) = V s on [0, t_r]
followed by a hold, Boltzmann superposition gives F(t) = V ∫_{max(0, t − t_r)}^{t} G(u) du.

* ``sls`` — standard linear solid (Zener): G = k_∞ + k_1 e^(−u/τ).
* ``jeffreys`` — a Maxwell element in parallel with a dashpot: G = k_1 e^(−u/τ) + η δ(u); the
  dashpot adds η V during the ramp and nothing in the hold (a force drop at the end of the ramp).
* ``power-law`` — structural damping: G = K (u / 1 s)^(−β), 0 ≤ β < 1.

An indenter whose force is not linear in its depth δ (a sphere: F ∝ δ^(3/2), Hertz) follows the same superposition
on δ^p instead of δ (Ting, J. Appl. Mech. 33, 845, 1966, for a monotonic approach): ``loading_exponent`` p, with
F(t) = ∫ G(t − s) d(δ(s)^p); p = 1 is the bead's (and a flat punch's) closed forms above, p ≠ 1 is integrated
exactly on the piecewise-linear δ^p of a fine grid (the exponential kernels) or by the incomplete beta function
(the power law).

Each model also carries the unknown force offset b.  Moduli are ≥ 0; the amplitude parameters are
solved by bounded linear least squares for each value of the nonlinear one (τ or β), which is found
by a grid and a bounded scalar search, so a fit cannot land in a bad local minimum.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


def _windows(t: np.ndarray, t_ramp: float) -> tuple[np.ndarray, np.ndarray]:
    ub = np.clip(t, 0.0, None)
    ua = np.clip(t - t_ramp, 0.0, None)
    return ua, ub


#: points of the fine grid on the ramp where δ^p (p ≠ 1) is taken piecewise linear
RAMP_GRID = 400


def _load(t, speed, t_ramp, p):
    """δ(t)^p of the ramp-and-hold δ = V min(t, t_ramp) (0 before the ramp)."""
    return (speed * np.clip(t, 0.0, t_ramp)) ** p


def _exponential_convolution(t, speed, t_ramp, tau, p):
    """∫ e^(−(t − s)/τ) d(δ(s)^p) at the times t: exact for δ^p piecewise linear between the nodes of the samples
    joined with a fine ramp grid (the recursion of a Prony term's history)."""
    g = np.unique(np.concatenate([np.linspace(0.0, t_ramp, RAMP_GRID), np.clip(t, 0.0, None)]))
    L = _load(g, speed, t_ramp, p)
    out = np.zeros_like(g)
    for i in range(1, g.size):
        d = g[i] - g[i - 1]
        decay = math.exp(-d / tau)
        out[i] = decay * out[i - 1] + (L[i] - L[i - 1]) * (-math.expm1(-d / tau) * tau / d)
    return np.interp(np.clip(t, 0.0, None), g, out)


def sls_basis(t, speed, t_ramp, tau, p=1.0):
    if p != 1.0:
        return np.column_stack([_load(t, speed, t_ramp, p), _exponential_convolution(t, speed, t_ramp, tau, p)])
    ua, ub = _windows(t, t_ramp)
    return np.column_stack([speed * (ub - ua), speed * tau * (np.exp(-ua / tau) - np.exp(-ub / tau))])


def jeffreys_basis(t, speed, t_ramp, tau, p=1.0):
    ramp = ((t > 0) & (t <= t_ramp)).astype(float)
    if p != 1.0:  # the dashpot's force η d(δ^p)/dt during the ramp
        rate = p * speed ** p * np.clip(t, 1e-300, t_ramp) ** (p - 1.0)
        return np.column_stack([_exponential_convolution(t, speed, t_ramp, tau, p), rate * ramp])
    ua, ub = _windows(t, t_ramp)
    return np.column_stack([speed * tau * (np.exp(-ua / tau) - np.exp(-ub / tau)), speed * ramp])


def power_law_basis(t, speed, t_ramp, beta, p=1.0):
    if p != 1.0:
        # ∫_0^min(t, t_r) (t − s)^(−β) p V^p s^(p−1) ds = p V^p t^(p−β) B(p, 1−β) I_min(1, t_r/t)(p, 1−β)
        from scipy.special import beta as beta_function, betainc

        tt = np.clip(t, 1e-300, None)
        x = np.minimum(1.0, t_ramp / tt)
        out = p * speed ** p * tt ** (p - beta) * beta_function(p, 1.0 - beta) * betainc(p, 1.0 - beta, x)
        return np.where(t > 0, out, 0.0)[:, None]
    ua, ub = _windows(t, t_ramp)
    e = 1.0 - beta
    return (speed * (ub ** e - ua ** e) / e)[:, None]


MODELS = {
    "sls": dict(basis=sls_basis, amplitudes=("k_inf", "k_1"), nonlinear="tau", units=("N/m", "N/m", "s"),
                description="standard linear solid k_inf + k_1 exp(-u/tau)"),
    "jeffreys": dict(basis=jeffreys_basis, amplitudes=("k_1", "eta"), nonlinear="tau", units=("N/m", "N s/m", "s"),
                     description="Maxwell element (k_1, tau) in parallel with a dashpot eta"),
    "power-law": dict(basis=power_law_basis, amplitudes=("K",), nonlinear="beta", units=("N/m s^beta", ""),
                      description="power-law relaxation K (u/1 s)^(-beta)"),
}


@dataclass
class LumpedFit:
    """A fitted lumped model: parameters (SI), residual sum of squares and information criteria."""

    model: str
    parameters: dict[str, float]
    rss: float
    n: int
    k: int  # fitted parameters including the offset
    prediction: np.ndarray = field(repr=False)

    @property
    def aic(self) -> float:
        return information_criteria(self.rss, self.n, self.k)["aic"]

    @property
    def bic(self) -> float:
        return information_criteria(self.rss, self.n, self.k)["bic"]

    def to_dict(self) -> dict:
        return dict(model=self.model, description=MODELS[self.model]["description"], parameters=self.parameters,
                    rss=self.rss, n=self.n, k=self.k, aic=self.aic, bic=self.bic)


def information_criteria(rss: float, n: int, k: int) -> dict[str, float]:
    """AIC and BIC of a least-squares fit with Gaussian noise of unknown variance (k counts σ out):
    AIC = n ln(RSS/n) + 2k, BIC = n ln(RSS/n) + k ln n."""
    ll = n * math.log(max(rss, 1e-300) / n)
    return dict(aic=ll + 2 * k, bic=ll + k * math.log(n))


def _amplitudes(basis: np.ndarray, y: np.ndarray, offset: bool) -> tuple[np.ndarray, float]:
    from scipy.optimize import lsq_linear

    A = np.column_stack([basis, np.ones(len(y))]) if offset else basis
    lo = np.r_[np.zeros(basis.shape[1]), [-np.inf] if offset else []]
    scale = np.maximum(np.abs(A).max(axis=0), 1e-300)
    sol = lsq_linear(A / scale, y, bounds=(lo, np.full(A.shape[1], np.inf)))
    x = sol.x / scale
    r = y - A @ x
    return x, float(r @ r)


def fit_lumped(model: str, t: np.ndarray, force: np.ndarray, speed: float, t_ramp: float,
               offset: bool = True, loading_exponent: float = 1.0) -> LumpedFit:
    """Fit ``model`` (a key of :data:`MODELS`) to ``force`` at ``t`` (s from the ramp start, SI units); the force
    superposes the relaxation function on δ^``loading_exponent`` (module docstring: 1.5 for a sphere)."""
    from scipy.optimize import minimize_scalar

    if model not in MODELS:
        raise ValueError(f"model={model!r}: allowed {tuple(MODELS)}")
    spec = MODELS[model]
    p = float(loading_exponent)
    if not (math.isfinite(p) and p >= 1.0):
        raise ValueError(f"loading_exponent={loading_exponent!r}: allowed range [1, inf) (1: force linear in depth)")
    t = np.asarray(t, float)
    y = np.asarray(force, float)
    T = float(t[-1] - max(t[0], 0.0))
    if spec["nonlinear"] == "tau":
        lo, hi = math.log(1e-3 * t_ramp), math.log(100.0 * T)
        to_value = math.exp
    else:
        lo, hi = 0.0, 0.99
        to_value = float

    def rss(s):
        return _amplitudes(spec["basis"](t, speed, t_ramp, to_value(s), p), y, offset)[1]

    grid = np.linspace(lo, hi, 61)
    vals = [rss(s) for s in grid]
    i = int(np.argmin(vals))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    best = minimize_scalar(rss, bounds=(a, b), method="bounded", options=dict(xatol=1e-6))
    s = best.x if best.fun <= vals[i] else grid[i]
    basis = spec["basis"](t, speed, t_ramp, to_value(s), p)
    x, r = _amplitudes(basis, y, offset)
    params = dict(zip(spec["amplitudes"], map(float, x[: basis.shape[1]])))
    params[spec["nonlinear"]] = float(to_value(s))
    params["offset"] = float(x[-1]) if offset else 0.0
    pred = basis @ x[: basis.shape[1]] + params["offset"]
    k = basis.shape[1] + 1 + int(offset)
    return LumpedFit(model=model, parameters=params, rss=r, n=y.size, k=k, prediction=pred)
