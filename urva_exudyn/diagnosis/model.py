"""The base model of a measured run, and the base of the effect catalogue.

:class:`RunModel` is one measured run's model (the base scenario with the
run's conditions and sensors) with its caches of pass-bys and simulated
records; :class:`Effect` is the base class of the catalogue
(:mod:`urva_exudyn.diagnosis.effects`) and, as :data:`NONE`, the base model
itself.  An effect is a small, stateless object with

* ``name`` (the name in ``diagnosis.json``), ``stage`` (``source``, ``track``
  or ``soil``: where on the path it acts) and ``needs_passby`` (True: a new
  pass-by is simulated for each parameter set; False: the run's cached base
  pass-by is reused and only the soil stage, or nothing, is recomputed);
* ``parameters``: a tuple of :class:`Parameter` (name, unit, bounds,
  default; ``log`` parameters are fitted on a log scale, ``integer`` ones on
  a grid only);
* ``apply(model, values) -> SimRecord``: the modified simulated signals of one
  run (a :class:`RunModel`), ``values`` a dict of parameter values;
* ``grid(model)``: a few starting points for the fit (discontinuous
  parameters such as a sleeper index are searched on it).
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..measurement import scenario_for_run
from ..job import ground_motion
from ..passby import simulate

__all__ = ["DIFF_STEP", "Parameter", "SimRecord", "RunModel", "StackedModel", "phase_times", "record_key", "Effect",
           "OnTop", "records_job", "base_passby_job", "NONE"]


#: finite-difference step of the effect fits, in the unit coordinates of the parameters ([0, 1] over the bounds)
DIFF_STEP = 0.04


@dataclass(frozen=True)
class Parameter:
    """A bounded effect parameter (SI units).

    Attributes
    ----------
    name : str
        Its name in ``diagnosis.json``.
    lower, upper : float
        Bounds of the fit, in ``unit``.
    default : float
        Starting value, in ``unit``.
    unit : str
        Its SI unit (``-`` when dimensionless).
    log : bool
        Fitted on a log scale.
    integer : bool
        Searched on the effect's grid only (e.g. a sleeper index).
    natural_ends : tuple of str
        The bounds (``lower``, ``upper``) that are a value the effect means, such as an "off" value (a
        hanging sleeper's gap of 0, a support ratio of 1), not a limit of the search: a fit that ends there
        is not noted as at the end of its range (:meth:`range_end`).
    """

    name: str
    lower: float
    upper: float
    default: float
    unit: str
    log: bool = False
    integer: bool = False
    natural_ends: tuple[str, ...] = ()

    def range_end(self, value: float, tolerance: float = 0.01) -> str:
        """``lower`` or ``upper`` when ``value`` lies within ``tolerance`` (unit coordinates) of a bound
        that is a limit of the search, else ''.

        Parameters
        ----------
        value : float
            A value in the parameter's unit.
        tolerance : float
            Distance from the bound, in unit coordinates ([0, 1] over the bounds).

        Returns
        -------
        str
            The bound it sits at ('' for an integer parameter, or at a natural end).
        """
        if self.integer:
            return ""
        u = self.to_unit(value)
        end = "lower" if u <= tolerance else "upper" if u >= 1.0 - tolerance else ""
        return "" if end in self.natural_ends else end

    def to_unit(self, value: float) -> float:
        """Map ``value`` to [0, 1] (log scale for log parameters).

        Parameters
        ----------
        value : float
            A value in the parameter's unit.

        Returns
        -------
        float
            Its unit coordinate.
        """
        if self.log:
            return (math.log(value) - math.log(self.lower)) / (math.log(self.upper) - math.log(self.lower))
        return (value - self.lower) / (self.upper - self.lower)

    def from_unit(self, u: float) -> float:
        """The value at unit coordinate ``u`` (clipped to [0, 1]; rounded for integer parameters).

        Parameters
        ----------
        u : float
            Unit coordinate.

        Returns
        -------
        float
            The value, in the parameter's unit.
        """
        u = min(1.0, max(0.0, float(u)))
        if self.log:
            value = math.exp(math.log(self.lower) + u * (math.log(self.upper) - math.log(self.lower)))
        else:
            value = self.lower + u * (self.upper - self.lower)
        return float(round(value)) if self.integer else float(value)

    def dvalue_du(self, value: float) -> float:
        """d value / d unit coordinate (for the uncertainty).

        Parameters
        ----------
        value : float
            The value, in the parameter's unit.

        Returns
        -------
        float
            The derivative, in the parameter's unit.
        """
        if self.log:
            return value * (math.log(self.upper) - math.log(self.lower))
        return self.upper - self.lower


@dataclass(frozen=True)
class SimRecord:
    """Simulated signals of one run, named like the run's sensors, in the quantity the model outputs.

    Attributes
    ----------
    time_s : numpy.ndarray
        Uniform time axis of the simulation, s.
    signals : mapping of str to numpy.ndarray
        Sensor name -> values (m/s^2, m/s or m).
    quantities : mapping of str to str
        Sensor name -> ``acceleration``, ``velocity`` or ``displacement``.
    phase_times_s : tuple
        The four contact phase times of each contact wheel (s), leading wheel first.
    """

    time_s: np.ndarray
    signals: Mapping[str, np.ndarray]
    quantities: Mapping[str, str]
    phase_times_s: tuple            # four phase times of the leading wheel, then the trailing ones


# ---------------------------------------------------------------------------
# one run's model with its caches


class RunModel:
    """The base model of one measured run, with caches of pass-bys and soil results.

    ``scenario`` is the base scenario with the run's conditions and its
    ground sensors as receivers (``measurement.scenario_for_run``).  Pass-bys
    are cached by (effect name, rounded parameter values), so a soil-only
    effect reuses the base pass-by and a repeated evaluation costs nothing.

    Parameters
    ----------
    run : Run
        The measured run (its conditions and sensors).
    scenario : Scenario
        The base scenario.

    Raises
    ------
    InputError
        For a sensor on a body the vehicle lacks, or a ground sensor on the track.
    """

    def __init__(self, run, scenario):
        self.run = run
        self.scenario = scenario_for_run(scenario, run)
        self.ground_sensors = tuple(s for s in run.sensors if s.on_ground)
        self.body_sensors = tuple(s for s in run.sensors if not s.on_ground)
        self.receivers_xy_m = np.array([[r.x_m, r.y_m] for r in self.scenario.receivers]).reshape(-1, 2)
        self._passbys: dict = {}
        self._records: dict = {}
        self.passby_count = 0

    def __getstate__(self):
        state = dict(self.__dict__)
        keep = {("none",)} | getattr(self, "_keep", set())      # the base pass-by, and those kept
        state["_passbys"] = {k: v for k, v in self._passbys.items() if k in keep}
        state["_records"] = {}
        return state

    def keep_passby(self, key) -> None:
        """Keep the pass-by cached under ``key`` when the model goes to a worker process.

        Parameters
        ----------
        key : tuple
            Cache key of the pass-by (:func:`record_key`).
        """
        if not hasattr(self, "_keep"):
            self._keep = set()
        self._keep.add(key)

    # -- pass-bys
    def passby(self, key=("none",), *, scenario=None, profile=None, wheel_geometry=None):
        """The pass-by of ``scenario`` (default: the run's), cached under ``key``.

        Parameters
        ----------
        key : tuple
            Cache key (``("none",)``: the base pass-by).
        scenario : Scenario, optional
            Replaces the run's scenario.
        profile : RailProfile, optional
            Replaces the scenario's rail-head profile.
        wheel_geometry : dict, optional
            Wheel name -> wheel geometry (e.g. a flat).

        Returns
        -------
        PassBy
            :func:`urva_exudyn.passby.simulate`'s record.
        """
        if key not in self._passbys:
            self._passbys[key] = simulate(scenario or self.scenario, profile=profile, wheel_geometry=wheel_geometry)
            self.passby_count += 1
        return self._passbys[key]

    @property
    def base_passby(self):
        """The run's base pass-by (simulated on first use)."""
        return self.passby()

    @property
    def speed_m_s(self) -> float:
        """The run's speed, m/s."""
        return self.scenario.conditions.speed_m_s

    @property
    def lead_path_m(self) -> tuple[float, float]:
        """Positions of the leading wheel at the start and at the end of the base pass-by."""
        pb = self.base_passby
        x0 = pb.wheel(self.scenario.vehicle.leading_contact.name).x_start_m
        return float(x0), float(x0 + self.speed_m_s * float(pb.time_s[-1]))

    def propagate(self, passby, soil=None, subdivisions=None, transfer_grid: str = "record"):
        """Ground motion at the run's ground sensors: :func:`urva_exudyn.job.ground_motion`, the soil
        stage of ``urva run`` with the scenario's ``[soil_model]``.

        Parameters
        ----------
        passby : PassBy
            The pass-by whose sleeper forces (N) drive the soil.
        soil : Soil or LayeredSoil, optional
            Replaces the scenario's soil (None: the scenario's).
        subdivisions : (int, int), optional
            Subdisk mesh of a sleeper (None: the mesh advised for the soil).
        transfer_grid : {"record", "response"}
            Where the soil's transfer is computed ("record": ``urva run``'s; "response": the soil
            effects' start searches, :func:`urva_exudyn.soil.propagate`).

        Returns
        -------
        GroundMotion
            Displacement (m) and velocity (m/s) at the receivers, one row per ground sensor.
        """
        return ground_motion(self.scenario, passby, soil=soil, subdivisions=subdivisions,
                             transfer_grid=transfer_grid)

    def record(self, passby, ground_displacement=None, ground_velocity=None) -> SimRecord:
        """The run's channels from a pass-by and the ground motion at the receivers.

        Parameters
        ----------
        passby : PassBy
            The pass-by (the body sensors' channels).
        ground_displacement : numpy.ndarray, optional
            Displacement at the ground sensors, m, shape (sensors, samples); needed only with ground sensors.
        ground_velocity : numpy.ndarray, optional
            Velocity at the ground sensors, m/s, same shape.

        Returns
        -------
        SimRecord
            The simulated channels: body sensors in their own quantity, ground sensors in
            displacement (m) or velocity (m/s; also for acceleration sensors, converted at alignment).
        """
        signals, quantities = {}, {}
        for s in self.body_sensors:
            b = passby.bodies[s.body]
            signals[s.name] = {"acceleration": b.acceleration_m_s2, "velocity": b.velocity_m_s,
                               "displacement": b.displacement_m}[s.quantity]
            quantities[s.name] = s.quantity
        for i, s in enumerate(self.ground_sensors):
            if s.quantity == "displacement":
                signals[s.name], quantities[s.name] = ground_displacement[i], "displacement"
            else:
                signals[s.name], quantities[s.name] = ground_velocity[i], "velocity"
        return SimRecord(passby.time_s, signals, quantities, phase_times(passby, self.scenario))

    def from_passby(self, passby, soil=None, subdivisions=None, transfer_grid: str = "record") -> SimRecord:
        """The run's channels of a pass-by, the ground ones by :meth:`propagate`.

        Parameters
        ----------
        passby : PassBy
            The pass-by.
        soil : Soil or LayeredSoil, optional
            Replaces the scenario's soil.
        subdivisions : (int, int), optional
            Subdisk mesh of a sleeper.
        transfer_grid : {"record", "response"}
            Where the soil's transfer is computed (:meth:`propagate`).

        Returns
        -------
        SimRecord
            The simulated channels.
        """
        if not self.ground_sensors:
            return self.record(passby)
        g = self.propagate(passby, soil, subdivisions, transfer_grid)
        return self.record(passby, g.displacement_m, g.velocity_m_s)

    def cached_record(self, key, make) -> SimRecord:
        """The record cached under ``key``, made by ``make()`` the first time.

        Parameters
        ----------
        key : tuple
            Cache key (:meth:`Effect.record_key`).
        make : callable
            ``make() -> SimRecord``, called only when nothing is cached under ``key``.

        Returns
        -------
        SimRecord
            The cached record.
        """
        if key not in self._records:
            self._records[key] = make()
        return self._records[key]

    def has_passby(self, key) -> bool:
        """Whether a pass-by is cached under ``key``.

        Parameters
        ----------
        key : tuple
            Cache key.

        Returns
        -------
        bool
            True when one is cached.
        """
        return key in self._passbys

    def store_passby(self, key, passby) -> None:
        """Cache a pass-by simulated elsewhere (a worker process) under ``key`` (counted as simulated).

        Parameters
        ----------
        key : tuple
            Cache key.
        passby : PassBy
            The pass-by.
        """
        self._passbys[key] = passby
        self.passby_count += 1

    def has_record(self, key) -> bool:
        """Whether a record is cached under ``key``.

        Parameters
        ----------
        key : tuple
            Cache key.

        Returns
        -------
        bool
            True when one is cached.
        """
        return key in self._records

    def store_record(self, key, record: SimRecord) -> None:
        """Cache a record made elsewhere (a worker process) under ``key``.

        Parameters
        ----------
        key : tuple
            Cache key.
        record : SimRecord
            The record.
        """
        self._records[key] = record


def phase_times(passby, scenario) -> tuple:
    """Contact phase times of the contact wheels, leading wheel first.

    Parameters
    ----------
    passby : PassBy
        The pass-by.
    scenario : Scenario
        Its scenario (the vehicle's contact wheels).

    Returns
    -------
    tuple
        The four phase times (s) of each wheel, None for a wheel that does not meet the step.
    """
    wheels = sorted(scenario.vehicle.contact_bodies, key=lambda b: -b.x_m)
    return tuple(passby.phase_times_s(w.name) for w in wheels)


def record_key(effect: str, values: Mapping[str, float]) -> tuple:
    """A cache key: the effect's name and its parameter values rounded to 6 significant digits.

    Parameters
    ----------
    effect : str
        The effect's name (and realisation, where it has one).
    values : mapping of str to float
        Parameter values.

    Returns
    -------
    tuple
        The key.
    """
    return (effect,) + tuple((k, float(f"{v:.6g}")) for k, v in sorted(values.items()))


# ---------------------------------------------------------------------------
# the effects


@dataclass(frozen=True)
class Effect:
    """Base of the catalogue: the base model (``none``).

    A subclass sets the fields below and overrides the hooks it needs: :meth:`grid`, :meth:`prepared`,
    :meth:`derived`, :meth:`own_uncertainty` and :attr:`refine` for the fit; ``_apply`` (a record
    effect, ``needs_passby`` False) or :meth:`passby_inputs` (a pass-by effect) for the model;
    :meth:`record_key` when its record depends on more than its name and parameter values.

    Parameters
    ----------
    name : str
        Its name in ``diagnosis.json`` and on the command line.
    stage : str
        Where on the path it acts: ``source``, ``track``, ``soil`` (``none`` for the base model).
    needs_passby : bool
        True: a new pass-by is simulated for each parameter set; False: the run's cached base pass-by is
        reused and only the soil stage, or nothing, is recomputed.
    parameters : tuple of Parameter
        Its fitted parameters (SI units, bounds and defaults).
    description : str
        One line for the report.
    confused_with : str
        What the effect cannot be told apart from with the run's sensors, and which measurement
        separates them ("cannot be told apart from ...; separated by ..."), for the report.
    """

    name: str = "none"
    stage: str = "none"
    needs_passby: bool = False
    parameters: tuple[Parameter, ...] = ()
    description: str = "no candidate effect: the base model"
    confused_with: str = ""

    def defaults(self) -> dict:
        """Parameter name -> default value (SI units)."""
        return {p.name: p.default for p in self.parameters}

    def check(self, values: Mapping[str, float]) -> dict:
        """The full parameter set: the defaults updated with ``values``, each checked against its bounds.

        Parameters
        ----------
        values : mapping of str to float
            Some parameter values (SI units).

        Returns
        -------
        dict
            Every parameter's value.

        Raises
        ------
        InputError
            For an unknown parameter or a value outside its bounds (naming ``effect.parameter``).
        """
        out = self.defaults()
        for k, v in values.items():
            p = next((q for q in self.parameters if q.name == k), None)
            if p is None:
                raise InputError(f"unknown parameter of effect {self.name} (allowed: "
                                 f"{', '.join(q.name for q in self.parameters) or 'none'})", field=k, value=v)
            v = float(v)
            tol = 1e-9 * (p.upper - p.lower)
            if p.lower - tol <= v <= p.upper + tol:
                v = min(p.upper, max(p.lower, v))
            else:
                raise InputError(f"must lie in [{p.lower:g}, {p.upper:g}] {p.unit}", field=f"{self.name}.{k}",
                                 value=v)
            out[k] = v
        return out

    def grid(self, model: RunModel) -> list[dict]:
        """Starting points of the fit for ``model`` (discontinuous parameters are searched on it).

        Parameters
        ----------
        model : RunModel
            The model of the first fitted run (its geometry and the sensors' positions).

        Returns
        -------
        list of dict
            Parameter name -> value (SI units), one dict per starting point.  Default: the defaults.
        """
        return [self.defaults()]

    @property
    def alignment_keys(self) -> tuple:
        """Keys of the alignment anchors its evaluations use, its own first
        (:meth:`~urva_exudyn.diagnosis.evaluator.Evaluator.anchor_s`): its name."""
        return (self.name,)

    def neighbours(self, values: Mapping[str, float]) -> list[dict]:
        """The points next to ``values`` on the integer parameters, for the fit's integer search.

        Default: each integer parameter one step down and one up, inside its bounds, the other
        parameters as given.  An effect whose integer parameters move together overrides it (a void's
        ends: :meth:`~urva_exudyn.diagnosis.effects.VoidedSleeper.neighbours`).

        Parameters
        ----------
        values : mapping of str to float
            A full parameter set (SI units).

        Returns
        -------
        list of dict
            The neighbouring points (empty when the effect has no integer parameter).
        """
        out = []
        for p in self.parameters:
            if p.integer:
                for step in (-1.0, 1.0):
                    if p.lower <= values[p.name] + step <= p.upper:
                        out.append({**values, p.name: float(values[p.name] + step)})
        return out

    @property
    def refine(self) -> bool:
        """Whether the fit refines the best grid point by least squares (False: the effect's grid
        point is its own estimate, e.g. a maximum-likelihood one)."""
        return True

    def own_uncertainty(self, values: Mapping[str, float]) -> dict | None:
        """Standard deviations of the parameters where the effect estimates them itself.

        Parameters
        ----------
        values : mapping of str to float
            The fitted parameter values (SI units).

        Returns
        -------
        dict or None
            Parameter name -> standard deviation (the parameter's unit); None (the default): the
            fit's Jacobian gives them.
        """
        return None

    def prepared(self, ev, fit_runs) -> Effect:
        """The effect ready to be fitted on ``fit_runs`` of the evaluator ``ev``.

        Effects that learn something from those runs' data before the fit (``rail_roughness``: its
        realisation) return a new instance; only the fitted runs' data may enter.

        Parameters
        ----------
        ev : Evaluator
            The evaluator (:class:`urva_exudyn.diagnosis.evaluator.Evaluator`) holding the runs' models
            and measured records.
        fit_runs : sequence of int
            Indices of the runs the effect is fitted on.

        Returns
        -------
        Effect
            The prepared effect.  Default: itself.
        """
        return self

    def apply(self, model: RunModel, values: Mapping[str, float]) -> SimRecord:
        """The run's simulated channels with the effect at ``values`` (cached in ``model``).

        Parameters
        ----------
        model : RunModel
            The run's model.
        values : mapping of str to float
            Parameter values (SI units).

        Returns
        -------
        SimRecord
            The simulated channels.
        """
        values = self.check(values)
        return model.cached_record(self.record_key(values), lambda: self._apply(model, values))

    def _apply(self, model: RunModel, values: dict) -> SimRecord:
        return model.from_passby(model.base_passby)

    def derived(self, values: Mapping[str, float], model: RunModel | None = None) -> dict:
        """Quantities derived from the parameters, for the report.

        Parameters
        ----------
        values : mapping of str to float
            Parameter values (SI units).
        model : RunModel, optional
            A run's model, for quantities that depend on the run (its soil, its geometry).

        Returns
        -------
        dict
            Name (with its SI unit in the name) -> value.  Default: empty.
        """
        return {}

    def trailing_s(self, values: Mapping[str, float], speed_m_s: float) -> float:
        """How long the effect's excitation outlasts the modelled vehicle's (s; default 0).

        A record meant to cover the whole vehicle plus its decay (a virtual campaign's,
        :mod:`~urva_exudyn.diagnosis.blind`) is made longer by this.

        Parameters
        ----------
        values : mapping of str to float
            Parameter values (SI units).
        speed_m_s : float
            The run's speed, m/s.

        Returns
        -------
        float
            Seconds after the modelled vehicle's last wheel leaves the step.
        """
        return 0.0

    def record_key(self, values: Mapping[str, float]) -> tuple:
        """The cache key of the effect at ``values``.

        Parameters
        ----------
        values : mapping of str to float
            Parameter values (SI units); checked, and completed with the defaults.

        Returns
        -------
        tuple
            :func:`record_key` of the effect's name and the values.
        """
        return record_key(self.name, self.check(values))

    def passby_inputs(self, model: RunModel, values: dict) -> dict:
        """For effects that need a pass-by: the keyword arguments of :meth:`RunModel.passby`.

        Parameters
        ----------
        model : RunModel
            The run's model.
        values : dict
            The full, checked parameter set (SI units).

        Returns
        -------
        dict
            Some of ``scenario``, ``profile``, ``wheel_geometry``.

        Raises
        ------
        NotImplementedError
            For an effect that needs no pass-by (the base class).
        """
        raise NotImplementedError


def records_job(models: Sequence[RunModel], effect: "Effect", values: Mapping[str, float]) -> list[SimRecord]:
    """The records of several runs with one effect at one point (a task for a worker process: the
    runs share what the effect computes once per process, such as the layered soil's tables).

    Parameters
    ----------
    models : sequence of RunModel
        The runs' models.
    effect : Effect
        The effect.
    values : mapping of str to float
        Its parameter values (SI units).

    Returns
    -------
    list of SimRecord
        Each run's simulated channels with the effect, in the order of ``models``.
    """
    return [effect.apply(model, values) for model in models]


def base_passby_job(model: RunModel):
    """The base pass-by of one run (a task for a worker process).

    Parameters
    ----------
    model : RunModel
        The run's model.

    Returns
    -------
    PassBy
        :func:`urva_exudyn.passby.simulate` of the run's scenario.
    """
    return simulate(model.scenario)


#: the base model: no candidate effect
NONE = Effect()


# ---------------------------------------------------------------------------
# two effects at once (forward selection)


class StackedModel(RunModel):
    """A run's model with one pass-by effect built in: its pass-by is the base pass-by, its scenario the
    effect's, and further pass-bys keep the effect's inputs (wheel geometry, rail profile) unless they
    give their own.

    Parameters
    ----------
    model : RunModel
        The run's model.
    inputs : dict
        The effect's keyword arguments of :meth:`RunModel.passby` (``scenario``, ``profile``, ``wheel_geometry``).
    passby : PassBy
        The pass-by with the effect.
    """

    def __init__(self, model: RunModel, inputs: dict, passby):
        self.run = model.run
        self.scenario = inputs.get("scenario") or model.scenario
        self.ground_sensors, self.body_sensors = model.ground_sensors, model.body_sensors
        self.receivers_xy_m = model.receivers_xy_m
        self.inputs = {k: v for k, v in inputs.items() if k != "scenario"}
        self._passbys = {("none",): passby}
        self._records = {}
        self.passby_count = 0

    def passby(self, key=("none",), *, scenario=None, profile=None, wheel_geometry=None):
        """The pass-by of ``scenario`` with the built-in effect's wheel geometry and rail profile where
        none is given (see :meth:`RunModel.passby`).

        Parameters
        ----------
        key : tuple
            Cache key (``("none",)``: the pass-by with the built-in effect).
        scenario : Scenario, optional
            Replaces the effect's scenario.
        profile : RailProfile, optional
            Replaces the built-in effect's rail-head profile.
        wheel_geometry : dict, optional
            Wheel name -> wheel geometry, updating the built-in effect's.

        Returns
        -------
        PassBy
            :func:`urva_exudyn.passby.simulate`'s record.
        """
        if key not in self._passbys:
            geometry = dict(self.inputs.get("wheel_geometry") or {})
            geometry.update(wheel_geometry or {})
            self._passbys[key] = simulate(scenario or self.scenario, profile=profile or self.inputs.get("profile"),
                                          wheel_geometry=geometry or None)
            self.passby_count += 1
        return self._passbys[key]


def _frozen(values: Mapping[str, float]) -> tuple:
    return tuple(sorted((k, float(v)) for k, v in values.items()))


@dataclass(frozen=True)
class OnTop(Effect):
    """Effect ``top`` added to a model that already holds ``under`` at fixed parameters.

    Name, stage, parameters, grid and derived quantities are ``top``'s.  How the two combine:

    * one or both need a pass-by: the pass-by effect is built into the model (:class:`StackedModel`:
      ``under``'s pass-by, or ``top``'s for each of its parameter sets) and the other effect is applied
      on it, so a soil effect acts on the pass-by of the source or track effect, and two pass-by
      effects share one pass-by (the second one's scenario built on the first's);
    * ``under``'s pass-by is simulated once per run (:meth:`ensure_inner`) and kept; ``needs_passby``
      is ``top``'s (a new pass-by per parameter set only when ``top`` needs one);
    * neither needs one (soil and record effects): their changes of the base record add,
      ``r = r_top + r_under - r_base`` (linear in each, their interaction neglected).

    Attributes
    ----------
    under : Effect
        The effect already accepted.
    under_values : tuple of (str, float)
        Its parameter values (SI units), sorted by name.
    top : Effect
        The effect fitted on top.
    """

    under: Effect = None
    under_values: tuple = ()
    top: Effect = None

    @classmethod
    def of(cls, under: Effect, under_values: Mapping[str, float], top: Effect) -> "OnTop":
        """``top`` on top of ``under`` at ``under_values``.

        Parameters
        ----------
        under : Effect
            The accepted effect.
        under_values : mapping of str to float
            Its parameter values (SI units).
        top : Effect
            The effect to fit on top.

        Returns
        -------
        OnTop
            The combined effect, named and parametrised as ``top``.
        """
        return cls(name=top.name, stage=top.stage, needs_passby=top.needs_passby,
                   parameters=top.parameters, description=top.description, under=under,
                   under_values=_frozen(under.check(under_values)), top=top)

    @property
    def refine(self) -> bool:
        """``top``'s :attr:`Effect.refine`."""
        return self.top.refine

    def grid(self, model: RunModel) -> list[dict]:
        return self.top.grid(model)

    def neighbours(self, values: Mapping[str, float]) -> list[dict]:
        return self.top.neighbours(values)

    @property
    def alignment_keys(self) -> tuple:
        """The pair's own anchor first, then ``under``'s (its fit's alignment is where the pair starts)."""
        return (("on_top", self.under.name, self.top.name), *self.under.alignment_keys)

    def own_uncertainty(self, values: Mapping[str, float]) -> dict | None:
        return self.top.own_uncertainty(values)

    def derived(self, values: Mapping[str, float], model: RunModel | None = None) -> dict:
        return self.top.derived(values, model)

    def record_key(self, values: Mapping[str, float]) -> tuple:
        return ("on_top", self.under.record_key(dict(self.under_values)), self.top.record_key(values))

    def ensure_inner(self, model: RunModel) -> None:
        """Simulate ``under``'s pass-by in ``model`` (kept when the model goes to a worker process).

        Parameters
        ----------
        model : RunModel
            The run's model.
        """
        if self.under.needs_passby:
            self._stacked(model, self.under, dict(self.under_values))

    @staticmethod
    def _stacked(model: RunModel, inner: Effect, values: dict) -> StackedModel:
        key = inner.record_key(values)
        inputs = inner.passby_inputs(model, inner.check(values))
        pb = model.passby(key, **inputs)
        model.keep_passby(key)
        return StackedModel(model, inputs, pb)

    def apply(self, model: RunModel, values: Mapping[str, float]) -> SimRecord:
        values = self.top.check(values)
        return model.cached_record(self.record_key(values), lambda: self._combined(model, values))

    def _combined(self, model: RunModel, values: dict) -> SimRecord:
        under_values = dict(self.under_values)
        if self.under.needs_passby:
            return self.top.apply(self._stacked(model, self.under, under_values), values)
        if self.top.needs_passby:
            return self.under.apply(self._stacked(model, self.top, values), under_values)
        top, under, base = self.top.apply(model, values), self.under.apply(model, under_values), NONE.apply(model, {})
        signals = {k: top.signals[k] + under.signals[k] - base.signals[k] for k in base.signals}
        return SimRecord(base.time_s, signals, base.quantities, base.phase_times_s)
