"""A track window that travels with the vehicle, no Exudyn: its chunks, their sleepers and the loads at its cut ends.

A long record need not integrate the whole track: the vibration of a sleeper
decays within a few metres of the last wheel.  :func:`window_chunks` cuts the
record into chunks, each solved (by :func:`urva_exudyn.passby.simulate`) on the
sleepers from ``track_window_m`` behind the trailing wheel to
``track_window_m`` beyond the leading one; :func:`window_end_loads` gives the
constant loads that stand for the rail beyond the window's cut ends.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .passby_plan import PassByGeometry, PassBySettings, resolved_coarse_step
from .track_data import Track

__all__ = ["WindowChunk", "window_chunks", "window_track", "window_end_loads", "unloaded_sleeper", "chunk_segments"]


@dataclass(frozen=True)
class WindowChunk:
    """One chunk of a windowed pass-by: a time interval and the sleepers it is solved on.

    Attributes
    ----------
    start_s, end_s : float
        The chunk's time interval, in s.
    track : Track
        The sleepers of the window (a contiguous part of the full track's).
    """

    start_s: float
    end_s: float
    track: Track


def window_chunks(geometry: PassByGeometry, wheel_x_start_m: list[float], speed_m_s: float,
                  settings: PassBySettings, fine_intervals_s: list[tuple[float, float]] = (),
                  impacts: list[tuple[float, float, float]] | None = ()) -> list[WindowChunk] | None:
    """Cut a pass-by into chunks solved on a track window that travels with the vehicle.

    In each chunk the wheels travel half the window length
    ``settings.track_window_m`` = W (at least one sleeper bay); its track holds
    the full track's sleepers from W behind the trailing wheel at the chunk's
    start to W beyond the leading wheel at its end (at least
    ``end_margin_m``).  Chunk boundaries lie on the coarse time grid and
    outside the fine-step intervals no longer than a chunk (an impact is
    never split: a boundary that would fall inside one moves to its end).

    While a wheel is in an impact (``impacts``), the chunk's track reaches
    ``settings.track_window_impact_m`` = R behind and beyond that wheel as
    well: a cut end of the rail reflects the bending waves of the impact, and
    closer than about 14 m they come back to the wheel.  Measured on the
    whole tram at 8.3 m/s over the 1 mm step, the leading tyre's acceleration
    peak against a rail 18 m longer ahead: +1.9 % with the rail's end 6.1 m
    beyond the step, +2.4 % at 6.8 m, +0.34 % at 9.0 m, -0.34 % at 11.2 m,
    -0.10 % at 12.6 m, -0.010 % at 14.0 m, +0.004 % at 16.2 m.  The front of
    the window never moves back (the sleepers ahead that an impact reached
    stay until the window passes them).

    Parameters
    ----------
    geometry : PassByGeometry
        The full pass-by (its track and record length).
    wheel_x_start_m : list of float
        Every contact wheel's centre at t = 0, in m.
    speed_m_s : float
        Vehicle speed, in m/s.
    settings : PassBySettings
        ``track_window_m``, ``end_margin_m``, the time steps (the coarse one
        resolved, :func:`urva_exudyn.passby_plan.resolve_coarse_time_step`).
    fine_intervals_s : list of tuple
        (start, end) in s of the fine-step segments (:func:`time_segments`).
    impacts : list of tuple or None
        (wheel's x at t = 0 in m, start in s, end in s) of each wheel's impact
        (:func:`urva_exudyn.passby_plan.wheel_impacts`; None or empty: none).

    Returns
    -------
    list of WindowChunk or None
        None without a window (``track_window_m`` None), at rest, or when one
        window would cover the whole track anyway.

    Raises
    ------
    InputError
        For a window on a rail other than the Euler-Bernoulli one.
    """
    w = settings.track_window_m
    if w is None or speed_m_s <= 0:
        return None
    track = geometry.track
    if track.rail.theory != "euler_bernoulli":
        raise InputError("works with the Euler-Bernoulli rail only (its cut ends are held by beam-element forces); "
                         "remove simulation.track_window_m or set [rail] theory = \"euler_bernoulli\"",
                         field="simulation.track_window_m", value=w)
    reach = max(w, settings.end_margin_m)
    trail, lead = min(wheel_x_start_m), max(wheel_x_start_m)
    coarse = resolved_coarse_step(settings)
    ratio = max(1, int(round(coarse / settings.time_step_s))) if coarse else 1
    grid = ratio * settings.time_step_s
    end = math.ceil(geometry.end_time_s / settings.time_step_s - 1e-9) * settings.time_step_s
    travel_s = max(0.5 * w, track.nominal_spacing_m) / speed_m_s
    step_s = max(grid, round(travel_s / grid) * grid)
    impact_reach = max(settings.track_window_impact_m, reach)
    chunks, t, front = [], 0.0, -math.inf
    while t < end - 1e-12:
        t1 = min(t + step_s, end)
        if end - t1 < 0.5 * step_s:
            t1 = end
        for lo, hi in fine_intervals_s:
            if hi - lo <= step_s and lo + 1e-12 < t1 < hi - 1e-12:
                t1 = min(hi, end)
        x_from, x_to = trail + speed_m_s * t - reach, lead + speed_m_s * t1 + reach
        for x0, lo, hi in impacts or ():
            if lo < t1 - 1e-12 and hi > t + 1e-12:
                x_from = min(x_from, x0 + speed_m_s * max(lo, t) - impact_reach)
                x_to = max(x_to, x0 + speed_m_s * min(hi, t1) + impact_reach)
        front = x_to = max(x_to, front)
        chunks.append(WindowChunk(t, t1, window_track(track, x_from, x_to)))
        t = t1
    if len(chunks) == 1 or all(len(c.track.supports) == len(track.supports) for c in chunks):
        return None
    return chunks


def window_track(track: Track, x_from_m: float, x_to_m: float) -> Track:
    """The part of ``track`` whose sleepers lie in [x_from, x_to] (the rail its overhang beyond them).

    Parameters
    ----------
    track : Track
        The full track.
    x_from_m, x_to_m : float
        The window, in m.

    Returns
    -------
    Track
        The sleepers in the window, with their properties (at least two).
    """
    x = track.positions_m
    first = int(np.clip(np.searchsorted(x, x_from_m - 1e-9), 0, len(x) - 2))
    last = int(np.clip(np.searchsorted(x, x_to_m + 1e-9) - 1, first + 1, len(x) - 1))
    return dataclasses.replace(track, supports=tuple(track.supports[first:last + 1]))


def chunk_segments(segments: list, chunks: list) -> list[list]:
    """The time segments cut at the chunk boundaries: one list of (start, end, step) per chunk.

    Parameters
    ----------
    segments : list of tuple
        (start, end, step) in s.
    chunks : list of WindowChunk
        The window's chunks.

    Returns
    -------
    list of list
        Per chunk, its (start, end, step) pieces.
    """
    out = []
    for chunk in chunks:
        inside = []
        for t0, t1, h in segments:
            lo, hi = max(t0, chunk.start_s), min(t1, chunk.end_s)
            if hi > lo + 1e-12:
                inside.append((lo, hi, h))
        out.append(inside)
    return out


def window_end_loads(track: Track, unloaded: dict) -> dict:
    """Constant loads on the end nodes of a window's rail: the forces of the rail beyond them.

    At each end the missing element (the full track's next one out) acts on
    the end node with :func:`urva_exudyn.track.element_end_forces` of its
    coordinates in the unloaded static state: the rail not yet laid ahead, and
    the rail dropped behind the vehicle once its sleepers have decayed (the
    small rest of the vehicle's static bowl there is released; loads that
    followed the cut rail's motion would act as a lagged spring of
    12 EI / L^3 and destabilise the end).  Returns {end node x (m): (force on
    y in N, on y' in N m)}.

    Parameters
    ----------
    track : Track
        The window's track.
    unloaded : dict
        The full track's unloaded static state (``node_x_m``, ``coordinates``).

    Returns
    -------
    dict
        End node x (m) -> (force on y in N, on y' in N m).
    """
    from .track import element_end_forces
    node_x = track.node_positions_m()
    full_x = unloaded["node_x_m"]
    loads = {}
    for end, outward in ((node_x[0], -1), (node_x[-1], 1)):
        j = int(np.argmin(np.abs(full_x - end)))
        k = j + outward
        if not 0 <= k < len(full_x):
            continue
        a, b = (k, j) if outward < 0 else (j, k)
        rows = unloaded["coordinates"]
        forces = element_end_forces(track.rail, full_x[b] - full_x[a], [rows[a][1], rows[a][3], rows[b][1], rows[b][3]])
        loads[float(end)] = tuple(float(f) for f in (forces[2:] if outward < 0 else forces[:2]))
    return loads


def unloaded_sleeper(unloaded: dict, x_m: float) -> float:
    """Unloaded static displacement (m, up +) of the sleeper at x.

    Parameters
    ----------
    unloaded : dict
        The full track's unloaded static state (``sleeper_x_m``, ``sleeper_m``).
    x_m : float
        The sleeper's position, in m.

    Returns
    -------
    float
        Its displacement, in m.
    """
    return float(unloaded["sleeper_m"][int(np.argmin(np.abs(unloaded["sleeper_x_m"] - x_m)))])
