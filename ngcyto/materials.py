"""Free energies of the cytoplasm (paper Section 2.1, Eqs. 14–21, 38).

A material law here is a small pure function of the kinematics and the
parameters that returns a CoefficientFunction energy (per unit reference
volume, stresses on the filament stiffness c).  Stresses are never written by
hand: callers differentiate these energies with ``.Diff`` / ``Variation``.
Each energy is shifted so that it vanishes in the reference state; the
constant does not change any stress.
"""
from __future__ import annotations

from dataclasses import dataclass

import ngsolve as ngs

from .filaments import families_of
from .kinematics import isochoric_cauchy_green


def filament_directions(d: int) -> list[tuple[float, ...]]:
    """Initial filament directions f0, s0 (, n0 in 3D): the coordinate axes (Section 2.1)."""
    return [tuple(1.0 if i == j else 0.0 for j in range(d)) for i in range(d)]


def _family_stretch(Cbar: ngs.CoefficientFunction, a0: tuple[float, ...]) -> ngs.CoefficientFunction:
    # a0·C̄a0 written out over the non-zero products only, one per pair {i, j} (C̄ᵢⱼ + C̄ⱼᵢ: both entries, so that a
    # derivative with respect to a general matrix C stays symmetric): for the coordinate-axis families it is a
    # diagonal entry, where a matrix–vector product with a constant CF would carry the zeros through every
    # dual-number evaluation of the linearization.  (The isotropic network's many directions are one product
    # instead: :func:`network_energy_of_components`.)
    d = len(a0)
    i4 = sum(a0[i] * a0[j] * (Cbar[i, j] if i == j else Cbar[i, j] + Cbar[j, i])
             for i in range(d) for j in range(i, d) if a0[i] * a0[j] != 0)
    return ngs.sqrt(i4)


def network_energy(C: ngs.CoefficientFunction, alpha: float) -> ngs.CoefficientFunction:
    """Köry-type filament network energy Ψ_hyp(C̄) of Eq. 16 (units of c).

    Ψ_hyp = ½ Σ_families (sqrt(a0·C̄ a0) − 1/α)², minus its reference value
    (1 − 1/α)² · d/2 so that Ψ_hyp(I) = 0.  ``alpha`` is the pre-stretch of
    the filaments; the families are the coordinate axes.
    """
    d = C.dims[0]
    Cbar = isochoric_cauchy_green(C)
    psi = 0
    for a0 in filament_directions(d):
        psi = psi + 0.5 * (_family_stretch(Cbar, a0) - 1.0 / alpha) ** 2
    return psi - 0.5 * d * (1 - 1.0 / alpha) ** 2


def filament_direction_rule(d: int, degree: int, torsion_free: bool = False) -> tuple[list[tuple[float, ...]], list[float]]:
    """Directions uniformly distributed on the unit circle (d = 2) or sphere (d = 3) and their weights, for the
    isotropic network: a rule exact for polynomials (trigonometric on the circle) of ``degree``, one direction of
    each antipodal pair (a and −a are the same filament), weights summing to d — the number of families of the
    coordinate-axis network, so that both networks have the same stiffness scale.

    Circle: the trapezoid rule on [0, π) with degree // 2 + 3 points (spectrally accurate for a periodic
    integrand; two points more than exactness for the degree needs, which brings the stress error at degree 27
    from 1.1e-6 to 1.3e-7).  Sphere: Lebedev's rule of that degree (``scipy.integrate.lebedev_rule``).  The error of the
    stress, measured against a degree-131 rule for stretches up to 1.5: docs/model.md "Isotropic network".

    ``torsion_free`` (sphere only): the rule for a C with C₁₃ = C₂₃ = 0 (the meridian–hoop block structure of a
    torsion-free axisymmetric deformation, components (r, z, θ)).  Then a and its mirror image (a₁, a₂, −a₃)
    stretch alike, and Lebedev's rule, symmetric under that mirror, is folded onto one of each mirror pair with
    the pair's weight: the same sum in about half the directions (exact, not a coarser rule).
    """
    import numpy as np

    if d == 2:
        n = degree // 2 + 3
        angles = np.pi * np.arange(n) / n
        return [(float(np.cos(t)), float(np.sin(t))) for t in angles], [2.0 / n] * n
    if d != 3:
        raise ValueError(f"filament directions in {d} dimensions: 2 or 3 only")
    from scipy.integrate import lebedev_rule

    x, w = lebedev_rule(degree)
    keep = []
    for k in range(x.shape[1]):  # the first non-zero coordinate positive: one point of each pair
        v = x[:, k]
        first = v[np.argmax(np.abs(v) > 1e-12)]
        if first > 0:
            keep.append(k)
    w = 2 * w[keep]
    directions = [tuple(float(c) for c in x[:, k]) for k in keep]
    if torsion_free:
        folded: dict[tuple[float, ...], float] = {}
        for a, wa in zip(directions, w):
            # one representative of {±a, ±(a₁, a₂, −a₃)}: third component ≥ 0, first non-zero of the others > 0
            m = np.array([a[0], a[1], abs(a[2])])
            if m[np.argmax(np.abs(m[:2]) > 1e-12)] < 0:
                m[:2] = -m[:2]
            key = tuple(np.round(m, 12))
            folded[key] = folded.get(key, 0.0) + float(wa)
        directions, w = [tuple(float(c) for c in k) for k in folded], np.array(list(folded.values()))
    return directions, list(3.0 * w / w.sum())


def filament_energy(i4: ngs.CoefficientFunction, alpha: float) -> ngs.CoefficientFunction:
    """The Köry per-filament energy of Eq. 16 as a function of the squared filament stretch I₄ = a0·C̄a0 = λ²:
    ½(λ − 1/α)² − 1/(2α²) = ½ I₄ − √I₄/α (the constant dropped: no stress depends on it).

    Written with linear terms and a unary square root only, so that it acts componentwise on a vector of
    stretches (NGSolve's ``sqrt`` is componentwise; a vector minus a scalar is not defined): the isotropic network
    evaluates all its directions in one expression (:func:`network_energy_of_components`)."""
    return 0.5 * i4 - ngs.sqrt(i4) / alpha


@dataclass(frozen=True)
class DirectionRule:
    """A direction-sum network as linear algebra: I₄ of every direction at once is ``matrix · c`` with ``c`` the
    packed components of C̄ (:func:`packed_components`), and Ψ = Σ_k w_k ψ(I₄_k).

    pairs : the index pairs (i, j), i ≤ j, of C̄ that the stretches read (packed as C̄ᵢᵢ, and C̄ᵢⱼ + C̄ⱼᵢ for
        i < j: both entries, so that a derivative with respect to a general matrix C stays symmetric).
    matrix : (directions × pairs) rows a_i a_j of each direction.
    weights : the quadrature weights (sum d; several families: each family's weights times its stiffness).
    prestretch : α of each direction (several families, :func:`family_rule`), or None: one α for all, given
        to the energy."""

    pairs: tuple[tuple[int, int], ...]
    matrix: tuple[tuple[float, ...], ...]
    weights: tuple[float, ...]
    prestretch: tuple[float, ...] | None = None

    @property
    def size(self) -> int:
        return len(self.weights)


def direction_rule(d: int, degree: int, torsion_free: bool = False) -> DirectionRule:
    """:func:`filament_direction_rule` as a :class:`DirectionRule`.  ``torsion_free`` (3D): C̄₁₃ = C̄₂₃ = 0
    (axisymmetric kinematics), so those products are left out, and the folded rule is used."""
    tf = torsion_free and d == 3
    directions, weights = filament_direction_rule(d, degree, tf)
    pairs = _pairs(d, tf)
    matrix = tuple(tuple(a[i] * a[j] for (i, j) in pairs) for a in directions)
    return DirectionRule(pairs, matrix, tuple(weights))


def _pairs(d: int, torsion_free: bool) -> tuple[tuple[int, int], ...]:
    return tuple((i, j) for i in range(d) for j in range(i, d) if not (torsion_free and i != j and j == 2))


def family_rule(families, d: int, degree: int, torsion_free: bool = False) -> DirectionRule:
    """The :class:`DirectionRule` of several filament families (:class:`ngcyto.filaments.FilamentFamily`), one
    row per direction: ``"axes"`` the d coordinate axes (weight 1 each), ``"isotropic"`` the rule of
    :func:`filament_direction_rule` at ``degree`` (weights summing to d), vectors weight 1 each; every weight
    times the family's stiffness, every direction carrying its family's pre-stretch.  Vectors are in the scene's
    frame: planar (x, y); axisymmetric (x, y, z) along the pull axis, which is the second component of (r, z, θ).
    ``torsion_free`` (d = 3): C̄₁₃ = C̄₂₃ = 0, as :func:`direction_rule`."""
    tf = torsion_free and d == 3
    directions: list[tuple[float, ...]] = []
    weights: list[float] = []
    prestretch: list[float] = []
    for fam in families:
        if fam.directions == "axes":
            dirs, w = filament_directions(d), [1.0] * d
        elif fam.directions == "isotropic":
            dirs, w = filament_direction_rule(d, degree, tf)
        else:  # axisymmetric vectors lie along z (ngcyto.filaments.family_errors): (x, y, z) → (r, z, θ)
            dirs = [v if d == 2 else (v[0], v[2], v[1]) for v in fam.directions]
            w = [1.0] * len(dirs)
        directions += dirs
        weights += [fam.stiffness * x for x in w]
        prestretch += [fam.prestretch] * len(dirs)
    pairs = _pairs(d, tf)
    matrix = tuple(tuple(a[i] * a[j] for (i, j) in pairs) for a in directions)
    return DirectionRule(pairs, matrix, tuple(weights), tuple(prestretch))


def scene_direction_rule(scene, d: int, torsion_free: bool) -> DirectionRule:
    """The scene's network as a :class:`DirectionRule` (any network: the single one is one family)."""
    return family_rule(families_of(scene), d, scene.network_quadrature, torsion_free)


def packed_components(Cbar: ngs.CoefficientFunction, pairs) -> ngs.CoefficientFunction:
    """The vector (C̄ᵢᵢ or C̄ᵢⱼ + C̄ⱼᵢ for (i, j) in ``pairs``) that a :class:`DirectionRule` reads."""
    return ngs.CF(tuple(Cbar[i, j] if i == j else Cbar[i, j] + Cbar[j, i] for (i, j) in pairs))


def prestretch_groups(rule: DirectionRule, alpha: float | None = None):
    """(α, row indices) of the directions sharing one pre-stretch: ``alpha`` for all rows of a single-α rule."""
    if rule.prestretch is None:
        return [(alpha, list(range(rule.size)))]
    return [(a, [k for k, ak in enumerate(rule.prestretch) if ak == a]) for a in sorted(set(rule.prestretch))]


def stretch_derivatives(rule: DirectionRule, c: ngs.CoefficientFunction, alpha: float | None = None):
    """(N, w, ψ′, ψ″): the rule's rows grouped by pre-stretch (its matrix N and weights w in that order), and
    ψ′(I₄), ψ″(I₄) of every row's I₄ = N c as vector CFs in the same order (one expression per
    pre-stretch), by NGSolve's ``Diff`` of :func:`filament_energy`: ψ acts componentwise, so its derivative in the
    direction (1, …, 1) is the vector of ψ′(I₄_k).  For the point-held network and the ellipticity check."""
    import numpy as np

    groups = prestretch_groups(rule, alpha)
    order = [k for _, rows in groups for k in rows]
    N_all, w = np.array(rule.matrix)[order], np.array(rule.weights)[order]
    d1s, d2s, start = [], [], 0
    for a, rows in groups:
        N = N_all[start:start + len(rows)]
        start += len(rows)
        y = (ngs.CF(tuple(N.ravel()), dims=N.shape) * c).MakeVariable()
        ones = ngs.CF(tuple([1.0] * len(rows)))
        d1s.append(filament_energy(y, a).Diff(y, ones))
        d2s.append(d1s[-1].Diff(y, ones))
    d1, d2 = (d1s[0], d2s[0]) if len(groups) == 1 else (ngs.CF(tuple(d1s)), ngs.CF(tuple(d2s)))
    return N_all, w, d1, d2


def network_energy_of_components(c: ngs.CoefficientFunction, rule: DirectionRule,
                                 alpha: float | None = None) -> ngs.CoefficientFunction:
    """Σ_k w_k [ψ(I₄_k; α_k) − ψ(1; α_k)] with I₄ = rule.matrix · c (:func:`filament_energy` ψ): every direction's
    stretch in one matrix–vector product per pre-stretch rather than one expression tree per direction (the same
    numbers to round-off, cheaper to linearize and to compile: docs/performance.md "Against the FEniCS peer").
    ``alpha``: the one pre-stretch of a rule without per-direction ones (``rule.prestretch`` None)."""
    import numpy as np

    psi = 0
    for a, rows in prestretch_groups(rule, alpha):
        N, w = np.array(rule.matrix)[rows], np.array(rule.weights)[rows]
        i4 = ngs.CF(tuple(N.ravel()), dims=N.shape) * c
        psi = psi + ngs.InnerProduct(ngs.CF(tuple(w)), filament_energy(i4, a)) - float(w.sum()) * filament_energy(1.0, a)
    return psi


def isotropic_network_energy(C: ngs.CoefficientFunction, alpha: float, degree: int = 27,
                             torsion_free: bool = False) -> ngs.CoefficientFunction:
    """The Köry filament energy ½(λ − 1/α)² of Eq. 16 averaged over filament directions distributed uniformly
    on the unit sphere (circle in 2D), weighted to d families (:func:`filament_direction_rule`), minus its
    reference value: an isotropic network, symmetric about any axis (the axisymmetric bead needs one).
    ``torsion_free``: C has no meridian–hoop coupling (axisymmetric kinematics), so mirror-image directions are
    merged (the same energy, half the terms)."""
    d = C.dims[0]
    rule = direction_rule(d, degree, torsion_free)
    return network_energy_of_components(packed_components(isochoric_cauchy_green(C), rule.pairs), rule, alpha)


def scene_network_energy(C: ngs.CoefficientFunction, scene, torsion_free: bool | None = None) -> ngs.CoefficientFunction:
    """Ψ_hyp of the scene's network: the paper's coordinate-axis families (:func:`network_energy`), the
    isotropic network (:func:`isotropic_network_energy` with ``scene.network_quadrature``) or the sum of the
    scene's ``filament_families`` (:func:`family_rule`; docs/model.md "Filament families").  ``torsion_free``:
    whether C has no r–θ or z–θ entries (default: an axisymmetric scene's C, whose folded rule is half the terms;
    False for a C that may have them, e.g. the ellipticity check's perturbations)."""
    tf = scene.geometry == "axisymmetric" if torsion_free is None else torsion_free
    if scene.filament_families:
        rule = family_rule(scene.filament_families, C.dims[0], scene.network_quadrature, tf)
        return network_energy_of_components(packed_components(isochoric_cauchy_green(C), rule.pairs), rule)
    if scene.resolved_network == "isotropic":  # an axisymmetric C has no r–θ or z–θ entries: the folded rule
        return isotropic_network_energy(C, scene.alpha, scene.network_quadrature, torsion_free=tf)
    return network_energy(C, scene.alpha)


def pore_fluid_energy(J: ngs.CoefficientFunction, h_over_r: float) -> ngs.CoefficientFunction:
    """Pore-fluid shell energy Ψ_fl(ΔV_f) of Eq. 19 with ΔV_f = J − 1 (Eq. 26).

    Ψ_fl = (2H/3R) [3/2 (1+ΔV_f)^(2/3) + 3/4 (1+ΔV_f)^(-4/3)] − (2H/3R)(9/4).
    Its derivative is the fluid pressure p_fl of Eq. 28, and its second
    derivative at the reference state, 4H/(3R), is the drained bulk modulus
    of the mixture (the network energy is isochoric and has none).
    """
    k = 2.0 * h_over_r / 3.0
    t = J ** (2.0 / 3.0)  # J^(-4/3) = 1/t²: one power instead of two
    return k * (1.5 * t + 0.75 / (t * t) - 2.25)


def pore_fluid_pressure(J: ngs.CoefficientFunction, h_over_r: float) -> ngs.CoefficientFunction:
    """p_fl = dΨ_fl/dΔV_f (Eqs. 21, 28), obtained by differentiating :func:`pore_fluid_energy`."""
    Jv = J.MakeVariable()
    return pore_fluid_energy(Jv, h_over_r).Diff(Jv)


def network_shear_modulus(C: ngs.CoefficientFunction, alpha: float) -> ngs.CoefficientFunction:
    """μ_e = ∂Ψ_hyp/∂Ī_4f + ∂Ψ_hyp/∂Ī_4s (Eq. 38), used by the P1 stabilization.

    Equals (1 − 1/α) in the reference state, i.e. zero at α = 1 (docs/model.md, note 5).
    """
    d = C.dims[0]
    Cbar = isochoric_cauchy_green(C)
    mu = 0
    for a0 in filament_directions(d):
        # Ψ = ½(√I4 − 1/α)²  ⇒  ∂Ψ/∂I4 = ½ (1 − 1/(α √I4))
        mu = mu + 0.5 * (1 - 1.0 / (alpha * _family_stretch(Cbar, a0)))
    return mu
