"""Terzaghi's 1D consolidation: the small-strain limit of the confined-compression experiment.

Constrained modulus from the energies.  In confined compression F = diag(1, 1 + ε), J = 1 + ε,
and with the isochoric split C̄ = J^(−1) C (d = 2) the two filament stretches are
λ_f = (1 + ε)^(−1/2) and λ_s = (1 + ε)^(1/2).  Expanding Eq. 16 to second order with
β = 1 − 1/α gives Ψ_hyp ≈ (1 + β) ε²/4, i.e. a modulus (1 + β)/2 = (2 − 1/α)/2; Eq. 19
gives Ψ_fl ≈ ½ (4H/3R) ε².  Without relaxation (τ_ve = ∞) the skeleton carries k Ψ_hyp with
k = θ_ve ("maxwell") or 1 + θ_ve ("sls"), so the drained constrained modulus is

    M = k (2 − 1/α)/2 + 4H/(3R),

and the effective stress is σ_yy = M ε − p_pore.  The Darcy balance ∂ε/∂t = (1/τ_pe) ∂²p/∂y²
with equilibrium σ_yy = −q0 gives ∂p/∂t = c_v ∂²p/∂y², c_v = M/τ_pe, p(y, 0+) = q0 (undrained),
p = 0 on the drained top and ∂p/∂y = 0 at the base.
"""
from __future__ import annotations

import math

import numpy as np

from .moduli import small_strain_moduli
from .scene import Scene


def constrained_modulus(scene: Scene) -> float:
    """Drained constrained modulus M of the mixture (units of c) for τ_ve = ∞."""
    if scene.has_history:
        raise ValueError("constrained_modulus: tau_ve must be inf (no relaxation) for Terzaghi's solution")
    if scene.filament_families:  # no closed form for a sum of families: M from the energies (ngcyto.moduli)
        return small_strain_moduli(scene)["M"]
    k = scene.viscoelasticity.unrelaxed_factor
    return k * (2 - 1 / scene.alpha) / 2 + 4 * scene.h_over_r / 3


def consolidation_coefficient(scene: Scene) -> float:
    """c_v = M / τ_pe."""
    return constrained_modulus(scene) / scene.tau_pe


def _modes(n_terms: int):
    m = np.arange(n_terms)
    return (2 * m + 1) * math.pi / 2


def pore_pressure(y: np.ndarray, t: float, scene: Scene, n_terms: int = 400) -> np.ndarray:
    """Series solution p(y, t) for the column 0 ≤ y ≤ H drained at y = H."""
    H, q0 = scene.column_height, scene.load
    z = (H - np.asarray(y, float))[..., None] / H  # distance from the drained top
    Mk = _modes(n_terms)
    Tv = consolidation_coefficient(scene) * t / H**2
    return q0 * np.sum(2 / Mk * np.sin(Mk * z) * np.exp(-Mk**2 * Tv), axis=-1)


def settlement(t: np.ndarray, scene: Scene, n_terms: int = 400) -> np.ndarray:
    """Series solution for the top displacement into the column, s(t) = (q0 H/M)(1 − Σ 2/M_k² e^(−M_k² T_v))."""
    H, q0 = scene.column_height, scene.load
    M = constrained_modulus(scene)
    Mk = _modes(n_terms)
    Tv = consolidation_coefficient(scene) * np.asarray(t, float)[..., None] / H**2
    return q0 * H / M * (1 - np.sum(2 / Mk**2 * np.exp(-Mk**2 * Tv), axis=-1))
