"""Filament breakage: a rate-dependent damage of the network (issue 36 item 6; docs/model.md "Filament breakage").

A scalar damage d ∈ [0, DAMAGE_CAP] at each volume quadrature point scales the network energy, Ψ_net = (1 − d)
Ψ_hyp(C̄), and so the stress that drives the Maxwell branches (the pore shell and the matrix laws are not
damaged).  It grows where the largest filament stretch λ_max = max_a √(a·C̄a) over the network's directions
exceeds the threshold λ_c, toward

    d_eq(λ_max) = DAMAGE_CAP (1 − exp(−⟨λ_max − λ_c⟩₊ / δλ)),        δλ = ``damage_breadth``,

not instantly but at a bounded rate (a delay-damage regularization: ḋ = (d_eq − d)/τ_d while d < d_eq,
τ_d = ``damage_time``); with a finite ``healing_time`` τ_h it heals back toward d_eq where the filaments are
unloaded (ḋ = (d_eq − d)/τ_h while d > d_eq).  The rate bound is what makes the force–displacement curve converge
under mesh refinement: a local, rate-independent softening law localizes into one row of elements.

Time integration: explicit and staggered.  At the start of a step from t₀ to t₁ the damage is advanced exactly
over Δt = t₁ − t₀ at the stretch of t₀,

    d₁ = d_eq + (d₀ − d_eq) exp(−Δt/τ),   τ = τ_d (growth) or τ_h (healing),

and then frozen while Newton solves the step (an elastic problem with a given damage field).  Stable for any Δt,
first-order accurate in the lag between d and the stretch, and continuous in Δt: as Δt → 0 the step's force
tends to the last recorded one, which the adaptive step size needs (advancing d after the step instead made the
next force jump by ∂F/∂d Δd whatever the step, and the adaptive steps shrank to their floor).  A step Newton
fails or the adaptive steps reject takes its damage back with it (:meth:`Problem.advance`, ``checkpoint``).

Dissipation: the damage's is D = −∂Ψ/∂d ḋ = Ψ_hyp ḋ; growth (ḋ ≥ 0) dissipates where Ψ_hyp ≥ 0, which every step
checks at every point (:attr:`NetworkDamage.dissipation_min`, the smallest Ψ_hyp Δd over the points; the
integrated D is :attr:`NetworkDamage.dissipated`).  Healing is an active process (filaments re-formed by the cell
at its own expense) and is left out of the inequality.
"""
from __future__ import annotations

import math

import numpy as np
import ngsolve as ngs

from .coordinates import point_measures
from .kinematics import isochoric_cauchy_green
from .materials import packed_components, scene_direction_rule, scene_network_energy

#: the largest damage (a fully broken network at a point would leave its shear to the matrix laws alone)
DAMAGE_CAP = 0.99


class NetworkDamage:
    """The damage field of a problem's network at the points of ``irs``: :attr:`factor` (1 − d as a CF for the
    forms), :meth:`advance` after a converged step, :meth:`checkpoint` / :meth:`restore` for rejected steps."""

    def __init__(self, scene, mesh: ngs.Mesh, irs, coords, dxq, C_current: ngs.CoefficientFunction, d: int):
        self.threshold, self.breadth = scene.damage_threshold, scene.damage_breadth
        self.growth_time, self.healing_time = scene.damage_time, scene.healing_time
        self.gf = ngs.GridFunction(irs)
        self.factor = 1.0 - ngs.CF(self.gf)
        self._mips = mesh.MapToAllElements(irs.GetIntegrationRules(), ngs.VOL)
        # every direction's I₄ and the undamaged energy Ψ_hyp at the points, for the stretch and the dissipation
        rule = scene_direction_rule(scene, d, torsion_free=scene.geometry == "axisymmetric")
        N = np.array(rule.matrix)
        c = packed_components(isochoric_cauchy_green(C_current), rule.pairs)
        i4 = ngs.CF(tuple(N.ravel()), dims=N.shape) * c
        self._cf = ngs.CF((scene_network_energy(C_current, scene), i4)).Compile()
        self.point_measures = point_measures(coords, irs, dxq)  # each point's reference measure
        self.reset()

    @property
    def values(self) -> np.ndarray:
        return self.gf.vec.FV().NumPy()

    def reset(self) -> None:
        self.values[:] = 0.0
        self.dissipated, self.dissipation_min = 0.0, 0.0

    def equilibrium(self, largest_stretch: np.ndarray) -> np.ndarray:
        """d_eq of the largest filament stretch (the module docstring)."""
        excess = np.maximum(largest_stretch - self.threshold, 0.0)
        return DAMAGE_CAP * (1.0 - np.exp(-excess / self.breadth))

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(Ψ_hyp, λ_max) at the points in the current state."""
        v = np.asarray(self._cf(self._mips))
        return v[:, 0], np.sqrt(np.max(v[:, 1:], axis=1))

    def advance(self, dt: float) -> None:
        """d over a converged step of length ``dt`` (exact for the step's frozen stretch), and its dissipation."""
        psi, stretch = self.state()
        target = self.equilibrium(stretch)
        d = self.values
        grow = target > d
        new = d.copy()
        new[grow] = target[grow] + (d[grow] - target[grow]) * math.exp(-dt / self.growth_time)
        if math.isfinite(self.healing_time):
            heal = ~grow
            new[heal] = target[heal] + (d[heal] - target[heal]) * math.exp(-dt / self.healing_time)
        growth = np.where(grow, new - d, 0.0)
        increment = psi * growth  # D Δt at each point: Ψ_hyp Δd of the growth
        self.dissipation_min = min(self.dissipation_min, float(increment.min()) if increment.size else 0.0)
        self.dissipated += float(self.point_measures @ increment)
        d[:] = new

    def measures(self) -> dict[str, float]:
        """``damage_max``, ``damage_volume`` (the reference volume where d > 1 % — a² per unit depth planar, of the
        mesh), ``damage_dissipated`` (∫ Σ Ψ_hyp Δd, c a^d) and ``damage_dissipation_min`` (≥ 0 up to round-off)."""
        d = self.values
        return dict(damage_max=float(d.max()) if d.size else 0.0,
                    damage_volume=float(self.point_measures[d > 0.01].sum()),
                    damage_dissipated=self.dissipated, damage_dissipation_min=self.dissipation_min)

    def checkpoint(self) -> tuple:
        return self.values.copy(), self.dissipated, self.dissipation_min

    def restore(self, cp: tuple) -> None:
        self.values[:] = cp[0]
        self.dissipated, self.dissipation_min = cp[1], cp[2]
