"""Coordinate systems: what the geometry changes in the kinematics and the integrals, and nothing else.

The energies (:mod:`ngcyto.materials`, :mod:`ngcyto.viscoelastic`), the flow laws (:mod:`ngcyto.darcy`,
:mod:`ngcyto.brinkman`) and the formulations take a deformation gradient F, gradients of scalar fields and
vector fields, and return densities; they never look at coordinates.  A coordinate system supplies those
objects from the mesh fields and the weight of the integrals:

* :class:`Planar` — the paper's plane-strain model: F = I + ∇u (d × d, d the mesh dimension), weight 1,
  forces per unit depth.
* :class:`Axisymmetric` — a body of revolution about the z axis, meshed in the meridian half-plane
  (mesh x = r ≥ 0, mesh y = z) with no swirl: the 3 × 3 gradient in the frame (e_r, e_z, e_θ) carries the
  hoop component u_r / r, so F_θθ = (r + u_r)/r, and every integral is weighted by 2πr (the volume of the
  ring).  Vector fields (the displacement, Brinkman's w) are (v_r, v_z, 0), scalar gradients (∂_r q, ∂_z q, 0).
  The axis r = 0 carries v_r = 0 (a Dirichlet condition of the experiment); there the weight vanishes, so no
  flux condition is needed.

A coordinate system also says how a boundary force becomes the paper's F (force per unit bead surface):
the planar bead of diameter a has perimeter π a per unit depth, the sphere area π a²; with a = 1 both divide
the total by π (docs/model.md "Forces in three dimensions").
"""
from __future__ import annotations

import math

import numpy as np
import ngsolve as ngs


class Planar:
    """The plane of the mesh (2D), or the mesh's own 3D space: no hoop term, weight 1."""

    name = "planar"
    #: mesh coordinate the bead is pulled along
    pull_component = 0

    def __init__(self, mesh: ngs.Mesh):
        self.dim = mesh.dim  # the dimension of F, C and the network

    def grad(self, v) -> ngs.CoefficientFunction:
        """∇v of a vector field (d × d)."""
        return ngs.grad(v)

    def grad_scalar(self, q) -> ngs.CoefficientFunction:
        return ngs.grad(q)

    def vector(self, v) -> ngs.CoefficientFunction:
        return v

    def weighted(self, density: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
        """The integrand of ∫ density dX on the mesh (unchanged: the weight is 1)."""
        return density

    @staticmethod
    def force_scale(symmetric: bool) -> float:
        """Factor from the integral over the meshed bead boundary to F (per unit bead surface, a = 1)."""
        return (2.0 if symmetric else 1.0) / math.pi


class Axisymmetric:
    """A body of revolution about z, meshed in the meridian half-plane r ≥ 0 (mesh x = r, mesh y = z)."""

    name = "axisymmetric"
    pull_component = 1  # along the axis of symmetry

    def __init__(self, mesh: ngs.Mesh):
        if mesh.dim != 2:
            raise ValueError(f"an axisymmetric problem is meshed in the meridian plane (2D), got a {mesh.dim}D mesh")
        self.dim = 3
        self.r = ngs.x

    def grad(self, v) -> ngs.CoefficientFunction:
        """∇v in (e_r, e_z, e_θ): [[∂_r v_r, ∂_z v_r, 0], [∂_r v_z, ∂_z v_z, 0], [0, 0, v_r / r]]."""
        g = ngs.grad(v)
        return ngs.CF((g[0, 0], g[0, 1], 0,
                       g[1, 0], g[1, 1], 0,
                       0, 0, v[0] / self.r), dims=(3, 3))

    def grad_scalar(self, q) -> ngs.CoefficientFunction:
        g = ngs.grad(q)
        return ngs.CF((g[0], g[1], 0))

    def vector(self, v) -> ngs.CoefficientFunction:
        return ngs.CF((v[0], v[1], 0))

    def weighted(self, density: ngs.CoefficientFunction) -> ngs.CoefficientFunction:
        """2πr · density: the integrand of a volume (or surface) integral over the body of revolution."""
        return (2 * math.pi) * self.r * density

    @staticmethod
    def force_scale(symmetric: bool) -> float:
        # the weight already integrates over the full revolution; the sphere's area is π a² (a = 1)
        return 1.0 / math.pi


COORDINATES = {c.name: c for c in (Planar, Axisymmetric)}


def coordinates(geometry: str, mesh: ngs.Mesh):
    """The coordinate system of ``Scene.geometry`` on ``mesh``."""
    if geometry not in COORDINATES:
        raise ValueError(f"geometry={geometry!r}: allowed values {tuple(COORDINATES)}")
    return COORDINATES[geometry](mesh)


def point_measures(coords, irs, dxq) -> np.ndarray:
    """The reference measure of each point of the IntegrationRuleSpace ``irs`` (its rule's weight × the mapped
    volume × the coordinate weight, 2πr axisymmetric), in the order of its points, which is that of
    ``mesh.MapToAllElements`` over its rules: ∫ v over the space's own rule ``dxq`` is the weight of v's point."""
    v = irs.TestFunction()
    lf = ngs.LinearForm(irs)
    lf += coords.weighted(ngs.CF(1.0)) * v * dxq
    lf.Assemble()
    return lf.vec.FV().NumPy().copy()
