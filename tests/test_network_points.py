"""The isotropic network held at the quadrature points (ngcyto.network_points) and the Jacobian kept across steps.

The point-held model is exact only at the state it was refreshed at, so the checks compare the problem's own
residual and Jacobian paths (which must refresh) against the direct energy, at a state the points were not built
at; and a run with each against the other.
"""
import contextlib
import math

import numpy as np
import ngsolve as ngs
import pytest

from ngcyto import Scene, simulate
from ngcyto.experiments import EXPERIMENTS
from ngcyto.materials import direction_rule, filament_direction_rule, isotropic_network_energy
from ngcyto.problem import Problem

AXI = dict(geometry="axisymmetric", network_quadrature=15, domain_size=10.0, h_bead=0.3, h_far=2.0,
           output_times=(), hold_time=0.2, dt=0.05)
PLANAR_ISO = dict(network="isotropic", network_quadrature=15, domain_size=6.0, h_bead=0.15, h_far=1.0,
                  output_times=(), hold_time=0.2, dt=0.05)


def _problem(scene, evaluation):
    exp = EXPERIMENTS[scene.experiment]
    return Problem(scene, exp.mesh(scene), exp.boundary_spec(scene), network_evaluation=evaluation)


def _loaded(pb, seed=1):
    """A deformed state with a non-zero history (not a state the points were ever evaluated at)."""
    rng = np.random.default_rng(seed)
    x = pb.gf.vec.FV().NumPy()
    n = pb.unknowns.range("u").stop
    x[:] = 0.0
    x[:n] = 0.02 * rng.standard_normal(n)
    if pb.has_history:
        h = pb.history.history_tensor.vec.FV().NumPy()
        h[:] = 0.01 * rng.standard_normal(h.size)
    return x


@pytest.mark.parametrize("threads", [False, True], ids=["sequential", "task-manager"])
@pytest.mark.parametrize("fields", [AXI, PLANAR_ISO, dict(PLANAR_ISO, formulation="five-field", tau_pe=1.0)],
                         ids=["axisymmetric", "planar-isotropic", "planar-five-field"])
def test_point_held_network_gives_the_direct_residual_and_jacobian(fields, threads):
    """Under NGSolve's TaskManager too (simulate runs there): a point-held quantity read at mapped points under it
    came out wrong once (ngcyto.network_points), which only this variant would catch."""
    scene = Scene(**fields)
    direct, points = _problem(scene, "direct"), _problem(scene, "points")
    assert points.network is not None and direct.network is None
    with (ngs.TaskManager() if threads else contextlib.nullcontext()):
        out = _residuals_and_jacobians(scene, direct, points)
    (r0, m0), (r1, m1) = out["direct"], out["points"]
    assert np.max(np.abs(r1 - r0)) <= 1e-12 * np.max(np.abs(r0))
    assert np.max(np.abs(m1 - m0)) <= 1e-12 * np.max(np.abs(m0))


def _residuals_and_jacobians(scene, direct, points):
    out = {}
    for name, pb in (("direct", direct), ("points", points)):
        pb.set_step(scene.dt)
        _loaded(pb)
        pb.residual()
        r = pb.residual.reaction.copy()
        pb.jacobian.assemble(pb.gf)
        out[name] = r, pb.a.mat.ToDense().NumPy().copy()
    return out


def test_the_model_is_exact_only_where_it_was_refreshed():
    points = _problem(Scene(**AXI), "points")
    points.set_step(AXI["dt"])
    _loaded(points)
    points.residual()
    x = points.gf.vec.FV().NumPy()
    n = points.unknowns.range("u").stop
    x[:n] *= 1.5
    points.a.Apply(points.gf.vec, points.res)
    stale = points.res.FV().NumPy().copy()
    points.residual.apply(points.res)
    assert np.max(np.abs(stale - points.res.FV().NumPy())) > 1e-6 * np.max(np.abs(points.res.FV().NumPy()))


def test_the_points_are_evaluated_once_per_state():
    pb = _problem(Scene(**AXI), "points")
    nw = pb.network
    x = _loaded(pb)
    nw.forget()
    nw.refresh(x, False)
    nw.refresh(x, False)
    assert (nw.refresh_count, nw.hessian_count) == (1, 0)
    nw.refresh(x, True)
    nw.refresh(x, True)
    assert (nw.refresh_count, nw.hessian_count) == (1, 1)
    x[0] += 1e-3
    nw.refresh(x, False)
    assert (nw.refresh_count, nw.hessian_count) == (2, 1)
    nw.refresh(x, True)
    assert nw.hessian_count == 2


def test_the_vectorized_isotropic_energy_is_the_sum_over_directions(point_mesh):
    """One matrix–vector product of all directions against the per-direction sum ½(λ − 1/α)² of Eq. 16."""
    rng = np.random.default_rng(3)
    A = rng.standard_normal((3, 3)) * 0.2
    C = np.eye(3) + A + A.T
    C[0, 2] = C[2, 0] = C[1, 2] = C[2, 1] = 0.0  # torsion free
    Cb = C / np.linalg.det(C) ** (1 / 3)
    alpha = 1.05
    for torsion_free in (False, True):
        dirs, w = filament_direction_rule(3, 15, torsion_free)
        expected = sum(0.5 * wi * (math.sqrt(np.dot(a, Cb @ a)) - 1 / alpha) ** 2 for a, wi in zip(dirs, w))
        expected -= 0.5 * sum(w) * (1 - 1 / alpha) ** 2
        energy = isotropic_network_energy(ngs.CF(tuple(C.ravel()), dims=(3, 3)), alpha, 15, torsion_free)
        got = energy(point_mesh(0.3, 0.3))
        assert got == pytest.approx(expected, rel=1e-12, abs=1e-15)
    rule = direction_rule(3, 15, torsion_free=True)
    assert rule.pairs == ((0, 0), (0, 1), (1, 1), (2, 2)) and abs(sum(rule.weights) - 3) < 1e-12


@pytest.mark.parametrize("fields", [AXI, dict(PLANAR_ISO, tau_pe=0.5)], ids=["axisymmetric", "planar-isotropic"])
def test_a_run_with_the_point_held_network_equals_the_direct_run(fields):
    scene = Scene(**fields)
    forces = {}
    for evaluation in ("direct", "points"):
        pb = _problem(scene, evaluation)
        forces[evaluation] = simulate(scene, problem=pb).force
    np.testing.assert_allclose(forces["points"], forces["direct"], rtol=1e-9,
                               atol=1e-12 * np.max(np.abs(forces["direct"])))


def test_the_jacobian_serves_several_steps_and_the_answer_stays_within_the_newton_tolerance():
    scene = Scene(**dict(AXI, hold_time=0.5))  # equal steps (a changed Δt linearizes anew)
    kept = simulate(scene)
    plain = simulate(scene.replace(jacobian_reuse=False))
    steps = kept.stats["nsteps"]
    # the predictor of a step with the Δt of the last reuses its factorization: far fewer than one per step
    assert plain.stats["linearizations"] >= steps
    assert kept.stats["linearizations"] < steps / 2
    np.testing.assert_allclose(kept.force, plain.force, rtol=1e-6, atol=1e-9 * np.max(np.abs(plain.force)))


def test_a_reused_problem_repeats_its_first_run():
    """Problem.initialize resets the point-held network (no cached state, no last Hessian): a second run of the same
    Problem is the first one again, iterations included."""
    scene = Scene(**AXI)
    pb = _problem(scene, "points")
    first, second = simulate(scene, problem=pb), simulate(scene, problem=pb)
    np.testing.assert_allclose(second.force, first.force, rtol=1e-11, atol=1e-14)
    keys = ("newton_iterations", "chord_iterations", "linearizations", "residual_evaluations")
    assert {k: second.stats[k] for k in keys} == {k: first.stats[k] for k in keys}


@pytest.mark.parametrize("kw, match", [
    (dict(network_evaluation="fast"), r"network_evaluation='fast': allowed values \('auto', 'points', 'direct'\)"),
    (dict(network_evaluation="points"), "needs the isotropic network"),
])
def test_bad_network_evaluation_is_named(kw, match):
    scene = Scene(output_times=())  # planar default: the coordinate-axis network
    exp = EXPERIMENTS[scene.experiment]
    with pytest.raises(ValueError, match=match):
        Problem(scene, exp.mesh(scene), exp.boundary_spec(scene), **kw)
