"""Bead-pull consistency checks on coarse meshes."""
import math

import numpy as np
import pytest

from conftest import fitted_order
from orders import assert_order
from ngcyto import Scene, simulate
from ngcyto.scene import LEGACY_DEFAULTS

COARSE = dict(domain_size=10.0, h_bead=0.2, h_far=2.0, hold_time=0.05, dt=0.02)
SYM = dict(domain_size=10.0, h_bead=0.1, h_far=1.0, hold_time=0.05, dt=0.02)


def test_half_and_full_domain_agree():
    half = simulate(Scene(symmetric=True, **SYM))
    full = simulate(Scene(symmetric=False, **SYM))
    # different (unstructured) meshes of the same problem: agreement to discretization error,
    # which is dominated by the far field (h_far = 2 gives ~5 %, h_far = 1 below 1 %)
    for key in ("force", "force_reaction"):
        a, b = getattr(half, key), getattr(full, key)
        assert np.abs(a - b).max() < 0.02 * np.abs(b).max(), key
    assert half.stats["ndof"] < 0.7 * full.stats["ndof"]


@pytest.mark.parametrize("tau_pe", [1.0, math.inf])
def test_traction_free_outer_boundary_gives_zero_force(tau_pe):
    """docs/model.md, note 11: with a traction-free outer boundary the rigid translation solves
    everything exactly, so the force on the bead is zero to solver tolerance."""
    r = simulate(Scene(outer_boundary="traction-free", tau_pe=tau_pe, **COARSE), diagnostics=True)
    clamped = simulate(Scene(tau_pe=tau_pe, **COARSE), diagnostics=True)
    scale = np.abs(clamped.force_reaction).max()
    for key in ("force", "force_reaction", "force_traction"):
        assert np.abs(getattr(r, key)).max() < 1e-8 * max(scale, 1e-3) + 1e-12, key


def test_reaction_and_traction_agree_as_refined():
    """The residual reaction and the boundary integral of the total traction are the same
    mixture force; their gap shrinks with h.  The paper's φ-weighted F is a different quantity."""
    gaps, ratios = [], []
    for h in (0.1, 0.05, 0.025):
        r = simulate(Scene(**{**LEGACY_DEFAULTS, "h_bead": h, "domain_size": 10.0, "h_far": 2.0, "hold_time": 0.0,
                              "dt": 0.02}), diagnostics=True)  # the plain-graded mesh whose gaps were measured
        i = r.loading_end
        gaps.append(abs(r.force_traction[i] - r.force_reaction[i]) / abs(r.force_reaction[i]))
        ratios.append(r.force[i] / r.force_reaction[i])
    print("traction/reaction gaps", gaps, "F/reaction", ratios)
    assert gaps[-1] < gaps[0] / 4
    assert gaps[-1] < 0.01
    assert all(0.3 < q < 0.8 for q in ratios)  # F (Eqs. 42-43) is about half the mixture force


def test_p1_stabilized_approaches_taylor_hood():
    """The E_A difference between P1-stabilized and Taylor–Hood shrinks under uniform refinement
    (h_bead and h_far together: with a fixed far field the coarse P1 far field dominates).

    Run where the continuum problem is elliptic (α = 1.1, Δx = 0.02): at α = 1.012, Δx = 0.1
    filaments near the bead are compressed below their natural length 1/α and the network
    loses ellipticity (docs/model.md, note 14), so E_A converges slowly for *both* discretizations."""
    diffs = []
    for h in (0.2, 0.1, 0.05):
        common = dict(h_bead=h, domain_size=10.0, h_far=10 * h, hold_time=0.0, dt=0.005, alpha=1.1, displacement=0.02)
        th = simulate(Scene(discretization="taylor-hood", **common)).apparent_modulus
        p1 = simulate(Scene(discretization="p1-stabilized", **common)).apparent_modulus
        diffs.append(abs(p1 - th) / th)
    print("P1 vs TH relative E_A differences", diffs)
    # Brezzi–Pitkäranta-stabilized P1/P1 converges at first order in the pressure (and in the stress of
    # P1 u), and F_pore is the pressure on the bead: order 1 expected, measured 1.11 (0.13, 0.063, 0.030).
    # (Before the stabilization acted on the pressure increment it added a Laplacian per step and
    # this comparison showed a spurious 1.7.)
    assert diffs[0] > diffs[1] > diffs[2], diffs
    assert_order("bead p1 against taylor-hood: E_A", fitted_order((0.2, 0.1, 0.05), diffs))


def test_force_is_positive_resistance_and_relaxes():
    r = simulate(Scene(**COARSE))
    i = r.loading_end
    assert r.force[i] > 0 and r.force_skeleton[i] > 0 and r.force_pore[i] > 0
    assert r.force[-1] < r.force[i]  # regime V relaxes during the hold
    assert r.apparent_modulus > 0
    assert np.allclose(r.force, r.force_skeleton + r.force_pore)


def test_newton_failure_halves_then_raises_with_state_saved(tmp_path):
    from ngcyto import ConvergenceError
    scene = Scene(newton_max_iterations=1, newton_rtol=1e-14, newton_atol=1e-20, max_step_halvings=2, **COARSE)
    with pytest.raises(ConvergenceError) as info:
        simulate(scene, vtk_dir=str(tmp_path))
    err = info.value
    assert err.time == 0.0 and err.dt == pytest.approx(0.02 / 4)  # two halvings of the first step
    assert len(err.residuals) >= 2 and all(np.isfinite(err.residuals))
    assert "t=0" in str(err) and "dt=" in str(err)
    saved = np.load(err.state_file)
    assert saved["state"].shape[0] > 0 and "tau_ve" in str(saved["scene_toml"])


@pytest.mark.parametrize("modulus", ["eq38", "filament"])
def test_p1_stabilization_at_alpha_one_is_finite(modulus):
    """μ_e of Eq. 38 vanishes at α = 1 (docs/model.md, note 5): the floored modulus keeps Eq. 37 finite."""
    r = simulate(Scene(alpha=1.0, discretization="p1-stabilized", stabilization_modulus=modulus,
                       **dict(COARSE, hold_time=0.0)))
    assert np.all(np.isfinite(r.force)) and r.apparent_modulus > 0


@pytest.mark.parametrize("arrangement", ["maxwell", "sls"])
def test_elastic_scenes_build_no_history_and_run(arrangement):
    """τ_ve = ∞: no history variables; the force is that of the stiffness k Ψ_hyp."""
    from ngcyto.experiments import BeadPull
    from ngcyto import Problem
    scene = Scene(tau_ve=math.inf, viscoelastic_arrangement=arrangement,
                  **dict(COARSE, hold_time=0.04))
    exp = BeadPull()
    assert not Problem(scene, exp.mesh(scene), exp.boundary_spec(scene)).has_history
    r = simulate(scene)
    assert np.all(np.isfinite(r.force)) and r.apparent_modulus > 0
    # elastic with τ_pe = 1: the hold relaxes only through the pore fluid
    assert r.force_skeleton[-1] > 0.8 * r.force_skeleton[r.loading_end]


def test_layer_refinement_resolves_the_shear_line():
    """Elements along y = a (the line tangent to the top of the bead) are finer than those
    beside it, and follow h_bead + rate·|x|; rate 0 is Netgen's plain grading."""
    from geometry import bead_domain
    import ngsolve as ngs

    def size_at(mesh, x, y):
        h = ngs.GridFunction(ngs.L2(mesh, order=0))
        h.Set(ngs.specialcf.mesh_size)
        return float(h(mesh(x, y)))

    plain = bead_domain(20.0, 0.1, 5.0, layer_refinement=0.0)
    layered = bead_domain(20.0, 0.1, 5.0, layer_refinement=0.1)
    for x in (2.0, 5.0):
        on_line = size_at(layered, x, 0.5)
        # specialcf.mesh_size is the element diameter, about 1.3x Netgen's target size here
        assert on_line < 2.0 * (0.1 + 0.1 * x), (x, on_line)
        assert on_line < 0.6 * size_at(plain, x, 0.5)
        assert size_at(layered, x, 3.0) > 2 * on_line
    with pytest.raises(ValueError, match="layer_refinement"):
        bead_domain(20.0, 0.1, 5.0, layer_refinement=-1.0)


def test_residual_skeleton_force_converges_faster_than_boundary_integral():
    """Eq. 42's F_sk from the residual functional (``force_skeleton``) and from the boundary
    integral (``force_skeleton_integral``) are the same quantity: their gap closes under
    refinement, and the residual form moves much less between meshes (drained scene, where F
    is all skeleton; layer-refined meshes as in the presets — on the plain grading the residual
    form still moves 0.6 % from h_bead 0.2 to 0.1)."""
    vals = {"force_skeleton": [], "force_skeleton_integral": []}
    for h in (0.2, 0.1, 0.05):
        r = simulate(Scene(tau_ve=200.0, tau_pe=1e-4, h_bead=h, domain_size=10.0, h_far=2.0,
                           layer_refinement=0.1, hold_time=0.0, dt=0.02), diagnostics=True)
        for k in vals:
            vals[k].append(getattr(r, k)[r.loading_end])
    res, bnd = (np.asarray(vals[k]) for k in ("force_skeleton", "force_skeleton_integral"))
    print("residual", res, "boundary integral", bnd)
    gaps = np.abs(bnd - res) / np.abs(res)
    assert gaps[-1] < gaps[0] / 2
    moves_res = np.abs(np.diff(res)) / np.abs(res[-1])
    moves_bnd = np.abs(np.diff(bnd)) / np.abs(res[-1])
    assert moves_res.max() < 0.005
    assert moves_res.max() < moves_bnd.max() / 3


def _pardiso_installed() -> bool:
    import importlib.metadata

    try:
        importlib.metadata.distribution("mkl")
        return True
    except importlib.metadata.PackageNotFoundError:
        return False


SOLVERS = ["umfpack", pytest.param("pardiso", marks=pytest.mark.skipif(not _pardiso_installed(),
                                                                         reason="MKL not installed (pip install mkl)"))]


@pytest.mark.parametrize("linear_solver", SOLVERS)
def test_refactorization_in_place_equals_a_fresh_factorization(monkeypatch, linear_solver):
    """The Jacobian is refactored with ``Update()`` (symbolic analysis kept) while its pattern is the
    same; the run must equal one that builds a new factorization every Newton iteration."""
    from ngcyto.newton import Jacobian, factorize

    def fresh_factor(self):
        self._inv, self.valid = factorize(self.a.mat, self.freedofs, self.linear_solver), True
        return self._inv

    scene = Scene(**COARSE)
    reused = simulate(scene, linear_solver=linear_solver)
    monkeypatch.setattr(Jacobian, "factor", fresh_factor)
    fresh = simulate(scene, linear_solver=linear_solver)
    assert reused.stats["newton_iterations"] == fresh.stats["newton_iterations"]
    np.testing.assert_allclose(reused.force, fresh.force, rtol=1e-9, atol=1e-14)


@pytest.mark.skipif(not _pardiso_installed(), reason="MKL not installed (pip install mkl)")
def test_pardiso_runs_without_the_refinement_steps_and_gives_the_same_run(monkeypatch):
    """PARDISO factorizes with :data:`ngcyto.newton.PARDISO_FLAGS` (no iterative refinement where no pivot was
    perturbed: MKL's own default), and the run equals one with NGSolve's 16 refinement steps to Newton's tolerance."""
    from ngcyto import newton
    from ngcyto.newton import Jacobian

    seen = []
    factor = Jacobian.factor

    def spy(self):
        inv = factor(self)
        seen.append(int(inv._params[7]))  # MKL PARDISO's iparm[7]: the most refinement steps a solve may take
        return inv

    monkeypatch.setattr(Jacobian, "factor", spy)
    scene = Scene(**COARSE, tau_pe=1.0, linear_solver="pardiso")
    ours = simulate(scene)
    assert seen and set(seen) == {0}
    monkeypatch.setattr(newton, "PARDISO_FLAGS", {"refinement": 16})
    seen.clear()
    refined = simulate(scene)
    assert set(seen) == {16}
    assert ours.stats["newton_iterations"] == refined.stats["newton_iterations"]
    np.testing.assert_allclose(ours.force, refined.force, rtol=1e-8, atol=1e-13)


def test_auto_picks_pardiso_exactly_when_mkl_is_installed():
    """``linear_solver="auto"``: PARDISO when NGSolve can load MKL (the ``mkl`` wheel), else UMFPACK.
    (Until 2026-12-16 the probe factorized a matrix with no free DOF, which PARDISO rejects, so "auto"
    never chose it.)"""
    from ngcyto.solvers import resolve_linear_solver

    assert resolve_linear_solver("auto") == ("pardiso" if _pardiso_installed() else "umfpack")


@pytest.mark.skipif(not _pardiso_installed(), reason="MKL not installed (pip install mkl)")
def test_pardiso_and_umfpack_give_the_same_run():
    scene = Scene(**COARSE)
    a, b = (simulate(scene, linear_solver=ls) for ls in ("umfpack", "pardiso"))
    assert a.stats["newton_iterations"] == b.stats["newton_iterations"]
    np.testing.assert_allclose(a.force, b.force, rtol=1e-8, atol=1e-13)
    assert b.apparent_modulus == pytest.approx(a.apparent_modulus, rel=1e-8)


def test_unknown_linear_solver_is_a_named_error():
    with pytest.raises(ValueError, match="linear_solver='mumps'"):
        simulate(Scene(**COARSE), linear_solver="mumps")
