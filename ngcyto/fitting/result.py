"""The result of a fit: estimates, intervals, physical parameters, the report and its files."""
from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..jsonio import dumps
from ..recording import Recording, units
from ..scene import Scene


# ---------------------------------------------------------------------------- result
@dataclass
class FitResult:
    """Everything a fit found.  Nondimensional values are the scene's (Table 1); ``dimensional`` holds
    the SI values; intervals are at ``confidence``.

    estimates : {"tau_ve", "tau_pe", ("tau_vis"), "alpha", "scale" (N per unit F*), "offset" (N)}.
    intervals : {free name: {"low", "high", "status", "method"}} in the parameter's own units (None =
        unbounded on that side within the explored range, which ``range`` gives).
    regime, regime_probability : label I–VII of the estimate and the probability of each label (both
        ``intervals`` and ``regime_probability`` are empty for ``fit(intervals=False)``).
    """

    recording: Recording
    scene: Scene
    free: tuple[str, ...]
    estimates: dict[str, float]
    intervals: dict[str, dict[str, Any]]
    dimensional: dict[str, float]
    regime: str
    regime_probability: dict[str, float]
    model_force: np.ndarray
    rss: float
    noise: float
    n_parameters: int
    lumped: list = field(default_factory=list)
    profiles: dict[str, dict[str, list]] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    simulations: int = 0
    warnings: list[str] = field(default_factory=list)
    geometry_factor: float = 1.0
    confidence: float = 0.95
    boundaries: dict[str, float] = field(default_factory=dict)
    surrogate_source: str = ""
    regime_grid: dict[str, Any] = field(default_factory=dict, repr=False)
    path_comparison: dict[str, float] = field(default_factory=dict)
    #: the other geometry's surrogate-only estimates for the same recording (``fit(compare_geometries=True)``)
    geometry_comparison: dict[str, Any] = field(default_factory=dict)
    noise_model: dict[str, Any] = field(default_factory=dict)
    #: False when the fitted model does not describe the recording (residuals structured beyond the noise model, or a
    #: compared model better by ΔAIC > 10: :func:`ngcyto.fitting.guardrails.adequacy`); the reason is in ``warnings``
    model_adequate: bool = True
    #: the adequacy test's numbers (Ljung–Box p-value and lags, the best compared model and its ΔAIC)
    adequacy: dict[str, Any] = field(default_factory=dict)
    #: an indentation fit's indenter, protocol, skeleton moduli (Pa) and master-curve fit
    #: (:func:`ngcyto.fitting.indentation.indentation_report`); empty for a bead pull
    indentation: dict[str, Any] = field(default_factory=dict)

    @property
    def geometry(self) -> str:
        """The geometry of the fitted model: ``"planar"`` or ``"axisymmetric"``."""
        return self.scene.geometry

    @property
    def model_description(self) -> str:
        if self.indentation:
            return f"axisymmetric AFM indentation of a layer ({self.indentation['indenter']} indenter)"
        return ("axisymmetric 3D (a spherical bead)" if self.geometry == "axisymmetric"
                else "planar 2D (a disc, per unit depth)")

    @property
    def geometry_note(self) -> str:
        """What the geometry means for the numbers: said in every report."""
        if self.indentation:
            return ("the model is an indenter pressed into a layer in 3D (axisymmetric): c, k, mu and the moduli are "
                    "in physical units (force = pi a^2 c F*, a the indenter's diameter); the regime diagram's "
                    "boundaries are the bead pull's, so no regime is assessed.")
        if self.geometry == "axisymmetric":
            return ("the model is a spherical bead in 3D (axisymmetric): c, k, mu and E_A are in physical units "
                    "with no geometry factor (force = pi a^2 c F*, docs/model.md \"Forces in three dimensions\").")
        return ("the model is 2D; t_ve and the curve shape are quantitative, the stiffness c (and k, mu, E_A, which "
                f"use it) only up to the 2D-to-3D geometry factor g = {self.geometry_factor:g} (paper Section 6.1; "
                "fit with geometry='axisymmetric' for a sphere).")

    @property
    def information_criteria(self) -> dict[str, float]:
        """AIC and BIC of the poroviscoelastic fit (the first row of :meth:`model_comparison`)."""
        row = self.model_comparison()[0]
        return dict(aic=row["aic"], bic=row["bic"])

    def _force_unit_factor(self) -> float:
        return float(units().Quantity(1.0, "N").to(self.recording.force_unit).magnitude)

    @property
    def likelihood_rho(self) -> float:
        """The AR(1) coefficient of the likelihood every model is compared on: the intervals' noise model's
        (``noise_model["rho_noise"]``) when it is AR(1), else 0 (independent noise)."""
        return float(self.noise_model.get("rho_noise", 0.0)) if self.noise_model.get("method") == "ar1" else 0.0

    def residuals(self) -> list[tuple[str, int, np.ndarray]]:
        """(model, fitted parameters, residuals in the recording's force unit) of the poroviscoelastic fit, then of
        each lumped model: what :meth:`model_comparison` and the adequacy test judge."""
        f = self._force_unit_factor()
        y = self.recording.force * f
        return [("poroviscoelastic", self.n_parameters, y - np.asarray(self.model_force) * f)] + \
            [(lf.model, lf.k, y - np.asarray(lf.prediction) * f) for lf in self.lumped]

    def model_comparison(self) -> list[dict[str, Any]]:
        """The poroviscoelastic fit and each lumped model on one likelihood (:func:`~ngcyto.fitting.guardrails.
        information_criteria`: residuals in the recording's force unit, the noise model of the intervals — AR(1)
        with its coefficient, or independent): rows ``{"model", "k", "rss" (force unit²), "aic", "bic",
        "delta_aic"}``, ΔAIC relative to the poroviscoelastic fit (negative: the other model is better)."""
        from .guardrails import information_criteria

        out = []
        for name, k, res in self.residuals():
            ic = information_criteria(res, k, self.likelihood_rho)
            out.append(dict(model=name, k=int(k), rss=float(res @ res), aic=ic["aic"], bic=ic["bic"]))
        for row in out:
            row["delta_aic"] = row["aic"] - out[0]["aic"]
        return out

    # ------------------------------------------------------------------ report
    def table(self) -> str:
        ureg = units()
        fu = self.recording.force_unit
        adequacy = ("model adequacy: the fitted model describes the recording within its noise model"
                    if self.model_adequate else
                    "MODEL INADEQUATE: " + ("; ".join(self.adequacy.get("reasons", [])) or "see the warnings"))
        lines = [adequacy, f"ngcyto fit — {self.recording.source or 'recording'}: {self.recording.describe()}",
                 f"model: {self.model_description} poroviscoelastic "
                 f"{'model' if self.indentation else 'bead pull'}, free {', '.join(self.free)}; "
                 f"{self.simulations} direct simulations; RSS-based noise σ = "
                 f"{ureg.Quantity(self.noise, 'N').to(fu).magnitude:.3g} {fu}",
                 *([f"relaxation: {self.scene.viscoelasticity.describe()} (tau_ve: the first branch's time, or the "
                    "power law's crossover)"] if self.scene.maxwell_branches or self.scene.relaxation != "exponential"
                   else []),
                 f"units: lengths on the {'indenter' if self.indentation else 'bead'} diameter a = "
                 f"{ureg.Quantity(self.recording.diameter, 'm').to_compact():~.4g}, "
                 f"times on a/V = {self.recording.time_scale:.4g} s, stresses on c", ""]
        lines.append(f"{'parameter':<11}{'estimate':>12}  {int(round(self.confidence * 100))} % interval"
                     f"{'':<14}{'dimensional':<}")
        dims = self.dimensional
        rows = [("tau_ve", "t_ve", "s"), ("tau_pe", "k", "m^2/(Pa s)"), ("tau_vis", "mu", "Pa s"),
                ("alpha", None, None), ("power_law_exponent", None, None), ("tau_ve_2", "t_ve_2", "s"),
                ("theta_ve_2", None, None), ("scale", "c", "Pa")]
        for name, dname, dunit in rows:
            if name not in self.estimates:
                continue
            est = self.estimates[name]
            iv = self.intervals.get(name)
            if iv is None:
                rng = "no interval (intervals=False)" if name in self.free and not self.intervals else "fixed"
            else:
                lo = "" if iv["low"] is None else f"{iv['low']:.3g}"
                hi = "" if iv["high"] is None else f"{iv['high']:.3g}"
                rng = {"identified": f"[{lo}, {hi}]", "lower bound": f"> {lo}", "upper bound": f"< {hi}",
                       "not identifiable": "not identifiable"}[iv["status"]]
            dim = ""
            if dname:
                q = ureg.Quantity(dims[dname], dunit)
                q = q.to("um**2/(Pa*s)") if dname == "k" else q.to_compact()
                dim = f"{dname} = {q:~.3gP}"
            shown = est if name != "scale" else ureg.Quantity(est, "N").to(fu).magnitude
            if name == "scale" and iv and iv["status"] == "identified":
                f = ureg.Quantity(1.0, "N").to(fu).magnitude
                rng = f"[{iv['low'] * f:.3g}, {iv['high'] * f:.3g}] {fu}"
            if iv is not None and iv["status"] != "identified":
                # the curve only bounds this parameter: the point estimate is not a result
                lines.append(f"{name:<11}{'(' + format(shown, '.3g') + ')':>12}  {rng:<26}{dim} "
                             "[bound: estimate not meaningful]")
                continue
            lines.append(f"{name:<11}{shown:>12.4g}  {rng:<26}{dim}")
        off = ureg.Quantity(self.estimates["offset"], "N").to(fu).magnitude
        lines.append(f"{'offset':<11}{off:>12.4g}  {fu}")
        if "drift" in self.estimates:
            rate = ureg.Quantity(self.estimates["drift"], "N/s").to(f"{fu}/s").magnitude
            lines.append(f"{'drift':<11}{rate:>12.4g}  {fu}/s (a linear baseline drift, fitted beside the offset)")
        if not self.indentation:
            lines.append(f"{'E_A':<11}{self.estimates['apparent_modulus']:>12.4g}  (model units; "
                         f"E_A = {ureg.Quantity(dims['E_A'], 'Pa').to_compact():~.3g})")
        if "D_p" in dims:
            iv = dims.get("D_p_interval")
            shown = "" if iv is None else "  [" + ", ".join("" if v is None else f"{v * 1e12:.3g}" for v in iv) + \
                f"] µm²/s ({int(round(self.confidence * 100))} %, from τ_pe's)"
            lines.append(f"{'D_p':<11}{'':>12}  poroelastic diffusivity k M = "
                         f"{ureg.Quantity(dims['D_p'], 'm**2/s').to('um**2/s'):~.3gP}{shown}")
        lines += self._indentation_lines()
        probs = ", ".join(f"{k} {v:.0%}" for k, v in sorted(self.regime_probability.items(), key=lambda kv: -kv[1])
                          if v >= 0.005)
        not_assessed = "the model does not describe the data" if not self.model_adequate else "intervals=False"
        if not self.indentation:
            lines += ["", f"regime: {self.regime}  (probability {self.regime_probability.get(self.regime, 0):.0%}; "
                      f"{probs})" if self.regime_probability else
                      f"regime: {self.regime}  (probability not assessed: {not_assessed})"]
        rho = self.likelihood_rho
        lines += ["", f"model comparison (residuals in {fu}; likelihood of "
                      + (f"AR(1) noise, coefficient {rho:.2f}" if rho else "independent Gaussian noise")
                      + "; ΔAIC relative to the poroviscoelastic fit, negative = better than it):",
                  f"{'model':<22}{'k':>3}{'RSS/n [' + fu + '²]':>14}{'AIC':>11}{'ΔAIC':>8}{'BIC':>11}"]
        for row in self.model_comparison():
            lines.append(f"{row['model']:<22}{row['k']:>3}{row['rss'] / self.recording.time.size:>14.3g}"
                         f"{row['aic']:>11.1f}{row['delta_aic']:>8.1f}{row['bic']:>11.1f}")
        lines += ["", f"note: {self.geometry_note}"]
        nm = self.noise_model
        if nm:
            lines += ["", "intervals: independent noise (lag-1 autocorrelation of the residuals "
                          f"{nm['rho']:.2f})" if nm["method"] == "iid" else
                      "intervals: widened for correlated residuals (AR(1) noise, coefficient "
                      f"{nm.get('rho_noise', nm['rho']):.2f} from the residuals' lag-1 autocorrelation {nm['rho']:.2f}; "
                      "variance × " + ", ".join(f"{k} {v:.3g}" for k, v in nm.get("inflations", {}).items())
                      + f"; effective samples {self.recording.time.size / nm['inflation']:.0f} of "
                      f"{self.recording.time.size} for the widest)"]
        checked = [c for iv in self.intervals.values() for c in (iv.get("checked") or {}).values()]
        if checked:
            from scipy.stats import chi2

            d = [c["delta_direct"] for c in checked]
            lines += [f"interval ends: checked by direct simulation of the profile's end points "
                      f"({sum(c['rounds'] for c in checked)} simulations); at the last ones simulated ΔRSS/σ² = "
                      f"{min(d):.2f}–{max(d):.2f} (the interval's level: {chi2.ppf(self.confidence, 1):.2f})"]
        widened = [f"{k} {side}" for k, iv in self.intervals.items() for side in (iv.get("widened") or {})]
        if widened:
            lines += ["interval ends widened to values that simulated curves fit within the level: "
                      + ", ".join(widened)]
        if self.path_comparison.get("failed"):
            lines += ["", f"bead path: the measured one; the ideal ramp's simulation failed ({self.path_comparison['failed']})"]
        elif self.path_comparison:
            pc = self.path_comparison
            lines += ["", f"bead path: the measured one (a trace of {len(self.scene.trace)} samples); the ideal ramp at "
                          f"the same parameters fits {pc['rss_ratio']:.3g}x the RSS (E_A {pc['apparent_modulus_ideal']:.4g} "
                          f"against {self.estimates['apparent_modulus']:.4g}); refit with bead_path='ideal' to compare "
                          "estimates"]
        gc = self.geometry_comparison
        if gc.get("skipped"):
            lines += ["", f"{gc['geometry']} model: not compared ({gc['skipped']})"]
        elif gc:
            g_note = " (times the unknown 1/g)" if gc["geometry"] == "planar" else ""
            lines += ["", f"the {gc['geometry']} model on the same recording (its surrogate alone): tau_ve "
                          f"{gc.get('tau_ve', float('nan')):.3g}, tau_pe {gc.get('tau_pe', float('nan')):.3g}, c "
                          f"{gc.get('c_SI') or float('nan'):.3g} Pa{g_note}, E_A {gc.get('E_A_SI') or float('nan'):.3g} "
                          f"Pa, regime {gc.get('regime')}"]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def _indentation_lines(self) -> list[str]:
        """The skeleton's moduli and the master-curve fit, side by side (an indentation fit's report)."""
        ind = self.indentation
        if not ind:
            return []
        pct = f"{int(round(self.confidence * 100))} %"

        def kpa(v):
            return f"{v:.4g} Pa"

        lines = ["", f"skeleton moduli (from c; {pct} intervals from c's):"]
        for label in ("instantaneous", "relaxed"):
            m, iv = ind[label], ind[label].get("intervals", {})
            shown = ", ".join(f"{k} {kpa(m[k])}" + (f" [{iv[k][0]:.3g}, {iv[k][1]:.3g}]" if k in iv else "")
                              for k in ("G", "E_drained", "E_undrained"))
            lines.append(f"  {label:<14}{shown}, nu {m['nu']:.3f}")
        mc = ind.get("master_curve")
        if mc:
            iv = mc["intervals"]
            lines += [f"master-curve fit of the hold (the labs' linear poroelastic reading; {pct} Wald):",
                      f"  G {kpa(mc['G'])} [{iv['G'][0]:.3g}, {iv['G'][1]:.3g}], nu {mc['nu']:.3f} "
                      f"[{iv['nu'][0]:.3f}, {iv['nu'][1]:.3f}], E_drained {kpa(mc['E_drained'])}, D "
                      f"{mc['D'] * 1e12:.3g} µm²/s [{iv['D'][0] * 1e12:.3g}, {iv['D'][1] * 1e12:.3g}]"
                      + (f" (ngcyto's D_p {self.dimensional['D_p'] * 1e12:.3g} µm²/s)" if "D_p" in self.dimensional
                         else "")]
        else:
            lines.append("master-curve fit of the hold: not determined by this recording")
        pr = ind.get("master_curve_prony")
        if pr:
            lines.append(f"  times a Prony term 1 - theta (1 - exp(-t/tau)): G {kpa(pr['G'])}, nu {pr['nu']:.3f}, D "
                         f"{pr['D'] * 1e12:.3g} µm²/s, theta {pr['theta']:.3f}, tau {pr['tau']:.3g} s")
        return lines

    def to_dict(self) -> dict[str, Any]:
        comparison = self.model_comparison()
        return dict(source=self.recording.source, free=list(self.free), estimates=self.estimates,
                    intervals=self.intervals, dimensional=self.dimensional, regime=self.regime,
                    regime_probability=self.regime_probability, boundaries=self.boundaries,
                    rss=self.rss, noise=self.noise, n=int(self.recording.time.size), k=self.n_parameters,
                    information_criteria={k: comparison[0][k] for k in ("aic", "bic")}, model_comparison=comparison,
                    lumped=[dict(f.to_dict(), **{k: row[k] for k in ("aic", "bic", "delta_aic")})
                            for f, row in zip(self.lumped, comparison[1:])],
                    model_adequate=self.model_adequate, adequacy=self.adequacy,
                    profiles=self.profiles, timings=self.timings, simulations=self.simulations,
                    confidence=self.confidence, geometry_factor=self.geometry_factor, warnings=self.warnings,
                    surrogate=self.surrogate_source, path_comparison=self.path_comparison,
                    geometry_comparison=self.geometry_comparison,
                    noise_model=self.noise_model,
                    length_unit="bead diameter",
                    protocol=dict(diameter_m=self.recording.diameter, radius_m=self.recording.radius, speed_m_per_s=self.recording.speed,
                                  distance_m=self.recording.distance, ramp_start_s=self.recording.ramp_start),
                    geometry=self.geometry, note=self.geometry_note,
                    experiment="indentation" if self.indentation else "bead-pull",
                    indentation={k: v for k, v in self.indentation.items() if k != "master_curve_force"})

    def save(self, directory: str | Path) -> dict[str, Path]:
        """Write ``scene.toml`` (the fitted scene), ``fit.json`` and ``fit.png`` into ``directory``.

        Everything is rendered first into a temporary directory next to it and then moved into place
        file by file (atomic renames), so a failure never leaves a half-written report."""
        out = Path(directory)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".fit-", dir=out.parent))
        try:
            header = (f"# fitted by ngcyto fit to {self.recording.source or 'a recording'}\n"
                      f"# free: {', '.join(self.free)}; regime {self.regime}\n")
            (tmp / "scene.toml").write_text(header + self.scene.to_toml())
            (tmp / "fit.json").write_text(dumps(self.to_dict(), indent=2))
            from ..plotting import plot_fit

            plot_fit(self, tmp / "fit.png")
            out.mkdir(parents=True, exist_ok=True)
            written = {}
            for name in ("scene.toml", "fit.json", "fit.png"):
                os.replace(tmp / name, out / name)
                written[name] = out / name
            return written
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
