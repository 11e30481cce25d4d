"""Filament breakage (issue 36 item 6): the damage's closed-form evolution under a held homogeneous stretch, its
healing, the damaged energy, the dissipation's sign, mesh convergence of the bead pull, and named errors."""
import math

import numpy as np
import ngsolve as ngs
import pytest

from orders import assert_order
from ngcyto.damage import DAMAGE_CAP
from ngcyto.experiments import EXPERIMENTS
from ngcyto.problem import Problem
from ngcyto.scene import Scene
from ngcyto.simulate import simulate

INF = math.inf
DAMAGE = dict(damage_threshold=1.05, damage_breadth=0.05, damage_time=0.2)


def stretched(scene, lam):
    """A Problem of ``scene`` at the homogeneous isochoric stretch F = diag(λ, 1/λ) (planar)."""
    ex = EXPERIMENTS[scene.experiment]
    p = Problem(scene, ex.mesh(scene), ex.boundary_spec(scene))
    p.initialize()
    p.unknowns.current["u"].Set(ngs.CF(((lam - 1) * ngs.x, (1 / lam - 1) * ngs.y)))
    return p


def koery(lam, alpha=1.012):
    """The axes network's energy at F = diag(λ, 1/λ) (C̄ = C): Σ ½(λ_i − 1/α)² − its reference value."""
    return 0.5 * ((lam - 1 / alpha) ** 2 + (1 / lam - 1 / alpha) ** 2) - (1 - 1 / alpha) ** 2


def test_a_held_stretch_damages_the_network_as_the_closed_form_and_heals_back():
    """Under a held stretch λ the damage approaches d_eq = cap (1 − e^(−(λ − λ_c)/δ)) as d_eq (1 − e^(−t/τ_d)),
    exactly at any step; the dissipation is ∫ Ψ_hyp d; with healing, an unloaded network heals as e^(−t/τ_h)."""
    lam, dt = 1.08, 0.05
    scene = Scene(tau_pe=INF, h_bead=0.2, healing_time=0.5, **DAMAGE)
    p = stretched(scene, lam)
    target = DAMAGE_CAP * (1 - math.exp(-(lam - 1.05) / 0.05))
    for k in range(1, 9):
        p.damage.advance(dt)
        exact = target * (1 - math.exp(-k * dt / 0.2))
        np.testing.assert_allclose(p.damage.values, exact, rtol=1e-9)
    body = p.damage.point_measures.sum()
    assert p.damage.dissipated == pytest.approx(koery(lam) * exact * body, rel=1e-9)
    assert p.damage.dissipation_min >= 0
    # the forms see (1 − d) Ψ_hyp: the damaged energy integrated over the body
    energy = ngs.Integrate(p.coords.weighted(p.psi_hyp(p.C_cf)) * p.dxq, p.mesh)  # on the points d lives at
    assert energy == pytest.approx((1 - exact) * koery(lam) * ngs.Integrate(ngs.CF(1.0), p.mesh), rel=1e-6)
    # unloaded (λ = 1 < λ_c: d_eq = 0) it heals as e^(−t/τ_h), and healing dissipates nothing
    p.unknowns.current["u"].Set(ngs.CF((0, 0)))
    before = p.damage.dissipated
    p.damage.advance(0.3)
    np.testing.assert_allclose(p.damage.values, exact * math.exp(-0.3 / 0.5), rtol=1e-9)
    assert p.damage.dissipated == before


def test_without_healing_damage_stays_and_below_the_threshold_nothing_happens():
    scene = Scene(tau_pe=INF, h_bead=0.2, **DAMAGE)
    p = stretched(scene, 1.04)  # below λ_c = 1.05
    p.damage.advance(1.0)
    assert np.all(p.damage.values == 0) and p.damage.dissipated == 0
    p.unknowns.current["u"].Set(ngs.CF((0.1 * ngs.x, (1 / 1.1 - 1) * ngs.y)))
    p.damage.advance(1.0)
    d = p.damage.values.copy()
    p.unknowns.current["u"].Set(ngs.CF((0, 0)))
    p.damage.advance(1.0)  # healing_time = inf: broken filaments stay broken
    np.testing.assert_array_equal(p.damage.values, d)


def test_a_bead_pull_with_breakage_softens_dissipates_and_rolls_back_with_rejected_steps():
    """Axisymmetric elastic pull past the threshold: the force falls below the undamaged one and keeps relaxing
    in the hold (the damage's delay), the dissipation grows monotonically and is never negative at a point; the
    adaptive steps (which reject and roll back) give the fixed-step answer to their tolerance."""
    kw = dict(geometry="axisymmetric", tau_pe=INF, tau_ve=INF, h_bead=0.2, h_far=4.0, displacement=0.2,
              hold_time=0.2, network_quadrature=11, ellipticity_check="off")
    plain = simulate(Scene(dt=0.01, **kw))
    fast = {**DAMAGE, "damage_time": 0.05}  # a delay shorter than the ramp (0.2): the pull itself breaks filaments
    broken = simulate(Scene(dt=0.01, **kw, **fast))
    s = broken.series
    assert s["force"][broken.loading_end] < 0.9 * plain.series["force"][plain.loading_end]
    assert s["force"][-1] < 0.95 * s["force"][broken.loading_end]  # the damage keeps growing in the hold
    assert np.all(np.diff(s["damage_dissipated"]) >= 0) and s["damage_dissipation_min"].min() >= 0
    assert 0 < s["damage_max"].max() <= DAMAGE_CAP and s["damage_max"][0] == 0
    adaptive = simulate(Scene(dt="adaptive", **kw, **fast))
    assert adaptive.series["force"][-1] == pytest.approx(s["force"][-1], rel=0.02)


@pytest.mark.parametrize("fields,fragment", [
    (dict(damage_threshold=0.9), "damage_threshold=0.9: allowed range [1, 10]"),
    (dict(damage_threshold=1.1, damage_time=0), "damage_time=0"),
    (dict(damage_threshold=1.1, damage_breadth=-1), "damage_breadth=-1"),
    (dict(damage_time=0.1), "damage_time=0.1: shapes the filament breakage of damage_threshold"),
    (dict(healing_time=1.0), "healing_time=1.0: shapes the filament breakage"),
])
def test_bad_damage_input_is_a_named_error(fields, fragment):
    with pytest.raises(ValueError) as err:
        Scene(**fields)
    assert fragment in str(err.value)


@pytest.mark.slow
def test_the_broken_pull_converges_under_mesh_refinement():
    """The delay damage regularizes the softening: the force at the end of the ramp and of the hold, and the
    dissipated energy, on three meshes (h_bead 0.2, 0.1, 0.05), with differences falling at the measured rate
    (docs/verification.md "Filament breakage"; tests/orders.py) minus the margin."""
    out = []
    for h in (0.2, 0.1, 0.05):
        r = simulate(Scene(geometry="axisymmetric", tau_pe=INF, tau_ve=INF, h_bead=h, displacement=0.2,
                           hold_time=0.2, dt=0.01, network_quadrature=11, ellipticity_check="off",
                           damage_threshold=1.05, damage_breadth=0.05, damage_time=0.05))
        s = r.series
        out.append((s["force"][r.loading_end], s["force"][-1], s["damage_dissipated"][-1]))
    out = np.array(out)
    e = np.abs(np.diff(out, axis=0))
    print("breakage pull: values per mesh", out)
    for name, rate in zip(BREAKAGE_QUANTITIES, np.log2(e[0] / e[1])):
        assert_order(f"breakage pull: {name}", float(rate))


BREAKAGE_QUANTITIES = ("force at the ramp's end", "force at the hold's end", "dissipated energy")


def test_the_damage_times_in_physical_units():
    scene = Scene.from_physical(bead_diameter="1 um", speed="2 um/s", stiffness="100 Pa", damage_threshold=1.05,
                                t_damage="0.25 s", t_heal="inf")
    assert scene.damage_time == pytest.approx(0.5) and scene.healing_time == INF  # V t / a
    assert scene.physical()["t_damage"] == pytest.approx(0.25) and scene.physical()["t_heal"] == INF
    with pytest.raises(ValueError, match="t_damage"):
        Scene.from_physical(bead_diameter="1 um", speed="2 um/s", stiffness="100 Pa", damage_threshold=1.05,
                            t_damage="inf")
