"""Planning a pass-by, no Exudyn: its settings, where the vehicle starts, on which sleepers, in which time segments.

:class:`PassBySettings` is the scenario's ``[simulation]`` table;
:func:`plan_passby` places the vehicle and the record around the step and lays
the sleepers; :func:`time_segments` cuts the record into fine-step intervals
around the impacts and coarse-step intervals elsewhere.  The solve itself is
:func:`urva_exudyn.passby.simulate`.
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
import pickle
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .kept import Kept
from .tomlio import Table
from .track_data import DEFAULT_LOSS_FACTOR_FREQUENCY_HZ, Track

__all__ = ["PassBySettings", "passby_settings_from_table", "PassByGeometry", "plan_passby", "lay_track_around",
           "time_segments", "wheel_impacts", "irregularity_ranges", "DENSE_BREAKPOINTS_PER_M", "contact_lost_in_coarse_steps", "check_time_step", "segment_steps",
           "OUTPUT_SEGMENT_STEPS", "bounded_segments", "plan_of_scenario", "output_grid", "centre_path_table",
           "track_model_note", "AUTO", "AUTO_STEPS_PER_PERIOD", "support_resonance_hz", "auto_coarse_time_step",
           "resolve_coarse_time_step", "resolved_coarse_step"]


# ---------------------------------------------------------------------------
# Settings of a pass-by ([simulation] table of a scenario)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class PassBySettings:
    """How a pass-by is simulated (the scenario's ``[simulation]`` table).

    Attributes
    ----------
    time_step_s : float
        The fine step, in s (at the impacts).
    coarse_time_step_s : float, "auto" or None
        The step away from the impacts, in s (None: the fine step throughout;
        ``"auto"``, the default: chosen from the highest frequency the outputs
        need, :func:`auto_coarse_time_step`, 1e-4 s for the default scenario;
        resolved per scenario by :func:`resolve_coarse_time_step`).
    fine_before_s, fine_after_s : float
        Fine steps from this long before each wheel meets an irregularity to
        this long after it left it, in s.
    spectral_radius : float
        Generalized-alpha spectral radius (0-1).
    newton_absolute_tolerance_n : float
        Newton's residual tolerance, in N.
    settle_distance_m, decay_time_s, end_margin_m : float
        Travel before the leading wheel meets the step (m), record after the
        trailing wheel left it (s), wheels' distance to the rail ends (m).
    track_layout : str
        ``"auto"`` (sleepers laid around the step) or ``"as_given"``.
    duration_s : float or None
        A fixed record length, in s.
    hertz, hertz_stiffness_n_per_m, rail_crown_radius_m
        How C_H is chosen (``"linearised"`` at k_Hz in N/m, or ``"radii"``
        with the rail crown radius in m).
    path_resolution_m : float
        Wheel-centre path table spacing, in m.
    solution_period_s : float
        Solution file and rail history period, in s.
    view_deflection_scale : float
        Drawing scale of vertical displacements.
    loss_factor_frequency_hz : float
        Frequency at which loss factors become viscous dampers, in Hz.
    track_window_m : float or None
        Track window behind and ahead of the wheels, in m (None: full track).
    track_retire_load_fraction : float
        A sleeper leaves the window once its dynamic ballast force is below
        this fraction of the smallest static wheel load.
    track_window_impact_m : float
        While a wheel is in an impact, the window reaches this far behind and
        beyond it, in m (the rail's cut ends reflect the impact's waves;
        :func:`urva_exudyn.passby_window.window_chunks`).
    output_rate_hz : float or None
        The record's sample rate, in Hz (None: every fine step).  The solve
        is then cut into segments of at most :data:`OUTPUT_SEGMENT_STEPS`
        steps, each resampled as soon as it is solved: memory bounded by the
        record at that rate.
    """

    time_step_s: float = 2e-5              # resolves the 1 mm x 5 mm step at 10 m/s: peaks within 0.11 % of 1e-5 s
    coarse_time_step_s: float | str | None = "auto"  # away from the impacts (None: time_step_s throughout); "auto":
    #                                        from the outputs' highest frequency, 1e-4 s for the default scenario
    fine_before_s: float = 0.002           # fine steps from this long before each wheel's encounter ...
    fine_after_s: float = 0.02             # ... to this long after its departure
    spectral_radius: float = 0.8
    newton_absolute_tolerance_n: float = 1.0   # Newton's residual tolerance (N); see passby.dynamic_settings
    settle_distance_m: float = 1.0         # travel before the leading wheel meets the step
    decay_time_s: float = 0.1              # record after the trailing wheel has left the step
    end_margin_m: float = 2.16             # wheels stay 3 sleeper bays away from the rail ends
    track_layout: str = "auto"             # "auto": sleepers laid around the step; "as_given"
    duration_s: float | None = None        # fixed record length instead of the geometry's
    hertz: str = "linearised"              # "linearised": k_Hz at the static load; "radii": Hertz theory
    hertz_stiffness_n_per_m: float = 1e9   # appendix, k_Hz
    rail_crown_radius_m: float = 0.3       # for hertz = "radii"
    path_resolution_m: float = 1e-5        # wheel-centre path table spacing
    solution_period_s: float = 5e-4        # Exudyn solution file and rail history: one frame every ... s
    view_deflection_scale: float = 100.0   # viewer and VTK export: vertical displacements drawn x this
    loss_factor_frequency_hz: float = DEFAULT_LOSS_FACTOR_FREQUENCY_HZ  # loss factors -> viscous dampers here
    track_window_m: float | None = None    # a track window this far behind and ahead of the wheels (None: full track)
    track_retire_load_fraction: float = 1e-3  # a sleeper leaves the window below this x the smallest wheel load
    track_window_impact_m: float = 14.0    # the window's reach around a wheel in an impact (cut ends reflect)
    output_rate_hz: float | None = None    # stored signals at this rate (None: every fine step)


#: ``simulation.coarse_time_step_s = "auto"``
AUTO = "auto"


def passby_settings_from_table(table: Table) -> PassBySettings:
    """The settings of a pass-by from the scenario's ``[simulation]`` table.

    Parameters
    ----------
    table : urva_exudyn.tomlio.Table
        The scenario's ``[simulation]`` table (unknown keys are refused).

    Returns
    -------
    PassBySettings
        The settings (defaults for keys not given; ``coarse_time_step_s`` or
        ``track_window_m`` of 0: off; ``coarse_time_step_s = "auto"`` kept as
        the string, resolved per scenario by :func:`resolve_coarse_time_step`).

    Raises
    ------
    InputError
        For a value out of range or an unknown key.
    """
    d = PassBySettings()
    duration = table.raw("duration_s", None)
    coarse = table.raw("coarse_time_step_s", d.coarse_time_step_s)
    if isinstance(coarse, str) and coarse.strip().lower() == AUTO:
        coarse = AUTO
    elif coarse is not None and (isinstance(coarse, (bool, str)) or not isinstance(coarse, (int, float))
                                 or not math.isfinite(coarse) or coarse < 0):
        raise table.error("coarse_time_step_s", 'must be a step in s > 0, 0 (the fine step throughout) or '
                          '"auto" (chosen from the highest frequency the outputs need)', coarse)
    window = table.raw("track_window_m", None)
    rate = table.raw("output_rate_hz", None)
    settings = PassBySettings(
        time_step_s=table.positive("time_step_s", d.time_step_s),
        coarse_time_step_s=AUTO if coarse == AUTO else None if coarse is None or coarse == 0 else float(coarse),
        fine_before_s=table.nonnegative("fine_before_s", d.fine_before_s),
        fine_after_s=table.nonnegative("fine_after_s", d.fine_after_s),
        spectral_radius=table.number("spectral_radius", d.spectral_radius, minimum=0.0, maximum=1.0),
        newton_absolute_tolerance_n=table.positive("newton_absolute_tolerance_n", d.newton_absolute_tolerance_n),
        settle_distance_m=table.nonnegative("settle_distance_m", d.settle_distance_m),
        decay_time_s=table.nonnegative("decay_time_s", d.decay_time_s),
        end_margin_m=table.nonnegative("end_margin_m", d.end_margin_m),
        track_layout=table.string("track_layout", d.track_layout, choices=("auto", "as_given")),
        duration_s=None if duration is None else table.positive("duration_s"),
        hertz=table.string("hertz", d.hertz, choices=("linearised", "radii")),
        hertz_stiffness_n_per_m=table.positive("hertz_stiffness_n_per_m", d.hertz_stiffness_n_per_m),
        rail_crown_radius_m=table.positive("rail_crown_radius_m", d.rail_crown_radius_m),
        path_resolution_m=table.positive("path_resolution_m", d.path_resolution_m),
        solution_period_s=table.positive("solution_period_s", d.solution_period_s),
        view_deflection_scale=table.positive("view_deflection_scale", d.view_deflection_scale),
        loss_factor_frequency_hz=table.positive("loss_factor_frequency_hz", d.loss_factor_frequency_hz),
        track_window_m=None if window is None or window == 0 else table.positive("track_window_m"),
        track_retire_load_fraction=table.positive("track_retire_load_fraction", d.track_retire_load_fraction),
        track_window_impact_m=table.nonnegative("track_window_impact_m", d.track_window_impact_m),
        output_rate_hz=None if rate is None or rate == 0 else table.positive("output_rate_hz"),
    )
    table.finish()
    return settings


# ---------------------------------------------------------------------------
# The coarse step chosen from the outputs (coarse_time_step_s = "auto")
# ---------------------------------------------------------------------------

#: steps per period of the highest frequency the outputs need (``coarse_time_step_s = "auto"``): generalized-alpha
#: (spectral radius 0.8, undamped oscillator) then lengthens that period by 0.86 % and damps it by 2e-5 of critical
#: (10 steps: 3.4 %; 30 steps: 0.39 %)
AUTO_STEPS_PER_PERIOD = 20


def support_resonance_hz(track: Track) -> float:
    """The highest vertical resonance of the track's supports, in Hz: a bay of rail on the pad over the sleeper on
    the ballast.

    Per present support (and the track's default one), the upper
    eigenfrequency of the two masses m_1 = rho A L (the rail over one bay of
    length L) and m_2 (the half sleeper), joined by the pad k_p and held by the ballast k_b:
    K = [[k_p, -k_p], [-k_p, k_p + k_b]], M = diag(m_1, m_2).  For the Haeren
    track (k_p = 90 MN/m, k_b = 25.5 MN/m, m_1 = 36.1 kg, m_2 = 45.4 kg) the
    two are 86.5 and 346.6 Hz.  It is the highest frequency at which the
    sleeper forces (the soil's input) ring after an impact.

    Parameters
    ----------
    track : Track
        The track (its rail and supports).

    Returns
    -------
    float
        The largest such frequency over the supports, in Hz (0 without a present support).
    """
    m_rail = track.rail.mass_per_length_kg_m * track.nominal_spacing_m
    highest = 0.0
    supports = list(track.present) + ([track.default_support] if track.default_support is not None else [])
    for s in supports:   # the default support too: the one of the sleepers laid around the step
        if s.missing:
            continue
        k_p, k_b, m_s = s.k_pad_n_per_m, s.k_ballast_n_per_m, s.sleeper_mass_kg
        trace = k_p / m_rail + (k_p + k_b) / m_s
        determinant = k_p * k_b / (m_rail * m_s)
        omega2 = 0.5 * trace + math.sqrt(max(0.25 * trace ** 2 - determinant, 0.0))
        highest = max(highest, math.sqrt(omega2) / (2 * math.pi))
    return highest


def auto_coarse_time_step(settings: PassBySettings, track: Track, soil_frequency_max_hz: float | None
                          ) -> tuple[float | None, dict]:
    """The coarse step of ``coarse_time_step_s = "auto"``: chosen from the highest frequency the outputs need.

    Away from the irregularities (the coarse stretches begin ``fine_after_s``
    after each wheel left one) the record holds the quasi-static load moving
    over the sleepers and the decay of what the impacts excited.  The
    frequencies the outputs need from it are

    * the soil stage's upper frequency f_max (``soil_model.frequency_max_hz``,
      500 Hz by default): the ground motion is computed from the sleeper
      forces up to f_max and nothing above;
    * the Nyquist frequency of ``output_rate_hz`` when set (the record is
      stored up to it);
    * the highest support resonance of the track, :func:`support_resonance_hz`
      (346.6 Hz for the Haeren track): the sleeper forces, an output of their
      own, ring at it after each impact, whatever the soil's f_max.

    The step is 1 / (:data:`AUTO_STEPS_PER_PERIOD` f), f the highest of these
    (20 steps per period: generalized-alpha at spectral radius 0.8 lengthens
    that period by 0.86 %), rounded down to a whole number of fine steps.
    Not needed, hence not resolved: the pinned-pinned resonance (875 Hz for the
    Haeren rail) and the wheel-rail contact resonance (above 1 kHz).  Both are
    excited by the irregularities, where the fine step runs, and have decayed
    when the coarse stretch begins.  A moving constant load excites the
    pinned-pinned mode only at the harmonic f_pp d / v of the sleeper-passing
    frequency (the 63rd at 10 m/s), and both lie above the ground band.  For the
    default scenario f = 500 Hz and the step is 1e-4 s, today's default.  A
    step at or below the fine step gives the fine step throughout (None).

    Parameters
    ----------
    settings : PassBySettings
        ``time_step_s`` and ``output_rate_hz``.
    track : Track
        The pass-by's track.
    soil_frequency_max_hz : float or None
        The soil stage's upper frequency, in Hz (None: no soil stage).

    Returns
    -------
    tuple
        (coarse step in s, or None for the fine step throughout; a dict: the
        frequencies considered in Hz, the one that set the step and the step).
    """
    needed = {"support_resonance_hz": support_resonance_hz(track)}
    if soil_frequency_max_hz is not None:
        needed["soil_frequency_max_hz"] = float(soil_frequency_max_hz)
    if settings.output_rate_hz is not None:
        needed["output_nyquist_hz"] = 0.5 * float(settings.output_rate_hz)
    by = max(needed, key=needed.get)
    frequency = needed[by]
    fine = settings.time_step_s
    ratio = 1 if frequency <= 0 else int(math.floor(1.0 / (AUTO_STEPS_PER_PERIOD * frequency * fine) + 1e-9))
    step = ratio * fine if ratio > 1 else None
    return step, {**needed, "set_by": by, "steps_per_period": AUTO_STEPS_PER_PERIOD, "coarse_time_step_s": step}


def resolved_coarse_step(settings: PassBySettings) -> float | None:
    """``settings.coarse_time_step_s``, refused while still ``"auto"``.

    Parameters
    ----------
    settings : PassBySettings
        Settings passed through :func:`resolve_coarse_time_step`.

    Returns
    -------
    float or None
        The coarse step, in s (None: the fine step throughout).

    Raises
    ------
    ValueError
        For ``"auto"``: the step depends on the scenario (its soil and track).
    """
    if settings.coarse_time_step_s == AUTO:
        raise ValueError('coarse_time_step_s = "auto" depends on the scenario: pass the settings through '
                         "urva_exudyn.passby_plan.resolve_coarse_time_step first")
    return settings.coarse_time_step_s


def resolve_coarse_time_step(settings: PassBySettings, track: Track, soil_frequency_max_hz: float | None
                             ) -> PassBySettings:
    """``settings`` with ``coarse_time_step_s = "auto"`` replaced by its step (:func:`auto_coarse_time_step`).

    Parameters
    ----------
    settings : PassBySettings
        The settings (returned as they are unless the coarse step is ``"auto"``).
    track : Track
        The pass-by's track.
    soil_frequency_max_hz : float or None
        The soil stage's upper frequency, in Hz (None: no soil stage).

    Returns
    -------
    PassBySettings
        The settings with a coarse step in s (or None: the fine step throughout).
    """
    if settings.coarse_time_step_s != AUTO:
        return settings
    step, _ = auto_coarse_time_step(settings, track, soil_frequency_max_hz)
    return dataclasses.replace(settings, coarse_time_step_s=step)


# ---------------------------------------------------------------------------
# Geometry of the pass-by
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class PassByGeometry:
    """Where a pass-by happens (:func:`plan_passby`).

    Attributes
    ----------
    x_reference_start_m : float
        The vehicle reference point at t = 0, in m.
    end_time_s : float
        Record length, in s.
    track : Track
        The sleepers laid.
    contact_duration_s : float or None
        Time a wheel takes over the step, in s (None: no step).
    fine_ranges_m : tuple or None
        Wheel-centre x ranges (m) of the irregularities besides the step
        (:func:`irregularity_ranges`); None: met everywhere.
    """

    x_reference_start_m: float   # vehicle reference point at t = 0
    end_time_s: float
    track: Track
    contact_duration_s: float | None
    fine_ranges_m: tuple | None = ()


def plan_passby(track: Track, wheel_offsets_m: list[float], speed_m_s: float, step_position_m: float,
                step_reach_m: tuple[float, float], settings: PassBySettings) -> PassByGeometry:
    """Where the vehicle starts, how long the record is, and on which sleepers.

    ``step_reach_m`` = (encounter offset before the step, departure offset after it)
    of the wheel-centre path, e.g. (sqrt(2Rh), l + sqrt(2Rh)) for a step.

    Parameters
    ----------
    track : Track
        The scenario's track.
    wheel_offsets_m : list of float
        Contact wheels' x relative to the vehicle reference, in m.
    speed_m_s : float
        Vehicle speed, in m/s.
    step_position_m : float
        The step's x, in m.
    step_reach_m : tuple of float
        (encounter offset, departure offset) of the wheel-centre path, in m.
    settings : PassBySettings
        Settle distance, decay time, end margin, track layout.

    Returns
    -------
    PassByGeometry
        Start position, record length, track laid and the contact duration.

    Raises
    ------
    InputError
        When a track used as given is too short or misses the step.
    """
    lead, trail = max(wheel_offsets_m), min(wheel_offsets_m)
    first_contact = step_position_m - step_reach_m[0]
    last_contact = step_position_m + step_reach_m[1]
    x_start = first_contact - settings.settle_distance_m - lead
    if settings.duration_s is not None:
        end_time = settings.duration_s
    elif speed_m_s > 0:
        end_time = (last_contact - (x_start + trail)) / speed_m_s + settings.decay_time_s
    else:
        end_time = settings.decay_time_s
    x_end = x_start + speed_m_s * end_time
    needed_from = x_start + trail - settings.end_margin_m
    needed_to = x_end + lead + settings.end_margin_m
    on_grid = np.allclose(track.positions_m / track.nominal_spacing_m,
                          np.round(track.positions_m / track.nominal_spacing_m), atol=1e-6)
    if settings.track_layout == "auto" and on_grid:
        track = lay_track_around(track, needed_from, needed_to)
    elif not track.rail_start_m <= step_position_m <= track.rail_end_m:
        raise InputError(
            f"lies off the track, which is too short to reach it: the rail runs from {track.rail_start_m:.2f} to "
            f"{track.rail_end_m:.2f} m and the track is used as given (simulation.track_layout = \"as_given\", or "
            "sleepers off the grid); put the step on the rail, add sleepers up to it, or set "
            "simulation.track_layout = \"auto\" to lay sleepers around it",
            field="conditions.step_position_m", value=step_position_m)
    elif track.rail_start_m > needed_from + 1e-9 or track.rail_end_m < needed_to - 1e-9:
        raise InputError(
            f"the track ({track.rail_start_m:.2f} to {track.rail_end_m:.2f} m) is too short for this pass-by: "
            f"the wheels run from {x_start + trail:.2f} to {x_end + lead:.2f} m and need "
            f"{settings.end_margin_m:.2f} m to each rail end ({needed_from:.2f} to {needed_to:.2f} m); "
            "add sleepers, set simulation.track_layout = \"auto\", or shorten simulation.settle_distance_m / "
            "decay_time_s", field="simulation.track_layout", value="as_given")
    duration = None
    if speed_m_s > 0 and (step_reach_m[0] + step_reach_m[1]) > 0:
        duration = (step_reach_m[0] + step_reach_m[1]) / speed_m_s
    return PassByGeometry(x_reference_start_m=x_start, end_time_s=end_time, track=track,
                          contact_duration_s=duration)


def lay_track_around(track: Track, x_from: float, x_to: float) -> Track:
    """Sleepers on the track's grid (whole multiples of the spacing) covering [x_from, x_to].

    A sleeper of the given track at a grid position keeps its properties
    (per-sleeper overrides stay where they were); new sleepers get the
    track's default support properties.

    Parameters
    ----------
    track : Track
        The track whose grid and properties are used.
    x_from, x_to : float
        The stretch to cover, in m.

    Returns
    -------
    Track
        Sleepers at whole multiples of the spacing over the stretch.
    """
    spacing = track.nominal_spacing_m
    first = math.floor((x_from + track.end_overhang_m) / spacing)
    last = math.ceil((x_to - track.end_overhang_m) / spacing)
    given = {round(s.position_m / spacing): s for s in track.supports
             if abs(s.position_m / spacing - round(s.position_m / spacing)) < 1e-6}
    default = track.default_support or track.supports[0]
    supports = tuple(dataclasses.replace(given.get(k, default), position_m=k * spacing) for k in range(first, last + 1))
    return dataclasses.replace(track, supports=supports)


def time_segments(pm: "PassByModel") -> list[tuple[float, float, float]]:
    """(start, end, step) of the solve: fine steps around each wheel's contact with every irregularity, coarse elsewhere.

    The fine step (``time_step_s``) covers, for every contact wheel, the time
    from ``fine_before_s`` before its encounter with the step to ``fine_after_s``
    after its departure; the rest of the record (settling, the decay between and
    after the impacts) uses ``coarse_time_step_s``.  Without a step (roughness,
    flats, any [[irregularity]] besides the step, at rest) or without a coarse step
    the fine step is used throughout.
    Segment ends are rounded to whole fine steps, so every segment is a whole
    number of its own steps and the record can be put on the fine grid.

    Parameters
    ----------
    pm : urva_exudyn.passby.PassByModel
        The model (its settings, geometry, step phases, wheels).

    Returns
    -------
    list of tuple
        (start in s, end in s, step in s) per segment, in order.
    """
    s = pm.settings
    end = math.ceil(pm.geometry.end_time_s / s.time_step_s - 1e-9) * s.time_step_s
    coarse = resolved_coarse_step(s)
    impacts = wheel_impacts(pm)
    if coarse is None or coarse <= s.time_step_s or impacts is None:
        return [(0.0, end, s.time_step_s)]
    windows = [(lo, hi) for _, lo, hi in impacts]
    if not windows:
        return [(0.0, end, coarse if coarse > s.time_step_s else s.time_step_s)]
    windows.sort()
    merged = [list(windows[0])]
    for lo, hi in windows[1:]:
        if lo <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    ratio = max(1, int(round(coarse / s.time_step_s)))
    grid = ratio * s.time_step_s                      # coarse segments end on whole coarse steps
    segments, t = [], 0.0
    for lo, hi in merged:
        lo = math.floor(lo / grid) * grid
        hi = min(math.ceil(hi / grid) * grid, end)
        if lo > t + 1e-12:
            segments.append((t, lo, grid))
        if hi > max(lo, t) + 1e-12:
            segments.append((max(lo, t), hi, s.time_step_s))
        t = max(t, hi)
    if end > t + 1e-12:
        segments.append((t, end, grid))
    return segments


def wheel_impacts(pm: "PassByModel") -> list[tuple[float, float, float]] | None:
    """(wheel's x at t = 0 in m, start in s, end in s) of every wheel's contact with every localised irregularity.

    A wheel's impact lasts from ``fine_before_s`` before it meets the
    irregularity (the step, or a range of :func:`irregularity_ranges`) to
    ``fine_after_s`` after it left it, clipped to the record: the stretch
    :func:`time_segments` gives the fine step.

    Parameters
    ----------
    pm : urva_exudyn.passby.PassByModel
        The model (or an object with its ``settings``, ``geometry``, ``phases_m``,
        ``speed_m_s``, ``localised`` and ``contact.wheels[].x_start_m``).

    Returns
    -------
    list of tuple or None
        The impacts, in wheel order; None when there is none to localise
        (at rest, no irregularity, or irregularities met everywhere).
    """
    s = pm.settings
    end = math.ceil(pm.geometry.end_time_s / s.time_step_s - 1e-9) * s.time_step_s
    ranges = list(pm.geometry.fine_ranges_m or ())
    if pm.phases_m is not None:
        ranges.insert(0, (pm.phases_m[0], pm.phases_m[3]))
    if not ranges or pm.speed_m_s <= 0 or not pm.localised:
        return None
    impacts = []
    for wheel in pm.contact.wheels:
        for x_lo, x_hi in ranges:
            t_enc = (x_lo - wheel.x_start_m) / pm.speed_m_s - s.fine_before_s
            t_dep = (x_hi - wheel.x_start_m) / pm.speed_m_s + s.fine_after_s
            if t_enc < end and t_dep > 0:
                impacts.append((wheel.x_start_m, max(t_enc, 0.0), min(t_dep, end)))
    return impacts


def contact_lost_in_coarse_steps(segments, fine_step_s: float, times_s: list, values: list) -> float | None:
    """The first time (s) at which a wheel was off the rail inside a coarse segment, or None.

    The coarse step is only valid away from impacts; a wheel in flight lands
    with an impact that the coarse step does not resolve.  ``values`` holds
    (force, penetration, rail deflection) per wheel at each of ``times_s``.

    Parameters
    ----------
    segments : list of tuple
        (start, end, step) in s.
    fine_step_s : float
        The fine step, in s.
    times_s : list of float
        Recording times, in s.
    values : list
        Per time, (force in N, penetration in m, rail deflection in m) per wheel.

    Returns
    -------
    float or None
        The first such time, in s.
    """
    t = np.asarray(times_s)
    off = np.any(np.asarray(values)[:, 1, :] <= 0, axis=1)
    for t0, t1, h in segments:
        if h > fine_step_s * (1 + 1e-9):
            inside = off & (t > t0 + 1e-12) & (t <= t1 + 1e-12)
            if inside.any():
                return float(t[np.argmax(inside)])
    return None


def segment_steps(segment) -> int:
    """The number of steps of a time segment.

    Parameters
    ----------
    segment : tuple
        (start in s, end in s, step in s).

    Returns
    -------
    int
        The number of steps (at least 1).
    """
    t0, t1, h = segment
    return max(1, int(round((t1 - t0) / h)))


def check_time_step(time_step_s: float, contact_duration_s: float | None) -> None:
    """Refuse a fine step too coarse for the wheel's passage over the discontinuity.

    Parameters
    ----------
    time_step_s : float
        The fine step, in s.
    contact_duration_s : float or None
        Time the wheel takes over the discontinuity, in s (None: no check).

    Raises
    ------
    InputError
        When the step exceeds a twentieth of the contact duration.
    """
    if contact_duration_s is None:
        return
    limit = contact_duration_s / 20
    if time_step_s > limit:
        raise InputError(f"is too coarse for the contact: the wheel passes the discontinuity in "
                         f"{contact_duration_s * 1e3:.3g} ms, and a time step of at most a twentieth of that "
                         f"({limit:.3g} s) is needed; set simulation.time_step_s <= {limit:.3g}",
                         field="simulation.time_step_s", value=time_step_s)


#: an irregularity with more breakpoints than this per metre of travel (roughness, a sampled profile) is met
#: everywhere: it gets the fine step throughout
DENSE_BREAKPOINTS_PER_M = 2.0


def irregularity_ranges(profiles, wheel_radius_m: float, x_from_m: float, x_to_m: float
                        ) -> list[tuple[float, float]] | None:
    """The wheel-centre x ranges in which a wheel meets a localised rail irregularity (joints, extra steps).

    Around each breakpoint x_b of each profile (its corners and kinks) a
    circular wheel of radius R touches the feature while its centre is within
    sqrt(2 R dh) of x_b, dh the profile's peak-to-peak height within 5 cm of
    x_b (the reach of the step's encounter and departure); 1 mm is added.

    Parameters
    ----------
    profiles : sequence of RailProfile
        The irregularities besides the scenario's step (``scenario.irregularities``).
    wheel_radius_m : float
        The largest contact-wheel radius, in m.
    x_from_m, x_to_m : float
        The wheel centres' travel, in m.

    Returns
    -------
    list of tuple or None
        (x_lo, x_hi) in m per breakpoint; None when a profile has more than
        :data:`DENSE_BREAKPOINTS_PER_M` breakpoints per metre of travel (the
        wheels meet it everywhere: fine steps throughout).
    """
    ranges = []
    for profile in profiles:
        points = np.unique(np.asarray(profile.breakpoints(x_from_m - 0.1, x_to_m + 0.1), dtype=float))
        if len(points) > max(4.0, DENSE_BREAKPOINTS_PER_M * (x_to_m - x_from_m)):
            return None
        for x in points:
            heights = np.asarray(profile.height(np.linspace(x - 0.05, x + 0.05, 201)), dtype=float)
            reach = math.sqrt(2 * wheel_radius_m * float(np.ptp(heights))) + 1e-3
            ranges.append((float(x) - reach, float(x) + reach))
    return ranges


#: with ``output_rate_hz``, no solve is longer than this many steps (Exudyn stores every step of a solve)
OUTPUT_SEGMENT_STEPS = 5000


def bounded_segments(segments: list, max_steps: int = OUTPUT_SEGMENT_STEPS) -> list:
    """The segments cut into pieces of at most ``max_steps`` of their own steps.

    Parameters
    ----------
    segments : list of tuple
        (start in s, end in s, step in s).
    max_steps : int
        Largest number of steps of a piece.

    Returns
    -------
    list of tuple
        The same intervals, cut on whole steps.
    """
    out = []
    for t0, t1, h in segments:
        n = segment_steps((t0, t1, h))
        for k in range(0, n, max_steps):
            out.append((t0 + k * h, t1 if k + max_steps >= n else t0 + (k + max_steps) * h, h))
    return out


def plan_of_scenario(scenario, settings: PassBySettings, profile, wheel_geometry) -> tuple:
    """(geometry, vehicle with the scenario's conditions, localised, step phases) of a pass-by: no Exudyn.

    Parameters
    ----------
    scenario : urva_exudyn.scenario.Scenario
        The pass-by.
    settings : PassBySettings
        Its settings.
    profile : RailProfile or None
        A rail-head profile replacing the scenario's (then: fine steps throughout).
    wheel_geometry : dict or None
        Non-circular wheels (then: fine steps throughout).

    Returns
    -------
    tuple
        (PassByGeometry, the vehicle with the conditions, localised (bool), the
        step's four contact phases in m or None).
    """
    from .wheel import step_contact_phases
    from .vehicle import with_conditions
    c = scenario.conditions
    vehicle = with_conditions(scenario.vehicle, tyre_stiffness_n_per_m=c.tyre_stiffness_n_per_m,
                              wheel_radius_m=c.wheel_radius_m) if scenario.vehicle.tyre is not None else \
        with_conditions(scenario.vehicle, wheel_radius_m=c.wheel_radius_m)
    contacts = vehicle.contact_bodies
    offsets = [b.x_m for b in contacts]
    radius = max(b.wheel_radius_m or c.wheel_radius_m for b in contacts)
    phases = None
    if c.step_height_m > 0 and c.step_length_m > 0:
        phases = step_contact_phases(radius, c.step_height_m, c.step_length_m, c.step_position_m).as_array()
    reach = (0.0, 0.0) if phases is None else (c.step_position_m - phases[0], phases[3] - c.step_position_m)
    geometry = plan_passby(scenario.track, offsets, c.speed_m_s, c.step_position_m, reach, settings)
    check_time_step(settings.time_step_s, geometry.contact_duration_s)
    fine_ranges = None
    if profile is None and not wheel_geometry:   # a given profile or a non-circular wheel: fine throughout
        x0 = geometry.x_reference_start_m
        fine_ranges = irregularity_ranges(scenario.irregularities, radius, x0 + min(offsets),
                                          x0 + max(offsets) + c.speed_m_s * geometry.end_time_s)
    geometry = dataclasses.replace(geometry, fine_ranges_m=None if fine_ranges is None else tuple(fine_ranges))
    return geometry, vehicle, fine_ranges is not None, phases


def output_grid(settings: PassBySettings, end_time_s: float) -> np.ndarray | None:
    """The record's times at ``simulation.output_rate_hz`` (None: every fine step).

    Parameters
    ----------
    settings : PassBySettings
        ``output_rate_hz`` and ``time_step_s``.
    end_time_s : float
        Record length, in s.

    Returns
    -------
    numpy.ndarray or None
        The output times, in s.

    Raises
    ------
    InputError
        For a rate above that of the time step.
    """
    if settings.output_rate_hz is None:
        return None
    period = 1.0 / settings.output_rate_hz
    if period < settings.time_step_s * (1 - 1e-9):
        raise InputError(f"gives samples closer than the time step ({settings.time_step_s:g} s): at most "
                         f"{1 / settings.time_step_s:g} Hz", field="simulation.output_rate_hz",
                         value=settings.output_rate_hz)
    end = math.ceil(end_time_s / settings.time_step_s - 1e-9) * settings.time_step_s
    return np.arange(int(math.floor(end / period + 1e-9)) + 1) * period


def centre_path_table(profile, wheel, x_start_m: float, x_end_m: float, part_m: tuple[float, float],
                       resolution_m: float):
    """The wheel-centre path over ``part_m`` of a wheel's travel [x_start, x_end], on the grid of the whole travel.

    A window's chunk tabulates only its part of the travel; on the whole
    travel's grid its samples are those the full-track solve interpolates.

    Parameters
    ----------
    profile : RailProfile
        Rail-head height, in m.
    wheel : CircularWheel or FlattedWheel
        The wheel.
    x_start_m, x_end_m : float
        The wheel centre's whole travel, in m.
    part_m : tuple of float
        The part to tabulate, in m.
    resolution_m : float
        Largest sample spacing, in m.

    Returns
    -------
    CentrePathTable
        z_c over the part (a margin of 1 cm each side).
    """
    from .wheel import tabulate_centre_path
    x0, x1 = x_start_m - 0.01, x_end_m + 0.01
    n = int(math.ceil((x1 - x0) / resolution_m - 1e-9)) + 1
    dx = (x1 - x0) / (n - 1)
    i_from = max(0, int(math.floor((part_m[0] - 0.01 - x0) / dx)))
    i_to = min(n - 1, int(math.ceil((part_m[1] + 0.01 - x0) / dx)))
    if i_from == 0 and i_to == n - 1:
        grid = (x0, x1, resolution_m)
    else:
        grid = (x0 + i_from * dx, x0 + i_to * dx, dx * (1 + 1e-12))
    key = _path_key(profile, wheel, grid)
    table = PATH_TABLES.get(key) if key is not None else None
    if table is None:
        table = tabulate_centre_path(profile, wheel, *grid)
        if key is not None:
            PATH_TABLES.put(key, table)
    return table


#: wheel-centre path tables kept in this process, at most 8 (the diagnosis's track effects rerun the same
#: wheels on the same rail)
PATH_TABLES = Kept(8)


def _path_key(profile, wheel, grid: tuple) -> tuple | None:
    """A table's cache key: a digest of the pickled profile and wheel, and the grid (None: cannot be pickled)."""
    try:
        blob = pickle.dumps((profile, wheel), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:                                   # e.g. a user's profile with a lambda: not kept
        return None
    return hashlib.blake2b(blob, digest_size=16).hexdigest(), tuple(float(v) for v in grid)


def track_model_note(track: Track, settings: PassBySettings) -> dict:
    """``{"track_model": ...}`` saying how a track beyond the paper's model was simulated (empty for the
    paper's Euler-Bernoulli rail with viscous dampers).

    Parameters
    ----------
    track : Track
        The track.
    settings : PassBySettings
        ``loss_factor_frequency_hz``.

    Returns
    -------
    dict
        Empty, or ``{"track_model": {...}}``.
    """
    if track.rail.theory == "euler_bernoulli" and not track.has_loss_factors:
        return {}
    return {"track_model": {"rail": track.rail.describe(),
                            "damping": track.damping_description(settings.loss_factor_frequency_hz)}}
