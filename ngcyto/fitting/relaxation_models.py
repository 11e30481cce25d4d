"""Which relaxation model a recording supports (issue 36 item 4): one time, two branches or a power law.

:func:`compare_relaxation` fits the same recording with each model of :data:`RELAXATION_MODELS` (the free parameters
of the request plus the model's own: nothing for one time, the second branch's ``tau_ve_2`` and ``theta_ve_2``, or
the power law's ``power_law_exponent``), then judges all of them on one likelihood: the residuals in the recording's
force unit, Gaussian with the AR(1) coefficient of the best-fitting model's noise estimate (the residuals closest to
noise; 0 when its noise model is independent), AIC and BIC with each model's number of fitted parameters
(:func:`~ngcyto.fitting.guardrails.information_criteria`), and the whiteness of each model's whitened residuals
(Ljung–Box, :func:`~ngcyto.fitting.guardrails.ljung_box`).  The model chosen is the one of least AIC; a model worse
than it by ΔAIC > :data:`~ngcyto.fitting.guardrails.ADEQUACY_DELTA_AIC` is marked ``model_adequate = False`` with a
"does not describe" warning (its parameters are those of the wrong model), and when even the chosen model's
residuals are structured the comparison says that none describes the data.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .guardrails import ADEQUACY_DELTA_AIC, ADEQUACY_P_VALUE, information_criteria, ljung_box, whitened
from .objective import FitError
from .result import FitResult

#: model name → the free parameters it adds to the request's
RELAXATION_MODELS: dict[str, tuple[str, ...]] = {
    "single": (),
    "two-branch": ("tau_ve_2", "theta_ve_2"),
    "power-law": ("power_law_exponent",),
}
#: what each model is, for the report
MODEL_DESCRIPTIONS = {
    "single": "one Maxwell branch, e^(-t/tau_ve) (the paper's)",
    "two-branch": "two Maxwell branches (tau_ve, theta_ve) + (tau_ve_2, theta_ve_2)",
    "power-law": "power-law relaxation (1 + t/tau_ve)^(-beta)",
}


@dataclass
class RelaxationComparison:
    """The fits of one recording with each relaxation model and their judgement on one likelihood.

    fits : model → :class:`~ngcyto.fitting.FitResult`; rows : one per model, ``{"model", "k", "rss", "aic",
    "bic", "delta_aic", "delta_bic", "ljung_box_p", "white"}`` (ΔAIC, ΔBIC relative to the chosen model, ≥ 0);
    chosen : the model of least AIC; chosen_by_bic : of least BIC; rho : the likelihood's AR(1) coefficient;
    adequate : whether the chosen model's residuals are white; notes : what the comparison concludes, in words.
    """

    fits: dict[str, FitResult]
    rows: list[dict[str, Any]]
    chosen: str
    chosen_by_bic: str
    rho: float
    adequate: bool
    notes: list[str] = field(default_factory=list)

    @property
    def best(self) -> FitResult:
        """The chosen model's fit."""
        return self.fits[self.chosen]

    def table(self) -> str:
        fu = next(iter(self.fits.values())).recording.force_unit
        lines = [f"relaxation models compared on one likelihood (residuals in {fu}; "
                 + (f"AR(1) noise, coefficient {self.rho:.2f}" if self.rho else "independent noise")
                 + "; ΔAIC, ΔBIC relative to the chosen model):",
                 f"{'model':<12}{'k':>3}{'RSS/n [' + fu + '²]':>16}{'AIC':>12}{'ΔAIC':>8}{'ΔBIC':>8}"
                 f"{'Ljung-Box p':>13}  parameters (95 % intervals)"]
        for row in self.rows:
            fit = self.fits[row["model"]]
            lines.append(f"{row['model']:<12}{row['k']:>3}{row['rss'] / fit.recording.time.size:>16.4g}"
                         f"{row['aic']:>12.1f}{row['delta_aic']:>8.1f}{row['delta_bic']:>8.1f}"
                         f"{row['ljung_box_p']:>13.2g}  {_parameters(fit)}")
        lines += [f"chosen: {self.chosen} ({MODEL_DESCRIPTIONS[self.chosen]})"
                  + ("" if self.chosen_by_bic == self.chosen else f"; BIC prefers {self.chosen_by_bic}")]
        lines += self.notes
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return dict(chosen=self.chosen, chosen_by_bic=self.chosen_by_bic, rho=self.rho, adequate=self.adequate,
                    notes=list(self.notes), rows=[dict(r) for r in self.rows],
                    estimates={m: dict(f.estimates) for m, f in self.fits.items()},
                    intervals={m: dict(f.intervals) for m, f in self.fits.items()})

    def save(self, directory: str | Path) -> dict[str, Path]:
        """``comparison.json``, ``comparison.txt`` and each model's fit in ``<model>/`` (FitResult.save)."""
        from ..jsonio import dumps

        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        files = {"comparison": out / "comparison.json", "table": out / "comparison.txt"}
        files["comparison"].write_text(dumps(self.to_dict()))
        files["table"].write_text(self.table() + "\n")
        for model, fit in self.fits.items():
            fit.save(out / model)
        return files


def _parameters(fit: FitResult) -> str:
    shown = []
    for k in fit.free:
        if k == "scale":
            continue
        v = fit.estimates.get(k)
        iv = fit.intervals.get(k, {})
        lo, hi = iv.get("low"), iv.get("high")
        rng = f" [{lo:.3g}, {hi:.3g}]" if lo is not None and hi is not None else ""
        shown.append(f"{k} {v:.4g}{rng}")
    return ", ".join(shown)


def compare_relaxation(data, *, models: tuple[str, ...] | list[str] = tuple(RELAXATION_MODELS),
                       free: tuple[str, ...] | list[str] = ("tau_ve", "tau_pe", "scale"), **fit_options: Any
                       ) -> RelaxationComparison:
    """Fit ``data`` with each relaxation model in ``models`` and say which the data support.

    data, free, fit_options : as :func:`ngcyto.fitting.fit` (``free`` without the models' own parameters; each model
    adds its own, :data:`RELAXATION_MODELS`).  The geometry comparison is not run per model.
    """
    from .api import fit

    models = tuple(dict.fromkeys(models))
    bad = [m for m in models if m not in RELAXATION_MODELS]
    if bad or not models:
        raise FitError(f"models={list(models)!r}: choose among {tuple(RELAXATION_MODELS)}")
    own = sorted({p for m in RELAXATION_MODELS.values() for p in m} & set(free))
    if own:
        raise FitError(f"free={list(free)!r}: {own} belong to a relaxation model; compare_relaxation adds them")
    fit_options = dict(fit_options)
    fit_options.setdefault("compare_geometries", False)
    fits = {m: fit(data, free=tuple(free) + RELAXATION_MODELS[m], **fit_options) for m in models}
    return judge(fits)


def judge(fits: dict[str, FitResult]) -> RelaxationComparison:
    """The comparison of fits of one recording (model → FitResult) on one likelihood (module docstring)."""
    res = {m: r.residuals()[0] for m, r in fits.items()}  # (name, k, residuals in the force unit)
    best_fit = min(fits, key=lambda m: float(res[m][2] @ res[m][2]))
    rho = fits[best_fit].likelihood_rho
    rows = []
    for m, (_, k, e) in res.items():
        ic = information_criteria(e, k, rho)
        p, _ = ljung_box(whitened(e, rho))
        rows.append(dict(model=m, k=int(k), rss=float(e @ e), aic=ic["aic"], bic=ic["bic"], ljung_box_p=float(p),
                         white=bool(p >= ADEQUACY_P_VALUE)))
    chosen = min(rows, key=lambda r: r["aic"])
    by_bic = min(rows, key=lambda r: r["bic"])
    for r in rows:
        r["delta_aic"] = r["aic"] - chosen["aic"]
        r["delta_bic"] = r["bic"] - by_bic["bic"]
    notes = []
    for r in rows:
        if r["delta_aic"] > ADEQUACY_DELTA_AIC:
            f = fits[r["model"]]
            reason = (f"the {r['model']} model does not describe the data as well as the {chosen['model']} model "
                      f"(ΔAIC {r['delta_aic']:.0f} against it, same likelihood): its parameters are those of the wrong "
                      "model")
            f.model_adequate = False
            if reason not in f.warnings:
                f.warnings.insert(0, reason)
            if f.regime_probability:
                f.regime_probability = {}
            notes.append(reason)
    adequate = chosen["white"]
    if not adequate:
        notes.append(f"none of the models compared describes the data: even the {chosen['model']} model's residuals "
                     f"are structured beyond the noise (Ljung–Box p = {chosen['ljung_box_p']:.1e})")
    elif len(rows) > 1:
        second = sorted(rows, key=lambda r: r["aic"])[1]
        strength = "strongly" if second["delta_aic"] > ADEQUACY_DELTA_AIC else \
            "weakly" if second["delta_aic"] > 2 else "not distinguishably"
        notes.append(f"the data {strength} support the {chosen['model']} model over the {second['model']} model "
                     f"(ΔAIC {second['delta_aic']:.1f})")
    return RelaxationComparison(fits=fits, rows=rows, chosen=chosen["model"], chosen_by_bic=by_bic["model"],
                                rho=float(rho), adequate=bool(adequate), notes=notes)
