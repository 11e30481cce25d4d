"""The paper's seven-field system (``formulation="seven-field"``, Eqs. 36a–e, 37) and the five-field one (the
same with Darcy's w eliminated) against the reduced one.

They are further discretizations of the same model: each must linearize to the derivative of its residual,
converge to Terzaghi's solution, approach the reduced form under refinement on the bead pull, and build
exactly the extra unknowns it claims.
"""
import math

import numpy as np
import pytest

from ngcyto import Scene, simulate, terzaghi
from ngcyto.scene import LEGACY_DEFAULTS
from ngcyto.experiments import EXPERIMENTS
from ngcyto.problem import Problem

from conftest import fitted_order
from orders import assert_order
from test_terzaghi import MESHES, TIMES, base_scene, pressure_profile

# the 0.2 default numerics (reduced form unless a test names another, plain grading) these tests compare on
BEAD = dict({k: v for k, v in LEGACY_DEFAULTS.items() if k != "formulation"}, domain_size=10.0, h_far=1.0, hold_time=0.0, output_times=(), dt=0.02)


def test_scene_rejects_the_volume_change_systems_where_they_do_not_apply():
    with pytest.raises(ValueError, match="formulation='seven-field'.*tau_pe=inf"):
        Scene(formulation="seven-field", tau_pe=math.inf)
    with pytest.raises(ValueError, match="formulation='five-field'.*tau_pe=inf"):
        Scene(formulation="five-field", tau_pe=math.inf)
    with pytest.raises(ValueError, match="formulation='five-field' needs discretization='taylor-hood'"):
        Scene(formulation="five-field", discretization="p1-stabilized")
    with pytest.raises(ValueError, match="formulation='seven-field'.*Brinkman"):
        Scene(formulation="seven-field", tau_vis=1e-4)
    assert Scene(formulation="five-field", tau_vis=1e-4).has_brinkman  # w is the five-field system's sixth unknown
    with pytest.raises(ValueError, match="formulation='seven'.*allowed values"):
        Scene(formulation="seven")


def test_pinned_pressure_level_is_refused_for_the_seven_field_system():
    sc = Scene(formulation="seven-field", **BEAD, h_bead=0.2)
    exp = EXPERIMENTS[sc.experiment]
    with pytest.raises(ValueError, match="pressure_level='shift' with formulation='seven-field'"):
        Problem(sc.replace(pressure_level="shift"), exp.mesh(sc), exp.boundary_spec(sc))


CASES = [("seven-field", "taylor-hood"), ("seven-field", "p1-stabilized"), ("five-field", "taylor-hood")]


@pytest.mark.parametrize("experiment", ["bead-pull", "confined-compression"])
@pytest.mark.parametrize("formulation, discretization", CASES)
def test_linearization_is_the_derivative_of_the_residual(experiment, discretization, formulation):
    """AssembleLinearization against central differences of Apply at a loaded state with history (the bead
    pull: the mean-zero multiplier; confined compression: the drained-boundary flux of Eq. 36c)."""
    kw = dict(BEAD, h_bead=0.2) if experiment == "bead-pull" else dict(h_bead=0.25, h_far=1.0, load=1e-2,
                                                                        hold_time=0.05, dt=0.01, output_times=())
    sc = Scene(experiment=experiment, formulation=formulation, discretization=discretization, tau_ve=1.0, **kw)
    exp = EXPERIMENTS[sc.experiment]
    pb = Problem(sc, exp.mesh(sc), exp.boundary_spec(sc))
    simulate(sc, problem=pb)
    pb.set_step(0.01)  # the state of the last step as old state, a new step's weights
    rng = np.random.default_rng(1)
    x = pb.gf.vec.FV().NumPy()
    x += 1e-3 * np.max(np.abs(x)) * rng.standard_normal(x.size)
    pb.a.AssembleLinearization(pb.gf.vec)
    dx = rng.standard_normal(x.size)
    jd = pb.gf.vec.CreateVector()
    v = pb.gf.vec.CreateVector()
    v.FV().NumPy()[:] = dx
    jd.data = pb.a.mat * v
    eps = 1e-6
    r = []
    for sgn in (1, -1):
        x += sgn * eps * dx
        out = pb.gf.vec.CreateVector()
        pb.a.Apply(pb.gf.vec, out)
        r.append(out.FV().NumPy().copy())
        x -= sgn * eps * dx
    fd = (r[0] - r[1]) / (2 * eps)
    err = np.linalg.norm(fd - jd.FV().NumPy()) / np.linalg.norm(fd)
    assert err < 1e-6, err


@pytest.fixture(scope="module")
def terzaghi_runs():
    runs = {}
    for form, disc in CASES:
        for h, dt in MESHES:
            sc = base_scene(h, dt, formulation=form, discretization=disc)
            runs[(form, disc, h)] = pressure_profile(sc, h, dt)
    return runs


@pytest.mark.parametrize("formulation, discretization", CASES)
def test_converges_to_terzaghi(terzaghi_runs, discretization, formulation):
    """Settlement within 2 % and pore pressure within 1 % of the series at h = 0.05, both falling on h 0.2, 0.1,
    0.05 at the orders of tests/orders.py.

    (The reduced form: 0.4 % and 0.5 %, tests/test_terzaghi.py; the seven-field system's drained top drains
    through the projected w of Eq. 36e.)"""
    s_err, p_err = [], []
    for h, _ in MESHES:
        r, samples = terzaghi_runs[(formulation, discretization, h)]
        sc = r.scene
        s_inf = sc.load * sc.column_height / terzaghi.constrained_modulus(sc)
        s_err.append(np.abs(r.settlement - terzaghi.settlement(r.time, sc))[1:].max() / s_inf)
        ys = np.linspace(0.0, sc.column_height * 0.999, 21)
        p_err.append(max(np.abs(samples[T] - terzaghi.pore_pressure(ys, T, sc)).max() / sc.load for T in TIMES))
    assert s_err[-1] < 0.02 and s_err[0] > s_err[1] > s_err[2], s_err
    assert p_err[-1] < 0.01 and p_err[0] > p_err[1] > p_err[2], p_err
    hs = [h for h, _ in MESHES]
    assert_order(f"terzaghi {formulation} {discretization}: settlement", fitted_order(hs, s_err))
    assert_order(f"terzaghi {formulation} {discretization}: pore pressure", fitted_order(hs, p_err))


@pytest.mark.slow
@pytest.mark.parametrize("formulation", ["seven-field", "five-field"])
def test_approaches_the_reduced_form_on_refinement(formulation):
    """Same model, two discretizations: the E_A gap shrinks with h on h_bead 0.1, 0.07, 0.05 at the order of
    tests/orders.py (seven-field: 2.1 % → 0.6 %; on a coarser mesh still, h_bead 0.2, it is −1.5 %: not yet
    asymptotic, so not one of the three); the seven-field system's mean-zero multiplier is 0 at the solution (its
    column sits on the left null vector of the Jacobian: consistent, not a source)."""
    gaps, sizes = [], (0.1, 0.07, 0.05)
    for h in sizes:
        mesh = dict(BEAD, h_bead=h, h_far=10 * h)
        red = simulate(Scene(formulation="reduced", **mesh))
        kept = {}
        sev = simulate(Scene(formulation=formulation, **mesh), callback=lambda pb, t: kept.setdefault("pb", pb))
        gaps.append(abs(sev.apparent_modulus / red.apparent_modulus - 1))
        pb = kept["pb"]
        if formulation == "seven-field":
            assert pb.pressure_level == "multiplier"
            x = pb.gf.vec.FV().NumPy()
            p = x[pb.unknowns.range("p_pore")]
            assert abs(x[-1]) < 1e-8 * np.abs(p).max()
        assert np.all(np.abs(sev.force - red.force) < 0.1 * np.abs(red.force).max())
    # the gap is the two forms' discretization errors together; it falls with h for both (five-field: 2.7 % →
    # 1.0 %, larger: it removes the reduced form's pore-shell stiffening, docs/performance.md "Quality presets")
    print(formulation, "gaps", gaps)
    assert gaps[0] > gaps[1] > gaps[2], gaps
    assert_order(f"bead {formulation} against reduced: E_A", fitted_order(sizes, gaps))
    if formulation == "seven-field":
        assert gaps[-1] < 0.01, gaps


@pytest.mark.parametrize("discretization", ["taylor-hood", "p1-stabilized"])
def test_builds_p_volume_change_and_velocity_on_the_vertices(discretization):
    sc = Scene(h_bead=0.2, discretization=discretization, formulation="reduced", **BEAD)
    exp = EXPERIMENTS[sc.experiment]
    mesh = exp.mesh(sc)
    red = Problem(sc, mesh, exp.boundary_spec(sc))
    sev = Problem(sc.replace(formulation="seven-field"), mesh, exp.boundary_spec(sc))
    d = mesh.dim
    # p, ΔV_f and the d components of w, all P1 (one DOF per vertex), and the multiplier instead of a pinned DOF
    assert sev.ndof - red.ndof == (2 + d) * mesh.nv + 1
    assert (red.pressure_level, sev.pressure_level) == ("shift", "multiplier")
    if discretization == "taylor-hood":
        fiv = Problem(sc.replace(formulation="five-field"), mesh, exp.boundary_spec(sc))
        assert fiv.ndof - red.ndof == 2 * mesh.nv  # p and ΔV_f; the level pinned and shifted as in the reduced form
        assert fiv.pressure_level == "shift"
    # "auto" (the presets' setting) builds five-field where it applies, the reduced form elsewhere
    auto = Problem(sc.replace(formulation="auto"), mesh, exp.boundary_spec(sc))
    assert auto.ndof == (fiv.ndof if discretization == "taylor-hood" else red.ndof)


def test_five_field_pinned_level_equals_the_multiplier():
    """The five-field system's null mode is p_pore and p shifted together: pinning + the joint shift gives the
    run of the Lagrange multiplier."""
    sc = Scene(h_bead=0.2, formulation="five-field", tau_ve=1.0, **BEAD)
    exp = EXPERIMENTS[sc.experiment]
    runs = [simulate(sc, problem=Problem(sc.replace(pressure_level=lvl), exp.mesh(sc), exp.boundary_spec(sc)))
            for lvl in ("shift", "multiplier")]
    for key in ("force", "force_skeleton", "force_pore"):
        a, b = getattr(runs[0], key), getattr(runs[1], key)
        assert np.abs(a - b).max() < 1e-6 * np.abs(b).max(), key


def test_impermeable_scene_does_not_see_the_pore_shell():
    """τ_pe = ∞: ΔV_f ≡ 0, so E_A must not depend on the shell's H/R.  With the pointwise Ψ_fl(J) of earlier
    versions it did (E_A changed by > 1e-3 between these H/R: the shell stiffened the part of J − 1 the P1 pressure
    leaves free; docs/model.md, choice 16)."""
    def E_A(h_over_r):
        return simulate(Scene(h_bead=0.1, tau_pe=math.inf, h_over_r=h_over_r, **BEAD)).apparent_modulus

    auto = [E_A(hr) for hr in (0.077, 0.0077)]
    assert abs(auto[0] / auto[1] - 1) < 1e-4, auto


def test_undrained_five_field_does_not_see_the_pore_shell():
    """Nearly undrained (τ_pe = 5e3) the pore fluid barely moves, ΔV_f ≈ 0, so E_A should barely depend on the
    shell's H/R.  The five-field system sees Ψ_fl only through the P1 volume change and so it does not; the reduced
    form's pointwise Ψ_fl(J) stiffens the part of J − 1 that the P1 pressure leaves free, so its E_A follows H/R —
    why the quality presets use the five-field system (docs/performance.md "Quality presets")."""
    def E_A(formulation, h_over_r):
        return simulate(Scene(h_bead=0.1, tau_ve=5e3, tau_pe=5e3, h_over_r=h_over_r, formulation=formulation,
                              **BEAD)).apparent_modulus

    five = [E_A("five-field", hr) for hr in (0.077, 0.0077)]
    reduced = [E_A("reduced", hr) for hr in (0.077, 0.0077)]
    assert abs(five[0] / five[1] - 1) < 1e-3, five
    assert reduced[0] / reduced[1] - 1 > 10 * abs(five[0] / five[1] - 1), (five, reduced)


@pytest.mark.parametrize("alpha, hint", [(1.0, "formulation='reduced'"), (1.1, "smaller dt")])
def test_a_failed_five_field_step_at_alpha_one_names_the_remedy(monkeypatch, tmp_path, alpha, hint):
    """Without pre-stretch the five-field Jacobian is singular at rest (Scene.resolved_formulation): a failure
    there must say to use the reduced form; elsewhere the generic advice stays."""
    from ngcyto.problem import ConvergenceError

    monkeypatch.setattr(Problem, "newton", lambda self, reference=None: (False, [1.0]))
    with pytest.raises(ConvergenceError, match=hint):
        simulate(Scene(h_bead=0.2, alpha=alpha, formulation="five-field", max_step_halvings=0, **BEAD),
                 vtk_dir=str(tmp_path))  # the failed state is saved there
