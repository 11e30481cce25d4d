"""The objective of a fit: the recording, the protocol and the two model evaluators (surrogate, simulation)."""
from __future__ import annotations

import math
import time as _time

import numpy as np

from ..recording import Recording
from ..scene import Scene
from ..surrogate import Surrogate, from_coordinate, to_coordinate
from ..workers import cached_problem, die_with_parent, spawning

FREE_CHOICES = ("tau_ve", "tau_pe", "tau_vis", "alpha", "scale", "power_law_exponent", "tau_ve_2", "theta_ve_2")
DEFAULT_BOUNDS = {"tau_ve": (1e-4, 5e3), "tau_pe": (1e-4, 5e3), "tau_vis": (1e-8, 1e-2), "alpha": (1.0, 1.1),
                  "power_law_exponent": (0.02, 0.95), "tau_ve_2": (1e-4, 5e3), "theta_ve_2": (0.01, 10.0)}
#: the fit's names for a second Maxwell branch (issue 36 item 4): its time and ratio beside the first branch's
#: tau_ve, theta_ve; the scene carries both as ``maxwell_branches``
SECOND_BRANCH = ("tau_ve_2", "theta_ve_2")
#: where a free second branch starts unless ``initial`` says: ten times faster than the first, half its ratio
SECOND_BRANCH_START = {"tau_ve_2": 0.1, "theta_ve_2": 0.5}  # tau relative to the first branch's tau_ve


def parameter_of(scene: Scene, name: str) -> float:
    """A fit parameter's value in ``scene``: a field, or with two ``maxwell_branches`` the first branch's
    ``tau_ve``/``theta_ve`` and the second's ``tau_ve_2``/``theta_ve_2``."""
    branches = scene.maxwell_branches
    if name in SECOND_BRANCH:
        if len(branches) != 2:
            raise FitError(f"{name}: the scene has no second Maxwell branch")
        return branches[1].tau if name == "tau_ve_2" else branches[1].theta
    if name in ("tau_ve", "theta_ve") and branches:
        return branches[0].tau if name == "tau_ve" else branches[0].theta
    return getattr(scene, name)


def with_parameters(scene: Scene, values: dict[str, float]) -> Scene:
    """``scene`` with fit parameters set (:func:`parameter_of`'s names): a two-branch scene's branches rebuilt from
    the first branch's (tau_ve, theta_ve) and the second's (tau_ve_2, theta_ve_2)."""
    values = dict(values)
    if len(scene.maxwell_branches) == 2:
        get = {k: values.pop(k, parameter_of(scene, k)) for k in ("tau_ve", "theta_ve") + SECOND_BRANCH}
        values["maxwell_branches"] = [{"theta": get["theta_ve"], "tau": get["tau_ve"]},
                                      {"theta": get["theta_ve_2"], "tau": get["tau_ve_2"]}]
    elif any(k in values for k in SECOND_BRANCH):
        raise FitError(f"{sorted(set(values) & set(SECOND_BRANCH))}: the scene has no second Maxwell branch")
    return scene.replace(**values)


def two_branch_scene(scene: Scene, start: dict[str, float] | None = None) -> Scene:
    """A single-branch scene with a second Maxwell branch added (its time and ratio from ``start`` or
    :data:`SECOND_BRANCH_START`); ``tau_ve``, ``theta_ve`` become the first branch."""
    from ..settings import FIELDS

    start = dict(start or {})
    tau2 = float(start.get("tau_ve_2", SECOND_BRANCH_START["tau_ve_2"] * scene.tau_ve))
    theta2 = float(start.get("theta_ve_2", SECOND_BRANCH_START["theta_ve_2"] * scene.theta_ve))
    return scene.replace(maxwell_branches=[{"theta": scene.theta_ve, "tau": scene.tau_ve},
                                           {"theta": theta2, "tau": tau2}],
                         tau_ve=FIELDS["tau_ve"][1].default, theta_ve=FIELDS["theta_ve"][1].default)


def single_branch_scene(scene: Scene) -> Scene:
    """The scene's first branch alone, exponential: what a surrogate of (tau_ve, tau_pe) can stand in for."""
    tau, theta = parameter_of(scene, "tau_ve"), parameter_of(scene, "theta_ve")
    return scene.replace(maxwell_branches=(), relaxation="exponential", power_law_exponent=None, tau_ve=tau,
                         theta_ve=theta)
FD_STEP = 0.01  # forward-difference step of the local Jacobian (fit coordinates)


class FitError(ValueError):
    """A fit that cannot be set up (bad combination of free/fixed parameters, surrogate mismatch)."""


# ---------------------------------------------------------------------------- the objective
class Objective:
    """Data, protocol and the two model evaluators (surrogate and direct simulation)."""

    def __init__(self, rec: Recording, base: Scene, names: list[str], fixed_scale: float | None,
                 surrogate: Surrogate | None, bounds: dict[str, tuple[float, float]], compile: str,
                 workers: int = 1, drift: bool = False):
        self.rec = rec
        self.drift = drift  # a linear drift d·t* beside the offset b in the baseline (eliminated like b)
        self.base = base
        self.names = names
        self.t = rec.nondimensional_time
        self.y_unit = float(np.max(np.abs(rec.force))) or 1.0
        self.y = rec.force / self.y_unit
        self._tc = self.t - self.t.mean()  # the drift's direction, orthogonal to the offset's
        self.fixed_scale = None if fixed_scale is None else fixed_scale / self.y_unit
        self.surrogate = surrogate
        self.lo = np.array([to_coordinate(k, bounds[k][0]) for k in names], float)
        self.hi = np.array([to_coordinate(k, bounds[k][1]) for k in names], float)
        self.compile = compile
        self.correction = np.zeros_like(self.t)  # direct − surrogate curve at the anchor (see :meth:`anchor`)
        self._anchor: np.ndarray | None = None
        self._slope = np.zeros((len(names),) + self.t.shape)  # d(direct − surrogate)/dx at the anchor
        self._span = np.zeros(len(names))  # how far from the anchor the slope correction reaches
        self.jacobian: np.ndarray | None = None  # d(direct curve)/dx at the anchor, one row per fit coordinate
        self._jacobian_at: np.ndarray | None = None
        self.simulations = 0
        #: (parameters, message) of each failed simulation: its curve is taken as zero (a residual worse than any
        #: curve's), which steers the search away; the report names them
        self.failures: list[tuple[dict[str, float], str]] = []
        self.failed: set[tuple] = set()
        self.simulation_time = 0.0
        self._cache: dict[tuple, tuple[np.ndarray, float]] = {}
        self.workers = workers
        self._pool = None
        #: the forward-difference step (fit coordinates): FD_STEP unless the model's curves are rough at that scale
        #: (a sphere's contact: ngcyto.fitting.indentation.fd_step)
        self.fd_step = FD_STEP

    # ------------------------------------------------------------------ evaluation
    def _to_data_times(self, model_t: np.ndarray, curves: np.ndarray) -> np.ndarray:
        from scipy.interpolate import PchipInterpolator

        out = np.zeros(curves.shape[:-1] + self.t.shape)
        inside = self.t > 0
        tt = np.minimum(self.t[inside], model_t[-1])
        out[..., inside] = PchipInterpolator(model_t, curves, axis=-1)(tt)
        return out

    def surrogate_coords(self, X: np.ndarray) -> np.ndarray:
        """Surrogate coordinates of fit points X (m, len(names)); fixed axes at the base's value."""
        s = self.surrogate
        X = np.atleast_2d(X)
        cols = []
        for k in s.axes:
            if k in self.names:
                cols.append(X[:, self.names.index(k)])
            else:
                cols.append(np.full(X.shape[0], float(to_coordinate(k, parameter_of(self.base, k)))))
        return np.column_stack(cols)

    def surrogate_curves(self, X: np.ndarray, corrected: bool = True) -> np.ndarray:
        """Surrogate curves at the data times for fit points X (m, len(names)).

        Interpolated in parameter space on the surrogate's own time grid, then in time: PCHIP on the
        few model times is 3x cheaper than on the data times, and a spline in parameter space would
        overshoot where E_A changes by decades between nodes (measured: up to 12x the peak force)."""
        s = self.surrogate
        X = np.atleast_2d(X)
        curves = self._to_data_times(s.time, s.evaluate(self.surrogate_coords(X)))
        if not corrected:
            return curves
        curves = curves + self.correction
        if self._anchor is not None:
            dx = np.clip(X - self._anchor, -self._span, self._span)
            curves = curves + dx @ self._slope
        return curves

    def anchor(self, x: np.ndarray, m: np.ndarray, axes: list[int], jacobian: np.ndarray | None = None) -> None:
        """Make the corrected surrogate agree with the direct model at ``x`` in value and in slope.

        The surrogate interpolates curves between nodes a node spacing apart; near an estimate the curvature of the
        RSS — hence every profile interval — comes from the surrogate's slope, whose interpolation error is not
        small (on a 5-node axis it made the 95 % intervals cover the truth in 65–85 % of draws).  So the
        correction is first order: the difference of the direct and the surrogate curves at ``x``, plus the
        difference of their forward-difference slopes (steps of :data:`FD_STEP`, simulations that the local
        stage's last Jacobian has mostly cached) times the distance from ``x``, clipped at one node spacing along
        each of ``axes`` (beyond it the surrogate's own shape is kept: a linear term extrapolated over decades
        would dominate it).  ``m`` is the direct curve at ``x``; :attr:`jacobian` keeps the direct slopes
        (every fit coordinate) for the noise model and the Wald intervals; a given ``jacobian`` replaces the
        forward differences."""
        x = np.asarray(x, float)
        self._anchor = None
        self.correction = np.zeros_like(self.t)
        self._slope[:] = 0.0
        pts = fd_points(self, x)
        if jacobian is None:
            direct = self.direct_curves(pts)
            self.jacobian = np.array([(d - m) / (p[i] - x[i]) for i, (d, p) in enumerate(zip(direct, pts))]) \
                if pts else np.empty((0,) + self.t.shape)
            self._jacobian_at = x.copy()
        else:  # a secant estimate (the anchored stage's Broyden updates): not the forward differences at x
            self.jacobian, self._jacobian_at = np.asarray(jacobian, float), None
        if self.surrogate is None:
            return
        s0 = self.surrogate_curves(x[None, :], corrected=False)[0]
        self.correction = m - s0
        if axes:
            sur = self.surrogate_curves(np.array([pts[i] for i in axes]), corrected=False)
            for j, i in enumerate(axes):
                h = pts[i][i] - x[i]
                self._slope[i] = self.jacobian[i] - (sur[j] - s0) / h
                nodes = to_coordinate(self.names[i], self.surrogate.axes[self.names[i]])
                self._span[i] = float(np.max(np.diff(nodes))) if len(nodes) > 1 else 0.0
            self._anchor = x.copy()

    def scene_at(self, x: np.ndarray) -> Scene:
        changes = {k: float(from_coordinate(k, v)) for k, v in zip(self.names, x)}
        return with_parameters(self.base, changes)

    def start_workers(self) -> None:
        """Start the worker processes (one NGSolve/BLAS thread each) and let them build the Problem
        (mesh, forms, compiled code) while the parent runs the global stage."""
        if self.workers <= 1 or self._pool is not None:
            return
        from concurrent.futures import ProcessPoolExecutor

        with spawning(1) as context:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=context, initializer=die_with_parent)
            for _ in range(self.workers):
                self._pool.submit(build_problem, self.base.to_dict(), self.compile)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None

    def direct_curves(self, X) -> list[np.ndarray]:
        """Model curves at the data times for the fit points X, simulated (in parallel if workers > 1)
        unless cached."""
        X = [np.asarray(x, float) for x in X]
        todo = []
        for x in X:
            if self.key(x) not in self._cache and all(self.key(x) != self.key(y) for y in todo):
                todo.append(x)
        if todo:
            t0 = _time.perf_counter()
            scenes = [self.scene_at(x).to_dict() for x in todo]
            if self._pool is not None:  # the workers hold the built Problem: use them even for one point
                outs = list(self._pool.map(simulate_force, scenes, [self.compile] * len(scenes)))
            else:
                outs = [simulate_force(sc, self.compile) for sc in scenes]
            for x, out in zip(todo, outs):
                if isinstance(out, str):  # a failed simulation: the curve of no model (the fit's worst), recorded
                    self.failures.append((from_coordinate_all(self.names, x), out))
                    self.failed.add(self.key(x))
                    self._cache[self.key(x)] = (np.zeros_like(self.t), math.nan)
                    continue
                tm, force, E = out
                self._cache[self.key(x)] = (self._to_data_times(tm, force[None, :])[0], E)
            self.simulations += len(todo)
            self.simulation_time += _time.perf_counter() - t0
        return [self._cache[self.key(x)][0] for x in X]

    def direct_curve(self, x: np.ndarray) -> np.ndarray:
        return self.direct_curves([x])[0]

    def direct_curves_within(self, X, max_simulations: int) -> list[np.ndarray]:
        """:meth:`direct_curves`, or :class:`BudgetExhausted` before any simulation if the points not yet simulated
        would take the fit past ``max_simulations``."""
        new = {self.key(x) for x in X if self.key(x) not in self._cache}
        if new and self.simulations + len(new) > max_simulations:
            raise BudgetExhausted
        return self.direct_curves(X)

    def simulated(self) -> tuple[np.ndarray, np.ndarray]:
        """Every point simulated so far (rows of fit coordinates, as cached) and its curve at the data times."""
        X = np.array(list(self._cache), float).reshape(len(self._cache), len(self.names))
        return X, np.array([v[0] for v in self._cache.values()]).reshape(len(self._cache), self.t.size)

    def anchored_jacobian(self, x: np.ndarray) -> np.ndarray | None:
        """The direct forward-difference slopes of :meth:`anchor` (one row per fit coordinate) if it was anchored
        at ``x`` with them, else None (not anchored there, or with a secant estimate)."""
        if self.jacobian is not None and self._jacobian_at is not None and np.array_equal(self._jacobian_at, x):
            return self.jacobian
        return None

    @staticmethod
    def key(x) -> tuple:
        return tuple(np.round(np.asarray(x, float), 10))

    def simulated_modulus(self, x) -> float | None:
        """E_A* (Eq. 45) of a point already simulated, else None."""
        hit = self._cache.get(self.key(x))
        return None if hit is None else float(hit[1])

    # ------------------------------------------------------------------ variable projection
    def project(self, M: np.ndarray, scale: np.ndarray | None = None):
        """(S, b, rss) of y ≈ S m + b (+ d t* with :attr:`drift`) for each row m of M (S fixed to ``scale`` or
        self.fixed_scale if given); b is the offset at t* = 0, d is :meth:`drift_rate`."""
        if self.drift:
            return self._project_with_drift(np.atleast_2d(M), scale)
        M = np.atleast_2d(M)
        y = self.y
        ym = y.mean()
        mm = M.mean(axis=1)
        fixed = self.fixed_scale if scale is None else scale
        if fixed is None:
            dm = M - mm[:, None]
            var = np.einsum("ij,ij->i", dm, dm)
            cov = dm @ (y - ym)
            S = np.where(var > 1e-300, cov / np.where(var > 1e-300, var, 1.0), 0.0)
        else:
            S = np.broadcast_to(np.asarray(fixed, float), mm.shape).copy()
        b = ym - S * mm
        R = y[None, :] - S[:, None] * M - b[:, None]
        return S, b, np.einsum("ij,ij->i", R, R)

    def _project_with_drift(self, M: np.ndarray, scale):
        # the baseline b + d t* spans {1, t* − mean t*}: project it out of y and of each m, solve for S on the rest
        tc, tt = self._tc, float(self._tc @ self._tc)
        yp = self.y - self.y.mean() - (self.y @ tc / tt) * tc
        Mp = M - M.mean(axis=1)[:, None] - np.outer(M @ tc / tt, tc)
        fixed = self.fixed_scale if scale is None else scale
        if fixed is None:
            var = np.einsum("ij,ij->i", Mp, Mp)
            S = np.where(var > 1e-300, (Mp @ yp) / np.where(var > 1e-300, var, 1.0), 0.0)
        else:
            S = np.broadcast_to(np.asarray(fixed, float), M.shape[:1]).copy()
        R = yp[None, :] - S[:, None] * Mp
        rest = self.y[None, :] - S[:, None] * M
        d = rest @ tc / tt
        b = rest.mean(axis=1) - d * self.t.mean()
        return S, b, np.einsum("ij,ij->i", R, R)

    def drift_rate(self, m: np.ndarray, S: float) -> float:
        """d of the baseline b + d t* for the curve m at scale S (0 without :attr:`drift`), in data units per t*."""
        if not self.drift:
            return 0.0
        return float((self.y - S * m) @ self._tc / (self._tc @ self._tc))

    def baseline(self, m: np.ndarray, S: float, b: float) -> np.ndarray:
        """b + d t* at the sample times (b alone without :attr:`drift`)."""
        return b + self.drift_rate(m, S) * self.t

    def design(self, x: np.ndarray, m: np.ndarray, S: float) -> np.ndarray:
        """The Jacobian of the fitted curve S m(x) + baseline at ``x``: one column per fit coordinate (the direct
        slopes of :meth:`anchor` if it was anchored at ``x``, else the surrogate's), the scale's (m) if it is free,
        the offset's and the drift's."""
        x = np.asarray(x, float)
        J = self.anchored_jacobian(x)
        if J is None and self.surrogate is not None and len(x):
            pts = fd_points(self, x)
            J = np.array([(c - m) / (p[i] - x[i]) for i, (c, p) in enumerate(zip(self.surrogate_curves(np.array(pts)), pts))])
        elif J is None:
            J = np.empty((0,) + self.t.shape)
        cols = [S * J.T] + ([m[:, None]] if self.fixed_scale is None else []) + [np.ones((self.t.size, 1))]
        if self.drift:
            cols.append(self.t[:, None])
        return np.hstack(cols)

    def residual(self, m: np.ndarray, scale=None) -> np.ndarray:
        S, b, _ = self.project(m[None, :], scale)
        return self.y - S[0] * m - self.baseline(m, S[0], b[0])


class BudgetExhausted(Exception):
    """A round of direct simulations would exceed the fit's ``max_simulations`` (the local stages stop on it)."""


def build_problem(scene_data: dict, compile: str) -> bool:
    import ngsolve as ngs

    ngs.SetNumThreads(1)
    cached_problem(Scene.from_dict(scene_data), compile)
    return True


def simulate_force(scene_data: dict, compile: str):
    """(t*, F*, E_A*) of one scene (runs in a worker process or in the parent), or the message of its failure (a
    string: Newton did not converge even after halving the step; the process's Problem is dropped)."""
    from ..newton import ConvergenceError
    from ..simulate import simulate
    from ..stepping import StepSizeError
    from ..workers import forget_problem

    scene = Scene.from_dict(scene_data)
    # one NGSolve thread, also in the parent (workers=1, every fit of a batch): NGSolve's TaskManager otherwise
    # starts one spinning thread per core in each process, and two fits side by side ran 10x slower
    try:
        result = simulate(scene, problem=cached_problem(scene, compile), threads=1)
    except (ConvergenceError, StepSizeError) as exc:
        forget_problem(scene, compile)  # its state is not to be trusted
        return f"{type(exc).__name__}: {exc}"
    E = result.apparent_modulus  # None where the experiment has none (a sphere's force is not linear in its depth)
    return result.time, result.force, math.nan if E is None else float(E)


def from_coordinate_all(names: list[str], x) -> dict[str, float]:
    """{name: value} of a point in fit coordinates."""
    return {k: float(from_coordinate(k, v)) for k, v in zip(names, x)}


# ---------------------------------------------------------------------------- stages
def grid(lo: np.ndarray, hi: np.ndarray, per_axis: int) -> np.ndarray:
    axes = [np.linspace(a, b, per_axis) for a, b in zip(lo, hi)]
    return np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)


def points_on_grid(x_ref: np.ndarray, idx: list[int], lo: np.ndarray, hi: np.ndarray, per_axis: int) -> np.ndarray:
    """Copies of ``x_ref`` with coordinates ``idx`` on a regular grid over [lo, hi] (per_axis points each)."""
    G = grid(lo, hi, per_axis)
    X = np.repeat(np.asarray(x_ref, float)[None, :], G.shape[0], axis=0)
    X[:, idx] = G
    return X


def surrogate_rss(obj: Objective, X: np.ndarray, scale=None) -> np.ndarray:
    """Projected RSS of the (corrected) surrogate at every row of X, in chunks that bound the memory."""
    return np.concatenate([obj.project(obj.surrogate_curves(X[s:s + 2048]), scale)[2] for s in range(0, len(X), 2048)])


def regime_labels(obj: Objective, names: list[str], X: np.ndarray, boundaries: dict[str, float]) -> np.ndarray:
    """Regime I–VII of every row of X (fit coordinates; a τ that is not fitted is the base's)."""
    from ..analysis import boundary_label

    cols = {k: from_coordinate(k, X[:, names.index(k)]) if k in names else np.full(len(X), parameter_of(obj.base, k))
            for k in ("tau_ve", "tau_pe")}
    return np.array([boundary_label(a, b, boundaries) for a, b in zip(cols["tau_ve"], cols["tau_pe"])])


def fd_points(obj: Objective, x: np.ndarray) -> list[np.ndarray]:
    """x + h e_i for each coordinate (− h where + would leave the bounds), h the objective's ``fd_step``."""
    h = obj.fd_step
    pts = []
    for i in range(len(x)):
        xp = np.array(x, float)
        xp[i] += h if xp[i] + h <= obj.hi[i] else -h
        pts.append(xp)
    return pts

