"""Creep recordings: the bead's displacement under a held force (magnetic tweezers, or a force-clamped trap).

A creep recording is a CSV (or tab- or semicolon-separated text) whose header names the columns and their units::

    time [s], displacement [nm], force [pN]      # force optional
    0.000, 0.0, 0.0
    ...

The force is a step raised over ``force_ramp`` from ``force_start`` and then held: magnetic tweezers set it from
their calibration, so it is given (``force="10 pN"``), or, when the file has a force column, read as the median of
the column over the hold.  Nondimensionalisation (as :mod:`ngcyto.recording`, with the time scale of the record
instead of a pulling speed): the unit of length is the bead diameter a; the unit of time is the duration T of the
record from the force's onset, so the model's speed is V = a/T and

* t* = (t − force_start)/T,   x* = x/a,   F* = F/(π a² c g),
* τ_ve = t_ve/T,   τ_pe = a²/(T c k)   (k the permeability, m²/(Pa s)),

with g the planar model's 2D-to-3D factor (1 for the axisymmetric sphere).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .recording import MIN_HOLD_POINTS, checked_samples, length_scale, quantity, read_columns, seconds


@dataclass(frozen=True)
class CreepRecording:
    """A measured creep curve in SI units (s, m, N) with the force protocol that produced it.

    time, displacement : samples (strictly increasing time; the bead's position along the force).
    diameter : the bead diameter a (m), the model's unit of length.
    force : the held force F (N), raised linearly over ``force_ramp`` (s) from ``force_start`` (s).
    force_record : the force column if the file had one (N), for reports.
    """

    time: np.ndarray
    displacement: np.ndarray
    diameter: float
    force: float
    force_ramp: float
    force_start: float = 0.0
    force_record: np.ndarray | None = None
    displacement_unit: str = "nm"
    source: str = ""

    def __post_init__(self) -> None:
        t, x = checked_samples(self.time, self.displacement, "displacement")
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "displacement", x)
        for name, v in (("diameter", self.diameter), ("force", self.force), ("force_ramp", self.force_ramp)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v!r}: must be positive and finite (SI units)")
        if not t[0] <= self.force_start < t[-1]:
            raise ValueError(f"force_start={self.force_start:g} s: outside the record [{t[0]:g}, {t[-1]:g}] s")
        if self.force_start + self.force_ramp >= t[-1]:
            raise ValueError(f"force_ramp={self.force_ramp:g} s: the force would still be rising at the end of the "
                             f"record ({t[-1]:g} s, onset {self.force_start:g} s)")
        if np.count_nonzero(t > self.force_start + self.force_ramp) < MIN_HOLD_POINTS:
            raise ValueError(f"fewer than {MIN_HOLD_POINTS} samples while the force is held (after "
                             f"{self.force_start + self.force_ramp:g} s)")

    # ------------------------------------------------------------------ scales
    @property
    def time_scale(self) -> float:
        """T (s): the record's duration from the force's onset, the model's unit of time."""
        return float(self.time[-1] - self.force_start)

    @property
    def nondimensional_time(self) -> np.ndarray:
        """t* = (t − force_start)/T."""
        return (self.time - self.force_start) / self.time_scale

    def nondimensional_force(self, stiffness: float, geometry_factor: float = 1.0) -> float:
        """F* = F/(π a² c g) for a stiffness c (Pa)."""
        return self.force / (math.pi * self.diameter ** 2 * stiffness * geometry_factor)

    def describe(self) -> str:
        return (f"{self.time.size} samples over {self.time[-1] - self.time[0]:.4g} s, bead diameter "
                f"{self.diameter * 1e6:.4g} um, force {self.force * 1e12:.4g} pN raised over {self.force_ramp:.3g} s "
                f"from t = {self.force_start:.4g} s" + (f" ({self.source})" if self.source else ""))


def creep_recording_from_si(t, displacement, *, diameter: float, force=None, force_ramp=None, force_start=0.0,
                            force_record=None, displacement_unit: str = "nm", source: str = "") -> CreepRecording:
    """A :class:`CreepRecording` from SI arrays (s, m; a force record in N) and the bead diameter (m).

    force : the held force (a quantity such as ``"10 pN"``, or newtons); without it, the median of ``force_record``
        over the hold (after force_start + force_ramp), which must then be given.
    force_ramp : the time the force takes to rise (a quantity or seconds); default: one sampling interval (the
        shortest rise the record can show).
    force_start : the force's onset (s).
    """
    t = np.asarray(t, float)
    start = float(force_start)
    ramp = (float(np.median(np.diff(t))) if t.size > 1 else 0.0) if force_ramp is None else \
        seconds(force_ramp, "s", "force_ramp")
    if force is not None:
        F = float(force) if isinstance(force, (int, float)) and not isinstance(force, bool) else \
            float(quantity(force, name="force", dimension="[force]").to("N").magnitude)
    elif force_record is not None:
        rec = np.asarray(force_record, float)
        held = rec[t > start + ramp]
        if held.size < MIN_HOLD_POINTS:
            raise ValueError(f"the force column has fewer than {MIN_HOLD_POINTS} samples after the ramp "
                             f"({start + ramp:g} s)")
        F = float(np.median(held))
        if not F > 0:
            raise ValueError(f"the force column's median over the hold is {F:.3g} N: expected a positive held force "
                             "(the force along the bead's displacement); give force= if the column means otherwise")
    else:
        raise ValueError("the held force is unknown: give force= (e.g. '10 pN') or a force column")
    return CreepRecording(time=t, displacement=np.asarray(displacement, float), diameter=float(diameter), force=F,
                          force_ramp=ramp, force_start=start,
                          force_record=None if force_record is None else np.asarray(force_record, float),
                          displacement_unit=displacement_unit, source=source)


def read_creep_recording(path: str | Path, *, diameter=None, radius=None, force=None, force_ramp=None,
                         force_start=0.0, time_unit: str | None = None, displacement_unit: str | None = None,
                         force_unit: str | None = None) -> CreepRecording:
    """Read a creep recording (module docstring): columns ``time`` and ``displacement`` (or ``x``, ``position``),
    optionally ``force``; separators and decimal commas as :func:`ngcyto.recording.read_recording`.

    diameter, radius : the bead size, exactly one (``"4.5 um"``, a pint Quantity, or metres).
    force, force_ramp, force_start : the force protocol (:func:`creep_recording_from_si`); numbers for
        ``force_ramp`` and ``force_start`` are in the file's time unit.
    """
    a = length_scale(diameter=diameter, radius=radius)  # checked before the file is read
    values, unit_of = read_columns(path, {"time": time_unit, "displacement": displacement_unit, "force": force_unit},
                                   required=("time", "displacement"), example="time [s], displacement [nm]")
    tu = unit_of["time"]
    start = seconds(force_start, tu, "force_start")
    ramp = None if force_ramp is None else seconds(force_ramp, tu, "force_ramp")
    return creep_recording_from_si(values["time"], values["displacement"], diameter=a, force=force, force_ramp=ramp,
                                   force_start=start, force_record=values.get("force"),
                                   displacement_unit=unit_of["displacement"], source=str(path))


def write_creep_recording(path: str | Path, time_s, displacement_m, force_n=None) -> Path:
    """Write a creep CSV: time in s, displacement in nm, optionally the force in pN."""
    cols = [np.asarray(time_s, float), np.asarray(displacement_m, float) * 1e9]
    header = "time [s],displacement [nm]"
    if force_n is not None:
        cols.append(np.asarray(force_n, float) * 1e12)
        header += ",force [pN]"
    path = Path(path)
    np.savetxt(path, np.column_stack(cols), delimiter=",", header=header, comments="", fmt="%.9g")
    return path
