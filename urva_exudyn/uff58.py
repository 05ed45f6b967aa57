"""UFF58 files decoded: the time responses of dataset 58, their common time axis and the node places.

A Universal File Format file (``*.uff``, ``*.unv``; ASCII or binary) is read
with ``pyuff``; :func:`read_uff58` keeps what a measured run needs and checks
it by these rules:

* every dataset 58 is one channel; its name is ID line 1 (``id1``), or
  ``node<rsp_node>`` when that is empty;
* function type (record 6) must be 1, a time response; the abscissa's
  specific data type (record 8) time (17) or unknown (0), in seconds;
  evenly spaced (record 7: ``abscissa_spacing`` 1, ``abscissa_min``,
  ``abscissa_inc``, a uniform grid as stored, 6 significant digits) or
  uneven with explicit abscissa values that lie on a uniform grid to
  their stored precision (ASCII E13.5: half a unit of the 6th
  significant digit; binary: half a float's spacing; or 1e-3 of a step,
  whichever is larger), then put on that grid as a CSV time column is
  (:func:`urva_exudyn.csvfile.check_time_axis`); all datasets of one
  file share one time axis (one clock), and no two share a name;
* the ordinate's specific data type (record 9) gives the quantity: 8
  displacement, 11 velocity, 12 acceleration; real data only;
* the response direction must be vertical: +Z (3) as is, -Z (-3) with the
  sign reversed so that positive is up;
* the ordinate units label (record 9, field 6) is kept as text; the
  dataset-164 length factor of the file and the node coordinates of a
  dataset 15 or 2411 (x along the track, y across) are kept as well.

Turning the channels into a measured run (units to SI, sensor places,
conditions from a side-car TOML) is :func:`urva_exudyn.measurement.read_uff`.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .csvfile import TIME_SPACING_TOLERANCE, check_time_axis, printed_quantum
from .errors import InputError

__all__ = ["UFF_SUFFIXES", "Uff58Channel", "Uff58File", "read_uff58"]

#: file suffixes read as UFF (any case)
UFF_SUFFIXES = (".uff", ".unv", ".uf")

#: UFF58 specific data type (records 8-9, field 1) -> quantity
_UFF_QUANTITIES = {8: "displacement", 11: "velocity", 12: "acceleration"}
_UFF_TIME_RESPONSE = 1
_UFF_TIME_ABSCISSA = (0, 17)  # unknown, time
_UFF_VERTICAL = {3: 1.0, -3: -1.0}  # response direction +Z / -Z -> sign to "up"


@dataclass(frozen=True)
class Uff58Channel:
    """One dataset 58: a vertical time response.

    Attributes
    ----------
    name : str
        ID line 1, or ``node<rsp_node>`` when that is empty.
    quantity : str
        "displacement", "velocity" or "acceleration" (record 9).
    unit_label : str
        The ordinate units label (record 9, field 6); "" when empty or ``NONE``.
    values : numpy.ndarray
        The samples in the file's units, sign reversed for a -Z direction
        (positive up).
    line : int or None
        The 1-based line of the dataset's header in the file.
    node : int
        The response node (``rsp_node``).
    """

    name: str
    quantity: str
    unit_label: str
    values: np.ndarray
    line: int | None
    node: int


@dataclass(frozen=True)
class Uff58File:
    """The dataset-58 channels of a UFF file and what the file says about them.

    Attributes
    ----------
    source : str
        The file's name, as errors quote it.
    time_s : numpy.ndarray
        The channels' common uniform time axis, s.
    channels : tuple of Uff58Channel
        In the order of the file.
    node_xy_m : dict of int to (float, float)
        Node number -> (x, y) of a dataset 15 or 2411, m.
    length_factor : float
        The dataset-164 length factor (SI = value / factor); 1 without one.
    """

    source: str
    time_s: np.ndarray
    channels: tuple[Uff58Channel, ...]
    node_xy_m: dict
    length_factor: float


def read_uff58(path: str | Path) -> Uff58File:
    """Read the dataset-58 time responses of a UFF file (rules in the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The UFF file.

    Returns
    -------
    Uff58File
        The channels on their common time axis, the node coordinates and the length factor.

    Raises
    ------
    InputError
        Naming the file and the dataset's line, when the file cannot be read
        by pyuff, holds no dataset 58, breaks one of the rules, or when the
        channels do not share one time axis or one name is used twice.
    """
    import pyuff

    path = Path(path)
    source = str(path)
    try:
        datasets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises bare Exceptions on malformed files
        raise InputError(f"cannot be read as a UFF file ({exc})", source=source) from None
    if isinstance(datasets, dict):
        datasets = [datasets]
    starts = _dataset_lines(path)
    line_of = (lambda k: starts[k] if k < len(starts) else None)
    length_factor, nodes = 1.0, {}
    for d in datasets:
        if d.get("type") == 164:
            length_factor = float(d.get("length", 1.0)) or 1.0
        elif d.get("type") in (15, 2411):
            for n, x, y in zip(d["node_nums"], d["x"], d["y"]):
                nodes[int(n)] = (float(x), float(y))
    decoded = [_channel(d, source, line_of(k)) for k, d in enumerate(datasets) if d.get("type") == 58]
    if not decoded:
        raise InputError("holds no dataset 58 (function at nodal DOF)", source=source)
    time_s = decoded[0][1]
    for channel, t in decoded:
        if t.shape != time_s.shape or np.abs(t - time_s).max() > TIME_SPACING_TOLERANCE * (time_s[1] - time_s[0]):
            raise InputError(f"dataset 58 of channel {channel.name!r} has another time axis than the first one: "
                             "the channels of one run share one clock", source=source, line=channel.line)
    channels = tuple(channel for channel, _ in decoded)
    names = [c.name for c in channels]
    for c in channels:
        if names.count(c.name) > 1:
            raise InputError("two datasets 58 have the same name (ID line 1)", source=source, line=c.line,
                             value=c.name)
    return Uff58File(source=source, time_s=time_s, channels=channels, node_xy_m=nodes,
                     length_factor=length_factor)


def _channel(d: Mapping, source: str, line: int | None) -> tuple[Uff58Channel, np.ndarray]:
    """One dataset 58 checked, and its time axis (s)."""
    name = str(d.get("id1", "")).strip()
    node = int(d.get("rsp_node", 0))
    if not name or name.upper() == "NONE":
        name = f"node{node}"

    def error(problem, value=None):
        return InputError(problem, source=source, line=line, field=f"dataset 58 {name!r}", value=value)

    if d.get("func_type") != _UFF_TIME_RESPONSE:
        raise error("function type (record 6) must be 1, a time response", d.get("func_type"))
    if d.get("abscissa_spec_data_type", 0) not in _UFF_TIME_ABSCISSA:
        raise error("abscissa (record 8) must be time (specific data type 17)", d.get("abscissa_spec_data_type"))
    quantity = _UFF_QUANTITIES.get(d.get("ordinate_spec_data_type"))
    if quantity is None:
        raise error("ordinate (record 9) must be displacement (8), velocity (11) or acceleration (12)",
                    d.get("ordinate_spec_data_type"))
    sign = _UFF_VERTICAL.get(d.get("rsp_dir"))
    if sign is None:
        raise error("response direction must be vertical, +Z (3) or -Z (-3): the model is the vertical plane",
                    d.get("rsp_dir"))
    data = np.asarray(d["data"])
    if np.iscomplexobj(data):
        raise error("has complex data: a time response is real")
    data = data.astype(float)
    if d.get("abscissa_spacing") == 1:  # record 7: start and increment, a uniform grid by construction
        time_s, quantum = float(d["abscissa_min"]) + float(d["abscissa_inc"]) * np.arange(len(data)), None
    else:
        time_s = np.asarray(d["x"], dtype=float)
        quantum = _abscissa_quantum(time_s, d)
    if len(data) < 4 or time_s.shape != data.shape:
        raise error(f"needs at least 4 samples and one abscissa per sample, has {len(data)}")
    bad = ~np.isfinite(data) | ~np.isfinite(time_s)
    if bad.any():
        raise error(f"not a finite number (NaN or inf) at sample {int(np.argmax(bad))}")
    time_s = check_time_axis(time_s, lambda problem, i: error(f"sample {i}: {problem}", float(time_s[i])),
                             quantum_s=quantum)
    label = str(d.get("ordinate_axis_units_lab", "")).strip()
    label = "" if label.upper() == "NONE" else label
    return Uff58Channel(name, quantity, label, sign * data, line, node), time_s


def _abscissa_quantum(time_s: np.ndarray, d: Mapping) -> np.ndarray:
    """Printing quantum of explicit (uneven) abscissa values, in s: ASCII files print them E13.5
    (6 significant digits), binary files store them as single or double floats."""
    if d.get("binary"):
        stored = time_s.astype(np.float32 if d.get("ord_data_type") in (2, 5) else float)
        return np.spacing(np.abs(stored)).astype(float)
    return printed_quantum([f"{t:.5e}" for t in time_s], time_s)


def _dataset_lines(path: Path) -> list[int]:
    """1-based line numbers of the dataset headers (the line after each opening ``-1``)."""
    lines = path.read_bytes().decode("latin-1").split("\n")
    starts, inside = [], False
    for number, line in enumerate(lines, start=1):
        if line.strip() == "-1":
            if not inside:
                starts.append(number + 1)
            inside = not inside
    return starts
