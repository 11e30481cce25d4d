"""Scenes: a frozen, validated description of one simulation.

Every field defaults to the paper's value (Table 1, Sections 2.2–4); ``Scene()``
is the regime-V bead pull (τ_ve = τ_pe = 1).  Invalid input raises
``ValueError`` naming the field, the value and the allowed range.  Scenes
round-trip through TOML (``Scene.from_toml`` / ``Scene.to_toml``); unknown
keys are rejected.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

DISCRETIZATIONS = ("taylor-hood", "p1-stabilized")
ARRANGEMENTS = ("maxwell", "sls")
VE_WEIGHTS = ("paper", "exact-linear")
SPLITS = ("j-2/d", "j-2")
OUTER_BCS = ("clamped", "traction-free")
INTEGRATORS = ("midpoint", "backward-euler")
STAB_MODULI = ("filament", "eq38")
EXPERIMENTS = ("bead-pull", "confined-compression")
PREDICTORS = ("tangent", "none")
FORMULATIONS = ("reduced", "seven-field", "five-field", "auto")
PORE_SHELLS = ("auto", "pointwise")

# Mesh and time-stepping presets (issue 6; error and cost measured by studies/presets.py, see docs/performance.md
# "Quality presets").  All use adaptive steps with the exact-linear Maxwell weight, which stays exact for
# steps far longer than τ_ve (docs/model.md, note 8); the paper's weight needs Δt ≪ τ_ve.  Since 2026-12-16 they
# set ``formulation = "auto"``: the five-field system wherever it applies (finite τ_pe, Darcy, Taylor–Hood, α > 1),
# whose E_A converges to the limit all three formulations' h/4 references point to, on a coarser mesh than
# the reduced form needs (docs/performance.md "Quality presets").  Scenes it does not cover (τ_pe = ∞, Brinkman,
# P1-stabilized, α = 1, an explicit formulation = "reduced") get REDUCED_QUALITY_PRESETS, the presets until then.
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


@dataclass(frozen=True)
class Scene:
    """One bead-pull simulation (nondimensional: lengths on a, time on a/V, stresses on c).

    Physics
    -------
    tau_ve : viscoelastic timescale τ_ve = V t_ve / a (Table 1); ``inf`` = no relaxation.
    tau_pe : poroelastic timescale τ_pe = V a / (c k); ``inf`` = impermeable (incompressible mixture).
    tau_vis : viscous timescale τ_vis = V μ / (c a) of the Brinkman term (Section 5.2); ``None``
        (omitted in TOML) = Darcy flow.  With a finite τ_pe it adds the perfusion velocity w as an
        unknown with no-slip on every surface.
    theta_ve : Maxwell-to-hyperelastic stress ratio θ_ve (Eq. 17); 0 = no Maxwell branch.
    alpha : filament pre-stretch α ≥ 1 (Eq. 16).
    phi0 : initial porosity φ0 (Eq. 4a); enters only the force split of Eqs. 42–43.
    h_over_r : pore-shell thickness ratio H/R (Eq. 19; text 0.077, Table 1 0.125: docs/model.md, note 1).
    viscoelastic_arrangement : ``"maxwell"`` — the skeleton stress is the Maxwell branch alone
        (relaxes to zero); ``"sls"`` — Eq. 22 read literally, S_hyp + S_ve (standard linear solid).
    viscoelastic_weight : weight of the increment in the exponential update Eq. 40:
        ``"paper"`` exp(−Δt/2τ_ve); ``"exact-linear"`` (τ/Δt)(1 − exp(−Δt/τ)) (docs/model.md, note 8).
    isochoric_split : ``"j-2/d"`` C̄ = J^(-2/d) C (stress-free reference) or ``"j-2"`` (paper text).

    Experiment
    ----------
    experiment : ``"bead-pull"`` (Section 4) or ``"confined-compression"`` (1D consolidation,
        Terzaghi; uses ``load``, ``column_height``, ``hold_time`` as its duration and ``h_bead``
        as its element size).
    load : step traction on the drained top of the column (compressive for load > 0).
    column_height : height of the column (its width is a tenth of it).
    domain_size : side L of the square (≥ 5 bead diameters).
    displacement : bead travel Δx during loading at unit speed.
    hold_time : duration of the hold after loading.
    outer_boundary : ``"clamped"`` (default, docs/model.md, note 11) or ``"traction-free"`` (gives F = 0).
    output_times : times at which the fields p, p_fl, p_pore are written (VTK); times after the run are skipped.

    Numerics
    --------
    discretization : ``"taylor-hood"`` (P2 u / P1 p) or ``"p1-stabilized"`` (Eq. 37).
    alpha_s : stabilization parameter α_s of Eq. 37.
    stabilization_modulus : modulus in Eq. 37: ``"filament"`` (c = 1) or ``"eq38"`` (μ_e, floored).
    h_bead, h_far : element size on the bead and at the outer boundary.
    layer_refinement : growth rate of the element size along the shear layers y = ±a
        (h = h_bead + layer_refinement·|x|, capped at h_far; 0 = plain Netgen grading, the default).
        0.1 (set by the "standard" and "publication" presets) makes E_A converge under refinement at
        α = 1.012 (docs/performance.md "Mesh convergence"); with the reduced form at h_bead = 0.05 it costs 1.8× the
        DOFs for little gain.
    symmetric : mesh the half domain y ≥ 0 with a symmetry line.
    quadrature_degree : degree of the volume quadrature (even; default ``None`` = 2 × the displacement
        order: 4 for Taylor–Hood, 6 points per triangle; 2 for P1-stabilized, 3 points).  The
        history S_ve lives at these points.  The least allowed value, 2 × the displacement order, is
        NGSolve's default for a stiffness and the least rule on which the history's elementwise L2
        projection (bead traction force) is not singular; higher degrees only cost (docs/performance.md "Quadrature").
    time_integrator : ``"midpoint"`` (paper) or ``"backward-euler"`` for the Darcy flux.
    formulation : ``"reduced"`` (default: u and p_pore, the other fields eliminated exactly) or
        ``"seven-field"``, the paper's monolithic system of Eqs. 36a–e / 37 (u, p, ΔV_f, p_pore, w; P1 for
        all but u — all P1 with ``"p1-stabilized"``, the paper's elements; Darcy scenes only); kept to
        measure what the reduction buys (docs/model.md "Unknowns each scene builds"); ``"five-field"``, the same
        without w (u, p, ΔV_f, p_pore; Taylor–Hood only): Darcy's w eliminated exactly, the pore-shell energy
        of the P1 volume change ΔV_f instead of the pointwise J − 1 (docs/performance.md "Quality presets"); ``"auto"``
        (what the quality presets set): five-field where it applies (finite τ_pe, Darcy, Taylor–Hood,
        α > 1), reduced elsewhere (:attr:`resolved_formulation`).
    pore_shell : the reduced form's pore-shell energy Ψ_fl(J − 1) (Eq. 19): ``"auto"`` (default) keeps it where
        the pore fluid can flow and leaves it out where it cannot (τ_pe = ∞: ΔV_f ≡ 0, so Ψ_fl and its stress
        vanish in the continuum, while evaluated pointwise it stiffens the part of J − 1 the P1 pressure leaves
        free — E_A 2.7 % high at h_bead 0.05, docs/model.md, choice 16); ``"pointwise"`` keeps it always (until
        2026-12-16).
    dt : ``"paper"`` (Eq. 41 with ``alpha_cfl``), ``"adaptive"`` (error-controlled, see
        :mod:`ngcyto.stepping`) or a positive number.
    dt_tolerance : adaptive steps: allowed local error of the observables (bead forces), relative
        to their largest magnitude so far.
    dt_max : adaptive steps: the largest step.
    loading_steps_min : adaptive steps: at least this many loading steps (the cap that keeps the
        10 %-exclusion of Eq. 45 resolved, docs/model.md, note 6).
    alpha_cfl : CFL number of Eq. 41.
    hold_dt_growth : factor by which each hold step exceeds the previous one (1 = uniform, the paper;
        up to 2).  The first hold step equals the loading step and the hold still ends exactly at
        ``hold_time``; relaxation is fastest right after loading, so a graded hold keeps the
        accuracy of the early hold at a fraction of the steps (sweeps use 1.3).  Loading steps
        stay uniform, so E_A (Eq. 45) is unaffected (docs/model.md, note 6).
    newton_rtol, newton_atol, newton_max_iterations, max_step_halvings : Newton controls.
    newton_predictor : ``"tangent"`` (default) starts each step from the linearized response to the
        new boundary data; ``"none"`` starts from the old state with only the boundary values moved
        (needs ~2× the iterations, and fails at τ_ve ≲ 1e-3 with Δt ≫ τ_ve).
    """

    tau_ve: float = 1.0
    tau_pe: float = 1.0
    tau_vis: float | None = None
    theta_ve: float = 0.835
    alpha: float = 1.012
    phi0: float = 0.8
    h_over_r: float = 0.077
    viscoelastic_arrangement: str = "maxwell"
    viscoelastic_weight: str = "paper"
    isochoric_split: str = "j-2/d"
    experiment: str = "bead-pull"
    load: float = 1e-4
    column_height: float = 1.0
    domain_size: float = 100.0
    displacement: float = 0.1
    hold_time: float = 1.0
    outer_boundary: str = "clamped"
    output_times: tuple[float, ...] = (0.1, 0.2)
    discretization: str = "taylor-hood"
    alpha_s: float = 0.2
    stabilization_modulus: str = "filament"
    h_bead: float = 0.05
    h_far: float = 10.0
    layer_refinement: float = 0.0
    symmetric: bool = True
    quadrature_degree: int | None = None
    time_integrator: str = "midpoint"
    formulation: str = "reduced"
    pore_shell: str = "auto"
    dt: float | str = "paper"
    alpha_cfl: float = 0.5
    dt_tolerance: float = 1e-3
    dt_max: float = 0.1
    loading_steps_min: int = 10
    hold_dt_growth: float = 1.0
    newton_rtol: float = 1e-9
    newton_atol: float = 1e-12
    newton_max_iterations: int = 25
    max_step_halvings: int = 6
    newton_predictor: str = "tangent"

    # ------------------------------------------------------------------ validation
    def __post_init__(self) -> None:
        def num(name: str, lo: float, hi: float, *, lo_open=False, hi_open=False, allow_inf=False, integer=False):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"{name}={v!r}: expected a number")
            if integer and not float(v).is_integer():
                raise ValueError(f"{name}={v!r}: expected an integer")
            if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
                raise ValueError(f"{name}={v!r}: must be finite" + (" or +inf" if allow_inf else ""))
            bad = (v < lo or (lo_open and v == lo)) or (v > hi or (hi_open and v == hi))
            if bad:
                lb = "(" if lo_open else "["
                rb = ")" if hi_open else "]"
                raise ValueError(f"{name}={v!r}: allowed range {lb}{lo}, {hi}{rb}")
            object.__setattr__(self, name, int(v) if integer else float(v))

        def choice(name: str, allowed: tuple[str, ...]):
            v = getattr(self, name)
            if v not in allowed:
                raise ValueError(f"{name}={v!r}: allowed values {allowed}")

        inf = math.inf
        num("tau_ve", 0, inf, lo_open=True, allow_inf=True)
        num("tau_pe", 0, inf, lo_open=True, allow_inf=True)
        if self.tau_vis is not None:
            if isinstance(self.tau_vis, bool) or not isinstance(self.tau_vis, (int, float)) \
                    or not math.isfinite(self.tau_vis) or self.tau_vis <= 0:
                raise ValueError(f"tau_vis={self.tau_vis!r}: allowed range (0, inf) (finite), "
                                 "or omit it (None) for Darcy flow")
            object.__setattr__(self, "tau_vis", float(self.tau_vis))
        num("theta_ve", 0, 1e3)
        num("alpha", 1.0, 2.0)
        num("phi0", 0, 1, lo_open=True, hi_open=True)
        num("h_over_r", 0, 10, lo_open=True)
        num("domain_size", 5.0, 1e4)
        num("load", -1.0, 1.0)
        num("column_height", 0, 1e3, lo_open=True)
        num("displacement", 0, 0.45, lo_open=True)
        num("hold_time", 0, 1e6)
        num("alpha_s", 0, 100)
        num("h_bead", 0, 1.0, lo_open=True)
        num("h_far", 0, 1e3, lo_open=True)
        num("layer_refinement", 0, 10)
        num("alpha_cfl", 0, 10, lo_open=True)
        num("hold_dt_growth", 1.0, 2.0)
        num("newton_rtol", 0, 1e-2, lo_open=True)
        num("newton_atol", 0, 1e-2, lo_open=True)
        num("newton_max_iterations", 1, 1000, integer=True)
        num("max_step_halvings", 0, 30, integer=True)
        choice("experiment", EXPERIMENTS)
        choice("viscoelastic_arrangement", ARRANGEMENTS)
        choice("viscoelastic_weight", VE_WEIGHTS)
        choice("isochoric_split", SPLITS)
        choice("outer_boundary", OUTER_BCS)
        choice("discretization", DISCRETIZATIONS)
        choice("stabilization_modulus", STAB_MODULI)
        choice("time_integrator", INTEGRATORS)
        choice("newton_predictor", PREDICTORS)
        choice("formulation", FORMULATIONS)
        choice("pore_shell", PORE_SHELLS)
        if self.formulation not in ("reduced", "auto"):
            if not self.has_darcy_flow:
                got = "tau_pe=inf (no pore flow)" if not self.has_fluid_flow else f"tau_vis={self.tau_vis!r} (Brinkman)"
                raise ValueError(f"formulation={self.formulation!r}: built for Darcy flow only (finite tau_pe, "
                                 f"tau_vis omitted), got {got}; use formulation='reduced'")
            if self.formulation == "five-field" and self.discretization != "taylor-hood":
                # measured: with P1 and Eq. 37 on p the Terzaghi settlement error grew under refinement
                # (0.96 % → 1.20 % from h = 0.1 to 0.05); the seven-field system is the paper's all-P1 one
                raise ValueError(f"formulation='five-field' needs discretization='taylor-hood', got "
                                 f"{self.discretization!r} (use 'seven-field' for the paper's all-P1 system)")
        if not isinstance(self.symmetric, bool):
            raise ValueError(f"symmetric={self.symmetric!r}: expected true or false")
        if self.quadrature_degree is not None:
            lo = 2 * self.displacement_order
            v = self.quadrature_degree
            allowed = f"allowed even degrees {lo}, {lo + 2}, …, 12 for discretization={self.discretization!r}"
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not float(v).is_integer():
                raise ValueError(f"quadrature_degree={v!r}: {allowed}, or omit it for {lo}")
            if not (lo <= v <= 12) or int(v) % 2:
                why = " (a lower degree cannot carry the history's L2 projection)" if v < lo else ""
                raise ValueError(f"quadrature_degree={v!r}: {allowed}{why}")
            object.__setattr__(self, "quadrature_degree", int(v))
        if self.h_bead > self.h_far:
            raise ValueError(f"h_bead={self.h_bead!r}: must not exceed h_far={self.h_far!r}")
        if self.h_far > self.domain_size / 4:
            raise ValueError(f"h_far={self.h_far!r}: allowed range (0, domain_size/4 = {self.domain_size / 4}]")
        num("dt_tolerance", 0, 0.1, lo_open=True)
        num("dt_max", 0, 10, lo_open=True)
        num("loading_steps_min", 2, 10000, integer=True)
        if isinstance(self.dt, str):
            if self.dt not in ("paper", "adaptive"):
                raise ValueError(f"dt={self.dt!r}: allowed 'paper', 'adaptive' or a positive number")
        else:
            num("dt", 0, 10, lo_open=True)
        if self.viscoelastic_arrangement == "maxwell" and self.theta_ve == 0:
            raise ValueError(
                "theta_ve=0.0: allowed range (0, 1000] with viscoelastic_arrangement='maxwell' "
                "(the Maxwell branch is the only skeletal stiffness); use 'sls' for a purely hyperelastic skeleton"
            )
        try:
            times = tuple(float(t) for t in self.output_times)
        except TypeError:
            raise ValueError(f"output_times={self.output_times!r}: expected a list of numbers") from None
        for t in times:
            if not (math.isfinite(t) and t >= 0):
                raise ValueError(f"output_times contains {t!r}: allowed range [0, inf); times after the hold are skipped")
        object.__setattr__(self, "output_times", times)

    # ------------------------------------------------------------------ derived
    @property
    def displacement_order(self) -> int:
        """Polynomial order of the displacement (and of the geometry): 2 for Taylor–Hood, 1 for P1."""
        return 2 if self.discretization == "taylor-hood" else 1

    @property
    def has_fluid_flow(self) -> bool:
        """True when the pore fluid moves (finite τ_pe): a pore-pressure diffusion equation is built."""
        return math.isfinite(self.tau_pe)

    @property
    def resolved_formulation(self) -> str:
        """The formulation a Problem builds: ``formulation``, with ``"auto"`` resolved to ``"five-field"``
        where it applies (finite τ_pe, Darcy flow, Taylor–Hood, a pre-stretched network α > 1) and to
        ``"reduced"`` elsewhere."""
        if self.formulation != "auto":
            return self.formulation
        # α = 1: without pre-stretch the linearized network has no shear stiffness (1 − 1/α = 0); the
        # five-field Jacobian is then singular at rest (measured: the first Newton step of a bead pull at
        # h_bead 0.025 took the residual from 1e-4 to 1e3), while the reduced form's pointwise pore shell
        # stiffens those modes; at α = 1.001 the five-field system converges
        prestretched = self.alpha > 1.0
        return "five-field" if self.has_darcy_flow and prestretched and self.discretization == "taylor-hood" \
            else "reduced"

    @property
    def has_brinkman(self) -> bool:
        """True when the perfusion velocity w is an unknown (Brinkman flow with a finite τ_pe)."""
        return self.tau_vis is not None and self.has_fluid_flow

    @property
    def has_darcy_flow(self) -> bool:
        """True when the pore fluid moves by Darcy's law alone (finite τ_pe, no Brinkman term): the scenes
        the seven- and five-field systems are built for."""
        return self.has_fluid_flow and not self.has_brinkman

    @property
    def has_history(self) -> bool:
        """True when the Maxwell branch relaxes (finite τ_ve and θ_ve > 0): history at integration points."""
        return math.isfinite(self.tau_ve) and self.theta_ve > 0

    @property
    def initial_adaptive_step(self) -> float:
        """First step of ``dt="adaptive"``: a quarter of the loading cap (it grows from there)."""
        span = self.loading_time if self.loading_time > 0 else self.hold_time
        return min(self.dt_max, span / self.loading_steps_min) / 4

    @property
    def loading_time(self) -> float:
        """Duration of the loading phase: the ramp at unit speed (bead) or 0 (step load)."""
        return self.displacement if self.experiment == "bead-pull" else 0.0

    def time_step(self, h_min: float) -> float:
        """Δt of Eq. 41 (``dt="paper"``), the fixed ``dt``, or the first adaptive step."""
        if self.dt == "adaptive":
            return self.initial_adaptive_step
        if self.dt == "paper":
            return min(0.01 * self.tau_ve, self.alpha_cfl * h_min)
        return float(self.dt)

    def replace(self, **changes: Any) -> "Scene":
        return dataclasses.replace(self, **changes)

    @classmethod
    def preset(cls, quality: str, **fields_: Any) -> "Scene":
        """A scene at a quality preset (``"draft"``, ``"standard"``, ``"publication"``); explicit
        ``fields_`` override the preset.  The preset is :data:`QUALITY_PRESETS` where the scene resolves
        to a formulation with the volume change as an unknown (five- or seven-field), else
        :data:`REDUCED_QUALITY_PRESETS` (the reduced form needs a finer mesh for the same error)."""
        if quality not in QUALITY_PRESETS:
            raise ValueError(f"quality={quality!r}: allowed values {tuple(QUALITY_PRESETS)}")
        scene = cls(**{**QUALITY_PRESETS[quality], **fields_})
        if scene.resolved_formulation == "reduced":
            scene = cls(**{**REDUCED_QUALITY_PRESETS[quality], **fields_})
        return scene

    # ------------------------------------------------------------------ TOML
    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Scene":
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known - {"quality"})
        if unknown:
            raise ValueError(f"unknown scene field(s) {unknown}; known fields: {sorted(known)}")
        data = dict(data)
        for k in ("tau_ve", "tau_pe"):
            if isinstance(data.get(k), str) and data[k].strip().lower() in ("inf", "+inf", "infinity"):
                data[k] = math.inf
        if "output_times" in data and isinstance(data["output_times"], list):
            data["output_times"] = tuple(data["output_times"])
        if "quality" in data:  # a preset expands into its fields; explicit fields win
            return cls.preset(data.pop("quality"), **data)
        return cls(**data)

    @classmethod
    def from_toml(cls, path: str | Path) -> "Scene":
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
        data = data.get("scene", data)
        return cls.from_dict(data)

    def to_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def to_toml(self, path: str | Path | None = None) -> str:
        lines = ["[scene]"]
        for k, v in self.to_dict().items():
            if v is None:  # TOML has no null: an omitted key means the default (None)
                continue
            lines.append(f"{k} = {_toml_value(v)}")
        text = "\n".join(lines) + "\n"
        if path is not None:
            Path(path).write_text(text)
        return text


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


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
