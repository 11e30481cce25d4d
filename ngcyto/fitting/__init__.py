"""Fit the poroviscoelastic model to a measured force-relaxation curve (the inverse of :func:`simulate`).

Model of the data: F(t) = S · F*(t*; θ) + b, with F* the model's bead force (Eqs. 42–43) for the
ramp-and-hold of the recording in nondimensional time t* = (t − t_start) V / a, θ the free
nonlinear parameters (τ_ve, τ_pe, τ_vis in log10, α), S the force scale (S = π a² c g, see
:mod:`ngcyto.recording`) and b an unknown force offset.  S and b enter linearly and are eliminated
in closed form for every θ (variable projection), so the searches below run over θ only.

Stages
------
1. **Global** — on a surrogate (:mod:`ngcyto.surrogate`): every θ on a grid 4× finer than the
   surrogate's; the best point of each regime region within 25 σ² of the best is polished on the
   surrogate and simulated directly, and the best direct fit starts the local stage.
   If a profile (stage 3) later meets a better point, the local stage restarts there.
2. **Local** — ``scipy.optimize.least_squares`` (trust-region reflective, finite differences of
   0.01 decade) with direct simulations, from the global optimum; removes the interpolation error.
3. **Uncertainty** — profile likelihood: for each free parameter, the best RSS with that parameter
   held on a grid and the others re-optimized; the 95 % interval is where
   (RSS − RSS_min) / σ̂² ≤ χ²₁(0.95), σ̂² = RSS_min / (n − p).  Profiles are computed on the
   surrogate *corrected* by the direct simulation at the optimum (m_s(θ) + [m_d(θ̂) − m_s(θ̂)]),
   which is exact at θ̂ and carries the surrogate's shape elsewhere.  An interval that reaches the end
   of the explored range is reported as a one-sided bound, or as "not identifiable" if both ends are
   reached (e.g. τ_ve deep in the elastic regime, where the curve does not depend on it).
   Without a surrogate: Wald intervals from the local Jacobian (flagged in the report).
4. **Regime** — the label I–VII of the fitted (τ_ve, τ_pe) from the surrogate's straight-line
   boundaries (Eq. 46 / Fig. 6), and its probability: the profile likelihood
   exp(−ΔRSS / 2σ̂²) integrated over each region with a flat prior in log τ.
5. **Lumped models** — standard linear solid, Jeffreys and power law (:mod:`ngcyto.lumped`) fitted
   to the same curve, compared by AIC/BIC with the poroviscoelastic fit.

Relaxation models: ``free`` may add a power law's ``power_law_exponent`` or a second Maxwell branch's
``tau_ve_2``, ``theta_ve_2``; :func:`compare_relaxation` fits each model and says which the data support
(:mod:`ngcyto.fitting.relaxation_models`).

Creep recordings (the bead's displacement under a held force): :func:`fit_creep` (:mod:`ngcyto.fitting.creep`).

AFM indentation held at depth: ``fit(..., experiment="indentation")`` fits the model to it with the same stages,
intervals and checks (:mod:`ngcyto.fitting.indentation`; recordings: :mod:`ngcyto.indentation_recording`), and reports
beside it the labs' reading — the poroelastic master curve of the indenter, G, ν and D:
:func:`fit_master_curve` (:mod:`ngcyto.fitting.master_curve`).
"""
from .api import fit
from .creep import CreepFitResult, fit_creep
from .master_curve import MasterCurveFit, fit_master_curve
from .objective import DEFAULT_BOUNDS, FREE_CHOICES, FitError
from .relaxation_models import RELAXATION_MODELS, RelaxationComparison, compare_relaxation
from .result import FitResult

__all__ = ["fit", "fit_creep", "CreepFitResult", "fit_master_curve", "MasterCurveFit", "FitResult", "FitError", "FREE_CHOICES", "DEFAULT_BOUNDS", "compare_relaxation",
           "RelaxationComparison", "RELAXATION_MODELS"]
