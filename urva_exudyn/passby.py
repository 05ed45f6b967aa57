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
from .tomlio import Table
from .track import DEFAULT_LOSS_FACTOR_FREQUENCY_HZ, GRAVITY_M_S2, Track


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
# Settings of a pass-by ([simulation] table of a scenario)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class PassBySettings:
    """How a pass-by is simulated (the scenario's ``[simulation]`` table)."""

    time_step_s: float = 2e-5              # resolves the 1 mm x 5 mm step at 10 m/s: peaks within 0.03 % of 1e-5 s
    coarse_time_step_s: float | None = 1e-4  # away from the impacts (None: time_step_s throughout)
    fine_before_s: float = 0.002           # fine steps from this long before each wheel's encounter ...
    fine_after_s: float = 0.02             # ... to this long after its departure
    spectral_radius: float = 0.8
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


def passby_settings_from_table(table: Table) -> PassBySettings:
    d = PassBySettings()
    duration = table.raw("duration_s", None)
    coarse = table.raw("coarse_time_step_s", d.coarse_time_step_s)
    settings = PassBySettings(
        time_step_s=table.positive("time_step_s", d.time_step_s),
        coarse_time_step_s=None if coarse is None or coarse == 0 else table.positive("coarse_time_step_s", coarse),
        fine_before_s=table.nonnegative("fine_before_s", d.fine_before_s),
        fine_after_s=table.nonnegative("fine_after_s", d.fine_after_s),
        spectral_radius=table.number("spectral_radius", d.spectral_radius, minimum=0.0, maximum=1.0),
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
    )
    table.finish()
    return settings


# ---------------------------------------------------------------------------
# The record
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class WheelRecord:
    """Contact history of one wheel."""

    name: str
    x_start_m: float
    hertz_constant: float
    static_load_n: float
    force_n: np.ndarray
    penetration_m: np.ndarray
    rail_deflection_m: np.ndarray

    @property
    def in_contact(self) -> np.ndarray:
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
    solution file.
    """

    time_s: np.ndarray        # (n_frames,)
    node_x_m: np.ndarray      # (n_nodes,)
    deflection_m: np.ndarray  # (n_frames, n_nodes)
    slope: np.ndarray         # (n_frames, n_nodes): dy/dx, for the Hermite shape between the nodes


@dataclass(frozen=True)
class PassBy:
    """Everything a pass-by produced (SI units, vertical up, accelerations dynamic)."""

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
        for w in self.wheels:
            if w.name == name:
                return w
        raise KeyError(f"no contact wheel {name!r} (have {', '.join(w.name for w in self.wheels)})")

    def phase_times_s(self, wheel: str) -> np.ndarray | None:
        """Times at which ``wheel`` reaches the four contact phases of the step."""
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


# ---------------------------------------------------------------------------
# Geometry of the pass-by
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class PassByGeometry:
    x_reference_start_m: float   # vehicle reference point at t = 0
    end_time_s: float
    track: Track
    contact_duration_s: float | None


def plan_passby(track: Track, wheel_offsets_m: list[float], speed_m_s: float, step_position_m: float,
                step_reach_m: tuple[float, float], settings: PassBySettings) -> PassByGeometry:
    """Where the vehicle starts, how long the record is, and on which sleepers.

    ``step_reach_m`` = (encounter offset before the step, departure offset after it)
    of the wheel-centre path, e.g. (sqrt(2Rh), l + sqrt(2Rh)) for a step.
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
    """
    spacing = track.nominal_spacing_m
    first = math.floor((x_from + track.end_overhang_m) / spacing)
    last = math.ceil((x_to - track.end_overhang_m) / spacing)
    given = {round(s.position_m / spacing): s for s in track.supports
             if abs(s.position_m / spacing - round(s.position_m / spacing)) < 1e-6}
    default = track.default_support or track.supports[0]
    supports = tuple(dataclasses.replace(given.get(k, default), position_m=k * spacing) for k in range(first, last + 1))
    return dataclasses.replace(track, supports=supports)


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
    from .contact import ContactWheel, MovingContact, hertz_constant_from_linear_stiffness, hertz_constant_from_radii
    from .track import build_track, new_system
    from .vehicle import static_solution, with_conditions
    from .vehicle_build import add_body_sensors, build_vehicle
    from .vehicle_graphics import add_passby_graphics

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
    _check_time_step(settings.time_step_s, geometry.contact_duration_s)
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
    from exudyn.itemInterface import LoadCoordinate, MarkerNodeCoordinate, SensorObject
    container, mbs = new_system()
    model = build_track(mbs, track, gravity_m_s2=gravity, loss_factor_frequency_hz=settings.loss_factor_frequency_hz)
    handles = build_vehicle(mbs, vehicle, gravity=gravity)
    wheel_loads = {h.body: mbs.AddLoad(LoadCoordinate(markerNumber=h.marker_vertical, load=0.0))
                   for h in handles.contacts}
    x_min = geometry.x_reference_start_m + min(offsets) - 1.0
    x_max = geometry.x_reference_start_m + max(offsets) + c.speed_m_s * geometry.end_time_s + 1.0
    rail_loads = {(node, coordinate): mbs.AddLoad(LoadCoordinate(markerNumber=mbs.AddMarker(
        MarkerNodeCoordinate(nodeNumber=node, coordinate=coordinate)), load=0.0))
        for node, coordinate in model.contact_coordinates(x_min, x_max)}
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
                                   hertz_constant=hertz[body.name], centre_path=table, load=wheel_loads[body.name]))
    loads_by_index = {mbs.GetNodeODE2Index(node) + coordinate: load for (node, coordinate), load in rail_loads.items()}
    contact = MovingContact(wheels, c.speed_m_s, model, loads_by_index, mbs.systemData.ODE2Size())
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
    bar = _progress(sum(_steps(seg) for seg in segments), progress)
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
            _join_solution_files(parts, solution_file)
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
    lost_at = _contact_lost_in_coarse_steps(segments, settings.time_step_s, contact_t, contact_values)
    if lost_at is not None:   # a landing is an impact: solve again with the fine step throughout
        fine = simulate(scenario, settings=dataclasses.replace(settings, coarse_time_step_s=None),
                        solution_file=solution_file, profile=profile, wheel_geometry=wheel_geometry,
                        progress=progress)
        fine.info["fine_throughout"] = (f"a wheel was off the rail at t = {lost_at:.6g} s, in a coarse step: "
                                        "solved again with the fine step throughout")
        return dataclasses.replace(fine, cpu_time_s=fine.cpu_time_s + cpu)

    time_s = np.arange(n_fine + 1) * settings.time_step_s
    bodies = _uniform_bodies(pieces, time_s)
    sleeper_force = _uniform(np.concatenate([p["time"] for p in pieces]),
                             np.concatenate([p["sleepers"] for p in pieces], axis=1), time_s)
    values = np.array(contact_values)  # (n_recorded, 3, n_wheels)
    record = _uniform(np.array(contact_t), np.moveaxis(values, 0, -1), time_s)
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
                  info={"contact_calls": contact.calls, "steps": sum(_steps(seg) for seg in segments),
                        "segments": [list(seg) for seg in segments], "sleepers": len(track.supports),
                        "coordinates": mbs.systemData.ODE2Size(),
                        **_track_model_note(track, settings)},
                  rail=RailHistory(time_s=np.array(rail_frames.time_s), node_x_m=model.node_x_m.copy(),
                                   deflection_m=np.array(rail_frames.deflection_m), slope=np.array(rail_frames.slope)))


def _join_solution_files(parts: list[str], target) -> None:
    """Join binary Exudyn solution files of consecutive segments into one (the first's header, the last's end).

    A binary solution file is a header ending with the string "EndOfHeader",
    rows of [index n, n reals: time, coordinates, ...], an index -1 and a
    closing record.  A segment starts with the state its predecessor ended
    with: that repeated row is dropped.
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


def time_segments(pm: "PassByModel") -> list[tuple[float, float, float]]:
    """(start, end, step) of the solve: fine steps around each wheel's contact with the step, coarse elsewhere.

    The fine step (``time_step_s``) covers, for every contact wheel, the time
    from ``fine_before_s`` before its encounter with the step to ``fine_after_s``
    after its departure; the rest of the record (settling, the decay between and
    after the impacts) uses ``coarse_time_step_s``.  Without a step (roughness,
    flats, any [[irregularity]] besides the step, at rest) or without a coarse step
    the fine step is used throughout.
    Segment ends are rounded to whole fine steps, so every segment is a whole
    number of its own steps and the record can be put on the fine grid.
    """
    s = pm.settings
    end = math.ceil(pm.geometry.end_time_s / s.time_step_s - 1e-9) * s.time_step_s
    coarse = s.coarse_time_step_s
    if (coarse is None or coarse <= s.time_step_s or pm.phases_m is None or pm.speed_m_s <= 0
            or not pm.localised):
        return [(0.0, end, s.time_step_s)]
    windows = []
    for wheel in pm.contact.wheels:
        t_enc = (pm.phases_m[0] - wheel.x_start_m) / pm.speed_m_s - s.fine_before_s
        t_dep = (pm.phases_m[3] - wheel.x_start_m) / pm.speed_m_s + s.fine_after_s
        if t_enc < end:
            windows.append((max(t_enc, 0.0), min(t_dep, end)))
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


def _contact_lost_in_coarse_steps(segments, fine_step_s: float, times_s: list, values: list) -> float | None:
    """The first time (s) at which a wheel was off the rail inside a coarse segment, or None.

    The coarse step is only valid away from impacts; a wheel in flight lands
    with an impact that the coarse step does not resolve.  ``values`` holds
    (force, penetration, rail deflection) per wheel at each of ``times_s``.
    """
    t = np.asarray(times_s)
    off = np.any(np.asarray(values)[:, 1, :] <= 0, axis=1)
    for t0, t1, h in segments:
        if h > fine_step_s * (1 + 1e-9):
            inside = off & (t > t0 + 1e-12) & (t <= t1 + 1e-12)
            if inside.any():
                return float(t[np.argmax(inside)])
    return None


def _steps(segment) -> int:
    t0, t1, h = segment
    return max(1, int(round((t1 - t0) / h)))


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


def _uniform(t: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Values (..., n) at times t (increasing, possibly repeated at segment joins) on the uniform grid.

    Samples already on the grid are taken as they are; those of coarse
    segments are interpolated with a cubic spline (the coarse step resolves the
    content there: it is used only away from the impacts).
    """
    from scipy.interpolate import CubicSpline
    t, keep = np.unique(np.round(t, 12), return_index=True)
    values = np.asarray(values)[..., keep]
    if len(t) == len(grid) and np.allclose(t, grid, atol=1e-12):
        return values
    return CubicSpline(t, values, axis=-1)(grid)


def _uniform_bodies(pieces: list[dict], grid: np.ndarray) -> dict:
    import dataclasses
    t = np.concatenate([p["time"] for p in pieces])
    out = {}
    for name, first in pieces[0]["bodies"].items():
        fields = {}
        for f in dataclasses.fields(first):
            if f.name in ("name", "time_s") or getattr(first, f.name) is None:
                continue
            fields[f.name] = _uniform(t, np.concatenate([getattr(p["bodies"][name], f.name) for p in pieces]), grid)
        out[name] = dataclasses.replace(first, time_s=grid, **fields)
    return out


def _check_time_step(time_step_s: float, contact_duration_s: float | None) -> None:
    if contact_duration_s is None:
        return
    limit = contact_duration_s / 20
    if time_step_s > limit:
        raise InputError(f"is too coarse for the contact: the wheel passes the discontinuity in "
                         f"{contact_duration_s * 1e3:.3g} ms, and a time step of at most a twentieth of that "
                         f"({limit:.3g} s) is needed; set simulation.time_step_s <= {limit:.3g}",
                         field="simulation.time_step_s", value=time_step_s)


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
