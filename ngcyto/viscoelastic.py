"""Nonlinear Maxwell branch (paper Eqs. 17, 22–24, 39–40).

The Maxwell stress obeys dS_ve/dt + S_ve/τ_ve = θ_ve dS_hyp/dt (Eq. 23) and is
advanced by the exponential update Eq. 40,

    S_ve^{n+1} = e^{−Δt/τ} S_ve^n + w(Δt) θ (S_hyp^{n+1} − S_hyp^n).

Because S_hyp^{n+1} = 2 ∂Ψ_hyp/∂C, the stress of one step derives from the
step energy  w θ Ψ_hyp(C) + ½ H : C  with the history tensor
H = e^{−Δt/τ} S_ve^n − w θ S_hyp^n frozen during the step, so the Maxwell
branch enters the momentum balance through ``Variation`` with an exact tangent.  With several branches
(:mod:`ngcyto.relaxation`) wθ is Σ w_i θ_i and H the branches' sum; the weights w and decays are
:func:`ngcyto.relaxation.increment_weight` and :func:`~ngcyto.relaxation.decay_factor`.
"""
from __future__ import annotations

import ngsolve as ngs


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
