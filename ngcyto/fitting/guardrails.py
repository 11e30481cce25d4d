"""Checks a real recording needs before and after a fit (issue 19 item 6): the sign of the force, where the ramp
starts, whether the residuals look like noise.  Each returns the (possibly corrected) input and the warnings the
report prints; nothing is silently changed."""
from __future__ import annotations

import dataclasses

import numpy as np

from ..recording import Recording

#: lag-1 autocorrelation of the residuals above which the fit's independent-noise intervals are too narrow
RESIDUAL_CORRELATION_WARNING = 0.5


def _baseline(rec: Recording) -> tuple[float, float]:
    """Median and robust spread (1.4826 × MAD) of the force before the ramp, or of the first 5 % if there is
    no sample before it."""
    before = rec.force[rec.time < rec.ramp_start]
    if before.size < 5:
        before = rec.force[: max(5, rec.force.size // 20)]
    med = float(np.median(before))
    return med, 1.4826 * float(np.median(np.abs(before - med)))


def oriented(rec: Recording) -> tuple[Recording, list[str]]:
    """The recording with the force positive while the bead pulls: a curve that is negative over the loading and
    the hold (the instrument's sign convention: force on the trap rather than on the bead) is flipped, and the
    report says so."""
    base, _ = _baseline(rec)
    after = rec.force[rec.time >= rec.ramp_start] - base
    if after.size and float(np.mean(after)) < 0:
        return (dataclasses.replace(rec, force=-rec.force),
                ["the force is negative during the pull (a sign convention of the instrument: the force on the "
                 "trap, not on the bead): the curve was fitted with its sign flipped"])
    return rec, []


def ramp_start_warnings(rec: Recording) -> list[str]:
    """Compare the given ramp start with the onset seen in the force: the first time the force leaves the
    pre-ramp baseline by 6 spreads and stays out for 3 samples (the spread from the samples before the start as
    given, or from the first 5 %).  A disagreement larger than a fifth of the ramp's duration is reported."""
    if rec.displacement is not None:
        return []  # the ramp was measured from the displacement record
    base, spread = _baseline(rec)
    peak = float(np.max(np.abs(rec.force - base)))
    level = max(6 * spread, 0.02 * peak)
    out = np.abs(rec.force - base) > level
    run = np.convolve(out.astype(int), np.ones(3, int), mode="valid") == 3
    if not run.any():
        return []
    onset = float(rec.time[int(np.argmax(run))])
    # the force lags the start by less than one sample spacing when it rises at once (a stiff response)
    tolerance = 0.2 * rec.loading_duration + 2 * float(np.median(np.diff(rec.time)))
    if abs(onset - rec.ramp_start) > tolerance:
        return [f"the force starts to rise at t = {onset:.4g} s, but the ramp is taken to start at "
                f"t = {rec.ramp_start:.4g} s: check --ramp-start (or give a displacement column)"]
    return []


def lag1_autocorrelation(residuals: np.ndarray) -> float:
    """ρ̂ = Σ r_i r_{i+1} / Σ r_i² of the mean-free residuals (0 for fewer than 3 samples or constant ones)."""
    r = np.asarray(residuals, float) - float(np.mean(residuals))
    denom = float(np.dot(r, r))
    return float(np.dot(r[1:], r[:-1]) / denom) if denom > 0 and r.size > 2 else 0.0


def residual_warnings(residuals: np.ndarray) -> list[str]:
    """A fit whose residuals are correlated (lag-1 autocorrelation > 0.5) does not describe the curve within
    independent noise: either the model misses something or the noise is correlated; its intervals are too
    narrow."""
    return correlation_warnings(lag1_autocorrelation(residuals), np.size(residuals))


def correlation_warnings(rho: float, n: int) -> list[str]:
    """:func:`residual_warnings` from the lag-1 autocorrelation ``rho`` of ``n`` residuals."""
    if n >= 10 and rho > RESIDUAL_CORRELATION_WARNING:
        return [f"the residuals are correlated (lag-1 autocorrelation {rho:.2f}): the model misses part of the curve "
                "or the noise is correlated in time; the intervals assume independent noise and are too narrow"]
    return []


NOISE_MODELS = ("auto", "iid", "ar1")


def correlated_noise(residuals: np.ndarray, model: str = "auto", design: np.ndarray | None = None,
                     parameters: tuple[str, ...] | list[str] = ()) -> dict:
    """The noise model of the intervals from the residuals: ``{"method", "rho", "rho_noise", "inflation",
    "inflations"}``.

    Optical-trap force noise is correlated in time (the trap's corner frequency, drift), and so is the misfit of
    a model that misses part of the curve; intervals that assume independent samples are then too narrow.  The
    AR(1) correction models the noise as a stationary AR(1) process and widens each parameter's σ² by the ratio
    of its variance under that noise to its variance under independent noise (``"inflations"``, one per name
    in ``parameters``; ``"inflation"`` is the largest).  ``"auto"`` applies it when the lag-1 autocorrelation ρ̂
    of the residuals exceeds 2/√n (twice its spread for independent samples), ``"ar1"`` always, ``"iid"`` never.

    With ``design`` — the n × q Jacobian of the fitted curve, the columns of ``parameters`` first, then those of
    the baseline — the widening is exact for a linearized least-squares fit (docs/user-guide.md, "Correlated
    noise"): the AR(1) coefficient ρ is the one whose *expected* lag-1 autocorrelation of the fit's residuals
    (the fit's projection P = I − A A⁺ included) equals ρ̂ — a fit absorbs part of the noise's slow content, so
    ρ̂ underestimates ρ (0.79–0.89 for ρ = 0.9 at 240 samples) — and a parameter's variance is the sandwich
    (AᵀA)⁻¹AᵀΣA(AᵀA)⁻¹ with Σ the AR(1) covariance whose level matches the residual sum of squares, against
    σ²(AᵀA)⁻¹ with σ² = RSS/(n − q) (White 1980; a likelihood rescaled so for a profile: Chandler & Bate 2007,
    Biometrika 94, 167).  Without ``design``: the factor (1 + ρ̂)/(1 − ρ̂) of a smooth fit's parameters."""
    rho = lag1_autocorrelation(residuals)
    n = int(np.size(residuals))
    use = model == "ar1" or (model == "auto" and rho > 2 / np.sqrt(max(n, 1)))
    names = list(parameters)
    iid = dict(method="iid", rho=rho, rho_noise=0.0, inflation=1.0, inflations={k: 1.0 for k in names})
    if not use:
        return iid
    if design is None or n <= np.shape(design)[1] + 2:
        rho_c = min(max(rho, 0.0), 0.98)
        if rho_c == 0.0:
            return iid
        f = (1 + rho_c) / (1 - rho_c)
        return dict(method="ar1", rho=rho, rho_noise=rho_c, inflation=f, inflations={k: f for k in names})
    r = np.asarray(residuals, float)
    A = np.asarray(design, float)
    norms = np.linalg.norm(A, axis=0)
    ok = norms > 0
    U, sv, Vt = np.linalg.svd(A[:, ok] / norms[ok], full_matrices=False)
    keep = sv > 1e-8 * sv.max()
    Q = U[:, keep]
    rho_noise = _ar1_coefficient_of_residuals(rho, Q)
    if rho_noise == 0.0:
        return iid
    B = ar1_correlation_times(Q, rho_noise)  # R Q
    G = Q.T @ B  # Qᵀ R Q
    q = Q.shape[1]
    level = float(r @ r) / (n - float(np.trace(G)))  # E[rᵀr] = σ_e² tr(P R P) = σ_e² (n − tr G)
    sigma2_iid = float(r @ r) / (n - q)
    # coefficient covariances in the unit-norm columns: V S⁻¹ (·) S⁻¹ Vᵀ with (·) = G (AR(1)) or I (iid)
    W = Vt[keep].T / sv[keep]  # (q_ok, q)
    sandwich = level * np.einsum("ik,kl,il->i", W, G, W)
    independent = sigma2_iid * np.einsum("ik,ik->i", W, W)
    ratio = np.full(A.shape[1], (1 + rho_noise) / (1 - rho_noise))
    ratio[np.flatnonzero(ok)] = np.where(independent > 0, sandwich / np.where(independent > 0, independent, 1), 1.0)
    inflations = {k: float(max(ratio[j], 1.0)) for j, k in enumerate(names)}
    return dict(method="ar1", rho=rho, rho_noise=rho_noise,
                inflation=max(inflations.values()) if inflations else float((1 + rho_noise) / (1 - rho_noise)),
                inflations=inflations)


def ar1_correlation_times(X: np.ndarray, rho: float) -> np.ndarray:
    """R X for the AR(1) correlation matrix R_ij = ρ^|i−j| (a forward and a backward recursion, O(n) a column)."""
    from scipy.signal import lfilter

    forward = lfilter([1.0], [1.0, -rho], X, axis=0)
    backward = lfilter([1.0], [1.0, -rho], X[::-1], axis=0)[::-1]
    return forward + backward - X


def _expected_residual_lag1(rho: float, Q: np.ndarray) -> float:
    """E[Σ r_i r_(i+1)] / E[Σ r_i²] of the residuals r = P e of AR(1) noise e (coefficient ρ, unit variance) after
    the projection P = I − Q Qᵀ of a least-squares fit onto the orthonormal columns Q."""
    n = Q.shape[0]
    B = ar1_correlation_times(Q, rho)
    G = Q.T @ B
    # tr(L P R P) with L the lag (sub-diagonal) and P R P = R − Q Bᵀ − B Qᵀ + Q G Qᵀ
    num = (n - 1) * rho - float(np.sum(Q[1:] * B[:-1])) - float(np.sum(B[1:] * Q[:-1])) \
        + float(np.sum((Q[1:] @ G) * Q[:-1]))
    return num / (n - float(np.trace(G)))


def _ar1_coefficient_of_residuals(rho_residuals: float, Q: np.ndarray, ceiling: float = 0.995) -> float:
    """The AR(1) coefficient ρ ∈ [0, ceiling] whose residuals after the fit Q have the expected lag-1
    autocorrelation ``rho_residuals`` (0 if even white noise's residuals are as correlated, ``ceiling`` if no ρ
    reaches it)."""
    from scipy.optimize import brentq

    f = (lambda x: _expected_residual_lag1(x, Q) - rho_residuals)
    if f(0.0) >= 0:
        return 0.0
    if f(ceiling) <= 0:
        return ceiling
    return float(brentq(f, 0.0, ceiling, xtol=1e-6))
