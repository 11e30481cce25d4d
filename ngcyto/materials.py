"""Free energies of the cytoplasm (paper Section 2.1, Eqs. 14–21, 38).

A material law here is a small pure function of the kinematics and the
parameters that returns a CoefficientFunction energy (per unit reference
volume, stresses on the filament stiffness c).  Stresses are never written by
hand: callers differentiate these energies with ``.Diff`` / ``Variation``.
Each energy is shifted so that it vanishes in the reference state; the
constant does not change any stress.
"""
from __future__ import annotations

import ngsolve as ngs

from .kinematics import isochoric_cauchy_green


def filament_directions(d: int) -> list[tuple[float, ...]]:
    """Initial filament directions f0, s0 (, n0 in 3D): the coordinate axes (Section 2.1)."""
    return [tuple(1.0 if i == j else 0.0 for j in range(d)) for i in range(d)]


def _family_stretch(Cbar: ngs.CoefficientFunction, a0: tuple[float, ...]) -> ngs.CoefficientFunction:
    # a0·C̄a0 written out over the non-zero products only: for the coordinate-axis families it is a
    # diagonal entry, where a matrix–vector product with a constant CF would carry the zeros through
    # every dual-number evaluation of the linearization
    d = len(a0)
    i4 = sum(a0[i] * a0[j] * Cbar[i, j] for i in range(d) for j in range(d) if a0[i] * a0[j] != 0)
    return ngs.sqrt(i4)


def network_energy(C: ngs.CoefficientFunction, alpha: float, split: str = "j-2/d") -> ngs.CoefficientFunction:
    """Köry-type filament network energy Ψ_hyp(C̄) of Eq. 16 (units of c).

    Ψ_hyp = ½ Σ_families (sqrt(a0·C̄ a0) − 1/α)², minus its reference value
    (1 − 1/α)² · d/2 so that Ψ_hyp(I) = 0.  ``alpha`` is the pre-stretch of
    the filaments; the families are the coordinate axes.
    """
    d = C.dims[0]
    Cbar = isochoric_cauchy_green(C, split)
    psi = 0
    for a0 in filament_directions(d):
        psi = psi + 0.5 * (_family_stretch(Cbar, a0) - 1.0 / alpha) ** 2
    return psi - 0.5 * d * (1 - 1.0 / alpha) ** 2


def pore_fluid_energy(J: ngs.CoefficientFunction, h_over_r: float) -> ngs.CoefficientFunction:
    """Pore-fluid shell energy Ψ_fl(ΔV_f) of Eq. 19 with ΔV_f = J − 1 (Eq. 26).

    Ψ_fl = (2H/3R) [3/2 (1+ΔV_f)^(2/3) + 3/4 (1+ΔV_f)^(-4/3)] − (2H/3R)(9/4).
    Its derivative is the fluid pressure p_fl of Eq. 28, and its second
    derivative at the reference state, 4H/(3R), is the drained bulk modulus
    of the mixture (the network energy is isochoric and has none).
    """
    k = 2.0 * h_over_r / 3.0
    t = J ** (2.0 / 3.0)  # J^(-4/3) = 1/t²: one power instead of two
    return k * (1.5 * t + 0.75 / (t * t) - 2.25)


def pore_fluid_pressure(J: ngs.CoefficientFunction, h_over_r: float) -> ngs.CoefficientFunction:
    """p_fl = dΨ_fl/dΔV_f (Eqs. 21, 28), obtained by differentiating :func:`pore_fluid_energy`."""
    Jv = J.MakeVariable()
    return pore_fluid_energy(Jv, h_over_r).Diff(Jv)


def network_shear_modulus(C: ngs.CoefficientFunction, alpha: float, split: str = "j-2/d") -> ngs.CoefficientFunction:
    """μ_e = ∂Ψ_hyp/∂Ī_4f + ∂Ψ_hyp/∂Ī_4s (Eq. 38), used by the P1 stabilization.

    Equals (1 − 1/α) in the reference state, i.e. zero at α = 1 (docs/model.md, note 5).
    """
    d = C.dims[0]
    Cbar = isochoric_cauchy_green(C, split)
    mu = 0
    for a0 in filament_directions(d):
        # Ψ = ½(√I4 − 1/α)²  ⇒  ∂Ψ/∂I4 = ½ (1 − 1/(α √I4))
        mu = mu + 0.5 * (1 - 1.0 / (alpha * _family_stretch(Cbar, a0)))
    return mu
