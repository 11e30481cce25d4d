"""Manufactured solutions for the coupled finite-strain Darcy system (both discretizations).

One backward-Euler step from the reference state with Δt/τ_pe = 1: the discrete
problem is the stationary system  −div P(u, p) = f,  −(J − 1) + div(J C^{-1} ∇p) = g,
with u and p prescribed on the whole boundary.  f and g are computed from the
same energy the solver differentiates (P = ∂W/∂F by AD), then differentiated in x, y.
"""
import math

import ngsolve as ngs
import pytest
from netgen.geom2d import unit_square

from conftest import fitted_order
from orders import MMS_FIELDS, assert_order
from ngcyto import BoundarySpec, Prescribed, Problem, Scene
from ngcyto.darcy import mobility
from ngcyto.formulations import mixture_step_energy

WALLS = "bottom|right|top|left"
A = 0.02


def exact():
    x, y = ngs.x, ngs.y
    u = ngs.CF((A * ngs.sin(math.pi * x) * ngs.cos(math.pi * y), 0.5 * A * ngs.cos(math.pi * x) * ngs.sin(math.pi * y)
                + A * x * y))
    p = 0.02 * ngs.sin(math.pi * x) * ngs.sin(math.pi * y) + 0.01 * x
    return u, p


def grad_xy(cf_vec, n):
    return ngs.CF(tuple(cf_vec[i].Diff(c) for i in range(n) for c in (ngs.x, ngs.y)), dims=(n, 2))


def solve(scene, maxh):
    mesh = ngs.Mesh(unit_square.GenerateMesh(maxh=maxh))
    if scene.discretization == "taylor-hood":
        mesh.Curve(2)
    u_ex, p_ex = exact()
    grad_u_ex = grad_xy(u_ex, 2)
    F_ex = ngs.Id(2) + grad_u_ex
    Fv = F_ex.MakeVariable()
    P_ex = mixture_step_energy(Fv, p_ex, scene).Diff(Fv)
    f = -ngs.CF(tuple(P_ex[i, 0].Diff(ngs.x) + P_ex[i, 1].Diff(ngs.y) for i in range(2)))
    flux = mobility(F_ex) * ngs.CF((p_ex.Diff(ngs.x), p_ex.Diff(ngs.y)))
    g = -(ngs.Det(F_ex) - 1) + (flux[0].Diff(ngs.x) + flux[1].Diff(ngs.y))

    # evaluating the differentiated AD tree at every Newton iteration is slow:
    # interpolate the sources once into order-5 functions (error O(h^6), far below the FE error)
    V = ngs.H1(mesh, order=5) ** 3
    src = ngs.GridFunction(V)
    with ngs.TaskManager():
        src.Set(ngs.CF((f[0], f[1], g)))

    def source(trial, test):
        v, q = test["u"], test["p_pore"]
        return -(src.components[0] * v[0] + src.components[1] * v[1]) - src.components[2] * q

    bc = BoundarySpec(displacement_dirichlet=(WALLS, WALLS), pressure_dirichlet=WALLS,
                      prescribed=[Prescribed(0, WALLS, lambda t: 1.0, u_ex[0]),
                                  Prescribed(1, WALLS, lambda t: 1.0, u_ex[1]),
                                  Prescribed(0, WALLS, lambda t: 1.0, p_ex, field="p_pore")])
    pb = Problem(scene, mesh, bc, extra_residual=source)
    pb.initialize()
    pb.advance(0.0, 1.0)  # one step Δt = 1; raises ConvergenceError on failure
    e = pb.u_cf - u_ex
    eg = ngs.grad(pb.unknowns.current["u"]) - grad_u_ex
    order = 8
    return (maxh,
            math.sqrt(ngs.Integrate(ngs.InnerProduct(e, e), mesh, order=order)),
            math.sqrt(ngs.Integrate(ngs.InnerProduct(eg, eg), mesh, order=order)),
            math.sqrt(ngs.Integrate((pb.p_pore_cf - p_ex) ** 2, mesh, order=order)))


SCENE = dict(tau_ve=math.inf, tau_pe=1.0, dt=1.0, alpha=1.1, time_integrator="backward-euler",
             viscoelastic_arrangement="sls", h_bead=0.1, h_far=1.0)


@pytest.mark.parametrize("disc,meshes", [
    # P2/P1 with a pore-pressure diffusion equation: the P1 pressure's H^-1 error is only O(h^2),
    # which caps the displacement L2 rate at 2 (unlike Stokes, where it would be 3); rates: tests/orders.py
    ("taylor-hood", (0.25, 0.125, 0.0625)),
    ("p1-stabilized", (0.125, 0.0625, 0.03125)),
])
@pytest.mark.slow
def test_manufactured_solution_orders(disc, meshes):
    scene = Scene(discretization=disc, **SCENE)
    with ngs.TaskManager():
        rows = [solve(scene, h) for h in meshes]
    hs = [r[0] for r in rows]
    observed = [fitted_order(hs, [r[k] for r in rows]) for k in (1, 2, 3)]
    print(disc, rows, "orders (u L2, u H1, p L2):", observed)
    for name, obs in zip(MMS_FIELDS, observed):
        assert_order(f"mms {disc}: {name}", obs)  # the theory's rates: tests/orders.py
