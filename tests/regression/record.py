"""Write the regression fixtures from the current code.

``python -m tests.regression.record`` writes ``fixture.json`` (the 0.2 numerics, :mod:`.cases`: recorded once,
before the redesign); ``python -m tests.regression.record --defaults`` writes ``fixture-defaults.json`` (today's
defaults, :mod:`.defaults`).  Neither is re-recorded to make a test pass.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

from .cases import SERIES, cases
from .defaults import FIT_CASE, default_cases


def run_case(fields: dict) -> dict:
    """A case of the 0.2 fixture: its unset fields take ``LEGACY_DEFAULTS``, so the scenes stay the ones recorded."""
    from ngcyto import Scene
    from ngcyto.scene import LEGACY_DEFAULTS

    return _series(Scene(**{**LEGACY_DEFAULTS, **fields}))


def run_default_case(data: dict) -> dict:
    """A case of today's defaults: the scene exactly as :meth:`ngcyto.Scene.from_dict` reads ``data``."""
    from ngcyto import Scene

    return _series(Scene.from_dict(data))


def _series(scene) -> dict:
    from ngcyto import simulate

    result = simulate(scene, compile="fast")
    out = {k: [float(x) for x in result.series[k]] for k in SERIES if k in result.series}
    out["apparent_modulus"] = result.apparent_modulus
    for k, (values, _, _) in result.si_series().items():  # a physical scene's SI columns
        out[k] = [float(x) for x in values]
    return out


def fit_recording() -> dict:
    """The fit case's recording: the axisymmetric scene of :data:`FIT_CASE` simulated on a mesh finer than the
    shipped surrogate's (h_bead 0.05 against its 0.1), sampled from t = −0.2 s, seeded noise of 2 % of the peak."""
    from scipy.interpolate import PchipInterpolator

    from ngcyto import Scene, simulate
    from ngcyto.recording import force_scale

    scene = Scene(geometry="axisymmetric", tau_ve=FIT_CASE["tau_ve"], tau_pe=FIT_CASE["tau_pe"], h_bead=0.05,
                  hold_time=2.0, output_times=())
    r = simulate(scene, compile="fast")
    t = np.linspace(-0.2, scene.displacement + scene.hold_time, FIT_CASE["samples"])  # a/V = 1 s
    F = np.where(t > 0, PchipInterpolator(r.time, r.force)(np.clip(t, 0, r.time[-1])), 0.0) * force_scale(1e-6, 100.0)
    y = F + np.random.default_rng(FIT_CASE["seed"]).normal(0, FIT_CASE["noise"] * F.max(), t.size)
    return dict(time=t.tolist(), force=y.tolist())


def run_fit_case(recording: dict) -> dict:
    """The estimates of a surrogate-only 3D fit (the shipped axisymmetric surrogate) of the stored recording."""
    from ngcyto import fit
    from ngcyto.recording import Recording

    rec = Recording(time=np.asarray(recording["time"]), force=np.asarray(recording["force"]), diameter=1e-6,
                    speed=1e-6, distance=1e-7, source="fixture")
    res = fit(rec, geometry="axisymmetric", surrogate="default", local=False, lumped=False,
              compare_geometries=False)
    out = {k: float(res.estimates[k]) for k in ("tau_ve", "tau_pe", "scale", "offset", "apparent_modulus")}
    for k in ("tau_ve", "tau_pe"):
        out[f"{k}_low"], out[f"{k}_high"] = res.intervals[k]["low"], res.intervals[k]["high"]
    out["rss"] = float(res.rss)
    return out


def _commit() -> str:
    return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()


def _plain(fields: dict) -> dict:
    return {k: (str(v) if isinstance(v, float) and math.isinf(v) else v) for k, v in fields.items()}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--defaults", action="store_true", help="write fixture-defaults.json (today's defaults)")
    args = ap.parse_args(argv)
    if args.defaults:
        from ngcyto.version import MODEL_VERSION

        data = {"recorded_at_commit": _commit(), "model_version": MODEL_VERSION, "cases": {}}
        for name, scene in default_cases().items():
            print(name, flush=True)
            data["cases"][name] = dict(scene=scene, values=run_default_case(scene))
        print("fit", flush=True)
        recording = fit_recording()
        data["fit"] = dict(case=FIT_CASE, recording=recording, values=run_fit_case(recording))
        path = Path(__file__).with_name("fixture-defaults.json")
    else:
        data = {"recorded_at_commit": _commit(), "cases": {}}
        for name, fields in cases().items():
            print(name, flush=True)
            data["cases"][name] = dict(fields=_plain(fields), values=run_case(fields))
        path = Path(__file__).with_name("fixture.json")
    path.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
