"""Small-strain moduli of the skeleton, obtained from the energies by differentiation.

G is ∂²Ψ/∂γ² at γ = 0 for the simple shear F = I + γ e_1⊗e_2 (for the coordinate-axis network: shear along
the filament axes; an isotropic network has the same G in every plane), K the drained bulk modulus
∂²Ψ/∂ε² for the dilation F = (1 + ε)^(1/d) I, per unit reference volume.  The skeleton's elastic stiffness
is that of k Ψ_hyp + Ψ_fl with k = Σ θ_i (Maxwell arrangement: the branches alone, unrelaxed; θ_ve for the
paper's one branch) or 1 + Σ θ_i (standard linear solid), as :class:`ngcyto.relaxation.Viscoelasticity` gives
it (``unrelaxed_factor``); the network is isochoric, so K comes from the pore shell alone (4H/3R).

These calibrate the bead force: a rigid sphere of radius R moved by U in an infinite incompressible elastic
medium of shear modulus G feels 6πGRU (Stokes–Kelvin), so with F = force / (π a²) and a = 2R the apparent
modulus of Eq. 45 is E_A = 3G, the Young's modulus (docs/model.md "Forces in three dimensions").
"""
from __future__ import annotations

import ngsolve as ngs

from .kinematics import jacobian, right_cauchy_green
from .laws import matrix_energy
from .materials import pore_fluid_energy, scene_network_energy


def _second_derivative(energy_of_F, F_of_t, point) -> float:
    t = ngs.Parameter(0.0)  # Diff with respect to a Parameter: automatic differentiation at t = 0
    psi = energy_of_F(F_of_t(t))
    return float(psi.Diff(t).Diff(t)(point))


def small_strain_moduli(scene, dim: int | None = None) -> dict[str, float]:
    """``G``, drained bulk ``K``, constrained (uniaxial-strain) ``M`` along the pull axis, drained Poisson ratio
    ``nu`` and Young's modulus ``E`` (``E = 3G`` when incompressible, as ``E_incompressible``) of the scene's
    skeleton at rest, in units of c.  ``dim``: the
    dimension of F (default 3 for an axisymmetric scene, 2 planar)."""
    d = dim or (3 if scene.geometry == "axisymmetric" else 2)
    k = scene.viscoelasticity.unrelaxed_factor

    def energy(F):
        C, J = right_cauchy_green(F), jacobian(F)
        return k * scene_network_energy(C, scene) + pore_fluid_energy(J, scene.h_over_r) + matrix_energy(scene, C, J)

    def shear(t):
        rows = [[1.0 if i == j else 0.0 for j in range(d)] for i in range(d)]
        return ngs.CF(tuple(t if (i, j) == (0, 1) else rows[i][j] for i in range(d) for j in range(d)), dims=(d, d))

    def dilation(t):
        return (1 + t) ** (1.0 / d) * ngs.Id(d)

    def uniaxial(t):  # stretch along the second axis (y planar, z axisymmetric: the pull and column axis)
        return ngs.CF(tuple((1 + t) if i == j == 1 else float(i == j) for i in range(d) for j in range(d)),
                      dims=(d, d))

    from netgen.geom2d import unit_square

    # one point of a one-element mesh (the energies are constant in space); the mesh must outlive the point
    mesh = ngs.Mesh(unit_square.GenerateMesh(maxh=2.0))
    G, K, M = (_second_derivative(energy, F, mesh(0.3, 0.3)) for F in (shear, dilation, uniaxial))
    nu = (3 * K - 2 * G) / (2 * (3 * K + G)) if d == 3 else (K - G) / (K + G)
    E = 9 * K * G / (3 * K + G) if d == 3 else 4 * K * G / (K + G)
    return dict(G=G, K=K, M=M, nu=nu, E=E, E_incompressible=3 * G)
