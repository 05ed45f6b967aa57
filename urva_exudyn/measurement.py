"""Measured data: the measurement folder format, UFF58 files as runs, and their map onto the model.

A *measurement* is a folder with one or more *runs*.  A run is a folder with

* ``measurement.toml``: a ``[conditions]`` table (the keys of
  :class:`urva_exudyn.scenario.Conditions`, applied onto the base scenario's
  conditions; keys not given keep the base values) and one ``[[sensor]]``
  table per sensor: ``name``, ``quantity`` (``acceleration`` | ``velocity`` |
  ``displacement``), either ``body`` (a vehicle body name) or ``x_m`` and
  ``y_m`` (a point on the ground surface), and ``unit`` (optional; the SI
  unit of the quantity when absent; see :data:`UNITS` for the accepted
  alternatives, e.g. ``"g"``, ``"mm/s"``, ``"um"``);
* ``signals.csv``: a header line naming ``time_s`` and one column per
  sensor (named exactly as the sensor, in the sensor's ``unit``), then one
  line per sample.  It follows the project's CSV rules
  (:mod:`urva_exudyn.csvfile`): columns in any order, a column without a
  ``[[sensor]]`` ignored with a warning naming it, a byte-order mark and CRLF
  line ends accepted; the time may be printed rounded (a 4096 Hz logger's
  microseconds): the record is put on the uniform grid fitted to it.

A folder that itself holds the two files is a single run.  UFF files
(``*.uff``, ``*.unv``; dataset 58, ASCII or binary, decoded by
:mod:`urva_exudyn.uff58`) are runs too: see :func:`read_uff`.

Conventions: positions along the track (``step_position_m``, a
sensor's ``x_m``) are measured from a sleeper, so sleepers lie at whole
multiples of the spacing; ``y_m`` is the distance from the track
centreline; vertical quantities point up; accelerations are dynamic (zero at
rest, no 1 g offset).  Every signal is converted to SI on reading.
:func:`scenario_for_run` maps a run onto the model: its conditions, and its
ground sensors as the receivers (the model lays its own track around the
step, on the same sleeper grid).

Every problem is an :class:`~urva_exudyn.errors.InputError` that names the
file and, where there is one, the line.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .csvfile import read_csv
from .errors import InputError
from .files import atomic_output_dir, atomic_write_text, write_csv
from .scenario import Conditions, Receiver, conditions_from_table, off_track_problem
from .tomlio import Table
from .uff58 import UFF_SUFFIXES, Uff58Channel, read_uff58

__all__ = [
    "QUANTITIES", "SI_UNITS", "STANDARD_GRAVITY_M_S2", "UNITS", "RUN_TOML", "RUN_CSV",
    "Sensor", "Run", "Measurement", "read_measurement", "read", "read_uff", "write_measurement",
    "scenario_for_run",
]

#: the quantities a sensor may measure
QUANTITIES = ("acceleration", "velocity", "displacement")

#: SI unit of each quantity (the unit written by :func:`write_measurement`)
SI_UNITS = {"acceleration": "m/s^2", "velocity": "m/s", "displacement": "m"}

#: standard acceleration of gravity, m/s^2 (the factor of the unit ``g``)
STANDARD_GRAVITY_M_S2 = 9.80665

#: accepted unit spellings per quantity -> factor to SI (SI value = factor * value)
UNITS: dict[str, dict[str, float]] = {
    "acceleration": {"m/s^2": 1.0, "m/s2": 1.0, "m/s**2": 1.0, "m/s²": 1.0, "m s^-2": 1.0,
                     "mm/s^2": 1e-3, "mm/s2": 1e-3, "cm/s^2": 1e-2, "cm/s2": 1e-2,
                     "g": STANDARD_GRAVITY_M_S2, "g_n": STANDARD_GRAVITY_M_S2},
    "velocity": {"m/s": 1.0, "m s^-1": 1.0, "mm/s": 1e-3, "cm/s": 1e-2, "um/s": 1e-6, "µm/s": 1e-6,
                 "μm/s": 1e-6, "nm/s": 1e-9, "in/s": 0.0254},
    "displacement": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "um": 1e-6, "µm": 1e-6, "μm": 1e-6,
                     "nm": 1e-9, "in": 0.0254},
}

#: the two files of a run folder
RUN_TOML = "measurement.toml"
RUN_CSV = "signals.csv"


def _unit_factor(quantity: str, unit: str, make_error) -> float:
    """The factor that takes a value in ``unit`` to SI for ``quantity``; unknown units raise
    ``make_error(problem)``."""
    table = UNITS[quantity]
    key = unit.strip()
    if key in table:
        return table[key]
    lowered = {k.lower(): v for k, v in table.items()}
    if key.lower() in lowered:
        return lowered[key.lower()]
    raise make_error(f"unknown unit for {quantity} (allowed: {', '.join(table)})")


@dataclass(frozen=True)
class Sensor:
    """One measured channel: what it measures and where.

    Exactly one of ``body`` (a vehicle body, e.g. ``"motor_wheel"``) and the
    ground point (``x_m`` along the track from a sleeper, same origin as
    ``step_position_m``; ``y_m`` from the track centreline) is given.
    ``unit`` is the unit of the file; the run's signals are in SI.

    Attributes
    ----------
    name : str
        The channel's name (its column in ``signals.csv``).
    quantity : str
        ``"acceleration"``, ``"velocity"`` or ``"displacement"`` (vertical, up).
    unit : str
        The unit of the values in the file (e.g. ``"m/s^2"``, ``"mm/s"``, ``"g"``).
    body : str or None
        The vehicle body it is fixed on, or None for a ground sensor.
    x_m, y_m : float or None
        A ground sensor's place: along the track from a sleeper, and from the
        track centreline, in m (None for a body sensor).
    source : str
        The file it was read from (for messages).
    line : int or None
        The line of its ``[[sensor]]`` table's ``name`` in that file.
    entry : str
        Its table in the file, e.g. ``"sensor[1]"``.
    on_ground : bool
        True for a ground sensor (no ``body``).
    """

    name: str
    quantity: str
    unit: str
    body: str | None = None
    x_m: float | None = None
    y_m: float | None = None
    source: str = field(default="", compare=False)
    line: int | None = field(default=None, compare=False)
    entry: str = field(default="sensor", compare=False)  # its table in the file, e.g. "sensor[1]"

    @property
    def on_ground(self) -> bool:
        """True for a ground sensor (no ``body``)."""
        return self.body is None


@dataclass(frozen=True)
class Run:
    """One pass-by as measured: conditions (applied onto the base), sensors, SI signals.

    Attributes
    ----------
    name : str
        The run's name (its folder or UFF file stem).
    folder : pathlib.Path
        Where it was read from.
    conditions : Conditions
        Speed, tyre stiffness, step and wheel radius of the run, in SI units.
    sensors : tuple of Sensor
        Its channels, in the file's order.
    time_s : numpy.ndarray
        The common uniform time axis, in s.
    signals : Mapping of str to numpy.ndarray
        Sensor name -> values in the SI unit of its quantity (m/s^2, m/s, m).
    rate_hz : float
        Sample rate, in Hz.
    duration_s : float
        Last time minus first time, in s.
    """

    name: str
    folder: Path
    conditions: Conditions
    sensors: tuple[Sensor, ...]
    time_s: np.ndarray
    signals: Mapping[str, np.ndarray]

    @property
    def rate_hz(self) -> float:
        """Sample rate from the first and last sample, in Hz (the readers put the time axis on a
        uniform grid)."""
        return (len(self.time_s) - 1) / float(self.time_s[-1] - self.time_s[0])

    @property
    def duration_s(self) -> float:
        """Last time minus first time, in s."""
        return float(self.time_s[-1] - self.time_s[0])

    def sensor(self, name: str) -> Sensor:
        """The sensor called ``name``.

        Parameters
        ----------
        name : str
            A sensor name.

        Returns
        -------
        Sensor
            That sensor.

        Raises
        ------
        KeyError
            When the run has no such sensor.
        """
        for s in self.sensors:
            if s.name == name:
                return s
        raise KeyError(name)


@dataclass(frozen=True)
class Measurement:
    """A measurement campaign: one or more runs.

    Attributes
    ----------
    source : pathlib.Path
        The folder or UFF file it was read from.
    runs : tuple of Run
        Its runs, in sorted order of their names.
    """

    source: Path
    runs: tuple[Run, ...]

    def run(self, name: str) -> Run:
        """The run called ``name``.

        Parameters
        ----------
        name : str
            A run name.

        Returns
        -------
        Run
            That run.

        Raises
        ------
        KeyError
            When the measurement has no such run.
        """
        for r in self.runs:
            if r.name == name:
                return r
        raise KeyError(name)


# ---------------------------------------------------------------------------
# reading


def read_measurement(path: str | Path, *, base_conditions: Conditions | None = None) -> Measurement:
    """Read a measurement: a folder of runs, a single run folder, or a UFF58 file.

    ``base_conditions`` (usually the base scenario's ``conditions``) supplies
    every condition a run does not give (default:
    :class:`~urva_exudyn.scenario.Conditions`'s defaults).  A folder that
    holds ``measurement.toml`` and ``signals.csv`` is one run; otherwise each
    sub-folder holding them and each UFF file in the folder is a run (named by
    the folder or the file stem), in sorted order.  ``measurement.toml`` or
    ``signals.csv`` given as the path stand for their folder.

    Parameters
    ----------
    path : str or pathlib.Path
        A folder of runs, a run folder, one of its two files, or a UFF file.
    base_conditions : Conditions, optional
        The conditions a run does not give.

    Returns
    -------
    Measurement
        The runs, signals converted to SI.

    Raises
    ------
    InputError
        Naming the file and line: a path that is none of the above, a folder
        without runs, a run folder with only one of its two files, two runs
        of the same name, or any problem of a run's files (see the module
        docstring and :func:`read_uff`).
    """
    path = Path(path)
    base = base_conditions or Conditions()
    if path.is_file():
        if path.suffix.lower() in UFF_SUFFIXES:
            return Measurement(path, (read_uff(path, base_conditions=base),))
        if path.name in (RUN_TOML, RUN_CSV):
            path = path.parent
        else:
            raise InputError(f"is neither a measurement folder, a {RUN_TOML} nor a UFF file "
                             f"({', '.join(UFF_SUFFIXES)})", source=str(path))
    if not path.is_dir():
        raise InputError("measurement not found (a folder of runs, a run folder or a UFF file)",
                         source=str(path))
    if _is_run_folder(path):
        return Measurement(path, (_read_run_folder(path, base_conditions=base),))
    runs: list[Run] = []
    for item in sorted(path.iterdir()):
        if item.name.startswith("."):
            continue
        if item.is_dir() and _is_run_folder(item):
            runs.append(_read_run_folder(item, base_conditions=base))
        elif item.is_file() and item.suffix.lower() in UFF_SUFFIXES:
            runs.append(read_uff(item, base_conditions=base))
    if not runs:
        raise InputError(f"holds no run: a run is a folder with {RUN_TOML} and {RUN_CSV}, or a UFF file",
                         source=str(path))
    names = [r.name for r in runs]
    for name in names:
        if names.count(name) > 1:
            raise InputError("two runs have the same name (a folder and a UFF file?)", source=str(path),
                             value=name)
    return Measurement(path, tuple(runs))


#: ObsPy-style alias: one ``read`` that dispatches to the reader of each format
read = read_measurement


def _is_run_folder(folder: Path) -> bool:
    has_toml, has_csv = (folder / RUN_TOML).is_file(), (folder / RUN_CSV).is_file()
    if has_toml != has_csv:
        missing = RUN_CSV if has_toml else RUN_TOML
        raise InputError(f"a run folder needs both {RUN_TOML} and {RUN_CSV}; {missing} is missing",
                         source=str(folder))
    return has_toml


def _read_run_folder(folder: str | Path, *, base_conditions: Conditions | None = None) -> Run:
    """Read one run folder (``measurement.toml`` + ``signals.csv``)."""
    folder = Path(folder)
    toml_path, csv_path = folder / RUN_TOML, folder / RUN_CSV
    root = Table.from_file(toml_path)
    conditions = conditions_from_table(root.table("conditions"), base_conditions or Conditions())
    sensor_tables = root.tables("sensor")
    root.finish()
    if not sensor_tables:
        raise root.error(None, "has no [[sensor]] table: every column of signals.csv needs one")
    sensors = _sensors_from_tables(sensor_tables, placement_only=False)
    table = read_csv(csv_path, "time_s,<sensor name>,...")
    table.require(["time_s"], "time_s, then one column per [[sensor]]")
    for s in sensors:
        if s.name not in table.names:
            columns = [n for n in table.names if n != "time_s"]
            raise InputError(f"sensor has no column in {csv_path} (its columns: {', '.join(columns) or 'none'})",
                             source=s.source, line=s.line, field=f"{s.entry}.name", value=s.name)
    table.warn_unused(["time_s", *(s.name for s in sensors)], f"columns without a [[sensor]] in {toml_path}")
    if len(table) < 4:
        raise InputError(f"needs at least 4 samples, has {len(table)}", source=str(csv_path))
    signals = {}
    for s in sensors:
        factor = _unit_factor(s.quantity, s.unit, lambda p: InputError(p, source=s.source, line=s.line))
        signals[s.name] = table.numbers(s.name) * factor
    time_s = table.time_axis("time_s")
    run = Run(name=folder.resolve().name, folder=folder, conditions=conditions, sensors=sensors,
              time_s=time_s, signals=signals)
    _check_dynamic(run)
    return run


def _sensors_from_tables(tables: list[Table], *, placement_only: bool) -> tuple[Sensor, ...]:
    """Sensors of ``[[sensor]]`` tables.  ``placement_only``: UFF side-car tables, which give
    name and place only (quantity and unit come from the UFF file)."""
    sensors: list[Sensor] = []
    seen: dict[str, int] = {}
    for t in tables:
        name = t.string("name")
        if not name or name == "time_s" or "," in name or name != name.strip():
            raise t.error("name", "must be a non-empty name without commas or surrounding spaces, "
                                  "and not time_s", name)
        if name in seen:
            raise t.error("name", f"duplicate sensor name (already used by sensor[{seen[name]}])", name)
        seen[name] = len(sensors)
        if placement_only:
            quantity, unit = "", ""
        else:
            quantity = t.string("quantity", choices=QUANTITIES)
            unit = t.string("unit", SI_UNITS[quantity])
            _unit_factor(quantity, unit, lambda p: t.error("unit", p, unit))
        has_body, has_x, has_y = t.has("body"), t.has("x_m"), t.has("y_m")
        if has_body and (has_x or has_y):
            raise t.error("body", "give either body or x_m and y_m, not both", t.raw("body"))
        if not has_body and not (has_x and has_y):
            given = "x_m" if has_x else ("y_m" if has_y else None)
            raise t.error(given, "needs both x_m and y_m (a point on the ground surface), or body "
                                 "(a vehicle body)")
        body = x = y = None
        if has_body:
            body = t.string("body")
            if not body:
                raise t.error("body", "must be a non-empty vehicle body name", body)
        else:
            x, y = t.number("x_m"), t.number("y_m")
        line = t.line_of("name") or t.header_line + 1 or None
        t.finish()
        sensors.append(Sensor(name=name, quantity=quantity, unit=unit, body=body, x_m=x, y_m=y,
                              source=t.source, line=line, entry=t.path))
    return tuple(sensors)


def _check_dynamic(run: Run) -> None:
    """Accelerations are dynamic: an acceleration whose quiet lead-in (the first
    10 % of the record) sits at +-1 g within 2 % carries the static offset -- an error."""
    for s in run.sensors:
        if s.quantity != "acceleration":
            continue
        lead = run.signals[s.name][: max(1, len(run.time_s) // 10)]
        level = float(np.median(lead))
        if abs(abs(level) - STANDARD_GRAVITY_M_S2) < 0.02 * STANDARD_GRAVITY_M_S2:
            raise InputError(f"acceleration sits at {level:.4g} m/s^2 before the event: accelerations are "
                             "dynamic (zero at rest), subtract the 1 g offset", source=s.source, line=s.line,
                             field=f"{s.entry}.name", value=s.name)


# ---------------------------------------------------------------------------
# UFF58 files as runs (the file itself is decoded by uff58.py)


def read_uff(path: str | Path, *, base_conditions: Conditions | None = None) -> Run:
    """Read a UFF file of dataset-58 time responses as one run.

    Mapping (documented choice):

    * every dataset 58 is one sensor, read and checked by
      :func:`urva_exudyn.uff58.read_uff58` (time responses, vertical, one
      shared uniform time axis, positive up);
    * units: the ordinate units label (record 9, field 6, e.g. ``mm/s``,
      ``g``) read with :data:`UNITS`; when it is empty or ``NONE``, the
      dataset-164 length factor of the file divides the values (UFF: SI =
      value / factor); without either, SI is assumed;
    * conditions and sensor places come from a side-car TOML, not from header
      text (free text has no reliable syntax): ``<stem>.toml`` beside the
      file, or ``measurement.toml`` when the folder holds only this UFF
      file.  It has ``[conditions]`` and optional ``[[sensor]]`` tables with
      ``name`` and either ``body`` or ``x_m`` + ``y_m`` (no quantity or unit:
      those are the UFF's).  A channel without such a table is placed on the
      ground at its response node's coordinates (dataset 15 or 2411: x along
      the track, y across); a channel with neither is an error.

    Parameters
    ----------
    path : str or pathlib.Path
        The UFF file.
    base_conditions : Conditions, optional
        The conditions the side-car does not give (all of them without a side-car).

    Returns
    -------
    Run
        One run named by the file stem, signals in SI, positive up.

    Raises
    ------
    InputError
        Naming the file and the dataset's line, when the file cannot be read
        by pyuff, holds no dataset 58, breaks one of the rules above, or when
        the channels do not share one time axis or one name is used twice.
    """
    path = Path(path)
    source = str(path)
    record = read_uff58(path)
    names = [c.name for c in record.channels]
    units = [_uff_unit(c, record.length_factor, source) for c in record.channels]
    sidecar = _uff_sidecar(path)
    base = base_conditions or Conditions()
    placements: dict[str, Sensor] = {}
    if sidecar is not None:
        root = Table.from_file(sidecar)
        conditions = conditions_from_table(root.table("conditions"), base)
        for s in _sensors_from_tables(root.tables("sensor"), placement_only=True):
            if s.name not in names:
                raise InputError(f"sensor has no dataset 58 in {path.name} (its channels: {', '.join(names)})",
                                 source=s.source, line=s.line, field=f"{s.entry}.name", value=s.name)
            placements[s.name] = s
        root.finish()
    else:
        conditions = base
    sensors, signals = [], {}
    for channel, (unit, factor) in zip(record.channels, units):
        name, line = channel.name, channel.line
        place = placements.get(name)
        if place is not None:
            sensor = Sensor(name, channel.quantity, unit, place.body, place.x_m, place.y_m, place.source,
                            place.line, place.entry)
        elif channel.node in record.node_xy_m:
            x_m, y_m = record.node_xy_m[channel.node]
            sensor = Sensor(name, channel.quantity, unit, None, x_m, y_m, source, line, f"dataset 58 {name!r}")
        else:
            raise InputError(f"channel has no place: give a [[sensor]] with name = {name!r} and body or "
                             f"x_m, y_m in a side-car {path.stem}.toml, or node {channel.node}'s coordinates in a "
                             "dataset 15/2411", source=source, line=line, value=name)
        sensors.append(sensor)
        signals[name] = factor * channel.values
    run = Run(name=path.stem, folder=path.parent, conditions=conditions, sensors=tuple(sensors),
              time_s=record.time_s, signals=signals)
    _check_dynamic(run)
    return run


def _uff_unit(channel: Uff58Channel, length_factor: float, source: str) -> tuple[str, float]:
    """(unit, factor to SI) of a dataset 58: its ordinate units label read with :data:`UNITS`, or
    without one the file's dataset-164 length factor (SI = value / factor)."""
    label = channel.unit_label
    if label:
        return label, _unit_factor(channel.quantity, label, lambda problem: InputError(
            problem, source=source, line=channel.line, field=f"dataset 58 {channel.name!r}", value=label))
    si = SI_UNITS[channel.quantity]
    return (si if length_factor == 1.0 else f"{si}*{length_factor:g}"), 1.0 / length_factor


def _uff_sidecar(path: Path) -> Path | None:
    own = path.with_suffix(".toml")
    if own.is_file():
        return own
    shared = path.parent / RUN_TOML
    if shared.is_file():
        others = [p for p in path.parent.iterdir() if p.suffix.lower() in UFF_SUFFIXES]
        if len(others) == 1:
            return shared
        raise InputError(f"{RUN_TOML} is ambiguous beside several UFF files: name the side-car "
                         f"{own.name}", source=str(shared))
    return None


# ---------------------------------------------------------------------------
# writing


def write_measurement(folder: str | Path, run: Run) -> None:
    """Write one run as a run folder (``measurement.toml`` + ``signals.csv``, SI units), atomically.

    Every condition is written (so the run reads back the same whatever the
    base scenario); signals are written in SI, so each sensor's unit becomes
    the SI unit of its quantity.  ``folder`` is written through
    :func:`~urva_exudyn.files.atomic_output_dir`: nothing half-written.

    Parameters
    ----------
    folder : str or pathlib.Path
        The run folder to write (created if needed).
    run : Run
        The run.

    Raises
    ------
    ValueError
        When a condition or a ground sensor's place is not a finite number.
    """
    lines = ["# one measured run (urva-exudyn measurement format); SI units", "", "[conditions]"]
    for key, value in vars(run.conditions).items():
        lines.append(f"{key} = {_toml_number(value)}")
    for s in run.sensors:
        lines += ["", "[[sensor]]", f"name = {_toml_string(s.name)}", f"quantity = {_toml_string(s.quantity)}"]
        if s.body is not None:
            lines.append(f"body = {_toml_string(s.body)}")
        else:
            lines += [f"x_m = {_toml_number(s.x_m)}", f"y_m = {_toml_number(s.y_m)}"]
        lines.append(f"unit = {_toml_string(SI_UNITS[s.quantity])}")
    columns = {"time_s": np.asarray(run.time_s, dtype=float)}
    for s in run.sensors:
        columns[s.name] = np.asarray(run.signals[s.name], dtype=float)
    with atomic_output_dir(folder) as staging:
        atomic_write_text(staging / RUN_TOML, "\n".join(lines) + "\n")
        write_csv(staging / RUN_CSV, columns)


def _toml_number(value: float) -> str:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"cannot write a non-finite number to TOML: {value}")
    return repr(value)


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def scenario_for_run(scenario, run: Run):
    """The base scenario with a run's conditions and its ground sensors as the receivers.

    The model's track lies on the same sleeper grid as the site's (positions
    measured from a sleeper) and the model lays its sleepers around
    ``step_position_m``, so the step keeps its place in the bay
    and each ground sensor keeps its offset from the
    step: the receivers are at the sensors' ``x_m``, ``y_m``.  Read the run with
    ``base_conditions=scenario.conditions`` so that the conditions it does not
    give are the scenario's.  Sensors on a body the vehicle lacks, and ground
    sensors on the track (within half a sleeper length of the centreline), are
    errors naming the sensor's line.

    Parameters
    ----------
    scenario : Scenario
        The base scenario.
    run : Run
        The measured run.

    Returns
    -------
    Scenario
        ``scenario`` with the run's conditions and one receiver per ground
        sensor (named as the sensor, at its ``x_m``, ``y_m`` in m); the
        scenario's own receivers are replaced.

    Raises
    ------
    InputError
        For a sensor on a body the vehicle lacks, or a ground sensor on the track.
    """
    body_names = {b.name for b in scenario.vehicle.bodies}
    receivers = []
    for s in run.sensors:
        if not s.on_ground:
            if s.body not in body_names:
                raise InputError(f"unknown vehicle body (the vehicle has: {', '.join(sorted(body_names))})",
                                 source=s.source, line=s.line, field=f"{s.entry}.body", value=s.body)
            continue
        problem = off_track_problem(scenario.track, s.y_m)
        if problem:
            raise InputError(problem, source=s.source, line=s.line, field=f"{s.entry}.y_m", value=s.y_m)
        receivers.append(Receiver(s.name, s.x_m, s.y_m))
    return dataclasses.replace(scenario, conditions=run.conditions, receivers=tuple(receivers))
