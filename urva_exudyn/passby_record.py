"""The record of a pass-by, no Exudyn: :class:`PassBy` and its parts, and putting segment samples on one time grid."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .track_data import Track

__all__ = ["WheelRecord", "RailHistory", "PassBy", "uniform_samples", "uniform_bodies", "join_solution_files"]


# ---------------------------------------------------------------------------
# The record
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class WheelRecord:
    """Contact history of one wheel (on the record's time grid).

    Attributes
    ----------
    name : str
        The contact body.
    x_start_m : float
        Wheel-centre x at t = 0, in m.
    hertz_constant : float
        C_H, in N/m^1.5.
    static_load_n : float
        Static wheel load, in N.
    force_n, penetration_m, rail_deflection_m : numpy.ndarray
        Contact force (N, >= 0), interpenetration (m, > 0 in contact) and the
        rail's deflection under the wheel (m, up +).
    """

    name: str
    x_start_m: float
    hertz_constant: float
    static_load_n: float
    force_n: np.ndarray
    penetration_m: np.ndarray
    rail_deflection_m: np.ndarray

    @property
    def in_contact(self) -> np.ndarray:
        """True where the wheel touches the rail."""
        return self.penetration_m > 0


@dataclass(frozen=True)
class RailHistory:
    """Vertical deflection of every rail node, one frame every ``simulation.solution_period_s``.

    ``deflection_m[k, i]`` is the displacement (m, up positive, gravity
    included) of the node at ``node_x_m[i]`` at ``time_s[k]``, ``slope[k, i]``
    the rail's slope there (the element's cubic Hermite shape in between,
    :func:`urva_exudyn.track.hermite_shape`); frame 0 is the
    static equilibrium.  The frames are the ends of the first time steps at or
    after each multiple of the period, so their times are those of the
    solution file.  With a track window, the nodes outside the window are at
    the unloaded static state of the full track.

    Attributes
    ----------
    time_s : numpy.ndarray
        (n_frames,) frame times, in s.
    node_x_m : numpy.ndarray
        (n_nodes,) node positions, in m.
    deflection_m, slope : numpy.ndarray
        (n_frames, n_nodes) displacement (m) and slope dy/dx.
    """

    time_s: np.ndarray        # (n_frames,)
    node_x_m: np.ndarray      # (n_nodes,)
    deflection_m: np.ndarray  # (n_frames, n_nodes)
    slope: np.ndarray         # (n_frames, n_nodes): dy/dx, for the Hermite shape between the nodes


@dataclass(frozen=True)
class PassBy:
    """Everything a pass-by produced (SI units, vertical up, accelerations dynamic).

    Attributes
    ----------
    time_s : numpy.ndarray
        The record's time grid (the fine step), in s.
    speed_m_s : float
        Vehicle speed, in m/s.
    bodies : dict
        Body name -> ``urva_exudyn.vehicle_build.BodySignals`` (m/s^2, m/s, m).
    wheels : tuple of WheelRecord
        The contact wheels.
    sleeper_x_m : numpy.ndarray
        (n_sleepers,) sleeper positions of the full track, in m.
    sleeper_force_n : numpy.ndarray
        (n_sleepers, n_t) force on the ground, in N, positive downward.
    track : Track
        The full track.
    static_wheel_loads_n : dict
        Wheel name -> static load, in N.
    static_ballast_force_n : float
        Sum of the static ballast forces, in N.
    weight_n : float
        Vehicle + rail + sleepers, in N.
    step_position_m : float
        The step's x, in m.
    phases_m : numpy.ndarray or None
        The step's four contact phases (wheel-centre x, m), if a step.
    hertz_source : str
        How C_H was chosen.
    time_step_s : float
        The fine step, in s.
    cpu_time_s : float
        CPU s from the static solve to the end of the record.
    solution_file : str or None
        The Exudyn solution file written, if any.
    info : dict
        Steps, segments, sleepers, coordinates, contact calls, the track window.
    rail : RailHistory or None
        Rail node deflections at the solution period.
    """

    time_s: np.ndarray
    speed_m_s: float
    bodies: dict                 # name -> vehicle.BodySignals
    wheels: tuple[WheelRecord, ...]
    sleeper_x_m: np.ndarray
    sleeper_force_n: np.ndarray  # (n_sleepers, n_t): force on the ground, positive downward
    track: Track
    static_wheel_loads_n: dict
    static_ballast_force_n: float
    weight_n: float              # vehicle + rail + sleepers
    step_position_m: float
    phases_m: np.ndarray | None  # the step's four contact phases (wheel-centre x), if a step
    hertz_source: str
    time_step_s: float
    cpu_time_s: float
    solution_file: str | None = None
    info: dict = field(default_factory=dict)
    rail: RailHistory | None = None   # rail node deflections at the solution period

    def wheel(self, name: str) -> WheelRecord:
        """The record of one contact wheel.

        Parameters
        ----------
        name : str
            The contact body's name.

        Returns
        -------
        WheelRecord
            Its record.

        Raises
        ------
        KeyError
            When there is no such contact wheel.
        """
        for w in self.wheels:
            if w.name == name:
                return w
        raise KeyError(f"no contact wheel {name!r} (have {', '.join(w.name for w in self.wheels)})")

    def phase_times_s(self, wheel: str) -> np.ndarray | None:
        """Times at which a wheel reaches the four contact phases of the step.

        Parameters
        ----------
        wheel : str
            The contact body's name.

        Returns
        -------
        numpy.ndarray or None
            The four times, in s (None without a step or at rest).
        """
        if self.phases_m is None or self.speed_m_s <= 0:
            return None
        return (self.phases_m - self.wheel(wheel).x_start_m) / self.speed_m_s

    def columns(self) -> dict[str, np.ndarray]:
        """signals.csv columns: time, every body's acceleration/velocity/displacement, contact forces."""
        out = {"time_s": self.time_s}
        for name, signals in self.bodies.items():
            out[f"{name}_acc_m_s2"] = signals.acceleration_m_s2
            out[f"{name}_vel_m_s"] = signals.velocity_m_s
            out[f"{name}_disp_m"] = signals.displacement_m
        for w in self.wheels:
            out[f"contact_force_{w.name}_n"] = w.force_n
            out[f"rail_deflection_{w.name}_m"] = w.rail_deflection_m
        return out


def uniform_samples(t: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Values (..., n) at times t (increasing, possibly repeated at segment joins) on the uniform grid.

    Samples already on the grid are taken as they are; those of coarse
    segments are interpolated with a cubic spline (the coarse step resolves the
    content there: it is used only away from the impacts).

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, in s.
    values : numpy.ndarray
        Samples, time on the last axis.
    grid : numpy.ndarray
        The uniform times, in s.

    Returns
    -------
    numpy.ndarray
        Values on ``grid``.
    """
    from scipy.interpolate import CubicSpline
    t, keep = np.unique(np.round(t, 12), return_index=True)
    values = np.asarray(values)[..., keep]
    if len(t) == len(grid) and np.allclose(t, grid, atol=1e-12):
        return values
    return CubicSpline(t, values, axis=-1)(grid)


def uniform_bodies(pieces: list[dict], grid: np.ndarray) -> dict:
    """Every body's signals of consecutive segments on one uniform time grid (:func:`uniform_samples`).

    Parameters
    ----------
    pieces : list of dict
        Per segment, ``time`` (s) and ``bodies`` (name -> BodySignals).
    grid : numpy.ndarray
        The uniform times, in s.

    Returns
    -------
    dict
        Body name -> BodySignals on ``grid``.
    """
    import dataclasses
    t = np.concatenate([p["time"] for p in pieces])
    out = {}
    for name, first in pieces[0]["bodies"].items():
        fields = {}
        for f in dataclasses.fields(first):
            if f.name in ("name", "time_s") or getattr(first, f.name) is None:
                continue
            fields[f.name] = uniform_samples(t, np.concatenate([getattr(p["bodies"][name], f.name) for p in pieces]), grid)
        out[name] = dataclasses.replace(first, time_s=grid, **fields)
    return out


def join_solution_files(parts: list[str], target) -> None:
    """Join binary Exudyn solution files of consecutive segments into one (the first's header, the last's end).

    A binary solution file is a header ending with the string "EndOfHeader",
    rows of [index n, n reals: time, coordinates, ...], an index -1 and a
    closing record.  A segment starts with the state its predecessor ended
    with: that repeated row is dropped.

    Parameters
    ----------
    parts : list of str
        The segment files, in order.
    target : str or Path
        The joined file.
    """
    blobs = [Path(p).read_bytes() for p in parts]
    index_size, real_size = blobs[0][7], blobs[0][8]
    index_type = {4: "<i4", 8: "<i8"}[index_size]
    real_type = {4: "<f4", 8: "<f8"}[real_size]
    rows, last_time = [], None
    for blob in blobs:
        position = blob.index(b"EndOfHeader") + len(b"EndOfHeader")
        while True:
            n = int(np.frombuffer(blob, index_type, 1, position)[0])
            if n == -1:
                break
            end = position + index_size + n * real_size
            row_time = float(np.frombuffer(blob, real_type, 1, position + index_size)[0])
            if last_time is None or row_time > last_time + 1e-12:
                rows.append(blob[position:end])
                last_time = row_time
            position = end
        closing = blob[position:]
    Path(target).write_bytes(blobs[0][:blobs[0].index(b"EndOfHeader") + len(b"EndOfHeader")] + b"".join(rows)
                             + closing)
