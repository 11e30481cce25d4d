"""Several filament families (issue 36 item 5) and the ellipticity check: closed forms in homogeneous strain, one
family equal to the single network, the acoustic tensor against finite differences, and named errors."""
import math
import warnings

import numpy as np
import ngsolve as ngs
import pytest

from conftest import evaluate
from ngcyto.ellipticity import EllipticityCheck, EllipticityWarning
from ngcyto.experiments import EXPERIMENTS
from ngcyto.filaments import checks_ellipticity
from ngcyto.kinematics import right_cauchy_green
from ngcyto.materials import filament_direction_rule, scene_network_energy
from ngcyto.moduli import small_strain_moduli
from ngcyto.problem import Problem
from ngcyto.scene import Scene
from ngcyto.simulate import simulate
from ngcyto.terzaghi import constrained_modulus

INF = math.inf
#: a planar network of three families: the paper's axes, a pre-compressed diagonal pair, a stiff x family
PLANAR = [{"directions": "axes", "prestretch": 1.012},
          {"directions": [[1, 1], [1, -1]], "prestretch": 0.9, "stiffness": 0.5},
          {"directions": [[1, 0]], "prestretch": 1.05, "stiffness": 2.0}]
#: an axisymmetric network: the isotropic one and a pre-compressed family along the pull axis
AXISYMMETRIC = [{"directions": "isotropic", "prestretch": 1.012},
                {"directions": [[0, 0, 1]], "prestretch": 0.95, "stiffness": 0.5}]


def closed_form_energy(F, families, d):
    """Σ_f k_f Σ_a w_a [ψ(a·C̄a) − ψ(1)], ψ(I) = ½(√I − 1/α)², in plain numpy (the directions as family_rule takes
    them: axes weight 1, isotropic the quadrature rule, vectors normalized with weight 1)."""
    C = F.T @ F
    Cb = np.linalg.det(F) ** (-2.0 / d) * C
    psi = 0.0
    for fam in families:
        if fam["directions"] == "axes":
            dirs, w = np.eye(d), np.ones(d)
        elif fam["directions"] == "isotropic":
            dirs, w = filament_direction_rule(d, 27)
            dirs, w = np.array(dirs), np.array(w)
        else:
            v = np.array(fam["directions"], float)
            if d == 3:  # (x, y, z) → the axisymmetric frame (r, z, θ)
                v = v[:, [0, 2, 1]]
            dirs, w = v / np.linalg.norm(v, axis=1)[:, None], np.ones(len(v))
        a = fam["prestretch"]
        lam = np.sqrt(np.einsum("ki,ij,kj->k", dirs, Cb, dirs))
        psi += fam.get("stiffness", 1.0) * np.sum(w * (0.5 * (lam - 1 / a) ** 2 - 0.5 * (1 - 1 / a) ** 2))
    return psi


def ngs_energy(scene, F, point_mesh):
    d = F.shape[0]
    Fc = ngs.CF(tuple(F.ravel()), dims=(d, d))
    return evaluate(scene_network_energy(right_cauchy_green(Fc), scene, torsion_free=False), point_mesh)


@pytest.mark.parametrize("geometry,families", [("planar", PLANAR), ("axisymmetric", AXISYMMETRIC)])
def test_the_families_energy_is_the_sum_of_their_koery_energies_in_homogeneous_strain(point_mesh, geometry, families):
    scene = Scene(geometry=geometry, filament_families=families)
    d = 2 if geometry == "planar" else 3
    rng = np.random.default_rng(3)
    for _ in range(3):
        F = np.eye(d) + 0.15 * rng.standard_normal((d, d))
        assert ngs_energy(scene, F, point_mesh) == pytest.approx(closed_form_energy(F, families, d), abs=1e-12)


def test_several_families_in_uniaxial_stretch_match_the_closed_form_stress(point_mesh):
    """Isochoric uniaxial stretch F = diag(λ, 1/λ) of the planar three-family network: the energy's derivative
    dΨ/dλ by NGSolve's automatic differentiation against the closed form's central difference."""
    scene = Scene(filament_families=PLANAR)
    lam = ngs.Parameter(1.0)
    for value in (0.9, 1.05, 1.2):
        lam.Set(value)
        F = ngs.CF((lam, 0, 0, 1 / lam), dims=(2, 2))
        dpsi = evaluate(scene_network_energy(right_cauchy_green(F), scene).Diff(lam), point_mesh)
        h = 1e-6
        fd = (closed_form_energy(np.diag([value + h, 1 / (value + h)]), PLANAR, 2)
              - closed_form_energy(np.diag([value - h, 1 / (value - h)]), PLANAR, 2)) / (2 * h)
        assert dpsi == pytest.approx(fd, rel=1e-7, abs=1e-9)


def test_the_small_strain_moduli_and_terzaghi_follow_the_families():
    """G and M of a families scene are the closed form's second derivatives (numpy central differences), and
    Terzaghi's constrained modulus is M."""
    scene = Scene(filament_families=PLANAR, tau_ve=INF)
    got = small_strain_moduli(scene)
    k = scene.viscoelasticity.unrelaxed_factor
    h = 1e-4

    def second(F_of_t):
        def psi(t):  # the network and Eq. 19's pore shell
            F = F_of_t(t)
            J = np.linalg.det(F)
            return k * closed_form_energy(F, PLANAR, 2) + 2 * scene.h_over_r / 3 * (1.5 * J ** (2 / 3) + 0.75 / J ** (4 / 3))
        return (psi(h) - 2 * psi(0) + psi(-h)) / h ** 2

    G = second(lambda t: np.array([[1, t], [0, 1.0]]))
    M = second(lambda t: np.diag([1.0, 1 + t]))
    assert got["G"] == pytest.approx(G, rel=1e-5) and got["M"] == pytest.approx(M, rel=1e-5)
    assert constrained_modulus(scene) == pytest.approx(got["M"], rel=1e-12)
    # one axes family: Terzaghi's closed form (2 − 1/α)/2 · k + 4H/3R, unchanged
    one = Scene(filament_families=[{"directions": "axes", "prestretch": 1.012}], tau_ve=INF)
    assert constrained_modulus(one) == pytest.approx(constrained_modulus(Scene(tau_ve=INF)), rel=1e-12)


@pytest.mark.parametrize("geometry,family", [("planar", {"directions": "axes", "prestretch": 1.012}),
                                             ("axisymmetric", {"directions": "isotropic", "prestretch": 1.012})])
def test_one_family_is_the_single_network(geometry, family):
    """Today's network listed as one family: the same energy and the same bead pull (one run each; the
    axisymmetric pair both point-held)."""
    kw = dict(geometry=geometry, tau_pe=INF, h_bead=0.2, hold_time=0.2, dt=0.05)
    single, listed = simulate(Scene(**kw)), simulate(Scene(filament_families=[family], **kw))
    np.testing.assert_allclose(listed.series["force"], single.series["force"], rtol=1e-9, atol=1e-14)


def homogeneous_problem(scene, F):
    """A Problem of ``scene`` whose displacement is the homogeneous F − I (planar (x, y); axisymmetric diag
    F = (λ_r, λ_z, λ_r) in (r, z, θ))."""
    ex = EXPERIMENTS[scene.experiment]
    p = Problem(scene, ex.mesh(scene), ex.boundary_spec(scene))
    p.initialize()
    d = F.shape[0]
    if d == 2:
        u = ((F[0, 0] - 1) * ngs.x + F[0, 1] * ngs.y, F[1, 0] * ngs.x + (F[1, 1] - 1) * ngs.y)
    else:
        u = ((F[0, 0] - 1) * ngs.x, (F[1, 1] - 1) * ngs.y)
    p.unknowns.current["u"].Set(ngs.CF(u))
    return p


def closed_form_tangent(F, families, h_over_r, k, d, h=1e-4):
    """A = ∂²Ψ/∂F∂F of the drained skeleton, by central differences of the numpy energy."""
    def psi(G):
        J = np.linalg.det(G)
        return k * closed_form_energy(G, families, d) + 2 * h_over_r / 3 * (1.5 * J ** (2 / 3) + 0.75 * J ** (-4 / 3))
    n = d * d
    A = np.zeros((n, n))
    E = np.eye(n).reshape(n, d, d)
    for a in range(n):
        for b in range(n):
            A[a, b] = (psi(F + h * E[a] + h * E[b]) - psi(F + h * E[a] - h * E[b]) - psi(F - h * E[a] + h * E[b])
                       + psi(F - h * E[a] - h * E[b])) / (4 * h * h)
    return A.reshape(d, d, d, d)


@pytest.mark.parametrize("geometry,families,F", [
    ("planar", PLANAR, np.array([[1.08, 0.05], [0.0, 0.95]])),
    ("axisymmetric", AXISYMMETRIC, np.diag([0.97, 1.06, 0.97]))])
def test_the_acoustic_tensor_is_the_closed_form_tangent(geometry, families, F):
    scene = Scene(geometry=geometry, filament_families=families, tau_pe=INF, h_bead=0.2)
    check = EllipticityCheck(homogeneous_problem(scene, F))
    A = check.tangent()
    d = F.shape[0]
    exact = closed_form_tangent(F, families, scene.h_over_r, scene.viscoelasticity.unrelaxed_factor, d)
    assert np.abs(A - exact[None]).max() < 2e-6 * np.abs(exact).max()  # every point: the strain is homogeneous


@pytest.mark.parametrize("geometry", ["planar", "axisymmetric"])
def test_at_rest_the_smallest_acoustic_eigenvalue_is_the_shear_modulus(geometry):
    """An incompressible network with a bulk pore shell: at rest the softest wave is a shear wave, min Q = G."""
    scene = Scene(geometry=geometry, tau_pe=INF, h_bead=0.2)
    lam, _ = EllipticityCheck(homogeneous_problem(scene, np.eye(2 if geometry == "planar" else 3))).smallest_eigenvalues()
    assert lam.min() == pytest.approx(small_strain_moduli(scene)["G"], rel=1e-9)
    assert lam.max() == pytest.approx(lam.min(), rel=1e-9)


def test_a_compressed_axis_family_loses_ellipticity_at_rest_and_a_mirrored_diagonal_pair_does_not():
    """A pre-compressed family along x pushes back more than the axes network's shear stiffness (G ≈ 0.0099):
    every point is non-elliptic at rest; the same family along the diagonals is held by the axes' stiffness in
    diagonal shear."""
    axis = Scene(tau_pe=INF, h_bead=0.2, filament_families=[{"directions": "axes", "prestretch": 1.012},
                                                            {"directions": [[1, 0]], "prestretch": 0.95}])
    diagonal = Scene(tau_pe=INF, h_bead=0.2, filament_families=[{"directions": "axes", "prestretch": 1.012},
                                                                {"directions": [[1, 1], [1, -1]], "prestretch": 0.95}])
    assert EllipticityCheck(homogeneous_problem(axis, np.eye(2))).fraction() == 1.0
    assert EllipticityCheck(homogeneous_problem(diagonal, np.eye(2))).fraction() == 0.0
    assert checks_ellipticity(axis) and checks_ellipticity(diagonal) and not checks_ellipticity(Scene())
    assert checks_ellipticity(Scene(displacement=0.5)) and not checks_ellipticity(Scene(displacement=0.5,
                                                                                          ellipticity_check="off"))


def test_the_papers_network_loses_ellipticity_ahead_of_the_bead_and_the_run_says_so():
    """The coordinate-axis network (α = 1.012) is soft in shear along its axes (G ≈ 0.0099 c); the filaments
    compressed ahead of the pulled bead fall below 1/α and their negative geometric stiffness outweighs it
    (docs/model.md "Filament families"): the per-step series shows it and one warning names it."""
    scene = Scene(tau_pe=INF, h_bead=0.1, ellipticity_check="on", hold_time=0.1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = simulate(scene)
    fraction, volume = r.series["non_elliptic_fraction"], r.series["non_elliptic_volume"]
    assert fraction[0] == 0.0 and fraction.max() > 0 and r.stats["non_elliptic_max"] == fraction.max()
    assert volume[0] == 0.0 and 0 < volume.max() < 1.0 and np.all((volume > 0) == (fraction > 0))
    assert sum(issubclass(w.category, EllipticityWarning) for w in caught) == 1
    assert "non_elliptic_fraction" not in simulate(Scene(tau_pe=INF, h_bead=0.2, hold_time=0.1)).series


@pytest.mark.parametrize("families,fragment", [
    ([{"directions": [[0, 0]], "prestretch": 1.0}], "non-zero"),
    ([{"directions": "axes", "prestretch": 0.0}], "prestretch=0.0: allowed range (0, 2]"),
    ([{"directions": "axes", "prestretch": 1.0, "stiffness": -1}], "stiffness=-1.0: allowed range (0, 1000]"),
    ([{"directions": "radial", "prestretch": 1.0}], "directions='radial'"),
    ([{"directions": "axes", "alpha": 1.0}], "has keys"),
    ([{"directions": [[1, 0, 0]], "prestretch": 1.0}], "planar scene's directions lie in its plane"),
    ([{"directions": [[1, 2]], "prestretch": 1.0}], "has no mirror image [0.447214, -0.894427]"),
    ("axes", "expected a list"),
])
def test_bad_families_are_named_errors(families, fragment):
    with pytest.raises(ValueError, match="filament_families") as err:
        Scene(filament_families=families)
    assert fragment in str(err.value)


def test_families_refuse_what_they_make_meaningless_and_axisymmetric_directions():
    with pytest.raises(ValueError, match="alpha.*filament_families"):
        Scene(alpha=1.05, filament_families=[{"directions": "axes", "prestretch": 1.05}])
    with pytest.raises(ValueError, match="network.*filament_families"):
        Scene(network="axes", filament_families=[{"directions": "axes", "prestretch": 1.05}])
    with pytest.raises(ValueError, match="network_quadrature.*no family of this scene is isotropic"):
        Scene(network_quadrature=11, filament_families=[{"directions": "axes", "prestretch": 1.05}])
    with pytest.raises(ValueError, match="family 1 directions='axes'.*axisymmetric"):
        Scene(geometry="axisymmetric", filament_families=[{"directions": "axes", "prestretch": 1.05}])
    with pytest.raises(ValueError, match=r"vector \[1.0, 0.0, 0.0\] is not along the pull axis z"):
        Scene(geometry="axisymmetric", filament_families=[{"directions": [[1, 0, 0]], "prestretch": 1.05}])
    Scene(symmetric=False, filament_families=[{"directions": [[1, 2]], "prestretch": 1.0}])  # a full mesh: fine


def test_families_round_trip_through_toml_and_enter_the_scene_identity():
    scene = Scene(geometry="axisymmetric", filament_families=AXISYMMETRIC)
    again = Scene.from_toml_text(scene.to_toml())
    assert again == scene and again.filament_families[1].directions == ((0.0, 0.0, 1.0),)
    assert scene.identity() != Scene(geometry="axisymmetric").identity()
    assert Scene.from_dict(scene.to_dict()) == scene  # JSON records write families as lists


@pytest.mark.parametrize("geometry", ["planar", "axisymmetric"])
def test_the_points_measures_add_up_to_the_body(geometry):
    """The reference measure the non-elliptic volume sums: over all points, the body — the square (planar, the
    half mesh mirrored) or the cylinder (axisymmetric, diameter and height L) less the bead of diameter 1."""
    scene = Scene(geometry=geometry, tau_pe=INF, h_bead=0.2)
    check = EllipticityCheck(homogeneous_problem(scene, np.eye(2 if geometry == "planar" else 3)))
    L = scene.domain_size
    body = L * L - math.pi / 4 if geometry == "planar" else math.pi * L ** 3 / 4 - math.pi / 6
    assert check.point_measures.sum() == pytest.approx(body, rel=1e-3)


def test_a_preset_leaves_out_the_direction_quadrature_families_do_not_use():
    axial = [{"directions": [[0, 0, 1]], "prestretch": 1.05}]
    scene = Scene.preset("standard", geometry="axisymmetric", filament_families=axial)
    assert scene.network_quadrature == 27 and "network_quadrature" not in scene.preset_note  # left at its default
    iso = Scene.preset("standard", geometry="axisymmetric", filament_families=[{"directions": "isotropic",
                                                                                "prestretch": 1.05}])
    assert iso.network_quadrature == 15 and "network_quadrature 15" in iso.preset_note
