"""Checks a real recording needs before and after a fit (issue 19 item 6): the sign of the force, where the ramp
starts, whether the residuals look like noise.  Each returns the (possibly corrected) input and the warnings the
report prints; nothing is silently changed."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..recording import Recording
from .objective import FitError

#: lag-1 autocorrelation of the residuals above which the fit's independent-noise intervals are too narrow
RESIDUAL_CORRELATION_WARNING = 0.5


#: the detected ramp start may differ from the given one by this fraction of the ramp's duration (plus three
#: sample spacings) before the protocol is called a mismatch
RAMP_TOLERANCE = 0.2
#: a rise of the force smaller than this many noise spreads is no evidence of its sign
SIGN_EVIDENCE = 6.0


@dataclass(frozen=True)
class RampDetection:
    """What the force curve itself says about the protocol (:func:`detect_ramp`), in the recording's times (s) and
    forces (N).

    onset : when the force starts to rise (the early rise, 10–30 % of the peak, extrapolated back to the starting
        level); None when the force does not rise above the noise.
    peak_time : when the (smoothed) force is furthest from its starting level.
    relaxed_time : the last time the smoothed force is within 5 % of its peak (after it, the force has relaxed by more
        than 5 %); None when it never relaxes that far within the recording.
    rise : the peak's distance from the starting level, signed (N).
    noise : the sample-to-sample noise spread (1.4826 MAD of the first differences / √2; N).
    baseline : the median of the samples before the onset, None when there are fewer than five (a recording that
        starts with the ramp has no baseline, and none is taken from the ramp).
    sign : +1 or −1 when the rise exceeds :data:`SIGN_EVIDENCE` noise spreads, else 0 (no evidence).
    """

    onset: float | None
    peak_time: float
    relaxed_time: float | None
    rise: float
    noise: float
    baseline: float | None
    baseline_samples: int
    sign: int
    sample_spacing: float

    def describe(self) -> str:
        on = "not seen" if self.onset is None else f"t = {self.onset:.4g} s"
        rel = "never within the recording" if self.relaxed_time is None else f"after t = {self.relaxed_time:.4g} s"
        base = "none (the recording starts with the ramp)" if self.baseline is None else \
            f"{self.baseline_samples} samples before the rise"
        return (f"force rises from {on}, peaks at t = {self.peak_time:.4g} s, relaxes below 95 % of its peak {rel}; "
                f"baseline: {base}")


def detect_ramp(time: np.ndarray, force: np.ndarray) -> RampDetection:
    """The ramp as the force shows it: onset, peak, relaxation, sign and baseline (:class:`RampDetection`).

    The force is smoothed by a running median over 1 % of the samples (none below 100 samples), so that one noisy
    sample moves nothing; the starting level is the smoothed first sample (on a recording that starts with the
    ramp, the ramp's start, close to zero, not a baseline); once the onset is known, the samples before it (five or
    more) are the baseline and the level."""
    from scipy.ndimage import median_filter

    t, f = np.asarray(time, float), np.asarray(force, float)
    n = f.size
    d = np.diff(f)
    noise = 1.4826 * float(np.median(np.abs(d - np.median(d)))) / np.sqrt(2.0)
    width = max(1, n // 100) | 1
    smooth = median_filter(f, size=width, mode="nearest") if width > 1 else f
    spacing = float(np.median(np.diff(t)))
    # the starting level: the smoothed first sample (the running median pads with it, so a step at the second sample
    # — a dashpot's force — still starts from the first), a baseline's or the ramp's first, close to its start
    level = float(smooth[0])
    for _ in range(2):  # again from the baseline's median once the onset says which samples precede it
        i_peak = int(np.argmax(np.abs(smooth - level)))
        rise = float(smooth[i_peak] - level)
        sign = int(np.sign(rise)) if abs(rise) > SIGN_EVIDENCE * noise else 0
        if sign == 0:
            return RampDetection(None, float(t[i_peak]), None, rise, noise, None, 0, 0, spacing)
        up = sign * (smooth - level) / abs(rise)  # 0 at the starting level, 1 at the peak
        i10 = int(np.argmax(up >= 0.1))
        i30 = int(np.argmax(up >= 0.3))
        t10, t30 = float(t[i10]), float(t[i30])
        if i30 - i10 >= 3:
            # a least-squares line through the raw samples of the early rise (10–30 % of the peak), back to the
            # starting level: every sample of the rise counts, not two noisy crossings
            seg = slice(i10, i30 + 1)
            slope, icpt = np.polyfit(t[seg], sign * (f[seg] - level), 1)
            onset = -icpt / slope if slope > 0 else t10
        else:  # a rise within a few samples: the sample before the 10 % crossing
            onset = t10 - spacing
        onset = max(float(t[0]), min(float(onset), t10))
        # baseline samples end well before the onset (a margin of a twentieth of the rise time and two samples)
        before = f[t < onset - max(2 * spacing, 0.05 * (float(t[i_peak]) - onset))]
        baseline = float(np.median(before)) if before.size >= 5 else None
        if baseline is None:
            break
        level = baseline
    after_peak = np.flatnonzero(up[i_peak:] >= 0.95)
    i_rel = i_peak + int(after_peak[-1])
    relaxed = None if i_rel >= n - 1 else float(t[i_rel])
    return RampDetection(onset, float(t[i_peak]), relaxed, rise, noise, baseline, int(before.size), sign, spacing)


def oriented(rec: Recording, detection: RampDetection | None = None) -> tuple[Recording, list[str]]:
    """The recording with the force positive while the bead pulls.  The sign is flipped only on evidence — the force
    moves away from its starting level by more than :data:`SIGN_EVIDENCE` noise spreads, and downwards (the
    instrument's sign convention: the force on the trap rather than on the bead) — and the report always says so."""
    det = detection or detect_ramp(rec.time, rec.force)
    if det.sign < 0:
        return (dataclasses.replace(rec, force=-rec.force),
                [f"the force falls during the pull (by {abs(det.rise):.3g} N, {abs(det.rise) / max(det.noise, 1e-300):.0f} "
                 "noise spreads: a sign convention of the instrument, the force on the trap, not on the bead): the curve "
                 "was fitted with its sign flipped"])
    return rec, []


def protocol_mismatch(rec: Recording, det: RampDetection) -> str | None:
    """Why the recording's curve contradicts the ramp its arguments imply, or None.

    The ramp start (unless a displacement record measured it) must lie within :data:`RAMP_TOLERANCE` of the ramp's
    duration D/V (plus three sample spacings) of the force's onset; the force must not peak after the ramp ends, and
    must not have relaxed below 95 % of its peak before the ramp ends (the ramp lasts longer than the force rises)."""
    if det.sign == 0:
        return None  # no rise to compare with: the fit reports a flat curve on its own terms
    duration = rec.loading_duration
    tol = RAMP_TOLERANCE * duration + 3 * det.sample_spacing
    t0, t1 = rec.ramp_start, rec.ramp_start + duration
    given = f"ramp_start {t0:.4g} s, distance/speed {duration:.4g} s, so the ramp ends at t = {t1:.4g} s"
    onset = det.onset if det.onset is not None else t0
    # the duration first (a wrong speed or distance also moves where the given ramp ends): the ramp ends no earlier
    # than the force's peak and no later than its relaxation below 95 % of the peak
    if det.peak_time - onset > duration + tol:
        return (f"the force keeps rising for {det.peak_time - onset:.3g} s (from t = {onset:.4g} s to its peak at "
                f"t = {det.peak_time:.4g} s), longer than the ramp given ({given}): check --speed and --distance "
                "(their units?)")
    if det.relaxed_time is not None and det.relaxed_time - onset < duration - tol:
        return (f"the force has relaxed below 95 % of its peak {det.relaxed_time - onset:.3g} s after it starts to rise "
                f"(at t = {det.relaxed_time:.4g} s), before the ramp given ends ({given}): the ramp lasts at most "
                f"about {det.relaxed_time - onset:.3g} s; check --speed and --distance (their units?)")
    if rec.displacement is None and det.onset is not None and abs(det.onset - t0) > tol:
        return (f"the force starts to rise at t = {det.onset:.4g} s, but the ramp is taken to start at t = {t0:.4g} s "
                f"({given}): pass --ramp-start {det.onset:.4g}s (ramp_start='{det.onset:.4g} s'), or --ramp-start auto "
                "to use the detected start")
    return None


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


# ---------------------------------------------------------------------------- model adequacy (issue 39 item 3)
#: lags of the Ljung–Box test of the whitened residuals (fewer for short recordings: a tenth of the samples)
LJUNG_BOX_LAGS = 20
#: the residuals are "structured beyond the noise model" when the Ljung–Box p-value is below this
ADEQUACY_P_VALUE = 1e-3
#: a compared model better by more than this ΔAIC (Burnham & Anderson's "essentially no support" for the worse one)
ADEQUACY_DELTA_AIC = 10.0


def whitened(residuals: np.ndarray, rho: float) -> np.ndarray:
    """The residuals of AR(1) noise with coefficient ρ made independent (Prais–Winsten: e_0 = √(1−ρ²) r_0,
    e_i = r_i − ρ r_(i−1)); ρ = 0 returns them unchanged."""
    r = np.asarray(residuals, float)
    if rho == 0.0:
        return r
    return np.concatenate([[np.sqrt(1 - rho ** 2) * r[0]], r[1:] - rho * r[:-1]])


def information_criteria(residuals: np.ndarray, k: int, rho: float = 0.0) -> dict[str, float]:
    """AIC and BIC of a least-squares fit from its residuals, under the fit's noise model: Gaussian, independent
    (ρ = 0) or AR(1) with the coefficient ρ the intervals use, the variance at its maximum-likelihood value.
    −2 ln L = n ln(2π σ̂²) + n − ln(1 − ρ²) with σ̂² = |e|²/n of the whitened residuals e; AIC = −2 ln L + 2(k + 1),
    BIC = −2 ln L + (k + 1) ln n (k fitted parameters and σ; ρ is shared by every model compared, so it is not
    counted).  The residuals are in the recording's force unit, so AIC values are comparable between models of one
    recording, in the report, the figure and fit.json alike."""
    e = whitened(residuals, rho)
    n = e.size
    minus2ll = n * np.log(2 * np.pi * max(float(e @ e) / n, 1e-300)) + n - np.log(1 - rho ** 2)
    return dict(aic=float(minus2ll + 2 * (k + 1)), bic=float(minus2ll + (k + 1) * np.log(n)), loglik=float(-minus2ll / 2))


def ljung_box(residuals: np.ndarray, lags: int | None = None) -> tuple[float, int]:
    """(p-value, lags) of the Ljung–Box portmanteau test that the residuals are independent:
    Q = n(n+2) Σ_(k≤h) ρ̂_k² / (n − k) against χ²(h) (Ljung & Box 1978, Biometrika 65, 297)."""
    from scipy.stats import chi2

    r = np.asarray(residuals, float) - float(np.mean(residuals))
    n = r.size
    h = int(lags or min(LJUNG_BOX_LAGS, max(1, n // 10)))
    denom = float(r @ r)
    if denom <= 0 or n < 10:
        return 1.0, h
    acf = np.array([float(r[k:] @ r[:-k]) / denom for k in range(1, h + 1)])
    q = n * (n + 2) * float(np.sum(acf ** 2 / (n - np.arange(1, h + 1))))
    return float(chi2.sf(q, h)), h


def adequacy(residuals: np.ndarray, rho: float, k: int, alternatives: dict[str, tuple[np.ndarray, int]]) -> dict:
    """Whether the fitted model describes the recording: ``{"adequate", "reasons", "ljung_box_p", "lags",
    "best_alternative", "delta_aic"}``.

    Not adequate when (a) the residuals, whitened by the noise model (AR(1) with ``rho``, or independent), fail the
    Ljung–Box test at :data:`ADEQUACY_P_VALUE` — structure the noise model cannot explain (a misfit absorbed into a
    large AR(1) coefficient leaves the whitened residuals smooth, or anti-correlated at lag 1, and fails too) — or
    (b) a compared model (``alternatives``: name → (residuals, k)) is better by ΔAIC > :data:`ADEQUACY_DELTA_AIC`
    under the same likelihood (:func:`information_criteria`)."""
    p, h = ljung_box(whitened(residuals, rho))
    own = information_criteria(residuals, k, rho)["aic"]
    reasons = []
    if p < ADEQUACY_P_VALUE:
        reasons.append(f"the fitted model does not describe the data: its residuals are structured beyond the noise "
                       f"model ({'AR(1), coefficient ' + format(rho, '.2f') if rho else 'independent noise'}; Ljung–Box "
                       f"p = {p:.1e} over {h} lags of the whitened residuals)")
    best, delta = None, 0.0
    for name, (res, k_alt) in alternatives.items():
        d = information_criteria(res, k_alt, rho)["aic"] - own
        if d < delta:
            best, delta = name, d
    if best is not None and delta < -ADEQUACY_DELTA_AIC:
        reasons.append(f"the fitted model does not describe the data as well as the {best} model (ΔAIC {delta:.0f} "
                       f"against it, same likelihood): its parameters are those of the wrong model")
    return dict(adequate=not reasons, reasons=reasons, ljung_box_p=p, lags=h, best_alternative=best,
                delta_aic=delta)


#: magnitudes outside these are far from what cells show (Pa for c and E_A; N for the peak force)
PLAUSIBLE_MODULUS = (1e-3, 1e6)
PLAUSIBLE_FORCE = 1e-15


def plausibility_warnings(c: float, E_A: float, peak_force: float, force_unit: str) -> list[str]:
    """Warnings for fitted or implied magnitudes far outside what cells show, naming the likely unit mistake."""
    out = []
    lo, hi = PLAUSIBLE_MODULUS
    for name, v in (("c", c), ("E_A", E_A)):
        if v < lo:
            out.append(f"implausible magnitude: {name} = {v:.3g} Pa is below {lo:g} Pa (cells: 10-10^4 Pa); is the "
                       f"force column in N labelled {force_unit}, or the bead size or travel too large (units?)")
        elif v > hi:
            out.append(f"implausible magnitude: {name} = {v:.3g} Pa is above {hi:g} Pa (cells: 10-10^4 Pa); is the "
                       f"force column in {force_unit} but labelled a larger unit, or the bead size or travel too small "
                       "(units?)")
    if abs(peak_force) < PLAUSIBLE_FORCE:
        out.append(f"implausible magnitude: the peak force is {abs(peak_force):.3g} N, below {PLAUSIBLE_FORCE:g} N "
                   f"(optical tweezers measure 0.1-100 pN); is the force column in N labelled {force_unit}?")
    return out


def checked_protocol(rec: Recording, auto_start: bool = False) -> tuple[Recording, list[str]]:
    """The recording oriented (the force positive during the pull) and checked against the ramp its arguments imply
    (issue 39 items 1–2: seconds, before any surrogate or simulation).  A mismatch is a :class:`FitError` naming the
    detected values and the option that fixes it; with ``auto_start`` the ramp starts at the detected onset and the
    report says so."""
    det = detect_ramp(rec.time, rec.force)
    rec, notes = oriented(rec, det)
    if auto_start and rec.displacement is None:
        if det.onset is None:
            raise FitError("ramp_start='auto': the force does not rise above its noise, so there is no onset to detect; "
                           "give the ramp start (--ramp-start)")
        try:
            rec = dataclasses.replace(rec, ramp_start=det.onset)
        except ValueError as exc:
            raise FitError(f"ramp_start='auto' (detected t = {det.onset:.4g} s): {exc}") from None
        notes.append(f"the ramp start was detected from the force: t = {det.onset:.4g} s (ramp_start='auto')")
    problem = protocol_mismatch(rec, det)
    if problem:
        raise FitError(f"the recording does not match the protocol given: {problem}. Detected: {det.describe()}")
    return rec, notes
