"""AFM indentation recordings: the force on an indenter pressed to a depth and held (stress relaxation).

A recording is a CSV (or tab- or semicolon-separated text, as :mod:`ngcyto.recording` reads) whose header names
the columns and their units::

    time [s], force [nN], depth [nm]      # depth (or "indentation") optional
    0.000, 0.000, 0.0
    ...

With a depth column the ramp's depth, duration and start are measured from it; without one they are given
(``depth``, and ``ramp_time`` or ``speed``, from ``ramp_start``).  The indenter is ``"sphere"`` (radius R, the
colloidal probes labs glue to cantilevers) or ``"flat"`` (a cylindrical punch of radius R).

Nondimensionalisation, as the bead pull's with the indenter in the bead's place (docs/user-guide.md "Fitting an
indentation"): the unit of length is the indenter's **diameter** a = 2R (the scene's ``indenter_radius`` = 0.5),
the unit of time a/V with V = h/t_ramp the approach speed, stresses on c; so

* t* = (t − ramp_start) V / a,   h* = h / a (the scene's ``indentation_depth``),
* τ_ve = V t_ve / a,   τ_pe = V a / (c k),   F* = F / (π a² c).

The recording is a :class:`~ngcyto.recording.Recording` (its ``diameter`` the indenter's, its ``distance`` the depth,
its ``displacement`` the depth record), so the fit's guardrails, intervals and noise models apply unchanged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .extras import require
from .recording import (Recording, length_scale, quantity, ramp_from_displacement, read_columns, seconds, units,
                        write_columns)
from .settings import INDENTERS

#: AFM force files read through afmformats (JPK Instruments; its stress-relaxation modality)
AFM_SUFFIXES = (".jpk-force", ".jpk-force-map", ".jpk-qi-data")


@dataclass(frozen=True)
class IndentationRecording(Recording):
    """A measured indentation relaxation in SI units (s, N, m).

    diameter : the indenter's diameter 2R (m), the model's unit of length; ``speed`` the approach speed h/t_ramp
    (m/s); ``distance`` the held depth h (m); ``displacement`` the depth record (m) if the file had one;
    ``indenter`` ``"sphere"`` or ``"flat"``.
    """

    indenter: str = "sphere"

    def __post_init__(self) -> None:
        if self.indenter not in INDENTERS:
            raise ValueError(f"indenter={self.indenter!r}: allowed {INDENTERS}")
        super().__post_init__()
        R = self.diameter / 2
        if self.indenter == "sphere" and not self.distance < R:
            raise ValueError(f"depth={self.distance:.4g} m: a sphere's depth must stay below its radius "
                             f"(indenter radius {R:.4g} m); allowed range (0, {R:.4g}) m")

    @property
    def indenter_radius(self) -> float:
        """R (m)."""
        return self.diameter / 2

    @property
    def depth(self) -> float:
        """The held depth h (m)."""
        return self.distance

    @property
    def ramp_time(self) -> float:
        """h / V (s): the time of the approach to the held depth."""
        return self.loading_duration

    @property
    def loading_exponent(self) -> float:
        """p of F ∝ δ^p in the elastic small-strain limit: 1 for a punch (Sneddon), 3/2 for a sphere (Hertz)."""
        return 1.0 if self.indenter == "flat" else 1.5

    def contact_radius(self) -> float:
        """The contact radius of the small-strain theory (m): R for a punch, √(R h) for a sphere (Hertz)."""
        return self.indenter_radius if self.indenter == "flat" else math.sqrt(self.indenter_radius * self.depth)

    def describe(self) -> str:
        ureg = units()
        R = ureg.Quantity(self.indenter_radius, "m").to_compact()
        h = ureg.Quantity(self.depth, "m").to_compact()
        return (f"{self.time.size} samples over {self.time[-1] - self.time[0]:.4g} s; {self.indenter} indenter of "
                f"radius {R:~.4g}, depth {h:~.4g} reached in {self.ramp_time:.4g} s from t = {self.ramp_start:.4g} s "
                f"and held {self.time[-1] - self.ramp_start - self.ramp_time:.4g} s")


def indentation_recording_from_si(t, force, depth_record=None, *, indenter: str, radius, depth=None, ramp_time=None,
                                  speed=None, ramp_start: float = 0.0, force_unit: str = "nN",
                                  source: str = "") -> IndentationRecording:
    """An :class:`IndentationRecording` from SI arrays (s, N; the depth record in m) and the indenter's radius
    (a quantity such as ``"5 um"``, or metres).  With a depth record the ramp's depth, speed and start are measured
    from it (a given ``depth`` must agree within 5 %); without one ``depth`` and exactly one of ``ramp_time`` (a
    quantity, or seconds) and ``speed`` (a quantity) are required."""
    if indenter not in INDENTERS:
        raise ValueError(f"indenter={indenter!r}: allowed {INDENTERS}")
    a = length_scale(radius=radius, name="indenter size")
    t = np.asarray(t, float)
    h = None if depth is None else float(quantity(depth, name="depth", dimension="[length]").to("m").magnitude)
    if ramp_time is not None and speed is not None:
        raise ValueError("ramp_time and speed both given: give one (the approach takes depth/speed)")
    if depth_record is not None:
        try:
            v, h_m, t0 = ramp_from_displacement(t, np.asarray(depth_record, float))
        except ValueError as exc:
            raise ValueError(str(exc).replace("displacement", "depth")) from None
        if h is not None and abs(h - h_m) > 0.05 * h_m:
            raise ValueError(f"depth={h:.4g} m disagrees with the depth column's hold ({h_m:.4g} m)")
        h, ramp_start = h_m, t0
    else:
        if h is None:
            raise ValueError("no depth column, so the depth is needed (e.g. --depth 1um)")
        if ramp_time is None and speed is None:
            raise ValueError("no depth column, so the approach needs ramp_time or speed (e.g. --ramp-time 0.1s or "
                             "--speed 10um/s)")
        if speed is not None:
            v = float(quantity(speed, name="speed", dimension="[length] / [time]").to("m/s").magnitude)
        else:
            tr = seconds(ramp_time, "s", "ramp_time")
            if not (math.isfinite(tr) and tr > 0):
                raise ValueError(f"ramp_time={ramp_time!r}: must be positive")
            v = h / tr
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"depth={h!r} m: must be positive")
    return IndentationRecording(time=t, force=np.asarray(force, float), diameter=a, speed=v, distance=h,
                                ramp_start=float(ramp_start), force_unit=force_unit,
                                displacement=None if depth_record is None else np.asarray(depth_record, float),
                                source=source, indenter=indenter)


def read_indentation_recording(path: str | Path, *, indenter: str = "sphere", radius=None, depth=None,
                               ramp_time=None, speed=None, ramp_start=0.0, time_unit: str | None = None,
                               force_unit: str | None = None, depth_unit: str | None = None) -> IndentationRecording:
    """Read an indentation recording (module docstring).  ``radius`` is the indenter's (a quantity); ``ramp_time``
    and ``ramp_start`` as numbers are in the file's time unit."""
    if indenter not in INDENTERS:  # checked before the file is read
        raise ValueError(f"indenter={indenter!r}: allowed {INDENTERS}")
    if radius is None:
        raise ValueError("the indenter's radius is needed (e.g. --indenter-radius 5um)")
    values, unit_of = read_columns(path, {"time": time_unit, "force": force_unit, "depth": depth_unit},
                                   required=("time", "force"), example="time [s], force [nN], depth [nm]")
    tu = unit_of["time"]
    return indentation_recording_from_si(
        values["time"], values["force"], values.get("depth"), indenter=indenter, radius=radius, depth=depth,
        ramp_time=None if ramp_time is None else seconds(ramp_time, tu, "ramp_time"), speed=speed,
        ramp_start=seconds(ramp_start, tu, "ramp_start"), force_unit=unit_of["force"], source=str(path))


def write_indentation_recording(path: str | Path, time_s, force_n, depth_m=None, force_unit: str = "nN") -> Path:
    """Write an indentation CSV: time in s, force in ``force_unit``, optionally the depth in nm."""
    cols = [("time [s]", time_s),
            (f"force [{force_unit}]", units().Quantity(np.asarray(force_n, float), "N").to(force_unit).magnitude)]
    if depth_m is not None:
        cols.append(("depth [nm]", np.asarray(depth_m, float) * 1e9))
    return write_columns(path, cols)


# ---------------------------------------------------------------------------- AFM files (afmformats)
def is_afm_file(path) -> bool:
    """Whether ``path`` names an AFM force file read through afmformats (:data:`AFM_SUFFIXES`)."""
    return isinstance(path, (str, Path)) and str(path).lower().endswith(AFM_SUFFIXES)


def read_afm_file(path: str | Path, *, indenter: str = "sphere", radius=None, depth=None, curve: int = 0,
                  ramp_start=None) -> IndentationRecording:
    """Read the stress-relaxation curve number ``curve`` of a JPK force file with afmformats (the ``afm`` extra) and
    convert it with :func:`indentation_recording_from_afm`."""
    afmformats = require("afmformats")
    try:
        curves = afmformats.load_data(Path(path), modality="stress-relaxation")
    except Exception as exc:  # the reader's own errors (not a JPK file, no stress-relaxation segments)
        raise ValueError(f"{path}: afmformats could not read a stress-relaxation curve ({type(exc).__name__}: {exc})") \
            from None
    if not 0 <= curve < len(curves):
        raise ValueError(f"curve={curve!r}: {path} has {len(curves)} stress-relaxation curve(s); allowed range "
                         f"[0, {len(curves) - 1}]")
    return indentation_recording_from_afm(curves[curve], indenter=indenter, radius=radius, depth=depth,
                                          ramp_start=ramp_start, source=str(path))


def indentation_recording_from_afm(data, *, indenter: str = "sphere", radius=None, depth=None, ramp_start=None,
                                   source: str = "") -> IndentationRecording:
    """An :class:`IndentationRecording` from an afmformats stress-relaxation dataset (segments 0 pre-approach,
    1 approach, 2 intermediate at held height, 3 retract; columns in SI).

    The approach and the hold are kept (the retract is another experiment).  The approach segment starts out of
    contact: the ramp starts where the force first rises (``ramp_start``; default the onset the force shows,
    :func:`ngcyto.fitting.guardrails.detect_ramp`'s) and ends where the approach segment ends.  The depth is
    ``depth`` (a quantity) or, when the dataset has a ``tip position``, the tip's travel from the onset to the end of
    the approach.  (The contact point is read from the force alone: a lab that locates it by its own analysis gives
    ``ramp_start``.)"""
    segment = np.asarray(data["segment"])
    keep = (segment == 1) | (segment == 2)
    if not (np.any(segment == 1) and np.any(segment == 2)):
        raise ValueError(f"{source or 'the AFM curve'}: needs an approach (segment 1) and a hold at constant height "
                         "(segment 2); a stress-relaxation curve has both")
    t, f = np.asarray(data["time"], float)[keep], np.asarray(data["force"], float)[keep]
    t_end = float(np.max(np.asarray(data["time"], float)[segment == 1]))
    if ramp_start is None:  # the contact: the last approach sample below 2 % of the rise over the baseline
        approach = np.flatnonzero(np.asarray(data["segment"])[keep] == 1)
        f_app = f[approach]
        base = float(np.median(f_app[:max(3, f_app.size // 10)]))
        below = np.flatnonzero(f_app - base < 0.02 * (f_app[-1] - base))
        if not f_app[-1] > base or below.size == 0:
            raise ValueError(f"{source or 'the AFM curve'}: the force does not rise during the approach: no contact "
                             "to detect; give ramp_start")
        ramp_start = float(t[approach[below[-1]]])
    t0 = seconds(ramp_start, "s", "ramp_start")
    if not t0 < t_end:
        raise ValueError(f"ramp_start={t0:.4g} s: after the approach ends ({t_end:.4g} s)")
    if depth is None:
        if "tip position" not in data.columns:
            raise ValueError(f"{source or 'the AFM curve'}: no tip position to measure the depth from (the file lacks "
                             "the spring constant or the sensitivity); give the depth (e.g. --depth 1um)")
        tip, tt = np.asarray(data["tip position"], float)[keep], t
        depth = abs(float(np.interp(t_end, tt, tip) - np.interp(t0, tt, tip)))
    return indentation_recording_from_si(t, f, None, indenter=indenter, radius=radius, depth=depth,
                                         ramp_time=t_end - t0, ramp_start=t0, force_unit="nN", source=source)
