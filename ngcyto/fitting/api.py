"""The fit itself: checks the request, picks the surrogate, runs the stages and assembles the result."""
from __future__ import annotations

import math
import os
import sys
import time as _time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..indentation_recording import IndentationRecording
from ..instruments import is_instrument_file, read_bluelake
from ..recording import Recording, dimensional_parameters, force_scale, read_recording
from ..scene import Scene
from ..settings import FIELDS, GEOMETRIES
from ..surrogate import (DARCY_BOUNDARIES, Surrogate, default_surrogate, from_coordinate, same_model, surrogate_for,
                         to_coordinate)
from .guardrails import (NOISE_MODELS, adequacy, checked_protocol, correlated_noise, correlation_warnings,
                         plausibility_warnings)
from .intervals import check_ends, fitted_apparent_modulus, profiles, regime_probability, wald
from .objective import (DEFAULT_BOUNDS, FREE_CHOICES, SECOND_BRANCH, FitError, Objective, parameter_of,
                        single_branch_scene, two_branch_scene, with_parameters)
from .indentation import FIT_OPTIONS, fd_step, indentation_report, prepare_indentation, prepared
from .result import FitResult
from .stages import anchored_stage, global_start, local_stage, relaxation_start

MAX_RESTARTS = 2  # local-stage restarts from a better point found by the profiles


def fit(data: Recording | str | Path, *, diameter=None, radius=None, speed=None, distance=None, ramp_start=0.0,
        time_unit: str | None = None, force_unit: str | None = None, displacement_unit: str | None = None,
        free: tuple[str, ...] | list[str] = ("tau_ve", "tau_pe", "scale"), fixed: dict[str, Any] | None = None,
        stiffness=None, base: Scene | None = None, surrogate: Surrogate | str | Path | None = "auto",
        local: bool = True, max_simulations: int = 60, geometry_factor: float = 1.0, confidence: float = 0.95,
        lumped: bool = True, initial: dict[str, float] | None = None, compile: str = "auto",
        workers: int | None = None, progress: bool = False, instrument: dict[str, Any] | None = None,
        bead_path: str = "auto", trap_stiffness=None, noise: str = "auto", geometry: str | None = None,
        compare_geometries: bool | None = None, drift: bool = False, intervals: bool = True,
        experiment: str = "bead-pull", indenter: str | None = None, indenter_radius=None, depth=None,
        ramp_time=None, sample_thickness=None, depth_unit: str | None = None) -> FitResult:
    """Fit the model to a force-relaxation recording (see :mod:`ngcyto.fitting` for the method).

    data : a :class:`~ngcyto.recording.Recording` or a CSV path (then the bead size — exactly one of
        ``diameter`` and ``radius``; the model's unit of length is the diameter — ``speed``,
        ``distance``, ``ramp_start`` and the ``*_unit`` arguments are passed to
        :func:`~ngcyto.recording.read_recording`).
    ramp_start : when the ramp starts (a quantity, or a number in the file's time unit), or ``"auto"``: the onset
        the force shows (:func:`~ngcyto.fitting.guardrails.detect_ramp`; reported).  Before any simulation the
        recording is checked against the ramp it implies (start, duration against the force's onset, peak and
        relaxation); a mismatch stops the fit with the detected values and the option that fixes it.
    free : parameters to fit, among ``tau_ve, tau_pe, tau_vis, alpha, scale`` (``scale`` = the force
        scale, i.e. the stiffness c) and a relaxation model's: ``power_law_exponent`` (the fitted scene relaxes as
        the power law (1 + t/τ_ve)^(−β), starting at β = 0.3 unless ``initial``), or ``tau_ve_2``, ``theta_ve_2``
        (a second Maxwell branch beside tau_ve, theta_ve; starting at a tenth of τ_ve and half θ_ve); the others are
        fixed at ``fixed`` / ``base``.
    fixed : scene fields to fix (nondimensional, e.g. ``{"alpha": 1.05, "theta_ve": 0.5}``).
    stiffness : c (a quantity such as ``"100 Pa"``), required when ``scale`` is not free.
    base : the scene supplying mesh, steps and fixed physics (default: the surrogate's base).
    surrogate : ``"auto"`` (the shipped default if it covers the recording's protocol, else one built
        on first use and cached), a path or :class:`~ngcyto.surrogate.Surrogate`, or ``None`` (no global
        stage: start from ``initial`` and use Wald intervals).
    local : refine with direct simulations (``max_simulations`` at most); ``False`` = surrogate only
        (seconds instead of a minute; the estimate then carries the surrogate's interpolation error).
    workers : processes for the direct simulations (default: one per free timescale, at most one per
        core; each runs one NGSolve thread, which is faster than threads at this problem size).
    geometry : the model fitted: ``"planar"`` (the paper's 2D disc: c only up to the geometry factor g) or
        ``"axisymmetric"`` (a spherical bead in 3D: c in pascals, g = 1); default :data:`DEFAULT_GEOMETRY`, or the
        geometry of ``base`` / of a given surrogate.  Each has its shipped surrogate (:data:`ngcyto.surrogate.SHIPPED`).
    geometry_factor : g in F = π a² c g F* (2D-to-3D; unknown to a 2D model, 1 by default; must be 1 with the
        axisymmetric geometry, whose force is a sphere's).
    drift : fit a linear force drift d·t beside the offset (a slow trap or stage drift; eliminated in closed form
        like the offset, one more parameter in the noise estimate); reported as ``estimates["drift"]`` (N/s).
    intervals : compute the intervals and the regime probability (profile likelihoods, end checks, Wald); ``False``
        gives point estimates only (``result.intervals`` empty, the regime's probability not assessed) — what the
        geometry comparison uses.
    compare_geometries : also fit the other geometry's shipped surrogate alone (a few seconds; skipped when it does
        not cover the recording's protocol or a free parameter is not on it) and report its estimates beside these
        (``result.geometry_comparison``): how much the planar model's numbers differ from the sphere's.  Default
        (None): yes for a bead pull.
    experiment : ``"bead-pull"`` or ``"indentation"``: an AFM indentation held at constant depth, fitted with
        direct simulations of ``experiment = "indentation"`` (:mod:`ngcyto.fitting.indentation`; ``indenter``,
        ``indenter_radius``, ``depth``, ``ramp_time`` or ``speed``, ``sample_thickness``, ``depth_unit`` are its).
    bead_path : the bead's prescribed motion in the direct simulations: ``"measured"`` (the recording's
        displacement record as a ``loading = "trace"`` path; the report then compares the fit with the ideal
        ramp at the same parameters), ``"ideal"`` (the constant-speed ramp and hold), ``"auto"`` (measured
        when the recording has a displacement record).  The surrogate stage always uses the ideal ramp.
    noise : the noise model of the intervals: ``"iid"`` (independent samples), ``"ar1"`` (AR(1) noise: each
        parameter's σ² widened by its sandwich-variance factor, :func:`~ngcyto.fitting.guardrails.correlated_noise`),
        ``"auto"`` (ar1 when the residuals' lag-1 autocorrelation ρ̂ exceeds 2/√n, its noise level for
        independent samples).  The report names the one used.
    compile : the direct simulations' forms: ``"auto"`` (C++ for the axisymmetric geometry when ngscxx runs through
        ccache, else NGSolve's fast Compile: :func:`ngcyto.workers.fit_compile`), ``"fast"``, ``"real"``, ``"none"``.
    trap_stiffness : the displacement record is the trap's position; the bead's is trap − F/k_trap (a quantity,
        e.g. ``"0.3 pN/nm"``).
    instrument : for an instrument file (``.h5``, LUMICKS Bluelake): the reader's options —
        ``force_channel``, ``position_channel``, ``marker``, ``window``, ``sample_rate``
        (:func:`ngcyto.instruments.read_bluelake`); the bead diameter is read from the file unless given.
    """
    if experiment not in ("bead-pull", "indentation"):
        raise FitError(f"experiment={experiment!r}: allowed 'bead-pull', 'indentation'")
    indentation = dict(indenter=indenter, indenter_radius=indenter_radius, depth=depth, ramp_time=ramp_time,
                       sample_thickness=sample_thickness, depth_unit=depth_unit)
    if experiment == "indentation" and not prepared(data, base):
        here = dict(locals())
        rec, options, notes = prepare_indentation(data, **indentation, **{k: here[k] for k in FIT_OPTIONS})
        result = fit(rec, experiment="indentation", **options)
        result.warnings[:0] = notes
        return result
    given = sorted(k for k, v in indentation.items() if v is not None)
    if experiment == "bead-pull" and (given or isinstance(data, IndentationRecording)
                                      or (base is not None and base.experiment == "indentation")):
        raise FitError(f"experiment={experiment!r} with {given or 'an indentation recording or scene'}: give "
                       "experiment='indentation' (--experiment indentation) to fit an indentation")
    compare_geometries = experiment == "bead-pull" if compare_geometries is None else compare_geometries
    clock = _Clock(progress)
    auto_start = isinstance(ramp_start, str) and ramp_start.strip().lower() == "auto"
    if auto_start:
        ramp_start = 0.0  # read as if at 0, then moved to the detected onset (guardrails.detect_ramp)
    if isinstance(data, Recording):
        rec = data
    elif is_instrument_file(data):
        rec = read_bluelake(data, diameter=diameter, radius=radius, speed=speed, distance=distance,
                            ramp_start=ramp_start, trap_stiffness=trap_stiffness, **(instrument or {}))
    else:
        if instrument:
            raise FitError(f"instrument options {sorted(instrument)} apply to instrument files (.h5), not {data}")
        rec = read_recording(data, diameter=diameter, radius=radius, speed=speed, distance=distance,
                             ramp_start=ramp_start, time_unit=time_unit, force_unit=force_unit,
                             displacement_unit=displacement_unit, trap_stiffness=trap_stiffness)
    if isinstance(data, Recording) and (diameter is not None or radius is not None):
        raise FitError("the bead size is given twice: the Recording carries its diameter; drop diameter/radius")
    if isinstance(surrogate, (str, Path)) and str(surrogate) not in ("auto", "default"):
        surrogate = Surrogate.load(surrogate)  # once: it implies the geometry and feeds the global stage
    geometry = _resolve_geometry(geometry, base, surrogate, geometry_factor)
    free, fixed, fixed_scale, area = _check_request(rec, free, fixed, stiffness, confidence, geometry_factor,
                                                    max_simulations)
    if not local and _relaxation_model(free):
        raise FitError(f"free={list(free)!r} with local=False (--no-local): a relaxation model's parameters are not on "
                       "the surrogate (one exponential branch), so only direct simulations can fit them; drop "
                       "--no-local")
    rec, checks = checked_protocol(rec, auto_start)  # the sign, the ramp start and duration, before any simulation
    warnings: list[str] = list(checks)
    if not local and surrogate is not None:
        warnings.append("surrogate only (no direct simulations): the estimates carry the surrogate's interpolation "
                        "error, which the intervals do not include — a quick look, not a result to report (drop "
                        "--no-local / local=False)")
    if noise not in NOISE_MODELS:  # checked before the surrogate, which may take minutes to build
        raise FitError(f"noise={noise!r}: allowed {NOISE_MODELS}")
    if bead_path not in ("auto", "measured", "ideal"):
        raise FitError(f"bead_path={bead_path!r}: allowed 'auto', 'measured', 'ideal'")
    if bead_path == "measured" and rec.displacement is None:
        raise FitError("bead_path='measured' needs a displacement record (a displacement column or a position "
                       "channel)")
    sur, fit_base = _surrogate_and_base(rec, surrogate, base, fixed, free, initial, progress, geometry)
    if bead_path != "ideal" and rec.displacement is not None:
        try:
            fit_base = fit_base.replace(loading="trace", trace=rec.nondimensional_path(),  # t* = Δx* at V = 1
                                        trace_loading_end=rec.nondimensional_displacement,
                                        **({"indentation_depth": FIELDS["indentation_depth"][1].default}
                                           if fit_base.experiment == "indentation" else {}))  # the trace's own
        except ValueError as exc:
            raise FitError(f"the measured bead path cannot drive the model: {exc}; use bead_path='ideal'") from None
    names = [p for p in free if p != "scale"]
    bounds = _bounds(sur, names, fit_base, warnings)
    if workers is None:
        workers = max(1, min(len(names), os.cpu_count() or 1))
    from ..workers import fit_compile

    compile = fit_compile(compile, fit_base.geometry)
    obj = Objective(rec, fit_base, names, fixed_scale, sur, bounds, compile, workers=workers, drift=drift)
    obj.fd_step = fd_step(fit_base)
    if local and names:
        obj.start_workers()
    try:
        x0 = np.array([float(to_coordinate(k, dict(initial or {}).get(k, parameter_of(fit_base, k)))) for k in names])
        x0 = np.clip(x0, obj.lo, obj.hi)
        clock.mark("start")
        sur_idx = [i for i, k in enumerate(names) if sur is not None and k in sur.axes]
        x_glob = x0
        if sur_idx:
            per_axis = int(np.clip(4 * max(len(sur.axes[names[i]]) for i in sur_idx), 5,
                                   61 if len(sur_idx) <= 2 else 15))
            x_glob = global_start(obj, names, sur_idx, x0, per_axis, local, n_params=len(names) + 2)
        if local and ("power_law_exponent" in names or "tau_ve_2" in names):
            from ..lumped import fit_lumped

            beta = fit_lumped("power-law", rec.time - rec.ramp_start, rec.force, rec.speed, rec.loading_duration,
                              loading_exponent=getattr(rec, "loading_exponent", 1.0)).parameters["beta"]
            x_glob = relaxation_start(obj, names, x_glob, rec.nondimensional_displacement, rec.nondimensional_hold,
                                      lumped_beta=beta)
        clock.mark("global")
        clock.say(f"global stage done: {', '.join(f'{k}={from_coordinate(k, v):.4g}' for k, v in zip(names, x_glob))}")
        # a relaxation model's surrogate is of another model (one exponential branch): it gave the start only, and the
        # intervals come from direct simulations (Wald), not from profiles of the wrong model
        richer = _relaxation_model(names)
        est = _estimate(obj, rec, names, None if richer else sur, [] if richer else sur_idx, x_glob, fixed_scale,
                        local, max_simulations, confidence, warnings, clock, noise, intervals)
        clock.mark("local_and_uncertainty")
        if obj.failures:
            if obj.key(est.x_hat) in obj.failed:
                raise FitError(f"the simulation at the best point failed ({obj.failures[-1][1]}); the recording may be "
                               "outside the model's range")
            warnings.append(f"{len(obj.failures)} of {obj.simulations} simulations failed (last at "
                            f"{obj.failures[-1][0]}: {obj.failures[-1][1][:160]}); the search stepped around them")
        wald_names = [k for k in free if k not in est.intervals] if intervals else []
        if wald_names and est.sigma2 > 0:
            est.intervals.update(wald(obj, est.x_hat, est.m_hat, est.S_hat, names, wald_names, est.sigma2_of,
                                      confidence))
        clock.mark("wald")
        if fixed_scale is None and not est.S_hat > 0:
            raise FitError(f"the fitted stiffness is not positive (force scale {est.S_hat * obj.y_unit:.3g} N): the "
                           "force does not rise with the pull as the model's does; check the ramp start and the "
                           "force channel")
        result = _assemble(obj, rec, est, names, free, fit_base, sur, fixed_scale, area, lumped, warnings,
                           geometry_factor, confidence, clock, intervals)
        result.noise_model = dict(est.noise_model)
        if result.noise_model["method"] == "iid":  # uncorrected: say when the residuals are not noise-like
            result.warnings.extend(correlation_warnings(result.noise_model["rho"], rec.time.size))
        if fit_base.loading == "trace":
            result.path_comparison = _ideal_path_comparison(obj, est, result.scene)
        if fit_base.experiment == "indentation":
            indentation_report(result)
        _judge(result)
    finally:
        obj.close()
    if compare_geometries:
        result.geometry_comparison = _other_geometry(rec, geometry, free, fixed, stiffness, confidence, noise, drift)
    return result


def _judge(result: FitResult) -> None:
    """Model adequacy and plausibility (issue 39 items 3–4), into ``result``: a misfit is an answer, so it is reported
    first (``model_adequate``, the reasons at the head of ``warnings``) and the regime probability, which assumes the
    model, is not assessed; implausible magnitudes add a warning naming the likely unit mistake."""
    rec = result.recording
    (_, k, own), *others = result.residuals()
    verdict = adequacy(own, result.likelihood_rho, k, {name: (res, k_alt) for name, k_alt, res in others})
    result.model_adequate, result.adequacy = bool(verdict["adequate"]), verdict
    if not verdict["adequate"]:
        result.warnings[:0] = verdict["reasons"]
        if result.regime_probability:
            result.regime_probability = {}
            result.warnings.append("the regime probability is not assessed: it assumes the model describes the data")
    result.warnings.extend(plausibility_warnings(result.dimensional["c"], result.dimensional["E_A"],
                                                 float(np.max(np.abs(rec.force))), rec.force_unit))


def _other_geometry(rec, geometry, free, fixed, stiffness, confidence, noise, drift=False) -> dict[str, Any]:
    """The estimates of the other geometry's shipped surrogate alone (issue 19 item 8: the planar and 3D numbers of
    one recording side by side), or why there are none."""
    other = "planar" if geometry == "axisymmetric" else "axisymmetric"
    sur = default_surrogate(other)
    if not sur.covers(rec.nondimensional_displacement, rec.nondimensional_hold):
        return dict(geometry=other, skipped="its shipped surrogate does not cover this protocol")
    if any(p not in sur.axes and p != "scale" for p in free):
        return dict(geometry=other, skipped=f"free {list(free)} are not all on its surrogate's axes")
    try:
        res = fit(rec, geometry=other, surrogate=sur, local=False, lumped=False, free=free, fixed=fixed,
                  stiffness=stiffness, confidence=confidence, noise=noise, compare_geometries=False,
                  bead_path="ideal", drift=drift, intervals=False)  # only its point estimates are reported
    except (FitError, ValueError) as exc:
        return dict(geometry=other, skipped=f"its fit failed: {exc}")
    out = dict(geometry=other, method="surrogate only", regime=res.regime,
               **{k: res.estimates.get(k) for k in ("tau_ve", "tau_pe", "apparent_modulus") if k in res.estimates})
    out.update({f"{k}_SI": res.dimensional.get(k) for k in ("t_ve", "k", "c", "E_A") if k in res.dimensional})
    return out


def _ideal_path_comparison(obj, est, scene) -> dict[str, float]:
    """How much the measured path matters: the misfit of the fitted parameters driven by the ideal ramp (one more
    simulation, same force scale and offset) against the misfit with the measured path."""
    from .objective import simulate_force

    out = simulate_force(scene.replace(loading="ramp-hold", trace=(), trace_loading_end=None,
                                       **{_travel_field(scene): obj.rec.nondimensional_displacement}).to_dict(),
                         obj.compile)
    if isinstance(out, str):
        return dict(failed=out)
    t, F, E = out
    m_ideal = obj._to_data_times(np.asarray(t), np.asarray(F))
    rss_ideal = float(np.sum((obj.y - (est.S_hat * m_ideal + obj.baseline(est.m_hat, est.S_hat, est.b_hat))) ** 2))
    return dict(rss_measured=est.rss_hat * obj.y_unit ** 2, rss_ideal=rss_ideal * obj.y_unit ** 2,
                rss_ratio=rss_ideal / est.rss_hat if est.rss_hat > 0 else float("inf"),
                apparent_modulus_ideal=float(E))


class _Clock:
    """Stage times of a fit and its progress messages."""

    def __init__(self, progress: bool):
        self.progress, self.t0, self.marks = progress, _time.perf_counter(), {}

    def say(self, msg: str) -> None:
        if self.progress:
            print(f"ngcyto fit: {msg} ({_time.perf_counter() - self.t0:.0f} s)", file=sys.stderr, flush=True)

    def mark(self, name: str) -> None:
        self.marks[name] = _time.perf_counter()


def _relaxation_model(names) -> bool:
    """Whether the fit frees a relaxation model's own parameter (a power law's exponent, a second branch)."""
    return "power_law_exponent" in names or any(k in names for k in SECOND_BRANCH)


def _check_request(rec, free, fixed, stiffness, confidence, geometry_factor, max_simulations):
    """Validate what to fit; returns (free, fixed, fixed force scale or None, force scale per unit c)."""
    free = tuple(dict.fromkeys(free))
    bad = [p for p in free if p not in FREE_CHOICES]
    if bad or not free:
        raise FitError(f"free={list(free)!r}: choose among {FREE_CHOICES}")
    if not (0.5 <= confidence < 1):
        raise FitError(f"confidence={confidence!r}: allowed range [0.5, 1)")
    if not (math.isfinite(geometry_factor) and geometry_factor > 0):
        raise FitError(f"geometry_factor={geometry_factor!r}: must be positive and finite")
    if isinstance(max_simulations, bool) or not isinstance(max_simulations, int) or max_simulations < 1:
        raise FitError(f"max_simulations={max_simulations!r}: expected an integer ≥ 1")
    if "power_law_exponent" in free and any(k in free for k in SECOND_BRANCH):
        raise FitError(f"free={list(free)!r}: power_law_exponent (a power law) and {list(SECOND_BRANCH)} (a second "
                       "branch) are two relaxation models; free one of them (ngcyto.fitting.compare_relaxation fits "
                       "each)")
    fixed = dict(fixed or {})
    clash = sorted(set(fixed) & set(free))
    if clash:
        raise FitError(f"{clash} are both free and fixed")
    area = force_scale(rec.diameter, 1.0, geometry_factor)  # S per unit stiffness c
    fixed_scale = None
    if "scale" not in free:
        if stiffness is None:
            raise FitError("the force scale is fixed (scale not in free) but no stiffness c was given "
                           "(e.g. stiffness='100 Pa')")
        from ..recording import quantity

        c = quantity(stiffness, name="stiffness", dimension="[pressure]").to("Pa").magnitude
        fixed_scale = c * area
    elif stiffness is not None:
        raise FitError("stiffness is given but scale is free: drop one of them")
    return free, fixed, fixed_scale, area


#: the geometry ``ngcyto fit`` uses unless told (``geometry=``, ``--geometry``) or implied by a base scene or a
#: surrogate: the spherical bead, whose stiffness is in pascals — verified by recovering SI truth
#: (tests/test_fit.py) and by its shipped surrogate reproducing a direct simulation; "planar" is the paper's model
DEFAULT_GEOMETRY = "axisymmetric"


def _travel_field(scene: Scene) -> str:
    """The scene field of the ramp's travel: the bead's ``displacement`` or the indenter's ``indentation_depth``."""
    return "indentation_depth" if scene.experiment == "indentation" else "displacement"


def _resolve_geometry(geometry, base, surrogate, geometry_factor) -> str:
    """The geometry fitted: the one asked for, else that of ``base`` or of a given surrogate, else planar when a
    geometry factor g ≠ 1 is given (only a planar model has one), else the default; a base or surrogate of another
    geometry, or g ≠ 1 in 3D, is refused."""
    if geometry is not None and geometry not in GEOMETRIES:
        raise FitError(f"geometry={geometry!r}: allowed {GEOMETRIES}")
    implied = base.geometry if base is not None else surrogate.base.geometry if isinstance(surrogate, Surrogate) \
        else "planar" if geometry_factor != 1.0 else None
    if geometry is not None and implied is not None and implied != geometry:
        given = "base scene" if base is not None else "surrogate" if isinstance(surrogate, Surrogate) else \
            "geometry factor (planar only)"
        raise FitError(f"geometry={geometry!r} but the {given} given is {implied!r}: drop one or make them agree")
    geometry = geometry or implied or DEFAULT_GEOMETRY
    if geometry == "axisymmetric" and geometry_factor != 1.0:
        raise FitError(f"geometry_factor={geometry_factor!r}: the axisymmetric model's force is a sphere's, in "
                       "newtons, with no 2D-to-3D factor; it must be 1 (a geometry factor belongs to "
                       "geometry='planar')")
    return geometry


def _surrogate_and_base(rec, surrogate, base, fixed, free, initial, progress, geometry="planar"):
    """The surrogate of the global stage (or None) and the scene the fit varies."""
    dx, hold = rec.nondimensional_displacement, rec.nondimensional_hold
    sur = None
    if isinstance(surrogate, Surrogate):
        sur = surrogate
    elif surrogate == "default":
        sur = default_surrogate(geometry)
    # the shipped surrogate, loaded once: the default base and the first candidate of "auto"
    shipped = default_surrogate(geometry) if sur is None and (base is None or surrogate == "auto") else None
    proto_base = base or (sur.base if sur is not None else shipped.base)
    travel = _travel_field(proto_base)
    try:
        proto_base = proto_base.replace(**{travel: dx}, hold_time=hold, output_times=(), **fixed)
    except ValueError as exc:
        what = "the indenter's diameter" if travel == "indentation_depth" else "the bead diameter"
        raise FitError(f"the recording's protocol or a fixed value is outside the model's range: {exc} "
                       f"({travel} = distance/diameter = {dx:.4g}, hold = {hold:.4g} in units of a/V, "
                       f"a {what})") from None
    if "tau_vis" in free and proto_base.tau_vis is None:
        # a free τ_vis means Brinkman flow (Section 5.2): start from ``initial`` or 1e-6
        proto_base = proto_base.replace(tau_vis=float((initial or {}).get("tau_vis", 1e-6)))
    if "power_law_exponent" in free and proto_base.relaxation != "power-law":
        # a free β means power-law relaxation (issue 36 item 4): start from ``initial`` or 0.3
        proto_base = proto_base.replace(relaxation="power-law",
                                        power_law_exponent=float((initial or {}).get("power_law_exponent", 0.3)))
    if any(k in free for k in SECOND_BRANCH) and len(proto_base.maxwell_branches) != 2:
        proto_base = two_branch_scene(proto_base, initial)  # a second Maxwell branch beside tau_ve, theta_ve
    if surrogate == "auto":
        # the surrogate's (tau_ve, tau_pe) grid is of one exponential branch: it locates the first branch's time and
        # the poroelastic time approximately for the richer relaxation models (their global stage is approximate)
        sur_base = single_branch_scene(proto_base.replace(hold_time=_nice_ceiling(hold), tau_vis=None))
        sur = surrogate_for(sur_base, progress=progress, default=shipped)
    if sur is not None and not sur.covers(dx, hold):
        raise FitError(f"surrogate {sur.source!r} was built for displacement {sur.base.displacement:g} and hold "
                       f"{sur.base.hold_time:g}; the recording needs displacement {dx:.4g} and hold ≥ {hold:.4g} "
                       "(use surrogate='auto' to build a matching one)")
    return sur, proto_base


def _bounds(sur, names, fit_base, warnings) -> dict[str, tuple[float, float]]:
    """Search bounds of the free parameters (the surrogate's range where it has the axis)."""
    bounds = {k: sur.bounds(k) if (sur is not None and k in sur.axes) else DEFAULT_BOUNDS[k] for k in names}
    if sur is not None:
        # the surrogate's values of the free fields (a relaxation model's own parameters are not the surrogate's)
        theirs = {k: getattr(sur.base, k) for k in names if k != "power_law_exponent" and k not in SECOND_BRANCH}
        if not same_model(sur.base, with_parameters(fit_base, theirs)):
            warnings.append("the surrogate's fixed physics or numerics differ from the fitted scene: the global stage "
                            "and the profiles are approximate away from the optimum")
        missing = [k for k in names if k not in sur.axes]
        if _relaxation_model(names):
            warnings.append(f"{missing} (a relaxation model) are not on the surrogate, which is of one exponential "
                            "branch: it gives the global stage's start only, a screen of direct simulations places "
                            "the model's own parameters, and every interval is a Wald interval")
        elif missing:
            warnings.append(f"{missing} are not surrogate axes: held at their initial values in the global stage; "
                            "their intervals are Wald intervals")
    return bounds


@dataclass
class _Estimate:
    """The state of a fit after the local stage and the profiles."""

    x_hat: np.ndarray
    m_hat: np.ndarray
    S_hat: float
    b_hat: float
    rss_hat: float
    sigma2: float  # σ² = RSS/(n − p), widened by the noise model's largest factor (the regime probability's)
    p: int
    intervals: dict
    profiles: dict
    uncertainty_time: float
    noise_model: dict | None = None
    sigma2_of: dict | None = None  # σ² of each parameter's interval (the noise model's widening included)


def _estimate(obj, rec, names, sur, sur_idx, x_start, fixed_scale, local, max_simulations, confidence,
              warnings, clock, noise: str = "auto", intervals: bool = True) -> _Estimate:
    """Stages 2 and 3: the local stage and the profiles, repeated from a better point if a profile finds one."""
    from scipy.stats import chi2

    n = rec.time.size
    p = len(names) + (1 if fixed_scale is None else 0) + 1 + (1 if obj.drift else 0)
    if n - p < 5:
        raise FitError(f"{n} samples for {p} parameters: too few to estimate the noise")
    q = float(chi2.ppf(confidence, 1))
    converged, t_unc = None, 0.0
    for attempt in range(MAX_RESTARTS + 1):
        if local and names:
            clock.say(f"local stage: direct simulations (at most {max_simulations - obj.simulations} more, "
                      f"{obj.workers} worker(s))")
            if sur is not None and len(sur_idx) == len(names):  # every free timescale is a surrogate axis
                x_hat, converged = anchored_stage(obj, x_start, max_simulations, sur_idx)
            else:
                x_hat, converged = local_stage(obj, x_start, max_simulations)
        else:
            x_hat = x_start
        m_hat = obj.direct_curve(x_hat) if (local or sur is None or not names) \
            else obj.surrogate_curves(x_hat[None])[0]
        if local or sur is None:  # the surrogate (if any) agrees with the direct model at x̂ in value and slope
            obj.anchor(x_hat, m_hat, sur_idx)
        S, b, rss = obj.project(m_hat[None, :])
        est = _Estimate(x_hat, m_hat, float(S[0]), float(b[0]), float(rss[0]), float(rss[0]) / (n - p), p, {}, {}, 0)
        interval_names = names + (["scale"] if fixed_scale is None else [])
        est.noise_model = correlated_noise(obj.y - (est.S_hat * m_hat + obj.baseline(m_hat, est.S_hat, est.b_hat)),
                                           noise, obj.design(x_hat, m_hat, est.S_hat), interval_names)
        # σ² of each parameter's interval (widened for correlated noise), and of the regime probability (the widest)
        est.sigma2_of = {k: est.sigma2 * est.noise_model["inflations"][k] for k in interval_names}
        est.sigma2 *= est.noise_model["inflation"]
        t_u = _time.perf_counter()
        clock.say(f"{obj.simulations} simulations so far; profile likelihoods")
        x_better, rss_better = None, est.rss_hat
        if intervals and sur is not None and est.sigma2 > 0:
            est.intervals, est.profiles, x_better, rss_better = profiles(
                obj, names, sur_idx, x_hat, est.S_hat, est.rss_hat, est.sigma2_of, q, fixed_scale is None)
            if local and (x_better is None or rss_better > est.rss_hat - 0.5 * est.sigma2):
                clock.say("checking the interval ends with direct simulations")
                x_end, rss_end = check_ends(obj, names, sur_idx, x_hat, est.S_hat, est.rss_hat, est.sigma2_of, q,
                                            est.intervals, max_simulations)
                if x_end is not None and rss_end < rss_better:
                    x_better, rss_better = x_end, rss_end
        t_unc += _time.perf_counter() - t_u
        if x_better is None or rss_better > est.rss_hat - 0.5 * est.sigma2:
            break
        if attempt == MAX_RESTARTS or (local and obj.simulations >= max_simulations):
            warnings.append("a profile found a better fit than the estimate "
                            f"(ΔRSS/σ² = {(rss_better - est.rss_hat) / est.sigma2:.1f}) and no restart is left; "
                            "the intervals are centred on the profile's best point")
            break
        clock.say(f"a profile found a better point ({', '.join(f'{k}={from_coordinate(k, v):.4g}' for k, v in zip(names, x_better))}); "
                  "restarting the local stage there")
        warnings.append(f"restart {attempt + 1}: the local stage stopped in a flat or local minimum; "
                        "restarted from the best point of the profiles")
        x_start = x_better
    if local and names and not converged:
        warnings.append(f"the local stage did not converge within its budget ({obj.simulations} of at most "
                        f"{max_simulations} simulations, max_simulations); the estimate is the best point found")
    est.uncertainty_time = t_unc
    return est


def _assemble(obj, rec, est, names, free, fit_base, sur, fixed_scale, area, lumped, warnings, geometry_factor,
              confidence, clock, intervals: bool = True) -> FitResult:
    """Stages 4 and 5 (regime, lumped models) and the result in physical units."""
    from ..analysis import boundary_label

    fitted = {k: float(from_coordinate(k, v)) for k, v in zip(names, est.x_hat)}
    scene = with_parameters(fit_base, fitted)
    boundaries = sur.boundaries if sur is not None else DARCY_BOUNDARIES
    regime = boundary_label(parameter_of(scene, "tau_ve"), scene.tau_pe, boundaries)
    regime_probability_, regime_grid = {regime: 1.0}, {}
    if not intervals or _relaxation_model(names):  # the diagram's regions are of one exponential branch
        regime_probability_ = {}
    elif sur is not None and est.sigma2 > 0 and not _relaxation_model(names):
        regime_probability_, regime_grid = regime_probability(obj, est.x_hat, names, est.sigma2, boundaries, scene,
                                                              est.intervals)
    lumped_fits = []
    if lumped:
        from ..lumped import MODELS, fit_lumped

        tt = rec.time - rec.ramp_start
        lumped_fits = [fit_lumped(mdl, tt, rec.force, rec.speed, rec.loading_duration,
                                  loading_exponent=getattr(rec, "loading_exponent", 1.0)) for mdl in MODELS]
    clock.mark("regime_and_lumped")
    estimates = dict(fitted)
    for k in ("tau_ve", "tau_pe", "alpha") + (("tau_vis",) if scene.tau_vis is not None else ()):
        estimates.setdefault(k, parameter_of(scene, k))
    estimates["scale"] = fixed_scale if fixed_scale is not None else est.S_hat * obj.y_unit
    estimates["offset"] = est.b_hat * obj.y_unit
    if obj.drift:  # per t* → per second: t* = t V / a
        estimates["drift"] = obj.drift_rate(est.m_hat, est.S_hat) * obj.y_unit / rec.time_scale
    estimates["apparent_modulus"] = E_star = fitted_apparent_modulus(obj, est.x_hat)
    c = estimates["scale"] / area
    dimensional = dict(c=c, E_A=c * E_star, **dimensional_parameters(
        diameter=rec.diameter, speed=rec.speed, stiffness=c, tau_ve=parameter_of(scene, "tau_ve"),
        tau_pe=scene.tau_pe, tau_vis=scene.tau_vis))
    if "tau_ve_2" in estimates:  # the second branch's time in seconds (t = τ a / V)
        dimensional["t_ve_2"] = estimates["tau_ve_2"] * rec.time_scale
    # the fitted scene keeps its physical scales: `ngcyto run FIT/scene.toml` reports SI forces and D_p
    scene = scene.replace(bead_diameter=rec.diameter, bead_speed=rec.speed, stiffness=c,
                          geometry_factor=geometry_factor)
    ph = scene.physical()
    dimensional["D_p"] = ph["D_p"]
    iv = est.intervals.get("tau_pe")
    if iv is not None and math.isfinite(scene.tau_pe):
        # D_p = k M = V a M* / τ_pe (M* the drained constrained modulus in units of c): c cancels, so the
        # interval of τ_pe is the interval of D_p (reversed)
        per_tau = ph["D_p"] * scene.tau_pe
        dimensional["D_p_interval"] = [None if iv["high"] is None else per_tau / iv["high"],
                                       None if iv["low"] is None or iv["low"] <= 0 else per_tau / iv["low"]]
    if "scale" in est.intervals:
        iv = est.intervals["scale"]
        iv["c_low"] = None if iv["low"] is None else iv["low"] / area
        iv["c_high"] = None if iv["high"] is None else iv["high"] / area
    m = clock.marks
    timings = dict(global_stage=m["global"] - m["start"],
                   local_stage=m["local_and_uncertainty"] - m["global"] - est.uncertainty_time,
                   uncertainty=est.uncertainty_time + m["wald"] - m["local_and_uncertainty"],
                   regime_and_lumped=m["regime_and_lumped"] - m["wald"], total=_time.perf_counter() - clock.t0,
                   simulation=obj.simulation_time)
    return FitResult(recording=rec, scene=scene, free=free, estimates=estimates, intervals=est.intervals,
                     dimensional=dimensional, regime=regime, regime_probability=regime_probability_,
                     model_force=(est.S_hat * est.m_hat + obj.baseline(est.m_hat, est.S_hat, est.b_hat)) * obj.y_unit, rss=est.rss_hat * obj.y_unit ** 2,
                     noise=math.sqrt(est.sigma2 / est.noise_model["inflation"]) * obj.y_unit, n_parameters=est.p, lumped=lumped_fits,
                     profiles=est.profiles, timings=timings, simulations=obj.simulations, warnings=warnings,
                     geometry_factor=geometry_factor, confidence=confidence, boundaries=dict(boundaries),
                     surrogate_source=sur.source if sur is not None else "", regime_grid=regime_grid)


def _nice_ceiling(x: float) -> float:
    """Smallest of 1, 2, 5 × 10^k that is ≥ x (so nearby holds share a cached surrogate)."""
    k = math.floor(math.log10(x))
    for m in (1, 2, 5, 10):
        if m * 10 ** k >= x * (1 - 1e-12):
            return float(f"{m * 10 ** k:.12g}")
    return float(10 ** (k + 1))
