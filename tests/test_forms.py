"""The assembled forms: Π written as two Variation terms linearizes to the Jacobian of Π written as one."""
import math

import numpy as np
import ngsolve as ngs
import pytest

from ngcyto.history import as_matrix

from ngcyto import Scene, simulate
from ngcyto.kinematics import deformation_gradient
from ngcyto.formulations import mixture_step_energy
from ngcyto.scene import LEGACY_DEFAULTS

# the reduced form (mixture_step_energy is its energy) on the plain-graded mesh these checks were written for
TINY = dict(LEGACY_DEFAULTS, domain_size=20.0, h_bead=0.25, h_far=5.0, hold_time=0.05, output_times=(), dt=0.01)


@pytest.mark.parametrize("level", ["shift", "multiplier"])
def test_split_energy_has_the_jacobian_and_residual_of_the_whole(level):
    from ngcyto.experiments import EXPERIMENTS
    from ngcyto.problem import Problem

    # stop at a loaded state with history (τ_ve = 1), clamped (the pressure level is fixed)
    sc = Scene(tau_ve=1.0, tau_pe=5e3, **TINY)
    exp = EXPERIMENTS[sc.experiment]
    pb = Problem(sc.replace(pressure_level=level), exp.mesh(sc), exp.boundary_spec(sc))
    simulate(sc, problem=pb)
    assert pb.has_history and pb.bc.mean_zero_pressure
    trial = pb.unknowns.trial
    F = deformation_gradient(ngs.grad(trial["u"]))
    H = float(pb.decays[0]) * as_matrix(pb.Sve_old, pb.d) - pb.p_wtheta * as_matrix(pb.Shyp_old, pb.d)
    whole = ngs.BilinearForm(pb.fes, symmetric=False)
    multiplier = trial["level"] * trial["p_pore"] if level == "multiplier" else 0
    whole += ngs.Variation((mixture_step_energy(F, trial["p_pore"], pb.scene, H, pb.p_wtheta) + multiplier) * pb.dxq)
    split = ngs.BilinearForm(pb.fes, symmetric=False)
    for integrator in list(pb.a.integrators)[:2]:  # the two energy terms; the third is the Darcy residual
        split += integrator
    with ngs.TaskManager():
        for a in (whole, split):
            a.AssembleLinearization(pb.gf.vec)
        r_whole, r_split = pb.gf.vec.CreateVector(), pb.gf.vec.CreateVector()
        whole.Apply(pb.gf.vec, r_whole)
        split.Apply(pb.gf.vec, r_split)
    m_whole, m_split = whole.mat.AsVector().FV().NumPy(), split.mat.AsVector().FV().NumPy()
    assert np.max(np.abs(m_whole)) > 1.0
    np.testing.assert_allclose(m_split, m_whole, rtol=0, atol=1e-12 * np.max(np.abs(m_whole)))
    np.testing.assert_allclose(r_split.FV().NumPy(), r_whole.FV().NumPy(), rtol=0,
                               atol=1e-12 * np.max(np.abs(r_whole.FV().NumPy())))


@pytest.mark.parametrize("tau_pe,tau_vis", [(1.0, None), (math.inf, None), (1.0, 1e-4)])
def test_pinned_and_shifted_pressure_level_equals_the_multiplier(tau_pe, tau_vis):
    """docs/model.md, note 13: ∫ p_pore dX = 0 imposed by a pinned DOF + shift (default) or by a Lagrange
    multiplier gives the same forces (all of them, including the 1 − φ_b weighted F_sk of Eq. 42)
    and the same pressure field."""
    from ngcyto.experiments import EXPERIMENTS
    from ngcyto.problem import Problem

    sc = Scene(tau_ve=1.0, tau_pe=tau_pe, tau_vis=tau_vis, **TINY)
    exp = EXPERIMENTS[sc.experiment]
    mesh = exp.mesh(sc)
    fields = {}
    results = {}
    for level in ("shift", "multiplier"):
        pb = Problem(sc.replace(pressure_level=level), mesh, exp.boundary_spec(sc))
        results[level] = simulate(sc, problem=pb)
        fields[level] = (pb.unknowns.current["p_pore"].vec.FV().NumPy().copy(),
                         ngs.Integrate(pb.p_pore_cf, mesh) / ngs.Integrate(1.0, mesh))
    (p_s, mean_s), (p_m, mean_m) = fields["shift"], fields["multiplier"]
    assert results["multiplier"].stats["ndof"] == results["shift"].stats["ndof"] + 1
    assert abs(mean_s) < 1e-12 * np.max(np.abs(p_s)) and abs(mean_m) < 1e-9 * np.max(np.abs(p_m))
    np.testing.assert_allclose(p_s, p_m, rtol=0, atol=1e-7 * np.max(np.abs(p_m)))
    a, b = results["shift"], results["multiplier"]
    for name in ("force", "force_skeleton", "force_pore", "force_reaction"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-6, atol=1e-10)
    with pytest.raises(ValueError, match="pressure_level"):
        Problem(sc.replace(pressure_level="pin"), mesh, exp.boundary_spec(sc))


def test_pressure_level_auto_uses_the_multiplier_where_a_constant_pressure_is_not_a_null_mode():
    """With a free edge, ∫ p_pore dX = 0 is a real constraint: 'auto' must keep the multiplier and
    'shift' (which would stall Newton) is refused; clamped all round, 'auto' shifts."""
    from netgen.geom2d import unit_square

    from ngcyto.problem import BoundarySpec, Problem

    mesh = ngs.Mesh(unit_square.GenerateMesh(maxh=0.3))
    sc = Scene(tau_ve=1.0, tau_pe=1.0)
    free_sides = BoundarySpec(displacement_dirichlet=("bottom|top", "bottom|top"), mean_zero_pressure=True)
    clamped = BoundarySpec(displacement_dirichlet=("bottom|right|top|left",) * 2, mean_zero_pressure=True)
    assert Problem(sc, mesh, free_sides).pressure_level == "multiplier"
    assert Problem(sc, mesh, clamped).pressure_level == "shift"
    assert Problem(sc.replace(pressure_level="multiplier"), mesh, clamped).pressure_level == "multiplier"
    with pytest.raises(ValueError, match="null mode"):
        Problem(sc.replace(pressure_level="shift"), mesh, free_sides)
