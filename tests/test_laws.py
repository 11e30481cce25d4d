"""Matrix laws beside the filaments (issue 36 item 8): the registry, a law's closed forms, its effect on the
bead's E_A, and a law added in this file without touching the package."""
import math

import numpy as np
import ngsolve as ngs
import pytest

from conftest import evaluate
from ngcyto.kinematics import isochoric_cauchy_green, jacobian, right_cauchy_green
from ngcyto.laws import MATRIX_LAWS, Law, matrix_energy, register
from ngcyto.moduli import small_strain_moduli
from ngcyto.scene import Scene
from ngcyto.simulate import simulate

INF = math.inf


def test_the_neo_hookean_matrix_is_its_closed_form_and_adds_its_shear_modulus(point_mesh):
    scene = Scene(geometry="axisymmetric", matrix_laws=[{"law": "neo-hookean", "mu": 0.05}])
    F = np.array([[1.1, 0.05, 0.0], [0.02, 0.93, 0.0], [0.0, 0.0, 1.04]])
    C = F.T @ F
    exact = 0.5 * 0.05 * (np.trace(np.linalg.det(F) ** (-2 / 3) * C) - 3)
    Fc = ngs.CF(tuple(F.ravel()), dims=(3, 3))
    assert evaluate(matrix_energy(scene, right_cauchy_green(Fc), jacobian(Fc)), point_mesh) == pytest.approx(exact, abs=1e-14)
    with_matrix, without = small_strain_moduli(scene), small_strain_moduli(Scene(geometry="axisymmetric"))
    assert with_matrix["G"] - without["G"] == pytest.approx(0.05, rel=1e-9)
    assert with_matrix["K"] == pytest.approx(without["K"], rel=1e-12)  # isochoric: no volume stiffness


def test_the_matrix_stiffens_the_sphere_as_its_shear_modulus_does():
    """A sphere in an incompressible elastic medium: E_A = 3G K(wall) (Stokes–Kelvin), so the matrix raises E_A by
    the ratio of the skeleton's shear moduli (small travel, τ_ve = τ_pe = ∞)."""
    kw = dict(geometry="axisymmetric", tau_ve=INF, tau_pe=INF, h_bead=0.2, h_far=4.0, displacement=0.01,
              hold_time=0.0, network_quadrature=11)
    plain = Scene(**kw)
    stiffer = Scene(matrix_laws=[{"law": "neo-hookean", "mu": 0.1}], **kw)
    ratio = simulate(stiffer).apparent_modulus / simulate(plain).apparent_modulus
    assert ratio == pytest.approx(small_strain_moduli(stiffer)["G"] / small_strain_moduli(plain)["G"], rel=0.01)


@pytest.fixture
def mooney_rivlin():
    """A law added the way docs/model.md "Adding a law" shows: a function and one register call."""
    def second_invariant(C, J, d, c2):
        """c2/2 (tr C̄⁻¹ − d): the second-invariant term of a Mooney–Rivlin matrix (shear modulus c2)."""
        return 0.5 * c2 * (ngs.Trace(ngs.Inv(isochoric_cauchy_green(C))) - d)

    law = register(Law("mooney-rivlin-i2", second_invariant, {"c2": (0.0, 1e3, "shear modulus on c")},
                       "the I2 term of a Mooney–Rivlin matrix"))
    yield law
    del MATRIX_LAWS[law.name]


def test_a_law_registered_outside_the_package_runs_with_no_other_change(mooney_rivlin):
    scene = Scene(matrix_laws=[{"law": "mooney-rivlin-i2", "c2": 0.02}, {"law": "neo-hookean", "mu": 0.03}],
                  tau_pe=INF, h_bead=0.2, hold_time=0.1)
    assert small_strain_moduli(scene)["G"] - small_strain_moduli(Scene())["G"] == pytest.approx(0.05, rel=1e-9)
    assert Scene.from_toml_text(scene.to_toml()) == scene
    r = simulate(scene)
    assert r.apparent_modulus > simulate(scene.replace(matrix_laws=())).apparent_modulus
    with pytest.raises(ValueError, match="is registered already"):
        register(mooney_rivlin)


@pytest.mark.parametrize("laws,fragment", [
    ([{"law": "ogden", "mu": 1}], "law='ogden': registered laws"),
    ([{"law": "neo-hookean"}], "has parameters []; the law takes exactly ['mu']"),
    ([{"law": "neo-hookean", "mu": 1, "kappa": 2}], "has parameters ['kappa', 'mu']"),
    ([{"law": "neo-hookean", "mu": 0}], "mu=0: allowed range (0, 1000]"),
    ([{"law": "neo-hookean", "mu": "soft"}], "mu='soft'"),
    ({"law": "neo-hookean", "mu": 1}, "expected a list of tables"),
])
def test_bad_matrix_laws_are_named_errors(laws, fragment):
    with pytest.raises(ValueError, match="matrix_laws") as err:
        Scene(matrix_laws=laws)
    assert fragment in str(err.value)


def test_matrix_laws_round_trip_through_toml_and_json_records():
    scene = Scene(matrix_laws=[{"law": "neo-hookean", "mu": 0.05}])
    assert 'matrix_laws = [{law = "neo-hookean", mu = 0.05}]' in scene.to_toml()
    assert Scene.from_toml_text(scene.to_toml()) == scene
    import json
    from ngcyto.jsonio import dumps
    assert Scene.from_dict(json.loads(dumps(scene.to_dict()))) == scene
