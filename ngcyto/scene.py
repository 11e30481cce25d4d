"""Scenes: a frozen, validated description of one simulation, grouped by concern.

A :class:`Scene` is eight frozen groups (:mod:`ngcyto.settings`): ``material``, ``flow``, ``protocol``,
``mesh``, ``numerics``, ``time``, ``solver`` and the optional physical ``scales``.  Every physical field
defaults to the paper's value (Table 1, Sections 2.2–4) and every numerical one to the "standard" preset
(E_A within 1 % of the converged value on the seven baselines; :data:`LEGACY_DEFAULTS` are those of 0.2, and
:data:`PAPER_SETTING` the paper's discretization); ``Scene()`` is the regime-V bead pull (τ_ve = τ_pe = 1).  Fields
are reached flat (``scene.tau_ve``) or through their group (``scene.material.tau_ve``), and given flat
(``Scene(tau_ve=2.0)``) or as groups (``Scene(material=Material(tau_ve=2.0))``).  Invalid input raises
``ValueError`` naming the field, the value and the allowed range.  Scenes round-trip through TOML with one
table per group (``[material]``, ``[flow]``, …); the flat ``[scene]`` table of earlier versions is read as
well.  Unknown keys are rejected with the closest known name.
"""
from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, fields, replace
from functools import cached_property
from pathlib import Path
from typing import Any

from .settings import (EXPERIMENTS, FIELDS, FORCE_LOADINGS, FORMULATIONS, GROUPS, Flow, Material, MeshSettings,
                       Numerics, Protocol, Scales, Solver, TimeStepping, far_size_following_domain, field_names,
                       default, geometry_following_experiment, meaningless_options, meta)
from .filaments import families_of, family_errors, uses_direction_quadrature
from .jsonio import toml_value
from .indentation_scene import check_indentation
from .relaxation import Viscoelasticity
from .presets import AXISYMMETRIC_QUALITY_PRESETS, LEGACY_DEFAULTS, PAPER_SETTING, QUALITY_PRESETS, REDUCED_QUALITY_PRESETS

__all__ = ["Scene", "QUALITY_PRESETS", "REDUCED_QUALITY_PRESETS", "AXISYMMETRIC_QUALITY_PRESETS", "PAPER_SETTING",
           "LEGACY_DEFAULTS", "EXPERIMENTS", "FORMULATIONS", "load_scene", "builtin_scenes", "structure_key",
           "Material", "Flow", "Protocol", "MeshSettings", "Numerics", "TimeStepping", "Solver", "Scales", "toml_tables"]

#: Brinkman's no-slip layer δ = sqrt(τ_vis/τ_pe) (bead diameters) below which ``wall_layers = "auto"`` grows no
#: rows at the bead: 1e-2 a is 10 nm for a 1 µm bead, below the network's pores (tens of nm), where a continuum
#: layer means little; there Nitsche's fading condition alone keeps E_A(τ_vis) within 0.4 % under h/2 and the
#: rows changed the viscous correction by ≤ 0.1 % of E_A at 1.9× the cost (docs/model.md, "No-slip").
WALL_LAYER_MIN_DELTA = 1e-2
#: thickness ratio of successive wall-layer rows
WALL_LAYER_GROWTH = 2.0
#: fields that decide nothing without Brinkman flow: left out of a Darcy scene's identity
BRINKMAN_ONLY_FIELDS = ("no_slip", "wall_layers")
#: fields that decide nothing without Darcy flow (a Brinkman scene, τ_pe = ∞): left out of such a scene's identity
DARCY_ONLY_FIELDS = ("darcy_flux",)
#: Options removed in 0.2 (kept only to compare against; their measurements are in the docs).  Old scene files
#: and sweep records that hold the one remaining behaviour still load; any other value is refused, saying why.
REMOVED_FIELDS: dict[str, tuple[Any, str]] = {
    "pore_shell": ("auto", "the pointwise pore shell of impermeable scenes stiffened E_A by 2.7 % at h_bead 0.05 "
                   "(docs/model.md, choice 16)"),
    "isochoric_split": ("j-2/d", "the paper's literal J^-2 split leaves the pre-stretched reference stressed "
                        "(docs/model.md, note 2)"),
    "newton_predictor": ("tangent", "starting from the old state needed ~2x the Newton iterations and failed at "
                         "tau_ve <~ 1e-3 (docs/user-guide.md \"Time steps\")"),
}


def _did_you_mean(name: str, known) -> str:
    close = difflib.get_close_matches(name, list(known), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


@dataclass(frozen=True, init=False, repr=False)
class Scene:
    """One simulation (nondimensional: lengths on the bead diameter a, time on a/V, stresses on c).

    Eight groups, each a frozen validated dataclass of :mod:`ngcyto.settings` — ``material``
    (:class:`~ngcyto.settings.Material`), ``flow``, ``protocol``, ``mesh``, ``numerics``, ``time``,
    ``solver``, ``scales`` — whose fields are also reached and given flat: ``Scene(tau_ve=2.0).tau_ve``.  A field's
    documentation, unit and allowed values are on the field (``ngcyto.settings.meta(name)``,
    ``Scene.describe()``, docs/user-guide.md "Scene fields").
    """

    material: Material
    flow: Flow
    protocol: Protocol
    mesh: MeshSettings
    numerics: Numerics
    time: TimeStepping
    solver: Solver
    scales: Scales

    def __init__(self, material: Material | None = None, flow: Flow | None = None, protocol: Protocol | None = None,
                 mesh: MeshSettings | None = None, numerics: Numerics | None = None, time: TimeStepping | None = None,
                 solver: Solver | None = None, scales: Scales | None = None, **flat: Any):
        given = dict(material=material, flow=flow, protocol=protocol, mesh=mesh, numerics=numerics, time=time,
                     solver=solver, scales=scales)
        for name in [k for k in flat if k in REMOVED_FIELDS]:
            kept, why = REMOVED_FIELDS[name]
            if flat.pop(name) != kept:
                raise ValueError(f"{name}: removed in ngcyto 0.2; only {kept!r} remains ({why})")
        for name in flat:
            if name not in FIELDS:
                raise ValueError(f"unknown scene field {name!r}{_did_you_mean(name, FIELDS)}; known fields: "
                                 f"{sorted(FIELDS)}")
        # defaults that follow other fields (a given group is taken as given)
        flat = far_size_following_domain(flat) if given["mesh"] is None else flat
        flat = geometry_following_experiment(flat, default) if given["protocol"] is None else flat
        for group, cls in GROUPS.items():
            mine = {k: v for k, v in flat.items() if FIELDS[k][0] == group}
            value = given[group]
            if value is None:
                value = cls(**mine)
            elif not isinstance(value, cls):
                raise ValueError(f"{group}={value!r}: expected an ngcyto.settings.{cls.__name__}")
            elif mine:
                value = replace(value, **mine)
            object.__setattr__(self, group, value)
        self._check_across_groups()

    def __getattr__(self, name: str) -> Any:
        # only reached when normal lookup fails: the flat names of the groups' fields
        entry = FIELDS.get(name)
        if entry is None:
            raise AttributeError(f"'Scene' has no field {name!r}{_did_you_mean(name, FIELDS)}")
        return getattr(object.__getattribute__(self, entry[0]), name)

    def __repr__(self) -> str:
        changed = [f"{k}={v!r}" for k, v in self.to_dict().items() if v != FIELDS[k][1].default]
        return f"Scene({', '.join(changed)})"

    # ------------------------------------------------------------------ validation across groups
    def _check_across_groups(self) -> None:
        if self.formulation not in ("reduced", "auto"):
            if not self.has_fluid_flow:
                raise ValueError(f"formulation={self.formulation!r}: built for a flowing pore fluid (finite tau_pe), "
                                 "got tau_pe=inf (no pore flow); use formulation='reduced'")
            if self.formulation == "seven-field" and self.darcy_flux != "primal" and self.has_darcy_flow:
                raise ValueError(f"darcy_flux={self.darcy_flux!r}: the seven-field system has its own mixed Darcy flux "
                                 "(w in continuous P1, the paper's Eq. 36e); darcy_flux applies to 'reduced' and "
                                 "'five-field' (or 'auto')")
            if self.formulation == "seven-field" and self.has_brinkman:
                raise ValueError(f"formulation='seven-field': the paper's system is built for Darcy flow (tau_vis "
                                 f"omitted), got tau_vis={self.tau_vis!r} (Brinkman); use 'five-field' or 'reduced'")
            if self.formulation == "five-field" and self.discretization != "taylor-hood":
                # measured: with P1 and Eq. 37 on p the Terzaghi settlement error grew under refinement
                # (0.96 % → 1.20 % from h = 0.1 to 0.05); the seven-field system is the paper's all-P1 one
                raise ValueError(f"formulation='five-field' needs discretization='taylor-hood', got "
                                 f"{self.discretization!r} (use 'seven-field' for the paper's all-P1 system)")
        if self.quadrature_degree is not None:
            lo, v = self.least_quadrature_degree, self.quadrature_degree
            if not (lo <= v <= 12) or v % 2:
                why = ""
                if v < 2 * self.displacement_order:
                    why = " (a lower degree cannot carry the history's L2 projection)"
                elif v < lo:
                    why = " (the degree-2 rule has points on the edges, where the hoop term u_r/r is 0/0 on the axis)"
                raise ValueError(f"quadrature_degree={v!r}: allowed even degrees {lo}, {lo + 2}, …, 12 for "
                                 f"discretization={self.discretization!r}{why}")
        if self.geometry == "axisymmetric":
            if self.network == "axes":
                raise ValueError("network='axes': the coordinate-axis families are not symmetric about the pull axis z, "
                                 "so an axisymmetric scene cannot carry them; use network='isotropic' (or 'auto')")
            if self.formulation == "seven-field":
                raise ValueError("formulation='seven-field': the paper's system is built for the planar scene; an "
                                 "axisymmetric scene runs 'reduced', 'five-field' or 'auto'")
        elif self.outer_shape == "sphere":
            raise ValueError("outer_shape='sphere': a spherical container is for geometry='axisymmetric'; the planar "
                             "scene's outer boundary is the square ('box')")
        if (why := family_errors(self)) is not None:
            raise ValueError(why)
        if self.stabilization_modulus == "eq38" and self.resolved_network != "axes":
            raise ValueError("stabilization_modulus='eq38': μ_e of Eq. 38 is the coordinate-axis network's; use "
                             f"'filament' with the {self.resolved_network} network")
        if self.experiment == "indentation":  # ngcyto.indentation_scene
            check_indentation(self)
        if self.loading in ("cycles", "oscillation", "creep") and self.experiment == "confined-compression":
            raise ValueError(f"loading={self.loading!r}: a bead's path; experiment={self.experiment!r} is loaded by a "
                             "step traction")
        for kind, table, what in (("trace", self.trace, "the bead's path in `trace` ([t, Δx] pairs)"),
                                  ("force-trace", self.force_trace, "the force on the bead in `force_trace` ([t, F] pairs)")):
            if self.loading == kind and (not table or self.experiment == "confined-compression"):
                raise ValueError(f"loading={kind!r}: needs {what} and experiment='bead-pull' or 'indentation' (got {len(table)} pairs, "
                                 f"experiment={self.experiment!r})")
        if self.loading != "force-trace" and self.force_trace:
            raise ValueError(f"force_trace: given with loading={self.loading!r}, which does not use it; set "
                             "loading='force-trace'")
        if self.loading in FORCE_LOADINGS and self.bead_force == "paper":
            raise ValueError(f"bead_force='paper': loading={self.loading!r} holds the total force on the bead (what "
                             "the tweezers apply), so result.force is the total force; use 'total' or 'auto'")
        if self.loading != "trace" and (self.trace or self.trace_loading_end is not None):
            raise ValueError(f"trace: given with loading={self.loading!r}, which does not use it; set loading='trace'")
        if self.trace and self.trace_loading_end is not None and not 0 < self.trace_loading_end <= self.trace[-1][0]:
            raise ValueError(f"trace_loading_end={self.trace_loading_end!r}: allowed range (0, {self.trace[-1][0]:g}] "
                             "(the trace's duration)")
        if self.geometry == "axisymmetric" and self.geometry_factor != 1.0:
            raise ValueError(f"geometry_factor={self.geometry_factor!r}: an axisymmetric scene's force is the "
                             "bead's total force (a 3D force); only 1 is allowed")
        for name, why in meaningless_options(self):  # issue 35 item 5: refused, not silently ignored
            raise ValueError(f"{name}={getattr(self, name)!r}: {why} (its default is {FIELDS[name][1].default!r})")
        if self.h_bead > self.h_far:
            raise ValueError(f"h_bead={self.h_bead!r}: must not exceed h_far={self.h_far!r}")
        if self.experiment != "indentation" and self.h_far > self.domain_size / 4:  # (indentation: its sample's)
            raise ValueError(f"h_far={self.h_far!r}: allowed range (0, domain_size/4 = {self.domain_size / 4}]")
        if self.relaxation == "power-law":
            if self.power_law_exponent is None:
                raise ValueError("relaxation='power-law': needs power_law_exponent, the beta of "
                                 "(1 + t/tau_ve)^(-beta), in (0, 1) (cytoplasm: 0.1-0.5)")
            if not math.isfinite(self.tau_ve) or self.theta_ve == 0:
                raise ValueError(f"relaxation='power-law': needs a finite tau_ve (the crossover time) and theta_ve > 0, "
                                 f"got tau_ve={self.tau_ve!r}, theta_ve={self.theta_ve!r}")
        spectrum = "relaxation='power-law'" if self.relaxation == "power-law" else "maxwell_branches" \
            if self.maxwell_branches else None
        if spectrum and self.experiment == "confined-compression":
            raise ValueError(f"{spectrum}: built for the bead pull and indentation; experiment={self.experiment!r} "
                             "compares with Terzaghi's solution, which has no relaxation")
        if self.viscoelastic_arrangement == "maxwell" and self.theta_ve == 0:
            raise ValueError("theta_ve=0.0: allowed range (0, 1000] with viscoelastic_arrangement='maxwell' (the Maxwell "
                             "branch is the only skeletal stiffness); use 'sls' for a purely hyperelastic skeleton")

    # ------------------------------------------------------------------ derived
    @property
    def displacement_order(self) -> int:
        """Polynomial order of the displacement (and of the geometry): 2 for Taylor–Hood, 1 for P1."""
        return 2 if self.discretization == "taylor-hood" else 1

    @property
    def least_quadrature_degree(self) -> int:
        """2 × the displacement order (the history's L2 projection needs it), and at least 4 when axisymmetric:
        the degree-2 triangle rule sits on the edge midpoints, and on the axis u_r/r is 0/0 there."""
        lo = 2 * self.displacement_order
        return max(lo, 4) if self.geometry == "axisymmetric" else lo

    @property
    def resolved_quadrature_degree(self) -> int:
        """``quadrature_degree``, or its least allowed value when omitted."""
        return self.quadrature_degree or self.least_quadrature_degree

    @property
    def resolved_network(self) -> str:
        """The network built: ``"families"`` when the scene lists ``filament_families``, else ``network`` with
        ``"auto"`` → ``"axes"`` planar, ``"isotropic"`` axisymmetric."""
        if self.filament_families:
            return "families"
        return self.network if self.network != "auto" else "isotropic" if self.geometry == "axisymmetric" else "axes"

    @property
    def resolved_bead_force(self) -> str:
        """``bead_force`` with ``"auto"`` → ``"paper"`` planar, ``"total"`` axisymmetric or under a held force."""
        if self.bead_force != "auto":
            return self.bead_force
        if self.loading in FORCE_LOADINGS:
            return "total"
        return "total" if self.geometry == "axisymmetric" else "paper"

    @property
    def has_fluid_flow(self) -> bool:
        """True when the pore fluid moves (finite τ_pe): a pore-pressure diffusion equation is built."""
        return math.isfinite(self.tau_pe)

    @property
    def resolved_formulation(self) -> str:
        """The formulation a Problem builds: ``formulation``, with ``"auto"`` resolved to ``"five-field"``
        where it applies (finite τ_pe, Darcy or Brinkman flow, Taylor–Hood, a pre-stretched network α > 1) and
        to ``"reduced"`` elsewhere.  With Brinkman flow the five-field system's E_A converges under h/2 to
        0.21 % in nearly undrained scenes (τ_pe = 5e3), the reduced form's to 1.9 % (docs/model.md, "No-slip")."""
        if self.formulation != "auto":
            return self.formulation
        # α = 1: without pre-stretch the linearized network has no shear stiffness (1 − 1/α = 0); the
        # five-field Jacobian is then singular at rest (measured: the first Newton step of a bead pull at
        # h_bead 0.025 took the residual from 1e-4 to 1e3), while the reduced form's pointwise pore shell
        # stiffens those modes; at α = 1.001 the five-field system converges
        prestretched = any(f.prestretch > 1.0 for f in families_of(self))
        return "five-field" if self.has_fluid_flow and prestretched and self.discretization == "taylor-hood" \
            else "reduced"

    @property
    def has_brinkman(self) -> bool:
        """True when the perfusion velocity w is an unknown (Brinkman flow with a finite τ_pe)."""
        return self.tau_vis is not None and self.has_fluid_flow

    @property
    def has_flux_unknown(self) -> bool:
        """True when the perfusion velocity w is an unknown of the reduced or five-field system: Brinkman flow,
        or Darcy flow with ``darcy_flux = "mixed"`` (Brinkman's discretization without its viscous term)."""
        return self.has_brinkman or (self.has_darcy_flow and self.darcy_flux == "mixed")

    @property
    def wall_layer_thicknesses(self) -> tuple[float, ...]:
        """The rows of quadrilaterals grown from the bead (``wall_layers``): with ``"auto"``, in a Brinkman scene
        with Taylor–Hood whose no-slip layer δ = sqrt(τ_vis/τ_pe) lies in [WALL_LAYER_MIN_DELTA, h_bead), a
        first row max(δ/3, h_bead²/2) thick, each next one WALL_LAYER_GROWTH× thicker, while thinner than
        h_bead/2 (so that the last row meets the isotropic elements at an aspect ratio ≤ 2); else none.  Where
        δ ≥ h_bead the elements resolve the layer already; below WALL_LAYER_MIN_DELTA the layer is left to
        Nitsche's fading condition (docs/model.md, "No-slip": thinner than the network's pores, and its E_A effect
        below the discretization error)."""
        if self.wall_layers == "none" or not self.has_brinkman or self.discretization != "taylor-hood":
            return ()
        delta = math.sqrt(self.tau_vis / self.tau_pe)
        # to round-off at the lower end: δ = sqrt(1e-4 / 1) must not depend on the last bit of a square root
        if not WALL_LAYER_MIN_DELTA * (1 - 1e-9) <= delta < self.h_bead:
            return ()
        # the first row at least twice the bulge h_bead²/4 of the curved bead over its chords: a thinner one has
        # a straight outer edge that the curved bead edge crosses (inverted elements, measured at h_bead 0.2)
        rows, t = [], max(delta / 3, self.h_bead ** 2 / 2)
        while t < self.h_bead / 2:
            rows.append(float(f"{t:.6g}"))
            t *= WALL_LAYER_GROWTH
        return tuple(rows)

    @property
    def has_darcy_flow(self) -> bool:
        """True when the pore fluid moves by Darcy's law alone (finite τ_pe, no Brinkman term): the scenes
        the seven- and five-field systems are built for."""
        return self.has_fluid_flow and not self.has_brinkman

    @cached_property  # a power law's Prony series is fitted once per scene
    def viscoelasticity(self) -> Viscoelasticity:
        """The scene's Maxwell branches as one component (:class:`ngcyto.relaxation.Viscoelasticity`): the single
        branch of ``tau_ve``, ``theta_ve``, the list ``maxwell_branches``, or the Prony series of a power law."""
        return Viscoelasticity.from_scene(self)

    @property
    def has_history(self) -> bool:
        """True when a Maxwell branch relaxes (finite τ and θ > 0): history at integration points."""
        return self.viscoelasticity.has_history

    @property
    def initial_adaptive_step(self) -> float:
        """First step of ``dt="adaptive"``: a quarter of the loading cap (it grows from there)."""
        span = self.loading_time if self.loading_time > 0 else self.hold_time
        return min(self.dt_max, span / self.loading_steps_min) / 4

    @cached_property  # a scene is frozen: its protocol is built once, not at every step that observes it
    def bead_path(self):
        """The loading protocol (:mod:`ngcyto.loading`): ``position(t)``, ``velocity(t)``, ``loading_end``,
        ``duration``, ``must_hit``."""
        from .loading import loading_protocol

        return loading_protocol(self)

    @property
    def loading_time(self) -> float:
        """Duration of the loading phase: the ramp at unit speed or the trace up to its largest displacement
        (bead), or 0 (step load)."""
        return self.bead_path.loading_end

    @property
    def total_time(self) -> float:
        """Duration of the run: loading and hold (the trace's last time for ``loading = "trace"``)."""
        return self.bead_path.duration

    def time_step(self, h_min: float) -> float:
        """Δt of Eq. 41 (``dt="paper"``), the fixed ``dt``, or the first adaptive step."""
        if self.dt == "adaptive":
            return self.initial_adaptive_step
        if self.dt == "paper":
            return min(0.01 * self.tau_ve, self.alpha_cfl * h_min)
        return float(self.dt)

    def replace(self, **changes: Any) -> "Scene":
        """A copy with ``changes`` (flat field names or whole groups)."""
        groups = {g: getattr(self, g) for g in GROUPS}
        groups.update({k: changes.pop(k) for k in list(changes) if k in GROUPS})
        return Scene(**groups, **changes)

    @classmethod
    def preset(cls, quality: str, **fields_: Any) -> "Scene":
        """A scene at a quality preset (``"draft"``, ``"standard"``, ``"publication"``) or the paper's own
        discretization (``"paper"``, :data:`PAPER_SETTING`); explicit ``fields_`` override the preset.  A
        quality preset is :data:`QUALITY_PRESETS` (:data:`AXISYMMETRIC_QUALITY_PRESETS` in an axisymmetric
        scene) where the scene resolves to a formulation with the volume change as an unknown, else
        :data:`REDUCED_QUALITY_PRESETS` (the reduced form needs a finer mesh)."""
        if quality == "paper":
            scene = cls(**{**PAPER_SETTING, "formulation": "reduced", **fields_})
            if scene.has_darcy_flow and "formulation" not in fields_:
                scene = scene.replace(formulation=PAPER_SETTING["formulation"])
            return scene
        if quality not in QUALITY_PRESETS:
            raise ValueError(f"quality={quality!r}: allowed values {tuple(QUALITY_PRESETS) + ('paper',)}")
        # families with no isotropic one have no direction quadrature: a preset leaves network_quadrature alone
        quadrature = ("network_quadrature",) if uses_direction_quadrature(fields_.get("filament_families")) else ()

        def at(preset: dict[str, Any]) -> "Scene":
            # a preset's far-field size follows a small container it does not know of (h_far ≤ domain_size/4)
            base = dict(preset)
            if not quadrature:
                base.pop("network_quadrature", None)
            size = fields_.get("domain_size")
            if "h_far" in base and "h_far" not in fields_ and isinstance(size, (int, float)) and size > 0:
                base["h_far"] = min(base["h_far"], size / 4)
            return cls(**{**base, **fields_})

        scene, table, which = at(QUALITY_PRESETS[quality]), QUALITY_PRESETS[quality], "the five-field preset"
        if scene.geometry == "axisymmetric":
            scene, table, which = (at(AXISYMMETRIC_QUALITY_PRESETS[quality]), AXISYMMETRIC_QUALITY_PRESETS[quality],
                                   "the axisymmetric preset")
        if scene.resolved_formulation == "reduced":
            scene, table = at(REDUCED_QUALITY_PRESETS[quality]), REDUCED_QUALITY_PRESETS[quality]
            which = f"the reduced form's preset, not the five-field one ({_why_reduced(scene)})"
        # a preset that switched table or capped h_far because of the scene says so (issue 40 item 5): ngcyto run
        # prints it and summary.json carries it; not a field (a scene's identity is its fields)
        taken = ", ".join(f"{k} {getattr(scene, k)}" for k in ("h_bead", "h_far") + quadrature
                          if k in table and k not in fields_)
        capped = " (h_far capped at domain_size/4)" if "h_far" in table and scene.h_far < table["h_far"] \
            and "h_far" not in fields_ else ""
        object.__setattr__(scene, "preset_note", f"{quality}: {which}: {taken}{capped}")
        return scene

    #: what :meth:`preset` chose for this scene (``None`` for a scene not made by a preset)
    preset_note = None

    @classmethod
    def from_physical(cls, *, quality: str | None = None, **values: Any) -> "Scene":
        """A scene from physical quantities, converted exactly by Table 1 with the bead diameter as the unit of
        length (:mod:`ngcyto.physical`): ``bead_diameter`` (or ``bead_radius``), ``speed``, ``stiffness`` (c)
        and any of ``travel``, ``t_ve``, ``k``, ``mu``, ``hold_time`` — strings such as ``"1 um"``, pint
        Quantities, or SI numbers; other keyword arguments are scene fields (``alpha=1.05``).  The scene keeps
        a, V and c (its ``scales``), so its results carry SI columns beside the nondimensional ones.

        >>> Scene.from_physical(bead_diameter="1 um", speed="1 um/s", stiffness="100 Pa", t_ve="2 s",
        ...                     k="1e-14 m^4/(N s)", travel="100 nm").tau_ve
        2.0
        """
        from .physical import PHYSICAL_INPUTS

        physical = {k: values.pop(k) for k in list(values) if k in PHYSICAL_INPUTS}
        data = {"physical": physical, **values}
        if quality is not None:
            data["quality"] = quality
        return cls.from_dict(data)

    def physical(self) -> dict[str, float]:
        """SI values of this scene (a, V, c, units of time and force, travel, hold, t_ve, k, μ, the drained
        modulus and D_p = k M; :func:`ngcyto.physical.physical_values`); empty without physical scales."""
        return dict(self._physical_values)

    @cached_property  # D_p needs the small-strain moduli (a mesh and an AD evaluation): once per scene
    def _physical_values(self) -> dict[str, float]:
        from .physical import physical_values

        return physical_values(self)

    # ------------------------------------------------------------------ dictionaries and TOML
    def to_dict(self, grouped: bool = False) -> dict[str, Any]:
        """Every field, flat (``{"tau_ve": 1.0, …}``) or by group (``{"material": {"tau_ve": 1.0, …}, …}``)."""
        if grouped:
            return {g: {f.name: getattr(getattr(self, g), f.name) for f in fields(cls)} for g, cls in GROUPS.items()}
        return {name: getattr(getattr(self, group), name) for name, (group, _) in FIELDS.items()}

    def identity(self) -> dict[str, Any]:
        """The fields that decide the numbers (all but the ``execution`` ones — solver, compilation, … — and the
        ``reporting`` ones, the physical scales): what names a sweep point and what two runs must share to be
        the same result."""
        ignored = set(field_names(execution=True)) | set(field_names(reporting=True))
        if not self.has_brinkman:  # e.g. a Darcy sweep point is the same whatever Brinkman's walls would be
            ignored |= set(BRINKMAN_ONLY_FIELDS)
        if not self.has_darcy_flow:  # a Brinkman point is the same whatever Darcy's flux would be
            ignored |= set(DARCY_ONLY_FIELDS)
        return {k: v for k, v in self.to_dict().items() if k not in ignored}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Scene":
        """Flat fields, group tables (``{"material": {...}}``) or both; ``quality`` expands a preset."""
        flat: dict[str, Any] = {}
        physical: dict[str, Any] = {}
        for key, value in data.items():
            if key in GROUPS:
                if not isinstance(value, dict):
                    raise ValueError(f"[{key}]: expected a table of {GROUPS[key].__name__} fields, got {value!r}")
                for name, v in value.items():
                    if FIELDS.get(name, (None,))[0] != key:
                        where = f"; it belongs in [{FIELDS[name][0]}]" if name in FIELDS else \
                            _did_you_mean(name, [f.name for f in fields(GROUPS[key])])
                        raise ValueError(f"[{key}] {name!r}: not a field of this group{where}")
                    flat[name] = v
            elif key == "physical":  # quantities converted by Table 1 (ngcyto.physical)
                if not isinstance(value, dict):
                    raise ValueError(f"[physical]: expected a table of quantities, got {value!r}")
                physical = value
            elif key == "quality" or key in FIELDS or key in REMOVED_FIELDS:
                flat[key] = value
            else:
                raise ValueError(f"unknown scene field {key!r}{_did_you_mean(key, list(FIELDS) + list(GROUPS))}; "
                                 f"known fields: {sorted(FIELDS)}")
        for k, v in flat.items():  # infinity as TOML and strict JSON write it ("inf"; ngcyto.jsonio)
            if isinstance(v, str) and v.strip().lower() in ("inf", "+inf", "infinity") and k in FIELDS and \
                    isinstance(FIELDS[k][1].default, (int, float)):
                flat[k] = math.inf
        if physical:
            from .physical import nondimensional_fields

            converted = nondimensional_fields(physical)
            both = sorted(set(converted) & set(flat))
            if both:
                raise ValueError(f"{both[0]} is given twice: as a scene field and through [physical]; keep one")
            flat.update(converted)
        if "quality" in flat:  # a preset expands into its fields; explicit fields win
            return cls.preset(flat.pop("quality"), **flat)
        return cls(**flat)

    @classmethod
    def from_toml_text(cls, text: str) -> "Scene":
        """A scene from TOML text (what :meth:`to_toml` returns; grouped tables or the flat ``[scene]``)."""
        return cls.from_dict(toml_tables(tomllib.loads(text)))

    @classmethod
    def from_toml(cls, path: str | Path) -> "Scene":
        """A scene TOML file: one table per group, or the flat ``[scene]`` table of earlier versions."""
        try:
            with open(path, "rb") as fh:
                data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as err:
            raise ValueError(f"{path}: not valid TOML: {err}") from None
        try:
            return cls.from_dict(toml_tables(data))
        except ValueError as err:
            raise ValueError(f"{path}: {err}") from None

    def to_toml(self, path: str | Path | None = None) -> str:
        lines: list[str] = []
        for group, values in self.to_dict(grouped=True).items():
            lines.append(f"[{group}]")
            # TOML has no null: an omitted key means the default (None)
            lines += [f"{k} = {toml_value(v)}" for k, v in values.items() if v is not None]
            lines.append("")
        text = "\n".join(lines)
        if path is not None:
            Path(path).write_text(text)
        return text

    @staticmethod
    def describe() -> str:
        """Every field with its group, default, unit, allowed values and meaning (the CLI's help)."""
        out = []
        for group, cls in GROUPS.items():
            out.append(f"[{group}]  {cls.__doc__.splitlines()[0]}")
            for f in fields(cls):
                m = meta(f.name)
                unit = f" [{m.unit}]" if m.unit else ""
                out.append(f"  {f.name} = {f.default!r}{unit}  ({m.allowed}): {m.doc}")
        return "\n".join(out)


def toml_tables(data: dict[str, Any]) -> dict[str, Any]:
    """A scene file's tables as :meth:`Scene.from_dict` takes them: the flat ``[scene]`` table of earlier
    versions merged with the group tables."""
    data = dict(data)
    return {**data.pop("scene", {}), **data}


def _why_reduced(scene: Scene) -> str:
    """Why a scene resolves to the reduced form (:attr:`Scene.resolved_formulation`), for a preset's note."""
    if scene.formulation == "reduced":
        return "formulation='reduced' given"
    if not scene.has_fluid_flow:
        return "an impermeable scene, tau_pe = inf, has no pore flow for the five-field system"
    if scene.discretization != "taylor-hood":
        return f"discretization={scene.discretization!r}: the five-field system is Taylor-Hood"
    return "alpha = 1: the five-field Jacobian is singular without pre-stretch"


def structure_key(scene: Scene) -> tuple:
    """What a built Problem depends on beyond its Parameters: two scenes with equal keys share forms.

    The non-``runtime`` fields and what the runtime ones decide about the unknowns: τ_ve and θ_ve are
    Parameters only while the Maxwell branch has history; τ_pe and τ_vis are Parameters whenever the unknowns
    are the same (finite τ_pe; Brinkman or not).
    """
    runtime = set(field_names(runtime=True))
    fixed = tuple((k, v) for k, v in scene.to_dict().items() if k not in runtime)
    extra = (("has_history", scene.has_history), ("has_fluid_flow", scene.has_fluid_flow),
             ("has_brinkman", scene.has_brinkman), ("has_flux_unknown", scene.has_flux_unknown),
             ("resolved_formulation", scene.resolved_formulation),
             ("wall_layer_thicknesses", scene.wall_layer_thicknesses))  # the mesh follows δ(τ_vis, τ_pe)
    if not scene.has_history:
        extra += (("theta_ve", scene.theta_ve), ("maxwell_branches", scene.maxwell_branches))
    return fixed + extra


def builtin_scenes() -> list[str]:
    """Names of the scenes shipped with ngcyto (``regime-I`` … ``regime-VII``)."""
    from importlib import resources

    return sorted(p.name[:-5] for p in (resources.files("ngcyto") / "scenes").iterdir() if p.name.endswith(".toml"))


def load_scene(ref: str | Path, base_dir: str | Path | None = None) -> Scene:
    """A shipped scene by name (``"regime-IV"``) or a scene TOML file (relative to ``base_dir``)."""
    from importlib import resources

    ref_s = str(ref)
    if ref_s in builtin_scenes():
        return Scene.from_toml(resources.files("ngcyto") / "scenes" / f"{ref_s}.toml")
    path = Path(ref_s)
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    if not path.exists():
        raise ValueError(f"scene {ref_s!r}: neither a shipped scene {builtin_scenes()} nor an existing TOML file")
    return Scene.from_toml(path)
