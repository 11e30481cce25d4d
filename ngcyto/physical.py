"""Physical units of a scene: from quantities to the nondimensional groups of Table 1, and back for results.

The model's unit of length is the bead diameter a (paper Section 2; ``geometry.BEAD_DIAMETER`` = 1), its unit
of time a/V (V the pulling speed), its unit of stress the filament stiffness c, its unit of force π a² c (the
bead's surface area times c: F is a force per unit bead surface, Eqs. 42–45; in a planar scene times the
2D-to-3D factor g, the scene's ``geometry_factor``, unknown to a planar model and 1 by default).  Table 1:

    τ_ve = V t_ve / a,    τ_pe = V a / (c k),    τ_vis = V μ / (c a),    Δx* = D / a,    t* = t V / a.

A scene that carries these three scales (its ``[scales]`` group) reports SI values beside the nondimensional
ones (:func:`physical_values`, :func:`si_series`), among them the poroelastic diffusivity D_p = k M, with M the
drained constrained modulus of the skeleton at rest (:func:`ngcyto.moduli.small_strain_moduli`).  Quantities
are read with pint (the ``units`` extra); docs/user-guide.md "Physical units".
"""
from __future__ import annotations

import math
from typing import Any

from .recording import force_scale, length_scale, quantity, units
from .relaxation import MAX_MAXWELL_BRANCHES

#: the keys of a ``[physical]`` table / ``Scene.from_physical``: name → (dimension, meaning)
PHYSICAL_INPUTS: dict[str, tuple[str, str]] = {
    "bead_diameter": ("[length]", "bead diameter a (or bead_radius)"),
    "bead_radius": ("[length]", "bead radius (a = 2 × radius)"),
    "speed": ("[length] / [time]", "pulling speed V"),
    "travel": ("[length]", "ramp travel D (Δx* = D / a)"),
    "stiffness": ("[pressure]", "filament stiffness c"),
    "t_ve": ("[time]", "Maxwell relaxation time (τ_ve = V t_ve / a); 'inf' for no relaxation"),
    "k": ("[length] ** 4 / [force] / [time]", "permeability k (τ_pe = V a / (c k)); 0 for no pore flow"),
    "mu": ("[pressure] * [time]", "pore-fluid viscosity μ for Brinkman flow (τ_vis = V μ / (c a))"),
    "hold_time": ("[time]", "duration of the hold (hold_time = t_hold V / a)"),
    "depth": ("[length]", "indentation depth h (indentation_depth = h / a; experiment = 'indentation')"),
    "t_damage": ("[time]", "filament breakage's delay time (damage_time = V t_damage / a)"),
    "t_heal": ("[time]", "filament breakage's healing time (healing_time = V t_heal / a); 'inf' for none"),
}
#: the inputs that may be infinite (a time that never comes)
INFINITE_ALLOWED = ("t_ve", "t_heal")
REQUIRED = ("speed", "stiffness")

#: series of a result (the names the experiments observe) → (kind, SI unit, what it is); the factor of a kind is
#: a (length), a/V (time), π a² c g (force) or c (stress)
SERIES_UNITS: dict[str, tuple[str, str, str]] = {
    "time": ("time", "s", "time"),
    "bead_displacement": ("length", "m", "bead displacement"),
    "settlement": ("length", "m", "settlement of the column top"),
    "indentation_depth": ("length", "m", "indentation depth (experiment = 'indentation')"),
    "contact_radius": ("length", "m", "contact radius of the indenter"),
    "force": ("force", "N", "force on the bead (F_sk + F_pore, Eqs. 42-43, or the total force in 3D), or on the "
              "indenter (compressive positive)"),
    "force_skeleton": ("force", "N", "skeleton force on the bead F_sk (Eq. 42)"),
    "force_pore": ("force", "N", "pore-fluid force on the bead F_pore (Eq. 43)"),
    "force_viscous": ("force", "N", "viscous (Brinkman) part of F_pore"),
    "force_split": ("force", "N", "F_sk + F_pore of Eqs. 42-43 (3D scenes, where force is the total)"),
    "force_reaction": ("force", "N", "total force on the bead from the residual (reaction)"),
    "force_traction": ("force", "N", "total force on the bead from the surface traction"),
    "force_integral": ("force", "N", "F_sk + F_pore with F_sk as a boundary integral"),
    "force_skeleton_integral": ("force", "N", "F_sk as a boundary integral"),
    "skeleton_pressure_bead": ("stress", "Pa", "mean |p| over the bead"),
    "pore_fluid_pressure_bead": ("stress", "Pa", "mean |p_fl| over the bead"),
    "pore_pressure_bead": ("stress", "Pa", "mean |p_pore| over the bead"),
}
#: long names and units of the nondimensional series (CF attributes in NetCDF)
NONDIMENSIONAL_UNITS: dict[str, tuple[str, str]] = {
    "time": ("1", "time t* on a/V"),
    "bead_displacement": ("1", "bead displacement on a"),
    "settlement": ("1", "settlement on a"),
    "indentation_depth": ("1", "indentation depth on a"),
    "contact_radius": ("1", "contact radius on a"),
    "newton_iterations": ("1", "Newton iterations of the step"),
    **{k: ("1", f"{v[2]}, on pi a^2 c") for k, v in SERIES_UNITS.items() if v[0] == "force"},
    **{k: ("1", f"{v[2]}, on c") for k, v in SERIES_UNITS.items() if v[0] == "stress"},
}


def _quantity(name: str, value: Any, si_unit: str):
    """``value`` as a pint Quantity: a quantity string or Quantity of the dimension of ``name``, or a number
    taken in ``si_unit``; 'inf' allowed for :data:`INFINITE_ALLOWED`."""
    ureg = units()
    dim, meaning = PHYSICAL_INPUTS[name]
    if isinstance(value, str) and value.strip().lower() in ("inf", "infinity") and name in INFINITE_ALLOWED:
        return ureg.Quantity(math.inf, si_unit)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        q = ureg.Quantity(float(value), si_unit)
    else:
        q = quantity(value, name=name, dimension=dim)
    m = q.to(si_unit).magnitude
    if not (m >= 0) or (math.isinf(m) and name not in INFINITE_ALLOWED):
        raise ValueError(f"{name}={value!r}: must be a non-negative finite quantity ({meaning})")
    return q


def _ratio(q) -> float:
    """A dimensionless pint expression as a float (computed by pint from the units' exact factors)."""
    return float(q.to("dimensionless").magnitude)


def nondimensional_fields(physical: dict[str, Any]) -> dict[str, Any]:
    """Scene fields (τ_ve, τ_pe, τ_vis, displacement, hold_time and the ``scales``) from physical quantities
    (keys of :data:`PHYSICAL_INPUTS`; strings such as ``"1 um"``, pint Quantities, or SI numbers), by Table 1
    with the bead diameter as the unit of length; each group is formed in pint from the given units."""
    unknown = sorted(set(physical) - set(PHYSICAL_INPUTS))
    if unknown:
        raise ValueError(f"physical quantity {unknown[0]!r}: unknown; allowed {sorted(PHYSICAL_INPUTS)}")
    missing = [k for k in REQUIRED if physical.get(k) is None]
    if missing:
        raise ValueError(f"physical scene: {' and '.join(missing)} missing (e.g. speed = '1 um/s', "
                         "stiffness = '100 Pa')")
    length_scale(diameter=physical.get("bead_diameter"), radius=physical.get("bead_radius"),
                 name="physical scene: bead size")  # exactly one, positive
    if physical.get("bead_diameter") is not None:
        a = _quantity("bead_diameter", physical["bead_diameter"], "m")
    else:
        a = 2 * _quantity("bead_radius", physical["bead_radius"], "m")
    q = {k: _quantity(k, v, unit) for k, unit in (("speed", "m/s"), ("stiffness", "Pa"), ("travel", "m"),
                                                  ("hold_time", "s"), ("t_ve", "s"), ("k", "m**4/(N*s)"),
                                                  ("mu", "Pa*s"), ("depth", "m"), ("t_damage", "s"), ("t_heal", "s"))
         if (v := physical.get(k)) is not None}
    V, c = q["speed"], q["stiffness"]
    for name in ("speed", "stiffness"):
        if not q[name].magnitude > 0:
            raise ValueError(f"{name}={physical[name]!r}: must be positive ({PHYSICAL_INPUTS[name][1]})")
    out: dict[str, Any] = dict(bead_diameter=float(a.to("m").magnitude), bead_speed=float(V.to("m/s").magnitude),
                               stiffness=float(c.to("Pa").magnitude))
    if "travel" in q:
        out["displacement"] = _ratio(q["travel"] / a)
    if "hold_time" in q:
        out["hold_time"] = _ratio(q["hold_time"] * V / a)
    if "depth" in q:
        out["indentation_depth"] = _ratio(q["depth"] / a)
    if "t_ve" in q:
        out["tau_ve"] = math.inf if math.isinf(q["t_ve"].magnitude) else _ratio(V * q["t_ve"] / a)
    if "k" in q:
        out["tau_pe"] = _ratio(V * a / (c * q["k"])) if q["k"].magnitude > 0 else math.inf
    if "mu" in q:
        out["tau_vis"] = _ratio(V * q["mu"] / (c * a))
    if "t_damage" in q:
        out["damage_time"] = _ratio(V * q["t_damage"] / a)
    if "t_heal" in q:
        out["healing_time"] = math.inf if math.isinf(q["t_heal"].magnitude) else _ratio(V * q["t_heal"] / a)
    return out


def has_scales(scene) -> bool:
    return None not in (scene.bead_diameter, scene.bead_speed, scene.stiffness)


def physical_values(scene) -> dict[str, float]:
    """SI values of the scene (a, V, c, the time and force units, the travel, the hold, t_ve, k, μ, D_p);
    empty if the scene has no physical scales.  D_p = k M (m²/s), M the drained constrained modulus at rest."""
    if not has_scales(scene):
        return {}
    from .moduli import small_strain_moduli

    a, V, c = scene.bead_diameter, scene.bead_speed, scene.stiffness
    out = dict(bead_diameter=a, speed=V, stiffness=c, time_unit=a / V,
               force_unit=force_scale(a, c, scene.geometry_factor),
               travel=(scene.indentation_depth if scene.experiment == "indentation" else scene.displacement) * a,
               hold_time=scene.hold_time * a / V,
               k=V * a / (c * scene.tau_pe) if math.isfinite(scene.tau_pe) else 0.0)
    if scene.maxwell_branches:  # each branch's time; tau_ve is not the scene's then
        out.update({f"t_ve_{i}": b.tau * a / V for i, b in enumerate(scene.maxwell_branches, start=1)})
    else:
        out["t_ve"] = scene.tau_ve * a / V
    if scene.tau_vis is not None:
        out["mu"] = scene.tau_vis * c * a / V
    if scene.damage_threshold is not None:
        out.update(t_damage=scene.damage_time * a / V, t_heal=scene.healing_time * a / V)
    out["drained_modulus"] = small_strain_moduli(scene)["M"] * c
    out["D_p"] = out["k"] * out["drained_modulus"]
    return out


#: SI unit and meaning of each entry of :func:`physical_values`
PHYSICAL_UNITS: dict[str, tuple[str, str]] = {
    "bead_diameter": ("m", "bead diameter a"), "speed": ("m/s", "pulling speed V"),
    "stiffness": ("Pa", "filament stiffness c"), "time_unit": ("s", "unit of time a/V"),
    "force_unit": ("N", "unit of force pi a^2 c g"), "travel": ("m", "ramp travel (an indentation's depth)"),
    "hold_time": ("s", "hold duration"), "t_ve": ("s", "Maxwell relaxation time t_ve (the power law's crossover)"),
    "k": ("m^4/(N s)", "permeability k"), "mu": ("Pa s", "pore-fluid viscosity"),
    "drained_modulus": ("Pa", "drained constrained modulus M at rest"),
    "D_p": ("m^2/s", "poroelastic diffusivity k M"),
    "t_damage": ("s", "filament breakage's delay time"), "t_heal": ("s", "filament breakage's healing time"),
    **{f"t_ve_{i}": ("s", f"relaxation time of Maxwell branch {i}") for i in range(1, MAX_MAXWELL_BRANCHES + 1)},
}


def si_series(scene, series: dict) -> dict[str, tuple[Any, str, str]]:
    """``{name_si: (array, unit, long_name)}`` of the series that have a physical dimension, for a scene with
    scales (else empty): ``time_s``, ``bead_displacement_m``, ``force_N``, ``force_sk_N``, …"""
    if not has_scales(scene):
        return {}
    ph = scene.physical()  # the units of time, length and force of the scene (cached on it)
    factor = {"time": ph["time_unit"], "length": ph["bead_diameter"], "force": ph["force_unit"],
              "stress": ph["stiffness"]}
    out = {}
    for name, values in series.items():
        if name in SERIES_UNITS:
            kind, unit, long_name = SERIES_UNITS[name]
            out[f"{name}_{unit}"] = (values * factor[kind], unit, long_name)
    return out
