"""The master-curve fit labs use for an AFM indentation held at constant depth (Hu et al. 2010; Lai & Hu 2017):
F(t) = F(∞) + (F(0) − F(∞)) g(D t / a_c²) with F(0) the incompressible Sneddon/Hertz force of G and F(∞) =
F(0)/(2(1 − ν)) (:mod:`ngcyto.master_curves`), fitted for G, ν and D by least squares, with Wald intervals.

It is the linear, purely poroelastic reading of a recording — no viscoelastic relaxation, no finite strain — and
is what ngcyto reports beside its own model so that a user sees both answers (docs/user-guide.md "Indentation").
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..master_curves import RELAXATION, master_curve

#: the drained Poisson ratio's range (an isotropic skeleton: −1 < ν < ½)
NU_RANGE = (-0.99, 0.4999)


@dataclass
class MasterCurveFit:
    """G, ν, D (the units of the inputs: force / length², 1, length² / time) with 95 % Wald intervals."""

    indenter: str
    G: float
    nu: float
    D: float
    intervals: dict = field(default_factory=dict)
    rss: float = math.nan
    n: int = 0
    #: with ``viscoelastic=True``: the Prony factor 1 − θ (1 − e^(−t/τ)) the curve is multiplied by (θ in [0, 1),
    #: τ in the time unit of the inputs); None otherwise
    theta: float | None = None
    tau: float | None = None

    def summary(self) -> str:
        def iv(name, v):
            lo, hi = self.intervals.get(name, (math.nan, math.nan))
            return f"{name} = {v:.5g} [{lo:.4g}, {hi:.4g}]"

        names = ("G", "nu", "D") + (("theta", "tau") if self.theta is not None else ())
        return f"master curve ({self.indenter}): " + ", ".join(iv(k, getattr(self, k)) for k in names)


def fit_master_curve(time, force, *, indenter: str, radius: float, depth: float,
                     viscoelastic: bool = False) -> MasterCurveFit:
    """Fit the master curve of ``indenter`` ("flat" or "sphere", of ``radius``) held at ``depth`` to the force
    ``force`` at ``time`` (from the step: the hold of a recording with t = 0 at the step, or at mid-ramp of a fast
    ramp).  Units: any consistent set (SI, or ngcyto's c, a, a/V with the total force in c a²).

    viscoelastic : multiply the curve by a one-term Prony series 1 − θ (1 − e^(−t/τ)) (the poroviscoelastic reading
        labs use when the skeleton relaxes too), θ and τ fitted beside G, ν and D (best of three starts of τ)."""
    from scipy.optimize import least_squares
    from scipy.stats import t as student

    if indenter not in RELAXATION:
        raise ValueError(f"indenter={indenter!r}: allowed values {tuple(RELAXATION)}")
    t, f = np.asarray(time, float), np.asarray(force, float)
    if t.shape != f.shape or t.size < 5 or not (np.all(np.isfinite(t)) and np.all(np.isfinite(f))):
        raise ValueError(f"fit_master_curve: need at least 5 finite (time, force) samples of equal length, got "
                         f"{t.size} and {f.size}")
    if not (np.all(t > 0) and np.all(np.diff(t) > 0)):
        raise ValueError("fit_master_curve: the times must be positive (after the step) and increasing: a recording "
                         "without a hold has nothing to fit")
    if not (radius > 0 and depth > 0):
        raise ValueError(f"fit_master_curve: need radius > 0 and depth > 0, got {radius!r}, {depth!r}")
    a_c2 = radius ** 2 if indenter == "flat" else radius * depth
    scale = float(np.max(np.abs(f)))
    g0 = scale / (master_curve(indenter, [0.0], G=1.0, nu=0.0, D=1.0, radius=radius, depth=depth)[0] * 2)
    d0 = a_c2 / float(np.median(t))

    def model(x):
        poro = master_curve(indenter, t, G=math.exp(x[0]), nu=x[1], D=math.exp(x[2]), radius=radius, depth=depth)
        return poro * (1 - x[3] * (1 - np.exp(-t / math.exp(x[4])))) if viscoelastic else poro

    lo, hi = [-np.inf, NU_RANGE[0], -np.inf], [np.inf, NU_RANGE[1], np.inf]
    starts = [[math.log(g0), 0.25, math.log(d0)]]
    if viscoelastic:
        lo, hi = lo + [0.0, -np.inf], hi + [0.99, np.inf]
        starts = [starts[0] + [0.3, math.log(f * float(np.median(t)))] for f in (0.1, 1.0, 10.0)]
    fits = [least_squares(lambda x: (model(x) - f) / scale, x0, bounds=(lo, hi), x_scale="jac") for x0 in starts]
    fit = min(fits, key=lambda fit_: fit_.cost)
    x = fit.x
    r = (model(x) - f)
    rss = float(r @ r)
    n, p = t.size, len(x)
    J = fit.jac * scale
    out = MasterCurveFit(indenter, math.exp(x[0]), float(x[1]), math.exp(x[2]), rss=rss, n=n,
                         theta=float(x[3]) if viscoelastic else None, tau=math.exp(x[4]) if viscoelastic else None)
    try:
        cov = np.linalg.inv(J.T @ J) * rss / max(n - p, 1)
        q = student.ppf(0.975, max(n - p, 1))
        se = np.sqrt(np.clip(np.diag(cov), 0, np.inf))
        out.intervals = {"G": (math.exp(x[0] - q * se[0]), math.exp(x[0] + q * se[0])),
                         "nu": (x[1] - q * se[1], x[1] + q * se[1]),
                         "D": (math.exp(x[2] - q * se[2]), math.exp(x[2] + q * se[2]))}
        if viscoelastic:
            out.intervals.update(theta=(x[3] - q * se[3], x[3] + q * se[3]),
                                 tau=(math.exp(x[4] - q * se[4]), math.exp(x[4] + q * se[4])))
    except np.linalg.LinAlgError:  # a curve that does not determine them all (e.g. a hold far too short)
        out.intervals = {k: (-math.inf, math.inf) for k in ("G", "nu", "D") + (("theta", "tau") if viscoelastic
                                                                                else ())}
    return out
