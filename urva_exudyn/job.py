"""The whole job: pass-by, then sleeper forces -> soil -> ground velocity, indicators, files.

``urva run`` calls :func:`run` and :func:`write_run`; a sweep calls
:func:`run_case`.  Stages and their wall times (``stage_times_s``):

1. ``passby``: :func:`urva_exudyn.passby.simulate` (Exudyn, generalized-alpha);
2. ``soil``: :func:`urva_exudyn.soil.propagate` of the force each sleeper puts
   into the ground (the whole ballast force onto the whole sleeper, as the paper reads)
   to the scenario's receivers;
3. ``metrics``: :func:`urva_exudyn.metrics.indicators` of every ground channel;
4. ``plots``: the figures of section 4 (written by :func:`write_run`).
"""
from __future__ import annotations

import math
import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InputError
from .files import write_csv, write_json
from .metrics import indicators
from .soil import propagate, surface_map

__all__ = ["RunResult", "run", "ground_motion", "RECORD_PERIODS", "check_record_length", "write_run",
           "wave_field_map", "write_wave_field", "write_vtk", "run_case", "text_summary"]


@dataclass(frozen=True)
class RunResult:
    """A pass-by and the ground motion it causes, with the standard indicators.

    Attributes
    ----------
    scenario : urva_exudyn.scenario.Scenario
        The scenario that was run.
    passby : urva_exudyn.passby.PassBy
        The pass-by: body signals, contact forces, sleeper forces.
    ground : urva_exudyn.soil.GroundMotion
        Displacement and velocity at every receiver (m, m/s, vertical up).
    receiver_names : tuple of str
        The receivers' names, in the order of ``ground``'s rows.
    indicators : dict
        Receiver name -> its indicators (:func:`urva_exudyn.metrics.indicators`).
    indicator_window_s : float
        Running r.m.s. window of the indicators, s.
    stage_times_s : dict
        Wall time of each stage (``passby``, ``soil``, ``metrics``, ``plots``), s.
    """

    scenario: object
    passby: object                 # simulate.PassBy
    ground: object                 # soil.GroundMotion
    receiver_names: tuple[str, ...]
    indicators: dict               # receiver name -> indicators dict
    indicator_window_s: float
    stage_times_s: dict = field(default_factory=dict)

    def ground_velocity(self, name: str) -> np.ndarray:
        """The vertical ground velocity at one receiver.

        Parameters
        ----------
        name : str
            A receiver's name (one of ``receiver_names``).

        Returns
        -------
        numpy.ndarray
            Velocity on the ground's time grid, m/s (up).

        Raises
        ------
        ValueError
            If ``name`` is not a receiver's.
        """
        return self.ground.velocity_m_s[self.receiver_names.index(name)]

    def summary(self) -> dict:
        """The scalar results of ``summary.json`` (keys listed in the README)."""
        pb = self.passby
        out: dict = {}
        acc_peaks = {name: float(np.max(np.abs(b.acceleration_m_s2))) for name, b in pb.bodies.items()}
        motor = self.scenario.vehicle.motor_body.name
        out["motor_wheel_acc_peak_m_s2"] = acc_peaks[motor]
        out["motor_wheel_body"] = motor
        out["acc_peak_by_body_m_s2"] = acc_peaks
        out["contact_force_peak_n"] = float(max(w.force_n.max() for w in pb.wheels))
        out["contact_force_peak_by_wheel_n"] = {w.name: float(w.force_n.max()) for w in pb.wheels}
        out["contact_lost"] = {w.name: bool(np.any(~w.in_contact)) for w in pb.wheels}
        out["sleeper_force_peak_n"] = float(pb.sleeper_force_n.max())
        for name, velocity in zip(self.receiver_names, self.ground.velocity_m_s):
            out[f"{name.replace('ground_vel_z_', 'ground_vel_peak_')}_m_s"] = float(np.max(np.abs(velocity)))
        out["indicators"] = self.indicators
        out["indicator_window_s"] = self.indicator_window_s
        out["receivers"] = {n: {"x_m": float(x), "y_m": float(y)}
                            for n, (x, y) in zip(self.receiver_names, self.ground.receivers_xy_m)}
        out["static_wheel_loads_n"] = {k: float(v) for k, v in pb.static_wheel_loads_n.items()}
        out["hertz"] = pb.hertz_source
        if "track_model" in pb.info:   # a Timoshenko rail or loss factors: how the pass-by represented them
            out["track_model"] = pb.info["track_model"]
        out["conditions"] = dict(vars(self.scenario.conditions))
        phases = {w.name: pb.phase_times_s(w.name) for w in pb.wheels}
        out["contact_phase_times_s"] = {k: (None if v is None else [float(x) for x in v]) for k, v in phases.items()}
        out["sleepers"] = int(len(pb.sleeper_x_m))
        out["time_step_s"] = pb.time_step_s
        out["simulated_time_s"] = float(pb.time_s[-1])
        out["passby_cpu_s_per_simulated_s"] = pb.cpu_time_s / max(float(pb.time_s[-1]), 1e-12)
        model = self.ground.model
        out["soil"] = {"frequency_max_hz": self.ground.frequency_max_hz,
                       "green": model.green.name if model is not None else self.scenario.soil_model.green,
                       "coupling": self.scenario.soil_model.coupling,
                       "self_term": self.scenario.soil_model.self_term,
                       "richardson": self.scenario.soil_model.richardson,
                       "sleeper_force_factor": self.scenario.soil_model.sleeper_force_factor,
                       "subdisks": [self.ground.mesh.n_x, self.ground.mesh.n_y], "padding": self.ground.padding}
        profile = getattr(getattr(model, "green", None), "profile", None)
        if profile is not None:
            out["soil"]["profile"] = profile.describe()
        out["stage_times_s"] = dict(self.stage_times_s)
        out["wall_time_s"] = float(sum(self.stage_times_s.values()))
        return out

    def columns(self) -> dict[str, np.ndarray]:
        """``signals.csv``: the pass-by's channels and the ground velocity at every receiver."""
        columns = self.passby.columns()
        for name, velocity in zip(self.receiver_names, self.ground.velocity_m_s):
            columns[f"{name}_m_s"] = velocity
        return columns


def run(scenario, *, solution_file: str | Path | None = None, progress: bool = False) -> RunResult:
    """Pass-by, soil and indicators of ``scenario`` (no files; see :func:`write_run`).

    Parameters
    ----------
    scenario : urva_exudyn.scenario.Scenario
        What to run (:func:`urva_exudyn.load_scenario`).
    solution_file : str or Path, optional
        Where Exudyn writes its solution file (for the viewer); none by default.
    progress : bool
        Show progress bars.

    Returns
    -------
    RunResult
        The pass-by, the ground motion at the scenario's receivers and their
        indicators (on a record extended with rest to at least 1 s).

    Raises
    ------
    InputError
        If the scenario cannot be run as given (e.g. a record too short for
        the soil stage, :func:`check_record_length`).
    SolverError
        If the pass-by's solver fails.
    """
    from .passby import simulate

    times = {}
    started = time.perf_counter()
    passby = simulate(scenario, solution_file=solution_file, progress=progress)
    times["passby"] = time.perf_counter() - started

    started = time.perf_counter()
    receivers = scenario.receivers
    ground = ground_motion(scenario, passby, progress=progress)
    times["soil"] = time.perf_counter() - started

    started = time.perf_counter()
    t, velocity, window = _at_least(ground.time_s, ground.velocity_m_s, 1.0)
    values = {r.name: indicators(t, velocity[i], window_s=window) for i, r in enumerate(receivers)}
    times["metrics"] = time.perf_counter() - started
    return RunResult(scenario=scenario, passby=passby, ground=ground, receiver_names=tuple(r.name for r in receivers),
                     indicators=values, indicator_window_s=window, stage_times_s=times)


def ground_motion(scenario, passby, *, soil=None, receivers_xy_m=None, subdivisions=None,
                  progress: bool = False, transfer_grid: str = "record"):
    """The ground motion a pass-by causes: the soil stage of ``urva run``, of the diagnosis and of the blind trial.

    The force each sleeper puts into the ground (``passby.sleeper_force_n``,
    times the scenario's ``soil_model.sleeper_force_factor``) is propagated by
    :func:`urva_exudyn.soil.propagate` with the soil model of the scenario's
    ``[soil_model]`` table (:meth:`urva_exudyn.scenario.SoilModel.ground`),
    to the scenario's receivers.

    Parameters
    ----------
    scenario : Scenario
        Gives the soil, the ``[soil_model]`` options and the receivers.
    passby : PassBy
        The pass-by (sleeper positions and sizes, force histories).
    soil : Soil or LayeredSoil, optional
        Replaces the scenario's soil (the diagnosis's soil effects).
    receivers_xy_m : array (n, 2), optional
        Receiver positions (x along the track, y from the centreline, m);
        default: the scenario's ``[[receiver]]`` points.
    subdivisions : (n_x, n_y), optional
        Subdisk mesh of a sleeper; default: advised for the soil (eq. 11).
    progress : bool
        Show a progress bar.
    transfer_grid : {"record", "response"}
        Where the soil's transfer is computed (:func:`urva_exudyn.soil.propagate`; "record", the
        default, is ``urva run``'s; "response" is faster and approximate, for searches).

    Returns
    -------
    GroundMotion
        Displacement and velocity (m, m/s, vertical up) at every receiver.

    Raises
    ------
    InputError
        If the record is too short for the soil stage (:func:`check_record_length`)
        or the soil model's options are not allowed.
    """
    check_record_length(passby.time_s, scenario.soil_model.frequency_max_hz)
    if receivers_xy_m is None:
        receivers_xy_m = np.array([[r.x_m, r.y_m] for r in scenario.receivers]).reshape(-1, 2)
    track = passby.track
    options = scenario.soil_model
    model = options.ground(soil if soil is not None else scenario.soil)
    return propagate(passby.time_s, options.sleeper_force_factor * passby.sleeper_force_n, passby.sleeper_x_m,
                     model, receivers_xy_m, sleeper_width_m=track.sleeper_width_m,
                     sleeper_length_m=track.sleeper_length_m, frequency_max_hz=options.frequency_max_hz,
                     subdivisions=subdivisions, quiet=not progress, transfer_grid=transfer_grid)


#: the record must hold this many periods of the soil stage's frequency limit
RECORD_PERIODS = 10


def check_record_length(time_s: np.ndarray, frequency_max_hz: float) -> None:
    """Refuse a pass-by record too short for the soil stage's band limit (InputError).

    The low-pass at ``frequency_max_hz`` smears the ground motion over about
    1 / f_max, so on a record shorter than a few such periods the ground motion
    is that of the padding around the record (held, ramped to zero), not of the
    pass-by.  ``RECORD_PERIODS`` = 10 periods are required: the error of the
    ground velocity on a record of T s against a long record, by T f_max, is
    measured by ``benchmarks/bench_soil_record_length.py`` (numbers in the
    README, "At the edges of the model").

    Parameters
    ----------
    time_s : array (n_t,)
        The pass-by's uniform time grid, s.
    frequency_max_hz : float
        The soil stage's frequency limit (``soil_model.frequency_max_hz``), Hz.

    Raises
    ------
    InputError
        If the record lasts less than ``RECORD_PERIODS / frequency_max_hz``:
        on ``soil_model.frequency_max_hz`` when a higher limit below the
        Nyquist frequency would do, else on ``simulation.duration_s``.
    """
    duration = float(time_s[-1] - time_s[0])
    needed_s = RECORD_PERIODS / frequency_max_hz
    if duration >= needed_s:
        return
    lowest_hz = RECORD_PERIODS / duration if duration > 0 else math.inf
    nyquist_hz = 0.5 / float(time_s[1] - time_s[0])
    why = (f"the soil stage's band limit smears the ground motion over about 1/f_max, so the record must last "
           f"at least {RECORD_PERIODS}/f_max (on a shorter one the ground motion is that of the padding around it)")
    if lowest_hz <= nyquist_hz:
        raise InputError(f"is too low for the record of {duration:.3g} s: {why}; set soil_model.frequency_max_hz "
                         f">= {lowest_hz:.3g} Hz, or make the record at least {needed_s:.3g} s long "
                         "(simulation.duration_s)", field="soil_model.frequency_max_hz", value=frequency_max_hz)
    raise InputError(f"the record of {duration:.3g} s is too short for the soil stage: {why}, "
                     f"{needed_s:.3g} s at {frequency_max_hz:g} Hz; set simulation.duration_s >= {needed_s:.3g}",
                     field="simulation.duration_s", value=duration)


def _at_least(time_s: np.ndarray, signals: np.ndarray, duration_s: float):
    """Extend a record with rest (zeros) after its end to ``duration_s``, so that 1 s indicators exist.

    The pass-by record ends after the vibration has decayed (``decay_time_s``),
    so the ground is at rest after it: appending zeros does not change PPV or
    band energies, and the 1 s running r.m.s. is the DIN/ISO one.
    """
    dt = time_s[1] - time_s[0]
    n_needed = int(np.ceil(duration_s / dt)) + 1
    if len(time_s) >= n_needed:
        return time_s, signals, duration_s
    padded = np.zeros(signals.shape[:-1] + (n_needed,))
    padded[..., :signals.shape[-1]] = signals
    return time_s[0] + dt * np.arange(n_needed), padded, duration_s


def write_run(result: RunResult, out_dir: Path, *, plots: bool = True) -> dict:
    """Write summary.json, signals.csv and the figures into ``out_dir`` (a staging folder).

    Parameters
    ----------
    result : RunResult
        The run to write; its ``stage_times_s`` gains ``plots``.
    out_dir : Path
        An existing folder.
    plots : bool
        Write the figures of section 4 (PNG).

    Returns
    -------
    dict
        The summary written to ``summary.json`` (:meth:`RunResult.summary`).
    """
    out_dir = Path(out_dir)
    started = time.perf_counter()
    if plots:
        from . import plots as figures
        figures.save_run_figures(result, out_dir)
    result.stage_times_s["plots"] = time.perf_counter() - started
    write_csv(out_dir / "signals.csv", result.columns())
    summary = result.summary()
    write_json(out_dir / "summary.json", summary)
    return summary


def wave_field_map(result: RunResult, *, half_width_m: float = 10.0, points: int = 25, frames: int = 40,
                   frequency_max_hz: float = 200.0):
    """The ground wave field around the step (paper Figure 4) as a :class:`urva_exudyn.soil.SurfaceMap`.

    A ``points`` x ``points`` grid over +-``half_width_m`` around the step,
    ``frames`` frames from 10 ms before the leading wheel's encounter to 120 ms
    after it (the Rayleigh wave needs ~65 ms to cross 10 m at Haeren), up to
    ``frequency_max_hz`` (200 Hz: the wave pattern, with a coarser sleeper
    mesh than the 500 Hz one of the receivers).  The sleepers
    act independently here (no coupling through the soil).

    Parameters
    ----------
    result : RunResult
        The run whose sleeper forces drive the ground.
    half_width_m : float
        Half the side of the square grid, centred on the step, m.
    points : int
        Grid points along each side.
    frames : int
        Frames of the map, evenly spaced over the 130 ms window.
    frequency_max_hz : float
        The soil stage's frequency limit for the map, Hz.

    Returns
    -------
    urva_exudyn.soil.SurfaceMap
        Vertical surface velocity on the grid, frame by frame (m/s).
    """
    pb = result.passby
    lead = result.scenario.vehicle.leading_contact
    times = pb.phase_times_s(lead.name)
    t0 = 0.0 if times is None else max(times[0] - 0.01, 0.0)
    t1 = min(t0 + 0.13, float(pb.time_s[-1]))
    x = pb.step_position_m + np.linspace(-half_width_m, half_width_m, points)
    y = np.linspace(-half_width_m, half_width_m, points)
    track = pb.track
    options = result.scenario.soil_model
    model = dataclasses.replace(options.ground(result.scenario.soil), coupling=False)   # sleepers independent
    return surface_map(pb.time_s, options.sleeper_force_factor * pb.sleeper_force_n, pb.sleeper_x_m, model,
                       x, y, n_frames=frames, time_window_s=(t0, t1),
                       sleeper_width_m=track.sleeper_width_m, sleeper_length_m=track.sleeper_length_m,
                       frequency_max_hz=frequency_max_hz)


def write_wave_field(result: RunResult, out_dir: Path, *, surface=None) -> None:
    """``wave_field.gif`` and ``wave_field.png`` of :func:`wave_field_map` (or of ``surface``, if given).

    Parameters
    ----------
    result : RunResult
        The run.
    out_dir : Path
        An existing folder.
    surface : urva_exudyn.soil.SurfaceMap, optional
        A map already computed (default: :func:`wave_field_map` of ``result``).
    """
    from .soil.plots import animate_surface, plot_surface_snapshot
    surface = wave_field_map(result) if surface is None else surface
    animate_surface(surface, Path(out_dir) / "wave_field.gif")
    plot_surface_snapshot(surface, Path(out_dir) / "wave_field.png")


def write_vtk(result: RunResult, out_dir: Path, *, surface=None) -> None:
    """``vtk/``: the rail deflection and the ground-surface motion as VTK series for ParaView.

    ``vtk/rail_deflection.pvd`` (one polyline per solution-file frame, the
    points' height ``simulation.view_deflection_scale`` times the deflection)
    and ``vtk/ground_surface.pvd`` (the grid of :func:`wave_field_map`, or
    ``surface``); see :mod:`urva_exudyn.export`.

    Parameters
    ----------
    result : RunResult
        The run (its pass-by must have a solution file's frames).
    out_dir : Path
        The folder under which ``vtk/`` is written.
    surface : urva_exudyn.soil.SurfaceMap, optional
        A map already computed (default: :func:`wave_field_map` of ``result``).
    """
    from .export import write_rail_vtk, write_surface_vtk
    folder = Path(out_dir) / "vtk"
    write_rail_vtk(result.passby, folder, scale=result.scenario.simulation.view_deflection_scale)
    write_surface_vtk(wave_field_map(result) if surface is None else surface, folder)


def run_case(scenario_path: str | None, overrides: dict) -> dict:
    """One sweep case: the scalar results of a run (no files).

    ``run_case.check(scenario_path, overrides)`` validates a case without
    running it (a sweep checks every case before it starts).

    Parameters
    ----------
    scenario_path : str or None
        A scenario file; None for the built-in default.
    overrides : dict
        Dotted scenario keys -> values, as ``--set`` takes them.

    Returns
    -------
    dict
        The numeric scalars of ``summary.json`` (no wall or CPU times, which
        change from run to run), and per receiver ``<name>_ppv_m_s``,
        ``_rms_max_m_s``, ``_kb_f_max``, ``_rms_max_vdb`` and ``_vdv_m_s1_75``.

    Raises
    ------
    InputError
        If the scenario or an override is not allowed.
    SolverError
        If the pass-by's solver fails.
    """
    from .scenario import load_scenario
    result = run(load_scenario(scenario_path, overrides))
    summary = result.summary()
    scalars = {k: v for k, v in summary.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    for name, values in summary["indicators"].items():
        for key in ("ppv_m_s", "rms_max_m_s", "kb_f_max", "rms_max_vdb", "vdv_m_s1_75"):
            scalars[f"{name}_{key}"] = values[key]
    scalars.pop("wall_time_s", None)
    scalars.pop("passby_cpu_s_per_simulated_s", None)
    return scalars


def _check_case(scenario_path: str | None, overrides: dict) -> None:
    """Validate a case before a sweep starts (unknown keys, wrong types): raises InputError."""
    from .scenario import load_scenario
    load_scenario(scenario_path, overrides)


run_case.check = _check_case


def text_summary(summary: dict) -> str:
    """The one-screen text summary of ``urva run``.

    Parameters
    ----------
    summary : dict
        A run's summary (:meth:`RunResult.summary`).

    Returns
    -------
    str
        Conditions, peaks, indicators per receiver and stage wall times, one per line.
    """
    c = summary["conditions"]
    lines = [f"pass-by at {c['speed_m_s']:.3g} m/s ({c['speed_m_s'] * 3.6:.3g} km/h), tyre k_t = "
             f"{c['tyre_stiffness_n_per_m'] / 1e6:.3g} MN/m, step {c['step_height_m'] * 1e3:.3g} mm x "
             f"{c['step_length_m'] * 1e3:.3g} mm, {summary['sleepers']} sleepers, "
             f"{summary['simulated_time_s']:.3g} s simulated"]
    if "track_model" in summary:
        lines.append(f"  track: {summary['track_model']['rail']}; {summary['track_model']['damping']}")
    lines.append(f"  motor-wheel acceleration peak  {summary['motor_wheel_acc_peak_m_s2']:10.3g} m/s^2"
                 f"   ({summary['motor_wheel_body']})")
    lines.append(f"  contact force peak             {summary['contact_force_peak_n'] / 1e3:10.4g} kN"
                 + ("   (contact lost)" if any(summary["contact_lost"].values()) else ""))
    lines.append(f"  sleeper force peak             {summary['sleeper_force_peak_n'] / 1e3:10.4g} kN")
    lines.append("  ground                 PPV (mm/s)   KB_Fmax   max 1 s rms (VdB)")
    for name, values in summary["indicators"].items():
        lines.append(f"    {name:20s} {values['ppv_m_s'] * 1e3:10.3g} {values['kb_f_max']:9.3g} "
                     f"{values['rms_max_vdb']:12.1f}")
    stages = ", ".join(f"{k} {v:.1f} s" for k, v in summary["stage_times_s"].items())
    lines.append(f"  wall time {summary['wall_time_s']:.1f} s ({stages})")
    return "\n".join(lines)
