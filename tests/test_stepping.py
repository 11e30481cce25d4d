"""Adaptive time steps (dt = "adaptive"): must-points, growth through the hold, accuracy against a
fine fixed-step reference, tolerance response, and E_A with non-uniform steps."""
import numpy as np
import ngsolve as ngs
import pytest

from ngcyto import Scene, simulate
from ngcyto.observables import apparent_modulus

TINY = dict(domain_size=20.0, h_bead=0.25, h_far=5.0, hold_time=0.5, viscoelastic_weight="exact-linear",
            output_times=(0.15,))


@pytest.fixture(scope="module")
def reference():
    return simulate(Scene(tau_ve=1.0, tau_pe=1.0, dt=0.0025, **TINY), compile="fast")


@pytest.fixture(scope="module")
def adaptive():
    return {tol: simulate(Scene(tau_ve=1.0, tau_pe=1.0, dt="adaptive", dt_tolerance=tol, **TINY), compile="fast")
            for tol in (1e-2, 1e-3)}


def test_must_points_and_growth(adaptive):
    r = adaptive[1e-3]
    t = r.time
    for must in (0.1, 0.15, 0.6):
        assert np.min(np.abs(t - must)) < 1e-12, must
    assert t[r.loading_end] == pytest.approx(0.1, abs=1e-12)
    steps = np.diff(t)
    assert np.all(steps[: r.loading_end] <= 0.1 / 10 + 1e-15)  # the Eq. 45 cap: ≥ 10 loading steps
    hold = steps[r.loading_end:]
    assert hold[-1] > 4 * hold[0]  # steps grow as the relaxation flattens out
    assert r.stats["nsteps"] < 60  # against 240 fixed steps of the reference


def test_adaptive_matches_a_fine_reference_and_tightens_with_the_tolerance(reference, adaptive):
    def err(r):
        e_ea = abs(r.apparent_modulus / reference.apparent_modulus - 1)
        f_ref = np.interp(r.time, reference.time, reference.force)
        e_f = np.max(np.abs(r.force - f_ref)) / np.max(np.abs(reference.force))
        return e_ea, e_f

    e_loose, e_tight = err(adaptive[1e-2]), err(adaptive[1e-3])
    assert e_tight[0] < 3e-3 and e_tight[1] < 3e-3, e_tight
    assert e_tight[1] < e_loose[1]
    assert adaptive[1e-3].stats["nsteps"] > adaptive[1e-2].stats["nsteps"]


def test_weighted_apparent_modulus():
    x = np.linspace(0, 0.1, 11)
    f = 0.5 * x + 0.3 * x**2
    uniform = apparent_modulus(x, f, 10)
    slopes = np.diff(f[1:]) / np.diff(x[1:])
    assert uniform == pytest.approx(np.mean(slopes), rel=1e-12)  # Eq. 45 for uniform steps
    # refining the start of the loading changes an unweighted mean but not the weighted one
    xr = np.concatenate([np.linspace(0, 0.05, 51), np.linspace(0.05, 0.1, 6)[1:]])
    fr = 0.5 * xr + 0.3 * xr**2
    assert apparent_modulus(xr, fr, len(xr) - 1) == pytest.approx(uniform, rel=1e-12)


def test_bad_dt_is_rejected():
    with pytest.raises(ValueError, match="dt='adaptiv': allowed 'paper', 'adaptive' or a positive number"):
        Scene(dt="adaptiv")
    with pytest.raises(ValueError, match=r"dt_tolerance=0.0: allowed range \(0, 0.1\]"):
        Scene(dt="adaptive", dt_tolerance=0.0)


def test_tangent_predictor_same_answer_fewer_iterations(monkeypatch):
    from ngcyto.experiments import EXPERIMENTS
    from ngcyto.problem import Problem

    sc = Scene(tau_ve=1.0, tau_pe=1.0, dt=0.01, **dict(TINY, hold_time=0.1))

    def run(across_steps: bool):
        exp = EXPERIMENTS[sc.experiment]
        return simulate(sc, compile="fast", problem=Problem(sc, exp.mesh(sc), exp.boundary_spec(sc),
                                                             jacobian_across_steps=across_steps))

    def iterations(r):
        return r.stats["newton_iterations"] + r.stats["chord_iterations"]

    # one linearization a step (the policy this was measured with): the predictor's saves linearized iterations
    # (measured 10 against 30); with the factorization kept across steps (the default) both runs linearize alike and the
    # predictor saves iterations overall (measured 89 against 119, 0.75×)
    with_pred, with_pred_kept = run(False), run(True)
    with monkeypatch.context() as m:  # the plain start, built here: the old state with the boundary values moved
        m.setattr(Problem, "predict", lambda self, t1, t0=None: self.set_time(t1))
        without, without_kept = run(False), run(True)
    np.testing.assert_allclose(with_pred.force, without.force, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(with_pred_kept.force, without_kept.force, rtol=1e-6, atol=1e-12)
    assert with_pred.stats["newton_iterations"] < 0.7 * without.stats["newton_iterations"]
    assert iterations(with_pred_kept) < 0.8 * iterations(without_kept)
    # near tau_ve -> 0 with dt >> tau_ve the plain start stalls; the predictor converges without halving
    fast = simulate(sc.replace(tau_ve=1e-4, viscoelastic_weight="exact-linear"), compile="fast")
    assert fast.stats["step_halvings"] == 0 and fast.stats["newton_iterations"] <= 2 * fast.stats["nsteps"]


def test_unresolvable_jump_stops_with_a_named_error_instead_of_hanging():
    from ngcyto.stepping import AdaptiveSteps, StepSizeError

    steps = AdaptiveSteps(Scene(dt="adaptive", hold_time=1.0), 0.1, 1.1)
    steps.start(0.0, {"force": 0.0})
    t, n = 0.0, 0
    with pytest.raises(StepSizeError, match="raise dt_tolerance"):
        while n < 10_000:  # a force that jumps at t = 0.05 whatever the step: no step size resolves it
            t1 = steps.propose(t)
            if steps.judge(t, t1, {"force": 0.0 if t1 < 0.05 else 1.0}):
                t = t1
            n += 1
    assert n < 200  # it stopped, and quickly (the old controller shrank dt towards 0 for ever)


def test_reused_jacobian_same_answer_fewer_linearizations(monkeypatch):
    """Chord steps with the factorization at hand (Problem.newton, jacobian_reuse) reach the same
    tolerance with far fewer linearizations; a chord step that contracts too little is undone."""
    from ngcyto import newton as newton_mod

    sc = Scene(tau_ve=1.0, tau_pe=1.0, dt=0.01, **dict(TINY, hold_time=0.1))
    chord = simulate(sc, compile="fast")
    plain = simulate(sc, compile="fast", jacobian_reuse=False)
    np.testing.assert_allclose(chord.force, plain.force, rtol=1e-6, atol=1e-12)
    assert plain.stats.get("chord_iterations", 0) == 0
    assert chord.stats["chord_iterations"] > chord.stats["nsteps"]
    assert chord.stats["newton_iterations"] < 0.5 * plain.stats["newton_iterations"]
    # no chord step can contract 1e30-fold: each is undone and a full iteration follows from the same state,
    # unless it already meets the tolerance (then it ends the solve: at most one such step per solve)
    monkeypatch.setattr(newton_mod, "CHORD_CONTRACTION", 1e30)
    strict = simulate(sc, compile="fast")
    kept = strict.stats["chord_iterations"] - strict.stats["chord_rejections"]
    assert strict.stats["chord_rejections"] > 0 and 0 <= kept <= strict.stats["predictor_solves"]
    assert strict.stats["newton_iterations"] <= plain.stats["newton_iterations"]
    np.testing.assert_allclose(strict.force, plain.force, rtol=1e-9, atol=1e-14)


@pytest.mark.parametrize("discretization,default,points", [("taylor-hood", 4, 6), ("p1-stabilized", 2, 3)])
def test_quadrature_degree_sets_the_rule_and_barely_moves_E_A(discretization, default, points):
    """The default volume quadrature is degree 2·order_u; the old one (4·order_u, 25 / 6 points) gives the
    same bead forces to far below the discretization error (docs/performance.md "Quadrature")."""
    from ngcyto.problem import Problem

    kept = {}
    sc = Scene(tau_ve=1.0, tau_pe=1.0, dt=0.01, discretization=discretization, **dict(TINY, hold_time=0.05))
    new = simulate(sc, compile="fast", callback=lambda pb, t: kept.setdefault("pb", pb))
    pb = kept["pb"]
    assert isinstance(pb, Problem) and pb.quadrature_degree == default
    rules = pb.irs.GetIntegrationRules()
    assert len(rules[ngs.TRIG].points) == points
    old = simulate(sc.replace(quadrature_degree=2 * default), compile="fast")
    np.testing.assert_allclose(new.force, old.force, rtol=1e-4, atol=1e-9)
    assert new.apparent_modulus == pytest.approx(old.apparent_modulus, rel=1e-4)


def test_round_off_floor_is_accepted_but_a_stall_is_not():
    """A residual that stops decreasing within 100 × the tolerance is at round-off (the axisymmetric bead at
    L = 100 sat at 1.3–1.9e-12 against atol 1e-12 and failed every hold step of regime I before); one that stalls
    far above it is a failure and still reported."""
    from ngcyto.newton import at_round_off_floor

    assert at_round_off_floor([2.4e-12, 1.7e-12, 1.6e-12, 1.4e-12], tol=1e-12)
    assert not at_round_off_floor([1e-6, 1e-6, 1e-6, 1e-6], tol=1e-12)  # a stall: not round-off
    assert not at_round_off_floor([1e-9, 1e-10, 1e-11, 2e-12], tol=1e-12)  # still converging fast
    assert not at_round_off_floor([1.6e-12, 1.5e-12], tol=1e-12)  # too few iterations to tell


def test_a_run_remembers_its_round_off_floor(monkeypatch):
    """The axisymmetric bead at L = 100 (residual floor ~3e-12 above atol 1e-12): once a solve has stopped at the
    floor, later steps accept a residual below twice it instead of spending three more linearizations to see it
    again — the same E_A (both runs meet the floor) with far fewer Newton iterations; and a second run of the same
    Problem starts without the floor, so it repeats the first run's iterations."""
    import ngcyto.newton
    from ngcyto.experiments import EXPERIMENTS
    from ngcyto.problem import Problem

    scene = Scene(geometry="axisymmetric", network_quadrature=11, h_bead=0.3, h_far=10.0, hold_time=0.1,
                  output_times=(), compile="fast")
    exp = EXPERIMENTS[scene.experiment]
    pb = Problem(scene, exp.mesh(scene), exp.boundary_spec(scene))
    fast = simulate(scene, problem=pb)
    again = simulate(scene, problem=pb)
    monkeypatch.setattr(ngcyto.newton, "FLOOR_MARGIN", 0.0)  # forget the floor: every solve waits to meet it
    slow = simulate(scene, problem=pb)
    assert fast.stats["round_off_stops"] >= 1
    assert fast.stats["newton_iterations"] <= 0.5 * slow.stats["newton_iterations"], (fast.stats, slow.stats)
    assert fast.apparent_modulus == pytest.approx(slow.apparent_modulus, rel=1e-8)
    # the same iterations again (the floor was not inherited); the numbers to round-off (a refactorization in place
    # is not bitwise the first factorization)
    assert {k: again.stats[k] for k in ("newton_iterations", "chord_iterations", "round_off_stops", "nsteps")} == \
        {k: fast.stats[k] for k in ("newton_iterations", "chord_iterations", "round_off_stops", "nsteps")}
    assert again.apparent_modulus == pytest.approx(fast.apparent_modulus, rel=1e-12)
