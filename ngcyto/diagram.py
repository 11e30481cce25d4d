"""Regime-diagram figures of a sweep directory (Figs. 4a, 6, 7a and 9): ``ngcyto plot DIR``.

:func:`plot_sweep` writes PNGs and ``diagram.json`` (the straight-line boundaries, the
agreement between the boundary labels and the force-curve labels of :mod:`ngcyto.analysis`,
and the Appendix 3 fit coefficients).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .analysis import (BASELINE_POINTS, GRADIENT_THRESHOLD, REGIMES, boundary_label, fit_exponential, fit_global,
                       global_model, log_gradients, relaxation_factor, simplified_boundaries)
from .jsonio import dumps
from .sweeps import load_sweep

REGIME_COLOURS = dict(zip(REGIMES, ("#7f7f7f", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2")))


def _finish(fig, files: list, path: Path) -> None:
    """Lay out, save (130 dpi) and close a figure; remember its path (its directory made with the first figure, so
    that a sweep refused before any figure leaves no empty directory)."""
    path.parent.mkdir(parents=True, exist_ok=True)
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
    """A point inside each of the straight-line regions the sweep covers (geometric centre in log space)."""
    lo_v, hi_v = math.log10(tv.min()), math.log10(tv.max())
    lo_p, hi_p = math.log10(tp.min()), math.log10(tp.max())
    v1 = math.log10(b["ve_low"]) if np.isfinite(b["ve_low"]) else lo_v
    v2 = math.log10(b["ve_high"]) if np.isfinite(b["ve_high"]) else hi_v
    p1 = math.log10(b["pe_low"]) if np.isfinite(b["pe_low"]) else lo_p
    p2 = math.log10(b["pe_high"]) if np.isfinite(b["pe_high"]) else hi_p
    v1, v2, p1, p2 = (min(max(x, lo), hi) for x, lo, hi in ((v1, lo_v, hi_v), (v2, lo_v, hi_v), (p1, lo_p, hi_p),
                                                             (p2, lo_p, hi_p)))
    spans = {"I": ((lo_v, v1), (lo_p, hi_p)), "II": ((v1, v2), (p2, hi_p)), "V": ((v1, v2), (p1, p2)),
             "VII": ((v1, v2), (lo_p, p1)), "III": ((v2, hi_v), (p2, hi_p)), "IV": ((v2, hi_v), (p1, p2)),
             "VI": ((v2, hi_v), (lo_p, p1))}
    # a region the sweep does not reach (zero width inside the plotted range) gets no point: its label would
    # sit on the axes' edge, half cut off
    return {r: (10 ** (0.5 * sum(x)), 10 ** (0.5 * sum(y))) for r, (x, y) in spans.items()
            if x[1] - x[0] > 1e-9 and y[1] - y[0] > 1e-9}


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
               log_base: float = 10.0, overlay_label: str = "Darcy boundaries") -> list[Path]:
    """Figures of the sweep in ``directory``; ``darcy``: another sweep (Darcy, for a Brinkman sweep; the other
    geometry's) whose boundaries are overlaid, labelled ``overlay_label``."""
    from .plotting import subplots

    ds = load_sweep(directory)
    out = Path(out) if out else Path(directory) / "figures"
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

    few = {d: ds.sizes[d] for d in ("tau_ve", "tau_pe") if ds.sizes[d] < 3}
    if few:  # the boundaries are second-order log gradients (Eq. 46): three values per axis at least
        raise ValueError(f"{directory}: the regime-diagram figures need at least 3 values on each of tau_ve and "
                         f"tau_pe; this sweep has " + ", ".join(f"{n} on {d}" for d, n in few.items()))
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
        _boundary_lines(ax, bd, "deepskyblue", ":", overlay_label)
        summ["darcy_boundaries"] = bd
    for reg, (x, y) in _region_centres(b, tv, tp).items():
        ax.text(x, y, reg, color="white", ha="center", va="center", fontsize=13, weight="bold", clip_on=True)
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
    _finish(plot_regime_labels(ds, b, summ["label_agreement"]), files, out / "regime_labels.png")

    # Fig. 9: Appendix 3 fits
    _finish(plot_fits(ds, summ), files, out / "fig9_exponential_fits.png")

    files.append(out / "diagram.json")
    files[-1].write_text(dumps(summ, indent=2))
    return files


def log_cell_edges(values) -> np.ndarray:
    """Edges of the cells around grid ``values`` on a log axis: geometric midpoints between neighbours, the
    end cells as wide (in log) as their inner halves; a single value gets a decade around it."""
    v = np.log10(np.asarray(values, float))
    if v.size == 1:
        return 10 ** np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return 10 ** np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def plot_regime_labels(ds, boundaries: dict, agreement: float):
    """The force-curve label of each sweep point as a cell on the log (τ_ve, τ_pe) plane, cell edges at the
    geometric midpoints (:func:`log_cell_edges`), with the straight-line boundaries; returns the figure."""
    from matplotlib.colors import ListedColormap

    from .plotting import subplots

    lab = ds["label"].transpose("tau_pe", "tau_ve").values
    codes = np.vectorize(lambda s: REGIMES.index(s) if s in REGIMES else -1)(lab).astype(float)
    codes[codes < 0] = np.nan
    fig, ax = subplots(figsize=(6.4, 5.4))
    cmap = ListedColormap([REGIME_COLOURS[r] for r in REGIMES])
    ax.pcolormesh(log_cell_edges(ds["tau_ve"]), log_cell_edges(ds["tau_pe"]), codes, cmap=cmap, vmin=-0.5,
                  vmax=6.5, shading="flat")
    _boundary_lines(ax, boundaries, "black", "--")
    for r in REGIMES:
        ax.plot([], [], "s", color=REGIME_COLOURS[r], label=r)
    ax.legend(ncol=7, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13))
    _tau_plane(ax, f"force-curve labels; agreement with boundaries {agreement:.0%}")
    return fig


def plot_fits(ds, summ: dict):
    """Fig. 9: the Appendix 3 exponential fits of E_A along the lines where the sweep has them, and the
    global fit; a panel whose fit the sweep does not allow says so instead of staying empty."""
    from .plotting import subplots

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
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6)
        else:
            _no_fit(ax, " / ".join(n.split(" (")[0] for n in names))
    gf = summ["fits"].get("global", {})
    if "E_c" in gf:
        tv, tp = np.asarray(ds["tau_ve"], float), np.asarray(ds["tau_pe"], float)
        TV, TP = np.meshgrid(tv, tp)
        p = (gf["E_c"], gf["E_i"], math.log10(gf["T_ve"]), math.log10(gf["T_pe"]))
        cs = axes[3].contourf(TV, TP, global_model(TV, TP, p), levels=30, cmap="viridis")
        fig.colorbar(cs, ax=axes[3])
        _tau_plane(axes[3], f"global fit, r²={gf['r2']:.3f}")
    else:
        _no_fit(axes[3], "global")
    return fig


def _no_fit(ax, what: str) -> None:
    ax.text(0.5, 0.5, f"no {what} fit:\nthe sweep does not reach\nthat regime's line", ha="center", va="center",
            transform=ax.transAxes, fontsize=9, color="0.4")
    ax.set(xticks=[], yticks=[])
