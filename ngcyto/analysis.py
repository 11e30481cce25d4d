"""Regime signatures and labels I–VII from a bead-pull force history (paper Section 5.1.2).

:func:`signature` turns a :class:`~ngcyto.result.Result` into a few numbers that describe
the force curve the way Section 5.1.2 does; :func:`regime_label` maps them to a regime.

Metrics (all dimensionless):

* ``loading_linearity`` — R² of a straight-line fit of F against Δx over the last 90 % of loading.
* ``stiffness_fraction`` — E_A Δx / F_load: ≈ 1 for a force rising linearly from zero, ≈ 0 for a
  force that jumps and then plateaus (viscous).
* ``fraction_relaxed`` — 1 − F_end / F_load over the hold; ``skeleton_relaxed`` and
  ``pore_relaxed`` the same for F_sk and F_pore.
* ``relaxation_time`` — time after loading for F to lose (1 − 1/e) of its total drop (NaN if it
  relaxes by less than 2 %).
* ``pore_force_fraction`` — F_pore / F at the end of loading.
* ``pore_pressure_ratio`` — mean |p_pore| / mean |p| on the bead at the end of loading: ≈ 1 when the
  fluid cannot move (p_fl ≈ 0), ≈ 0 in the compressible regimes (p and p_fl balance).
* ``fluid_pressure_ratio`` — mean |p_fl| / mean |p| on the bead at the end of loading.

Labels (hold ≳ 0.5, the default 1.0; the thresholds sit in the wide gaps between the seven
baseline scenes, see ``studies/baseline_regimes.py``):

1. ``stiffness_fraction < 0.5`` and ``fraction_relaxed > 0.8`` → I (viscous; measured 0.13–0.21 against ≥ 0.87 elsewhere);
2. ``pore_pressure_ratio < 0.25`` (p_pore ≈ 0) → VII if ``skeleton_relaxed > 0.25`` else VI;
3. ``fluid_pressure_ratio < 0.15`` (no pore flow) → II if ``fraction_relaxed > 0.05`` else III;
4. otherwise (pore flow matters) → V if ``skeleton_relaxed > 0.2`` else IV.

Measured on the baselines (h_bead = 0.1, hold 0.5): fluid_pressure_ratio 0.08 (II, III) against
0.30 (IV, V) — not 0, because Taylor–Hood enforces J = 1 only weakly and p_fl = 0.10 (J − 1)
picks up the pointwise error; skeleton_relaxed 0.09 (IV) against 0.44 (V), 0.14 (VI) against
0.35 (VII); fraction_relaxed 0.004 (III) against 0.38 (II).
"""
from __future__ import annotations

import math

import numpy as np

REGIMES = ("I", "II", "III", "IV", "V", "VI", "VII")
REGIME_NAMES = {"I": "viscous", "II": "viscoelastic", "III": "elastic", "IV": "poroelastic",
                "V": "poroviscoelastic", "VI": "compressible elastic", "VII": "compressible viscoelastic"}


def _ratio(a: float, b: float) -> float:
    return float(a / b) if abs(b) > 1e-300 else math.nan


def signature(result) -> dict[str, float]:
    """Signature metrics of a bead-pull :class:`~ngcyto.result.Result` (see module docstring)."""
    n = result.loading_end
    t, x, F = result.time, result.bead_displacement, result.force
    Fsk, Fp = result.force_skeleton, result.force_pore
    if n < 2 or len(t) <= n + 1:
        raise ValueError("signature needs a loading phase with ≥ 2 steps and a hold phase")
    sel = slice(int(np.searchsorted(x[: n + 1], 0.1 * x[n] - 1e-12)), n + 1)
    coef = np.polyfit(x[sel], F[sel], 1)
    resid = F[sel] - np.polyval(coef, x[sel])
    ss = np.sum((F[sel] - F[sel].mean()) ** 2)
    linearity = 1 - np.sum(resid**2) / ss if ss > 0 else 1.0
    F_load, F_end = F[n], F[-1]
    relaxed = 1 - _ratio(F_end, F_load)
    drop = F_load - F_end
    if relaxed > 0.02:
        target = F_load - (1 - 1 / math.e) * drop
        hold_t, hold_F = t[n:] - t[n], F[n:]
        k = int(np.argmax(hold_F <= target))
        tau = float(np.interp(target, [hold_F[k], hold_F[k - 1]], [hold_t[k], hold_t[k - 1]])) if k > 0 else 0.0
    else:
        tau = math.nan
    if "skeleton_pressure_bead" not in result.series:
        raise ValueError("signature needs the bead pressures: simulate(..., diagnostics=True)")
    p = result.skeleton_pressure_bead[n]
    return dict(
        loading_linearity=float(linearity),
        stiffness_fraction=_ratio(result.apparent_modulus * x[n], F_load),
        fraction_relaxed=float(relaxed),
        skeleton_relaxed=1 - _ratio(Fsk[-1], Fsk[n]),
        pore_relaxed=1 - _ratio(Fp[-1], Fp[n]),
        relaxation_time=tau,
        pore_force_fraction=_ratio(Fp[n], F_load),
        pore_pressure_ratio=_ratio(result.pore_pressure_bead[n], p),
        fluid_pressure_ratio=_ratio(result.pore_fluid_pressure_bead[n], p),
        apparent_modulus=float(result.apparent_modulus),
    )


def regime_label(sig: dict[str, float]) -> str:
    """Regime I–VII from :func:`signature` metrics (rules in the module docstring)."""
    if sig["stiffness_fraction"] < 0.5 and sig["fraction_relaxed"] > 0.8:
        return "I"
    if sig["pore_pressure_ratio"] < 0.25:
        return "VII" if sig["skeleton_relaxed"] > 0.25 else "VI"
    if sig["fluid_pressure_ratio"] < 0.15:
        return "II" if sig["fraction_relaxed"] > 0.05 else "III"
    return "V" if sig["skeleton_relaxed"] > 0.2 else "IV"


def classify(result) -> tuple[str, dict[str, float]]:
    """(label, signature) of a bead-pull result."""
    sig = signature(result)
    return regime_label(sig), sig


# ---------------------------------------------------------------------------- regime diagrams (Section 5.1.3)
#: the baseline points of Fig. 5 (white circles of Fig. 4a)
BASELINE_POINTS = {"I": (1e-3, 5e3), "II": (1.0, 5e3), "III": (200.0, 5e3), "IV": (200.0, 1.0),
                   "V": (1.0, 1.0), "VI": (200.0, 1e-4), "VII": (1.0, 1e-4)}
GRADIENT_THRESHOLD = 1e-3  # Section 5.1.3


def log_gradients(ds, variable: str = "apparent_modulus", log_base: float = 10.0):
    """gE_ve = dE_A/dlog τ_ve and gE_pe = dE_A/dlog τ_pe (Eq. 46) on the sweep grid.

    Second-order differences on the (possibly non-uniform) log grid (``numpy.gradient``).  Eq. 46
    does not say which logarithm; ``log_base=10`` (the default, the axes of Figs. 4 and 6) gives
    gradients ln(10) ≈ 2.3× those of the natural log, which moves the 10⁻³ contours outwards.
    Returns a Dataset with ``gE_ve`` and ``gE_pe`` (whichever axes exist).
    """
    import xarray as xr

    E = ds[variable]
    out = {}
    for dim, name in (("tau_ve", "gE_ve"), ("tau_pe", "gE_pe")):
        if dim in E.dims and E.sizes[dim] >= 3:
            logx = np.log(np.asarray(ds[dim], float)) / math.log(log_base)
            axis = E.dims.index(dim)
            out[name] = (E.dims, np.gradient(E.values, logx, axis=axis))
    if not out:
        raise ValueError("log_gradients: the sweep needs a tau_ve or tau_pe axis with ≥ 3 values")
    res = xr.Dataset(out, coords=E.coords)
    res.attrs["log_base"] = log_base
    return res


def threshold_crossings(logx: np.ndarray, g: np.ndarray,
                        threshold: float = GRADIENT_THRESHOLD) -> tuple[float, float]:
    """log-positions where |g| first rises above and last falls below ``threshold`` along one row of
    :func:`log_gradients` (linear interpolation; NaN where the effect reaches the edge or never appears)."""
    above = np.abs(g) > threshold
    ok = np.isfinite(g)
    if not np.any(above & ok):
        return math.nan, math.nan
    idx = np.flatnonzero(above & ok)
    i, j = idx[0], idx[-1]
    a = np.abs(g)

    def interp(k0, k1):
        return float(np.interp(threshold, sorted([a[k0], a[k1]]),
                               [logx[k0], logx[k1]] if a[k0] <= a[k1] else [logx[k1], logx[k0]]))

    lo = interp(i - 1, i) if i > 0 else math.nan  # NaN: the effect reaches the edge of the sweep
    hi = interp(j, j + 1) if j < len(g) - 1 else math.nan
    return lo, hi


def simplified_boundaries(ds, threshold: float = GRADIENT_THRESHOLD, log_base: float = 10.0,
                          aggregate: str = "median") -> dict[str, float]:
    """The straight-line regime boundaries of Fig. 6 (white dashed lines) from the 10⁻³ contours.

    ``ve_low``/``ve_high``: the two vertical lines (τ_ve) between which gE_ve > threshold (median over
    the τ_pe rows); ``pe_low``/``pe_high``: the two horizontal lines (τ_pe) between which gE_pe >
    threshold (over the τ_ve columns right of ``ve_low``, where a skeleton exists).  ``aggregate``:
    ``"median"`` of the per-row/column crossings, or ``"envelope"`` (the widest extent).
    NaN where the contour does not close inside the sweep.
    """
    if aggregate not in ("median", "envelope"):
        raise ValueError(f"aggregate={aggregate!r}: allowed 'median' or 'envelope'")
    g = log_gradients(ds, log_base=log_base)
    lve = np.log10(np.asarray(ds["tau_ve"], float))
    lpe = np.log10(np.asarray(ds["tau_pe"], float))
    gve = g["gE_ve"].transpose("tau_ve", "tau_pe").values
    gpe = g["gE_pe"].transpose("tau_ve", "tau_pe").values

    def agg(vals, low):
        vals = np.asarray([v for v in vals if np.isfinite(v)])
        if vals.size == 0:
            return math.nan
        if aggregate == "median":
            return float(10 ** np.median(vals))
        return float(10 ** (vals.min() if low else vals.max()))

    ve = [threshold_crossings(lve, gve[:, k], threshold) for k in range(len(lpe))]
    ve_low, ve_high = agg([c[0] for c in ve], True), agg([c[1] for c in ve], False)
    cols = [i for i in range(len(lve)) if not np.isfinite(ve_low) or lve[i] >= math.log10(ve_low)]
    pe = [threshold_crossings(lpe, gpe[i, :], threshold) for i in cols]
    pe_low, pe_high = agg([c[0] for c in pe], True), agg([c[1] for c in pe], False)
    return dict(ve_low=ve_low, ve_high=ve_high, pe_low=pe_low, pe_high=pe_high, threshold=threshold,
                log_base=log_base, aggregate=aggregate)


def boundary_label(tau_ve: float, tau_pe: float, b: dict[str, float]) -> str:
    """Regime of a point from the straight-line boundaries (the paper's Fig. 4a reading)."""
    if np.isfinite(b["ve_low"]) and tau_ve < b["ve_low"]:
        return "I"
    visco = not np.isfinite(b["ve_high"]) or tau_ve <= b["ve_high"]
    if np.isfinite(b["pe_high"]) and tau_pe > b["pe_high"]:
        return "II" if visco else "III"
    if np.isfinite(b["pe_low"]) and tau_pe < b["pe_low"]:
        return "VII" if visco else "VI"
    return "V" if visco else "IV"


def relaxation_factor(tau, T):
    """(τ/T)(1 − e^(−T/τ)): the weight of Eq. 40 with Δt → T; 0 for τ ≪ T, 1 for τ ≫ T."""
    x = np.asarray(T, float) / np.asarray(tau, float)
    return np.where(x < 1e-8, 1.0 - 0.5 * x, -np.expm1(-x) / np.where(x == 0, 1, x))


def fit_exponential(tau, E) -> dict[str, float]:
    """Appendix 3 along one axis: E_A(τ) = E0 + E1 (τ/T)(1 − e^(−T/τ)), least squares in (E0, E1, log T).

    The paper gives no formula, only that the dependence is "exponential … similar to Eq. 40";
    this is Eq. 40's weight with the step Δt replaced by a fitted transition time T.  Returns
    E0, E1, T, the coefficient of determination r2 and the number of points.
    """
    from scipy.optimize import least_squares

    tau, E = np.asarray(tau, float), np.asarray(E, float)
    ok = np.isfinite(tau) & np.isfinite(E)
    tau, E = tau[ok], E[ok]
    if tau.size < 4:
        raise ValueError(f"fit_exponential: need ≥ 4 finite points, got {tau.size}")

    def model(p, t):
        return p[0] + p[1] * relaxation_factor(t, 10 ** p[2])

    best = None
    for lt in np.linspace(np.log10(tau.min()), np.log10(tau.max()), 7):
        r = least_squares(lambda p: model(p, tau) - E, [E.min(), E.max() - E.min(), lt])
        if best is None or r.cost < best.cost:
            best = r
    p = best.x
    ss = np.sum((E - E.mean()) ** 2)
    r2 = 1 - 2 * best.cost / ss if ss > 0 else 1.0
    return dict(E0=float(p[0]), E1=float(p[1]), T=float(10 ** p[2]), r2=float(r2), n=int(tau.size))


def global_model(tau_ve, tau_pe, p):
    """E_A = f(τ_ve; T_ve) [E_c + (E_i − E_c) f(τ_pe; T_pe)] with f = :func:`relaxation_factor`;
    p = (E_c, E_i, log10 T_ve, log10 T_pe).  Viscous (E → 0) for τ_ve ≪ T_ve, drained-compressible
    E_c for τ_pe ≪ T_pe, incompressible E_i for τ_pe ≫ T_pe (the structure of Fig. 4a)."""
    return relaxation_factor(tau_ve, 10 ** p[2]) * (p[0] + (p[1] - p[0]) * relaxation_factor(tau_pe, 10 ** p[3]))


def fit_global(ds) -> dict[str, float]:
    """Least-squares fit of :func:`global_model` to every finished point (Fig. 9d)."""
    from scipy.optimize import least_squares

    E = ds["apparent_modulus"].transpose("tau_ve", "tau_pe").values
    TV, TP = np.meshgrid(np.asarray(ds["tau_ve"], float), np.asarray(ds["tau_pe"], float), indexing="ij")
    ok = np.isfinite(E)
    e, tv, tp = E[ok], TV[ok], TP[ok]
    r = least_squares(lambda p: global_model(tv, tp, p) - e, [np.nanmin(E), np.nanmax(E), -1.0, 0.0])
    ss = np.sum((e - e.mean()) ** 2)
    return dict(E_c=float(r.x[0]), E_i=float(r.x[1]), T_ve=float(10 ** r.x[2]), T_pe=float(10 ** r.x[3]),
                r2=float(1 - 2 * r.cost / ss) if ss > 0 else 1.0, n=int(e.size),
                max_abs_error=float(np.max(np.abs(r.fun))))
