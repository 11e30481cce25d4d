"""Loss of ellipticity of the skeleton: the fraction of quadrature points whose acoustic tensor is not positive
definite (issue 36 items 5 and 7; docs/model.md "Filament families").

A compressed filament family (pre-stretch α_f < 1, or filaments pushed below 1/α by a large travel) pushes back
with a negative geometric stiffness; where it outweighs the rest of the skeleton, the acoustic tensor

    Q(N)ᵢₖ = Aᵢⱼₖₗ Nⱼ Nₗ,   A = ∂²Ψ/∂F∂F,   Ψ = k Ψ_hyp(C̄) + Ψ_fl(J) + Ψ_matrix(C, J)

(the drained skeleton's energy at its unrelaxed scale k, as :func:`ngcyto.moduli.small_strain_moduli` takes it)
has a non-positive eigenvalue for some direction N: the continuum admits a strain jump across a plane with
normal N, the equations lose ellipticity and the finite-element answer depends on the mesh.  ngcyto does not
model what follows (buckling, localization); it reports where it happens.

Cost: A of the direction-sum network through the symbolic second derivative with respect to F took 42 s for the
5286 points of the default axisymmetric mesh (the isotropic network's 133 directions, 81 entries of A).  Here
NGSolve evaluates only the kinematics c(F) (the packed components of C̄: six) with its first and second
derivatives, and ψ′, ψ″ of every direction's I₄ = N c (by ``Diff`` of :func:`ngcyto.materials.filament_energy`,
as :class:`ngcyto.network_points.PointwiseNetwork` does); the chain rule

    A = k [Dcᵀ H Dc + g · D²c] + ∂²Ψ_fl/∂F²,   g = Nᵀ diag(w) ψ′,   H = Nᵀ diag(w ψ″) N

is numpy, and so are Q(N) over the test directions and their eigenvalues.  No stress is written by hand.

The test directions N are the isotropic network's rule of :data:`TEST_DEGREE` (half the circle in 19 angles,
half the sphere in 25 directions): a loss confined between them is missed, so the fraction is a lower bound.
"""
from __future__ import annotations

import warnings

import numpy as np
import ngsolve as ngs

from .coordinates import point_measures
from .kinematics import deformation_gradient, isochoric_cauchy_green, jacobian, right_cauchy_green
from .laws import matrix_energy
from .materials import (filament_direction_rule, packed_components, pore_fluid_energy, scene_direction_rule,
                        stretch_derivatives)

#: degree of the test directions' rule (planar: 19 angles over 180°; 3D: Lebedev 11, 25 directions over the
#: half sphere)
TEST_DEGREE = {2: 33, 3: 11}
#: an eigenvalue of Q below this fraction of the largest |A| entry counts as not positive (round-off)
RELATIVE_FLOOR = 1e-10


class EllipticityWarning(UserWarning):
    """Part of the skeleton lost ellipticity during a run."""


class EllipticityCheck:
    """The acoustic tensor of a :class:`~ngcyto.problem.Problem`'s skeleton at its volume quadrature points, in
    the current state.  :meth:`fraction` is the fraction of points where Q(N) is not positive definite for some
    test direction N; :meth:`smallest_eigenvalues` the smallest eigenvalue per point (over the test
    directions), for plots and tests; :meth:`monitor` the fraction of a run's step, warning once (at the first
    step with a loss, so that a run that then fails to converge has said why)."""

    def __init__(self, problem, degree: int | None = None):
        s, d = problem.scene, problem.d
        self.d = d
        # the full rule (no torsion-free folding): the perturbations m⊗N of the check may twist an axisymmetric C
        rule = scene_direction_rule(s, d, torsion_free=False)
        self._k = s.viscoelasticity.unrelaxed_factor
        Fv = deformation_gradient(problem.coords.grad(problem.unknowns.current["u"])).MakeVariable()
        # c = j C_p, j = J^(−2/d) (ngcyto.kinematics.isochoric_cauchy_green), C_p the packed components of C = FᵀF.
        # D²c is assembled by the product and chain rules from NGSolve's derivatives of the pieces: NGSolve's own
        # Hessian of c took 0.19 s of 0.29 s at the 4056 points of the axisymmetric "standard" mesh (j's power
        # alone 0.075 s), the pieces 0.03 s.  C_p is quadratic in F, so D²C_p is a constant.
        Cp = packed_components(right_cauchy_green(Fv), rule.pairs)
        J = jacobian(Fv)
        Jv = J.MakeVariable()
        j = Jv ** (-2.0 / d)
        c = packed_components(isochoric_cauchy_green(right_cauchy_green(Fv)), rule.pairs)
        self._N, self._w, d1, d2 = stretch_derivatives(rule, c, s.alpha)  # ψ′, ψ″ of every direction's I₄
        # the pore shell and the matrix laws (ngcyto.laws): small expressions, differentiated by NGSolve directly
        fluid = (pore_fluid_energy(J, s.h_over_r) + matrix_energy(s, right_cauchy_green(Fv), J)).Diff(Fv).Diff(Fv)
        m, n, dd = len(rule.pairs), rule.size, d * d
        self._m, self._n = m, n
        parts = [Cp, Cp.Diff(Fv), j, j.Diff(Jv), j.Diff(Jv).Diff(Jv), J.Diff(Fv), J.Diff(Fv).Diff(Fv), d1, d2, fluid]
        self._sizes = [m, m * dd, 1, 1, 1, dd, dd * dd, n, n, dd * dd]
        self._cf = ngs.CF(tuple(parts)).Compile()
        self._mips = problem.mesh.MapToAllElements(problem.irs.GetIntegrationRules(), ngs.VOL)
        self._D2Cp = np.asarray(Cp.Diff(Fv).Diff(Fv)(self._mips[:1])).reshape(m, dd, dd)
        self._NN = np.einsum("ki,kj->kij", self._N, self._N).reshape(n, m * m)
        self.directions = np.array(filament_direction_rule(d, degree or TEST_DEGREE[d])[0])
        # N_J N_L of every test direction, for Q(N)_ik = A_iJkL N_J N_L as one matrix product
        self._test = np.einsum("nJ,nL->JLn", self.directions, self.directions).reshape(dd, -1)
        mirrored = s.geometry == "planar" and s.symmetric  # the half mesh: the full disc has twice the region
        self.point_measures = (2.0 if mirrored else 1.0) * point_measures(problem.coords, problem.irs, problem.dxq)
        self.warned = False

    def tangent(self) -> np.ndarray:
        """A = ∂²Ψ/∂F∂F at every point, shape (points, d, d, d, d)."""
        d, m, dd = self.d, self._m, self.d * self.d
        v = np.asarray(self._cf(self._mips))
        Cp, DCp, j, j1, j2, DJ, D2J, d1, d2, fluid = np.split(v, np.cumsum(self._sizes)[:-1], axis=1)
        DCp, D2J = DCp.reshape(-1, m, dd), D2J.reshape(-1, dd, dd)
        Dj = j1 * DJ  # chain rule of j(J(F))
        D2j = j2[:, :, None] * DJ[:, :, None] * DJ[:, None, :] + j1[:, :, None] * D2J
        Dc = j[:, :, None] * DCp + Cp[:, :, None] * Dj[:, None, :]  # product rule of c = j C_p
        g = (d1 * self._w) @ self._N  # (points, m): g = Nᵀ diag(w) ψ′
        H = ((d2 * self._w) @ self._NN).reshape(-1, m, m)  # H = Nᵀ diag(w ψ″) N
        # g · D²c with g contracted first (D²c itself would be points × m × d⁴):
        # D²(j C_p) = D²j C_p + Dj ⊗ DC_p + DC_p ⊗ Dj + j D²C_p
        gCp, gDCp = np.einsum("pi,pi->p", g, Cp), np.einsum("pi,pia->pa", g, DCp)
        gD2c = (D2j * gCp[:, None, None] + Dj[:, :, None] * gDCp[:, None, :] + gDCp[:, :, None] * Dj[:, None, :]
                + j[:, :, None] * (g @ self._D2Cp.reshape(m, dd * dd)).reshape(-1, dd, dd))
        HDc = np.einsum("pij,pjb->pib", H, Dc)
        A = np.einsum("pia,pib->pab", Dc, HDc) + gD2c
        return (self._k * A + fluid.reshape(-1, dd, dd)).reshape(-1, d, d, d, d)

    def acoustic_tensors(self) -> tuple[np.ndarray, float]:
        """(Q(N) for every point and test direction, shape (points, directions, d, d); the largest |A| entry)."""
        d = self.d
        A = self.tangent()
        Q = (A.transpose(0, 1, 3, 2, 4).reshape(-1, d * d) @ self._test).reshape(-1, d, d, self._test.shape[1])
        Q = Q.transpose(0, 3, 1, 2)
        return 0.5 * (Q + np.swapaxes(Q, -1, -2)), float(np.abs(A).max())  # symmetric to round-off (A: major)

    def smallest_eigenvalues(self) -> tuple[np.ndarray, float]:
        """(min over the test directions N of the smallest eigenvalue of Q(N) per point, the largest |A| entry)."""
        Q, scale = self.acoustic_tensors()
        return np.linalg.eigvalsh(Q)[..., 0].min(axis=1), scale

    def lost(self) -> np.ndarray:
        """Per point: whether the acoustic tensor is not positive definite for some test direction (by its leading
        principal minors, Sylvester's criterion: cheaper than eigenvalues)."""
        Q, scale = self.acoustic_tensors()
        floor = RELATIVE_FLOOR * scale
        minors = [Q[..., 0, 0], Q[..., 0, 0] * Q[..., 1, 1] - Q[..., 0, 1] ** 2]
        if self.d == 3:
            minors.append(np.linalg.det(Q))
        bad = np.zeros(Q.shape[:2], bool)
        for k, minor in enumerate(minors, start=1):
            bad |= minor <= floor ** k
        return bad.any(axis=1)

    def fraction(self) -> float:
        """The fraction of the volume quadrature points where the acoustic tensor is not positive definite."""
        return float(np.mean(self.lost()))

    def measures(self) -> dict[str, float]:
        """``non_elliptic_fraction`` (of the points) and ``non_elliptic_volume``: the reference volume of those
        points' quadrature cells (a³ axisymmetric; a² per unit depth planar, the whole disc where the mesh is half
        of it): the fraction counts points, and so follows the mesh's grading; the volume measures the region (the
        paper network's zone ahead of the bead: 0.0107 a² at h_bead 0.1, 0.0105 a² at 0.05)."""
        lost = self.lost()
        return dict(non_elliptic_fraction=float(np.mean(lost)),
                    non_elliptic_volume=float(self.point_measures[lost].sum()))

    def monitor(self, t: float) -> dict[str, float]:
        """:meth:`measures` at time ``t`` of a run, with an :class:`EllipticityWarning` the first time any point
        lost ellipticity."""
        out = self.measures()
        fraction = out["non_elliptic_fraction"]
        if fraction > 0 and not self.warned:
            self.warned = True
            warnings.warn(EllipticityWarning(
                f"the skeleton lost ellipticity at t = {t:.4g}: {100 * fraction:.3g} % of the quadrature points (a "
                f"region of {out['non_elliptic_volume']:.3g} a^{self.d}) have "
                "an acoustic tensor that is not positive definite (series non_elliptic_fraction): a compressed "
                "filament family outweighs the rest of the skeleton there, and the answer depends on the mesh "
                "(docs/model.md \"Filament families\")"), stacklevel=5)  # at the caller of simulate()
        return out
