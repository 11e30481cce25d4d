"""Newton's method on an NGSolve form: the shape of ``ngsolve.solvers.Newton`` (a form, a state, free DOFs)
with ngcyto's chord steps, tangent predictor, counters and named errors.

* :class:`Residual` evaluates r(x) of a form at its GridFunction with the Dirichlet rows masked, after an
  optional hook (the pressure-level shift), and keeps the unmasked copy (reactions are read from it).
* :class:`Jacobian` linearizes and factorizes (:func:`factorize`: PARDISO with :data:`PARDISO_FLAGS`), and
  remembers whether its factorization still belongs to the current step (a chord step reuses it).
* :func:`newton` iterates; :func:`tangent_predictor` starts a step from the linearized response.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import ngsolve as ngs

# a chord step (reused Jacobian) is kept only if it divides the residual norm by at least this: a full
# Newton iteration costs about 8 chord steps here (a linearization ≈ a factorization; studies/bench_newton.py),
# and Newton's quadratic convergence gains more than one digit per iteration near the solution
CHORD_CONTRACTION = 10.0


def fresh_stats() -> dict:
    """The counters and timers of a run (copied into ``Result.stats``).

    ``newton_iterations`` counts linearized iterations, ``chord_iterations`` those with a reused factorization
    (``chord_rejections`` of them undone); ``linearizations`` every ``AssembleLinearization`` (the Newton
    iterations' and the predictors' that did not reuse the last step's), ``residual_evaluations`` every residual;
    ``assembly_time`` includes ``linearization_time`` (``AssembleLinearization``) and the residual evaluations;
    ``solve_time`` is factorization + solve, ``factorization_time`` its first part; ``predictor_solves`` counts
    tangent predictors; ``round_off_stops`` the solves accepted at the round-off floor (:func:`at_round_off_floor`).
    """
    return dict(newton_iterations=0, chord_iterations=0, chord_rejections=0, predictor_solves=0, linearizations=0,
                residual_evaluations=0, round_off_stops=0,
                line_search_cuts=0, step_halvings=0, assembly_time=0.0, linearization_time=0.0, solve_time=0.0,
                factorization_time=0.0)


class ConvergenceError(RuntimeError):
    """Newton failed even after the allowed step halvings.

    Attributes: ``time`` (start of the failed step), ``dt`` (smallest step tried),
    ``residuals`` (residual history of the last attempt), ``state_file`` (the last
    converged state, saved as ``.npz``) .
    """

    def __init__(self, time: float, dt: float, residuals: list[float], state_file: str | None = None,
                 hint: str | None = None):
        self.time, self.dt, self.residuals, self.state_file = time, dt, list(residuals), state_file
        self.hint = hint
        hist = ", ".join(f"{r:.3e}" for r in residuals)
        msg = f"Newton did not converge at t={time:.6g} with dt={dt:.3e}; residual history [{hist}]"
        if state_file:
            msg += f"; last converged state saved to {state_file}"
        msg += ". " + (hint or "Try a smaller dt, a finer h_bead, or backward-euler.")
        super().__init__(msg)

    def __reduce__(self):  # a worker process's failure reaches the parent whole (the default pickles args only)
        return ConvergenceError, (self.time, self.dt, self.residuals, self.state_file, self.hint)


def save_failed_state(directory: str | None, t: float, state: np.ndarray, scene_toml: str, **arrays) -> str:
    """Write the last converged state of a failed run (``state``, the scene, history ``arrays``) as
    ``ngcyto-failed-state-t<t>.npz`` in ``directory`` (default: the temporary directory); returns the path."""
    import os
    import tempfile

    directory = directory or tempfile.gettempdir()
    os.makedirs(directory, exist_ok=True)
    path = os.path.join(directory, f"ngcyto-failed-state-t{t:.6g}.npz")
    np.savez(path, state=state, time=t, scene_toml=scene_toml, **arrays)
    return path


#: a residual within this factor of the tolerance that has stopped decreasing is at the round-off floor
ROUND_OFF_FACTOR = 100.0
ROUND_OFF_WINDOW = 4


def at_round_off_floor(hist: list[float], tol: float) -> bool:
    """True when the last ``ROUND_OFF_WINDOW`` residuals all lie within ``ROUND_OFF_FACTOR`` × ``tol`` and the
    newest is no smaller than half the oldest of them: Newton has converged to round-off, which on a large
    problem can sit just above an absolute tolerance written for a small one (measured: 1.3–1.9e-12 against
    atol 1e-12 on the axisymmetric bead at L = 100, whose 2πr weights make the residual entries ~πL larger)."""
    last = hist[-ROUND_OFF_WINDOW:]
    return len(last) == ROUND_OFF_WINDOW and max(last) <= ROUND_OFF_FACTOR * tol and last[-1] > 0.5 * last[0]


#: once a solve of a run has stopped at the round-off floor, later solves of that run accept a residual below this
#: factor × the largest residual of that floor's window (the floor is a property of the discrete problem: waiting
#: ``ROUND_OFF_WINDOW`` iterations at every step to see it again cost the axisymmetric bead 3 linearizations a step)
FLOOR_MARGIN = 2.0


@dataclass(frozen=True)
class NewtonControls:
    """Tolerances and limits of one Newton solve (the scene's ``newton_*`` fields)."""

    rtol: float
    atol: float
    max_iterations: int
    reuse_jacobian: bool = True
    #: a full Newton step is accepted while the residual grows less than this factor (Newton on saddle-point
    #: problems is not monotone; a contact's active set switching is less so: :data:`CONTACT_GROWTH`)
    max_growth: float = 2.0
    #: how many growing full steps one solve may take (None: any number); a contact's active set can cycle
    #: (2.7e-4 → 2.2e-4 → 1.2e-3 → 2.7e-4 … measured on a sphere in regime I), so past this the step must decrease
    growing_steps: int | None = None


#: the growth a full step may have in a problem with a penalty contact: as the contact edge crosses quadrature
#: points the residual is only piecewise smooth, and plain Newton's path goes through a larger residual (measured on
#: a sphere indentation: 3.1e-5 → 1.2e-4 → 3e-10 → 1.6e-12, where halving the middle step never decreased it)
CONTACT_GROWTH = 100.0
#: the growing full steps a solve with a contact may take (NewtonControls.growing_steps)
CONTACT_GROWING_STEPS = 2
#: a contact's predictor extrapolates the last step's increment by Δt/Δt_last, at most this (a step that grows
#: more is a new phase — the hold after the approach — where the last increment says little)
CONTACT_EXTRAPOLATION = 2.0


#: NGSolve's PARDISO interface sets MKL's iparm[7] (iterative refinement steps) to 16; MKL's own default, 0, refines
#: (two steps) only where the factorization perturbed a pivot.  The Newton matrices here have no perturbed pivot
#: (iparm[13] = 0), yet every solve ran 2–5 refinement steps that moved the relative residual from 1e-13 to 3e-14:
#: a solve cost 4–7× the triangular solves it needs (the five-field Brinkman system: 15 against 2.1 ms; docs/
#: performance.md "Cost of a Newton iteration").  Newton's tolerance is 1e-9 at the tightest, so the refinement buys
#: nothing; the flags go in through NGSolve's ``inverse_flags`` (MKL PARDISO iparm reference:
#: https://www.intel.com/content/www/us/en/docs/onemkl/developer-reference-c/2025-1/pardiso-iparm-parameter.html)
PARDISO_FLAGS = {"refinement": 0}


def factorize(mat, freedofs, linear_solver: str):
    """``mat.Inverse(freedofs, inverse=linear_solver)``, with :data:`PARDISO_FLAGS` for PARDISO."""
    if linear_solver == "pardiso":
        from pyngcore import Flags  # NGSolve's flags type (netgen's core module)

        mat.inverse_flags = Flags(PARDISO_FLAGS)
    return mat.Inverse(freedofs, inverse=linear_solver)


class Residual:
    """r(x) of the form ``a`` at ``gf``: the norm over the free rows, the unmasked vector kept as ``reaction``.

    ``before(x)`` runs first (the pressure-level shift); ``refresh(x, hessian)`` brings point-held material data to
    the state x before every evaluation (:class:`ngcyto.network_points.PointwiseNetwork`: its model is exact only
    there), the linearization's with ``hessian=True``."""

    def __init__(self, a: ngs.BilinearForm, gf: ngs.GridFunction, free: np.ndarray, stats: dict,
                 before: Callable[[np.ndarray], None] | None = None,
                 refresh: Callable[[np.ndarray, bool], None] | None = None):
        self.a, self.gf, self.free, self.stats, self.before, self.refresh = a, gf, free, stats, before, refresh
        self.vec = gf.vec.CreateVector()
        self.reaction = np.zeros(len(free))
        # a held force (ngcyto.force_control.ForceControl): its equation joins the residual norm and Newton's
        # correction is the bordered system's
        self.border = None
        # the round-off floor met so far in this run (0 until a solve stops there; :data:`FLOOR_MARGIN`)
        self.floor = 0.0

    def __call__(self) -> float:
        if self.before is not None:
            self.before(self.gf.vec.FV().NumPy())
        t0 = time.perf_counter()
        self.apply(self.vec)
        self.stats["assembly_time"] += time.perf_counter() - t0
        r = self.vec.FV().NumPy()
        self.reaction = r.copy()
        r[~self.free] = 0.0
        if self.border is not None:
            return float(math.hypot(np.linalg.norm(r), self.border.mismatch(self.reaction)))
        return float(np.linalg.norm(r))

    def apply(self, vec) -> None:
        """The unmasked residual of the current state into ``vec`` (no ``before`` hook, no timing; counted)."""
        if self.refresh is not None:
            self.refresh(self.gf.vec.FV().NumPy(), False)
        self.a.Apply(self.gf.vec, vec)
        self.stats["residual_evaluations"] += 1


class Jacobian:
    """The linearization of ``a`` and its factorization with ``linear_solver`` on ``freedofs``.

    ``valid`` says whether the factorization belongs to the current step (same Δt, near its state): only
    then may a chord step reuse it.  While ``a.mat`` is the same object (same sparsity pattern: every
    iteration and step of a run) the solver is refactored in place with ``Update()``, which keeps its
    symbolic analysis.
    """

    def __init__(self, a: ngs.BilinearForm, freedofs: ngs.BitArray, linear_solver: str, stats: dict,
                 refresh: Callable[[np.ndarray, bool], None] | None = None):
        self.a, self.freedofs, self.linear_solver, self.stats, self.refresh = a, freedofs, linear_solver, stats, refresh
        self.valid = False
        self.dt: float | None = None  # the Δt of the step the factorization was made in (set by the problem)
        self._inv = self._inv_mat = None
        self.generation = 0  # counts factorizations: what is derived from one (a held force's border) keys on it

    def assemble(self, gf: ngs.GridFunction) -> None:
        """``AssembleLinearization`` at ``gf`` (after ``refresh(x, hessian=True)``), timed."""
        t0 = time.perf_counter()
        if self.refresh is not None:
            self.refresh(gf.vec.FV().NumPy(), True)
        self.a.AssembleLinearization(gf.vec)
        dt = time.perf_counter() - t0
        self.stats["assembly_time"] += dt
        self.stats["linearization_time"] += dt
        self.stats["linearizations"] += 1

    def factor(self):
        t0 = time.perf_counter()
        mat = self.a.mat
        if self._inv_mat is mat:
            self._inv.Update()
        else:
            self._inv = factorize(mat, self.freedofs, self.linear_solver)
            self._inv_mat = mat
        self.generation += 1
        self.valid = True
        self.stats["factorization_time"] += time.perf_counter() - t0
        return self._inv

    @property
    def inverse(self):
        return self._inv


def solve_correction(residual: Residual, jacobian: Jacobian, du) -> None:
    """du = J⁻¹ r for the current residual with the factorization at hand: the masked residual's solve, or with a
    held force the bordered system's (:meth:`ngcyto.force_control.ForceControl.correction`)."""
    if residual.border is None:
        du.data = jacobian.inverse * residual.vec
    else:
        du.FV().NumPy()[:] = residual.border.correction(jacobian, residual.reaction, residual.free)


def tangent_predictor(residual: Residual, jacobian: Jacobian, delta: np.ndarray, reuse: bool = False) -> float:
    """Move ``residual.gf`` by the linearized response to the boundary-data increment ``delta`` (nonzero on
    prescribed DOFs only), linearizing at the current (last converged) state.

    Why: starting Newton from the old field with only the prescribed nodes moved puts the whole jump into
    the first ring of elements, which near τ_ve → 0 (a skeleton of vanishing step stiffness) compresses
    filaments past their natural length (docs: model choices, "filament compression") and stalls Newton.
    Returns the norm of the predictor's right-hand side (the size of the load increment), the scale of the
    Newton tolerance.

    ``reuse``: take the factorization at hand (the previous step's, same Δt) instead of linearizing at the
    converged state: a predictor from a tangent one step old, which Newton's chord test then judges.  On the
    matched bead pull it cut the linearizations from 50 to 14 in 50 steps (docs/performance.md).
    """
    a, gf, stats = residual.a, residual.gf, residual.stats
    x = gf.vec.FV().NumPy()
    old = x.copy()
    fresh = not reuse or jacobian.inverse is None
    if fresh:
        jacobian.assemble(gf)  # counts its time as assembly and linearization
    res = residual.vec
    t0 = time.perf_counter()
    residual.apply(res)
    t1 = time.perf_counter()
    dvec = gf.vec.CreateVector()
    dvec.FV().NumPy()[:] = delta
    rhs = res.CreateVector()
    rhs.data = res + a.mat * dvec
    full = rhs.FV().NumPy().copy()  # the linearized residual at old + delta, Dirichlet rows included
    rhs.FV().NumPy()[~residual.free] = 0.0
    inv = jacobian.factor() if fresh else jacobian.inverse
    du = gf.vec.CreateVector()
    if residual.border is None:
        du.data = inv * rhs
        step = du.FV().NumPy() * residual.free
    else:  # the held force's translation moves with the free DOFs
        step = residual.border.correction(jacobian, full, residual.free)
    stats["assembly_time"] += t1 - t0
    stats["solve_time"] += time.perf_counter() - t1
    stats["predictor_solves"] += 1
    if np.all(np.isfinite(step)):
        x[:] = old + delta - step
    else:  # a singular tangent: fall back to the plain start
        x[:] = old + delta
    size = float(np.linalg.norm(rhs.FV().NumPy()))
    return size if residual.border is None else float(math.hypot(size, residual.border.mismatch(full)))


def newton(residual: Residual, jacobian: Jacobian, controls: NewtonControls,
           reference: float | None = None) -> tuple[bool, list[float]]:
    """Newton with backtracking on the residual norm; returns (converged, residual history).

    Converged when ‖r‖ ≤ max(atol, rtol r_ref) with r_ref = max(‖r_0‖, ``reference``) (the predictor
    passes the size of the load increment, so a good prediction does not tighten the tolerance), or when the
    residual has reached its round-off floor just above that (:func:`at_round_off_floor`); after such a stop,
    ``residual.floor`` (the floor met, times :data:`FLOOR_MARGIN`) joins the tolerance of later solves.  A full
    step is accepted when the residual stays finite and grows less than 2× (Newton on saddle-point problems
    is not monotone; ``controls.max_growth``); otherwise the step is halved up to 6 times.

    With ``controls.reuse_jacobian`` an iteration first tries the factorization at hand (the predictor's,
    or the last iteration's, of this step): a chord step costs one solve and one residual instead of a
    linearization, a factorization, a solve and a residual.  It is kept only if it cuts the residual at
    least ``CHORD_CONTRACTION``-fold or meets the tolerance; otherwise it is undone and a full Newton iteration follows.  The
    converged state meets the same tolerance either way.
    """
    stats, res = residual.stats, residual.vec
    hist: list[float] = [residual()]
    scale = max(hist[0], reference or 0.0)
    tol = max(controls.atol, controls.rtol * scale, residual.floor)
    du = residual.gf.vec.CreateVector()
    x = residual.gf.vec.FV().NumPy()
    grown = 0  # growing full steps taken (controls.growing_steps)
    for _ in range(controls.max_iterations):
        nrm = hist[-1]
        if not math.isfinite(nrm):
            return False, hist
        if nrm <= tol:
            return True, hist
        if at_round_off_floor(hist, tol):
            stats["round_off_stops"] += 1
            residual.floor = max(residual.floor, FLOOR_MARGIN * max(hist[-ROUND_OFF_WINDOW:]))
            return True, hist
        x_old = x.copy()
        if controls.reuse_jacobian and jacobian.valid:
            res_old, react_old = res.FV().NumPy().copy(), residual.reaction
            t1 = time.perf_counter()
            solve_correction(residual, jacobian, du)
            stats["solve_time"] += time.perf_counter() - t1
            stats["chord_iterations"] += 1
            x[:] = x_old - du.FV().NumPy()
            new = residual() if np.all(np.isfinite(x)) else math.inf
            if math.isfinite(new) and (new <= nrm / CHORD_CONTRACTION or new <= tol):  # contracting, or converged
                hist.append(new)
                continue
            # too slow a contraction: back to x_old, and linearize there
            x[:] = x_old
            res.FV().NumPy()[:] = res_old
            residual.reaction = react_old
            jacobian.valid = False
            stats["chord_rejections"] += 1
        jacobian.assemble(residual.gf)
        t1 = time.perf_counter()
        jacobian.factor()
        solve_correction(residual, jacobian, du)
        stats["solve_time"] += time.perf_counter() - t1
        stats["newton_iterations"] += 1
        step = du.FV().NumPy().copy()
        lam = 1.0
        while True:
            x[:] = x_old - lam * step
            new = residual() if np.all(np.isfinite(x)) else math.inf
            may_grow = controls.growing_steps is None or grown < controls.growing_steps
            if math.isfinite(new) and (new < nrm or (lam == 1.0 and may_grow and new < controls.max_growth * nrm)):
                grown += new >= nrm
                break
            if lam < 1 / 32:
                hist.append(new)
                x[:] = x_old
                return False, hist
            lam *= 0.5
            stats["line_search_cuts"] += 1
        hist.append(new)
    return hist[-1] <= tol, hist
