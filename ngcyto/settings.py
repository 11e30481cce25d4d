"""The groups of a scene, one frozen validated dataclass per concern, and the metadata on their fields.

Every field carries what other modules need to know about it (:class:`Meta`): its group, whether a built
:class:`~ngcyto.problem.Problem` sees it only through a ``Parameter`` or a Python-side control (``runtime``:
one Problem, and its compiled forms, can run scenes that differ only in runtime fields), whether it changes
the numbers at all (``execution`` fields — linear solver, compilation, pressure-level mechanism, chord steps —
change cost, not results, and are left out of a sweep point's identity), whether a sweep or a surrogate may
use it as an axis (``sweepable``), its unit, its allowed values and its documentation.  :mod:`ngcyto.sweeps`,
:mod:`ngcyto.surrogate`, the Problem cache and the CLI read these instead of keeping lists of field names.

Cross-group rules (a five-field system needs Taylor–Hood, h_bead ≤ h_far, …) are checked by
:class:`~ngcyto.scene.Scene`; everything a single field can say about itself is checked here, with an error
naming the field, the value and the allowed range.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable

from .indentation_scene import geometry_following_experiment, indentation_rules  # noqa: F401 (re-exported)
from .loading import MAX_CREEP_FORCE, check_force_trace, check_trace
from .filaments import check_filament_families, family_option_rules
from .coordinates import COORDINATES
from .laws import check_matrix_laws
from .relaxation import POWER_LAW_RANGE, check_maxwell_branches

# choices shared with the modules that act on them (they import these; of ngcyto this module imports the checks of
# ngcyto.loading, .relaxation, .filaments, .laws, .indentation_scene and the names of ngcyto.coordinates, which
# import nothing of ngcyto but the kinematics and ngcyto.entries)
LINEAR_SOLVERS = ("auto", "pardiso", "umfpack", "sparsecholesky")
PRESSURE_LEVELS = ("auto", "shift", "multiplier")
COMPILE_MODES = ("none", "fast", "real")
BATCH_COMPILE_MODES = COMPILE_MODES + ("auto",)  # a sweep's or a fit's: "auto" = real from enough points
EXPERIMENTS = ("bead-pull", "confined-compression", "indentation")
INDENTERS = ("flat", "sphere")
GEOMETRIES = tuple(COORDINATES)  # the coordinate systems ngcyto.coordinates implements
OUTER_SHAPES = ("box", "sphere")
NETWORKS = ("auto", "axes", "isotropic")
#: the degrees scipy's Lebedev rules exist for (the isotropic network's direction quadrature)
LEBEDEV_DEGREES = (3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31, 35, 41, 47, 53, 59, 65, 71, 77, 83, 89,
                   95, 101, 107, 113, 119, 125, 131)
FORMULATIONS = ("reduced", "seven-field", "five-field", "auto")
RELAXATIONS = ("exponential", "power-law")
LOADINGS = ("ramp-hold", "trace", "cycles", "oscillation", "creep", "force-trace")
#: the loadings that hold a force on the bead (its displacement is an unknown) instead of prescribing its path
FORCE_LOADINGS = ("creep", "force-trace")


@dataclass(frozen=True)
class Meta:
    """What a scene field is (stored in ``dataclasses.field(metadata={"ngcyto": Meta(...)})``)."""

    doc: str
    unit: str = ""
    runtime: bool = False
    execution: bool = False
    sweepable: bool = False
    check: Callable[[str, Any], Any] | None = None
    allowed: str = ""  # the allowed values, for documentation (the check says it in its errors)
    reporting: bool = False  # only how results are reported (physical scales): not part of a result's identity


def param(default: Any, doc: str, *, check: Callable | None = None, unit: str = "", runtime: bool = False,
          execution: bool = False, sweepable: bool = False, reporting: bool = False) -> Any:
    """A scene field with its metadata; ``check(name, value)`` validates and returns the normalized value."""
    allowed = getattr(check, "allowed", "")
    return dataclasses.field(default=default, metadata={"ngcyto": Meta(doc, unit, runtime, execution, sweepable,
                                                                       check, allowed, reporting)})


# ---------------------------------------------------------------------------------------------- checks
def plain(v: Any) -> Any:
    """A NumPy scalar as the Python number it holds (so that scenes store, print and write plain numbers:
    ``tau_ve=0.39``, not ``np.float64(0.39)``); anything else unchanged."""
    return v.item() if type(v).__module__ == "numpy" and hasattr(v, "item") and getattr(v, "ndim", 1) == 0 else v


def number(lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False, allow_inf: bool = False,
           integer: bool = False) -> Callable[[str, Any], float | int]:
    """A number in [lo, hi] (open ends as asked), +inf if allowed, an integer if asked."""
    lb, rb = "(" if lo_open else "[", ")" if hi_open else "]"

    def check(name: str, v: Any) -> float | int:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"{name}={v!r}: expected a number")
        if integer and not float(v).is_integer():
            raise ValueError(f"{name}={v!r}: expected an integer")
        if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
            raise ValueError(f"{name}={v!r}: must be finite" + (" or +inf" if allow_inf else ""))
        if (v < lo or (lo_open and v == lo)) or (v > hi or (hi_open and v == hi)):
            raise ValueError(f"{name}={v!r}: allowed range {lb}{lo}, {hi}{rb}")
        return int(v) if integer else float(v)

    check.allowed = f"{lb}{lo}, {hi}{rb}" + (" or inf" if allow_inf else "") + (" (integer)" if integer else "")
    return check


def choice(*values: str) -> Callable[[str, Any], str]:
    def check(name: str, v: Any) -> str:
        if v not in values:
            raise ValueError(f"{name}={v!r}: allowed values {values}")
        return v

    check.allowed = " | ".join(repr(x) for x in values)
    return check


def boolean(name: str, v: Any) -> bool:
    if not isinstance(v, bool):
        raise ValueError(f"{name}={v!r}: expected true or false")
    return v


boolean.allowed = "true | false"


def optional_positive(omitted: str, allowed: str) -> Callable[[str, Any], float | None]:
    """A positive finite number, or None; ``omitted`` says what None means in the error message."""
    def check(name: str, v: Any) -> float | None:
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"{name}={v!r}: allowed range (0, inf) (finite), or omit it ({omitted})")
        return float(v)

    check.allowed = allowed
    return check


def optional_range(lo: float, hi: float, omitted: str) -> Callable[[str, Any], float | None]:
    """A number in [lo, hi], or None (``omitted`` says what None means)."""
    def check(name: str, v: Any) -> float | None:
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
            raise ValueError(f"{name}={v!r}: allowed range [{lo:g}, {hi:g}], or omit it ({omitted})")
        return float(v)

    check.allowed = f"[{lo:g}, {hi:g}], or omitted ({omitted})"
    return check


def optional_exponent(name: str, v: Any) -> float | None:
    """A power law's exponent β in the open interval POWER_LAW_RANGE, or None (no power law)."""
    if v is None:
        return None
    lo, hi = POWER_LAW_RANGE
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo < v < hi:
        raise ValueError(f"{name}={v!r}: allowed range ({lo:g}, {hi:g}) (open), or omit it without a power law")
    return float(v)


optional_exponent.allowed = "(0, 1), or omitted"


def step_rule(name: str, v: Any) -> float | str:
    """Δt: ``"paper"``, ``"adaptive"`` or a positive number (≤ 10)."""
    if isinstance(v, str):
        if v not in ("paper", "adaptive"):
            raise ValueError(f"{name}={v!r}: allowed 'paper', 'adaptive' or a positive number")
        return v
    return number(0, 10, lo_open=True)(name, v)


step_rule.allowed = "'paper' | 'adaptive' | (0, 10]"


def times(name: str, v: Any) -> tuple[float, ...]:
    try:
        out = tuple(float(t) for t in v)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={v!r}: expected a list of numbers") from None
    for t in out:
        if not (math.isfinite(t) and t >= 0):
            raise ValueError(f"{name} contains {t!r}: allowed range [0, inf); times after the hold are skipped")
    return out


times.allowed = "a list of times in [0, inf)"


def lebedev_degree(name: str, v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not float(v).is_integer() \
            or int(v) not in LEBEDEV_DEGREES:
        raise ValueError(f"{name}={v!r}: allowed degrees {LEBEDEV_DEGREES} (those with a Lebedev rule)")
    return int(v)


lebedev_degree.allowed = "3, 5, …, 31, 35, 41, …, 131 (Lebedev degrees)"


def optional_degree(name: str, v: Any) -> int | None:
    """An even quadrature degree (its lower bound depends on the discretization: checked by the Scene)."""
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not float(v).is_integer():
        raise ValueError(f"{name}={v!r}: allowed even degrees up to 12, or omit it for 2 × the displacement order")
    return int(v)


optional_degree.allowed = "even, 2 × displacement order … 12, or omitted"


# ---------------------------------------------------------------------------------------------- groups
class Group:
    """Base of the groups: validates each field through its metadata's ``check``."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            meta = f.metadata["ngcyto"]
            if meta.check is not None:
                object.__setattr__(self, f.name, meta.check(f.name, plain(getattr(self, f.name))))


inf = math.inf


@dataclass(frozen=True)
class Material(Group):
    """The skeleton: the filament network (Eq. 16), the Maxwell branch (Eq. 17) and the pore shell (Eq. 19)."""

    tau_ve: float = param(1.0, "viscoelastic timescale τ_ve = V t_ve / a (Table 1); inf = no relaxation",
                          check=number(0, inf, lo_open=True, allow_inf=True), unit="a/V", runtime=True, sweepable=True)
    theta_ve: float = param(0.835, "Maxwell-to-hyperelastic stress ratio θ_ve (Eq. 17); 0 = no Maxwell branch",
                            check=number(0, 1e3), runtime=True, sweepable=True)
    maxwell_branches: tuple = param(
        (), "several Maxwell branches instead of the one of tau_ve, theta_ve: a list of {theta, tau} tables (theta "
        "like theta_ve, tau like tau_ve, nondimensional), each with its own history, all driven by the network stress "
        "(docs/model.md, \"Relaxation spectra\"); omitted = the single branch", check=check_maxwell_branches,
        unit="-, a/V", runtime=True)
    relaxation: str = param(
        "exponential", "the single branch's relaxation function: 'exponential' e^(-t/tau_ve) (Eq. 23) or "
        "'power-law' (1 + t/tau_ve)^(-power_law_exponent), carried by a Prony series of Maxwell branches fitted to "
        "1 % over the run's times", check=choice(*RELAXATIONS), runtime=True)
    power_law_exponent: float | None = param(
        None, "relaxation = 'power-law': the exponent beta of (1 + t/tau_ve)^(-beta) (cytoplasm: 0.1-0.5)",
        check=optional_exponent, runtime=True, sweepable=True)
    alpha: float = param(1.012, "filament pre-stretch α ≥ 1 (Eq. 16)", check=number(1.0, 2.0), sweepable=True)
    phi0: float = param(0.8, "initial porosity φ0 (Eq. 4a); enters only the force split of Eqs. 42–43",
                        check=number(0, 1, lo_open=True, hi_open=True))
    h_over_r: float = param(0.077, "pore-shell thickness ratio H/R (Eq. 19; text 0.077, Table 1 0.125: "
                            "docs/model.md, note 1)", check=number(0, 10, lo_open=True))
    viscoelastic_arrangement: str = param(
        "maxwell", "'maxwell': the skeleton stress is the Maxwell branch alone (relaxes to zero); 'sls': Eq. 22 "
        "read literally, S_hyp + S_ve (standard linear solid)", check=choice("maxwell", "sls"))
    network: str = param(
        "auto", "filament families: 'axes' (the paper's, along the coordinate axes), 'isotropic' (directions uniform "
        "on the sphere/circle, weighted to d families; symmetric about any axis) or 'auto' (axes planar, isotropic "
        "axisymmetric)", check=choice(*NETWORKS))
    filament_families: tuple = param(
        (), "several filament families instead of the one network of `network`, `alpha`: a list of {directions, "
        "prestretch, stiffness} tables (directions 'axes', 'isotropic' or a list of vectors; prestretch α_f, < 1 "
        "pre-compressed; stiffness relative to c, default 1); the network energy is their sum (docs/model.md, "
        "\"Filament families\"); omitted = the single network", check=check_filament_families)
    matrix_laws: tuple = param(
        (), "elastic matrix energies beside the filaments, outside the Maxwell branches: a list of {law, parameters} "
        "tables of registered laws (ngcyto.laws.MATRIX_LAWS, e.g. {law = 'neo-hookean', mu = 0.05}; docs/model.md, "
        "\"Adding a law\"); omitted = none", check=check_matrix_laws)
    damage_threshold: float | None = param(
        None, "filament breakage: the largest filament stretch λ_c ≥ 1 beyond which the network is damaged (docs/model.md, "
        "\"Filament breakage\"); omitted = no damage", check=optional_range(1.0, 10.0, "no damage"))
    damage_breadth: float = param(0.05, "breakage: the stretch beyond λ_c over which the damage approaches its cap "
                                  "(d_eq = 0.99 (1 − exp(−(λ − λ_c)/breadth)))", check=number(0, 10, lo_open=True))
    damage_time: float = param(0.05, "breakage: the damage's delay time τ_d (its rate regularization)", unit="a/V",
                               check=number(0, 1e6, lo_open=True))
    healing_time: float = param(inf, "breakage: the healing time toward the current stretch's damage; inf = none",
                                unit="a/V", check=number(0, inf, lo_open=True, allow_inf=True))
    network_quadrature: int = param(
        27, "degree of the isotropic network's direction quadrature (Lebedev on the sphere: 27 = 133 directions, "
        "stress error < 1e-6 up to stretch 1.5; docs/model.md \"Isotropic network\")", check=lebedev_degree)


@dataclass(frozen=True)
class Flow(Group):
    """The cytosol: Darcy flow (Eq. 9) or Darcy–Brinkman flow (Section 5.2)."""

    tau_pe: float = param(1.0, "poroelastic timescale τ_pe = V a / (c k) (Table 1); inf = impermeable",
                          check=number(0, inf, lo_open=True, allow_inf=True), unit="a/V", runtime=True,
                          sweepable=True)
    tau_vis: float | None = param(
        None, "viscous timescale τ_vis = V μ / (c a) of the Brinkman term (Section 5.2); omitted = Darcy flow. "
        "With a finite τ_pe it adds the perfusion velocity w with no-slip on every surface",
        check=optional_positive("None for Darcy flow", "(0, inf), or omitted (None)"), unit="a/V", runtime=True,
        sweepable=True)


@dataclass(frozen=True)
class Protocol(Group):
    """The experiment and its loading: the bead pull of Section 4 or confined compression (Terzaghi)."""

    geometry: str = param("planar", "'planar' (the paper's plane-strain model: forces per unit depth) or "
                          "'axisymmetric' (a spherical bead pulled along the axis z of a body of revolution, "
                          "meshed in the meridian half-plane r ≥ 0)", check=choice(*GEOMETRIES))
    outer_shape: str = param("box", "outer boundary: 'box' (the square; a cylinder of diameter and height L when "
                             "axisymmetric) or 'sphere' (a sphere of diameter L; axisymmetric only)",
                             check=choice(*OUTER_SHAPES))
    experiment: str = param("bead-pull", "'bead-pull' (Section 4), 'confined-compression' (1D consolidation; "
                            "uses load, column_height, hold_time as its duration and h_bead as its element size) or "
                            "'indentation' (AFM indentation of a layer on a substrate, axisymmetric; h_bead is the "
                            "element size on the contact; docs/user-guide.md \"Indentation\")",
                            check=choice(*EXPERIMENTS))
    indenter: str = param("flat", "experiment = 'indentation': 'flat' (a rigid cylindrical punch of radius "
                          "indenter_radius) or 'sphere' (a rigid sphere of radius indenter_radius, frictionless "
                          "unilateral contact by a penalty energy; its contact radius grows with the depth)",
                          check=choice(*INDENTERS))
    indenter_radius: float = param(0.5, "experiment = 'indentation': the punch's or the sphere's radius (the unit of "
                                   "length a is its diameter by default)", check=number(0, 100.0, lo_open=True),
                                   unit="a")
    indenter_contact: str = param("frictionless", "experiment = 'indentation', flat punch: 'frictionless' (the face "
                                  "pushes normally, the sample slides along it) or 'bonded' (no slip on the face)",
                                  check=choice("frictionless", "bonded"))
    indentation_depth: float = param(0.01, "experiment = 'indentation', loading = 'ramp-hold': the depth reached at "
                                     "unit speed, then held (a sphere: below its radius)",
                                     check=number(0, 10.0, lo_open=True), unit="a", runtime=True)
    sample_thickness: float = param(50.0, "experiment = 'indentation': thickness of the layer on the clamped, "
                                    "impermeable substrate (the default is a half-space to 1 % for the default "
                                    "punch: docs/verification.md \"Indentation\")",
                                    check=number(0, 1e4, lo_open=True), unit="a")
    sample_radius: float = param(50.0, "experiment = 'indentation': radius of the layer (its rim is free and "
                                 "draining)", check=number(0, 1e4, lo_open=True), unit="a")
    load: float = param(1e-4, "step traction on the drained top of the column (compressive for load > 0)",
                        check=number(-1.0, 1.0), unit="c")
    column_height: float = param(1.0, "height of the column (its width is a tenth of it)",
                                 check=number(0, 1e3, lo_open=True), unit="a")
    domain_size: float = param(100.0, "side L of the square (≥ 5 bead diameters)", check=number(5.0, 1e4), unit="a")
    loading: str = param("ramp-hold", "the bead's path: 'ramp-hold' (unit speed to the travel `displacement`, then "
                         "held for `hold_time`), 'trace' (the (t, Δx) table `trace`, e.g. a measured path), 'cycles' "
                         "(triangular, unit speed, out to `amplitude` and back, `cycles` times) or 'oscillation' "
                         "(x = amplitude sin(2π frequency t) for `periods` periods), 'creep' (the total force on the bead raised to "
                         "`creep_force` over `creep_ramp`, then held for `hold_time`; the bead moves freely: magnetic "
                         "tweezers) or 'force-trace' (the (t, F) table `force_trace`); ngcyto.loading",
                         check=choice(*LOADINGS))
    amplitude: float = param(0.05, "loading = 'cycles' or 'oscillation': the bead's largest travel",
                             check=number(0, 0.45, lo_open=True), unit="a", runtime=True)
    cycles: int = param(3, "loading = 'cycles': the number of triangular cycles", check=number(1, 1000, integer=True),
                       runtime=True)
    frequency: float = param(1.0, "loading = 'oscillation': cycles per unit time (per a/V)",
                             check=number(0, 1e4, lo_open=True), unit="V/a", sweepable=True, runtime=True)
    periods: int = param(6, "loading = 'oscillation': the number of periods run (the first are the transient, "
                         "skipped by the G′, G″ estimate as their convergence says)", check=number(2, 1000, integer=True),
                         runtime=True)
    trace: tuple = param((), "loading = 'trace': the bead's path as [t, Δx] pairs from [0, 0], t increasing "
                         "(interpolated linearly; the loading phase ends at the largest Δx, the run at the last t)",
                         check=check_trace, unit="a/V, a", runtime=True)
    trace_loading_end: float | None = param(None, "loading = 'trace': where the loading phase of Eq. 45 ends (omitted: "
                                            "where the trace first reaches its largest displacement; a measured "
                                            "path with creep in the hold needs it)",
                                            check=optional_positive("the trace's first maximum", "(0, inf), or omitted"),
                                            unit="a/V", runtime=True)
    creep_force: float = param(0.1, "loading = 'creep': the total force held on the bead, in the normalization of "
                               "result.force (the bead's travel must stay within 1 a: checked as it runs)",
                               check=number(0, MAX_CREEP_FORCE, lo_open=True), unit="pi a^2 c", runtime=True)
    creep_ramp: float = param(0.1, "loading = 'creep': the time over which the force rises linearly to creep_force",
                              check=number(0, 1e6, lo_open=True), unit="a/V", runtime=True)
    force_trace: tuple = param((), "loading = 'force-trace': the force on the bead as [t, F] pairs from [0, 0], t "
                               "increasing (interpolated linearly; the loading phase ends at the largest F, the run at "
                               "the last t)", check=check_force_trace, unit="a/V, pi a^2 c",
                               runtime=True)
    displacement: float = param(0.1, "bead travel Δx during loading at unit speed (the paper's 0.1; up to 1 bead "
                                "diameter: the axisymmetric default runs to 1, the planar one's Newton stalls near 0.9 "
                                "— studies/large_travel.py)", check=number(0, 1.0, lo_open=True), unit="a",
                                runtime=True)
    hold_time: float = param(1.0, "duration of the hold after loading", check=number(0, 1e6), unit="a/V",
                             runtime=True)
    bead_force: str = param(
        "auto", "what 'force' (and E_A, Eq. 45) is: 'paper' — F_sk + F_pore of Eqs. 42–43, the φ-weighted split; "
        "'total' — the total force on the bead (the mixture's reaction: what a trap measures; E_A = 3G in the "
        "Stokes–Kelvin limit); 'auto' — paper planar, total axisymmetric (docs/model.md \"Forces in three dimensions\")",
        check=choice("auto", "paper", "total"))
    outer_boundary: str = param("clamped", "'clamped' (docs/model.md, note 11) or 'traction-free' (gives F = 0)",
                                check=choice("clamped", "traction-free"))
    output_times: tuple[float, ...] = param((0.1, 0.2), "times at which p, p_fl, p_pore are written (VTK); times "
                                            "after the run are skipped", check=times, unit="a/V", runtime=True)


@dataclass(frozen=True)
class MeshSettings(Group):
    """Element sizes and grading of the mesh."""

    h_bead: float = param(0.05, "element size on the bead", check=number(0, 1.0, lo_open=True), unit="a")
    h_far: float = param(10.0, "element size at the outer boundary", check=number(0, 1e3, lo_open=True), unit="a")
    layer_refinement: float = param(
        0.1, "growth rate of the element size along the shear layers y = ±a (h = h_bead + layer_refinement·|x|, "
        "capped at h_far; 0 = plain Netgen grading; docs/performance.md \"Mesh convergence\")", check=number(0, 10))
    symmetric: bool = param(True, "planar: mesh the half domain y ≥ 0 with a symmetry line (an axisymmetric "
                            "bead has no symmetry about z = 0: the whole meridian section is meshed)", check=boolean)
    wall_layers: str = param(
        "auto", "Brinkman flow: rows of quadrilaterals grown from the bead that resolve the no-slip layer δ = "
        "sqrt(τ_vis/τ_pe) — 'auto' (where WALL_LAYER_MIN_DELTA ≤ δ < h_bead and Taylor–Hood; first row "
        "max(δ/3, h_bead²/2), each next 2× thicker, below h_bead/2) or 'none'; docs/model.md, \"No-slip\"",
        check=choice("auto", "none"))


@dataclass(frozen=True)
class Numerics(Group):
    """Spaces and formulation: which unknowns, which elements, which quadrature."""

    discretization: str = param("taylor-hood", "'taylor-hood' (P2 u / P1 p) or 'p1-stabilized' (Eq. 37)",
                                check=choice("taylor-hood", "p1-stabilized"))
    formulation: str = param(
        "auto", "'reduced' (u and p_pore, the other fields eliminated exactly), 'seven-field' (the paper's "
        "system, Eqs. 36a–e/37; Darcy only), 'five-field' (u, p, ΔV_f, p_pore, and w with Brinkman flow; "
        "Taylor–Hood) or 'auto' (five-field where it applies, reduced elsewhere)",
        check=choice(*FORMULATIONS))
    no_slip: str = param("nitsche", "Brinkman flow: how w = 0 is imposed on the walls (bead, outer wall): 'nitsche' "
                         "(weakly, every term ∝ τ_vis, so the condition fades in the Darcy limit) or 'strong' (DOFs "
                         "fixed; leaves an unresolved layer as τ_vis → 0); docs/model.md, \"No-slip\"",
                         check=choice("nitsche", "strong"))
    darcy_flux: str = param(
        "primal", "Darcy flow: how the flux w = −F^{-T}∇p_pore/τ_pe is discretized: 'primal' (eliminated: the P1 "
        "pressure's elementwise gradient; the cheapest) or 'mixed' (w an unknown in Brinkman's space — P2 with "
        "Taylor–Hood, MINI with P1 — the L2 projection of that flux, i.e. the Brinkman discretization's Darcy "
        "limit τ_vis → 0, with no-penetration only; more accurate where the pressure reaches the coarse far "
        "field, about 1.4–1.7× the cost; 'reduced' and 'five-field'); docs/model.md, \"Darcy flux\"",
        check=choice("primal", "mixed"))
    alpha_s: float = param(0.2, "stabilization parameter α_s of Eq. 37", check=number(0, 100))
    stabilization_modulus: str = param("filament", "modulus in Eq. 37: 'filament' (c = 1) or 'eq38' (μ_e of "
                                       "Eq. 38, floored; the paper's)", check=choice("filament", "eq38"))
    contact_penalty: float = param(
        1e3, "experiment = 'indentation', sphere: the contact penalty κ = contact_penalty · c / h_bead of the energy "
        "κ/2 ⟨−gap⟩² (and the drainage penalty off the contact; docs/model.md \"Indentation contact\")",
        check=number(1.0, 1e8))
    quadrature_degree: int | None = param(
        None, "degree of the volume quadrature (even; omitted = 2 × the displacement order, the least on which the "
        "history's L2 projection is regular; docs/performance.md \"Quadrature\")", check=optional_degree)
    ellipticity_check: str = param(
        "auto", "report, per step, the fraction of quadrature points whose acoustic tensor is not positive definite "
        "(series non_elliptic_fraction; a warning when any): 'on', 'off' or 'auto' (on where a filament family is "
        "pre-compressed or the prescribed travel exceeds the paper's 0.1; docs/model.md \"Filament families\")",
        check=choice("auto", "on", "off"))


@dataclass(frozen=True)
class TimeStepping(Group):
    """The time grid and the time integration of the rate equations."""

    dt: float | str = param("adaptive", "'paper' (Eq. 41 with alpha_cfl), 'adaptive' (error-controlled, "
                            "ngcyto.stepping) or a fixed positive step", check=step_rule, unit="a/V", runtime=True)
    alpha_cfl: float = param(0.5, "CFL number of Eq. 41", check=number(0, 10, lo_open=True), runtime=True)
    dt_tolerance: float = param(1e-3, "adaptive steps: allowed local error of the bead forces, relative to their "
                                "largest magnitude so far", check=number(0, 0.1, lo_open=True), runtime=True)
    dt_max: float = param(0.1, "adaptive steps: the largest step", check=number(0, 10, lo_open=True), unit="a/V",
                          runtime=True)
    loading_steps_min: int = param(10, "adaptive steps: at least this many loading steps (docs/model.md, note 6)",
                                   check=number(2, 10000, integer=True), runtime=True)
    hold_dt_growth: float = param(1.0, "factor by which each hold step exceeds the previous one (1 = uniform, the "
                                  "paper; up to 2; docs/model.md, note 6)", check=number(1.0, 2.0), runtime=True)
    time_integrator: str = param("midpoint", "'midpoint' (paper) or 'backward-euler' for the Darcy flux",
                                 check=choice("midpoint", "backward-euler"))
    viscoelastic_weight: str = param("exact-linear", "weight of the increment in Eq. 40: 'paper' exp(−Δt/2τ_ve) or "
                                     "'exact-linear' (τ/Δt)(1 − exp(−Δt/τ)) (docs/model.md, note 8)",
                                     check=choice("paper", "exact-linear"), runtime=True)


@dataclass(frozen=True)
class Solver(Group):
    """Newton and the linear algebra: the one place for solver settings."""

    newton_rtol: float = param(1e-9, "Newton: residual reduction", check=number(0, 1e-2, lo_open=True), runtime=True)
    newton_atol: float = param(1e-12, "Newton: absolute residual", check=number(0, 1e-2, lo_open=True), runtime=True)
    newton_max_iterations: int = param(25, "Newton: iterations per step", check=number(1, 1000, integer=True),
                                       runtime=True)
    max_step_halvings: int = param(6, "halvings of a step whose Newton fails, before the run stops with the "
                                   "state saved", check=number(0, 30, integer=True), runtime=True)
    jacobian_reuse: bool = param(True, "try the factorization at hand (a chord step) before linearizing again; "
                                 "false = plain Newton (for a scene where chord steps stall)", check=boolean,
                                 runtime=True, execution=True)
    linear_solver: str = param("auto", "direct solver: 'auto' (PARDISO when NGSolve finds MKL, else UMFPACK), "
                               "'pardiso', 'umfpack', 'sparsecholesky'", check=choice(*LINEAR_SOLVERS),
                               execution=True)
    pressure_level: str = param("auto", "how ∫ p_pore = 0 is imposed where no boundary fixes it: 'auto', 'shift' "
                                "or 'multiplier' (ngcyto.pressure_level)", check=choice(*PRESSURE_LEVELS),
                                execution=True)
    # "fast" by default: never slower than "none" here (0.23 s against 0.31 s on a 564-DOF test scene), and the
    # axisymmetric forms run 4.3x slower uncompiled (docs/user-guide.md "Python")
    compile: str = param("fast", "form compilation: 'none', 'fast' (NGSolve Compile) or 'real' (C++; needs ngscxx)",
                         check=choice(*COMPILE_MODES), execution=True)


SI_SCALE = optional_positive("not given", "(0, inf) SI, or omitted")


@dataclass(frozen=True)
class Scales(Group):
    """Physical scales (optional): the bead diameter a, the pulling speed V and the filament stiffness c that turn
    the nondimensional results into SI units (Table 1; docs/user-guide.md "Physical units").  They change no
    number of the nondimensional solution, so they are neither part of a sweep point's key nor of a built
    problem's structure."""

    bead_diameter: float | None = param(None, "bead diameter a: the model's unit of length", check=SI_SCALE,
                                        unit="m", runtime=True, reporting=True)
    bead_speed: float | None = param(None, "pulling speed V: time unit a/V", check=SI_SCALE, unit="m/s",
                                     runtime=True, reporting=True)
    stiffness: float | None = param(None, "filament stiffness c: the unit of stress (force unit π a² c g)",
                                    check=SI_SCALE, unit="Pa", runtime=True, reporting=True)
    geometry_factor: float = param(1.0, "2D-to-3D force factor g of a planar scene (force unit π a² c g; unknown "
                                   "to a planar model, 1 by default; must be 1 in an axisymmetric scene)",
                                   check=number(0, 1e6, lo_open=True), runtime=True, reporting=True)


#: group attribute name on a Scene → its dataclass, in TOML table order
GROUPS: dict[str, type] = {"material": Material, "flow": Flow, "protocol": Protocol, "mesh": MeshSettings,
                           "numerics": Numerics, "time": TimeStepping, "solver": Solver, "scales": Scales}


def _index() -> dict[str, tuple[str, dataclasses.Field]]:
    return {f.name: (g, f) for g, cls in GROUPS.items() for f in dataclasses.fields(cls)}


#: flat field name → (group name, dataclasses.Field); every field name is unique across groups
FIELDS: dict[str, tuple[str, dataclasses.Field]] = _index()


def meta(name: str) -> Meta:
    """The metadata of the scene field ``name``."""
    return FIELDS[name][1].metadata["ngcyto"]


def field_names(*, runtime: bool | None = None, execution: bool | None = None,
                sweepable: bool | None = None, reporting: bool | None = None) -> tuple[str, ...]:
    """Scene field names, filtered by their metadata (``None`` = either)."""
    out = []
    for name in FIELDS:
        m = meta(name)
        if all(want is None or getattr(m, key) == want
               for key, want in (("runtime", runtime), ("execution", execution), ("sweepable", sweepable),
                                 ("reporting", reporting))):
            out.append(name)
    return tuple(out)


def default(name: str) -> Any:
    return FIELDS[name][1].default


# ---------------------------------------------------------------------------- rules across groups (issue 35 item 5)
def meaningless_options(scene) -> list[tuple[str, str]]:
    """(field, why) of each option that ``scene``'s other choices make meaningless and that is set away from its
    default: :class:`~ngcyto.scene.Scene` refuses them (left in, they would enter the scene's identity, so a sweep
    would recompute points they cannot change).  At its default an option is left alone: every scene carries every
    field."""
    rules = [
        ("hold_dt_growth", scene.dt == "adaptive",
         "grades a fixed step through the hold; adaptive steps (dt='adaptive') size themselves — give a fixed dt "
         "or leave it at 1"),
        ("alpha_s", scene.discretization == "taylor-hood",
         "weights Eq. 37's stabilization of equal-order P1 elements; Taylor–Hood is stable without it — use "
         "discretization='p1-stabilized' or leave it"),
        ("stabilization_modulus", scene.discretization == "taylor-hood",
         "is the modulus of Eq. 37's P1 stabilization; Taylor–Hood has none — use discretization='p1-stabilized' "
         "or leave it"),
        ("symmetric", scene.geometry == "axisymmetric",
         "halves the planar disc by its symmetry line; an axisymmetric scene is a meridian half-plane already"),
        ("tau_ve", bool(scene.maxwell_branches),
         "is the single Maxwell branch's time; the scene gives its branches as maxwell_branches — give them one way, "
         "not both (each branch has its own tau)"),
        ("theta_ve", bool(scene.maxwell_branches),
         "is the single Maxwell branch's ratio; the scene gives its branches as maxwell_branches — give them one way, "
         "not both (each branch has its own theta)"),
        ("relaxation", bool(scene.maxwell_branches),
         "shapes the single branch of tau_ve, theta_ve; maxwell_branches are exponential branches already — give "
         "the spectrum one way"),
        ("power_law_exponent", scene.relaxation != "power-law",
         "is the exponent of relaxation='power-law'; set relaxation='power-law' or leave it out"),
        ("amplitude", scene.loading not in ("cycles", "oscillation"),
         "is the travel of loading='cycles' or 'oscillation'; the ramp-and-hold's is `displacement`"),
        ("cycles", scene.loading != "cycles", "counts the triangular cycles of loading='cycles'"),
        ("frequency", scene.loading != "oscillation", "is the frequency of loading='oscillation'"),
        ("periods", scene.loading != "oscillation", "counts the periods of loading='oscillation'"),
        ("displacement", scene.loading in ("cycles", "oscillation"),
         f"is the ramp's travel; loading={scene.loading!r} goes out to `amplitude`"),
        ("displacement", scene.loading in FORCE_LOADINGS,
         f"is the ramp's travel; loading={scene.loading!r} holds a force and the bead's travel is computed"),
        ("hold_time", scene.loading in ("cycles", "oscillation", "force-trace"),
         f"is the ramp's hold; loading={scene.loading!r} has none (its duration is its cycles, periods or table)"),
        ("creep_force", scene.loading != "creep", "is the force held by loading='creep'"),
        ("creep_ramp", scene.loading != "creep", "is the force ramp of loading='creep'"),
    ]
    rules += [(name, scene.damage_threshold is None, "shapes the filament breakage of damage_threshold, which is "
               "omitted (no damage) — give damage_threshold or leave it") for name in ("damage_breadth", "damage_time",
                                                                                   "healing_time")]
    rules += indentation_rules(scene) + family_option_rules(scene)
    return [(name, why) for name, meaningless, why in rules
            if meaningless and getattr(scene, name) != FIELDS[name][1].default]


def far_size_following_domain(flat: dict[str, Any]) -> dict[str, Any]:
    """The flat scene fields with ``h_far`` following ``domain_size`` when only the latter is given: the far-field
    element size is at most a quarter of the container (a default that depends on another field follows it,
    rather than failing on a field the user never set; an ``h_far`` given explicitly is checked as given)."""
    if "domain_size" not in flat or "h_far" in flat:
        return flat
    size = flat["domain_size"]
    default = FIELDS["h_far"][1].default
    if isinstance(size, (int, float)) and not isinstance(size, bool) and math.isfinite(size) and size > 0 \
            and default > size / 4:
        return {**flat, "h_far": size / 4}
    return flat
