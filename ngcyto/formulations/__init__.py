"""Formulations: which unknowns carry the poroviscoelastic model and which terms they contribute.

Each formulation is a small class with one interface (:class:`Formulation`); the composer
(:class:`ngcyto.problem.Problem`) asks it for its unknowns, its energy and residual terms, its pressure
to stabilize and its state quantities, and never branches on which one it holds.

==============  =====================================================================================
``reduced``     u and p_pore (ΔV_f = J − 1, p = p_pore − p_fl and Darcy's w eliminated exactly); with
                Brinkman flow the perfusion velocity w; impermeable: u and the pressure alone
``five-field``  u, p, ΔV_f, p_pore: Darcy's w eliminated (Taylor–Hood); with Brinkman flow w as well
``seven-field`` u, p, ΔV_f, p_pore, w: the paper's monolithic Eqs. 36a–e, 37 (Darcy)
==============  =====================================================================================

A new formulation (an axisymmetric or 3D variant needs none: the kinematics are the geometry's) is a new
module with a :class:`Formulation` subclass, registered in :data:`FORMULATIONS`.
"""
from __future__ import annotations

from ..settings import FORMULATIONS as FORMULATION_NAMES
from .base import FormContext, Formulation, Terms, constraint_energy, mixture_step_energy, skeleton_step_energy
from .five_field import FiveField
from .reduced import Reduced
from .seven_field import SevenField

_IMPLEMENTED = {f.name: f for f in (Reduced, FiveField, SevenField)}
#: name → formulation; the names are those a scene accepts (``ngcyto.settings.FORMULATIONS``; "auto" resolves to one)
FORMULATIONS: dict[str, type[Formulation]] = {name: _IMPLEMENTED[name] for name in FORMULATION_NAMES
                                              if name != "auto"}

__all__ = ["FORMULATIONS", "FormContext", "Formulation", "Terms", "Reduced", "FiveField", "SevenField",
           "skeleton_step_energy", "constraint_energy", "mixture_step_energy"]
