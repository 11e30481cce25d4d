"""Nonlinear Maxwell branch (paper Eqs. 17, 22–24, 39–40).

The Maxwell stress obeys dS_ve/dt + S_ve/τ_ve = θ_ve dS_hyp/dt (Eq. 23) and is
advanced by the exponential update Eq. 40,

    S_ve^{n+1} = e^{−Δt/τ} S_ve^n + w(Δt) θ (S_hyp^{n+1} − S_hyp^n).

Because S_hyp^{n+1} = 2 ∂Ψ_hyp/∂C, the stress of one step derives from the
step energy  w θ Ψ_hyp(C) + ½ H : C  with the history tensor
H = e^{−Δt/τ} S_ve^n − w θ S_hyp^n frozen during the step, so the Maxwell
branch enters the momentum balance through ``Variation`` with an exact tangent.
"""
from __future__ import annotations

import math

import ngsolve as ngs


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
    """exp(−Δt/τ_ve) of Eq. 40 (1 for τ_ve = ∞)."""
    return math.exp(-dt / tau) if math.isfinite(tau) else 1.0


def second_piola_kirchhoff(psi, C: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
    """S = 2 ∂Ψ/∂C by automatic differentiation of the energy function ``psi(C)``."""
    Cv = C.MakeVariable()
    return 2 * psi(Cv).Diff(Cv)


def step_energy(
    psi_hyp: ngs.CoefficientFunction,
    C: ngs.CoefficientFunction,
    history: ngs.CoefficientFunction | None,
    wtheta: ngs.CoefficientFunction,
    arrangement: str,
) -> ngs.CoefficientFunction:
    """Skeleton energy of one time step (units of c).

    ``arrangement="sls"`` (Eq. 22 literally): (1 + wθ) Ψ_hyp + ½ H:C.
    ``arrangement="maxwell"`` (skeleton stress = Maxwell branch alone): wθ Ψ_hyp + ½ H:C.
    ``history`` is H (or a constant tensor when there is no relaxation); ``None`` means 0.
    """
    base = (1 + wtheta) * psi_hyp if arrangement == "sls" else wtheta * psi_hyp
    if history is None:
        return base
    return base + 0.5 * ngs.InnerProduct(history, C)
