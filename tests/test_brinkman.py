"""Darcy–Brinkman flow: channel profile through a rigid porous medium, manufactured solution,
and the Darcy limit of the bead pull."""
import math

import numpy as np
import ngsolve as ngs
import pytest
from netgen.occ import OCCGeometry, Rectangle, X

from conftest import fitted_order
from orders import BRINKMAN_FIELDS, assert_order
from ngcyto import BoundarySpec, Prescribed, Problem, Scene, simulate
from ngcyto.scene import LEGACY_DEFAULTS
from ngcyto.formulations import mixture_step_energy

G = 1e-3  # pressure gradient along the channel


def channel_mesh(h, order):
    r = Rectangle(2.0, 1.0).Face().Move((0, -0.5, 0))
    r.edges.name = "wall"
    r.edges.Min(X).name, r.edges.Max(X).name = "inlet", "outlet"
    mesh = ngs.Mesh(OCCGeometry(r, dim=2).GenerateMesh(maxh=h))
    mesh.Curve(order)
    return mesh


def channel(tau_vis, disc="taylor-hood", h=0.05, tau_pe=1.0, no_slip="strong", **fields):
    """Rigid skeleton (u = 0 everywhere), p_pore = G (2 − x) imposed at inlet/outlet, no-slip walls."""
    scene = Scene(tau_ve=math.inf, tau_pe=tau_pe, tau_vis=tau_vis, discretization=disc, dt=1.0,
                  time_integrator="backward-euler", h_bead=0.1, h_far=1.0, no_slip=no_slip, **fields)
    mesh = channel_mesh(h, 2 if disc == "taylor-hood" else 1)
    every = "wall|inlet|outlet"
    bc = BoundarySpec(displacement_dirichlet=(every, every), pressure_dirichlet="inlet|outlet",
                      velocity_dirichlet=("wall", "wall"), no_slip="wall", fixed_skeleton=True,
                      prescribed=[Prescribed(0, "inlet", lambda t: 1.0, ngs.CF(2 * G), field="p_pore")])
    pb = Problem(scene, mesh, bc)
    pb.initialize()
    pb.advance(0.0, 1.0)  # one step Δt = 1; raises ConvergenceError on failure
    return pb, mesh


def brinkman_profile(y, tau_vis, tau_pe=1.0):
    d = math.sqrt(tau_vis / tau_pe)
    return G / tau_pe * (1 - np.cosh(y / d) / np.cosh(0.5 / d))


@pytest.mark.parametrize("no_slip", ["strong", "nitsche"])
@pytest.mark.parametrize("disc", ["taylor-hood", "p1-stabilized"])
def test_channel_profile_is_the_cosh_solution(disc, no_slip):
    tau_vis = 0.01  # boundary layer δ = 0.1
    pb, mesh = channel(tau_vis, disc, h=0.05 if disc == "taylor-hood" else 0.025, no_slip=no_slip)
    ys = np.linspace(-0.49, 0.49, 25)
    wx = np.array([pb.w_cf[0](mesh(1.0, y)) for y in ys])
    wy = np.array([pb.w_cf[1](mesh(1.0, y)) for y in ys])
    exact = brinkman_profile(ys, tau_vis)
    assert np.abs(wx - exact).max() < 0.01 * G
    assert np.abs(wy).max() < 1e-3 * G


def test_channel_darcy_limit_is_plug_flow():
    pb, mesh = channel(1e-6, "taylor-hood", h=0.05)
    ys = np.linspace(-0.3, 0.3, 7)
    wx = np.array([pb.w_cf[0](mesh(1.0, y)) for y in ys])
    assert np.abs(wx - G).max() < 1e-3 * G  # w = −(1/τ_pe) ∇p away from the walls


@pytest.mark.parametrize("disc", ["taylor-hood", "p1-stabilized"])
def test_channel_mixed_darcy_flux_is_plug_flow_to_the_walls(disc):
    """Darcy flow with w as an unknown (darcy_flux = "mixed"): Brinkman's space without the viscous term, so no
    wall condition is left but no-penetration (weak, through the mass balance).  The plug flow w = G/τ_pe and the
    linear pressure lie in the spaces, so they are reproduced to round-off up to the walls — where a no-slip
    condition left in place would pin w to 0.  P1 without Eq. 37's term (α_s = 0): it is not consistent for a
    linear pressure (measured with α_s = 0.2: p_pore off by 1.3e-5 G, w by 1.2e-4 G)."""
    pb, mesh = channel(None, disc, h=0.1, tau_pe=2.0, darcy_flux="mixed",
                       **(dict(alpha_s=0.0) if disc == "p1-stabilized" else {}))  # Taylor–Hood has no Eq. 37
    assert pb.scene.has_flux_unknown and not pb.scene.has_brinkman
    ys = np.linspace(-0.5, 0.5, 11)
    wx = np.array([pb.w_cf[0](mesh(1.0, y)) for y in ys])
    wy = np.array([pb.w_cf[1](mesh(1.0, y)) for y in ys])
    assert np.abs(wx - G / 2.0).max() < 1e-9 * G and np.abs(wy).max() < 1e-9 * G, (wx, wy)


def test_darcy_flux_is_a_darcy_scene_field():
    from ngcyto.scene import structure_key

    mixed = Scene(darcy_flux="mixed")
    assert mixed.has_flux_unknown and not mixed.has_brinkman and not Scene().has_flux_unknown
    # it decides a Darcy scene's numbers and unknowns; a Brinkman or impermeable scene ignores it
    assert mixed.identity() != Scene().identity() and structure_key(mixed) != structure_key(Scene())
    assert Scene(tau_vis=1e-4, darcy_flux="mixed").identity() == Scene(tau_vis=1e-4).identity()
    assert Scene(tau_pe=math.inf, darcy_flux="mixed").identity() == Scene(tau_pe=math.inf).identity()
    assert not Scene(tau_pe=math.inf, darcy_flux="mixed").has_flux_unknown
    # the seven-field system has its own mixed flux (the paper's continuous-P1 w)
    with pytest.raises(ValueError, match="darcy_flux='mixed'.*seven-field"):
        Scene(formulation="seven-field", darcy_flux="mixed")
    with pytest.raises(ValueError, match="darcy_flux='dual'.*allowed values"):
        Scene(darcy_flux="dual")


@pytest.mark.parametrize("no_slip", ["strong", "nitsche"])
def test_channel_error_falls_with_refinement(no_slip):
    """P2 velocity in L2 against the cosh profile: measured 2.90 (strong, theory 3) and 2.81 (Nitsche's symmetric
    form, adjoint-consistent: 3 in the limit, not yet on h 0.2 … 0.05) — asserted as tests/orders.py says."""
    errs, hs = [], (0.2, 0.1, 0.05)
    for h in hs:
        pb, mesh = channel(0.01, "taylor-hood", h=h, no_slip=no_slip)
        e = pb.w_cf[0] - G * (1 - ngs.cosh(ngs.y / 0.1) / math.cosh(5.0))
        errs.append(math.sqrt(ngs.Integrate(e * e, mesh, order=8)))
    print(no_slip, "channel L2 errors", errs, "order", fitted_order(hs, errs))
    assert_order(f"brinkman channel {no_slip}: w L2", fitted_order(hs, errs))


WALLS = "bottom|right|top|left"


@pytest.mark.slow
@pytest.mark.parametrize("no_slip, formulation", [("strong", "reduced"), ("nitsche", "reduced"),
                                                  ("nitsche", "five-field")])
def test_manufactured_solution_coupled_brinkman_orders(no_slip, formulation):
    """Coupled finite-strain Brinkman system, one backward-Euler step (Δt = 1), u, p prescribed on the boundary
    and w either prescribed (strong) or imposed by Nitsche's terms with the exact wall velocity; sources from the
    exact fields.  Taylor–Hood: w in P2.  In the five-field system p and ΔV_f are unknowns too (no boundary
    values: the exact p is p_pore − p_fl(J), ΔV_f = J − 1, which Eqs. 36b, 36d give)."""
    from netgen.geom2d import unit_square
    A, tau_pe, tau_vis = 0.02, 1.0, 0.1
    scene = Scene(tau_ve=math.inf, tau_pe=tau_pe, tau_vis=tau_vis, dt=1.0, alpha=1.1, time_integrator="backward-euler",
                  viscoelastic_arrangement="sls", h_bead=0.1, h_far=1.0, no_slip=no_slip, formulation=formulation)
    x, y = ngs.x, ngs.y
    u_ex = ngs.CF((A * ngs.sin(math.pi * x) * ngs.cos(math.pi * y), 0.5 * A * ngs.cos(math.pi * x) * ngs.sin(math.pi * y)))
    p_ex = 0.02 * ngs.sin(math.pi * x) * ngs.sin(math.pi * y) + 0.01 * x
    w_ex = ngs.CF((0.01 * ngs.sin(math.pi * y) * x, 0.01 * ngs.cos(math.pi * x) * y * y))

    def g2(v):
        return ngs.CF(tuple(v[i].Diff(c) for i in range(2) for c in (x, y)), dims=(2, 2))

    F = ngs.Id(2) + g2(u_ex)
    Fv = F.MakeVariable()
    P = mixture_step_energy(Fv, p_ex, scene).Diff(Fv)
    f_u = -ngs.CF(tuple(P[i, 0].Diff(x) + P[i, 1].Diff(y) for i in range(2)))
    J, Finv = ngs.Det(F), ngs.Inv(F)
    flux = J * Finv * w_ex
    g_p = -(J - 1) - (flux[0].Diff(x) + flux[1].Diff(y))  # −(J−1) q + Δt JF^{-1}w·∇q  → strong −(J−1) − div
    visc = tau_vis * J * g2(w_ex) * Finv * Finv.trans
    f_w = tau_pe * J * w_ex + J * Finv.trans * ngs.CF((p_ex.Diff(x), p_ex.Diff(y))) \
        - ngs.CF(tuple(visc[i, 0].Diff(x) + visc[i, 1].Diff(y) for i in range(2)))
    rows = []
    for h in (0.25, 0.125, 0.0625):
        mesh = ngs.Mesh(unit_square.GenerateMesh(maxh=h))
        V = ngs.H1(mesh, order=5) ** 5
        src = ngs.GridFunction(V)
        src.Set(ngs.CF((f_u[0], f_u[1], g_p, f_w[0], f_w[1])))
        sc = src.components

        def source(trial, test):
            # Brinkman rows carry the factor −Δt (Δt = 1): add +f_w·w̃
            u, q, w = test["u"], test["p_pore"], test["w"]
            return (-(sc[0] * u[0] + sc[1] * u[1]) - sc[2] * q + sc[3] * w[0] + sc[4] * w[1])

        weak_w = [] if no_slip == "nitsche" else [Prescribed(0, WALLS, lambda t: 1.0, w_ex[0], field="w"),
                                                  Prescribed(1, WALLS, lambda t: 1.0, w_ex[1], field="w")]
        bc = BoundarySpec(displacement_dirichlet=(WALLS, WALLS), pressure_dirichlet=WALLS,
                          velocity_dirichlet=(WALLS, WALLS), no_slip=WALLS, wall_velocity=w_ex,
                          prescribed=[Prescribed(0, WALLS, lambda t: 1.0, u_ex[0]), Prescribed(1, WALLS, lambda t: 1.0, u_ex[1]),
                                      Prescribed(0, WALLS, lambda t: 1.0, p_ex, field="p_pore")] + weak_w)
        mesh.Curve(2)
        pb = Problem(scene, mesh, bc, extra_residual=source)
        pb.initialize()
        pb.advance(0.0, 1.0)  # one step Δt = 1; raises ConvergenceError on failure
        ew = pb.w_cf - w_ex
        egw = pb.grad_w_cf - g2(w_ex)
        eu = pb.u_cf - u_ex
        rows.append((h, math.sqrt(ngs.Integrate(ngs.InnerProduct(eu, eu), mesh, order=8)),
                     math.sqrt(ngs.Integrate(ngs.InnerProduct(ew, ew), mesh, order=8)),
                     math.sqrt(ngs.Integrate(ngs.InnerProduct(egw, egw), mesh, order=8)),
                     math.sqrt(ngs.Integrate((pb.p_pore_cf - p_ex) ** 2, mesh, order=8))))
    hs = [r[0] for r in rows]
    orders = [fitted_order(hs, [r[k] for r in rows]) for k in (1, 2, 3, 4)]
    print("Brinkman MMS", no_slip, formulation, rows, "orders (u L2, w L2, w H1, p L2):", orders)
    # w (P2) reaches its L2 order 3; u and p are capped at 2 as in the Darcy manufactured solution (P1 pressure in
    # a diffusion-type equation); the measured orders and their bounds: tests/orders.py
    for name, obs in zip(BRINKMAN_FIELDS, orders):
        assert_order(f"brinkman mms {no_slip} {formulation}: {name}", obs)


def test_bead_approaches_darcy_as_tau_vis_vanishes():
    """E_A approaches the Darcy value monotonically as τ_vis → 0.  No-slip is a singular perturbation:
    the boundary layer δ = sqrt(τ_vis/τ_pe) is unresolved on a fixed mesh, so the τ_vis → 0 limit keeps a
    gap of one element layer (3.7 % at h_bead = 0.2, 1.8 % at 0.1, 1.5 % at 0.05) that shrinks with h."""
    common = dict(LEGACY_DEFAULTS, domain_size=10.0, h_bead=0.2, h_far=2.0, hold_time=0.0, dt=0.02)  # as measured
    darcy = simulate(Scene(**common)).apparent_modulus
    gaps = [abs(simulate(Scene(tau_vis=tv, **common)).apparent_modulus - darcy) / darcy for tv in (1e-2, 1e-3, 1e-4, 1e-6)]
    print("relative E_A gap to Darcy", gaps)
    assert all(a > b for a, b in zip(gaps, gaps[1:])), gaps
    fine = dict(common, h_bead=0.1)
    darcy_fine = simulate(Scene(**fine)).apparent_modulus
    gap_fine = abs(simulate(Scene(tau_vis=1e-6, **fine)).apparent_modulus - darcy_fine) / darcy_fine
    assert gap_fine < 0.6 * gaps[-1] and gap_fine < 0.03, (gap_fine, gaps[-1])


@pytest.mark.parametrize("formulation", ["reduced", "five-field"])
def test_nitsche_walls_approach_darcy_where_strong_ones_keep_a_layer(formulation):
    """τ_vis = 1e-9 (δ = 3e-5, far below any element) on a coarse bead mesh: with w = 0 imposed strongly E_A keeps
    the gap of an unresolved layer (measured +3.87 % at h_bead 0.2); with Nitsche's terms the wall condition fades
    with τ_vis (+1.79 %: what remains is the continuous-w discretization of the Darcy flux near the bead, which
    shrinks with h; docs/model.md "No-slip").  The same form for both flows; the five-field system measured
    +3.14 % and +1.51 %.  Against the mixed Darcy run (darcy_flux = "mixed", Brinkman's space at τ_vis = 0:
    the discretization Nitsche's method tends to) the gap closes to round-off (measured 4e-7), the strong one
    does not (+2.0 %, +1.6 %; docs/model.md "Darcy flux")."""
    common = dict(LEGACY_DEFAULTS, domain_size=10.0, h_bead=0.2, h_far=2.0, hold_time=0.0, dt=0.02,
                  formulation=formulation)
    darcy = simulate(Scene(**common)).apparent_modulus
    gap = {m: simulate(Scene(**{**common, "tau_vis": 1e-9, "no_slip": m})).apparent_modulus / darcy - 1
           for m in ("strong", "nitsche")}
    print("E_A gap to Darcy at tau_vis 1e-9", gap)
    assert gap["strong"] > 0.025 and 0 < gap["nitsche"] < 0.5 * gap["strong"], gap
    mixed = simulate(Scene(**common, darcy_flux="mixed")).apparent_modulus
    gap_mixed = {m: (1 + gap[m]) * darcy / mixed - 1 for m in gap}
    print("E_A gap to the mixed Darcy run at tau_vis 1e-9", gap_mixed)
    assert abs(gap_mixed["nitsche"]) < 1e-4 and gap_mixed["strong"] > 0.01, gap_mixed


def test_brinkman_builds_w_and_darcy_does_not():
    common = dict(domain_size=10.0, h_bead=0.2, h_far=2.0, hold_time=0.0, dt=0.05)
    assert simulate(Scene(tau_vis=1e-4, **common)).stats["ndof"] > simulate(Scene(**common)).stats["ndof"]


@pytest.mark.parametrize("bad", [-1e-4, 0.0, math.inf, math.nan, "1e-4"])
def test_bad_tau_vis_rejected(bad):
    with pytest.raises(ValueError, match="tau_vis"):
        Scene(tau_vis=bad)


# ---------------------------------------------------------------------------- wall layers (issue 22 item 2)
@pytest.mark.parametrize("axisymmetric", [False, True], ids=["planar", "axisymmetric"])
def test_wall_layers_grow_rows_of_quadrilaterals_from_the_bead(axisymmetric):
    """Rows of the requested thicknesses, normal to the bead; the curved geometry is the same as without them."""
    from geometry import BEAD, axisymmetric_bead_domain, bead_domain

    rows = (0.004, 0.008, 0.016)

    def build(layers):
        if axisymmetric:
            return axisymmetric_bead_domain(10.0, 0.1, 2.0, order=2, wall_layers=layers)
        return bead_domain(10.0, 0.1, 2.0, order=2, wall_layers=layers)

    plain, layered = build(()), build(rows)
    kinds = {str(el.type) for el in layered.Elements(ngs.VOL)}
    assert "ET.QUAD" in kinds and {str(el.type) for el in plain.Elements(ngs.VOL)} == {"ET.TRIG"}
    radii = np.sort(np.unique(np.round([math.hypot(*v.point) for v in layered.vertices], 9)))
    for edge in np.cumsum(rows):  # each row's outer edge at r = 0.5 + the cumulative thickness (the rows grow from
        # the bead's polygon, so to a fraction of it: measured 2e-5 at 0.004, 6e-5 at 0.012)
        assert np.min(np.abs(radii - (0.5 + edge))) < 0.01 * edge, edge
    assert list(layered.GetMaterials()) == ["cytoplasm"]  # the rows are medium, not a new domain
    assert set(layered.GetBoundaries()) == set(plain.GetBoundaries())  # and add no interface boundary
    assert ngs.Integrate(1, layered) == pytest.approx(ngs.Integrate(1, plain), rel=1e-7)
    bead_length = [ngs.Integrate(1, m, ngs.BND, definedon=m.Boundaries(BEAD)) for m in (plain, layered)]
    assert bead_length[1] == pytest.approx(bead_length[0], rel=1e-9)
    # no element turned inside out by the curved bead edge (the first row is thicker than its bulge)
    det = ngs.Det(ngs.specialcf.JacobianMatrix(2))
    rule = ngs.IntegrationRule(ngs.QUAD, 8)
    for el in layered.Elements(ngs.VOL):
        if str(el.type) == "ET.QUAD":
            trafo = layered.GetTrafo(el)
            values = [det(trafo(ip)) for ip in rule]
            assert min(values) > 0.05 * max(values), el.nr


@pytest.mark.parametrize("bad", [(0.01, -0.01), (math.nan,), (1.0, 1.5), (0.001, 0.01)])
def test_bad_wall_layers_rejected(bad):
    """Negative, NaN, too thick in all, and a first row thinner than 1.5 × the curved bead's bulge (h²/4)."""
    from geometry import bead_domain

    with pytest.raises(ValueError, match="wall_layers="):
        bead_domain(10.0, 0.1, 2.0, order=2, wall_layers=bad)


def test_scene_wall_layers_follow_the_no_slip_layer():
    """'auto': rows from max(δ/3, h_bead²/2), growing 2×, below h_bead/2, only where WALL_LAYER_MIN_DELTA ≤ δ < h_bead."""
    from ngcyto.scene import WALL_LAYER_GROWTH, WALL_LAYER_MIN_DELTA, structure_key

    s = Scene(tau_pe=1.0, tau_vis=4e-4)  # δ = 0.02, h_bead 0.05
    rows = s.wall_layer_thicknesses
    assert rows[0] == pytest.approx(0.02 / 3, rel=1e-5) and rows[-1] < s.h_bead / 2 <= rows[-1] * WALL_LAYER_GROWTH
    # δ/3 = 0.004 under h_bead²/2 = 0.005: the first row is the thicker one
    assert Scene(tau_pe=1.0, tau_vis=0.012 ** 2, h_bead=0.1).wall_layer_thicknesses[0] == pytest.approx(0.1 ** 2 / 2)
    assert np.allclose(np.array(rows[1:]) / np.array(rows[:-1]), WALL_LAYER_GROWTH, rtol=1e-5)
    delta_min = WALL_LAYER_MIN_DELTA
    assert Scene(tau_pe=1.0).wall_layer_thicknesses == ()  # Darcy
    assert Scene(tau_pe=1.0, tau_vis=0.9 * delta_min ** 2).wall_layer_thicknesses == ()  # below reach: Nitsche alone
    assert Scene(tau_pe=1.0, tau_vis=1.1 * delta_min ** 2).wall_layer_thicknesses != ()
    assert Scene(tau_pe=1e-2, tau_vis=1e-4, h_bead=0.05).wall_layer_thicknesses == ()  # δ = 0.1 ≥ h_bead: resolved
    assert Scene(tau_pe=1.0, tau_vis=4e-4, wall_layers="none").wall_layer_thicknesses == ()
    assert Scene(tau_pe=1.0, tau_vis=4e-4, discretization="p1-stabilized").wall_layer_thicknesses == ()
    # the mesh follows δ: a Problem built for one δ is not reused for another
    assert structure_key(s) != structure_key(s.replace(tau_vis=9e-4))
    # a Darcy scene is the same whatever Brinkman's walls would be; a Brinkman scene is not
    assert Scene(no_slip="strong").identity() == Scene(no_slip="nitsche", wall_layers="none").identity()
    assert s.identity() != s.replace(no_slip="strong").identity()
    with pytest.raises(ValueError, match="wall_layers='some'"):
        Scene(wall_layers="some")


def test_wall_layers_resolve_the_layer_so_strong_and_nitsche_agree():
    """δ = 0.03 on a bead mesh of h_bead 0.1: without rows the strong condition's unresolved layer and Nitsche's
    weak one give different E_A (and viscous forces); with the rows both resolve it and agree (measured: E_A
    apart by 0.84 % without, 0.08 % with; the viscous forces by 36 % and 0.6 %)."""
    base = dict(domain_size=10.0, h_bead=0.1, h_far=2.0, hold_time=0.0, dt=0.02, formulation="reduced",
                output_times=(), tau_pe=1.0, tau_vis=1e-3)
    runs = {(m, wl): simulate(Scene(**base, no_slip=m, wall_layers=wl), compile="fast")
            for m in ("strong", "nitsche") for wl in ("none", "auto")}
    gap = {wl: abs(runs["strong", wl].apparent_modulus / runs["nitsche", wl].apparent_modulus - 1) for wl in ("none", "auto")}
    vis = {wl: abs(runs["strong", wl].series["force_viscous"][-1] / runs["nitsche", wl].series["force_viscous"][-1] - 1)
           for wl in ("none", "auto")}
    print("E_A strong vs nitsche", gap, "viscous force", vis)
    assert gap["auto"] < 0.2 * gap["none"] and gap["auto"] < 2e-3, gap
    assert vis["auto"] < 0.02 and vis["auto"] < 0.2 * vis["none"], vis
