"""Material invariants and closed forms (Eqs. 16, 19, 28)."""
import math

import numpy as np
import ngsolve as ngs
import pytest

from conftest import evaluate
from ngcyto.kinematics import isochoric_cauchy_green
from ngcyto.materials import network_energy, network_shear_modulus, pore_fluid_energy, pore_fluid_pressure
from ngcyto.viscoelastic import second_piola_kirchhoff

ALPHA = 1.012


def matrix(entries):
    return ngs.CF(tuple(float(e) for e in np.ravel(entries)), dims=(2, 2))


def psi_num(C, split="j-2/d", alpha=ALPHA):
    """Plain-numpy Eq. 16 for cross-checks."""
    J2 = np.linalg.det(C)
    Cb = C * (J2 ** (-0.5) if split == "j-2/d" else 1 / J2)
    return 0.5 * ((math.sqrt(Cb[0, 0]) - 1 / alpha) ** 2 + (math.sqrt(Cb[1, 1]) - 1 / alpha) ** 2) - (1 - 1 / alpha) ** 2


def test_energies_vanish_in_reference_state(point_mesh):
    assert abs(evaluate(network_energy(ngs.Id(2), ALPHA), point_mesh)) < 1e-14
    assert abs(evaluate(pore_fluid_energy(ngs.CF(1.0), 0.077), point_mesh)) < 1e-14
    assert abs(evaluate(pore_fluid_pressure(ngs.CF(1.0), 0.077), point_mesh)) < 1e-14


def literal_network_energy(C, alpha=ALPHA):
    """Eq. 16 with the paper's text read literally, C̄ = J^(-2) C (removed from the library in 0.2; written here to
    show docs/model.md note 2)."""
    Cb = (1.0 / ngs.Det(C)) * C
    return 0.5 * ((ngs.sqrt(Cb[0, 0]) - 1 / alpha) ** 2 + (ngs.sqrt(Cb[1, 1]) - 1 / alpha) ** 2) - (1 - 1 / alpha) ** 2


ENERGIES = {"j-2/d": lambda C: network_energy(C, ALPHA), "j-2": literal_network_energy}


@pytest.mark.parametrize("split,stress_free", [("j-2/d", True), ("j-2", False)])
def test_reference_state_stress(point_mesh, split, stress_free):
    S = evaluate(second_piola_kirchhoff(ENERGIES[split], ngs.Id(2) + 0 * ngs.x), point_mesh)
    if stress_free:
        assert np.abs(S).max() < 1e-14
    else:  # literal J^-2: isotropic residual stress -2(1-1/α)·... (docs/model.md, note 2)
        assert np.abs(S).max() > 1e-3


def test_ad_stress_matches_finite_differences(point_mesh):
    C0 = np.array([[1.05, 0.02], [0.02, 0.97]])
    S = evaluate(second_piola_kirchhoff(lambda C: network_energy(C, ALPHA), matrix(C0)), point_mesh).reshape(2, 2)
    eps = 1e-6
    S_fd = np.zeros((2, 2))
    for i in range(2):
        for j in range(2):
            dC = np.zeros((2, 2))
            dC[i, j] += eps / 2
            dC[j, i] += eps / 2
            S_fd[i, j] = 2 * (psi_num(C0 + dC) - psi_num(C0 - dC)) / (2 * eps)
    assert np.allclose(S, S_fd, atol=1e-8, rtol=1e-6)
    # and the NGSolve energy equals the numpy one
    assert abs(evaluate(network_energy(matrix(C0), ALPHA), point_mesh) - psi_num(C0)) < 1e-14


def test_incompressible_uniaxial_stretch_closed_form(point_mesh):
    """F = diag(λ, 1/λ): C̄ = C, Ψ = ½[(λ − 1/α)² + (1/λ − 1/α)²] − (1 − 1/α)², and the
    Cauchy stress difference σ_xx − σ_yy = λ ∂Ψ/∂λ (p drops out)."""
    for lam in (1.01, 1.1, 1.3):
        F = np.diag([lam, 1 / lam])
        C = F.T @ F
        psi = evaluate(network_energy(matrix(C), ALPHA), point_mesh)
        exact = 0.5 * ((lam - 1 / ALPHA) ** 2 + (1 / lam - 1 / ALPHA) ** 2) - (1 - 1 / ALPHA) ** 2
        assert abs(psi - exact) < 1e-13
        S = evaluate(second_piola_kirchhoff(lambda Cv: network_energy(Cv, ALPHA), matrix(C)), point_mesh).reshape(2, 2)
        sigma = F @ S @ F.T  # J = 1
        dpsi = (lam - 1 / ALPHA) - (1 / lam - 1 / ALPHA) / lam**2
        assert abs((sigma[0, 0] - sigma[1, 1]) - lam * dpsi) < 1e-10


def test_frame_indifference(point_mesh):
    F = np.array([[1.1, 0.05], [-0.03, 0.95]])
    for angle in (0.3, 1.2, 2.9):
        Q = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        for energy in ENERGIES.values():
            a = evaluate(energy(matrix(F.T @ F)), point_mesh)
            QF = Q @ F
            b = evaluate(energy(matrix(QF.T @ QF)), point_mesh)
            assert abs(a - b) < 1e-13
    # the network is anisotropic: rotating the *material* (F Q) changes Ψ
    FQ = F @ Q
    assert abs(evaluate(network_energy(matrix(FQ.T @ FQ), ALPHA), point_mesh)
               - evaluate(network_energy(matrix(F.T @ F), ALPHA), point_mesh)) > 1e-6


def test_pore_pressure_is_eq28_and_bulk_modulus():
    hr = 0.077
    from netgen.geom2d import unit_square
    mesh = ngs.Mesh(unit_square.GenerateMesh(maxh=0.5))
    for J in (0.9, 1.0, 1.2):
        p = evaluate(pore_fluid_pressure(ngs.CF(J), hr), mesh)
        assert abs(p - 2 * hr / 3 * (J ** (-1 / 3) - J ** (-7 / 3))) < 1e-14
    # drained bulk modulus dp_fl/dJ at J = 1 is 4H/(3R)
    e = 1e-6
    k = (evaluate(pore_fluid_pressure(ngs.CF(1 + e), hr), mesh) - evaluate(pore_fluid_pressure(ngs.CF(1 - e), hr), mesh)) / (2 * e)
    assert abs(k - 4 * hr / 3) < 1e-8


def test_shear_modulus_eq38(point_mesh):
    assert abs(evaluate(network_shear_modulus(ngs.Id(2), ALPHA), point_mesh) - (1 - 1 / ALPHA)) < 1e-14
    assert abs(evaluate(network_shear_modulus(ngs.Id(2), 1.0), point_mesh)) < 1e-14


def test_isochoric_split_has_unit_determinant(point_mesh):
    C = matrix([[1.3, 0.1], [0.1, 0.8]])
    assert abs(evaluate(ngs.Det(isochoric_cauchy_green(C)), point_mesh) - 1) < 1e-13
