"""Which: the catalogue of candidate effects that the base model leaves out (README, "Diagnosis").

Each effect is an :class:`~urva_exudyn.diagnosis.model.Effect` (see there for
what it holds); this module is the public door to them (:func:`effect`,
:data:`CATALOGUE`, :data:`EFFECTS`).  They live by where they act:
:mod:`~urva_exudyn.diagnosis.effects_vehicle` (source),
:mod:`~urva_exudyn.diagnosis.effects_track` (track),
:mod:`~urva_exudyn.diagnosis.effects_soil` (soil).  Each carries
``confused_with``: what it cannot be told apart from and which measurement
would separate them (printed by the report).

The catalogue (signature = where it shows: sensor, band, window):

``wheel_flat``
    A flat on the leading contact wheel (the motor wheel's tyre):
    :class:`~urva_exudyn.wheel.FlattedWheel`, exact chord, striking once per
    wheel revolution, every 2 pi R (2.14 m), all through the record.
    Parameters ``depth_m`` (0.05-1 mm, log; the flat's length
    ``2 sqrt(2 R d - d^2)`` is reported), shared by all runs, and
    ``impact_offset_m`` (-0.06 to 0.06 m): where the flat's centre meets the
    rail relative to the located centre.  The phase (where the first
    impact falls) differs from run to run: each run's impacts are located in
    its own residual, folded over 2 pi R (vehicle channels, or the nearest
    ground channel without them), and the flat's centre then searched around
    that peak with the model (:class:`~urva_exudyn.diagnosis.effects_vehicle.WheelFlat`).
    Signature: impacts every 2 pi R in the motor-wheel acceleration,
    broadband 50-500 Hz, in every window they fall in, repeated in the ground.
``rail_roughness``
    Random rail-head roughness over the whole track, wavelengths 0.02-2 m,
    one-sided PSD ``S = S0 n^-slope``.  Parameters ``psd_level_m3`` (S0 at
    1 cycle/m, 1e-9 to 1e-6 m^3, log) and ``slope`` (2-4).  The rail is the
    same in every run, so the realisation is not drawn at random: it is
    estimated from the fitted runs' vehicle sensors
    (:mod:`~urva_exudyn.diagnosis.roughness`: the residual measured - base
    model deconvolved with the linearised roughness-to-sensor transfer, the
    PSD as the Gaussian prior; S0 and slope are their marginal-likelihood
    estimate, with standard deviations from the likelihood's Hessian) and
    predicted for the held-out runs.  Without a vehicle sensor the
    realisation is the seeded one (``ROUGHNESS_SEED``), and only band levels
    can match.  Signature: a gap in every window, foremost ``before``, in
    the motor-wheel acceleration from about 20 Hz up, and in the ground.
``voided_sleeper``
    A void under ``count`` (1-4) adjacent sleepers from ``sleeper_offset``
    (-6 to 6, counted from the sleeper at or just before the step), in two
    modes: a softened support (``stiffness_ratio`` 0.02-1, log, on their
    ballast stiffness and damping) and a hanging sleeper (``ballast_gap_m``
    0-3 mm: a unilateral gap that closes under load, in the pass-by).
    Located near the step and where the nearest ground sensor's residual
    points.  Signature: the ground near the track (2 m) in the contact
    windows of the wheels over the void, 20-100 Hz; little in the motor wheel.
``track_stiffness``
    Railpad and ballast stiffness off their identified values (eq. 2):
    ``pad_factor`` and ``ballast_factor`` (0.5-2, log) on every sleeper.
    Signature: the motor wheel and the 2 m ground sensor in the contact and
    decay windows, around the track resonances (50-200 Hz).
``other_wheels``
    The rest of the vehicle: ``count`` (1-3) further wheel groups,
    ``spacing_m`` (1-40 m) apart, with ``load_ratio`` (0.2-1.5) times the
    modelled vehicle's force, by linear superposition in the ground.  Located
    first by cross-correlating the fitted runs' ground residuals with their
    base events (envelopes, then signals).  When the scenario's vehicle is a
    whole tram, the base model holds it, and the effect is a further unit.
    Signature: ground only, a repeated event ``spacing / speed`` later.
``sleeper_coupling``
    Interaction of the sleepers through the soil (the paper leaves it out),
    no parameter, on a coarse mesh.  Signature: ground only, some 1-2 dB,
    mostly above 50 Hz.
``soil_layer``
    One layer over the base soil, with the layered ground's exact Green's
    function: ``thickness_m`` (0.3-6 m, log), ``layer_c_s_m_s`` (60-160 m/s)
    and ``layer_quality_factor`` (4-60, log).  Signature: the ground,
    growing from 2 m to 8 m, above ``c_L / (4 H)``; dispersed arrivals.
``soil_damping``
    Another material damping law, Q(f) = Q0 (f / f0)^n with f0 = 50 Hz:
    ``quality_factor`` Q0 (4-60, log) and ``q_exponent`` n (-0.5 to 1; 0 the
    paper's constant Q, 1 a frequency-independent attenuation exp(-alpha r)).
    Signature: the ground, growing from 2 m to 8 m and with frequency.
``none``
    No candidate: the base model.
"""
from __future__ import annotations

from ..errors import InputError
from .effects_soil import COUPLING_MESH, SleeperCoupling, SoilDamping, SoilLayer
from .effects_track import TrackStiffness, VoidedSleeper
from .effects_vehicle import FADE_M, ROUGHNESS_SEED, OtherWheels, RailRoughness, WheelFlat
from .model import NONE, Effect

__all__ = ["CATALOGUE", "EFFECTS", "effect", "virtual_effect", "WheelFlat", "RailRoughness", "VoidedSleeper", "TrackStiffness",
           "OtherWheels", "SleeperCoupling", "SoilLayer", "SoilDamping", "ROUGHNESS_SEED", "FADE_M",
           "COUPLING_MESH"]

#: the catalogue, in the documented order
CATALOGUE: tuple[Effect, ...] = (WheelFlat(), RailRoughness(), VoidedSleeper(), TrackStiffness(), OtherWheels(),
                                 SleeperCoupling(), SoilLayer(), SoilDamping())
#: the catalogue and ``none``, by name
EFFECTS: dict[str, Effect] = {e.name: e for e in (*CATALOGUE, NONE)}

def virtual_effect(name: str, values: dict) -> tuple[Effect, dict]:
    """The effect instance and parameter values that make a virtual measurement with a known truth.

    A truth may hold values that are not fitted parameters: a wheel flat's
    ``impact_x_m`` (where the flat's centre first meets the rail, m from the
    step; one value, or run name -> value: each run's phase is its own) becomes
    the instance's phase (:class:`WheelFlat` ``impact_x_m``); every other value
    is a parameter.

    Parameters
    ----------
    name : str
        The effect's name.
    values : dict
        The truth's values.

    Returns
    -------
    (Effect, dict)
        The effect and the parameter values to apply it with.

    Raises
    ------
    InputError
        An unknown effect name.
    """
    base = effect(name)
    values = dict(values)
    if isinstance(base, WheelFlat) and "impact_x_m" in values:
        return WheelFlat(impact_x_m=values.pop("impact_x_m")), values
    return base, values


def effect(name: str) -> Effect:
    """The catalogue effect of that name.

    Parameters
    ----------
    name : str
        An effect's name in ``diagnosis.json`` (or ``none``).

    Returns
    -------
    Effect
        The effect (a default instance).

    Raises
    ------
    InputError
        An unknown name (the message lists the allowed ones).
    """
    if name not in EFFECTS:
        raise InputError(f"unknown effect (allowed: {', '.join(EFFECTS)})", field="effect", value=name)
    return EFFECTS[name]
