"""Figures (Fig. 5g style force plots)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def plot_forces(result, path: str | Path | None = None, title: str | None = None):
    """F, F_sk, F_pore against time and against bead displacement (paper Fig. 5g)."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for key, label, style in (("force", "F", "k-"), ("force_skeleton", "F_sk", "b--"), ("force_pore", "F_pore", "r-."),
                              ("force_reaction", "reaction (mixture)", "g:")):
        y = getattr(result, key)
        ax1.plot(result.time, y, style, label=label)
        n = result.loading_end + 1
        ax2.plot(result.bead_displacement[:n], y[:n], style, label=label)
    ax1.axvline(result.time[result.loading_end], color="0.7", lw=0.8)
    ax1.set_xlabel("t* (a/V)")
    ax1.set_ylabel("force per unit bead surface (c)")
    ax2.set_xlabel("bead displacement Δx* (a)")
    ax2.set_title(f"loading: E_A = {result.apparent_modulus:.4g}")
    ax1.legend()
    s = result.scene
    fig.suptitle(title or f"τ_ve = {s.tau_ve:g}, τ_pe = {s.tau_pe:g}, {s.discretization}, {s.viscoelastic_arrangement}")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
