"""Several filament families (issue 36 item 5): the scene's ``filament_families`` and their rules.

A family is a set of filament directions with one pre-stretch α_f and one relative stiffness k_f; the network
energy is the sum of the families' Köry energies (paper Eq. 16 per family, docs/model.md "Filament families"):

    Ψ_hyp = Σ_f k_f Σ_{a ∈ family f} w_a [ψ(a·C̄a; α_f) − ψ(1; α_f)],   ψ(I₄; α) = ½(√I₄ − 1/α)² + const.

``directions`` is ``"axes"`` (the coordinate axes, weight 1 each: the paper's network), ``"isotropic"`` (the
directions of the isotropic network's quadrature, weights summing to d, as ``network = "isotropic"``) or a list
of vectors (each normalized, weight 1: planar (x, y); axisymmetric (x, y, z) along the pull axis z only, the one
direction that is the same at every point of a body of revolution).  α_f < 1 is a pre-compressed family (like
microtubules); compressed filaments can make the continuum lose ellipticity, which a run then checks and reports
(:mod:`ngcyto.ellipticity`).  Today's network is one family: ``network`` and ``alpha`` are that family's
``directions`` and ``prestretch``, with stiffness 1.

Of ngcyto this module imports only :mod:`ngcyto.entries` (:mod:`ngcyto.settings` validates the field with it).
"""
from __future__ import annotations

import math
from typing import NamedTuple

from .entries import table_entries

#: the most families a scene may list, and the most vectors a family may list
MAX_FAMILIES = 16
MAX_VECTORS = 64
#: the named direction sets
DIRECTION_SETS = ("axes", "isotropic")
#: the allowed pre-stretch (α_f ≤ 0 is not a stretch; the upper bound is that of ``alpha``) and stiffness range
PRESTRETCH_RANGE = (0.0, 2.0)
STIFFNESS_RANGE = (0.0, 1e3)


class FilamentFamily(NamedTuple):
    """One family: ``directions`` ("axes", "isotropic" or a tuple of unit vectors), pre-stretch α_f (the
    ``alpha`` of Eq. 16 for these filaments) and relative stiffness k_f (on c).  A tuple, so that a scene holding
    families stays hashable and writes them plainly."""

    directions: str | tuple[tuple[float, ...], ...]
    prestretch: float
    stiffness: float = 1.0


def _number(name: str, i: int, key: str, v, lo: float, hi: float) -> float:
    if isinstance(v, (bool, str)) or not hasattr(v, "__float__"):
        raise ValueError(f"{name}: family {i} {key}={v!r}: expected a number")
    v = float(v)
    if not (lo < v <= hi) or math.isnan(v):
        raise ValueError(f"{name}: family {i} {key}={v!r}: allowed range ({lo:g}, {hi:g}]")
    return v


def _directions(name: str, i: int, value) -> str | tuple[tuple[float, ...], ...]:
    if isinstance(value, str):
        if value not in DIRECTION_SETS:
            raise ValueError(f"{name}: family {i} directions={value!r}: allowed 'axes', 'isotropic' or a list of "
                             "vectors, e.g. [[1, 0], [0, 1]]")
        return value
    try:
        vectors = [tuple(float(c) for c in v) for v in value]
    except (TypeError, ValueError):
        raise ValueError(f"{name}: family {i} directions={value!r}: expected 'axes', 'isotropic' or a list of "
                         "vectors of numbers, e.g. [[1, 0], [0, 1]]") from None
    if not vectors or len(vectors) > MAX_VECTORS:
        raise ValueError(f"{name}: family {i} has {len(vectors)} vectors; allowed 1 to {MAX_VECTORS}")
    out = []
    for v in vectors:
        if len(v) not in (2, 3):
            raise ValueError(f"{name}: family {i} vector {list(v)}: expected 2 components (planar x, y) or 3 "
                             "(axisymmetric x, y, z)")
        norm = math.sqrt(sum(c * c for c in v))
        if not math.isfinite(norm) or norm == 0:
            raise ValueError(f"{name}: family {i} vector {list(v)}: a direction must be finite and non-zero")
        out.append(tuple(c / norm for c in v))
    if len({len(v) for v in out}) > 1:
        raise ValueError(f"{name}: family {i} mixes vectors of 2 and 3 components")
    return tuple(out)


def check_filament_families(name: str, value) -> tuple[FilamentFamily, ...]:
    """A scene's ``filament_families``: a list of ``{directions, prestretch, stiffness}`` tables (``stiffness``
    optional, default 1; or ``[directions, prestretch, stiffness]`` triples, as JSON records write them);
    ``()`` when there are none (the single network of ``network`` and ``alpha``)."""
    value = table_entries(name, value, most=MAX_FAMILIES, noun="families",
                          example="[{directions = 'isotropic', prestretch = 1.012}, {directions = [[0, 0, 1]], "
                                  "prestretch = 0.95, stiffness = 0.5}]")
    out = []
    for i, entry in enumerate(value, start=1):
        if isinstance(entry, dict):
            unknown = set(entry) - {"directions", "prestretch", "stiffness"}
            if unknown or not {"directions", "prestretch"} <= set(entry):
                raise ValueError(f"{name}: family {i} has keys {sorted(entry)}; each family has 'directions', "
                                 "'prestretch' and optionally 'stiffness'")
            directions, prestretch, stiffness = entry["directions"], entry["prestretch"], entry.get("stiffness", 1.0)
        else:
            try:
                directions, prestretch, stiffness = (list(entry) + [1.0])[:3] if len(entry) == 2 else entry
            except (TypeError, ValueError):
                raise ValueError(f"{name}: family {i} is {entry!r}; expected a {{directions, prestretch, "
                                 "stiffness}} table") from None
        out.append(FilamentFamily(_directions(name, i, directions),
                                  _number(name, i, "prestretch", prestretch, *PRESTRETCH_RANGE),
                                  _number(name, i, "stiffness", stiffness, *STIFFNESS_RANGE)))
    return tuple(out)


check_filament_families.allowed = ("a list of up to 16 {directions = 'axes' | 'isotropic' | [vectors], prestretch "
                                   "in (0, 2], stiffness in (0, 1000] (default 1)} tables, or empty")


def families_of(scene) -> tuple[FilamentFamily, ...]:
    """The families a scene's network is made of: ``filament_families`` when given, else the one family of
    ``network`` (resolved) and ``alpha`` with stiffness 1."""
    if scene.filament_families:
        return tuple(scene.filament_families)
    return (FilamentFamily(scene.resolved_network, scene.alpha, 1.0),)


def uses_direction_quadrature(families) -> bool:
    """Whether a ``filament_families`` value (as given; None or empty: the single network) needs
    ``network_quadrature``: a preset sets it only then (an invalid value is left to the scene's own check)."""
    try:
        listed = check_filament_families("filament_families", families)
    except ValueError:
        return True
    return not listed or has_isotropic_family(listed)


def has_isotropic_family(families) -> bool:
    """Whether some family's directions are the isotropic quadrature (its sum is long: ``network_quadrature``
    matters, and the network is point-held)."""
    return any(f.directions == "isotropic" for f in families)


def is_compressed(scene) -> bool:
    """Whether some family is pre-compressed (α_f < 1): its filaments push at rest."""
    return any(f.prestretch < 1.0 for f in families_of(scene))


def family_errors(scene) -> str | None:
    """The first rule ``filament_families`` breaks against the scene's geometry, or None."""
    for i, fam in enumerate(scene.filament_families, start=1):
        if fam.directions == "axes" and scene.geometry == "axisymmetric":
            return (f"filament_families: family {i} directions='axes': the coordinate axes are not symmetric about "
                    "the pull axis z, so an axisymmetric scene cannot carry them; use 'isotropic' or [[0, 0, 1]]")
        if isinstance(fam.directions, tuple):
            n = len(fam.directions[0])
            if scene.geometry == "planar" and n != 2:
                return (f"filament_families: family {i} has {n}-component vectors; a planar scene's directions "
                        "lie in its plane: (x, y)")
            if scene.geometry == "planar" and scene.symmetric:
                # the half mesh y ≥ 0 mirrors the network at y = 0: (x, y) → (x, −y) must be a family direction
                have = {tuple(round(c, 9) for c in v) for v in fam.directions}
                for v in fam.directions:
                    mirror = (round(v[0], 9), round(-v[1], 9))
                    if mirror not in have and (-mirror[0], -mirror[1]) not in have:
                        return (f"filament_families: family {i} vector {list(v)} has no mirror image "
                                f"[{v[0]:g}, {-v[1]:g}] in its family; the symmetric half mesh (symmetric=true) "
                                "mirrors the network at y = 0 — add the mirror image or set symmetric=false")
            if scene.geometry == "axisymmetric":
                if n != 3:
                    return (f"filament_families: family {i} has {n}-component vectors; an axisymmetric scene's are "
                            "(x, y, z)")
                off = [list(v) for v in fam.directions if abs(abs(v[2]) - 1.0) > 1e-12]
                if off:
                    return (f"filament_families: family {i} vector {off[0]} is not along the pull axis z; in an "
                            "axisymmetric scene only [0, 0, 1] is the same direction at every point (use "
                            "'isotropic' for directions spread over the sphere)")
    return None


def family_option_rules(scene) -> list[tuple[str, bool, str]]:
    """(field, meaningless, why) for the single-network fields when the scene lists its families."""
    listed = bool(scene.filament_families)
    isotropic = has_isotropic_family(families_of(scene))
    return [
        ("alpha", listed, "is the single network's pre-stretch; the scene lists filament_families, each with its "
                          "own prestretch — give the network one way"),
        ("network", listed, "names the single network's directions; the scene lists filament_families, each with "
                            "its own directions — give the network one way"),
        ("network_quadrature", not isotropic,
         "is the isotropic network's direction quadrature; no family of this scene is isotropic — use directions "
         "'isotropic' or leave it" if listed else "is the isotropic network's direction quadrature; the "
         "coordinate-axis network has three fixed families — use network='isotropic' or leave it"),
    ]


#: the travel (bead diameters) beyond which ``ellipticity_check = "auto"`` checks: the paper's largest, Δx = 0.1
CHECKED_TRAVEL = 0.1


def checks_ellipticity(scene) -> bool:
    """Whether a run checks the acoustic tensor every step (``ellipticity_check``; "auto": where a family is
    pre-compressed, or a prescribed bead travel beyond :data:`CHECKED_TRAVEL`, where the filaments ahead of the
    bead are pushed far below their rest length)."""
    if scene.ellipticity_check != "auto":
        return scene.ellipticity_check == "on"
    if is_compressed(scene):
        return True
    path = scene.bead_path
    if scene.experiment != "bead-pull" or path.force_driven:  # a held force: the travel is computed, not given
        return False
    n = 200
    times = [path.duration * i / n for i in range(n + 1)] + [path.loading_end]
    return max(abs(path.position(t)) for t in times) > CHECKED_TRAVEL
