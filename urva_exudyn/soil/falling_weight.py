"""The falling-weight check of the paper's Figure 9 (section 3.2).

A 50 kg weight dropped from 1 m onto a rigid 0.33 m x 0.33 m foundation; the
peak vertical surface displacement at the stations 0.5, 3, 5, 10, 15, 20 and
30 m, computed with and without the constant-Q material damping.

The paper drives the model with the force measured by an accelerometer on the
weight; that record is not published.  Without one, :func:`half_sine_pulse`
builds a documented model of it:

* impact speed v0 = sqrt(2 g h);
* impulse J = m v0 (1 + e), e the coefficient of restitution (momentum
  balance of the weight: it arrives at v0 and leaves at e v0);
* shape: a half-sine F(t) = F_peak sin(pi t / T) for 0 <= t <= T, whose
  impulse is 2 F_peak T / pi, so F_peak = pi J / (2 T);
* duration T = pi sqrt(m / k_c), half the period of the weight on a linear
  contact spring k_c (rubber buffer in series with the plate and soil).
  A half-sine is the exact contact force of an UNDAMPED linear spring, which
  returns the weight with e = 1; the default is therefore e = 1.  The default
  k_c = 5 MN/m (T = 9.9 ms for 50 kg) is an assumption typical of a buffered
  falling-weight device, not a value from the paper.

A measured force record can be used instead (:func:`force_pulse_from_record`).
The peak against distance does not depend on J (the model is linear); it does
depend on T, through the pulse's frequency content.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .model import GroundModel, as_ground_model
from .propagate import check_record, propagate

__all__ = ["PAPER_STATIONS_M", "DEFAULT_CONTACT_STIFFNESS_N_PER_M", "ForcePulse", "half_sine_pulse",
           "force_pulse_from_record", "FallingWeightCheck", "falling_weight_check"]

#: The paper's stations (section 3.2), in m from the foundation's centre.
PAPER_STATIONS_M = (0.5, 3.0, 5.0, 10.0, 15.0, 20.0, 30.0)
#: gravity of the drop in :func:`half_sine_pulse`, m/s^2
_GRAVITY_M_S2 = 9.81
#: contact stiffness k_c of the weight on the foundation, N/m (an assumption, not the paper's)
DEFAULT_CONTACT_STIFFNESS_N_PER_M = 5e6


@dataclass(frozen=True)
class ForcePulse:
    """A vertical force history on the foundation, positive downward (onto the ground).

    Attributes
    ----------
    time_s : numpy.ndarray
        Uniform sample times, in s.
    force_n : numpy.ndarray
        The force at each time, in N.
    description : str
        Where it comes from (the half-sine model's parameters, or a record's name).
    impulse_n_s : float
        Integral of the force over time, in N s.
    time_step_s : float
        The sample spacing, in s.
    """

    time_s: np.ndarray
    force_n: np.ndarray
    description: str

    @property
    def impulse_n_s(self) -> float:
        """Integral of the force over time (trapezoid rule)."""
        return float(np.trapezoid(self.force_n, self.time_s))

    @property
    def time_step_s(self) -> float:
        """The sample spacing, in s."""
        return float((self.time_s[-1] - self.time_s[0]) / (self.time_s.size - 1))


def _positive(name, value):
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise InputError("must be a finite number > 0", field=name, value=value)


def half_sine_pulse(mass_kg: float = 50.0, drop_height_m: float = 1.0, *,
                    restitution: float = 1.0,
                    contact_stiffness_n_per_m: float = DEFAULT_CONTACT_STIFFNESS_N_PER_M,
                    time_step_s: float = 2.5e-4, duration_s: float = 0.4, onset_s: float = 0.01,
                    gravity_m_s2: float = _GRAVITY_M_S2) -> ForcePulse:
    """Half-sine impact pulse of a dropped weight (module docstring).

    J = m sqrt(2 g h) (1 + e), T = pi sqrt(m / k_c), F_peak = pi J / (2 T),
    starting at ``onset_s`` on a uniform grid of ``duration_s``.  The sampled
    pulse is rescaled so that its trapezoid-rule impulse is exactly J.  The
    defaults are the paper's device (50 kg from 1 m); the contact stiffness
    and the restitution are assumptions (module docstring).

    Parameters
    ----------
    mass_kg : float, optional
        Mass m of the weight, in kg (> 0).
    drop_height_m : float, optional
        Drop height h, in m (> 0).
    restitution : float, optional
        Coefficient of restitution e, in [0, 1].
    contact_stiffness_n_per_m : float, optional
        Contact spring k_c, in N/m (> 0); sets the duration T.
    time_step_s : float, optional
        Sample spacing, in s (> 0; the contact needs at least 8 steps).
    duration_s : float, optional
        Length of the record, in s (> 0; the contact must end within it).
    onset_s : float, optional
        Start of the contact, in s (in [0, ``duration_s``)).
    gravity_m_s2 : float, optional
        Acceleration of gravity g, in m/s^2 (> 0).

    Returns
    -------
    ForcePulse
        The pulse, in N, with a description of its parameters.

    Raises
    ------
    InputError
        When a value is out of the ranges above.
    """
    for name, value in (("mass_kg", mass_kg), ("drop_height_m", drop_height_m),
                        ("contact_stiffness_n_per_m", contact_stiffness_n_per_m),
                        ("time_step_s", time_step_s), ("duration_s", duration_s),
                        ("gravity_m_s2", gravity_m_s2)):
        _positive(name, value)
    if not (isinstance(restitution, (int, float)) and 0.0 <= restitution <= 1.0):
        raise InputError("must be in [0, 1]", field="restitution", value=restitution)
    if not (isinstance(onset_s, (int, float)) and 0.0 <= onset_s < duration_s):
        raise InputError(f"must be in [0, {duration_s:g}) s", field="onset_s", value=onset_s)
    contact_s = math.pi * math.sqrt(mass_kg / contact_stiffness_n_per_m)
    if contact_s < 8 * time_step_s or onset_s + contact_s > duration_s:
        raise InputError(f"the contact lasts {contact_s:.4g} s: it needs at least 8 time steps "
                         f"and must end within the record", field="time_step_s",
                         value=time_step_s)
    impulse = mass_kg * math.sqrt(2.0 * gravity_m_s2 * drop_height_m) * (1.0 + restitution)
    t = np.arange(int(round(duration_s / time_step_s)) + 1) * time_step_s
    tau = t - onset_s
    shape = np.where((tau >= 0) & (tau <= contact_s), np.sin(np.pi * np.clip(tau, 0, contact_s)
                                                             / contact_s), 0.0)
    force = shape * impulse / np.trapezoid(shape, t)
    words = (f"half-sine pulse: {mass_kg:g} kg from {drop_height_m:g} m (v0 = "
             f"{math.sqrt(2 * gravity_m_s2 * drop_height_m):.3f} m/s), restitution {restitution:g}, "
             f"impulse {impulse:.4g} N s, contact stiffness {contact_stiffness_n_per_m:.4g} N/m, "
             f"duration {1e3 * contact_s:.3g} ms, peak {force.max():.4g} N")
    return ForcePulse(t, force, words)


def force_pulse_from_record(time_s, force_n, description: str = "measured force record") -> ForcePulse:
    """A measured force record (uniform time step, finite values, positive downward).

    Parameters
    ----------
    time_s : array_like
        Uniform sample times, 1D (at least 4), in s.
    force_n : array_like
        The force on the foundation at each time, positive downward, in N.
    description : str, optional
        Where the record comes from.

    Returns
    -------
    ForcePulse
        The record as a pulse.

    Raises
    ------
    InputError
        When the times are not at least 4 uniform, increasing, finite values,
        or the force is not one finite history matching them.
    """
    t, f, _ = check_record(time_s, force_n, name="force_n")
    if f.shape[0] != 1:
        raise InputError("must be one force history", field="force_n", value=f.shape)
    return ForcePulse(t, f[0], description)


@dataclass(frozen=True)
class FallingWeightCheck:
    """Surface displacement at the stations under the pulse (paper Figure 9).

    Attributes
    ----------
    distances_m : numpy.ndarray
        The stations' distances from the foundation's centre, in m.
    peak_displacement_m : numpy.ndarray
        Peak |vertical displacement| at each station with material damping, in m.
    peak_displacement_undamped_m : numpy.ndarray
        The same without material damping, in m.
    time_s : numpy.ndarray
        The pulse's time axis, in s.
    displacement_m : numpy.ndarray
        Vertical displacement (n_stations, n_t) with damping, positive up, in m.
    displacement_undamped_m : numpy.ndarray
        The same without damping, in m.
    pulse : ForcePulse
        The force on the foundation.
    foundation_size_m : float
        Side of the square foundation, in m.
    mesh_label : str
        The foundation's subdivision, e.g. ``"4x4"``.
    model : GroundModel
        The soil model of the damped curve (its Green's function and subdisk
        options); the undamped curve is the same model with every loss factor zero.
    """

    distances_m: np.ndarray                 # (n_stations,)
    peak_displacement_m: np.ndarray         # (n_stations,) with material damping
    peak_displacement_undamped_m: np.ndarray
    time_s: np.ndarray
    displacement_m: np.ndarray              # (n_stations, n_t), positive up
    displacement_undamped_m: np.ndarray
    pulse: ForcePulse
    foundation_size_m: float
    mesh_label: str
    model: GroundModel

    def damping_ratio(self) -> np.ndarray:
        """Peak with damping over peak without, per station."""
        return self.peak_displacement_m / self.peak_displacement_undamped_m


def falling_weight_check(soil, pulse: ForcePulse | None = None, *,
                         distances_m=PAPER_STATIONS_M, foundation_size_m: float = 0.33,
                         frequency_max_hz: float = 500.0,
                         subdivisions: tuple[int, int] | None = None) -> FallingWeightCheck:
    """Peak surface displacement against distance, with and without damping (Figure 9).

    The square foundation (rigid, eq. 7-10, advised mesh for
    ``frequency_max_hz`` by default) is centred at the origin; the stations
    lie on the x axis.  Uses :func:`propagate` (FFT with its padding and
    low-pass taper), so the result is band-limited to ``frequency_max_hz``
    (the paper filtered its records between 5 and 500 Hz).  ``soil``: the soil
    model (:mod:`~urva_exudyn.soil.model`; a homogeneous soil means the paper's
    law, a layered profile its own Green's function); "without damping" is
    the same model with every loss factor set to zero.

    Parameters
    ----------
    soil : Soil, LayeredSoil or GroundModel
        The soil model (a bare soil means its default model; its loss factors give the damped curve).
    pulse : ForcePulse, optional
        The force on the foundation, in N (None: :func:`half_sine_pulse` with its defaults).
    distances_m : array_like, optional
        Station distances from the foundation's centre along x, in m (beyond
        its half-width; default: the paper's stations).
    foundation_size_m : float, optional
        Side of the square foundation, in m (the paper's 0.33 m).
    frequency_max_hz : float, optional
        Highest frequency of the result, in Hz (at most the pulse's Nyquist frequency).
    subdivisions : tuple of int, optional
        (n_x, n_y) sub-rectangles of the foundation (None: the advised mesh, eq. 11).

    Returns
    -------
    FallingWeightCheck
        Peaks and histories at the stations, with and without damping.

    Raises
    ------
    InputError
        When a distance is not finite or lies within the foundation's
        half-width, or when :func:`propagate` refuses an option (e.g.
        ``frequency_max_hz`` above the pulse's Nyquist frequency).
    """
    model = as_ground_model(soil)
    pulse = pulse or half_sine_pulse()
    r = np.atleast_1d(np.asarray(distances_m, dtype=float))
    if r.ndim != 1 or not np.all(np.isfinite(r)) or np.any(r <= 0.5 * foundation_size_m):
        raise InputError(f"must be finite distances beyond the foundation's half-width "
                         f"{0.5 * foundation_size_m:g} m", field="distances_m", value=r.tolist())
    receivers = np.column_stack([r, np.zeros_like(r)])
    common = dict(sleeper_width_m=foundation_size_m, sleeper_length_m=foundation_size_m,
                  frequency_max_hz=frequency_max_hz, lowpass_start_fraction=0.8,
                  subdivisions=subdivisions)
    damped = propagate(pulse.time_s, pulse.force_n[None], [0.0], model, receivers, **common)
    undamped = propagate(pulse.time_s, pulse.force_n[None], [0.0], model.undamped(), receivers,
                         **common)
    return FallingWeightCheck(r, np.abs(damped.displacement_m).max(axis=1),
                              np.abs(undamped.displacement_m).max(axis=1), pulse.time_s,
                              damped.displacement_m, undamped.displacement_m, pulse,
                              float(foundation_size_m), damped.mesh.label(), model)
