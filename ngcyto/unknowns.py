"""The named unknown fields of a problem, composed into one NGSolve compound space.

Each piece of a problem (the formulation, the flow model, the pressure level) adds the fields it needs
by name — ``u`` (a ``VectorH1``), ``p_pore``, ``p``, ``dvf``, ``w``, ``level`` — and reads trial,
test, current and previous values by name, so no module computes component indices.  The order of
:meth:`Unknowns.add` calls is the DOF order.
"""
from __future__ import annotations

import ngsolve as ngs


def _parts(space: ngs.FESpace) -> list:
    """The scalar spaces of a vector space (``VectorH1``: one per Cartesian component), or the space itself."""
    return list(space.components) if isinstance(space, ngs.comp.ProductSpace) else [space]


class Unknowns:
    """An ordered set of named FE spaces; after :meth:`build`, the compound space and its fields by name."""

    def __init__(self, mesh: ngs.Mesh):
        self.mesh = mesh
        self._spaces: dict[str, ngs.FESpace] = {}

    def add(self, name: str, space: ngs.FESpace) -> None:
        if name in self._spaces:
            raise ValueError(f"unknown {name!r} added twice")
        self._spaces[name] = space

    def __contains__(self, name: str) -> bool:
        return name in self._spaces

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._spaces)

    def build(self) -> ngs.FESpace:
        """The compound space, the current and previous GridFunctions, and the proxies by name."""
        self.fes = ngs.FESpace(list(self._spaces.values()))
        self._index = {name: i for i, name in enumerate(self._spaces)}
        self.gf, self.gf_old = ngs.GridFunction(self.fes), ngs.GridFunction(self.fes)
        trial, test = self.fes.TrialFunction(), self.fes.TestFunction()
        self.trial = dict(zip(self._spaces, trial))
        self.test = dict(zip(self._spaces, test))
        self.current = dict(zip(self._spaces, self.gf.components))
        self.old = dict(zip(self._spaces, self.gf_old.components))
        return self.fes

    def space(self, name: str) -> ngs.FESpace:
        return self._spaces[name]

    def range(self, name: str) -> slice:
        """The DOFs of ``name`` in the compound vector."""
        r = self.fes.Range(self._index[name])
        return slice(r.start, r.stop)

    def component_range(self, name: str, component: int) -> slice:
        """The DOFs of one Cartesian component of a vector field (or of a scalar field, component 0)."""
        outer = self.range(name)
        parts = _parts(self._spaces[name])
        if not 0 <= component < len(parts):
            raise ValueError(f"component {component} of {name!r}: it has {len(parts)} component(s)")
        start = outer.start + sum(p.ndof for p in parts[:component])
        return slice(start, start + parts[component].ndof)

    def component_gf(self, gf: ngs.GridFunction, name: str, component: int):
        """The scalar GridFunction of one component of ``name`` inside ``gf`` (for ``Set``)."""
        g = gf.components[self._index[name]]
        return g.components[component] if len(_parts(self._spaces[name])) > 1 else g

    def component_space(self, name: str, component: int) -> ngs.FESpace:
        return _parts(self._spaces[name])[component]
