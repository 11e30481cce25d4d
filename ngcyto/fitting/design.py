"""Identifiability before the experiment (issue 19 item 7): which parameters a planned recording can determine.

For a planned protocol — bead size, speed, travel, hold, sampling and noise — :func:`design` predicts, at every
point of the τ_ve × τ_pe plane, the width of the 95 % interval a fit would give for log10 τ_ve, log10 τ_pe and
the stiffness c.  The prediction is the linearized (Fisher-information) interval of the fit's own model
(:mod:`ngcyto.fitting`): data = S F*(t*; θ) + b + noise with independent Gaussian noise of standard deviation
σ, θ = (log10 τ_ve, log10 τ_pe), S the force scale and b the offset.  With J the sensitivities of the model
curve at the sample times (central differences of the surrogate's curves, 0.05 decade; S and b analytic),
Cov = σ² (JᵀJ)⁻¹ and the 95 % width of parameter i is 2 · 1.96 · sqrt(Cov_ii) — decades for the timescales,
a relative width for c (∂/∂ln S).  It needs no simulation: the surrogate of the protocol (the shipped one when it
covers it, else built on first use, :func:`ngcyto.surrogate.surrogate_for`) supplies F*.

Interval widths scale with σ/√n (n samples); the profile-likelihood intervals of an actual fit are close to these
where the curve is close to linear in θ over the interval, and wider where a parameter sits on a plateau of
the regime diagram (then the linearized width is large too, and it says "not identifiable" in any case).
Correlated noise (``noise_correlation``, AR(1)) widens each width by the linearized fit's sandwich variance.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..recording import length_scale, quantity
from ..surrogate import Surrogate, default_surrogate, from_coordinate, surrogate_for, to_coordinate
from .objective import FitError

#: a parameter whose predicted 95 % interval is narrower than this (decades for τ, relative for c) is "identified"
IDENTIFIED_WIDTH = 0.5
_STEP = 0.05  # decades: the central-difference step of the sensitivities


@dataclass
class Design:
    """Predicted 95 % interval widths over the τ_ve × τ_pe plane for one planned protocol.

    tau_ve, tau_pe : the grid (ascending); width : {"tau_ve": decades, "tau_pe": decades, "c": relative} arrays of
    shape (len(tau_ve), len(tau_pe)); protocol : the planned protocol in SI and nondimensional units.
    """

    tau_ve: np.ndarray
    tau_pe: np.ndarray
    width: dict[str, np.ndarray]
    protocol: dict[str, Any]
    geometry: str = "axisymmetric"
    notes: list[str] = field(default_factory=list)

    def identified(self, name: str, threshold: float = IDENTIFIED_WIDTH) -> np.ndarray:
        """Where parameter ``name``'s predicted 95 % width is below ``threshold``."""
        return self.width[name] < threshold

    def at(self, tau_ve: float, tau_pe: float) -> dict[str, float]:
        """The predicted widths at the grid point nearest to (τ_ve, τ_pe) (log distance)."""
        i = int(np.argmin(np.abs(np.log10(self.tau_ve) - math.log10(tau_ve))))
        j = int(np.argmin(np.abs(np.log10(self.tau_pe) - math.log10(tau_pe))))
        return {k: float(v[i, j]) for k, v in self.width.items()}

    def table(self) -> str:
        p = self.protocol
        lines = [f"ngcyto design — {self.geometry} model; bead diameter {p['diameter_m'] * 1e6:.3g} µm, speed "
                 f"{p['speed_m_per_s'] * 1e6:.3g} µm/s, travel {p['distance_m'] * 1e9:.3g} nm, hold {p['hold_s']:.3g} s, "
                 f"{p['samples']} samples, noise {100 * p['noise_fraction']:.3g} % of the peak force",
                 f"predicted 95 % interval widths (τ in decades, c relative); identified where < {IDENTIFIED_WIDTH}:"]
        for name in ("tau_ve", "tau_pe", "c"):
            share = float(np.mean(self.identified(name)))
            lines.append(f"  {name:<7} identified over {share:.0%} of the plane "
                         f"(τ_ve, τ_pe ∈ [{self.tau_ve[0]:.3g}, {self.tau_ve[-1]:.3g}])")
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return dict(geometry=self.geometry, protocol=self.protocol, tau_ve=self.tau_ve.tolist(),
                    tau_pe=self.tau_pe.tolist(), width={k: v.tolist() for k, v in self.width.items()},
                    identified_width=IDENTIFIED_WIDTH, notes=self.notes)

    def save(self, directory: str | Path) -> dict[str, Path]:
        """``design.json`` and ``design.png`` (one map per parameter) in ``directory``."""
        from ..jsonio import dumps

        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        (out / "design.json").write_text(dumps(self.to_dict(), indent=2))
        self.figure().savefig(out / "design.png", dpi=120)
        return {"design.json": out / "design.json", "design.png": out / "design.png"}

    def figure(self):
        """The predicted widths as three maps over the regime diagram, the identified region outlined."""
        from ..plotting import subplots

        fig, axes = subplots(1, 3, figsize=(14, 4.2))
        TV, TP = np.meshgrid(self.tau_ve, self.tau_pe, indexing="ij")
        for ax, name in zip(axes, ("tau_ve", "tau_pe", "c")):
            w = np.log10(np.clip(self.width[name], 1e-3, 1e3))
            cs = ax.contourf(TV, TP, w, levels=np.linspace(-3, 3, 25), cmap="viridis_r", extend="both")
            ax.contour(TV, TP, self.width[name], levels=[IDENTIFIED_WIDTH], colors="white", linewidths=1.5)
            fig.colorbar(cs, ax=ax, label=f"log10 predicted 95 % width of {'log10 ' if name != 'c' else ''}{name}")
            ax.set(xscale="log", yscale="log", xlabel="τ_ve", ylabel="τ_pe",
                   title=f"{name}: identified inside the white line (< {IDENTIFIED_WIDTH})")
        fig.suptitle(self.table().splitlines()[0], fontsize=9)
        fig.tight_layout()
        return fig


def linearized_sd(J: np.ndarray, sigma: float, rho: float = 0.0) -> np.ndarray:
    """Standard deviations of the least-squares coefficients of the columns J (n × q) under stationary AR(1) noise
    of standard deviation ``sigma`` and coefficient ``rho``: the sandwich σ² (JᵀJ)⁻¹ JᵀRJ (JᵀJ)⁻¹ with
    R_ij = ρ^|i−j| (White 1980; σ² (JᵀJ)⁻¹ for ρ = 0).  A column the others explain (a singular JᵀJ) gives
    infinite deviations."""
    from .guardrails import ar1_correlation_times

    try:
        inv = np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        return np.full(J.shape[1], math.inf)
    middle = J.T @ ar1_correlation_times(J, rho) if rho else J.T @ J
    return sigma * np.sqrt(np.clip(np.diag(inv @ middle @ inv), 0, None))


def design(*, diameter=None, radius=None, speed, distance, hold, sample_rate=200.0, noise: float = 0.02,
           noise_correlation: float = 0.0, geometry: str = "axisymmetric", surrogate: Surrogate | None = None,
           points: int = 31, progress: bool = False) -> Design:
    """Predicted identifiability of a planned recording (module docstring).

    diameter | radius, speed, distance, hold : the planned protocol (quantities such as ``"1 um"``, ``"1 um/s"``,
        ``"100 nm"``, ``"2 s"``, or SI numbers).
    sample_rate : samples per second over the ramp and the hold (``"200 Hz"`` or a number).
    noise : the force noise's standard deviation as a fraction of the peak force (0 < noise < 1).
    noise_correlation : the lag-1 autocorrelation ρ of the noise (0 ≤ ρ < 1), as AR(1) noise: each width is
        the linearized fit's under that noise (the sandwich variance of :func:`linearized_sd`, as the fit's
        correlated-noise intervals use), not a common factor.
    geometry : the model, as in :func:`ngcyto.fit`; surrogate : one to use instead of the geometry's.
    points : grid points per timescale axis (within the surrogate's range).
    """
    def si(value, unit, name, dimension):  # a number is SI; anything else a quantity with a unit
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        return float(quantity(value, name=name, dimension=dimension).to(unit).magnitude)

    a = length_scale(diameter=diameter, radius=radius)
    v = si(speed, "m/s", "speed", "[length] / [time]")
    d = si(distance, "m", "distance", "[length]")
    h = si(hold, "s", "hold", "[time]")
    rate = si(sample_rate, "Hz", "sample_rate", "1 / [time]")
    for name, value, ok in (("speed", v, v > 0), ("distance", d, d > 0), ("hold", h, h >= 0),
                            ("sample_rate", rate, rate > 0), ("noise", noise, 0 < noise < 1),
                            ("noise_correlation", noise_correlation, 0 <= noise_correlation < 1),
                            ("points", points, isinstance(points, int) and 3 <= points <= 200)):
        if not ok:
            allowed = {"noise": "(0, 1), a fraction of the peak force", "noise_correlation": "[0, 1)",
                       "points": "an integer in [3, 200]", "hold": "≥ 0"}.get(name, "> 0")
            raise FitError(f"{name}={value!r}: allowed {allowed}")
    dx, hold_star = d / a, h * v / a
    if surrogate is None:
        shipped = default_surrogate(geometry)
        if shipped.covers(dx, hold_star):
            surrogate = shipped
        else:
            base = shipped.base.replace(displacement=dx, hold_time=hold_star)
            surrogate = surrogate_for(base, progress=progress, default=shipped)
    if not {"tau_ve", "tau_pe"} <= set(surrogate.axes):
        raise FitError(f"the surrogate's axes {list(surrogate.axes)} lack tau_ve and tau_pe")
    t_end = dx + hold_star  # t* of the recording's end (the ramp at V = 1 lasts Δx*)
    n = max(int(round((d / v + h) * rate)), 4)
    t = np.linspace(0.0, t_end, n)
    lo = np.array([to_coordinate(k, surrogate.axes[k][0]) for k in ("tau_ve", "tau_pe")]) + _STEP
    hi = np.array([to_coordinate(k, surrogate.axes[k][-1]) for k in ("tau_ve", "tau_pe")]) - _STEP
    gv, gp = np.linspace(lo[0], hi[0], points), np.linspace(lo[1], hi[1], points)
    order = [list(surrogate.axes).index(k) for k in ("tau_ve", "tau_pe")]
    fixed = {k: float(to_coordinate(k, getattr(surrogate.base, k))) for k in surrogate.axes
             if k not in ("tau_ve", "tau_pe")}

    def curves(cv, cp):
        coords = np.zeros((cv.size, len(surrogate.axes)))
        coords[:, order[0]], coords[:, order[1]] = cv, cp
        for k, c in fixed.items():
            coords[:, list(surrogate.axes).index(k)] = c
        F = surrogate.evaluate(coords)
        return np.array([np.interp(t, surrogate.time, f) for f in F])

    CV, CP = (x.ravel() for x in np.meshgrid(gv, gp, indexing="ij"))
    F0 = curves(CV, CP)
    dFv = (curves(CV + _STEP, CP) - curves(CV - _STEP, CP)) / (2 * _STEP)
    dFp = (curves(CV, CP + _STEP) - curves(CV, CP - _STEP)) / (2 * _STEP)
    width = {k: np.empty(CV.size) for k in ("tau_ve", "tau_pe", "c")}
    for m in range(CV.size):
        peak = float(np.max(np.abs(F0[m])))
        if not peak > 0:  # no force: nothing is identified
            for k in width:
                width[k][m] = math.inf
            continue
        # S = 1 (the widths do not depend on the scale); columns: log10 τ_ve, log10 τ_pe, ln S, offset
        J = np.column_stack([dFv[m], dFp[m], F0[m], np.ones(n)])
        sd = linearized_sd(J, noise * peak, noise_correlation)
        for k, s in zip(("tau_ve", "tau_pe", "c"), sd[:3]):
            width[k][m] = 2 * 1.96 * s
    shape = (points, points)
    notes = [f"linearized intervals from the {surrogate.source or 'given'} surrogate; a real fit's profile "
             "intervals are close where the curve is near-linear in the parameters, wider on the diagram's plateaus"]
    if noise_correlation:
        notes.append(f"widths for AR(1) noise of lag-1 autocorrelation {noise_correlation:g} (the sandwich variance "
                     "the fit's correlated-noise intervals use)")
    return Design(tau_ve=from_coordinate("tau_ve", gv), tau_pe=from_coordinate("tau_pe", gp),
                  width={k: w.reshape(shape) for k, w in width.items()},
                  protocol=dict(diameter_m=a, speed_m_per_s=v, distance_m=d, hold_s=h, sample_rate_hz=rate,
                                samples=n, noise_fraction=noise, noise_correlation=noise_correlation,
                                displacement=dx, hold_time=hold_star),
                  geometry=surrogate.base.geometry, notes=notes)
