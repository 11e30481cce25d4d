"""The level of the pressures where no boundary fixes it (docs: model choices, "pressure level").

With a clamped outer boundary and no flux anywhere, p and p_pore are fixed only up to a common constant;
the total force does not see it but the split of Eqs. 42–43 does.  ngcyto fixes ∫ p_pore dX = 0, in one
of two ways:

* ``"shift"`` pins one pore-pressure DOF in the Newton updates and shifts p_pore (and every field that
  moves with it) to zero mean before every residual evaluation (a dot product);
* ``"multiplier"`` adds a Lagrange multiplier (a ``NumberSpace`` unknown ``level``).

``"auto"`` shifts when a constant pressure is a null mode of the problem and uses the multiplier otherwise.
It is a null mode when the displacement is held on every boundary that is not a symmetry line (the Piola
identity: ∫ cof F : ∇v dX = 0 for every v that vanishes there) — the clamped bead pull; a user experiment
with a free edge (where ∫ p = 0 is then a real constraint) gets the multiplier.  Where both apply they give
the same state; the multiplier couples one DOF to every element, which made the linearization 1.2× dearer
(``studies/bench_forms.py``).
"""
from __future__ import annotations

import numpy as np
import ngsolve as ngs

from .settings import PRESSURE_LEVELS as LEVELS


def constant_pressure_is_null_mode(u_space: ngs.FESpace, fixed_skeleton: bool, coords=None) -> bool:
    """Whether p_pore + const leaves every free equation unchanged: the pressure enters them only through ∇p
    and −p (J − 1), whose u-derivative tested with a free v is −∫ cof F : ∇v = −∮ cof F N·v, zero for every
    state if it is zero at the reference, ∫ div v dX (measured: ≤ 2e-15 of the largest entry for the bead
    pull, 0.99 with a free edge)."""
    if fixed_skeleton:
        return True
    v = u_space.TestFunction()
    div_v = ngs.Trace(ngs.grad(v)) if coords is None else coords.weighted(ngs.Trace(coords.grad(v)))
    g = ngs.LinearForm(div_v * ngs.dx(bonus_intorder=2)).Assemble()
    g = np.abs(g.vec.FV().NumPy())
    free = np.array(list(u_space.FreeDofs()), dtype=bool)
    return not free.any() or float(np.max(g[free])) <= 1e-8 * float(np.max(g))


class PressureLevel:
    """How ∫ p_pore dX = 0 is imposed: ``mode`` is ``None`` (a boundary sets the level), ``"shift"`` or
    ``"multiplier"``.

    The formulation says where a multiplier goes (``multiplier_rows``: ``None`` = in the energy, as
    λ p_pore; a field name = in that field's rows, as a residual) and which fields move with p_pore under a
    shift (``shifted_fields``); ``allows_shift = False`` refuses the shift.
    """

    def __init__(self, requested: str, mean_zero: bool, formulation, u_space: ngs.FESpace, fixed_skeleton: bool,
                 coords=None):
        if requested not in LEVELS:
            raise ValueError(f"pressure_level={requested!r}: allowed values {LEVELS}")
        if not formulation.allows_shift and requested == "shift":
            raise ValueError(f"pressure_level='shift' with formulation={formulation.name!r}: {formulation.shift_refusal}")
        self.formulation = formulation
        self.weighted = (lambda cf: cf) if coords is None else coords.weighted
        self.mode = None
        if mean_zero:
            null_mode = requested != "multiplier" and formulation.allows_shift \
                and constant_pressure_is_null_mode(u_space, fixed_skeleton, coords)
            if requested == "shift" and not null_mode:
                raise ValueError("pressure_level='shift': a constant pore pressure is not a null mode of this problem "
                                 "(the displacement is free on part of the boundary), so ∫ p_pore dX = 0 is a real "
                                 "constraint; use 'multiplier' or 'auto'")
            self.mode = "shift" if null_mode else "multiplier"

    def add_unknowns(self, unknowns) -> None:
        if self.mode == "multiplier":
            unknowns.add("level", ngs.NumberSpace(unknowns.mesh))

    def energy(self, trial) -> ngs.CoefficientFunction | None:
        """λ p_pore, added to the constraint energy (its δλ is ∫ p_pore = 0)."""
        if self.mode == "multiplier" and self.formulation.multiplier_rows is None:
            return trial["level"] * trial["p_pore"]
        return None

    def residual(self, trial, test) -> ngs.CoefficientFunction | None:
        """The multiplier in the rows of ``multiplier_rows`` and ∫ p_pore = 0 in its own row."""
        rows = self.formulation.multiplier_rows
        if self.mode == "multiplier" and rows is not None:
            return trial["level"] * test[rows] + test["level"] * trial["p_pore"]
        return None

    def pin(self, unknowns, freedofs: ngs.BitArray) -> None:
        """Shift: take the vertex farthest from the bead centre out of the updates and set up the mean."""
        if self.mode != "shift":
            return
        mesh = unknowns.mesh
        pdofs = unknowns.range("p_pore")
        pts = np.array([v.point for v in mesh.vertices])  # P1 DOFs = vertices
        freedofs[pdofs.start + int(np.argmax(np.einsum("ij,ij->i", pts, pts)))] = False
        # mean(p) = w · p with w_i = ∫ φ_i dX / |Ω| (the P1 basis is a partition of unity)
        mass = ngs.LinearForm(self.weighted(unknowns.test["p_pore"]) * ngs.dx).Assemble().vec.FV().NumPy()
        self._pressure = pdofs
        self._shifted = [pdofs] + [unknowns.range(f) for f in self.formulation.shifted_fields]
        self._weights = mass[pdofs] / np.sum(mass[pdofs])

    def before_residual(self, x: np.ndarray) -> None:
        """Shift p_pore (and what moves with it) to zero mean: the free equations do not see a constant
        pressure, but the reactions weighted by 1 − φ_b (Eq. 42) do, and the last residual of a Newton solve
        is the one its reactions are read from."""
        mean = float(np.dot(self._weights, x[self._pressure]))
        for sl in self._shifted:
            x[sl] -= mean

    @property
    def hook(self):
        return self.before_residual if self.mode == "shift" else None
