"""Finite-strain kinematics (paper Eqs. 1, 3).

Every function takes CoefficientFunctions and works in any dimension d; the
dimension is read off the shape of the deformation gradient.
"""
from __future__ import annotations

import ngsolve as ngs


def identity(d: int) -> ngs.CoefficientFunction:
    return ngs.Id(d)


def deformation_gradient(grad_u: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
    """F = I + grad_X u (Eq. 1)."""
    return identity(grad_u.dims[0]) + grad_u


def right_cauchy_green(F: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
    """C = F^T F."""
    return F.trans * F


def jacobian(F: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
    """J = det F (volume ratio of the mixture, Eq. 3)."""
    return ngs.Det(F)


def isochoric_cauchy_green(C: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
    """Modified right Cauchy–Green tensor C̄ = J^(-2/d) C used by the network energy (Eq. 15), det C̄ = 1: with it
    the pre-stretched reference state is stress-free (docs/model.md, note 2; the paper's text read literally,
    C̄ = J^(-2) C, is not isochoric in 2D and leaves an isotropic residual stress — removed in 0.2, shown by
    tests/test_materials.py)."""
    d = C.dims[0]
    detC = ngs.Det(C)  # = J^2
    # 1/sqrt rather than a power in 2D: the same number, and the linearization evaluates this
    # with second-order dual numbers at every quadrature point, where pow (exp/log) is dear
    return (1.0 / ngs.sqrt(detC) if d == 2 else detC ** (-1.0 / d)) * C


def porosity(J: ngs.CoefficientFunction, phi0: float) -> ngs.CoefficientFunction:
    """Current porosity φ = 1 − (1 − φ0)/J from the skeleton mass balance (Eq. 4a)."""
    return 1 - (1 - phi0) / J
