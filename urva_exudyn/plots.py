"""Matplotlib figures (headless, Agg backend): the plots a person looks at.

:func:`save_run_figures` writes the figures of ``urva run``; each of them is
also a function of its own, returning a :class:`matplotlib.figure.Figure` (the
caller saves and closes it).  :func:`receptance_figure` is the track receptance
of ``urva receptance`` (paper Figure 2).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = [
    "receptance_figure", "motor_acceleration_figure", "ground_velocity_figure", "contact_force_figure",
    "sleeper_force_figure", "third_octave_figure", "model_figure", "save_run_figures",
]


def receptance_figure(curves, *, title: str, measured=None):
    """Receptance magnitude (log) and phase against frequency (paper Figure 2).

    Parameters
    ----------
    curves : list of urva_exudyn.track_receptance.Receptance
        Computed receptances x/F (eq. 1): ``frequency_hz`` (Hz),
        ``magnitude_m_per_n`` (m/N), ``phase_rad`` (rad); each labelled by its
        ``label`` when it has one, else by its position (above the sleeper,
        mid-span, or x in m).
    title : str
        Title of the magnitude plot.
    measured : urva_exudyn.track_receptance.Receptance, optional
        A measured receptance drawn as grey dots (its phase only where finite).

    Returns
    -------
    matplotlib.figure.Figure
        Magnitude (m/N, log-log) above phase (degrees) against frequency (Hz).
    """
    figure, (ax_mag, ax_phase) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 6.0),
                                              gridspec_kw={"height_ratios": [2, 1]})
    if measured is not None:
        ax_mag.loglog(measured.frequency_hz, measured.magnitude_m_per_n, "o", ms=3, color="0.5",
                      label="measured")
        if np.any(np.isfinite(measured.phase_rad)):
            ax_phase.semilogx(measured.frequency_hz, np.degrees(measured.phase_rad), "o", ms=3, color="0.5")
    for curve in curves:
        label = {"sleeper": "above sleeper", "midspan": "mid-span"}.get(curve.position, f"x = {curve.position_m:g} m")
        if getattr(curve, "label", None):
            label = curve.label
        ax_mag.loglog(curve.frequency_hz, curve.magnitude_m_per_n, label=label)
        ax_phase.semilogx(curve.frequency_hz, np.degrees(curve.phase_rad))
    ax_mag.set_ylabel("|x/F| (m/N)")
    ax_mag.set_title(title)
    ax_mag.grid(True, which="both", alpha=0.3)
    ax_mag.legend()
    ax_phase.set_ylabel("phase (deg)")
    ax_phase.set_xlabel("frequency (Hz)")
    ax_phase.set_ylim(-185, 5)
    ax_phase.grid(True, which="both", alpha=0.3)
    figure.tight_layout()
    return figure


def decay_rate_figure(results, *, labels=None, title: str):
    """Track decay rates by one-third-octave band (dB/m, log scale) against frequency."""
    figure, ax = plt.subplots(figsize=(7.5, 4.5))
    for k, result in enumerate(results):
        label = labels[k] if labels else f"{result.rail_theory.replace('_', '-')}, {result.method}"
        ax.loglog(result.centre_hz, result.tdr_db_per_m, "o-", ms=4, label=label)
    ax.set_xlabel("one-third-octave band centre (Hz)")
    ax.set_ylabel("decay rate (dB/m)")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    figure.tight_layout()
    return figure


# ---------------------------------------------------------------------------
# Pass-by and ground (urva run): the figures of the paper's section 4
# ---------------------------------------------------------------------------

_PHASE_NAMES = ("encounter", "start of running-on", "end of running-on", "departure")


def _mark_phases(ax, times, *, label: bool = True):
    if times is None:
        return
    for k, (t, name) in enumerate(zip(times, _PHASE_NAMES)):
        ax.axvline(t, color="tab:red", lw=0.8, ls="--")
        if label:  # alternate top/bottom: running-on start and end are only l/v apart
            ax.annotate(name, (t, 0.98 if k % 2 == 0 else 0.02), xycoords=("data", "axes fraction"),
                        rotation=90, fontsize=7, va="top" if k % 2 == 0 else "bottom", ha="right",
                        color="tab:red")


def motor_acceleration_figure(passby, body: str, wheel: str | None = None):
    """Vertical acceleration of the motor (on the motor wheel) with the four contact phases (Figure 11).

    The upper plot is the whole record, the lower one a zoom from 10 ms before
    the wheel's encounter with the step to 30 ms after its departure, with the
    four phases of the circular wheel on the step marked (absent when the
    rail has no step).

    Parameters
    ----------
    passby : urva_exudyn.passby.PassBy
        The simulated pass-by.
    body : str
        The body whose vertical acceleration (m/s^2) is shown (``Vehicle.motor_body``).
    wheel : str, optional
        The contact wheel whose contact phases are marked (default: the first).

    Returns
    -------
    matplotlib.figure.Figure
        Acceleration (m/s^2) against time (s; the zoom in ms).
    """
    signals = passby.bodies[body]
    wheel = wheel or passby.wheels[0].name
    times = passby.phase_times_s(wheel)
    figure, (ax_all, ax_zoom) = plt.subplots(2, 1, figsize=(8, 6))
    t = passby.time_s
    ax_all.plot(t, signals.acceleration_m_s2, lw=0.8)
    ax_all.set_title(f"{body.replace('_', ' ')}: vertical acceleration")
    _mark_phases(ax_all, times, label=False)
    if times is not None:
        lo, hi = times[0] - 0.01, times[-1] + 0.03
        zoom = (t >= lo) & (t <= hi)
        ax_zoom.plot(t[zoom] * 1e3, signals.acceleration_m_s2[zoom], lw=1.0)
        _mark_phases(ax_zoom, None if times is None else times * 1e3)
        ax_zoom.set_xlabel("time (ms)")
        ax_zoom.set_title(f"zoom on the {wheel.replace('_', ' ')} meeting the step (phases of the circular wheel)")
    else:
        ax_zoom.set_visible(False)
    for ax in (ax_all, ax_zoom):
        ax.set_ylabel("acceleration (m/s²)")
        ax.grid(True, alpha=0.3)
    ax_all.set_xlabel("time (s)")
    figure.tight_layout()
    return figure


def ground_velocity_figure(result):
    """Vertical ground velocity at every receiver (Figures 12-13).

    Parameters
    ----------
    result : urva_exudyn.job.RunResult
        A run: its ``ground`` motion and ``receiver_names``.

    Returns
    -------
    matplotlib.figure.Figure
        One plot per receiver: velocity (mm/s, up positive) against time (s).
    """
    figure, axes = plt.subplots(len(result.receiver_names), 1, figsize=(8, 2.4 * len(result.receiver_names)),
                                sharex=True, squeeze=False)
    for ax, name, velocity, (x, y) in zip(axes[:, 0], result.receiver_names, result.ground.velocity_m_s,
                                          result.ground.receivers_xy_m):
        ax.plot(result.ground.time_s, velocity * 1e3, lw=0.8)
        ax.set_ylabel("velocity (mm/s)")
        ax.set_title(f"{name}: x = {x:g} m, {y:g} m from the track", fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    figure.tight_layout()
    return figure


def contact_force_figure(passby):
    """Hertz contact force of every wheel against time, with each wheel's contact phases (dashed).

    Parameters
    ----------
    passby : urva_exudyn.passby.PassBy
        The simulated pass-by.

    Returns
    -------
    matplotlib.figure.Figure
        Contact force (kN, compression positive) against time (s).
    """
    figure, ax = plt.subplots(figsize=(8, 3.5))
    for wheel in passby.wheels:
        line, = ax.plot(passby.time_s, wheel.force_n / 1e3, lw=0.8, label=wheel.name.replace("_", " "))
        _mark_phases(ax, passby.phase_times_s(wheel.name), label=False)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("contact force (kN)")
    ax.set_title("Hertz contact force (dashed: contact phases of each wheel)")
    ax.legend()
    ax.grid(True, alpha=0.3)
    figure.tight_layout()
    return figure


def sleeper_force_figure(passby):
    """Dynamic force of every sleeper on the ground against time (an image, x along the track).

    Each sleeper's force minus its value at the first sample (the static
    load), on a symmetric colour scale; the step position is dotted.

    Parameters
    ----------
    passby : urva_exudyn.passby.PassBy
        The simulated pass-by (``sleeper_force_n``, positive downward).

    Returns
    -------
    matplotlib.figure.Figure
        Sleeper position x (m) against time (s), colour the force (kN, down positive).
    """
    figure, ax = plt.subplots(figsize=(8, 4))
    dynamic = (passby.sleeper_force_n - passby.sleeper_force_n[:, :1]) / 1e3
    limit = np.max(np.abs(dynamic)) or 1.0
    x = passby.sleeper_x_m
    image = ax.pcolormesh(passby.time_s, x, dynamic, shading="auto", cmap="RdBu_r", vmin=-limit, vmax=limit,
                          rasterized=True)
    ax.axhline(passby.step_position_m, color="k", lw=0.6, ls=":")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("sleeper position x (m)")
    ax.set_title("force of each sleeper on the ground, minus its static value")
    figure.colorbar(image, ax=ax, label="kN (down +)")
    figure.tight_layout()
    return figure


def third_octave_figure(result):
    """One-third-octave band levels of every channel: motor acceleration, contact force, ground velocity.

    Band levels from :func:`urva_exudyn.metrics.third_octave_spectrum`: the
    accelerations of the motor body and the contact bodies (at most 6 bodies,
    dB re 1e-6 m/s^2, bands 1-1000 Hz), the dynamic contact force of every
    wheel (force minus its first sample, dB re 1 N, 1-1000 Hz) and the ground
    velocity at every receiver (dB re 1e-9 m/s, 1-250 Hz).

    Parameters
    ----------
    result : urva_exudyn.job.RunResult
        A run: its pass-by, ground motion and scenario (for the vehicle).

    Returns
    -------
    matplotlib.figure.Figure
        Three plots of band level (dB) against band centre frequency (Hz).
    """
    from .metrics import third_octave_spectrum
    pb = result.passby
    figure, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    t = pb.time_s
    vehicle = result.scenario.vehicle
    wheels = [vehicle.motor_body.name] + [b.name for b in vehicle.contact_bodies]
    shown = list(dict.fromkeys(wheels))[:6]
    for name, body in pb.bodies.items():
        if name in shown:
            spectrum = third_octave_spectrum(t, body.acceleration_m_s2, f_min_hz=1, f_max_hz=1000)
            axes[0].semilogx(spectrum.centre_hz, spectrum.level_db(1e-6), marker="o", ms=3, label=name)
    axes[0].set_ylabel("acceleration level (dB re 1e-6 m/s²)")
    for wheel in pb.wheels:
        spectrum = third_octave_spectrum(t, wheel.force_n - wheel.force_n[0], f_min_hz=1, f_max_hz=1000)
        axes[1].semilogx(spectrum.centre_hz, spectrum.level_db(1.0), marker="o", ms=3, label=wheel.name)
    axes[1].set_ylabel("dynamic contact force (dB re 1 N)")
    for name, velocity in zip(result.receiver_names, result.ground.velocity_m_s):
        spectrum = third_octave_spectrum(result.ground.time_s, velocity, f_min_hz=1, f_max_hz=250)
        axes[2].semilogx(spectrum.centre_hz, spectrum.level_db(1e-9), marker="o", ms=3, label=name)
    axes[2].set_ylabel("ground velocity level (dB re 1e-9 m/s)")
    for ax in axes:
        ax.set_xlabel("one-third-octave band centre (Hz)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    figure.tight_layout()
    return figure


def save_run_figures(result, out_dir) -> list[str]:
    """All figures of ``urva run`` as PNG files in ``out_dir``; returns their names.

    ``ground_velocity.png``, ``contact_force.png``, ``sleeper_forces.png``,
    ``third_octave.png``, ``motor_acceleration.png`` (the motor body, phases
    of the leading contact wheel) and ``model.png``, at 110 dpi.

    Parameters
    ----------
    result : urva_exudyn.job.RunResult
        The run.
    out_dir : str or pathlib.Path
        Existing folder written into (``urva run`` passes its staging folder).

    Returns
    -------
    list of str
        The file names written, sorted.
    """
    from pathlib import Path
    out_dir = Path(out_dir)
    pb = result.passby
    figures = {"ground_velocity.png": ground_velocity_figure(result),
               "contact_force.png": contact_force_figure(pb),
               "sleeper_forces.png": sleeper_force_figure(pb),
               "third_octave.png": third_octave_figure(result)}
    vehicle = result.scenario.vehicle
    figures["motor_acceleration.png"] = motor_acceleration_figure(pb, vehicle.motor_body.name,
                                                                  vehicle.leading_contact.name)
    figures["model.png"] = model_figure(result)
    for name, figure in figures.items():
        figure.savefig(out_dir / name, dpi=110)
        plt.close(figure)
    return sorted(figures)


def model_figure(result):
    """A schematic of the model as simulated: sleepers, rail, bodies, connectors and the step.

    The vehicle is drawn where its leading wheel meets the step (at t = 0 when
    the rail has no step), 4 m either side of it, with equal scales along x
    and up; the heights of the bodies are schematic (a headless 'view'; the
    Exudyn views are in :mod:`urva_exudyn.viewer`).

    Parameters
    ----------
    result : urva_exudyn.job.RunResult
        A run: its pass-by (track, wheels, step) and scenario (vehicle, wheel radius).

    Returns
    -------
    matplotlib.figure.Figure
        x along the track (m) against height (m).
    """
    from matplotlib.patches import Circle, Rectangle
    pb, scenario = result.passby, result.scenario
    vehicle, track = scenario.vehicle, pb.track
    lead = vehicle.leading_contact
    start = pb.wheel(lead.name).x_start_m - lead.x_m
    times = pb.phase_times_s(lead.name)
    x_ref = start + pb.speed_m_s * (times[0] if times is not None else 0.0)
    figure, ax = plt.subplots(figsize=(11, 4.2))
    for support in track.supports:
        if support.missing:
            continue
        ax.add_patch(Rectangle((support.position_m - track.sleeper_width_m / 2, -0.45), track.sleeper_width_m,
                               0.14, color="0.55"))
        ax.plot([support.position_m] * 2, [-0.31, -0.02], color="0.3", lw=0.8)      # railpad
        ax.plot([support.position_m] * 2, [-0.45, -0.6], color="tab:brown", lw=0.8)  # ballast
    ax.axhline(-0.6, color="tab:brown", lw=2)
    ax.plot([track.rail_start_m, track.rail_end_m], [0, 0], color="k", lw=3, label="rail (ANCF)")
    ax.plot([pb.step_position_m], [0.01], marker="^", color="tab:red", ms=9, label="step")
    level = {"car": 2.0, "bogie": 0.95}
    heights = {}
    for body in vehicle.bodies:
        x = x_ref + body.x_m
        if body.contact:
            r = (body.wheel_radius_m or scenario.conditions.wheel_radius_m)
            heights[body.name] = r
            ax.add_patch(Circle((x, r), r, fill=False, lw=1.5, color="tab:blue"))
        else:
            y = level.get(body.name, 0.34 if body.kind == "mass" else 0.95)
            heights[body.name] = y
            width = 3.0 if body.name == "car" else (2.2 if body.kind == "rigid" else 0.3)
            ax.add_patch(Rectangle((x - width / 2, y - 0.12), width, 0.24, color="tab:blue", alpha=0.35))
        inside_a_wheel = not body.contact and any(abs(b.x_m - body.x_m) < 0.2 for b in vehicle.contact_bodies)
        label_at = (x + 0.45, heights[body.name]) if inside_a_wheel else (x, heights[body.name] + 0.3 +
                                                                          (0.05 if body.contact else 0.0))
        ax.annotate(body.name.replace("_", " "), label_at, ha="left" if inside_a_wheel else "center", fontsize=8)
    for connector in vehicle.connectors:
        upper, lower = connector.bodies
        x = x_ref + connector.x_m
        ax.plot([x, x], [heights[lower], heights[upper]], color="tab:green", lw=1, ls="--")
    ax.set_aspect("equal")
    ax.set_xlim(x_ref - 4, x_ref + 4)
    ax.set_ylim(-0.8, 2.6)
    ax.set_xlabel("x along the track (m)")
    ax.set_title(f"model: {vehicle.name} on {len(track.supports)} sleepers (vehicle at the leading wheel's "
                 "encounter with the step; green: suspensions)")
    ax.legend(loc="upper right", fontsize=8)
    figure.tight_layout()
    return figure
