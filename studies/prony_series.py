# %% [markdown]
# # How many Prony terms per decade a power-law relaxation needs (issue 36; docs/model.md "Relaxation spectra")
#
# **Question.** `relaxation = "power-law"` carries φ(t) = (1 + t/τ_ve)^(−β) as a Prony series of Maxwell branches.
# How many terms per decade keep its largest relative error over the run within 1 %?
#
# **Method.** For a run of duration T, `ngcyto.relaxation.power_law_prony` fits non-negative weights to log-spaced
# times from 1e-2·min(τ_ve, T) to 1e3·T.  The error is measured over {0} ∪ [1e-5·min(τ_ve, T), T] (2000 log-spaced
# times) at 1–4 terms per decade, for β from 0.05 to 0.95 and runs from 0.1 to 1e4 crossover times; the default
# uses the fewest terms per decade that meet 1 %.
#
# Run: `python studies/prony_series.py [--quick]` (quick: fewer β).  Writes `studies/out/prony-series/`:
# `prony_series.png` (φ, its series and the error), `prony_series.csv` (quick mode: `studies/out/quick-prony-series/`).
# %%
import sys

import numpy as np

from ngcyto.plotting import subplots  # figures without pyplot: the backend is left alone
from ngcyto.relaxation import PRONY_TOLERANCE, power_law, power_law_prony
from _headline import output_folder, write_headline

# %% tags=["parameters"]
# parameters (papermill: -p quick True -p out DIR); as a script: --quick
quick = "--quick" in sys.argv  # fewer exponents (what the tests run)
out = None  # output folder (None: studies/out)

# %%
QUICK = bool(quick)
OUT = output_folder(out) / ("quick-prony-series" if QUICK else "prony-series")
OUT.mkdir(parents=True, exist_ok=True)
BETAS = (0.1, 0.5, 0.95) if QUICK else (0.05, 0.1, 0.3, 0.5, 0.7, 0.9, 0.95)
RUNS = ((10.0, 1.0), (1.0, 2.0), (1e-3, 2.0), (1e-3, 10.0))  # (τ_ve, T): T/τ_ve = 0.1, 2, 2000, 1e4

# %% [markdown]
# ## The error table
# %%
worst = {m: 0.0 for m in (1, 2, 3, 4)}
defaults = []
lines = ["beta,T_over_tau," + ",".join(f"error_{m}_per_decade,terms_{m}" for m in (1, 2, 3, 4))
         + ",default_per_decade,default_terms,default_error"]
print(f"{'beta':>5} {'T/tau':>7} | " + " | ".join(f"{m}/decade: error (terms)" for m in (1, 2, 3, 4)) + " | default")
for beta in BETAS:
    for tau, T in RUNS:
        cells, row = [], [f"{beta}", f"{T / tau:g}"]
        for m in (1, 2, 3, 4):
            s = power_law_prony(beta, tau, T, m)
            worst[m] = max(worst[m], s.max_relative_error)
            cells.append(f"{s.max_relative_error:9.2e} ({len(s.weights):2d})      ")
            row += [f"{s.max_relative_error:.3e}", f"{len(s.weights)}"]
        d = power_law_prony(beta, tau, T)
        defaults.append(dict(beta=beta, T_over_tau=T / tau, per_decade=d.terms_per_decade, terms=len(d.weights),
                             error=d.max_relative_error, weight_sum=float(sum(d.weights))))
        row += [f"{d.terms_per_decade}", f"{len(d.weights)}", f"{d.max_relative_error:.3e}"]
        lines.append(",".join(row))
        print(f"{beta:5.2f} {T / tau:7.3g} | " + " | ".join(cells)
              + f" | {d.terms_per_decade}/decade, {len(d.weights)} terms, {d.max_relative_error:.2e}")
(OUT / "prony_series.csv").write_text("\n".join(lines) + "\n")
print("largest error over the table: " + ", ".join(f"{m}/decade {e:.2e}" for m, e in worst.items())
      + f" (tolerance {PRONY_TOLERANCE:.0%})")

# %% [markdown]
# ## φ, its series and the error
# %%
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
fig.tight_layout()
fig.savefig(OUT / "prony_series.png", dpi=120)

# %% [markdown]
# ## Headline
# %%
write_headline("prony_series", QUICK, worst_error={str(m): e for m, e in worst.items()}, defaults=defaults,
               tolerance=PRONY_TOLERANCE)
