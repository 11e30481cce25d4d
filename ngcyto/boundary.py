"""Boundary conditions of a problem: what an experiment hands to :class:`~ngcyto.problem.Problem`.

An experiment (bead pull, confined compression, a user's own) describes its conditions by region name
and by named unknown (``"u"``, ``"p_pore"``, ``"w"``, …; :mod:`ngcyto.unknowns`); the problem turns them
into free DOFs, Dirichlet values and load terms.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable


@dataclass
class Prescribed:
    """Dirichlet value ``amplitude(t) * shape`` on component ``component`` of the unknown ``field`` on ``region``.

    ``field`` names an unknown (default ``"u"``, the displacement; ``"p_pore"``, ``"w"``, … as the
    formulation builds them); ``component`` is the Cartesian component of a vector field (0 for a scalar).
    ``shape`` is a CoefficientFunction (default 1) interpolated on the boundary once.
    """

    component: int
    region: str
    amplitude: Callable[[float], float]
    shape: object = None
    field: str = "u"


@dataclass
class Traction:
    """Dead-load traction ``amplitude(t) * vector`` (per unit reference length/area) on ``region``."""

    region: str
    amplitude: Callable[[float], float]
    vector: tuple[float, ...]


@dataclass
class BoundarySpec:
    """Boundary conditions of a problem.

    displacement_dirichlet : per displacement component, the '|'-joined boundaries where it is fixed.
    prescribed : non-zero values on some of those boundaries.
    pressure_dirichlet : '|'-joined drained boundaries (p_pore = 0); '' = no-flux everywhere.
    mean_zero_pressure : fix the pressure level by ∫ p_pore dX = 0 (docs: model choices, "pressure level").
    tractions : dead loads on parts of the boundary.
    velocity_dirichlet : per component of the Brinkman velocity w, where it is 0 (no-slip / symmetry);
        ``None``: where the displacement is fixed.
    fixed_skeleton : hold every displacement DOF at its prescribed value (a rigid skeleton: flow-only
        verification).
    """

    displacement_dirichlet: tuple[str, ...]
    prescribed: list[Prescribed] = field(default_factory=list)
    tractions: list[Traction] = field(default_factory=list)
    velocity_dirichlet: tuple[str, ...] | None = None
    fixed_skeleton: bool = False
    pressure_dirichlet: str = ""
    mean_zero_pressure: bool = False
