"""The numerical presets of a scene: the quality presets (``Scene.preset``), the paper's own setting and the
defaults of 0.2.  Plain tables (no ngcyto dependency); :mod:`ngcyto.scene` applies them and re-exports them."""
from __future__ import annotations

from typing import Any

# Mesh and time-stepping presets (error and cost measured by studies/presets.py, docs/performance.md "Quality
# presets").  All use adaptive steps with the exact-linear Maxwell weight, which stays exact for steps far longer
# than τ_ve (docs/model.md, note 8); the paper's weight needs Δt ≪ τ_ve.  They set ``formulation = "auto"``: the
# five-field system wherever it applies (finite τ_pe, Darcy or Brinkman flow, Taylor–Hood, α > 1), whose E_A
# converges on a coarser mesh than the reduced form needs.  The scenes it does not cover — impermeable (τ_pe = ∞)
# scenes, P1 elements, α = 1, an explicit formulation = "reduced" — are real choices of users (a tissue without
# drainage, a quick P1 look), so they keep their own, finer presets, REDUCED_QUALITY_PRESETS.
QUALITY_PRESETS: dict[str, dict[str, Any]] = {
    "draft": dict(formulation="auto", h_bead=0.1, h_far=10.0, dt="adaptive", dt_tolerance=3e-3,
                  viscoelastic_weight="exact-linear"),
    # h_bead 0.05: within 0.73 % of each of the three h/4 references on the seven baselines, 47 CPU-s
    "standard": dict(formulation="auto", h_bead=0.05, h_far=10.0, layer_refinement=0.1, dt="adaptive",
                     dt_tolerance=1e-3, viscoelastic_weight="exact-linear"),
    "publication": dict(formulation="auto", h_bead=0.015, h_far=5.0, layer_refinement=0.1, dt="adaptive",
                        dt_tolerance=3e-4, viscoelastic_weight="exact-linear"),
}
REDUCED_QUALITY_PRESETS: dict[str, dict[str, Any]] = {
    "draft": dict(h_bead=0.1, h_far=10.0, dt="adaptive", dt_tolerance=3e-3, viscoelastic_weight="exact-linear"),
    # h_bead 0.015: the seven baselines within 1 % of the reduced reference (0.88 %; 1.13 % at h_bead 0.025)
    "standard": dict(h_bead=0.015, h_far=5.0, layer_refinement=0.1, dt="adaptive", dt_tolerance=1e-3,
                     viscoelastic_weight="exact-linear"),
    "publication": dict(h_bead=0.0125, h_far=2.5, layer_refinement=0.1, dt="adaptive", dt_tolerance=3e-4,
                        viscoelastic_weight="exact-linear"),
}
#: The presets of an axisymmetric scene (the five-field system, the isotropic network).  The sphere's E_A converges
#: on far coarser meshes than the planar disc's (no ln L far field): against its own h/4 reference the h_bead 0.1
#: mesh is within 0.03 % on II–VII, and the direction quadrature of degree 15 moves E_A by < 5e-10 relative
#: against 27 (small strains) at a third of the directions (``python studies/bench_axisymmetric.py``,
#: docs/performance.md "The axisymmetric bead").
AXISYMMETRIC_QUALITY_PRESETS: dict[str, dict[str, Any]] = {
    "draft": dict(formulation="auto", h_bead=0.2, h_far=10.0, dt="adaptive", dt_tolerance=3e-3,
                  viscoelastic_weight="exact-linear", network_quadrature=11),
    "standard": dict(formulation="auto", h_bead=0.1, h_far=10.0, layer_refinement=0.1, dt="adaptive",
                     dt_tolerance=1e-3, viscoelastic_weight="exact-linear", network_quadrature=15),
    "publication": dict(formulation="auto", h_bead=0.05, h_far=10.0, layer_refinement=0.1, dt="adaptive",
                        dt_tolerance=3e-4, viscoelastic_weight="exact-linear", network_quadrature=27),
}
#: The defaults of ngcyto 0.2 (the reduced form on the plain-graded h_bead 0.05 mesh, Eq. 41 steps, the paper's
#: Maxwell weight): up to 4.8 % off the converged E_A on the baselines (docs/performance.md "The default scene").
#: Since 0.3 the defaults are the "standard" preset's; ``Scene(**LEGACY_DEFAULTS, …)`` is the old scene, which
#: the regression fixture and the studies' default-mesh sweeps pin.
LEGACY_DEFAULTS: dict[str, Any] = dict(formulation="reduced", layer_refinement=0.0, dt="paper",
                                       viscoelastic_weight="paper", no_slip="strong", wall_layers="none")

#: The paper's own discretization, as one setting (``Scene.preset("paper")``): the seven-field system of
#: Eqs. 36a–e on P1 elements stabilized by Eq. 37 with the modulus of Eq. 38, steps of Eq. 41 and the Maxwell
#: weight of Eq. 40.  Where the seven-field system does not apply (τ_pe = ∞, Brinkman) the reduced form is built
#: on the same elements.  Kept to reproduce the paper's numbers, not for accuracy (docs/performance.md).
PAPER_SETTING: dict[str, Any] = dict(formulation="seven-field", discretization="p1-stabilized",
                                     stabilization_modulus="eq38", dt="paper", viscoelastic_weight="paper")
