"""Benchmark of a lever not built (issue 36 item 4): the local stage with secant (Broyden) Jacobian updates.

The power-law fit of studies/bench_fit_relaxation.py (--models power-law) run twice in this process: with today's
local stage (scipy's trust-region least squares, a forward-difference Jacobian at every accepted point: four
simulations an iteration) and with a variant that updates the Jacobian by Broyden's rank-one formula from every
simulated point between forward differences (one simulation an iteration), confirmed at its end by forward
differences (it stops where the Gauss-Newton step promises < 0.01 sigma^2, else restarts from there).  Reported:
simulations, the local stage's time, and the estimates of each.

Run: python studies/bench_secant_local_stage.py [--log]   (--log prints every simulation's point and RSS)
"""
import math
import sys
import time

import numpy as np
from scipy.optimize import least_squares

import bench_fit_relaxation as relaxation
from ngcyto.fitting import api, objective
from ngcyto.fitting.objective import BudgetExhausted, fd_points

GAIN = 0.01  # stop where the forward-difference Gauss-Newton step promises less than this many sigma^2


def secant_local_stage(obj, x0, max_simulations):
    """The variant: scipy's least squares with a Broyden-updated Jacobian, forward differences at start and end."""
    best = {"x": np.array(x0, float), "rss": math.inf}
    state = {"x": None, "r": None, "J": None, "trials": []}

    def fun(z):
        r = obj.residual(obj.direct_curves_within([z], max_simulations)[0])
        state["trials"].append((np.array(z, float), r))
        if float(r @ r) < best["rss"]:
            best.update(x=np.array(z, float), rss=float(r @ r))
        return r

    def forward(z):
        pts = fd_points(obj, z)
        curves = obj.direct_curves_within([z] + pts, max_simulations)
        r0 = obj.residual(curves[0])
        return r0, np.column_stack([(obj.residual(c) - r0) / (p[i] - z[i])
                                    for i, (c, p) in enumerate(zip(curves[1:], pts))])

    def jac(z):
        z = np.asarray(z, float)
        if state["J"] is None:
            r0, J = forward(z)
        else:  # Broyden: J <- J + (dr - J s) s^T / s^T s for every point simulated since the last Jacobian
            J, r0 = state["J"].copy(), None
            for zt, rt in state["trials"]:
                s = zt - state["x"]
                if s @ s > 0:
                    J += np.outer((rt - state["r"]) - J @ s, s) / (s @ s)
                if np.array_equal(zt, z):
                    r0 = rt
            r0 = obj.residual(obj.direct_curves_within([z], max_simulations)[0]) if r0 is None else r0
        state.update(x=z, r=r0, J=J, trials=[])
        return J

    z = np.clip(x0, obj.lo + 1e-9, obj.hi - 1e-9)
    try:
        for _ in range(4):
            z = least_squares(fun, z, jac=jac, bounds=(obj.lo, obj.hi), xtol=2e-3, ftol=1e-6, gtol=1e-10).x
            r0, J = forward(z)
            step = np.linalg.lstsq(J, -r0, rcond=None)[0]
            sigma2 = float(r0 @ r0) / max(obj.t.size - len(z) - 2, 1)
            if float(r0 @ r0 - np.sum((r0 + J @ step) ** 2)) < GAIN * sigma2:
                return z, True
            state.update(x=z, r=r0, J=J, trials=[])
        return z, False
    except BudgetExhausted:
        return best["x"], False


def main() -> None:
    if "--log" in sys.argv:
        plain = objective.Objective.direct_curves

        def logged(self, X):
            out = plain(self, X)
            for x, c in zip(X, out):
                r = self.residual(c)
                print(f"  simulation {self.simulations:3d}: x {np.round(np.asarray(x), 4)} RSS {float(r @ r):.6g}")
            return out
        objective.Objective.direct_curves = logged
    relaxation.MODELS = ("power-law",)
    today = api.local_stage
    for name, stage in (("today (forward differences)", today), ("secant updates", secant_local_stage)):
        api.local_stage = stage
        print(f"== local stage: {name}")
        start = time.perf_counter()
        relaxation.main()
        print(f"   {time.perf_counter() - start:.0f} s with the truth's simulation")
    api.local_stage = today


if __name__ == "__main__":
    main()
