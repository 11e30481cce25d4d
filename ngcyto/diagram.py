"""Regime-diagram figures of a sweep directory (Figs. 4a, 6, 7a and 9): ``ngcyto plot DIR``.

:func:`plot_sweep` writes PNGs and ``diagram.json`` (the straight-line boundaries, the
agreement between the boundary labels and the force-curve labels of :mod:`ngcyto.analysis`,
and the Appendix 3 fit coefficients).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .analysis import (BASELINE_POINTS, GRADIENT_THRESHOLD, REGIMES, boundary_label, fit_exponential, fit_global,
                       global_model, log_gradients, relaxation_factor, simplified_boundaries)
from .sweeps import load_sweep

REGIME_COLOURS = dict(zip(REGIMES, ("#7f7f7f", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2")))


def _finish(fig, files: list, path: Path) -> None:
    """Lay out, save (130 dpi) and close a figure; remember its path."""
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    files.append(path)


def _tau_plane(ax, title: str) -> None:
    ax.set(xscale="log", yscale="log", xlabel="τ_ve", ylabel="τ_pe", title=title)


def _boundary_lines(ax, b, colour="white", style="--", label=None):
    first = True
    for key in ("ve_low", "ve_high"):
        if np.isfinite(b[key]):
            ax.axvline(b[key], color=colour, ls=style, lw=1.5, label=label if first else None)
            first = False
    for key in ("pe_low", "pe_high"):
        if np.isfinite(b[key]):
            ax.axhline(b[key], color=colour, ls=style, lw=1.5, label=label if first else None)
            first = False


def _region_centres(b, tv, tp):
    """A point inside each of the seven straight-line regions (geometric centre in log space)."""
    lo_v, hi_v = math.log10(tv.min()), math.log10(tv.max())
    lo_p, hi_p = math.log10(tp.min()), math.log10(tp.max())
    v1 = math.log10(b["ve_low"]) if np.isfinite(b["ve_low"]) else lo_v
    v2 = math.log10(b["ve_high"]) if np.isfinite(b["ve_high"]) else hi_v
    p1 = math.log10(b["pe_low"]) if np.isfinite(b["pe_low"]) else lo_p
    p2 = math.log10(b["pe_high"]) if np.isfinite(b["pe_high"]) else hi_p
    mid = lambda a, c: 10 ** (0.5 * (a + c))  # noqa: E731
    return {"I": (mid(lo_v, v1), mid(lo_p, hi_p)), "II": (mid(v1, v2), mid(p2, hi_p)), "V": (mid(v1, v2), mid(p1, p2)),
            "VII": (mid(v1, v2), mid(lo_p, p1)), "III": (mid(v2, hi_v), mid(p2, hi_p)),
            "IV": (mid(v2, hi_v), mid(p1, p2)), "VI": (mid(v2, hi_v), mid(lo_p, p1))}


def diagram_summary(ds, log_base: float = 10.0) -> dict:
    """Boundaries, label agreement and fits of a (τ_ve, τ_pe) sweep Dataset."""
    b = simplified_boundaries(ds, log_base=log_base)
    env = simplified_boundaries(ds, log_base=log_base, aggregate="envelope")
    lab = ds["label"].transpose("tau_ve", "tau_pe").values
    tv, tp = np.asarray(ds["tau_ve"], float), np.asarray(ds["tau_pe"], float)
    agree = total = 0
    confusion: dict[str, dict[str, int]] = {}
    for i, v in enumerate(tv):
        for k, p in enumerate(tp):
            if lab[i, k] in REGIMES:
                bl = boundary_label(v, p, b)
                total += 1
                agree += bl == lab[i, k]
                confusion.setdefault(bl, {}).setdefault(str(lab[i, k]), 0)
                confusion[bl][str(lab[i, k])] += 1
    fits = {}

    def slice_fit(name, dim, **sel):
        try:
            line = ds["apparent_modulus"].sel(**sel, method="nearest")
            fits[name] = dict(fit_exponential(np.asarray(ds[dim], float), line.values),
                              at={k: float(line[k].values) for k in sel})
        except (ValueError, RuntimeError) as exc:
            fits[name] = dict(error=str(exc))

    slice_fit("II (E_A vs tau_ve)", "tau_ve", tau_pe=float(tp.max()))
    slice_fit("VII (E_A vs tau_ve)", "tau_ve", tau_pe=float(tp.min()))
    slice_fit("IV (E_A vs tau_pe)", "tau_pe", tau_ve=200.0)
    slice_fit("V (E_A vs tau_ve, tau_pe=1e-2)", "tau_ve", tau_pe=1e-2)
    slice_fit("V (E_A vs tau_ve, tau_pe=500)", "tau_ve", tau_pe=500.0)
    try:
        fits["global"] = fit_global(ds)
    except (ValueError, RuntimeError) as exc:
        fits["global"] = dict(error=str(exc))
    return dict(boundaries=b, boundaries_envelope=env, label_agreement=agree / total if total else math.nan,
                labelled_points=total, confusion_boundary_vs_signature=confusion, fits=fits)


def plot_sweep(directory: str | Path, out: str | Path | None = None, darcy: str | Path | None = None,
               log_base: float = 10.0) -> list[Path]:
    """Figures of the sweep in ``directory``; ``darcy``: a Darcy sweep whose boundaries are overlaid."""
    from .plotting import subplots
    from matplotlib.colors import ListedColormap

    ds = load_sweep(directory)
    out = Path(out) if out else Path(directory) / "figures"
    out.mkdir(parents=True, exist_ok=True)
    dims = set(ds["apparent_modulus"].dims)
    files: list[Path] = []
    if dims != {"tau_ve", "tau_pe"}:
        # any other sweep: E_A against each axis
        fig, ax = subplots(figsize=(5, 3.5))
        E = ds["apparent_modulus"]
        first = list(E.dims)[0]
        if E.ndim == 1:
            ax.plot(ds[first], E, "o-")
        else:
            other = [d for d in E.dims if d != first]
            for key, line in E.stack(z=other).groupby("z"):
                ax.plot(ds[first], line.values.ravel(), "o-", label=f"{other}={key}")
            ax.legend(fontsize=7)
        if np.issubdtype(np.asarray(ds[first]).dtype, np.number) and np.all(np.asarray(ds[first]) > 0):
            ax.set_xscale("log")
        ax.set_xlabel(first)
        ax.set_ylabel("E_A")
        _finish(fig, files, out / "apparent_modulus.png")
        return files

    summ = diagram_summary(ds, log_base=log_base)
    b = summ["boundaries"]
    E = ds["apparent_modulus"].transpose("tau_pe", "tau_ve")
    tv, tp = np.asarray(ds["tau_ve"], float), np.asarray(ds["tau_pe"], float)
    TV, TP = np.meshgrid(tv, tp)

    # Fig. 4a: E_A map, boundaries, regime labels, baseline points
    fig, ax = subplots(figsize=(6.4, 5))
    cs = ax.contourf(TV, TP, E.values, levels=30, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="E_A (Eq. 45)")
    _boundary_lines(ax, b, "white", "--", "boundaries (this sweep)")
    if darcy is not None:
        bd = simplified_boundaries(load_sweep(darcy), log_base=log_base)
        _boundary_lines(ax, bd, "deepskyblue", ":", "Darcy boundaries")
        summ["darcy_boundaries"] = bd
    for reg, (x, y) in _region_centres(b, tv, tp).items():
        ax.text(x, y, reg, color="white", ha="center", va="center", fontsize=13, weight="bold")
    for reg, (x, y) in BASELINE_POINTS.items():
        if tv.min() <= x <= tv.max() and tp.min() <= y <= tp.max():
            ax.plot(x, y, "o", mfc="none", mec="white", ms=8)
    _tau_plane(ax, "Apparent Young's modulus (Fig. 4a)")
    ax.legend(loc="lower right", fontsize=7)
    _finish(fig, files, out / "fig4a_apparent_modulus.png")

    # Fig. 6: log gradients with the 1e-3 contours and the straight lines
    g = log_gradients(ds, log_base=log_base)
    fig, axes = subplots(1, 2, figsize=(11, 4.5))
    for ax, name in zip(axes, ("gE_ve", "gE_pe")):
        G = np.abs(g[name].transpose("tau_pe", "tau_ve").values)
        cs = ax.contourf(TV, TP, np.log10(np.maximum(G, 1e-8)), levels=30, cmap="magma")
        fig.colorbar(cs, ax=ax, label=f"log10 |{name}|")
        ax.contour(TV, TP, G, levels=[GRADIENT_THRESHOLD], colors="red", linewidths=2)
        _boundary_lines(ax, b)
        _tau_plane(ax, f"{name} = dE_A/dlog{log_base:g} τ (Eq. 46); red: 1e-3")
    _finish(fig, files, out / "fig6_log_gradients.png")

    # labels from the force curves against the straight-line regions
    lab = ds["label"].transpose("tau_pe", "tau_ve").values
    codes = np.vectorize(lambda s: REGIMES.index(s) if s in REGIMES else -1)(lab).astype(float)
    codes[codes < 0] = np.nan
    fig, ax = subplots(figsize=(6.4, 5))
    cmap = ListedColormap([REGIME_COLOURS[r] for r in REGIMES])
    ax.pcolormesh(TV, TP, codes, cmap=cmap, vmin=-0.5, vmax=6.5, shading="nearest")
    _boundary_lines(ax, b, "black", "--")
    for r in REGIMES:
        ax.plot([], [], "s", color=REGIME_COLOURS[r], label=r)
    ax.legend(ncol=7, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13))
    _tau_plane(ax, f"force-curve labels; agreement with boundaries {summ['label_agreement']:.0%}")
    _finish(fig, files, out / "regime_labels.png")

    # Fig. 9: Appendix 3 fits
    fig, axes = subplots(1, 4, figsize=(16, 3.8))
    panels = [("II (E_A vs tau_ve)", "VII (E_A vs tau_ve)"), ("IV (E_A vs tau_pe)",),
              ("V (E_A vs tau_ve, tau_pe=1e-2)", "V (E_A vs tau_ve, tau_pe=500)")]
    for ax, names in zip(axes[:3], panels):
        for name in names:
            f = summ["fits"].get(name, {})
            if "E0" not in f:
                continue
            dim = "tau_pe" if "vs tau_pe" in name else "tau_ve"
            xs = np.asarray(ds[dim], float)
            line = ds["apparent_modulus"].sel(**f["at"], method="nearest")
            fine = np.geomspace(xs.min(), xs.max(), 200)
            h = ax.plot(xs, line.values, "o", ms=4, label=f"{name.split(' ')[0]} at {f['at']}")
            ax.plot(fine, f["E0"] + f["E1"] * relaxation_factor(fine, f["T"]), "-", color=h[0].get_color(),
                    label=f"fit T={f['T']:.3g}, r²={f['r2']:.4f}")
            ax.set(xscale="log", xlabel=dim, ylabel="E_A")
        ax.legend(fontsize=6)
    gf = summ["fits"].get("global", {})
    if "E_c" in gf:
        p = (gf["E_c"], gf["E_i"], math.log10(gf["T_ve"]), math.log10(gf["T_pe"]))
        cs = axes[3].contourf(TV, TP, global_model(TV, TP, p), levels=30, cmap="viridis")
        fig.colorbar(cs, ax=axes[3])
        _tau_plane(axes[3], f"global fit, r²={gf['r2']:.3f}")
    _finish(fig, files, out / "fig9_exponential_fits.png")

    files.append(out / "diagram.json")
    files[-1].write_text(json.dumps(summ, indent=2, default=float))
    return files
