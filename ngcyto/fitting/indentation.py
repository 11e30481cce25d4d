"""Fit the poroviscoelastic model to an AFM indentation held at constant depth (issue 38 item 3).

``ngcyto fit --experiment indentation`` / ``ngcyto.fit(..., experiment="indentation")`` (which calls
:func:`prepare_indentation`, then the core fit): the recording
(:mod:`ngcyto.indentation_recording`) is a :class:`~ngcyto.recording.Recording` with the indenter in the bead's place,
so the fit is the bead fit's — variable projection of the force scale and offset, least squares over the free
timescales with direct simulations, Wald intervals under the noise model it estimates, the adequacy test against the
lumped models, batches and the relaxation-model comparison — on ``experiment = "indentation"`` scenes.  What differs:

* there is no surrogate (the shipped ones are of the bead): the start is read from the recording — τ_pe from the
  labs' master-curve fit's D (:func:`~ngcyto.fitting.master_curve.fit_master_curve`, D* = D a/(V a²) and
  τ_pe = M*/D* with M* the skeleton's constrained modulus) times a one-term Prony series, whose time gives τ_ve;
* the steps are fixed, not adaptive: ``ramp_steps`` over the approach and ``hold_steps`` geometric ones over the hold
  (the simulations are the fit's cost; the adaptive default takes three times as many for 4e-4 of the peak);
* the lumped models superpose on δ^(3/2) for a sphere (:mod:`ngcyto.lumped`);
* the report adds the skeleton's moduli in pascals (G, K, ν, the drained Young's modulus 2G(1 + ν) and the undrained
  3G of incompressible constituents; instantaneous and relaxed) and the master-curve fit's G, ν and D beside the
  model's D_p (``result.indentation``); the bead's regime diagram is not assessed.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..indentation_recording import IndentationRecording, is_afm_file, read_afm_file, read_indentation_recording
from ..recording import Recording, quantity
from ..scene import Scene
from ..loading import hold_growth
from .objective import FitError

#: the time steps of a fit's simulations over the approach (a punch, a sphere), and geometric over the hold
RAMP_STEPS = {"flat": 6, "sphere": 10}
HOLD_STEPS = 30
#: the forward-difference step of a sphere's fit (decades): its force moves node by node as the contact spreads, so
#: at the bead's 0.01 decade successive differences in τ_pe disagreed by 8x; at 0.05 they agree within 3 %
SPHERE_FD_STEP = 0.05
#: the fit options an indentation fit refuses (the bead's size, its surrogate, its instrument files and geometries)
BEAD_ONLY = ("diameter", "radius", "distance", "instrument", "trap_stiffness", "displacement_unit")
#: the options :func:`ngcyto.fit` hands on to :func:`prepare_indentation`
FIT_OPTIONS = ("speed", "ramp_start", "time_unit", "force_unit", "free", "fixed", "stiffness", "base", "surrogate",
               "local", "max_simulations", "geometry_factor", "confidence", "lumped", "initial", "compile", "workers",
               "progress", "bead_path", "noise", "geometry", "compare_geometries", "drift", "intervals") + BEAD_ONLY


def prepared(data: Any, base: Scene | None) -> bool:
    """Whether ``fit`` is handed an indentation recording and an indentation scene: the core fit runs as is."""
    return isinstance(data, IndentationRecording) and base is not None and base.experiment == "indentation"


def prepare_indentation(data: IndentationRecording | str | Path, *, indenter: str | None = None,
                        indenter_radius=None, depth=None, ramp_time=None, speed=None, ramp_start=0.0,
                        time_unit: str | None = None, force_unit: str | None = None, depth_unit: str | None = None,
                        sample_thickness=None, base: Scene | None = None, ramp_steps: int | None = None,
                        hold_steps: int = HOLD_STEPS, initial: dict[str, float] | None = None, surrogate: Any = "auto",
                        local: bool = True, geometry: str | None = None, geometry_factor: float = 1.0,
                        compare_geometries: bool | None = None, **options: Any):
    """The recording, the core fit's options and the notes of an indentation fit (module docstring): what
    :func:`ngcyto.fit` runs for ``experiment="indentation"``.  ``options`` are the rest of fit's (free, fixed,
    stiffness, max_simulations, confidence, noise, drift, lumped, compile, workers, progress, intervals, bead_path).

    data : an :class:`~ngcyto.indentation_recording.IndentationRecording`, a text file (then ``indenter``,
        ``indenter_radius``, ``depth``, ``ramp_time`` or ``speed``, ``ramp_start`` and the units go to
        :func:`~ngcyto.indentation_recording.read_indentation_recording`) or a JPK force file
        (:func:`~ngcyto.indentation_recording.read_afm_file`: the approach's end from its segments, the contact from
        the force unless ``ramp_start`` is given, the depth from the tip position unless ``depth`` is).
    sample_thickness : the layer's thickness (a quantity, e.g. ``"8 um"``; default the scene's half-space, 50 a).
    base : the scene supplying mesh and fixed physics (``experiment = "indentation"``; its protocol fields are the
        recording's); default the indentation scene of the recording's indenter.
    ramp_steps, hold_steps : the simulations' steps over the approach (default :data:`RAMP_STEPS` of the indenter)
        and (geometric) over the hold.
    """
    from .guardrails import checked_protocol, detect_ramp, oriented

    bad = [k for k in BEAD_ONLY if options.pop(k, None) is not None]
    if bad:
        raise FitError(f"{bad}: options of the bead pull; an indentation fit takes indenter_radius (--indenter-radius), "
                       "depth (--depth) and ramp_time or speed")
    for name, value, allowed in (("surrogate", surrogate, ("auto", None)), ("local", local, (True,)),
                                 ("geometry", geometry, (None, "axisymmetric")),
                                 ("geometry_factor", geometry_factor, (1.0,)),
                                 ("compare_geometries", compare_geometries, (None, False))):
        if value not in allowed:
            raise FitError(f"{name}={value!r}: an indentation fit has no surrogate and no other geometry (it runs "
                           f"direct axisymmetric simulations); allowed {allowed}")
    notes: list[str] = []
    if isinstance(data, Recording):
        if not isinstance(data, IndentationRecording):
            raise FitError("experiment='indentation' needs an IndentationRecording (ngcyto.indentation_recording), "
                           "not a bead pull's Recording")
        given = [k for k, v in (("indenter", indenter), ("indenter_radius", indenter_radius), ("depth", depth),
                                ("ramp_time", ramp_time), ("speed", speed)) if v is not None]
        if given:
            raise FitError(f"{given}: the IndentationRecording carries its indenter and protocol; drop them")
        rec = data
    elif is_afm_file(data):  # a JPK force file: the contact (the ramp's start) is read from the force unless given
        try:
            rec = read_afm_file(data, indenter=indenter or "sphere", radius=indenter_radius, depth=depth,
                                ramp_start=None if ramp_start in (0.0, None, "auto") else ramp_start)
        except ValueError as exc:
            raise FitError(str(exc)) from None
    else:
        auto = isinstance(ramp_start, str) and ramp_start.strip().lower() == "auto"
        try:
            rec = read_indentation_recording(data, indenter=indenter or "sphere", radius=indenter_radius, depth=depth,
                                             ramp_time=ramp_time, speed=speed, ramp_start=0.0 if auto else ramp_start,
                                             time_unit=time_unit, force_unit=force_unit, depth_unit=depth_unit)
        except ValueError as exc:
            raise FitError(str(exc)) from None
        if auto:
            rec, notes = checked_protocol(rec, auto_start=True)
    rec, flipped = oriented(rec, detect_ramp(rec.time, rec.force))
    ramp_steps = RAMP_STEPS[rec.indenter] if ramp_steps is None else ramp_steps
    for name, v, lo in (("ramp_steps", ramp_steps, 2), ("hold_steps", hold_steps, 5)):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise FitError(f"{name}={v!r}: an integer >= {lo}")
    fit_base = _base_scene(rec, base, sample_thickness, ramp_steps, hold_steps)
    start = _start(rec, fit_base, dict(initial or {}))
    return rec, dict(base=fit_base, surrogate=None, initial=start, compare_geometries=False, **options), notes + flipped


def fd_step(scene: Scene) -> float:
    """The fit's forward-difference step for ``scene``: :data:`SPHERE_FD_STEP` for a sphere's indentation, else the
    bead fit's :data:`~ngcyto.fitting.objective.FD_STEP`."""
    from .objective import FD_STEP

    return SPHERE_FD_STEP if scene.experiment == "indentation" and scene.indenter == "sphere" else FD_STEP


def _base_scene(rec: IndentationRecording, base: Scene | None, sample_thickness, ramp_steps: int,
                hold_steps: int) -> Scene:
    """The indentation scene the fit varies: the recording's indenter (R = 0.5 a), depth, approach and hold with the
    fit's fixed steps; the layer's thickness if given (its radius then at least four thicknesses)."""
    a = rec.diameter
    depth, hold = rec.nondimensional_displacement, rec.nondimensional_hold
    dt = depth / ramp_steps
    fields: dict[str, Any] = dict(experiment="indentation", indenter=rec.indenter, indenter_radius=0.5,
                                  indentation_depth=depth, hold_time=hold, dt=dt,
                                  hold_dt_growth=hold_growth(dt, hold, hold_steps), output_times=())
    if sample_thickness is not None:
        H = float(quantity(sample_thickness, name="sample_thickness", dimension="[length]").to("m").magnitude) / a
        fields.update(sample_thickness=H)
        fields.setdefault("sample_radius", max(4 * H, 50.0 if base is None else base.sample_radius))
    try:
        if base is None:
            return Scene(**fields)
        if base.experiment != "indentation":
            raise FitError(f"base scene: experiment={base.experiment!r}; an indentation fit needs experiment="
                           "'indentation'")
        return base.replace(**fields)
    except ValueError as exc:
        if isinstance(exc, FitError):
            raise
        raise FitError(f"the recording's indentation cannot run: {exc} (depth/diameter = {depth:.4g}, hold = "
                       f"{hold:.4g} in units of a/V, a the indenter's diameter {a:.4g} m)") from None


def master_curve_fit(rec: IndentationRecording, viscoelastic: bool = False):
    """The labs' master-curve fit of the hold (t from mid-approach, the step's time of a fast ramp), in SI units,
    poroelastic or times a one-term Prony series (``viscoelastic``); None when the curve cannot be fitted (e.g. a
    hold too short)."""
    from .master_curve import fit_master_curve

    t0 = rec.ramp_start + rec.ramp_time / 2
    hold = rec.time > rec.ramp_start + rec.ramp_time
    try:
        return fit_master_curve(rec.time[hold] - t0, rec.force[hold], indenter=rec.indenter,
                                radius=rec.indenter_radius, depth=rec.depth, viscoelastic=viscoelastic)
    except (ValueError, np.linalg.LinAlgError):
        return None


def _start(rec: IndentationRecording, base: Scene, initial: dict[str, float]) -> dict[str, float]:
    """τ_pe from D and τ_ve from τ of the master curve times a Prony term (each unless ``initial`` gives it; τ_ve
    from the lumped standard linear solid's time where that term does not relax, θ < 0.02), clipped into the fit's
    bounds.  The poroelastic curve alone read a sphere's viscoelastic relaxation (1 s, slower than its 0.15 s of
    drainage) as drainage: D 7.6x too small."""
    from ..lumped import fit_lumped
    from ..master_curves import skeleton_constants
    from .objective import DEFAULT_BOUNDS

    T = rec.time_scale
    out = dict(initial)
    mc = master_curve_fit(rec, viscoelastic=True)
    if "tau_pe" not in out:
        M = skeleton_constants(base.replace(tau_pe=1.0))["M"]  # D* = M*/τ_pe
        if mc is not None and math.isfinite(mc.D) and mc.D > 0:
            out["tau_pe"] = M / (mc.D * T / rec.diameter ** 2)
        else:
            out["tau_pe"] = rec.nondimensional_hold / 3
    if "tau_ve" not in out and mc is not None and mc.theta >= 0.02 and math.isfinite(mc.tau):
        out["tau_ve"] = mc.tau / T
    if "tau_ve" not in out:
        sls = fit_lumped("sls", rec.time - rec.ramp_start, rec.force, rec.speed, rec.ramp_time,
                         loading_exponent=rec.loading_exponent)
        out["tau_ve"] = sls.parameters["tau"] / T
    for k in ("tau_ve", "tau_pe"):
        lo, hi = DEFAULT_BOUNDS[k]
        out[k] = float(np.clip(out[k], 10 * lo, hi / 10))
    return out


def indentation_report(result) -> None:
    """What an indentation fit adds to its result (``result.indentation``): the indenter and protocol, the skeleton's
    moduli in pascals with the stiffness's interval, and the master-curve fit beside the model; the bead's regime
    label is withdrawn (its diagram's boundaries are the bead pull's)."""
    from ..master_curves import contact_radius, master_curve
    from ..moduli import small_strain_moduli

    rec, scene = result.recording, result.scene
    c = result.dimensional["c"]
    iv = result.intervals.get("scale") or {}
    c_lo, c_hi = iv.get("c_low"), iv.get("c_high")
    m = small_strain_moduli(scene)
    visco = scene.viscoelasticity
    relaxed = visco.relaxed_factor / visco.unrelaxed_factor if visco.unrelaxed_factor else 1.0

    def moduli(G, K):
        nu = (3 * K - 2 * G) / (2 * (3 * K + G))
        return dict(G=G, K=K, nu=nu, E_drained=2 * G * (1 + nu), E_undrained=3 * G)

    inst, rel = moduli(m["G"], m["K"]), moduli(m["G"] * relaxed, m["K"])
    out: dict[str, Any] = dict(indenter=rec.indenter, indenter_radius=rec.indenter_radius, depth=rec.depth,
                               ramp_time=rec.ramp_time, contact_radius=contact_radius(rec.indenter,
                                                                                      rec.indenter_radius, rec.depth),
                               sample_thickness=scene.sample_thickness * rec.diameter)
    for label, mod in (("instantaneous", inst), ("relaxed", rel)):
        out[label] = {k: (v if k == "nu" else v * c) for k, v in mod.items()}
        if c_lo is not None and c_hi is not None:
            out[label]["intervals"] = {k: [v * c_lo, v * c_hi] for k, v in mod.items() if k != "nu"}
    mc = master_curve_fit(rec)
    if mc is not None:
        out["master_curve"] = dict(G=mc.G, nu=mc.nu, D=mc.D, E_drained=2 * mc.G * (1 + mc.nu), E_undrained=3 * mc.G,
                                   intervals={k: list(v) for k, v in mc.intervals.items()}, rss=mc.rss, n=mc.n)
        t = rec.time - (rec.ramp_start + rec.ramp_time / 2)
        hold = rec.time > rec.ramp_start + rec.ramp_time
        force = np.full(rec.time.shape, np.nan)
        force[hold] = master_curve(rec.indenter, t[hold], G=mc.G, nu=mc.nu, D=mc.D, radius=rec.indenter_radius,
                                   depth=rec.depth)
        out["master_curve_force"] = force
    prony = master_curve_fit(rec, viscoelastic=True)
    if prony is not None:
        out["master_curve_prony"] = dict(G=prony.G, nu=prony.nu, D=prony.D, theta=prony.theta, tau=prony.tau,
                                         intervals={k: list(v) for k, v in prony.intervals.items()}, rss=prony.rss)
    result.indentation = out
    result.regime, result.regime_probability = "not assessed", {}
    if rec.indenter == "sphere":  # measured: studies/bench_fit_indentation.py, docs/performance.md "Indentation fit"
        result.warnings.append(
            f"a sphere's fit carries its mesh's error beyond the intervals: against a truth at half the element size "
            f"(h_bead {scene.h_bead:g} here) τ_pe read 18–30 % high and c 1–2 % low at 1 % noise; refit with "
            f"fixed h_bead={scene.h_bead / 2:.3g} (about 4x the time) to see how far this recording's estimates move")
