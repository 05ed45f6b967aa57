"""The pass-by: vehicle on track over a rail discontinuity, Exudyn generalized-alpha (paper sections 2.1, 4).

:func:`simulate` assembles the track (:mod:`urva_exudyn.track`), the vehicle
(:mod:`urva_exudyn.vehicle`) and the Hertz contact (:mod:`urva_exudyn.contact`)
in one Exudyn system, solves the static equilibrium of the vehicle on the
track, then integrates in time with the implicit generalized-alpha solver and
returns a :class:`PassBy` record.  The plan without Exudyn (settings,
geometry, time segments, window chunks) is :mod:`urva_exudyn.passby_plan`,
the record :mod:`urva_exudyn.passby_record`; both are re-exported here.  With
``simulation.track_window_m`` the track travels with the vehicle (see
:func:`simulate`).

Geometry of a pass-by (x along the track, m):

* the step (``conditions.step_position_m``) lies on the scenario's sleeper
  grid (sleepers at whole multiples of the spacing);
* the vehicle starts so that its leading wheel meets the step after
  ``settle_distance_m`` of travel, and the record ends ``decay_time_s`` after
  its trailing wheel has left the step;
* with ``track_layout = "auto"`` (default) the model lays its own sleepers on
  the grid, from ``end_margin_m`` behind the trailing wheel's start to
  ``end_margin_m`` beyond the leading wheel's end; sleepers present in the
  scenario's track (with their per-sleeper properties) keep them.  With
  ``"as_given"``, or a layout whose sleepers are not all on the grid (any
  ``positions_m``), the track is used as it is and a pass-by that does not
  fit is refused with what to change.
"""
from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from types import SimpleNamespace
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InputError, SolverError
from .passby_plan import (AUTO, PassByGeometry, PassBySettings, auto_coarse_time_step, bounded_segments,
                          centre_path_table, resolve_coarse_time_step,
                          contact_lost_in_coarse_steps, lay_track_around, output_grid, passby_settings_from_table,
                          plan_of_scenario, plan_passby, segment_steps, time_segments, track_model_note,
                          wheel_impacts)
from .passby_window import chunk_segments, unloaded_sleeper, window_chunks, window_end_loads, window_track
from .passby_record import (PassBy, RailHistory, WheelRecord, join_solution_files, uniform_bodies,
                            uniform_samples)
from .track import GRAVITY_M_S2, Track

__all__ = [  # the solve, and (re-exported) its plan and record
    "dynamic_settings", "PassByModel", "build_passby", "simulate", "solve_static", "SOFT_SUPPORT_DEFLECTION_M",
    "PassBySettings", "passby_settings_from_table", "PassByGeometry", "plan_passby", "lay_track_around",
    "time_segments", "PassBy", "RailHistory", "WheelRecord",
]


def dynamic_settings(end_time_s: float, time_step_s: float, *, spectral_radius: float = 0.8,
                     newton_absolute_tolerance: float = 1.0, record_every_step: bool = True,
                     solution_file: str | None = None, solution_period_s: float | None = None,
                     verbose: int = 0, start_time_s: float = 0.0, append_solution: bool = False,
                     adaptive_step: bool = False):
    """Exudyn ``SimulationSettings`` that converge for the stiff wheel/rail/track problem.

    * generalized-alpha with spectral radius 0.8 (0.6-1.0 changes the peaks by
      < 0.01 %), fixed step, no adaptive step reduction unless ``adaptive_step``
      (a track with hanging sleepers: :func:`simulate`);
    * modified Newton (Exudyn's default; full Newton is ~4x slower) with an
      absolute residual tolerance of 1 N and a relative one of 1e-6: the default
      criterion fails at round-off with 1e9 N/m stiffnesses and sends the solver
      into endless step reductions; 1 N against 1e-3 N moves the peak motor
      acceleration and contact force of the reference pass-by by less than
      1e-5 (relative) and saves 45 % of the residual evaluations;
    * the sparse linear solver; sensors recorded at every step (the default
      write period of 0.01 s misses an impact).

    Parameters
    ----------
    end_time_s, time_step_s : float
        End of the solve and its fixed step, in s.
    spectral_radius : float
        Generalized-alpha spectral radius at infinite frequency (0-1).
    newton_absolute_tolerance : float
        Newton's absolute residual tolerance, in N.
    record_every_step : bool
        Sensors written at every step (else every 0.01 s).
    solution_file : str, optional
        Binary Exudyn solution file to write.
    solution_period_s : float, optional
        Its write period, in s (None: every step).
    verbose : int
        Exudyn's verbose mode.
    start_time_s : float
        Start of the solve, in s.
    append_solution : bool
        Append to the solution file (no header).
    adaptive_step : bool
        Let Exudyn halve a step whose Newton iteration fails, and grow it back
        to ``time_step_s`` after it (the samples off the grid are interpolated
        onto it: :func:`~urva_exudyn.passby_record.uniform_samples`).

    Returns
    -------
    exudyn.SimulationSettings
        Whole steps of exactly ``time_step_s`` from ``start_time_s``.
    """
    import exudyn as exu
    settings = exu.SimulationSettings()
    integration = settings.timeIntegration
    steps = max(1, int(math.ceil((end_time_s - start_time_s) / time_step_s - 1e-9)))
    integration.startTime = float(start_time_s)
    integration.endTime = start_time_s + steps * time_step_s   # whole steps of exactly time_step_s
    integration.numberOfSteps = steps
    integration.generalizedAlpha.spectralRadius = float(spectral_radius)
    integration.adaptiveStep = bool(adaptive_step)
    integration.verboseMode = int(verbose)
    integration.newton.relativeTolerance = 1e-6
    integration.newton.absoluteTolerance = float(newton_absolute_tolerance)
    integration.newton.useModifiedNewton = True
    settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    # half a step: every step is written (a period of exactly one step skips steps by round-off)
    settings.solution.sensors.writePeriod = 0.5 * time_step_s if record_every_step else 0.01
    settings.solution.file.write = solution_file is not None
    if solution_file is not None:
        settings.solution.file.name = str(solution_file)
        settings.solution.file.writePeriod = solution_period_s or time_step_s
        settings.solution.file.binary = True
        settings.solution.file.append = append_solution
        settings.solution.file.writeHeader = not append_solution
    settings.show.computationTime = False
    settings.show.statistics = False
    return settings


# ---------------------------------------------------------------------------
# The simulation
# ---------------------------------------------------------------------------

@dataclass
class PassByModel:
    """An assembled pass-by model: the Exudyn system and the handles to read it (internal).

    Attributes
    ----------
    system_container, mbs : exudyn.SystemContainer, exudyn.MainSystem
        The Exudyn system.
    contact : urva_exudyn.contact.MovingContact
        The contact's user functions.
    track_model : urva_exudyn.track.TrackModel
        The track built (a window of the full track, or all of it).
    vehicle : urva_exudyn.vehicle.Vehicle
        The vehicle with the scenario's conditions.
    handles : urva_exudyn.vehicle_build.VehicleHandles
        The vehicle's Exudyn items.
    geometry : PassByGeometry
        The pass-by's geometry (its track: the one built).
    settings : PassBySettings
        The settings.
    rigid_static : urva_exudyn.vehicle.StaticSolution
        The vehicle's static solution on rigid supports (wheel loads in N).
    hertz : dict
        Wheel name -> C_H, in N/m^1.5.
    hertz_source : str
        How C_H was chosen.
    phases_m : numpy.ndarray or None
        The step's four contact phases (wheel-centre x, m).
    ballast_sensors : list
        Per support, the sensor of its ballast force (None for a missing one).
    body_sensors : dict
        The vehicle's sensors.
    speed_m_s : float
        Vehicle speed, in m/s.
    step_position_m : float
        The step's x, in m.
    localised : bool
        Fine steps are needed only around known irregularities.
    graphics : object
        The drawing of bodies and rail head (None in a window's chunk).
    full_track : Track or None
        The whole pass-by's track.
    end_loads : dict
        Window: rail end node x (m) -> (force in N, moment in N m) of the rail beyond.
    path_cpu_s : float
        CPU s spent tabulating the wheel-centre paths.
    """

    system_container: object
    mbs: object
    contact: object
    track_model: object
    vehicle: object
    handles: object
    geometry: PassByGeometry
    settings: PassBySettings
    rigid_static: object
    hertz: dict
    hertz_source: str
    phases_m: np.ndarray | None
    ballast_sensors: list
    body_sensors: dict
    speed_m_s: float
    step_position_m: float
    localised: bool = True   # the excitation is the step alone: fine steps are needed only around it
    graphics: object = None  # vehicle_build.PassByGraphics: the drawing of bodies and rail head
    full_track: Track | None = None  # the whole pass-by's track (geometry.track is a window of it, or it)
    end_loads: dict = field(default_factory=dict)  # window: rail end node x -> (force, moment) of the rail beyond
    path_cpu_s: float = 0.0  # CPU s spent tabulating the wheel-centre paths of this model


def build_passby(scenario, *, settings: PassBySettings | None = None, profile=None,
                 wheel_geometry: dict | None = None, window: tuple | None = None) -> PassByModel:
    """Assemble track, vehicle and contact of ``scenario`` in a new Exudyn system (no solve).

    Parameters
    ----------
    scenario : urva_exudyn.scenario.Scenario
        The pass-by.
    settings : PassBySettings, optional
        Replaces ``scenario.simulation``.
    profile : RailProfile, optional
        Replaces the scenario's rail-head geometry.
    wheel_geometry : dict, optional
        Contact-body name -> wheel object for non-circular wheels.
    window : tuple, optional
        (track, start time in s, end time in s): build only this part of the
        full track (a track window, :func:`urva_exudyn.passby_plan.window_chunks`),
        with contact objects and wheel-centre paths for the wheels' travel
        between the two times.  None: the full track and record.

    Returns
    -------
    PassByModel
        The assembled model.
    """
    from .wheel import CircularWheel
    from .contact import (ContactWheel, MovingContact, add_contact_elements, hertz_constant_from_linear_stiffness,
                          hertz_constant_from_radii)
    from .track import build_track, new_system
    from .vehicle import static_solution
    from .vehicle_build import add_body_sensors, build_vehicle
    from .vehicle_graphics import add_passby_graphics

    settings = resolve_coarse_time_step(settings or scenario.simulation, scenario.track,
                                        scenario.soil_model.frequency_max_hz)
    c = scenario.conditions
    geometry, vehicle, localised, phases = plan_of_scenario(scenario, settings, profile, wheel_geometry)
    if profile is None:
        profile = scenario.rail_profile()
    contacts = vehicle.contact_bodies
    offsets = [b.x_m for b in contacts]
    full_track = geometry.track
    t_from, t_to = 0.0, geometry.end_time_s
    if window is not None:
        window_track_, t_from, t_to, end_loads = window
        geometry = dataclasses.replace(geometry, track=window_track_)
    track = geometry.track
    gravity = GRAVITY_M_S2

    rigid = static_solution(vehicle, gravity)
    hertz = {}
    for body in contacts:
        load = rigid.loads_n[body.name]
        if settings.hertz == "linearised":
            hertz[body.name] = hertz_constant_from_linear_stiffness(load, settings.hertz_stiffness_n_per_m)
        else:
            hertz[body.name] = hertz_constant_from_radii(body.wheel_radius_m or c.wheel_radius_m,
                                                         settings.rail_crown_radius_m)
    hertz_source = (f"linearised: C_H per wheel so that dF/dd = {settings.hertz_stiffness_n_per_m:g} N/m at the "
                    "static wheel load (paper appendix, k_Hz)" if settings.hertz == "linearised" else
                    f"Hertz theory from the wheel radius and a rail crown radius of {settings.rail_crown_radius_m} m")

    import exudyn as exu
    from exudyn.itemInterface import SensorObject
    container, mbs = new_system()
    model = build_track(mbs, track, gravity_m_s2=gravity, loss_factor_frequency_hz=settings.loss_factor_frequency_hz)
    if window is None:
        end_loads = {}
    _add_end_loads(mbs, model, end_loads)
    handles = build_vehicle(mbs, vehicle, gravity=gravity)
    x_min = geometry.x_reference_start_m + min(offsets) - 1.0
    x_max = geometry.x_reference_start_m + max(offsets) + c.speed_m_s * geometry.end_time_s + 1.0
    travel = {h.body: (geometry.x_reference_start_m + h.x_m + c.speed_m_s * t_from,
                       geometry.x_reference_start_m + h.x_m + c.speed_m_s * t_to) for h in handles.contacts}
    contact_elements = {h.body: add_contact_elements(mbs, model, h.node, h.vertical_coordinate,
                                                     travel[h.body][0] - 0.01, travel[h.body][1] + 0.01)
                        for h in handles.contacts}
    ballast_sensors = [mbs.AddSensor(SensorObject(objectNumber=b, storeInternal=True, writeToFile=False,
                                                  outputVariableType=exu.OutputVariableType.Force))
                       if b is not None else None for b in model.ballast_connectors]
    body_sensors = add_body_sensors(mbs, handles)
    graphics = None if window is not None else add_passby_graphics(   # a window's chunks are never drawn
        mbs, handles, vehicle, model, profile, x_start_m=geometry.x_reference_start_m, speed_m_s=c.speed_m_s,
        wheel_radius_m=c.wheel_radius_m, x_range_m=(x_min, x_max))
    mbs.Assemble()
    model.read_indices(mbs)
    indices = handles.coordinate_indices(mbs)

    wheels, path_cpu_s = [], 0.0
    for body in contacts:
        wheel_shape = (wheel_geometry or {}).get(body.name) or CircularWheel(body.wheel_radius_m or c.wheel_radius_m)
        x0 = geometry.x_reference_start_m + body.x_m
        tabulating = time.process_time()
        table = centre_path_table(profile, wheel_shape, x0, x0 + c.speed_m_s * geometry.end_time_s,
                                   travel[body.name], settings.path_resolution_m)
        path_cpu_s += time.process_time() - tabulating
        wheels.append(ContactWheel(name=body.name, vertical_index=indices[body.name].vertical, x_start_m=x0,
                                   hertz_constant=hertz[body.name], centre_path=table,
                                   elements=contact_elements[body.name]))
    contact = MovingContact(wheels, c.speed_m_s, model, mbs.systemData.ODE2Size())
    mbs.SetPreNewtonResidualUserFunction(contact.pre_newton)
    mbs.SetSystemJacobianUserFunction(contact.jacobian)
    return PassByModel(system_container=container, mbs=mbs, contact=contact, track_model=model, vehicle=vehicle,
                       handles=handles, geometry=geometry, settings=settings, rigid_static=rigid, hertz=hertz,
                       hertz_source=hertz_source, phases_m=phases, ballast_sensors=ballast_sensors,
                       body_sensors=body_sensors, speed_m_s=c.speed_m_s, step_position_m=c.step_position_m,
                       localised=localised, graphics=graphics, full_track=full_track, end_loads=end_loads,
                       path_cpu_s=path_cpu_s)


def simulate(scenario, *, settings: PassBySettings | None = None, solution_file: str | Path | None = None,
             profile=None, wheel_geometry: dict | None = None, progress: bool = False) -> PassBy:
    """Simulate the pass-by of ``scenario`` (paper sections 2.1 and 4).

    Static equilibrium first (:func:`solve_static`), then generalized-alpha in
    the time segments of :func:`urva_exudyn.passby_plan.time_segments` (a
    coarse step ``"auto"`` chosen first,
    :func:`urva_exudyn.passby_plan.auto_coarse_time_step`).  With
    ``simulation.track_window_m`` set, the track travels with the vehicle
    (:func:`urva_exudyn.passby_plan.window_chunks`): the record is solved in
    chunks, each on the sleepers from ``track_window_m`` behind the trailing
    wheel to ``track_window_m`` beyond the leading one (and
    ``track_window_impact_m`` around a wheel in an impact), the state handed
    over from chunk to chunk; a sleeper leaves the window only when its dynamic
    ballast force has decayed below ``track_retire_load_fraction`` of the
    smallest static wheel load, and the sleepers outside the window are at the
    unloaded static state of the full track (their force histories are kept
    for the soil).

    Parameters
    ----------
    scenario : urva_exudyn.scenario.Scenario
        The pass-by to simulate.
    settings : PassBySettings, optional
        Replaces ``scenario.simulation``.
    solution_file : str or Path, optional
        Exudyn solution file to write (not written with a track window: the
        system changes from chunk to chunk; ``info["solution_file"]`` says so).
    profile : RailProfile, optional
        Replaces the scenario's rail-head geometry (:mod:`urva_exudyn.rail_profile`).
    wheel_geometry : dict, optional
        Contact-body name -> wheel object (e.g. a ``FlattedWheel``) for non-circular wheels.
    progress : bool
        Show a progress bar.

    Returns
    -------
    PassBy
        The record on the fine time grid (SI units).

    Raises
    ------
    InputError
        When the scenario cannot be simulated as set (time step, track too short).
    SolverError
        When the static or the dynamic solve does not converge.
    """
    import exudyn as exu
    settings = settings or scenario.simulation
    auto = None
    if settings.coarse_time_step_s == AUTO:
        _, auto = auto_coarse_time_step(settings, scenario.track, scenario.soil_model.frequency_max_hz)
        settings = resolve_coarse_time_step(settings, scenario.track, scenario.soil_model.frequency_max_hz)
    geometry, vehicle, localised, phases = plan_of_scenario(scenario, settings, profile, wheel_geometry)
    full_track = geometry.track
    wheel_x = [geometry.x_reference_start_m + b.x_m for b in vehicle.contact_bodies]
    speed = scenario.conditions.speed_m_s
    planned = SimpleNamespace(settings=settings, geometry=geometry, phases_m=phases, speed_m_s=speed,
                              localised=localised, contact=SimpleNamespace(
                                  wheels=[SimpleNamespace(x_start_m=x) for x in wheel_x]))   # what time_segments reads
    fine = [(t0, t1) for t0, t1, h in time_segments(planned) if h <= settings.time_step_s * (1 + 1e-9)]
    chunks = window_chunks(geometry, wheel_x, speed, settings, fine, wheel_impacts(planned))
    windowed = chunks is not None
    unloaded = _unloaded_track_state(full_track) if windowed else None
    first_window = None if not windowed else (chunks[0].track, chunks[0].start_s, chunks[0].end_s,
                                              window_end_loads(chunks[0].track, unloaded))
    pm = build_passby(scenario, settings=settings, profile=profile, wheel_geometry=wheel_geometry,
                      window=first_window)
    started = time.process_time()
    solve_static(pm)
    contact = pm.contact
    wheels = contact.wheels
    static_loads = {w.name: f for w, f in zip(wheels, contact.force)}

    segments = time_segments(pm)
    solved = segments if settings.output_rate_hz is None else bounded_segments(segments)
    pieces_of = chunk_segments(solved, chunks) if windowed else [solved]
    n_fine = max(1, int(math.ceil(pm.geometry.end_time_s / settings.time_step_s - 1e-9)))
    bar = _progress(sum(segment_steps(seg) for seg in segments), progress)
    recording = _Recording(pm, full_track, unloaded, settings, bar,
                           output_grid=output_grid(settings, pm.geometry.end_time_s))
    if windowed:
        solution_file = None
    # one binary solution file per segment, joined at the end (Exudyn 1.13.6 overwrites a binary file on append)
    n_solves = sum(len(p) for p in pieces_of)
    parts = [None] * n_solves if not solution_file else \
        [str(solution_file)] if n_solves == 1 else [f"{solution_file}.part{k}" for k in range(n_solves)]
    retired = {"checked": 0, "kept": 0, "path_cpu_s": 0.0}
    h = settings.time_step_s
    # a hanging sleeper's ballast switches on at once where its gap closes (stiffness and damping): a fixed
    # step can fail to converge there, a halved one does not (dynamic_settings)
    hanging = any(support.ballast_gap_m > 0 for support in full_track.supports)
    try:
        k = 0
        for c, chunk_pieces in enumerate(pieces_of):
            if c > 0:
                pm = _hand_over(pm, scenario, settings, profile, wheel_geometry, chunks, c, unloaded, retired)
                retired["path_cpu_s"] += pm.path_cpu_s
                recording.attach(pm)
            for t0, t1, h in chunk_pieces:
                recording.segment(t0, t1)
                run_settings = dynamic_settings(t1, h, start_time_s=t0, spectral_radius=settings.spectral_radius,
                                                newton_absolute_tolerance=settings.newton_absolute_tolerance_n,
                                                solution_file=parts[k], solution_period_s=settings.solution_period_s,
                                                adaptive_step=hanging)
                with _solver_banner_off():
                    pm.mbs.SolveDynamic(run_settings, updateInitialValues=True)
                recording.read(pm, (t0, t1, h))
                k += 1
        if len(parts) > 1 and solution_file:
            join_solution_files(parts, solution_file)
    except (exu.SolverError, exu.ModelError) as exc:
        cause = getattr(exc, "__context__", None)
        if isinstance(cause, InputError):
            raise cause from None
        if h > settings.time_step_s:
            chosen = " (chosen by \"auto\")" if auto is not None else ""
            step = (f"there the step was simulation.coarse_time_step_s = {h:g} s{chosen}: set a smaller one "
                    "(0: the fine step throughout)")
        else:
            step = f"there the step was simulation.time_step_s = {h:g} s: set a smaller one"
        raise SolverError("the generalized-alpha solver did not converge", time_reached_s=recording.contact_t[-1],
                          advice=f"{step}, or check the parameters for a near-zero or an extreme "
                                 "stiffness") from None
    finally:
        if bar is not None:
            bar.close()
        if solution_file and len(parts) > 1:
            for part in parts:
                Path(part).unlink(missing_ok=True)
    # the chunks' wheel-centre tables are the full track's table in parts, built before the timed solve there
    cpu = time.process_time() - started - retired["path_cpu_s"]
    lost_at = recording.lost_at
    if lost_at is not None:   # a landing is an impact: solve again with the fine step throughout
        fine = simulate(scenario, settings=dataclasses.replace(settings, coarse_time_step_s=None),
                        solution_file=solution_file, profile=profile, wheel_geometry=wheel_geometry,
                        progress=progress)
        fine.info["fine_throughout"] = (f"a wheel was off the rail at t = {lost_at:.6g} s, in a coarse step: "
                                        "solved again with the fine step throughout")
        return dataclasses.replace(fine, cpu_time_s=fine.cpu_time_s + cpu)

    pieces = recording.pieces
    if recording.output_grid is None:
        time_s = np.arange(n_fine + 1) * settings.time_step_s
        bodies = uniform_bodies(pieces, time_s)
        sleeper_force = uniform_samples(np.concatenate([p["time"] for p in pieces]),
                                        np.concatenate([p["sleepers"] for p in pieces], axis=1), time_s)
        values = np.array(recording.contact_values)  # (n_recorded, 3, n_wheels)
        record = uniform_samples(np.array(recording.contact_t), np.moveaxis(values, 0, -1), time_s)
    else:   # every piece is already on the output grid
        time_s = np.concatenate([p["time"] for p in pieces])
        bodies = uniform_bodies(pieces, time_s)
        sleeper_force = np.concatenate([p["sleepers"] for p in pieces], axis=1)
        record = np.concatenate([p["contact"] for p in pieces], axis=-1)
    record[0] = np.maximum(record[0], 0.0)   # a spline through coarse samples can dip below zero force
    records = tuple(WheelRecord(name=w.name, x_start_m=w.x_start_m, hertz_constant=w.hertz_constant,
                                static_load_n=static_loads[w.name], force_n=record[0, k], penetration_m=record[1, k],
                                rail_deflection_m=record[2, k])
                    for k, w in enumerate(wheels))
    gravity = GRAVITY_M_S2
    track = full_track
    rail = recording.rail_history()
    weight = (pm.vehicle.weight_n(gravity) + track.rail.mass_per_length_kg_m * (track.rail_end_m - track.rail_start_m)
              * gravity + sum(s.sleeper_mass_kg for s in track.present) * gravity)
    info = {"contact_calls": recording.contact_calls, "steps": sum(segment_steps(seg) for seg in segments),
            "segments": [list(seg) for seg in segments], "sleepers": len(track.supports),
            "coordinates": recording.coordinates, **track_model_note(track, settings)}
    if auto is not None:
        info["coarse_time_step_auto"] = auto
    if windowed:
        info["track_window"] = {"track_window_m": settings.track_window_m, "chunks": len(chunks),
                                "largest_window_sleepers": max(len(ch.track.supports) for ch in chunks),
                                "retirement_checks": retired["checked"],
                                "handovers_that_kept_sleepers": retired["kept"],
                                "centre_path_cpu_s": retired["path_cpu_s"]}
        info["solution_file"] = "not written: the track window changes the system from chunk to chunk"
    return PassBy(time_s=time_s, speed_m_s=pm.speed_m_s, bodies=bodies, wheels=records,
                  sleeper_x_m=track.positions_m, sleeper_force_n=sleeper_force, track=track,
                  static_wheel_loads_n=static_loads, static_ballast_force_n=float(sleeper_force[:, 0].sum()),
                  weight_n=weight, step_position_m=pm.step_position_m, phases_m=pm.phases_m,
                  hertz_source=pm.hertz_source, time_step_s=settings.time_step_s, cpu_time_s=cpu,
                  solution_file=str(solution_file) if solution_file else None, info=info,
                  rail=rail)


class _Recording:
    """What a pass-by records while it runs, over one model or a chain of track windows.

    Contact values every step; sensor data per segment, the sleeper forces put
    on the full track's sleepers (those outside a window at their unloaded
    static force); rail node deflections at the solution period (bounded
    memory), the nodes outside a window at their unloaded static state.
    """

    def __init__(self, pm: "PassByModel", full_track: Track, unloaded: dict | None, settings: PassBySettings, bar,
                 output_grid: np.ndarray | None = None):
        self.full_track, self.unloaded, self.bar = full_track, unloaded, bar
        self.output_grid, self.emitted_s = output_grid, -math.inf
        self.fine_step_s, self.lost_at, self.mark = settings.time_step_s, None, 0
        self.period_s, self.tolerance_s = settings.solution_period_s, 0.25 * min(settings.time_step_s,
                                                                                settings.solution_period_s)
        self.node_x_m = pm.track_model.node_x_m.copy() if unloaded is None else unloaded["node_x_m"]
        n_nodes = len(self.node_x_m)
        self.base_deflection = np.zeros(n_nodes) if unloaded is None else unloaded["deflection_m"]
        self.base_slope = np.zeros(n_nodes) if unloaded is None else unloaded["slope"]
        self.base_sleeper_force = np.zeros(len(full_track.supports)) if unloaded is None else unloaded["ballast_n"]
        self.contact_t, self.contact_values = [0.0], []
        self.pieces, self.time_s, self.deflection_m, self.slope = [], [], [], []
        self.contact_calls, self.coordinates = 0, 0
        self.start_s, self.next_s, self.end_s = 0.0, 0.0, math.inf
        self.pm = None
        self.attach(pm)
        contact = pm.contact
        self.contact_values.append([list(contact.force), list(contact.penetration), list(contact.rail_deflection)])
        self.sample(0.0)

    def attach(self, pm: "PassByModel") -> None:
        """Record from ``pm`` from now on (its rail nodes and sleepers placed on the full track's)."""
        if self.pm is not None:
            self.contact_calls += self.pm.contact.calls
        self.pm = pm
        model = pm.track_model
        self.coordinates = max(self.coordinates, pm.mbs.systemData.ODE2Size())
        self.columns = np.searchsorted(self.node_x_m, model.node_x_m - 1e-9)
        self.first_sleeper = int(np.searchsorted(self.full_track.positions_m, model.track.supports[0].position_m
                                                 - 1e-9))
        contact, bar, contact_t, contact_values = pm.contact, self.bar, self.contact_t, self.contact_values

        def post_step(mbs_, t):
            contact_t.append(t)
            contact_values.append([list(contact.force), list(contact.penetration), list(contact.rail_deflection)])
            self.sample(t)
            if bar is not None and len(contact_t) % 500 == 0:
                bar.update(500)
            return True

        pm.mbs.SetPostStepUserFunction(post_step)

    def segment(self, start_s: float, end_s: float) -> None:
        """A segment [start, end] is solved next (the rail frames restart their period at its start)."""
        self.start_s, self.next_s, self.end_s = start_s, start_s + self.period_s, end_s

    def sample(self, t: float) -> None:
        """Record the rail at t if a frame is due (the solution file's frame times)."""
        if t < self.next_s - self.tolerance_s and t < self.end_s - self.tolerance_s:
            return
        self.time_s.append(t)
        model = self.pm.track_model
        q = np.asarray(self.pm.mbs.systemData.GetODE2Coordinates())
        deflection, slope = self.base_deflection.copy(), self.base_slope.copy()
        deflection[self.columns] = q[model.rail_vertical_index]
        slope[self.columns] = q[model.rail_slope_index]
        self.deflection_m.append(deflection)
        self.slope.append(slope)
        periods = math.floor((t - self.start_s + self.tolerance_s) / self.period_s) + 1
        self.next_s = self.start_s + periods * self.period_s

    def read(self, pm: "PassByModel", segment: tuple[float, float, float]) -> None:
        """Sensor data of the segment (start, end, step) just solved (Exudyn keeps only the last solve's data).

        Notes the first time a wheel was off the rail inside a coarse segment
        (:func:`urva_exudyn.passby_plan.contact_lost_in_coarse_steps`); with an
        output grid, puts the segment on it at once and keeps only that.
        """
        piece = _read_segment(pm.mbs, pm)
        window = piece["sleepers"]
        if window.shape[0] != len(self.full_track.supports):
            full = np.repeat(self.base_sleeper_force[:, None], window.shape[1], axis=1)
            full[self.first_sleeper:self.first_sleeper + window.shape[0]] = window
            piece["sleepers"] = full
        if self.lost_at is None:
            self.lost_at = contact_lost_in_coarse_steps([segment], self.fine_step_s, self.contact_t[self.mark:],
                                                        self.contact_values[self.mark:])
        if self.output_grid is None:
            self.mark = len(self.contact_t)
            self.pieces.append(piece)
            return
        tolerance = 1e-9 * self.fine_step_s
        grid = self.output_grid
        times = grid[(grid > self.emitted_s + tolerance) & (grid <= segment[1] + tolerance)]
        if len(times):
            values = np.moveaxis(np.array(self.contact_values), 0, -1)
            self.pieces.append({"time": times, "bodies": uniform_bodies([piece], times),
                                "sleepers": uniform_samples(piece["time"], piece["sleepers"], times),
                                "contact": uniform_samples(np.array(self.contact_t), values, times)})
            self.emitted_s = float(times[-1])
        del self.contact_t[:-1]      # in place: the post-step function appends to these lists
        del self.contact_values[:-1]
        self.mark = 0

    def rail_history(self) -> RailHistory:
        """The rail frames recorded."""
        if self.pm is not None:
            self.contact_calls += self.pm.contact.calls
            self.pm = None
        return RailHistory(time_s=np.array(self.time_s), node_x_m=self.node_x_m.copy(),
                           deflection_m=np.array(self.deflection_m), slope=np.array(self.slope))


def _unloaded_track_state(track: Track) -> dict:
    """The static state of ``track`` under its own weight (no vehicle): what a window lays ahead.

    Returns a dict with ``node_x_m``, ``coordinates`` (per node, all its
    coordinates), ``deflection_m`` and ``slope`` per rail node, and per support
    ``sleeper_m`` (displacement, up +) and ``ballast_n`` (force on the ground,
    down +).
    """
    import exudyn as exu
    from .track import build_track, new_system
    _, mbs = new_system()
    model = build_track(mbs, track, gravity_m_s2=GRAVITY_M_S2)
    mbs.Assemble()
    model.read_indices(mbs)
    settings = _static_settings()
    with _solver_banner_off():
        converged = mbs.SolveStatic(settings)
    if not converged:
        raise SolverError("the static state of the unloaded track did not converge", time_reached_s=0.0,
                          advice="check the track for a near-zero or an extreme stiffness")
    q = np.asarray(mbs.systemData.GetODE2Coordinates())
    starts = [mbs.GetNodeODE2Index(n) for n in model.rail_nodes]
    per_node = len(mbs.GetNode(model.rail_nodes[0])["referenceCoordinates"])
    ballast = np.array([-_connector_force(mbs, b) if b is not None else 0.0 for b in model.ballast_connectors])
    sleeper = np.array([q[i] if i >= 0 else 0.0 for i in model.sleeper_index])
    return {"node_x_m": model.node_x_m.copy(), "sleeper_x_m": track.positions_m, "coordinates": np.array([q[s:s + per_node] for s in starts]),
            "deflection_m": q[model.rail_vertical_index].copy(), "slope": q[model.rail_slope_index].copy(),
            "sleeper_m": sleeper, "ballast_n": ballast}


def _hand_over(pm: "PassByModel", scenario, settings: PassBySettings, profile, wheel_geometry, chunks: list,
               c: int, unloaded: dict, retired: dict) -> "PassByModel":
    """The model of chunk c, started from the state in which ``pm`` (chunk c - 1) ended.

    Sleepers behind the new window whose dynamic ballast force (k_b (y - y_0)
    + c_b v, y_0 the unloaded static displacement) is still above
    ``track_retire_load_fraction`` of the smallest static wheel load stay in
    the window, with every sleeper in front of them.
    """
    import exudyn as exu
    chunk = chunks[c]
    old_model, old_mbs = pm.track_model, pm.mbs
    q_old = np.asarray(old_mbs.systemData.GetODE2Coordinates())
    v_old = np.asarray(old_mbs.systemData.GetODE2Coordinates_t())
    full = unloaded
    full_x = full["node_x_m"]
    positions = np.asarray([s.position_m for s in chunk.track.supports])
    old_track = old_model.track
    threshold = settings.track_retire_load_fraction * min(pm.rigid_static.loads_n[w.name] for w in pm.contact.wheels)
    first_new = positions[0]
    keep_from = None
    for j, support in enumerate(old_track.supports):
        if support.position_m >= first_new - 1e-9 or old_model.sleeper_index[j] < 0:
            continue
        retired["checked"] += 1
        i = old_model.sleeper_index[j]
        y0 = unloaded_sleeper(full, support.position_m)
        force = support.k_ballast_n_per_m * (q_old[i] - y0) + support.c_ballast_n_s_per_m * v_old[i]
        if abs(force) > threshold:
            keep_from = support.position_m if keep_from is None else min(keep_from, support.position_m)
    track = chunk.track
    if keep_from is not None:
        track = window_track(pm.full_track, keep_from, track.supports[-1].position_m)
        retired["kept"] += 1
    new = build_passby(scenario, settings=settings, profile=profile, wheel_geometry=wheel_geometry,
                       window=(track, chunk.start_s, chunk.end_s, window_end_loads(track, unloaded)))
    mbs, model = new.mbs, new.track_model
    q = np.zeros(mbs.systemData.ODE2Size())
    v = np.zeros_like(q)
    old_by_x = {round(float(x) * 1e6): n for x, n in zip(old_model.node_x_m, old_model.rail_nodes)}
    for x, node in zip(model.node_x_m, model.rail_nodes):
        start = mbs.GetNodeODE2Index(node)
        old_node = old_by_x.get(round(float(x) * 1e6))
        if old_node is not None:
            s = old_mbs.GetNodeODE2Index(old_node)
            n = len(full["coordinates"][0])
            q[start:start + n], v[start:start + n] = q_old[s:s + n], v_old[s:s + n]
        else:
            row = full["coordinates"][int(np.argmin(np.abs(full_x - x)))]
            q[start:start + len(row)] = row
    old_sleepers = {round(s.position_m * 1e6): old_model.sleeper_index[j] for j, s in enumerate(old_track.supports)}
    for j, s in enumerate(model.track.supports):
        i = model.sleeper_index[j]
        if i < 0:
            continue
        o = old_sleepers.get(round(s.position_m * 1e6), -1)
        if o >= 0:
            q[i], v[i] = q_old[o], v_old[o]
        else:
            q[i] = unloaded_sleeper(full, s.position_m)
    for name, body in new.handles.bodies.items():
        s_old = old_mbs.GetNodeODE2Index(pm.handles.bodies[name].node)
        s_new = mbs.GetNodeODE2Index(body.node)
        n = len(mbs.GetNode(body.node)["referenceCoordinates"])
        q[s_new:s_new + n], v[s_new:s_new + n] = q_old[s_old:s_old + n], v_old[s_old:s_old + n]
    for configuration in (exu.ConfigurationType.Initial, exu.ConfigurationType.Current):
        mbs.systemData.SetODE2Coordinates(q, configuration)
        mbs.systemData.SetODE2Coordinates_t(v, configuration)
    # the solver's initial accelerations see the force objects as they are: fill them with the contact forces
    new.contact.pre_newton(mbs, chunk.start_s, 0, 0)
    new.contact.calls = 0
    return new


def _read_segment(mbs, pm: "PassByModel") -> dict:
    """Sensor data of the segment just solved (Exudyn keeps only the last solve's stored data)."""
    from .vehicle_build import read_body_signals
    bodies = read_body_signals(mbs, pm.body_sensors)
    t = bodies[next(iter(bodies))].time_s
    n_sleepers = len(pm.ballast_sensors)
    sleepers = np.zeros((n_sleepers, len(t)))
    for i, sensor in enumerate(pm.ballast_sensors):
        if sensor is not None:
            data = np.asarray(mbs.GetSensorStoredData(sensor))
            sleepers[i] = -data[-len(t):, 1]  # connector force k x + d v (x up) -> on the ground, down +
    return {"time": t, "bodies": bodies, "sleepers": sleepers}


def _connector_force(mbs, connector: int) -> float:
    import exudyn as exu
    return float(mbs.GetObjectOutput(connector, exu.OutputVariableType.Force))


def solve_static(pm: PassByModel) -> None:
    """Static equilibrium of vehicle and track under gravity, wheels pressed into the rail.

    Hertz stiffness is zero at zero compression, so Newton starts from an
    estimate with every wheel already in contact: the rail deflection of a beam
    on elastic foundation under the wheel loads, the vehicle on springs of the
    series track + linearised Hertz stiffness.

    Parameters
    ----------
    pm : PassByModel
        The assembled model; its initial coordinates become the static state.

    Raises
    ------
    SolverError
        When Newton fails or the wheel loads do not sum to the vehicle's weight (1e-6).
    """
    import exudyn as exu
    from .vehicle import static_solution

    mbs, contact, vehicle, handles, model = pm.mbs, pm.contact, pm.vehicle, pm.handles, pm.track_model
    track, rigid, hertz = pm.geometry.track, pm.rigid_static, pm.hertz
    support = track.default_support or track.supports[0]
    k_foundation = support.series_stiffness_n_per_m() / track.nominal_spacing_m
    beta = (k_foundation / (4 * track.rail.bending_stiffness_n_m2)) ** 0.25
    k_track = 2 * k_foundation / beta
    q0 = np.array(mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Initial))
    x = model.node_x_m
    deflection = np.zeros_like(x)
    slope = np.zeros_like(x)
    for wheel in contact.wheels:
        load = rigid.loads_n[wheel.name]
        r = x - wheel.x_start_m
        a = beta * np.abs(r)
        deflection -= load * beta / (2 * k_foundation) * np.exp(-a) * (np.cos(a) + np.sin(a))
        slope -= load * beta / (2 * k_foundation) * np.exp(-a) * (-2 * beta * np.sin(a)) * np.sign(r)
    q0[model.rail_vertical_index] = deflection
    q0[model.rail_slope_index] = slope
    for j, index in enumerate(model.sleeper_index):
        if index >= 0:
            s = track.supports[j]
            rail = deflection[model.support_rail_node[j]]
            q0[index] = rail * s.k_pad_n_per_m / (s.k_pad_n_per_m + s.k_ballast_n_per_m)
    k_hertz = np.mean([1.5 * hertz[w.name] ** (2 / 3) * rigid.loads_n[w.name] ** (1 / 3) for w in contact.wheels])
    pressed = static_solution(vehicle, support_stiffness_n_per_m=1 / (1 / k_track + 1 / k_hertz))
    for index, value in handles.initial_values(mbs, pressed).items():
        q0[index] = value
    for wheel in contact.wheels:  # each wheel its static Hertz compression into the estimated rail and profile
        rail = np.interp(wheel.x_start_m, x, deflection) + wheel.centre_path.value(wheel.x_start_m)
        q0[wheel.vertical_index] = rail - (rigid.loads_n[wheel.name] / wheel.hertz_constant) ** (2 / 3)
    mbs.systemData.SetODE2Coordinates(q0, exu.ConfigurationType.Initial)
    settings = _static_settings()
    contact.static = True
    try:
        with _solver_banner_off():
            converged = mbs.SolveStatic(settings)
    except exu.SolverError:
        converged = False
    contact.static = False
    loads = sum(contact.force)
    weight = vehicle.weight_n(GRAVITY_M_S2)
    if not converged or not abs(loads - weight) <= 1e-6 * weight:
        raise _static_failure(loads, weight, support, float(-deflection.min()))
    q_static = mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Current)
    mbs.systemData.SetODE2Coordinates(q_static, exu.ConfigurationType.Initial)
    zeros = np.zeros_like(q_static)
    mbs.systemData.SetODE2Coordinates_t(zeros, exu.ConfigurationType.Initial)
    mbs.systemData.SetODE2Coordinates_tt(zeros, exu.ConfigurationType.Initial)


def _static_settings():
    """Exudyn settings of a static solve: Newton to 1e-3 N (round-off with 1e9 N/m stiffnesses is ~1e-5 N)."""
    import exudyn as exu
    settings = exu.SimulationSettings()
    settings.staticSolver.newton.relativeTolerance = 1e-9
    settings.staticSolver.newton.absoluteTolerance = 1e-3
    settings.staticSolver.newton.maxIterations = 50
    settings.staticSolver.adaptiveStep = False
    settings.staticSolver.numberOfLoadSteps = 1
    settings.staticSolver.useLoadFactor = False
    settings.staticSolver.verboseMode = 0
    settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = 1e9
    return settings


#: an estimated static rail deflection beyond this (m) means supports far too soft to carry the vehicle
#: (the Haeren track deflects 1.7 mm; the static solve worked at 0.2 m (5e4 N/m ballast) and failed at 0.3 m)
SOFT_SUPPORT_DEFLECTION_M = 0.1


def _static_failure(loads_n: float, weight_n: float, support, deflection_m: float) -> SolverError:
    """The :class:`SolverError` of a static solve that failed, with the rail deflection its supports imply.

    ``deflection_m`` is the beam-on-elastic-foundation estimate of the rail's
    static deflection under the wheels (the starting point of the solve).
    """
    pad, ballast = support.k_pad_n_per_m, support.k_ballast_n_per_m
    softer = "k_ballast_n_per_m" if ballast <= pad else "k_pad_n_per_m"
    problem = (f"the static equilibrium of the vehicle on the track did not converge (wheel loads sum to "
               f"{loads_n:.6g} N, the vehicle weighs {weight_n:.6g} N; on supports of "
               f"{support.series_stiffness_n_per_m():.3g} N/m per sleeper, pad {pad:.3g} and ballast {ballast:.3g} "
               f"N/m in series, the rail would sink by about {deflection_m:.3g} m under the wheels)")
    if deflection_m > SOFT_SUPPORT_DEFLECTION_M:
        advice = (f"the supports are too soft to carry the vehicle (a ballasted track sinks a few millimetres): "
                  f"raise track.supports.{softer}")
    else:
        advice = ("check the vehicle and track for a near-zero or an extreme stiffness, or start the wheels away "
                  "from a rail irregularity (simulation.settle_distance_m)")
    return SolverError(problem, time_reached_s=0.0, advice=advice)


@contextlib.contextmanager
def _solver_banner_off():
    """Keep Exudyn from printing its multi-line "SOLVER FAILED" banner on stdout: a failed solve is
    reported once, as a :class:`~urva_exudyn.errors.SolverError`."""
    import exudyn as exu
    before = exu.config.printToConsole
    exu.config.printToConsole = False
    try:
        yield
    finally:
        exu.config.printToConsole = before


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc="pass-by", unit="step", leave=False)


def _add_end_loads(mbs, model, end_loads: dict) -> None:
    """``LoadCoordinate`` on the y and y' of the rail nodes named in ``end_loads`` (see :func:`urva_exudyn.passby_plan.window_end_loads`)."""
    from exudyn.itemInterface import LoadCoordinate, MarkerNodeCoordinate
    for x, (force, moment) in end_loads.items():
        node = model.rail_nodes[int(np.argmin(np.abs(model.node_x_m - x)))]
        for coordinate, value in ((1, force), (3, moment)):
            marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=coordinate))
            mbs.AddLoad(LoadCoordinate(markerNumber=marker, load=float(value)))
