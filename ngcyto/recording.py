"""Optical-tweezers recordings: a force–time curve with units, and its nondimensional form.

A recording is a CSV with a header naming the columns and their units::

    time [s], force [pN], displacement [nm]      # displacement optional
    0.000, 0.02, 0.0
    ...

(``time (ms)`` works too; ``#`` lines are comments; tab- and semicolon-separated exports are read too, the latter
with decimal commas; LUMICKS Bluelake HDF5 files: :mod:`ngcyto.instruments`).  Units are parsed and converted by
`pint <https://pint.readthedocs.io>`_; a column without a unit is an error unless the unit is
given on the command line (``--time-unit`` …).  Without a displacement column the bead motion is a
ramp-and-hold given by ``speed`` and ``distance`` starting at ``ramp_start``.

Nondimensionalisation (paper Section 2 and Table 1): the model's unit of length is the bead
**diameter** a ("a circular bead of diameter a"; :data:`geometry.BEAD_DIAMETER` = 1 in model units,
:func:`length_scale` in metres), times are on a/V, stresses on the filament stiffness c:

* t* = (t − t_start) V / a,   Δx* = D / a,
* τ_ve = V t_ve / a,   τ_pe = V a / (c k),   τ_vis = V μ / (c a).

A bead size is given as a diameter or a radius (exactly one; the radius is converted to a = 2R here,
once).  The model force F* (Eqs. 42–43) is the force per unit bead surface in units of c, and it is turned
into a force by F = π a² c F* · g: the bead's surface area π a² times the mean traction.  For the planar model
(a cylinder per unit depth) g is a 2D-to-3D geometry factor that a 2D model cannot determine (paper Section 6.1;
g = 1 by default): relaxation times and the curve shape are quantitative, the absolute stiffness c carries 1/g.
For the axisymmetric model (a sphere) F* is the sphere's total force over c π a², so g = 1 exactly.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from geometry import BEAD_DIAMETER

from .extras import require

MIN_POINTS = 20
MIN_HOLD_POINTS = 5

COLUMN_ALIASES = {"time": ("time", "t"), "force": ("force", "f"), "displacement": ("displacement", "x", "position"),
                  "depth": ("depth", "indentation")}  # depth: an AFM indentation's (ngcyto.indentation_recording)


@lru_cache(maxsize=1)
def units():
    """The shared pint UnitRegistry (pint is the ``units`` extra)."""
    return require("pint").UnitRegistry()


def quantity(value, unit: str | None = None, *, name: str, dimension: str):
    """A pint Quantity from ``value`` (number + ``unit``, a string such as ``"1 um/s"``, or a Quantity),
    checked to have ``dimension`` (e.g. ``"[length]"``)."""
    ureg = units()
    import pint

    try:
        if isinstance(value, str):
            q = ureg.Quantity(value)
        elif isinstance(value, ureg.Quantity):
            q = value
        else:
            if unit is None:
                raise ValueError(f"{name}={value!r}: no unit; give e.g. '{value} {_example_unit(dimension)}'")
            q = ureg.Quantity(value, unit)
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError, AttributeError, TypeError) as exc:
        raise ValueError(f"{name}={value!r}: not a quantity with a unit ({exc})") from None
    if not q.check(dimension):
        shown = f"values in {q.units:~}" if getattr(q.magnitude, "ndim", 0) else f"{value!r}"
        raise ValueError(f"{name} ({shown}): expected a quantity of dimension {dimension}, got {q.dimensionality} "
                         f"(e.g. {_example_unit(dimension)})")
    return q


def length_scale(*, diameter=None, radius=None, name: str = "bead size") -> float:
    """The model's unit of length in metres: the bead diameter a (paper Section 2).

    Exactly one of ``diameter`` and ``radius`` (numbers in metres, quantity strings such as ``"1 um"``,
    or pint Quantities); a radius R gives a = 2R.  Divided by :data:`geometry.BEAD_DIAMETER` (the bead's
    diameter in model units, 1), so the geometry and the recording layer cannot disagree on the unit.
    """
    if (diameter is None) == (radius is None):
        given = "both" if diameter is not None else "neither"
        raise ValueError(f"{name}: give exactly one of diameter and radius (got {given})")
    value, what, factor = (diameter, "diameter", 1.0) if diameter is not None else (radius, "radius", 2.0)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        metres = float(value)
    else:
        metres = quantity(value, name=what, dimension="[length]").to("m").magnitude
    if not (math.isfinite(metres) and metres > 0):
        raise ValueError(f"{what}={value!r}: must be a positive finite length (SI: metres)")
    return factor * metres / BEAD_DIAMETER


def _example_unit(dimension: str) -> str:
    return {"[length]": "um", "[time]": "s", "[force]": "pN", "[length] / [time]": "um/s", "[pressure]": "Pa",
            "[pressure] * [time]": "Pa s", "[length] ** 4 / [force] / [time]": "um^4/(pN s)"}.get(dimension, "a unit")


def checked_samples(time, values, name: str) -> tuple[np.ndarray, np.ndarray]:
    """``time`` and the recorded ``values`` (named ``name``) as float arrays, checked: 1-D of one length, at least
    :data:`MIN_POINTS`, finite (the first bad sample named) and strictly increasing in time.  Shared by the force
    recording and the creep recording (:mod:`ngcyto.creep_recording`)."""
    t, v = np.asarray(time, float), np.asarray(values, float)
    if t.ndim != 1 or v.shape != t.shape:
        raise ValueError(f"time and {name} must be 1-D of equal length (got {t.shape} and {v.shape})")
    if t.size < MIN_POINTS:
        raise ValueError(f"recording has {t.size} points: at least {MIN_POINTS} are needed")
    for label, arr in (("time", t), (name, v)):
        bad = ~np.isfinite(arr)
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(f"{label} has {int(bad.sum())} non-finite value(s) (NaN/inf), first at sample {i + 1} "
                             "(counting from 1): remove or interpolate them")
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.argmax(dt <= 0))
        raise ValueError(f"time is not strictly increasing: sample {i + 2} (counting from 1, t={t[i + 1]:.6g} s) "
                         f"follows t={t[i]:.6g} s")
    return t, v


@dataclass(frozen=True)
class Recording:
    """A measured bead-pull curve in SI units (s, N, m) with the protocol that produced it.

    time, force : samples (strictly increasing time).
    diameter, speed, distance : bead diameter a (the model's unit of length), pulling speed V, travel D
        of the ramp (m, m/s, m).  :attr:`radius` is a / 2.
    ramp_start : time at which the ramp starts (s).
    force_unit : the unit the force was recorded in (used for reports and plots).
    displacement : the measured bead displacement (m) if the file had one.
    """

    time: np.ndarray
    force: np.ndarray
    diameter: float
    speed: float
    distance: float
    ramp_start: float = 0.0
    force_unit: str = "pN"
    displacement: np.ndarray | None = None
    source: str = ""

    def __post_init__(self) -> None:
        t, f = checked_samples(self.time, self.force, "force")
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "force", f)
        for name in ("diameter", "speed", "distance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v!r}: must be a positive finite number (SI units)")
        if not math.isfinite(self.ramp_start):
            raise ValueError(f"ramp_start={self.ramp_start!r}: must be finite")
        t_end_ramp = self.ramp_start + self.loading_duration
        if t[-1] <= t_end_ramp:
            raise ValueError(f"the curve has no hold phase: it ends at t={t[-1]:.4g} s, the ramp ends at "
                             f"t={t_end_ramp:.4g} s (ramp_start + distance/speed); a relaxation fit needs the hold")
        n_hold = int((t > t_end_ramp).sum())
        if n_hold < MIN_HOLD_POINTS:
            raise ValueError(f"the hold phase has {n_hold} sample(s): at least {MIN_HOLD_POINTS} are needed")
        if int(((t >= self.ramp_start) & (t <= t_end_ramp)).sum()) < 2:
            raise ValueError("the ramp (loading) phase has fewer than 2 samples: the loading slope is not measured")

    # ------------------------------------------------------------------ protocol
    @property
    def radius(self) -> float:
        """Bead radius a / 2 (m)."""
        return self.diameter / 2

    @property
    def length_scale(self) -> float:
        """The model's unit of length (m): the bead diameter (see :func:`length_scale`)."""
        return length_scale(diameter=self.diameter)

    @property
    def loading_duration(self) -> float:
        """D / V (s)."""
        return self.distance / self.speed

    @property
    def time_scale(self) -> float:
        """a / V (s): the model's unit of time (a the bead diameter)."""
        return self.length_scale / self.speed

    @property
    def nondimensional_time(self) -> np.ndarray:
        """t* = (t − t_start) V / a."""
        return (self.time - self.ramp_start) / self.time_scale

    def nondimensional_path(self, max_pairs: int = 400) -> tuple[tuple[float, float], ...]:
        """The measured bead path as a scene's ``trace`` ([t*, Δx*] pairs from [0, 0]; ``loading = "trace"``):
        the displacement record from the ramp start on, relative to its value there, clipped to Δx* ≥ 0 and
        thinned to at most ``max_pairs`` samples (evenly in time).  Needs a displacement record."""
        if self.displacement is None:
            raise ValueError("the recording has no displacement record: no measured path")
        t = self.nondimensional_time
        x = np.asarray(self.displacement, float) / self.length_scale
        x = x - np.interp(0.0, t, x)
        keep = t > 0
        t, x = t[keep], np.clip(x[keep], 0.0, None)
        if t.size > max_pairs - 1:
            idx = np.unique(np.linspace(0, t.size - 1, max_pairs - 1).round().astype(int))
            t, x = t[idx], x[idx]
        return ((0.0, 0.0),) + tuple(zip(t.tolist(), x.tolist()))

    @property
    def nondimensional_displacement(self) -> float:
        """Δx* = D / a (the scene's ``displacement``; a the bead diameter)."""
        return self.distance / self.length_scale

    @property
    def nondimensional_hold(self) -> float:
        """Duration of the hold in units of a/V (the scene's ``hold_time``)."""
        return float(self.nondimensional_time[-1]) - self.nondimensional_displacement

    def describe(self) -> str:
        ureg = units()
        a = ureg.Quantity(self.diameter, "m").to_compact()
        v = ureg.Quantity(self.speed, "m/s").to_compact()
        d = ureg.Quantity(self.distance, "m").to_compact()
        return (f"{self.time.size} samples over {self.time[-1] - self.time[0]:.4g} s; bead diameter {a:~.4g}, "
                f"speed {v:~.4g}, ramp {d:~.4g} in {self.loading_duration:.4g} s from t = {self.ramp_start:.4g} s")


def dimensional_parameters(*, speed: float, stiffness: float, tau_ve: float, tau_pe: float,
                           tau_vis: float | None = None, diameter=None, radius=None) -> dict[str, float]:
    """SI values of the nondimensional groups (Table 1): t_ve = τ_ve a / V (s), permeability
    k = V a / (c τ_pe) (m² / (Pa s)), pore-fluid viscosity μ = τ_vis c a / V (Pa s); a is the bead
    diameter (give ``diameter`` or ``radius``, see :func:`length_scale`)."""
    a = length_scale(diameter=diameter, radius=radius)
    out = dict(t_ve=tau_ve * a / speed, k=speed * a / (stiffness * tau_pe) if math.isfinite(tau_pe) else 0.0)
    if tau_vis is not None:
        out["mu"] = tau_vis * stiffness * a / speed
    return out


def nondimensional_parameters(*, speed: float, stiffness: float, t_ve: float, k: float,
                              mu: float | None = None, diameter=None, radius=None) -> dict[str, float]:
    """The inverse of :func:`dimensional_parameters`: τ_ve = V t_ve / a, τ_pe = V a / (c k), τ_vis = V μ / (c a),
    a the bead diameter."""
    a = length_scale(diameter=diameter, radius=radius)
    out = dict(tau_ve=speed * t_ve / a, tau_pe=speed * a / (stiffness * k) if k > 0 else math.inf)
    if mu is not None:
        out["tau_vis"] = speed * mu / (stiffness * a)
    return out


def force_scale(diameter: float, stiffness: float, geometry_factor: float = 1.0) -> float:
    """S in F = S F*: π a² c g with a the bead diameter (m) — the bead's surface area times c times the
    2D-to-3D factor g (newtons per unit of the model force, module docstring)."""
    return math.pi * diameter ** 2 * stiffness * geometry_factor


# ---------------------------------------------------------------------------- CSV
_HEADER = re.compile(r"^\s*([A-Za-z_][\w ]*?)\s*(?:[\[(]\s*(.*?)\s*[\])])?\s*$")


def parse_header(header: list[str], required: tuple[str, ...] = ("time", "force"),
                 example: str = "time [s], force [pN]") -> dict[str, tuple[int, str | None]]:
    """{"time": (column, unit or None), ...} from header cells like ``"time [ms]"``; each of ``required`` must be
    there (a creep recording needs time and displacement: :mod:`ngcyto.creep_recording`)."""
    found: dict[str, tuple[int, str | None]] = {}
    for i, cell in enumerate(header):
        m = _HEADER.match(cell)
        if not m:
            continue
        name, unit = m.group(1).strip().lower(), (m.group(2) or None)
        for key, aliases in COLUMN_ALIASES.items():
            if name in aliases and key not in found:
                found[key] = (i, unit)
    for key in required:
        if key not in found:
            raise ValueError(f"the header {header!r} has no {key!r} column (expected e.g. '{example}'; "
                             "columns separated by commas, tabs or semicolons)")
    return found


def read_recording(path: str | Path, *, diameter=None, radius=None, speed=None, distance=None, ramp_start=0.0,
                   time_unit: str | None = None, force_unit: str | None = None,
                   displacement_unit: str | None = None, trap_stiffness=None) -> Recording:
    """Read a delimited text recording (see the module docstring): comma-separated (CSV), tab-separated (the
    exports of commercial tweezers software, ``.txt``/``.tsv``) or semicolon-separated with decimal commas (a
    spreadsheet's CSV in many locales) — the separator is read from the header line.

    diameter, radius : the bead size, exactly one (``"1 um"``, a pint Quantity, or metres).
    speed, distance : quantities (``"0.5 um/s"``, ``"50 nm"``, pint Quantities).  With a
        displacement column, speed, distance and ramp start are measured from it (a given speed or
        distance must then agree within 5 %); without one, speed and distance are required.
    ramp_start : time the ramp starts (a quantity, or a number in the file's time unit).
    *_unit : units for columns whose header has none (a header unit takes precedence only if equal).
    trap_stiffness : the displacement column is the trap's position: bead = trap − F/k_trap.
    """
    a = length_scale(diameter=diameter, radius=radius)  # checked before the file is read
    values, unit_of = read_columns(path, {"time": time_unit, "force": force_unit, "displacement": displacement_unit},
                                   required=("time", "force"))
    if isinstance(ramp_start, (int, float)):
        t0 = units().Quantity(float(ramp_start), unit_of["time"]).to("s").magnitude
    else:
        t0 = quantity(ramp_start, name="ramp_start", dimension="[time]").to("s").magnitude
    return recording_from_si(values["time"], values["force"], values.get("displacement"), diameter=a, speed=speed,
                             distance=distance, ramp_start=t0, force_unit=unit_of["force"], source=str(path),
                             trap_stiffness=trap_stiffness)


#: the dimension and SI unit of every column a recording can have
COLUMN_DIMENSIONS = {"time": ("[time]", "s"), "force": ("[force]", "N"), "displacement": ("[length]", "m"),
                     "depth": ("[length]", "m")}


def read_columns(path: str | Path, given: dict[str, str | None], required: tuple[str, ...],
                 example: str = "time [s], force [pN]") -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The columns of a delimited recording in SI units and the unit each was written in: ``({"time": s, ...},
    {"time": "ms", ...})``.  ``given`` holds the units for columns whose header has none (``--time-unit`` …; a
    header unit takes precedence only if equal); ``required`` the columns that must be there."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"recording {str(path)!r}: no such file")
    # the kept lines with their line numbers in the file (counting from 1, comments and blank lines included)
    numbered = [(k + 1, ln) for k, ln in enumerate(path.read_text().splitlines())
                if ln.strip() and not ln.lstrip().startswith("#")]
    lines = [ln for _, ln in numbered]
    if not lines:
        raise ValueError(f"recording {str(path)!r} is empty")
    sep = _separator(lines[0])
    header = [c.strip() for c in lines[0].split(sep)]
    cols = parse_header(header, required, example)
    data = _table(path, numbered[1:], sep, header)
    values, unit_of = {}, {}
    for key, (i, unit) in cols.items():
        if key not in given and key not in required:
            continue  # a column this kind of recording does not read (a bead pull's file with a 'depth' column)
        dim, si = COLUMN_DIMENSIONS[key]
        u = unit or given.get(key)
        if unit and given.get(key) and units()(unit) != units()(given[key]):
            raise ValueError(f"column {key!r}: header unit {unit!r} contradicts --{key}-unit {given[key]!r}")
        if u is None:
            raise ValueError(f"column {key!r} has no unit: write '{key} [{_example_unit(dim)}]' in the header "
                             f"or pass the {key} unit (e.g. --{key}-unit {_example_unit(dim)})")
        q = quantity(data[:, i], u, name=f"column {key!r}", dimension=dim)
        values[key] = q.to(si).magnitude
        unit_of[key] = u
    return values, unit_of


_SEP_NAMES = {",": "commas", "\t": "tabs", ";": "semicolons"}


def _table(path: Path, rows_text: list[tuple[int, str]], sep: str, header: list[str]) -> np.ndarray:
    """The numbers of a delimited file's data rows (``(line number, text)`` pairs); every error names the row (the
    file's line) and the column, and a comma-separated file with decimal commas says so."""
    rows = []
    for line_no, ln in rows_text:
        cells = ln.split(sep)
        while len(cells) > len(header) and not cells[-1].strip():
            cells.pop()  # a trailing separator
        where = f"recording {str(path)!r}, line {line_no}"
        if len(cells) != len(header):
            hint = ""
            if sep == "," and len(cells) > len(header) and re.search(r"\d,\d", ln):
                hint = (" — the values look like decimal commas in a comma-separated file (e.g. '0,5' for 0.5): "
                        "export with decimal points, or separate the columns with semicolons or tabs")
            raise ValueError(f"{where}: {len(cells)} values where the header {header!r} has {len(header)} columns, "
                             f"separated by {_SEP_NAMES[sep]}{hint}")
        row = []
        for j, cell in enumerate(cells):
            x = cell.strip()
            if sep == ";":
                x = x.replace(",", ".")  # ';' files use decimal commas
            try:
                row.append(float(x) if x else np.nan)
            except ValueError:
                raise ValueError(f"{where}, column {j + 1} ({header[j]!r}): {cell.strip()!r} is not a number") from None
        rows.append(row)
    if not rows:
        raise ValueError(f"recording {str(path)!r}: a header and no data rows")
    return np.array(rows, float)


def _separator(header_line: str) -> str:
    """The column separator of a header line: a tab or a semicolon if the line has one, else a comma."""
    for sep in ("\t", ";"):
        if sep in header_line:
            return sep
    return ","


def recording_from_si(t, force, displacement=None, *, diameter: float, speed=None, distance=None,
                      ramp_start: float = 0.0, force_unit: str = "pN", source: str = "",
                      trap_stiffness=None) -> Recording:
    """A :class:`Recording` from SI arrays (s, N, m) and the bead diameter (m): with a displacement record the
    ramp's speed, travel and start are measured from it (a given speed or distance must agree within 5 %), else
    ``speed`` and ``distance`` (quantities) are required.  ``trap_stiffness`` (a quantity such as
    ``"0.2 pN/nm"``) says the displacement record is the *trap's*: the bead lags behind it by F/k_trap, so
    bead = trap − F/k_trap (trap compliance).  Shared by the text and the instrument readers."""
    t = np.asarray(t, float)
    disp = None if displacement is None else np.asarray(displacement, float)
    if trap_stiffness is not None:
        if disp is None:
            raise ValueError("trap_stiffness: there is no position record to correct (a displacement column or a "
                             "position channel)")
        k_trap = quantity(trap_stiffness, name="trap_stiffness", dimension="[force] / [length]").to("N/m").magnitude
        if not k_trap > 0:
            raise ValueError(f"trap_stiffness={trap_stiffness!r}: must be positive")
        disp = disp - np.asarray(force, float) / k_trap
    t0 = float(ramp_start)
    v = quantity(speed, name="speed", dimension="[length] / [time]").to("m/s").magnitude if speed is not None else None
    d = quantity(distance, name="distance", dimension="[length]").to("m").magnitude if distance is not None else None
    if disp is not None:
        v_m, d_m, t0 = ramp_from_displacement(t, disp)
        for name, given_v, measured in (("speed", v, v_m), ("distance", d, d_m)):
            if given_v is not None and abs(given_v - measured) > 0.05 * measured:
                raise ValueError(f"{name}={given_v:.4g} (SI) disagrees with the displacement column ({measured:.4g})")
        v, d = v_m, d_m
    if v is None or d is None:
        missing = [n for n, x in (("speed", v), ("distance", d)) if x is None]
        raise ValueError(f"no displacement column, so the ramp needs {' and '.join(missing)} (e.g. --speed 1um/s "
                         "--distance 100nm)")
    return Recording(time=t, force=np.asarray(force, float), diameter=diameter, speed=v, distance=d, ramp_start=t0,
                     force_unit=force_unit, displacement=disp, source=source)


def ramp_from_displacement(t: np.ndarray, x: np.ndarray) -> tuple[float, float, float]:
    """(speed, distance, ramp start) of a ramp-and-hold displacement record; raises if it is not one.

    The hold level is the median of the last quarter; the ramp is where x rises from 5 % to 95 % of
    it, and a straight line through that part gives the speed and the start.  The starting level is the first
    samples', then the median of the samples before the start the line gives (five or more): a record that starts
    with the ramp has no baseline, and none is taken from the ramp (issue 39: the first 5 % of the samples were).
    """
    raw = np.asarray(x, float)
    spacing = float(np.median(np.diff(t)))
    base = float(np.median(raw[:3]))
    for _ in range(3):
        x = raw - base
        D = float(np.median(x[-max(2, x.size // 4):]))
        if not D > 0:
            raise ValueError("the displacement column does not increase: expected a ramp to a hold at positive "
                             "displacement")
        ramp = (x > 0.05 * D) & (x < 0.95 * D)
        if ramp.sum() < 2:
            raise ValueError("the displacement column has fewer than 2 samples on its ramp (5–95 % of the travel)")
        slope, icpt = np.polyfit(t[ramp], x[ramp], 1)
        if slope <= 0:
            raise ValueError("the displacement ramp does not rise")
        before = raw[t < -icpt / slope - 2 * spacing]
        if before.size >= 5:
            base = float(np.median(before))
        elif abs(slope * t[0] + icpt) > 1e-12 * D:
            base += float(slope * t[0] + icpt)  # no baseline: the ramp starts at the first sample, on its line
        else:
            break
    resid = x[ramp] - (slope * t[ramp] + icpt)
    if np.abs(resid).max() > 0.1 * D:
        raise ValueError("the displacement ramp is not at constant speed (deviates > 10 % of the travel from a line); "
                         "the model prescribes a constant-speed ramp")
    hold = t > (D - icpt) / slope
    if hold.any() and np.abs(x[hold] - D).max() > 0.1 * D:
        raise ValueError("the displacement does not hold after the ramp (varies > 10 % of the travel)")
    return float(slope), D, float(-icpt / slope)


def write_columns(path: str | Path, columns: list[tuple[str, object]]) -> Path:
    """Write a CSV of ``(header cell, values)`` columns (``"time [s]"``, …), as the readers here read them."""
    path = Path(path)
    np.savetxt(path, np.column_stack([np.asarray(v, float) for _, v in columns]), delimiter=",",
               header=",".join(h for h, _ in columns), comments="", fmt="%.9g")
    return path


def seconds(value, time_unit: str, name: str) -> float:
    """A time in seconds from a quantity, or from a number (or a number's text, as a command line gives it) in
    ``time_unit``."""
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            pass
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(units().Quantity(float(value), time_unit).to("s").magnitude)
    return float(quantity(value, name=name, dimension="[time]").to("s").magnitude)


def write_recording(path: str | Path, time_s, force, force_unit: str = "pN", displacement_m=None) -> Path:
    """Write a CSV recording (time in s, force in ``force_unit``, optional displacement in nm)."""
    cols = [("time [s]", time_s), (f"force [{force_unit}]", force)]
    if displacement_m is not None:
        cols.append(("displacement [nm]", np.asarray(displacement_m, float) * 1e9))
    return write_columns(path, cols)
