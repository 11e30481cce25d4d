"""How many Prony terms per decade a power-law relaxation needs (issue 36 item 3; docs/model.md "Relaxation spectra").

For φ(t) = (1 + t/τ_ve)^(−β) over a run of duration T, ngcyto.relaxation.power_law_prony fits non-negative weights
to log-spaced times from 1e-2·min(τ_ve, T) to 1e3·T.  This prints the largest relative error of the series over
{0} ∪ [1e-5·min(τ_ve, T), T] (2000 log-spaced times) at 1-4 terms per decade, with the number of non-zero terms,
for β from 0.05 to 0.95 and runs from 1e-1 to 1e4 crossover times; and what the default (the fewest terms per
decade meeting 1 %) chooses.  With --figure, docs/figures/prony_series.png: φ, its series and the error.

Run: python studies/prony_series.py [--figure]
"""
import sys
from pathlib import Path

import numpy as np

from ngcyto.relaxation import PRONY_TOLERANCE, power_law, power_law_prony

BETAS = (0.05, 0.1, 0.3, 0.5, 0.7, 0.9, 0.95)
RUNS = ((10.0, 1.0), (1.0, 2.0), (1e-3, 2.0), (1e-3, 10.0))  # (τ_ve, T): T/τ_ve = 0.1, 2, 2000, 1e4


def main() -> None:
    worst = {m: 0.0 for m in (1, 2, 3, 4)}
    print(f"{'beta':>5} {'T/tau':>7} | " + " | ".join(f"{m}/decade: error (terms)" for m in (1, 2, 3, 4))
          + " | default")
    for beta in BETAS:
        for tau, T in RUNS:
            cells = []
            for m in (1, 2, 3, 4):
                s = power_law_prony(beta, tau, T, m)
                worst[m] = max(worst[m], s.max_relative_error)
                cells.append(f"{s.max_relative_error:9.2e} ({len(s.weights):2d})      ")
            d = power_law_prony(beta, tau, T)
            print(f"{beta:5.2f} {T / tau:7.3g} | " + " | ".join(cells)
                  + f" | {d.terms_per_decade}/decade, {len(d.weights)} terms, {d.max_relative_error:.2e}")
    print("largest error over the table: " + ", ".join(f"{m}/decade {e:.2e}" for m, e in worst.items())
          + f" (tolerance {PRONY_TOLERANCE:.0%})")
    if "--figure" in sys.argv:
        from ngcyto.plotting import subplots

        fig, (ax, ax2) = subplots(1, 2, figsize=(9, 3.4))
        t = np.geomspace(1e-5, 2.0, 400)
        for beta in (0.1, 0.3, 0.5):
            s = power_law_prony(beta, 1e-3, 2.0)
            ax.loglog(t / 1e-3, power_law(t, beta, 1e-3), label=f"beta {beta}")
            ax.loglog(t / 1e-3, s(t), "k:", lw=1)
            ax2.semilogx(t / 1e-3, 100 * (s(t) / power_law(t, beta, 1e-3) - 1),
                         label=f"beta {beta}: {len(s.weights)} terms, {s.terms_per_decade}/decade")
        ax.set(xlabel="t / tau_ve", ylabel="phi(t)", title="(1 + t/tau_ve)^-beta and its Prony series (dotted)")
        ax2.set(xlabel="t / tau_ve", ylabel="series error [%]", title="relative error over a run of 2000 tau_ve")
        ax.legend(fontsize=7)
        ax2.legend(fontsize=7)
        out = Path(__file__).parent.parent / "docs" / "figures" / "prony_series.png"
        out.parent.mkdir(exist_ok=True)
        fig.tight_layout()
        fig.savefig(out, dpi=120)
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
