"""The pass-by: vehicle on track over a rail discontinuity, Exudyn generalized-alpha (paper sections 2.1, 4).

:func:`simulate` assembles the track (:mod:`urva_exudyn.track`), the vehicle
(:mod:`urva_exudyn.vehicle`) and the Hertz contact (:mod:`urva_exudyn.contact`)
in one Exudyn system, solves the static equilibrium of the vehicle on the
track, then integrates in time with the implicit generalized-alpha solver and
returns a :class:`PassBy` record.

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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InputError, SolverError
from .passby_plan import (PassByGeometry, PassBySettings, check_time_step, contact_lost_in_coarse_steps,
                          lay_track_around, passby_settings_from_table, plan_passby, segment_steps, time_segments)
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
                     verbose: int = 0, start_time_s: float = 0.0, append_solution: bool = False):
    """Exudyn ``SimulationSettings`` that converge for the stiff wheel/rail/track problem.

    * generalized-alpha with spectral radius 0.8 (0.6-1.0 changes the peaks by
      < 0.01 %), fixed step, no adaptive step reduction;
    * modified Newton (Exudyn's default; full Newton is ~4x slower) with an
      absolute residual tolerance of 1 N and a relative one of 1e-6: the default
      criterion fails at round-off with 1e9 N/m stiffnesses and sends the solver
      into endless step reductions; 1 N against 1e-3 N moves the peak motor
      acceleration and contact force of the reference pass-by by less than
      1e-5 (relative) and saves 45 % of the residual evaluations;
    * the sparse linear solver; sensors recorded at every step (the default
      write period of 0.01 s misses an impact).
    """
    import exudyn as exu
    settings = exu.SimulationSettings()
    integration = settings.timeIntegration
    steps = max(1, int(math.ceil((end_time_s - start_time_s) / time_step_s - 1e-9)))
    integration.startTime = float(start_time_s)
    integration.endTime = start_time_s + steps * time_step_s   # whole steps of exactly time_step_s
    integration.numberOfSteps = steps
    integration.generalizedAlpha.spectralRadius = float(spectral_radius)
    integration.adaptiveStep = False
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
    """An assembled pass-by model: the Exudyn system and the handles to read it (internal)."""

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


def build_passby(scenario, *, settings: PassBySettings | None = None, profile=None,
                 wheel_geometry: dict | None = None) -> PassByModel:
    """Assemble track, vehicle and contact of ``scenario`` in a new Exudyn system (no solve)."""
    from .wheel import CircularWheel, step_contact_phases, tabulate_centre_path
    from .contact import (ContactWheel, MovingContact, add_contact_elements, hertz_constant_from_linear_stiffness,
                          hertz_constant_from_radii)
    from .track import build_track, new_system
    from .vehicle import static_solution, with_conditions
    from .vehicle_build import add_body_sensors, add_passby_graphics, build_vehicle

    settings = settings or scenario.simulation
    c = scenario.conditions
    vehicle = with_conditions(scenario.vehicle, tyre_stiffness_n_per_m=c.tyre_stiffness_n_per_m,
                              wheel_radius_m=c.wheel_radius_m) if scenario.vehicle.tyre is not None else \
        with_conditions(scenario.vehicle, wheel_radius_m=c.wheel_radius_m)
    localised = profile is None and not scenario.irregularities and not wheel_geometry
    if profile is None:
        profile = scenario.rail_profile()
    contacts = vehicle.contact_bodies
    offsets = [b.x_m for b in contacts]
    radius = max(b.wheel_radius_m or c.wheel_radius_m for b in contacts)
    phases = None
    if c.step_height_m > 0 and c.step_length_m > 0:
        phases = step_contact_phases(radius, c.step_height_m, c.step_length_m, c.step_position_m).as_array()
    reach = (0.0, 0.0) if phases is None else (c.step_position_m - phases[0], phases[3] - c.step_position_m)
    geometry = plan_passby(scenario.track, offsets, c.speed_m_s, c.step_position_m, reach, settings)
    check_time_step(settings.time_step_s, geometry.contact_duration_s)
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
    handles = build_vehicle(mbs, vehicle, gravity=gravity)
    x_min = geometry.x_reference_start_m + min(offsets) - 1.0
    x_max = geometry.x_reference_start_m + max(offsets) + c.speed_m_s * geometry.end_time_s + 1.0
    travel = {h.body: (geometry.x_reference_start_m + h.x_m, geometry.x_reference_start_m + h.x_m
                       + c.speed_m_s * geometry.end_time_s) for h in handles.contacts}
    contact_elements = {h.body: add_contact_elements(mbs, model, h.node, h.vertical_coordinate,
                                                     travel[h.body][0] - 0.01, travel[h.body][1] + 0.01)
                        for h in handles.contacts}
    ballast_sensors = [mbs.AddSensor(SensorObject(objectNumber=b, storeInternal=True, writeToFile=False,
                                                  outputVariableType=exu.OutputVariableType.Force))
                       if b is not None else None for b in model.ballast_connectors]
    body_sensors = add_body_sensors(mbs, handles)
    graphics = add_passby_graphics(mbs, handles, vehicle, model, profile, x_start_m=geometry.x_reference_start_m,
                                   speed_m_s=c.speed_m_s, wheel_radius_m=c.wheel_radius_m, x_range_m=(x_min, x_max))
    mbs.Assemble()
    model.read_indices(mbs)
    indices = handles.coordinate_indices(mbs)

    wheels = []
    for body in contacts:
        wheel_shape = (wheel_geometry or {}).get(body.name) or CircularWheel(body.wheel_radius_m or c.wheel_radius_m)
        x0 = geometry.x_reference_start_m + body.x_m
        x1 = x0 + c.speed_m_s * geometry.end_time_s
        table = tabulate_centre_path(profile, wheel_shape, x0 - 0.01, x1 + 0.01, settings.path_resolution_m)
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
                       localised=localised, graphics=graphics)


def simulate(scenario, *, settings: PassBySettings | None = None, solution_file: str | Path | None = None,
             profile=None, wheel_geometry: dict | None = None, progress: bool = False) -> PassBy:
    """Simulate the pass-by of ``scenario`` (a :class:`urva_exudyn.scenario.Scenario`).

    ``profile`` (a rail profile of :mod:`urva_exudyn.rail_profile`) replaces the
    scenario's rail-head geometry; ``wheel_geometry`` maps contact-body names to
    wheel objects (e.g. a ``FlattedWheel``) for non-circular wheels.
    """
    pm = build_passby(scenario, settings=settings, profile=profile, wheel_geometry=wheel_geometry)
    mbs, contact, model, track = pm.mbs, pm.contact, pm.track_model, pm.geometry.track
    settings = pm.settings
    started = time.process_time()
    solve_static(pm)
    wheels = contact.wheels
    static_loads = {w.name: f for w, f in zip(wheels, contact.force)}
    static_ballast = sum(_connector_force(mbs, b) for b in model.ballast_connectors if b is not None)

    segments = time_segments(pm)
    n_fine = max(1, int(math.ceil(pm.geometry.end_time_s / settings.time_step_s - 1e-9)))
    bar = _progress(sum(segment_steps(seg) for seg in segments), progress)
    contact_t, contact_values = [0.0], [[list(contact.force), list(contact.penetration), list(contact.rail_deflection)]]
    rail_frames = _RailSampler(mbs, model.rail_vertical_index, model.rail_slope_index, settings.solution_period_s,
                               settings.time_step_s)

    def post_step(mbs_, t):
        contact_t.append(t)
        contact_values.append([list(contact.force), list(contact.penetration), list(contact.rail_deflection)])
        rail_frames.sample(t)
        if bar is not None and len(contact_t) % 500 == 0:
            bar.update(500)
        return True

    mbs.SetPostStepUserFunction(post_step)
    import exudyn as exu
    pieces = []
    # one binary solution file per segment, joined at the end (Exudyn 1.13.6 overwrites a binary file on append)
    parts = [None] * len(segments) if not solution_file else \
        [str(solution_file)] if len(segments) == 1 else [f"{solution_file}.part{k}" for k in range(len(segments))]
    try:
        for k, (t0, t1, h) in enumerate(segments):
            rail_frames.segment(t0, t1)
            run_settings = dynamic_settings(t1, h, start_time_s=t0, spectral_radius=settings.spectral_radius,
                                            solution_file=parts[k], solution_period_s=settings.solution_period_s)
            with _solver_banner_off():
                mbs.SolveDynamic(run_settings, updateInitialValues=True)
            pieces.append(_read_segment(mbs, pm))
        if len(parts) > 1 and solution_file:
            join_solution_files(parts, solution_file)
    except (exu.SolverError, exu.ModelError) as exc:
        cause = getattr(exc, "__context__", None)
        if isinstance(cause, InputError):
            raise cause from None
        if h > settings.time_step_s:
            step = (f"there the step was simulation.coarse_time_step_s = {h:g} s: set a smaller one "
                    "(0: the fine step throughout)")
        else:
            step = f"there the step was simulation.time_step_s = {h:g} s: set a smaller one"
        raise SolverError("the generalized-alpha solver did not converge", time_reached_s=contact_t[-1],
                          advice=f"{step}, or check the parameters for a near-zero or an extreme "
                                 "stiffness") from None
    finally:
        if bar is not None:
            bar.close()
        if solution_file and len(parts) > 1:
            for part in parts:
                Path(part).unlink(missing_ok=True)
    cpu = time.process_time() - started
    lost_at = contact_lost_in_coarse_steps(segments, settings.time_step_s, contact_t, contact_values)
    if lost_at is not None:   # a landing is an impact: solve again with the fine step throughout
        fine = simulate(scenario, settings=dataclasses.replace(settings, coarse_time_step_s=None),
                        solution_file=solution_file, profile=profile, wheel_geometry=wheel_geometry,
                        progress=progress)
        fine.info["fine_throughout"] = (f"a wheel was off the rail at t = {lost_at:.6g} s, in a coarse step: "
                                        "solved again with the fine step throughout")
        return dataclasses.replace(fine, cpu_time_s=fine.cpu_time_s + cpu)

    time_s = np.arange(n_fine + 1) * settings.time_step_s
    bodies = uniform_bodies(pieces, time_s)
    sleeper_force = uniform_samples(np.concatenate([p["time"] for p in pieces]),
                             np.concatenate([p["sleepers"] for p in pieces], axis=1), time_s)
    values = np.array(contact_values)  # (n_recorded, 3, n_wheels)
    record = uniform_samples(np.array(contact_t), np.moveaxis(values, 0, -1), time_s)
    record[0] = np.maximum(record[0], 0.0)   # a spline through coarse samples can dip below zero force
    records = tuple(WheelRecord(name=w.name, x_start_m=w.x_start_m, hertz_constant=w.hertz_constant,
                                static_load_n=static_loads[w.name], force_n=record[0, k], penetration_m=record[1, k],
                                rail_deflection_m=record[2, k])
                    for k, w in enumerate(wheels))
    gravity = GRAVITY_M_S2
    weight = (pm.vehicle.weight_n(gravity) + track.rail.mass_per_length_kg_m * (track.rail_end_m - track.rail_start_m)
              * gravity + sum(s.sleeper_mass_kg for s in track.present) * gravity)
    return PassBy(time_s=time_s, speed_m_s=pm.speed_m_s, bodies=bodies, wheels=records,
                  sleeper_x_m=track.positions_m, sleeper_force_n=sleeper_force, track=track,
                  static_wheel_loads_n=static_loads, static_ballast_force_n=-static_ballast, weight_n=weight,
                  step_position_m=pm.step_position_m, phases_m=pm.phases_m, hertz_source=pm.hertz_source,
                  time_step_s=settings.time_step_s, cpu_time_s=cpu,
                  solution_file=str(solution_file) if solution_file else None,
                  info={"contact_calls": contact.calls, "steps": sum(segment_steps(seg) for seg in segments),
                        "segments": [list(seg) for seg in segments], "sleepers": len(track.supports),
                        "coordinates": mbs.systemData.ODE2Size(),
                        **_track_model_note(track, settings)},
                  rail=RailHistory(time_s=np.array(rail_frames.time_s), node_x_m=model.node_x_m.copy(),
                                   deflection_m=np.array(rail_frames.deflection_m), slope=np.array(rail_frames.slope)))


class _RailSampler:
    """Rail node deflections at the frames of the solution file (bounded memory: one frame per period).

    Exudyn writes a segment's start, every ``period_s`` after it, and its end;
    the sampler records the states at the same times (the static state at t = 0).
    """

    def __init__(self, mbs, vertical_index: np.ndarray, slope_index: np.ndarray, period_s: float,
                 time_step_s: float):
        self.mbs, self.index, self.slope_index, self.period_s = mbs, vertical_index, slope_index, period_s
        self.tolerance_s = 0.25 * min(time_step_s, period_s)
        self.start_s, self.next_s, self.end_s = 0.0, 0.0, math.inf
        self.time_s, self.deflection_m, self.slope = [], [], []
        self.sample(0.0)

    def segment(self, start_s: float, end_s: float) -> None:
        self.start_s, self.next_s, self.end_s = start_s, start_s + self.period_s, end_s

    def sample(self, t: float) -> None:
        if t < self.next_s - self.tolerance_s and t < self.end_s - self.tolerance_s:
            return
        self.time_s.append(t)
        q = np.asarray(self.mbs.systemData.GetODE2Coordinates())
        self.deflection_m.append(q[self.index])
        self.slope.append(q[self.slope_index])
        periods = math.floor((t - self.start_s + self.tolerance_s) / self.period_s) + 1
        self.next_s = self.start_s + periods * self.period_s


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


def _track_model_note(track: Track, settings: PassBySettings) -> dict:
    """``{"track_model": ...}`` saying how a track beyond the paper's model was simulated (empty for the
    paper's Euler-Bernoulli rail with viscous dampers)."""
    if track.rail.theory == "euler_bernoulli" and not track.has_loss_factors:
        return {}
    return {"track_model": {"rail": track.rail.describe(),
                            "damping": track.damping_description(settings.loss_factor_frequency_hz)}}


def _connector_force(mbs, connector: int) -> float:
    import exudyn as exu
    return float(mbs.GetObjectOutput(connector, exu.OutputVariableType.Force))


def solve_static(pm: PassByModel) -> None:
    """Static equilibrium of vehicle and track under gravity, wheels pressed into the rail.

    Hertz stiffness is zero at zero compression, so Newton starts from an
    estimate with every wheel already in contact: the rail deflection of a beam
    on elastic foundation under the wheel loads, the vehicle on springs of the
    series track + linearised Hertz stiffness.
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
    settings = exu.SimulationSettings()
    settings.staticSolver.newton.relativeTolerance = 1e-9
    settings.staticSolver.newton.absoluteTolerance = 1e-3   # N: round-off with 1e9 N/m stiffnesses is ~1e-5 N
    settings.staticSolver.newton.maxIterations = 50
    settings.staticSolver.adaptiveStep = False
    settings.staticSolver.numberOfLoadSteps = 1
    settings.staticSolver.useLoadFactor = False
    settings.staticSolver.verboseMode = 0
    settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = 1e9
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
