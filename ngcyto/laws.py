"""Matrix laws beside the filaments: a registry of small pure energies (issue 36 item 8; docs/model.md "Adding a law").

A law is a pure function of the kinematics (C, J, the dimension d of F) and its parameters that returns an
energy per unit reference volume in units of c; the skeleton carries Σ of the scene's ``matrix_laws`` beside the
network and the pore shell — elastic, outside the Maxwell branches (:func:`ngcyto.formulations.base.
skeleton_step_energy`), in the small-strain moduli and in the acoustic tensor.  Stresses are never written:
the forms differentiate the sum.  A new law is its function and one :func:`register` call here, plus a test;
nothing in the composer, the scene validation or the time loop changes: the scene's field validates any
registered law from its :class:`Law` entry, and the energies are summed wherever the skeleton's are.

Of ngcyto this module imports only the kinematics and :mod:`ngcyto.entries` (:mod:`ngcyto.settings` validates the field with it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, NamedTuple

import ngsolve as ngs

from .entries import table_entries
from .kinematics import isochoric_cauchy_green


@dataclass(frozen=True)
class Law:
    """A registered law: its energy ``energy(C, J, d, **parameters)`` and each parameter's allowed range
    ``(lo, hi)`` (open below, closed above) and meaning."""

    name: str
    energy: Callable[..., ngs.CoefficientFunction]
    parameters: dict[str, tuple[float, float, str]]
    doc: str


#: name → :class:`Law`
MATRIX_LAWS: dict[str, Law] = {}


def register(law: Law) -> Law:
    if law.name in MATRIX_LAWS:
        raise ValueError(f"matrix law {law.name!r} is registered already")
    MATRIX_LAWS[law.name] = law
    return law


class MatrixLaw(NamedTuple):
    """A scene's entry: the law's name and its parameter values (a tuple of (name, value) pairs, so that the
    scene stays hashable)."""

    law: str
    parameters: tuple[tuple[str, float], ...]

    def toml_table(self) -> dict:
        """The inline table it was given as: ``{law = "neo-hookean", mu = 0.05}`` (ngcyto.jsonio.toml_value)."""
        return {"law": self.law, **dict(self.parameters)}


def law_energy(entry: MatrixLaw, C, J, d: int) -> ngs.CoefficientFunction:
    """The energy of one scene entry."""
    return MATRIX_LAWS[entry.law].energy(C, J, d, **dict(entry.parameters))


def matrix_energy(scene, C, J) -> ngs.CoefficientFunction | float:
    """Σ of the scene's ``matrix_laws`` (0 when there are none)."""
    return sum((law_energy(e, C, J, C.dims[0]) for e in scene.matrix_laws), 0.0)


def check_matrix_laws(name: str, value) -> tuple[MatrixLaw, ...]:
    """A scene's ``matrix_laws``: a list of ``{law = "...", <parameter> = value, …}`` tables (JSON records write
    ``[law, [[parameter, value], …]]``), each law registered and each parameter given once and within its range."""
    value = table_entries(name, value, example='[{law = "neo-hookean", mu = 0.05}]')
    out = []
    for i, entry in enumerate(value, start=1):
        if isinstance(entry, dict):
            entry = dict(entry)
            law_name, given = entry.pop("law", None), entry
        else:
            try:
                law_name, pairs = entry
                given = dict(pairs)
            except (TypeError, ValueError):
                raise ValueError(f"{name}: entry {i} is {entry!r}; expected a {{law, parameters…}} table") from None
        if law_name not in MATRIX_LAWS:
            raise ValueError(f"{name}: entry {i} law={law_name!r}: registered laws {sorted(MATRIX_LAWS)}")
        law = MATRIX_LAWS[law_name]
        if set(given) != set(law.parameters):
            raise ValueError(f"{name}: entry {i} ({law_name}) has parameters {sorted(given)}; the law takes exactly "
                             f"{sorted(law.parameters)}")
        values = []
        for key, (lo, hi, _) in law.parameters.items():
            v = given[key]
            if isinstance(v, (bool, str)) or not hasattr(v, "__float__") or not (lo < float(v) <= hi) \
                    or math.isnan(float(v)):
                raise ValueError(f"{name}: entry {i} ({law_name}) {key}={v!r}: allowed range ({lo:g}, {hi:g}]")
            values.append((key, float(v)))
        out.append(MatrixLaw(law_name, tuple(values)))
    return tuple(out)


check_matrix_laws.allowed = "a list of {law = <registered name>, <its parameters>} tables, or empty"


# ---------------------------------------------------------------------------- the registered laws
def neo_hookean(C, J, d, mu):
    """An isochoric neo-Hookean matrix, μ/2 (tr C̄ − d): shear modulus μ (on c) in every plane, no volume
    stiffness of its own (the mixture's is the pore shell's, Eq. 19)."""
    return 0.5 * mu * (ngs.Trace(isochoric_cauchy_green(C)) - d)


register(Law("neo-hookean", neo_hookean, {"mu": (0.0, 1e3, "shear modulus on c")},
             "isochoric neo-Hookean matrix μ/2 (tr C̄ − d)"))
