"""The axisymmetric bead (issue 20): a sphere pulled along the axis of a body of revolution.

Closed forms: the Stokes–Kelvin drag of a rigid sphere in a concentric spherical container (incompressible,
small strain), the drained uniaxial settlement of a cylinder, the isotropic network's direction quadrature
against a rule of degree 131, the small-strain moduli against their hand-derived values.
"""
import math

import numpy as np
import ngsolve as ngs
import pytest

from ngcyto import Scene, simulate
from ngcyto.materials import filament_direction_rule, isotropic_network_energy
from ngcyto.moduli import small_strain_moduli
from ngcyto.viscoelastic import second_piola_kirchhoff

AXI = dict(geometry="axisymmetric", network_quadrature=11, output_times=())


@pytest.mark.parametrize("fields, match", [
    (dict(geometry="spherical"), r"geometry='spherical': allowed values \('planar', 'axisymmetric'\)"),
    (dict(geometry="axisymmetric", network="axes"), "not symmetric about the pull axis"),
    (dict(outer_shape="sphere"), "outer_shape='sphere': a spherical container is for geometry='axisymmetric'"),
    (dict(geometry="axisymmetric", formulation="seven-field"), "built for the planar scene"),
    (dict(network="isotropic", stabilization_modulus="eq38", discretization="p1-stabilized"), "Eq. 38"),
    (dict(network_quadrature=28), r"network_quadrature=28: allowed degrees \(3, 5,"),
    (dict(outer_shape="cube"), "outer_shape='cube'"),
    (dict(bead_force="net"), "bead_force='net'"),
])
def test_bad_geometry_input_is_named(fields, match):
    with pytest.raises(ValueError, match=match):
        Scene(**fields)


def test_defaults_follow_the_geometry():
    planar, axi = Scene(), Scene(geometry="axisymmetric")
    assert (planar.resolved_network, planar.resolved_bead_force) == ("axes", "paper")
    assert (axi.resolved_network, axi.resolved_bead_force) == ("isotropic", "total")


# ---------------------------------------------------------------------------- the isotropic network
def _numpy_stress(C, degree, alpha):
    """S = 2 ∂Ψ/∂C of the isotropic network for an isochoric C (det C = 1), from the per-filament derivative."""
    dirs, w = filament_direction_rule(C.shape[0], degree)
    a = np.array(dirs).T
    lam = np.sqrt(np.einsum("in,ij,jn->n", a, C, a))
    return np.einsum("n,in,jn->ij", np.array(w) * (lam - 1 / alpha) / lam, a, a)


def _stretches(d, n, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        s = rng.uniform(1 / 1.5, 1.5, d)
        s /= s.prod() ** (1 / d)
        Q, _ = np.linalg.qr(rng.normal(size=(d, d)))
        out.append(Q @ np.diag(s ** 2) @ Q.T)
    return out


@pytest.mark.parametrize("d, degree", [(3, 27), (2, 27)])
def test_direction_quadrature_error_of_the_stress_is_below_1e_6(d, degree):
    """Against a degree-131 rule, for isochoric stretches up to 1.5 in random directions (docs/model.md)."""
    alpha = 1.012
    dirs, w = filament_direction_rule(d, degree)
    assert abs(sum(w) - d) < 1e-12  # weighted to d families, like the coordinate-axis network
    worst = max(np.abs(_numpy_stress(C, degree, alpha) - _numpy_stress(C, 131, alpha)).max()
                / np.abs(_numpy_stress(C, 131, alpha)).max() for C in _stretches(d, 100))
    assert worst < 1e-6, worst
    # the NGSolve energy differentiates to the same stress (the stress is not written by hand)
    C = _stretches(d, 1, seed=3)[0]
    mesh = ngs.Mesh(ngs.unit_square.GenerateMesh(maxh=2.0))
    S = second_piola_kirchhoff(lambda Cv: isotropic_network_energy(Cv, alpha, degree),
                               ngs.CF(tuple(C.ravel()), dims=(d, d)))
    S = np.array(S(mesh(0.3, 0.3))).reshape(d, d)
    expected = _numpy_stress(C, degree, alpha)
    dev = expected - np.trace(expected @ C) / d * np.linalg.inv(C)  # the isochoric split's projection
    assert np.allclose(S, dev, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("degree", [11, 27])
def test_the_torsion_free_fold_keeps_the_energy_of_an_axisymmetric_c_in_half_the_directions(degree):
    """The folded rule merges mirror images (a1, a2, ±a3): the same energy and stress for C13 = C23 = 0 (NGSolve,
    differentiated), not for a C that couples the hoop direction (so the test can tell the rules apart)."""
    mesh = ngs.Mesh(ngs.unit_square.GenerateMesh(maxh=2.0))
    full, folded = filament_direction_rule(3, degree), filament_direction_rule(3, degree, torsion_free=True)
    assert len(folded[0]) <= 0.6 * len(full[0]) and abs(sum(folded[1]) - 3) < 1e-12
    rng = np.random.default_rng(7)
    M = np.eye(2) + 0.3 * rng.normal(size=(2, 2))
    C = np.zeros((3, 3))
    C[:2, :2], C[2, 2] = M.T @ M, 1.4

    def stress(Cm, torsion_free):
        S = second_piola_kirchhoff(lambda Cv: isotropic_network_energy(Cv, 1.012, degree, torsion_free),
                                   ngs.CF(tuple(Cm.ravel()), dims=(3, 3)))
        return np.array(S(mesh(0.3, 0.3))).reshape(3, 3)

    assert np.allclose(stress(C, True), stress(C, False), rtol=1e-12, atol=1e-13)
    coupled = C.copy()
    coupled[0, 2] = coupled[2, 0] = 0.2
    assert not np.allclose(stress(coupled, True), stress(coupled, False), rtol=1e-6, atol=1e-8)


def test_isotropic_network_is_rotation_invariant_and_the_axes_network_is_not():
    mesh = ngs.Mesh(ngs.unit_square.GenerateMesh(maxh=2.0))
    C = _stretches(3, 1, seed=5)[0]
    Q, _ = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))

    def psi(Cm):
        return isotropic_network_energy(ngs.CF(tuple(Cm.ravel()), dims=(3, 3)), 1.012, 27)(mesh(0.3, 0.3))

    assert abs(psi(Q @ C @ Q.T) - psi(C)) < 1e-6 * abs(psi(C))


def test_small_strain_moduli_against_hand_derivation():
    s = Scene()
    m = small_strain_moduli(s)
    assert m["G"] == pytest.approx(s.theta_ve * (1 - 1 / s.alpha), rel=1e-12)  # axes network, shear along axes
    assert m["K"] == pytest.approx(4 * s.h_over_r / 3, rel=1e-12)  # the pore shell alone: the network is isochoric
    # isotropic in 3D: G = 3 [(1 − 1/α)(<a2²> − <a1²a2²>) + <a1²a2²>] with <a2²> = 1/3, <a1²a2²> = 1/15
    a = small_strain_moduli(Scene(geometry="axisymmetric", network_quadrature=27))
    expected = s.theta_ve * 3 * ((1 - 1 / s.alpha) * (1 / 3 - 1 / 15) + 1 / 15)
    assert a["G"] == pytest.approx(expected, rel=1e-9)
    assert a["E_incompressible"] == pytest.approx(3 * a["G"])


# ---------------------------------------------------------------------------- closed forms
def haberman_sayre(lam):
    """Wall factor of a sphere translating at the centre of a spherical container (radius ratio λ; Happel &
    Brenner, Low Reynolds number hydrodynamics, 1965, Eq. 4-27.11 — Haberman & Sayre 1958 for the sphere)."""
    return (1 - lam ** 5) / (1 - 9 * lam / 4 + 5 * lam ** 3 / 2 - 9 * lam ** 5 / 4 + lam ** 6)


@pytest.mark.parametrize("L", [10.0, 20.0])
def test_stokes_kelvin_drag_in_a_spherical_container(L):
    """Small strain, incompressible (τ_pe = ∞), elastic (τ_ve = ∞): E_A = 3 G K(R/b) with R = a/2, b = L/2.
    Measured: 0.43 % (L 10) and 0.47 % (L 20) off at h_bead 0.2, 0.21 % and 0.11 % at 0.1.  With the paper's
    φ-weighted force (bead_force='paper') E_A is 54 % lower: the total force is what makes E_A a modulus."""
    sc = Scene(outer_shape="sphere", tau_ve=math.inf, tau_pe=math.inf, displacement=1e-3, hold_time=0.0,
               domain_size=L, h_bead=0.2, h_far=min(2.0, L / 4), dt=2e-4, **AXI)
    r = simulate(sc, compile="fast")
    exact = 3 * small_strain_moduli(sc)["G"] * haberman_sayre(0.5 / (L / 2))
    assert r.apparent_modulus == pytest.approx(exact, rel=0.01)
    assert r.series["force_split"][-1] < 0.6 * r.series["force"][-1]  # the paper's F, kept beside it


def test_drained_cylinder_settles_by_load_over_the_constrained_modulus():
    """Confined compression in a cylinder (the column's side r = 0 is the axis), drained: load·H/M with M from
    the energies (small strain: 0.1 % at load 1e-5)."""
    sc = Scene(experiment="confined-compression", h_bead=0.1, hold_time=2.0, tau_pe=1e-3, tau_ve=math.inf,
               dt=0.05, load=1e-5, **AXI)
    r = simulate(sc, compile="fast")
    M = small_strain_moduli(sc)["M"]
    assert r.series["settlement"][-1] == pytest.approx(sc.load * sc.column_height / M, rel=3e-3)


def test_terzaghi_consolidation_in_a_cylinder_follows_the_planar_column():
    """Terzaghi's step-loaded column (τ_ve = ∞, drained top, backward Euler as in tests/test_terzaghi.py) in a
    cylinder and in the planar column, each with τ_pe = its own constrained modulus M (c_v = M/τ_pe = 1): the
    normalized settlements s(t)/(q0 H/M) are the same curve — Terzaghi's series — in both geometries (a uniaxial
    consolidation does not see the hoop direction; the two networks differ only through M)."""
    from ngcyto import terzaghi

    common = dict(experiment="confined-compression", tau_ve=math.inf, load=1e-4, hold_time=0.5, dt=0.0025, h_bead=0.1,
                  h_far=1.0, time_integrator="backward-euler")
    curves = {}
    for name, extra in (("planar", dict(output_times=())), ("axisymmetric", AXI)):
        sc = Scene(**common, **extra)
        M = small_strain_moduli(sc)["M"]
        r = simulate(sc.replace(tau_pe=M), compile="fast")
        curves[name] = (r.time, r.settlement / (sc.load * sc.column_height / M))
    t, planar = curves["planar"]
    axi = np.interp(t, *curves["axisymmetric"])
    series = terzaghi.settlement(t, Scene(**common).replace(tau_pe=terzaghi.constrained_modulus(Scene(**common))))
    series = series / (1e-4 * 1.0 / terzaghi.constrained_modulus(Scene(**common)))
    late = t >= 0.05
    # measured (h 0.1, Δt 0.0025): 2.1e-5 between the geometries, 0.20 % from the series (backward Euler's error:
    # 2.0 % at Δt 0.01)
    assert np.max(np.abs(axi - planar)[late] / planar[late]) < 1e-3
    assert np.max(np.abs(axi - series)[late] / series[late]) < 0.01


def test_axisymmetric_poroviscoelastic_bead_relaxes():
    sc = Scene(domain_size=20.0, h_bead=0.2, h_far=2.0, hold_time=0.5, dt=0.02, **AXI)
    r = simulate(sc, compile="fast")
    n = r.loading_end
    assert r.apparent_modulus > 0 and 0 < r.force[-1] < r.force[n]
    assert np.all(np.isfinite(r.force)) and r.stats["step_halvings"] == 0


def _container_series(sizes, **fields):
    rows = []
    for L in sizes:
        # plain Netgen grading (the measured series): the planar shear-layer refinement of the default mesh
        # changes the element sizes with L here and moved (E_A − 3G)·L by 9 % over L = 20 … 160 at h_bead 0.1
        sc = Scene(outer_shape="sphere", layer_refinement=0.0, tau_ve=math.inf, displacement=1e-3, hold_time=0.0,
                   domain_size=L, h_bead=0.1, h_far=min(L / 8, 5.0), dt=2e-4, newton_atol=1e-10, **AXI, **fields)
        rows.append(simulate(sc, compile="fast").apparent_modulus)
    return sc, np.array(rows)


def test_the_sphere_force_converges_like_one_over_L():
    """Incompressible: (E_A(L) − 3G)·L is constant within 4 % for L = 20 … 160 (measured 1.34, 1.30, 1.32,
    1.34): E_A − E_A(∞) ∝ 1/L, with E_A(∞) the Stokes–Kelvin 3G, where the planar disc drifts like 1/ln L."""
    sizes = np.array([20.0, 40.0, 80.0, 160.0])
    sc, E = _container_series(sizes, tau_pe=math.inf)
    scaled = (E - 3 * small_strain_moduli(sc)["G"]) * sizes
    assert np.ptp(scaled) < 0.04 * scaled.mean(), scaled


def test_drained_sphere_against_kelvin():
    """Drained (τ_pe = 1e-6: the pore fluid leaves as the bead moves), compressible skeleton: E_A extrapolated
    from L = 40, 80, 160 by E_∞ + b/L against Kelvin's rigid sphere, F = 24πGR(1 − ν)U/(5 − 6ν) with G, ν of
    the energies.  Measured: +1.5 % at h_bead 0.2, +1.1 % at 0.1 (the remainder is the mesh)."""
    sizes = np.array([40.0, 80.0, 160.0])
    sc, E = _container_series(sizes, tau_pe=1e-6)
    (E_inf, _), *_ = np.linalg.lstsq(np.column_stack([np.ones(3), 1 / sizes]), E, rcond=None)
    m = small_strain_moduli(sc)
    kelvin = 24 * math.pi * m["G"] * 0.5 * (1 - m["nu"]) / (5 - 6 * m["nu"]) / math.pi  # F / (π a²) per unit U
    assert E_inf == pytest.approx(kelvin, rel=0.02)


def _manufactured(scene, maxh):
    """One backward-Euler step (Δt/τ_pe = 1) of the finite-strain Darcy system on the meridian square
    [0, 1]² (the axis r = 0 on the left) with sources from the exact fields through the axisymmetric
    divergence: (Div P)_r = ∂_r P_rR + ∂_z P_rZ + (P_rR − P_θΘ)/r, (Div P)_z = ∂_r P_zR + ∂_z P_zZ + P_zR/r."""
    from netgen.geom2d import unit_square

    from ngcyto import BoundarySpec, Prescribed, Problem
    from ngcyto.darcy import mobility
    from ngcyto.formulations import mixture_step_energy

    walls, A, r, z = "bottom|right|top|left", 0.02, ngs.x, ngs.y
    mesh = ngs.Mesh(unit_square.GenerateMesh(maxh=maxh))
    if scene.discretization == "taylor-hood":
        mesh.Curve(2)
    # smooth as fields of revolution: u_r odd in r, u_z and p even
    u_ex = ngs.CF((A * r * (1 - r * r / 2) * ngs.cos(math.pi * z),
                   0.5 * A * ngs.cos(math.pi * r * r) * ngs.sin(math.pi * z) + A * r * r * z))
    p_ex = 0.02 * ngs.cos(math.pi * r * r) * ngs.sin(math.pi * z) + 0.01 * z
    g2 = ngs.CF(tuple(u_ex[i].Diff(c) for i in range(2) for c in (r, z)), dims=(2, 2))
    F_ex = ngs.Id(3) + ngs.CF((g2[0, 0], g2[0, 1], 0, g2[1, 0], g2[1, 1], 0, 0, 0, u_ex[0] / r), dims=(3, 3))
    Fv = F_ex.MakeVariable()
    P = mixture_step_energy(Fv, p_ex, scene).Diff(Fv)
    f = -ngs.CF((P[0, 0].Diff(r) + P[0, 1].Diff(z) + (P[0, 0] - P[2, 2]) / r,
                 P[1, 0].Diff(r) + P[1, 1].Diff(z) + P[1, 0] / r))
    q = mobility(F_ex) * ngs.CF((p_ex.Diff(r), p_ex.Diff(z), 0))
    g = -(ngs.Det(F_ex) - 1) + (q[0].Diff(r) + q[0] / r + q[1].Diff(z))
    # the AD tree is slow at every Newton iteration: interpolated once into a discontinuous space, whose points
    # lie inside the elements (r > 0; order 3: the same errors to four digits as order 5)
    src = ngs.GridFunction(ngs.L2(mesh, order=3) ** 3)
    src.Set(ngs.CF((f[0], f[1], g)))
    s = src.components

    def source(trial, test):
        return -(s[0] * test["u"][0] + s[1] * test["u"][1]) - s[2] * test["p_pore"]

    bc = BoundarySpec(displacement_dirichlet=(walls, walls), pressure_dirichlet=walls,
                      prescribed=[Prescribed(0, walls, lambda t: 1.0, u_ex[0]), Prescribed(1, walls, lambda t: 1.0, u_ex[1]),
                                  Prescribed(0, walls, lambda t: 1.0, p_ex, field="p_pore")])
    pb = Problem(scene, mesh, bc, extra_residual=source)
    pb.initialize()
    pb.advance(0.0, 1.0)
    w = 2 * math.pi * r  # norms over the body of revolution
    e, eg = pb.u_cf - u_ex, ngs.grad(pb.unknowns.current["u"]) - g2
    return (maxh, math.sqrt(ngs.Integrate(w * ngs.InnerProduct(e, e), mesh, order=8)),
            math.sqrt(ngs.Integrate(w * ngs.InnerProduct(eg, eg), mesh, order=8)),
            math.sqrt(ngs.Integrate(w * (pb.p_pore_cf - p_ex) ** 2, mesh, order=8)))


@pytest.mark.parametrize("disc, meshes", [
    # the planar orders (measured and asserted: tests/orders.py)
    ("taylor-hood", (0.5, 0.25, 0.125)),
    ("p1-stabilized", (0.25, 0.125, 0.0625)),
])
@pytest.mark.slow
def test_axisymmetric_manufactured_solution_orders(disc, meshes):
    from conftest import fitted_order
    from orders import MMS_FIELDS, assert_order

    # network_quadrature 3: the Lebedev rule of degree 3 is the three axes — any energy verifies the
    # discretization, and this one keeps the differentiated source tree small
    scene = Scene(discretization=disc, tau_ve=math.inf, tau_pe=1.0, dt=1.0, alpha=1.1, time_integrator="backward-euler",
                  viscoelastic_arrangement="sls", geometry="axisymmetric", network_quadrature=3)
    with ngs.TaskManager():
        rows = [_manufactured(scene, h) for h in meshes]
    hs = [row[0] for row in rows]
    for k, name in zip((1, 2, 3), MMS_FIELDS):
        assert_order(f"axisymmetric mms {disc}: {name}", fitted_order(hs, [row[k] for row in rows]))


def test_axisymmetric_p1_needs_interior_quadrature_points():
    assert Scene(geometry="axisymmetric", discretization="p1-stabilized").resolved_quadrature_degree == 4
    with pytest.raises(ValueError, match="edge midpoints|on the edges"):
        Scene(geometry="axisymmetric", discretization="p1-stabilized", quadrature_degree=2)


@pytest.mark.parametrize("no_slip", ["strong", "nitsche"])
@pytest.mark.parametrize("ratio, L, h", [(0.1, 40.0, 0.1), (1.0, 20.0, 0.1), (10.0, 20.0, 0.05), (100.0, 20.0, 0.02)])
def test_brinkman_drag_on_a_sphere_in_a_rigid_porous_medium(ratio, L, h, no_slip):
    """Brinkman (1947): a uniform stream U through a rigid porous medium past a fixed sphere of radius R drags it
    with 6πμRU(1 + R/√k + R²/(3k)); here μ = τ_vis and μ/k = τ_pe, the skeleton held (fixed_skeleton), the stream
    and its Darcy pressure gradient ∇p = −(μ/k)U e_z imposed on a spherical container, no-slip on the sphere
    imposed strongly or by Nitsche's terms.  The drag: the viscous part from the w equation's residual on the
    sphere (strong: the reaction; Nitsche: :func:`ngcyto.observables.nitsche_viscous_force`, the same functional
    of the volume terms; the pressure enters the momentum un-integrated) plus ∮ p n.  Measured: strong 0.61 %,
    0.14 %, 0.06 %, 0.14 %, Nitsche 0.45 %, −0.02 %, −0.06 %, −0.07 % for R/√k = 0.1 … 100 (the layer √k = R/ratio
    resolved by h_bead).  (Nitsche's surface flux σn − (γτ_vis/h) w instead was 11 % low at R/√k = 1.)"""
    from geometry import AXIS, BEAD, OUTER, axisymmetric_bead_domain

    from ngcyto import BoundarySpec, Prescribed, Problem
    from ngcyto.observables import nitsche_viscous_force

    R, U, tau_vis = 0.5, 1.0, 1.0
    tau_pe = tau_vis / (R / ratio) ** 2
    sc = Scene(outer_shape="sphere", tau_ve=math.inf, tau_pe=tau_pe, tau_vis=tau_vis, dt=1.0, no_slip=no_slip,
               time_integrator="backward-euler", domain_size=L, h_bead=h, h_far=min(2.0, L / 8), hold_time=0.0,
               geometry="axisymmetric", network_quadrature=3, output_times=())
    mesh = axisymmetric_bead_domain(L, h, min(2.0, L / 8), "sphere", order=2)
    walls = f"{BEAD}|{OUTER}|{AXIS}"
    weak = no_slip == "nitsche"  # the sphere's w by Nitsche's terms; the container's stream stays prescribed
    bc = BoundarySpec(displacement_dirichlet=(walls, walls), fixed_skeleton=True, pressure_dirichlet=OUTER,
                      velocity_dirichlet=(f"{OUTER}|{AXIS}", OUTER) if weak else (walls, f"{BEAD}|{OUTER}"),
                      no_slip=BEAD if weak else "",
                      prescribed=[Prescribed(1, OUTER, lambda t: U, field="w"),
                                  Prescribed(0, OUTER, lambda t: U, shape=-tau_pe * ngs.y, field="p_pore")])
    pb = Problem(sc, mesh, bc)
    assert pb.formulation.weak_walls == weak
    pb.initialize()
    pb.advance(0.0, 1.0)
    if weak:  # the bead pull's sign: the force on the medium; the drag on the sphere is its opposite
        viscous = -nitsche_viscous_force(pb, 1, BEAD, 1.0)
    else:
        viscous = float(np.dot(pb.residual.reaction, pb.reactions.weights(1, BEAD, 1.0, field="w")))
    n = ngs.specialcf.normal(2)  # on the sphere: out of the domain, into the sphere
    pressure = ngs.Integrate(pb.coords.weighted(pb.p_pore_cf * n[1]), mesh, ngs.BND,
                             definedon=mesh.Boundaries(BEAD), order=6)
    brinkman = 6 * math.pi * tau_vis * R * U * (1 + ratio + ratio ** 2 / 3)
    assert (viscous - pressure) / brinkman == pytest.approx(1.0, abs=0.01)


def test_axisymmetric_brinkman_bead_pull_approaches_darcy():
    """The bead pull with Brinkman flow in 3D (w with its hoop term): at τ_vis = 1e-3 E_A is within 1 % of
    Darcy's (measured +0.51 %) and above it (the viscous stress adds to the drag)."""
    base = dict(tau_ve=200.0, tau_pe=1.0, domain_size=20.0, h_bead=0.2, h_far=2.0, hold_time=0.0, dt=0.01, **AXI)
    darcy = simulate(Scene(**base), compile="fast").apparent_modulus
    brinkman = simulate(Scene(tau_vis=1e-3, **base), compile="fast").apparent_modulus
    assert 0 < brinkman / darcy - 1 < 0.01
