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
