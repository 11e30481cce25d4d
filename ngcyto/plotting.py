"""Figures: Fig. 5g style force plots, fit overlays."""
from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure


def subplots(nrows: int = 1, ncols: int = 1, *, figsize, **kwargs):
    """A figure and its axes made without pyplot: no backend is chosen or changed, so importing or calling
    ngcyto's plotting leaves a notebook's inline backend alone; the figure renders itself in Jupyter and
    saves with ``fig.savefig``."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def plot_forces(result, path: str | Path | None = None, title: str | None = None):
    """F, F_sk, F_pore against time and against bead displacement (paper Fig. 5g), or an indenter's force against
    time and depth; returns the figure."""
    fig, (ax1, ax2) = subplots(1, 2, figsize=(10, 4))
    indentation = "indentation_depth" in result.series
    # the mixture's total force (the residual at the bead) beside the paper's φ-weighted F = F_sk + F_pore, which is
    # 0.2–0.6 of it (docs/model.md, note 7): said in the legend, so that the larger curve is not read as an error
    curves = ((("force", "indenter force (total, compressive)", "k-"),) if indentation else
              (("force", "F = F_sk + F_pore (Eqs. 42–43)", "k-"), ("force_skeleton", "F_sk", "b--"),
               ("force_pore", "F_pore", "r-."),
               ("force_reaction", "mixture's total force (reaction; F is 0.2–0.6 of it)", "g:")))
    x = result.indentation_depth if indentation else result.bead_displacement
    for key, label, style in curves:
        y = getattr(result, key)
        ax1.plot(result.time, y, style, label=label)
        n = result.loading_end + 1
        ax2.plot(x[:n], y[:n], style, label=label)
    ax1.axvline(result.time[result.loading_end], color="0.7", lw=0.8)
    ax1.set_xlabel("t* (a/V)")
    # the unit the NetCDF and the CSV name (ngcyto.physical): a force on π a² c
    ax1.set_ylabel("force (π a² c)")
    ax2.set_xlabel("indentation depth h (a)" if indentation else "bead displacement Δx* (a)")
    ax2.set_ylabel("force (π a² c)")
    E = result.apparent_modulus
    name = "dF/dh" if indentation else "E_A"
    ax2.set_title("loading: " + (f"{name} = {E:.4g}" if E is not None else f"{name} not measured"))
    ax1.legend(fontsize=8)
    s = result.scene
    fig.suptitle(title or f"τ_ve = {s.tau_ve:g}, τ_pe = {s.tau_pe:g}, {s.discretization}, {s.viscoelastic_arrangement}")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_fit(fit, path: str | Path | None = None):
    """Data and fitted model with residuals (left), the fitted point on the regime diagram (right); returns the
    figure."""
    import numpy as np

    from .recording import units

    rec = fit.recording
    f = units().Quantity(1.0, "N").to(rec.force_unit).magnitude
    fig = Figure(figsize=(12, 5.5))
    gs = fig.add_gridspec(2, 2, height_ratios=(3, 1), width_ratios=(1.4, 1))
    ax = fig.add_subplot(gs[0, 0])
    axr = fig.add_subplot(gs[1, 0], sharex=ax)
    axd = fig.add_subplot(gs[:, 1])
    t = rec.time
    ax.plot(t, rec.force * f, ".", color="0.55", ms=3, label="data")
    ax.plot(t, fit.model_force * f, "k-", lw=2, label="poroviscoelastic" + ("" if fit.indentation else f" ({fit.regime})"))
    if fit.indentation.get("master_curve_force") is not None:  # the labs' reading of the same hold
        ax.plot(t, fit.indentation["master_curve_force"] * f, "r--", lw=1.2, label="master curve (poroelastic)")
    rows = fit.model_comparison()[1:]  # the report's likelihood; ΔAIC relative to the poroviscoelastic fit
    for lf, row, style in zip(fit.lumped, rows, ("b--", "g-.", "m:")):
        ax.plot(t, lf.prediction * f, style, lw=1.2, label=f"{lf.model} (ΔAIC {row['delta_aic']:+.0f} vs poroviscoelastic)")
    for x in (rec.ramp_start, rec.ramp_start + rec.loading_duration):
        ax.axvline(x, color="0.8", lw=0.8)
    ax.set_ylabel(f"force ({rec.force_unit})")
    ax.legend(fontsize=8)
    ax.set_title((f"indentation fit ({fit.indentation['indenter']} indenter; c in Pa)" if fit.indentation else
                  "fit (model: axisymmetric 3D sphere; c in Pa)" if fit.geometry == "axisymmetric" else
                  "fit (model: 2D; stiffness up to the 2D-to-3D factor)")
                 + ("" if fit.model_adequate else " — the model does not describe the data"), fontsize=9,
                 color="k" if fit.model_adequate else "tab:red")
    axr.plot(t, (rec.force - fit.model_force) * f, "k.", ms=2)
    axr.axhline(0, color="0.6", lw=0.8)
    axr.set_xlabel("time (s)")
    axr.set_ylabel(f"residual ({rec.force_unit})")
    # regime diagram: the profile-likelihood region and the straight-line boundaries
    b = fit.boundaries
    g = fit.regime_grid
    if g.get("map"):
        mp = g["map"]
        E = np.asarray(mp["apparent_modulus"])
        if mp["order"][0] != "tau_ve":
            E = E.T
        TV, TP = np.meshgrid(mp["tau_ve"], mp["tau_pe"], indexing="ij")
        cs = axd.contourf(TV, TP, np.log10(np.maximum(E, 1e-6)), levels=20, cmap="viridis")
        fig.colorbar(cs, ax=axd, label="log10 E_A* (surrogate)")
    joint = False
    if g and len(g.get("names", [])) == 2:
        from scipy.stats import chi2

        X, Y = np.meshgrid(10 ** np.asarray(g["axes"][0]), 10 ** np.asarray(g["axes"][1]), indexing="ij")
        D = np.asarray(g["delta"])
        if g["names"][0] != "tau_ve":
            X, Y, D = Y.T, X.T, D.T
        axd.contour(X, Y, D, levels=[chi2.ppf(fit.confidence, 2)], colors="tab:red", linewidths=1.5)
        # the title names the red contour only where one is drawn (some grid point inside the level)
        joint = bool(np.any(D <= chi2.ppf(fit.confidence, 2)))
    for k in ("ve_low", "ve_high"):
        if np.isfinite(b.get(k, np.nan)):
            axd.axvline(b[k], color="w" if g.get("map") else "k", ls="--", lw=1)
    for k in ("pe_low", "pe_high"):
        if np.isfinite(b.get(k, np.nan)):
            axd.axhline(b[k], color="w" if g.get("map") else "k", ls="--", lw=1)
    tv, tp = fit.scene.tau_ve, fit.scene.tau_pe
    xe = fit.intervals.get("tau_ve")
    ye = fit.intervals.get("tau_pe")

    def err(iv, v, lo_default, hi_default):
        if iv is None:
            return [[0], [0]]
        lo = iv["low"] if iv["low"] is not None else lo_default
        hi = iv["high"] if iv["high"] is not None else hi_default
        return [[max(v - lo, 0)], [max(hi - v, 0)]]

    axd.errorbar([tv], [tp], xerr=err(xe, tv, 1e-4, 5e3), yerr=err(ye, tp, 1e-4, 5e3), fmt="o", color="tab:red",
                 ms=7, capsize=4, label="fit ± interval")
    axd.set_xscale("log")
    axd.set_yscale("log")
    axd.set_xlim(1e-4, 5e3)
    axd.set_ylim(1e-4, 5e3)
    axd.set_xlabel("τ_ve")
    axd.set_ylabel("τ_pe")
    p = fit.regime_probability.get(fit.regime)
    contour = f"; red contour: {fit.confidence:.0%} joint region" if joint else ""
    axd.set_title(f"regime {fit.regime} (p = {p:.0%}){contour}" if p is not None
                  else f"regime {fit.regime} (probability not assessed: "
                       f"{'the model does not describe the data' if not fit.model_adequate else 'no intervals'})",
                  fontsize=9)
    axd.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
