"""A held force on a rigid boundary part: its translation X is one more unknown, the force its conjugate.

Creep under magnetic tweezers (``loading = "creep"``, ``"force-trace"``): the bead is rigid and free to move along
the pull axis, and the total force on it is prescribed.  With the bead's pull-component DOFs u_b = X v (v: the
constant 1 interpolated on the bead — the rigid translation; the cross component stays 0), the discrete problem is

    r_f(x) = 0           (the free rows: equilibrium and the flow, as in the displacement-driven pull)
    g(x) = v·r(x) − F̂(t) = 0   (the bead's total reaction equals the held force, F̂ = F/scale)

— the stationarity conditions of the step energy minus F̂ X, the work of the held force, with X the bead's
translation.  Newton's matrix is the displacement-driven one, K, bordered by one row and one column::

    [ K_ff      (K v)_f ] [dx_f]   [r_f]
    [ (vᵀK)_f   vᵀ K v  ] [dX  ] = [ g ]

solved with the factorization of K_ff the displacement-driven pull already makes (block elimination: y_r = K_ff⁻¹
r_f, y_v = K_ff⁻¹ (K v)_f, dX = (g − vᵀK y_r)/(vᵀK v − vᵀK y_v), dx_f = y_r − y_v dX).  y_v depends only on the
factorization, so it is computed once per factorization: a Newton or chord iteration costs one triangular solve
and two matrix–vector products more than under a prescribed path (docs/performance.md "Creep").
"""
from __future__ import annotations

import numpy as np
import ngsolve as ngs

from .unknowns import Unknowns


class ForceControl:
    """The held force of a :class:`~ngcyto.boundary.HeldForce` on a built space: the translation DOFs, the target
    force at the current time and the bordered Newton correction."""

    def __init__(self, held, mesh: ngs.Mesh, unknowns: Unknowns):  # held: a boundary.HeldForce
        fes = unknowns.fes
        region = mesh.Boundaries(held.region)
        scratch = ngs.GridFunction(fes)
        scratch.vec[:] = 0.0
        # the constant 1 interpolated on the region: 1 at its vertex DOFs, 0 at the higher-order ones (the
        # hierarchical H1 basis), i.e. the coefficients of a unit rigid translation
        unknowns.component_gf(scratch, "u", held.component).Set(1.0, ngs.BND, definedon=region)
        local = np.array(list(unknowns.component_space("u", held.component).GetDofs(region)), dtype=bool)
        start = unknowns.component_range("u", held.component).start
        self.mask = np.zeros(fes.ndof, dtype=bool)
        self.mask[start:start + len(local)] = local
        if not self.mask.any():
            raise ValueError(f"HeldForce(region={held.region!r}): the mesh has no DOFs there")
        self.v = np.where(self.mask, scratch.vec.FV().NumPy(), 0.0)
        self._probe = int(np.argmax(self.v))  # a vertex DOF: u there is X
        self.held, self.scale = held, float(held.scale)
        self.target = 0.0
        self._template = scratch.vec
        self._key = None  # (inverse, generation) the cached y_v belongs to

    def set_time(self, t: float) -> None:
        """The held force at time t, in the residual's units (F / scale)."""
        self.target = self.held.force(t) / self.scale

    def displacement(self, x: np.ndarray) -> float:
        """The translation X of the state ``x`` (lengths on a)."""
        return float(x[self._probe] / self.v[self._probe])

    def mismatch(self, reaction: np.ndarray) -> float:
        """g = v·r − F̂: the unbalanced part of the held force (residual units)."""
        return float(np.dot(reaction, self.v)) - self.target

    def _vectors(self, count: int):
        return [self._template.CreateVector() for _ in range(count)]

    def _border(self, jacobian, free: np.ndarray) -> None:
        """y_v = K_ff⁻¹ (K v)_f and the Schur complement vᵀK v − vᵀK y_v for the factorization at hand."""
        inv, mat = jacobian.inverse, jacobian.a.mat
        key = (id(inv), jacobian.generation)
        if self._key == key:
            return
        src, out = self._vectors(2)
        src.FV().NumPy()[:] = self.v
        out.data = mat * src
        kv = out.FV().NumPy().copy()
        src.FV().NumPy()[:] = kv * free
        out.data = inv * src
        self._y_v = out.FV().NumPy().copy()
        src.data = mat * out
        self._schur = float(np.dot(self.v, kv)) - float(np.dot(self.v, src.FV().NumPy()))
        self._key = key

    def correction(self, jacobian, full: np.ndarray, free: np.ndarray) -> np.ndarray:
        """The Newton correction du (x ← x − du) of the bordered system for the unmasked residual ``full`` with
        the factorization at hand: free rows and the translation DOFs (dX v); zero on the other Dirichlet DOFs.
        Not finite when the bordered matrix is singular (the caller treats it as a failed step)."""
        self._border(jacobian, free)
        src, out = self._vectors(2)
        src.FV().NumPy()[:] = full * free
        out.data = jacobian.inverse * src
        y_r = out.FV().NumPy().copy()
        src.data = jacobian.a.mat * out
        g = float(np.dot(self.v, full)) - self.target
        with np.errstate(divide="ignore", invalid="ignore"):
            dX = (g - float(np.dot(self.v, src.FV().NumPy()))) / self._schur if self._schur != 0 else np.nan
        du = (y_r - self._y_v * dX) * free
        du[self.mask] = dX * self.v[self.mask]
        return du
