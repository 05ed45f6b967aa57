"""Blind trial: virtual measurements with a hidden effect, diagnosed without the truth, then scored.

For each case (:func:`generate_case`):

1. an effect is drawn at random from the catalogue or ``none`` (or given),
   with random parameters from its *draw range* (:data:`DRAW`: inside the
   fit bounds, away from the null effect, e.g. a stiffness factor at least
   1.4 away from 1; for ``other_wheels`` a tram's bogie pitch, 8-15 m, which
   only records that cover it show; for ``wheel_flat`` a phase per run), or
   given (``values``); ``rail_roughness`` gets a random realisation seed, one rail for all four
   runs (the diagnosis does not know it: it estimates the realisation from the
   fitted runs);
2. the four standard runs (:data:`STANDARD_RUNS`: 5.56 and 8.33 m/s x tyre
   stiffness 145 and 13 MN/m) are simulated with it, with the sensors
   :data:`SENSORS` (motor-wheel acceleration, ground velocity at 2 m and
   8 m opposite the step), resampled to :data:`RATE_HZ`, given white sensor
   noise of standard deviation ``noise_fraction`` (default 0.5 %) of each
   channel's peak, a random time origin (0-100 s) and a random 0-10 ms cut
   at the start, and written with
   :func:`~urva_exudyn.measurement.write_measurement` into
   ``<case>/measurement/``;
3. the truth is sealed in ``<case>/sealed/truth.json``, which the diagnosis
   never reads (it gets only the measurement folder and the base scenario);
4. the diagnosis runs (``<case>/diagnosis/``), then the truth is unsealed
   and the case scored.

:func:`blind_trial` runs several cases and scores them: a confusion matrix
over effects (truth x diagnosis), the top-1 accuracy and the held-out gap
reduction of each case.  The virtual measurements come from the same model
as the diagnosis (apart from the noise, the time origin and the roughness
realisation): the trial tests the diagnosis, not the model.

Two options make the campaigns less kind:

* ``mode="model_form_error"``: the campaign comes from a different model
  than the one that diagnoses it (:func:`model_form_scenario`): railpad and
  ballast stiffness and the soil's wave speeds off by 2-5 % each (random
  sign), and the exact Lamb soil (``soil_model.green = "exact"``) against
  the paper's law.  The diagnosis is not told; its ``none`` threshold must
  hold on such data (a campaign whose only difference is this error must
  not be pinned on an effect).  The truth records the errors.
* ``realistic=True`` (:data:`REALISTIC`): whole-vehicle records (the
  vehicle from :data:`REALISTIC_SETTLE_S` before the leading wheel meets the
  step to :data:`REALISTIC_DECAY_S` after the trailing one has left it, and
  after the further wheel groups of a hidden ``other_wheels``,
  :meth:`~urva_exudyn.diagnosis.model.Effect.trailing_s`; the records then cut by a random 0-0.2 s at the start), sensor noise of
  1-2 % of each channel's peak, a slow drift on the ground channels (a
  random walk low-passed below 1 Hz, 3 % of the channel's peak), written at
  4096 Hz with time stamps printed to 1 us.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .effects import CATALOGUE, EFFECTS, RailRoughness, virtual_effect
from .model import RunModel

__all__ = ["STANDARD_RUNS", "run_name", "TRIAL_OVERRIDES", "RATE_HZ", "NOISE_FRACTION", "MODES", "REALISTIC_SETTLE_S",
           "REALISTIC_DECAY_S", "REALISTIC_RATE_HZ", "REALISTIC_NOISE", "REALISTIC_DRIFT", "FORM_ERROR_RANGE", "DRAW",
           "SENSORS", "sensors_for", "model_form_scenario", "realistic_scenario", "virtual_campaign", "CaseResult",
           "TrialResult", "generate_case", "blind_trial"]

STANDARD_RUNS = ((5.56, 1.45e8), (5.56, 1.3e7), (8.33, 1.45e8), (8.33, 1.3e7))


def run_name(speed_m_s: float, tyre_stiffness_n_per_m: float) -> str:
    """The name of a standard run in a virtual campaign (its folder's name).

    Parameters
    ----------
    speed_m_s : float
        The run's speed, m/s.
    tyre_stiffness_n_per_m : float
        Its tyre stiffness, N/m.

    Returns
    -------
    str
        ``run_v<speed>_kt<stiffness in MN/m>MN``.
    """
    return f"run_v{speed_m_s:g}_kt{tyre_stiffness_n_per_m / 1e6:g}MN"


#: short records: the leading wheel only (settle 0.3 m, 0.12 s), time step 1e-4 s (resolves 500 Hz,
#: 1/20 of the contact time at 8.33 m/s)
TRIAL_OVERRIDES = {"simulation.settle_distance_m": 0.3, "simulation.duration_s": 0.12,
                   "simulation.time_step_s": 1e-4}
RATE_HZ = 2000.0
NOISE_FRACTION = 0.005
MODES = ("inverse", "model_form_error")
#: realistic records: settle before the leading wheel meets the step and decay after the trailing wheel (s)
REALISTIC_SETTLE_S = 0.6
REALISTIC_DECAY_S = 0.5
#: realistic records: sample rate (Hz), noise (fraction of each channel's peak), ground drift (fraction of peak)
REALISTIC_RATE_HZ = 4096.0
REALISTIC_NOISE = (0.01, 0.02)
REALISTIC_DRIFT = 0.03
#: model-form error: relative errors of pad stiffness, ballast stiffness and soil wave speeds, drawn in this range
FORM_ERROR_RANGE = (0.02, 0.05)


def _log_uniform(rng, a, b):
    return float(math.exp(rng.uniform(math.log(a), math.log(b))))


def _away_from_one(rng, a=1.4, b=2.0):
    return _log_uniform(rng, a, b) ** (1 if rng.random() < 0.5 else -1)


#: random parameters of each effect for the trial (inside the fit bounds, away from the null effect)
DRAW = {
    "none": lambda rng: {},
    # impact_x_m: run name -> where the flat first meets the rail in that run, m from the step (a truth,
    # not a fitted parameter: each run's phase is its own, and the diagnosis locates it; see
    # effects.virtual_effect)
    "wheel_flat": lambda rng: {"depth_m": _log_uniform(rng, 2e-4, 8e-4),
                               "impact_x_m": {run_name(*r): float(rng.uniform(-0.2, 0.2)) for r in STANDARD_RUNS}},
    "rail_roughness": lambda rng: {"psd_level_m3": _log_uniform(rng, 3e-8, 1e-7), "slope": rng.uniform(2.5, 3.5)},
    "voided_sleeper": lambda rng: {"sleeper_offset": float(rng.integers(-1, 2)), "count": float(rng.integers(1, 5)),
                                   "stiffness_ratio": _log_uniform(rng, 0.03, 0.2), "ballast_gap_m": 0.0},
    "track_stiffness": lambda rng: {"pad_factor": _away_from_one(rng), "ballast_factor": _away_from_one(rng)},
    # a tram's next bogie: 8-15 m behind (seen only in records that cover it: realistic mode)
    "other_wheels": lambda rng: {"spacing_m": rng.uniform(8.0, 15.0), "load_ratio": rng.uniform(0.5, 1.3),
                                 "count": 1.0},
    "sleeper_coupling": lambda rng: {},
    "soil_layer": lambda rng: {"thickness_m": _log_uniform(rng, 0.5, 3.0), "layer_c_s_m_s": rng.uniform(70, 120),
                               "layer_quality_factor": _log_uniform(rng, 8.0, 30.0)},
    "soil_damping": lambda rng: {"quality_factor": _log_uniform(rng, 4.0, 6.5) if rng.random() < 0.5
                                 else _log_uniform(rng, 30.0, 60.0), "q_exponent": 0.0},
}


def sensors_for(scenario, ground_only: bool = False):
    """The sensors of a virtual run: the motor acceleration and the ground velocity 2 m and 8 m from the track.

    Parameters
    ----------
    scenario : Scenario
        The run's scenario (the step's position, the motor body).
    ground_only : bool
        Leave out the vehicle sensor (a ground-vibration survey).

    Returns
    -------
    tuple of Sensor
        The sensors.
    """
    from ..measurement import Sensor
    x = scenario.conditions.step_position_m
    ground = (Sensor("ground_vel_z_2m", "velocity", "m/s", x_m=x, y_m=2.0),
              Sensor("ground_vel_z_8m", "velocity", "m/s", x_m=x, y_m=8.0))
    if ground_only:
        return ground
    return (Sensor("motor_wheel_acc_z", "acceleration", "m/s^2", body=scenario.vehicle.motor_body.name), *ground)


SENSORS = ("motor_wheel_acc_z", "ground_vel_z_2m", "ground_vel_z_8m")


def model_form_scenario(scenario, rng) -> tuple:
    """The scenario of a model-form-error campaign and the errors drawn (module docstring).

    Parameters
    ----------
    scenario : Scenario
        The diagnosis's base scenario.
    rng : numpy.random.Generator
        Draws the errors.

    Returns
    -------
    (Scenario, dict)
        The campaign's scenario, and the errors: ``pad_factor``, ``ballast_factor``, ``soil_speed_factor``
        (dimensionless) and ``green``.
    """
    import dataclasses

    def factor():
        return float(1.0 + rng.uniform(*FORM_ERROR_RANGE) * (1 if rng.random() < 0.5 else -1))

    errors = {"pad_factor": factor(), "ballast_factor": factor(), "soil_speed_factor": factor(), "green": "exact"}
    track = scenario.track.scaled(k_pad_n_per_m=errors["pad_factor"], k_ballast_n_per_m=errors["ballast_factor"])
    soil = scenario.soil
    if hasattr(soil, "c_rayleigh_m_s"):
        k = errors["soil_speed_factor"]
        soil = dataclasses.replace(soil, c_p_m_s=soil.c_p_m_s * k, c_s_m_s=soil.c_s_m_s * k,
                                   c_rayleigh_m_s=soil.c_rayleigh_m_s * k)
    soil_model = dataclasses.replace(scenario.soil_model, green="exact")
    return dataclasses.replace(scenario, track=track, soil=soil, soil_model=soil_model), errors


def realistic_scenario(scenario):
    """The scenario with whole-vehicle records (module docstring, :data:`REALISTIC_SETTLE_S`).

    Parameters
    ----------
    scenario : Scenario
        A scenario.

    Returns
    -------
    Scenario
        The same with ``simulation.duration_s`` unset, ``settle_distance_m`` and ``decay_time_s`` set.
    """
    import dataclasses
    sim = dataclasses.replace(scenario.simulation, duration_s=None, decay_time_s=REALISTIC_DECAY_S,
                              settle_distance_m=REALISTIC_SETTLE_S * scenario.conditions.speed_m_s)
    return dataclasses.replace(scenario, simulation=sim)


def _covering(scenario, effect, values):
    """The scenario whose record also covers what the effect adds after the modelled vehicle
    (:meth:`~urva_exudyn.diagnosis.model.Effect.trailing_s`: e.g. a tram's further bogies), when its record
    ends a decay time after the vehicle (``duration_s`` unset); a fixed duration is kept."""
    import dataclasses
    sim = scenario.simulation
    extra = effect.trailing_s(effect.check(values), scenario.conditions.speed_m_s)
    if sim.duration_s is not None or extra <= 0:
        return scenario
    return dataclasses.replace(scenario, simulation=dataclasses.replace(sim, decay_time_s=sim.decay_time_s + extra))


def _drift(rng, n: int, rate_hz: float, amplitude: float) -> np.ndarray:
    """A slow drift: a random walk low-passed below 1 Hz, scaled to ``amplitude`` peak."""
    from .align import band_limit
    walk = np.cumsum(rng.normal(size=n))
    walk -= walk.mean()
    slow = band_limit(walk, rate_hz, (0.05, 0.5), taper_octaves=1.0)
    slow += np.linspace(-1.0, 1.0, n) * float(np.std(slow) or 1.0)
    return amplitude * slow / max(float(np.max(np.abs(slow))), 1e-300)


def virtual_campaign(scenario, effect_name: str, values: dict, folder, *, rng, noise_fraction: float = NOISE_FRACTION,
                     roughness_seed: int | None = None, realistic: bool = False, ground_only: bool = False,
                     effect=None) -> list[str]:
    """Simulate the standard runs with an effect and write them as a measurement into ``folder``.

    Parameters
    ----------
    scenario : Scenario
        The campaign's scenario (for a model-form-error campaign: :func:`model_form_scenario`'s).
    effect_name : str
        The hidden effect (or ``none``).
    values : dict
        Its parameters (SI units).
    folder : path
        Where the runs are written.
    rng : numpy.random.Generator
        Noise, cuts, time origins.
    noise_fraction : float
        Sensor noise, fraction of each channel's peak (realistic: drawn in :data:`REALISTIC_NOISE` instead).
    roughness_seed : int, optional
        Realisation of ``rail_roughness``.
    realistic : bool
        Whole-vehicle records, drift, 4096 Hz, time stamps to 1 us (module docstring).
    ground_only : bool
        Ground sensors only (no vehicle sensor).
    effect : Effect, optional
        Applied instead of the catalogue's ``effect_name`` (e.g. two effects at once,
        :class:`~urva_exudyn.diagnosis.model.OnTop`).

    Returns
    -------
    list of str
        The runs' names.
    """
    from ..measurement import Run, write_measurement
    from .align import resample
    folder = Path(folder)
    if effect is None:
        effect, values = virtual_effect(effect_name, values)
    if effect_name == "rail_roughness":
        effect = RailRoughness(seed=int(roughness_seed if roughness_seed is not None else rng.integers(2, 10**6)))
    rate = REALISTIC_RATE_HZ if realistic else RATE_HZ
    if realistic:
        noise_fraction = float(rng.uniform(*REALISTIC_NOISE))
    names = []
    for speed, kt in STANDARD_RUNS:
        sc = scenario.with_conditions(speed_m_s=speed, tyre_stiffness_n_per_m=kt)
        if realistic:
            sc = realistic_scenario(sc)
        sc = _covering(sc, effect, values)
        sensors = sensors_for(sc, ground_only)
        name = run_name(speed, kt)
        placeholder = Run(name, folder / name, sc.conditions, sensors, np.arange(4) / rate,
                          {s.name: np.zeros(4) for s in sensors})
        rec = effect.apply(RunModel(placeholder, sc), values)
        sim_rate = (rec.time_s.size - 1) / float(rec.time_s[-1] - rec.time_s[0])
        signals = {}
        for s in sensors:
            x = resample(rec.signals[s.name], sim_rate, rate)
            peak = float(np.max(np.abs(x)))
            x = x + rng.normal(0.0, noise_fraction * peak, x.size)
            if realistic and s.on_ground:
                x = x + _drift(rng, x.size, rate, REALISTIC_DRIFT * peak)
            signals[s.name] = x
        cut = int(rng.integers(0, int(0.01 * rate) + 1))
        if realistic:
            cut = int(rng.uniform(0.0, 0.2) * rate)
        n = min(len(v) for v in signals.values())
        origin = float(rng.uniform(0.0, 100.0))
        time_s = origin + np.arange(n - cut) / rate
        if realistic:
            time_s = np.round(time_s, 6)                  # printed to 1 us
        write_measurement(folder / name, Run(name, folder / name, sc.conditions, sensors, time_s,
                                             {k: v[cut:n] for k, v in signals.items()}))
        names.append(name)
    return names


@dataclass(frozen=True)
class CaseResult:
    """One scored case of a blind trial.

    Attributes
    ----------
    case, truth, diagnosed : str
        The case's name, the hidden effect and the diagnosed one.
    truth_parameters, parameters : dict
        The hidden and the fitted parameters (SI units).
    heldout_gap_before, heldout_gap_after : float
        Held-out gap without and with the diagnosed effect, dB.
    wall_s : float
        Wall time of the diagnosis, s.
    parameters_std : dict
        Standard deviations of the fitted parameters (SI units), where reported.
    combination : tuple of str
        The effects accepted together.
    """

    case: str
    truth: str
    truth_parameters: dict
    diagnosed: str
    parameters: dict
    heldout_gap_before: float
    heldout_gap_after: float
    wall_s: float
    parameters_std: dict = None
    combination: tuple = ()

    def covered(self) -> list[bool]:
        """For a correctly named case: whether each true parameter lies within +-2 reported standard deviations
        of the fitted value (parameters without a finite standard deviation are left out)."""
        if not self.correct:
            return []
        out = []
        for k, v in (self.truth_parameters or {}).items():
            std = (self.parameters_std or {}).get(k)
            if k in self.parameters and std is not None and math.isfinite(std):
                out.append(abs(float(self.parameters[k]) - float(v)) <= 2.0 * std)
        return out

    @property
    def correct(self) -> bool:
        """True when the diagnosis named the hidden effect."""
        return self.truth == self.diagnosed

    @property
    def heldout_reduction(self) -> float:
        """Fraction of the held-out gap removed by the diagnosed effect (0 for none)."""
        if self.heldout_gap_before <= 0:
            return 0.0
        return 1.0 - self.heldout_gap_after / self.heldout_gap_before


@dataclass(frozen=True)
class TrialResult:
    """The scored cases of a blind trial.

    Attributes
    ----------
    cases : tuple of CaseResult
        The cases.
    labels : tuple of str
        The effect names of the confusion matrix.
    confusion : dict
        Truth -> diagnosed -> count.
    """

    cases: tuple[CaseResult, ...]
    labels: tuple[str, ...]
    confusion: dict          # truth -> diagnosed -> count

    @property
    def accuracy(self) -> float:
        """Share of the cases named right."""
        return sum(c.correct for c in self.cases) / max(len(self.cases), 1)

    @property
    def median_reduction(self) -> float:
        """Median held-out gap reduction over the cases with an effect (fraction)."""
        values = [c.heldout_reduction for c in self.cases if c.truth != "none"]
        return float(np.median(values)) if values else float("nan")

    @property
    def coverage(self) -> tuple[int, int]:
        """(parameters within +-2 sd, parameters with a standard deviation) over the correctly named cases."""
        flags = [f for c in self.cases for f in c.covered()]
        return sum(flags), len(flags)

    def to_json(self) -> dict:
        """``blind_trial.json``: accuracy, median reduction, coverage, confusion matrix, cases."""
        inside, total = self.coverage
        return {"top1_accuracy": self.accuracy, "median_heldout_reduction": self.median_reduction,
                "coverage_2sd": {"inside": inside, "total": total}, "labels": list(self.labels),
                "confusion": self.confusion,
                "cases": [{**c.__dict__, "correct": c.correct, "heldout_reduction": c.heldout_reduction}
                          for c in self.cases]}

    def table(self) -> str:
        """One line per case, then accuracy, median reduction and coverage."""
        lines = [f"{'case':8s} {'truth':18s} {'diagnosed':18s} {'held-out gap (dB)':>20s}  ok"]
        for c in self.cases:
            lines.append(f"{c.case:8s} {c.truth:18s} {c.diagnosed:18s} {c.heldout_gap_before:9.2f} -> "
                         f"{c.heldout_gap_after:6.2f}  {'yes' if c.correct else 'NO'}")
        lines.append(f"top-1 accuracy {100 * self.accuracy:.0f} % over {len(self.cases)} cases")
        inside, total = self.coverage
        lines.append(f"median held-out reduction {self.median_reduction:.2f}; true value within +-2 sd for "
                     f"{inside} of {total} parameters of correctly named effects")
        return "\n".join(lines)


def generate_case(scenario, folder, *, rng, effect_name: str | None = None, noise_fraction: float = NOISE_FRACTION,
                  mode: str = "inverse", realistic: bool = False, ground_only: bool = False,
                  values: dict | None = None) -> dict:
    """Draw (or take) an effect and parameters, write the virtual measurement and seal the truth.

    Parameters
    ----------
    scenario : Scenario
        The diagnosis's base scenario.
    folder : path
        The case's folder (``measurement/`` and ``sealed/`` are written there).
    rng : numpy.random.Generator
        Draws everything random.
    effect_name : str, optional
        The hidden effect (default: drawn).
    noise_fraction : float
        Sensor noise, fraction of each channel's peak.
    mode : str
        ``inverse`` (the campaign from the diagnosis's model) or ``model_form_error``.
    realistic : bool
        Realistic records (module docstring).
    ground_only : bool
        Ground sensors only.
    values : dict, optional
        The effect's parameters (SI units; default: drawn, :data:`DRAW`); the draw is made either way, so
        that the random stream does not depend on them.

    Returns
    -------
    dict
        The truth (as sealed).

    Raises
    ------
    InputError
        For an unknown effect or mode.
    """
    from ..files import write_json
    labels = ["none"] + [e.name for e in CATALOGUE]
    if effect_name is None:
        effect_name = labels[int(rng.integers(0, len(labels)))]
    if effect_name not in DRAW:
        raise InputError(f"unknown effect (allowed: {', '.join(labels)})", field="effect", value=effect_name)
    if mode not in MODES:
        raise InputError(f"unknown mode (allowed: {', '.join(MODES)})", field="mode", value=mode)
    drawn = DRAW[effect_name](rng)
    values = dict(values) if values is not None else drawn
    folder = Path(folder)
    campaign, errors = (model_form_scenario(scenario, rng) if mode == "model_form_error" else (scenario, None))
    virtual_campaign(campaign, effect_name, values, folder / "measurement", rng=rng, noise_fraction=noise_fraction,
                     realistic=realistic, ground_only=ground_only)
    truth = {"effect": effect_name, "parameters": values, "noise_fraction": noise_fraction, "mode": mode,
             "model_form_error": errors, "realistic": realistic,
             "note": "virtual measurement made by urva_exudyn.diagnosis.blind; sealed: the diagnosis does not read it"}
    (folder / "sealed").mkdir(parents=True, exist_ok=True)
    write_json(folder / "sealed" / "truth.json", truth)
    return truth


def blind_trial(scenario=None, out=None, *, cases: int | None = None, effects: list[str] | None = None,
                seed: int = 0, noise_fraction: float = NOISE_FRACTION, progress: bool = False,
                plots: bool = False, mode: str = "inverse", realistic: bool = False,
                diagnose_options: dict | None = None) -> TrialResult:
    """Run a blind trial: ``effects`` (one case each, in that order) or ``cases`` random draws.

    Parameters
    ----------
    scenario : Scenario or path, optional
        The base scenario (default: the built-in one with :data:`TRIAL_OVERRIDES`).
    out : path, optional
        Where the cases go (default: a temporary folder).
    cases : int, optional
        Number of random cases (when ``effects`` is not given).
    effects : list of str, optional
        One case per effect named, in that order.
    seed : int
        Random seed.
    noise_fraction : float
        Sensor noise, fraction of each channel's peak.
    progress : bool
        Print a line per case.
    plots : bool
        Write the diagnosis's figures.
    mode : str
        ``inverse`` or ``model_form_error`` (module docstring).
    realistic : bool
        Realistic records (module docstring).
    diagnose_options : dict, optional
        Keyword arguments of :func:`~urva_exudyn.diagnosis.report.diagnose`.

    Returns
    -------
    TrialResult
        The scored cases (also written to ``blind_trial.json``).

    Raises
    ------
    InputError
        No case, an unknown effect or mode.
    """
    import tempfile
    import time

    from ..scenario import Scenario, load_scenario
    from .report import diagnose
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario, TRIAL_OVERRIDES)
    rng = np.random.default_rng(seed)
    plan = list(effects) if effects is not None else [None] * int(cases or 0)
    if not plan:
        raise InputError("needs at least one case", field="cases", value=cases)
    root = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix="urva_blind_"))
    results = []
    for k, name in enumerate(plan):
        case = f"case_{k:02d}"
        folder = root / case
        generate_case(scenario, folder, rng=rng, effect_name=name, noise_fraction=noise_fraction, mode=mode,
                      realistic=realistic)
        started = time.perf_counter()
        d = diagnose(folder / "measurement", scenario, out=folder / "diagnosis", plots=plots,
                     **(diagnose_options or {}))
        wall = time.perf_counter() - started
        truth = json.loads((folder / "sealed" / "truth.json").read_text())   # unsealed only now
        best = d.ranking.fits[0]
        held_best = next(f for f in d.ranking.fits if f.effect == d.winner)
        results.append(CaseResult(case, truth["effect"], truth["parameters"], d.winner, dict(best.parameters),
                                  held_best.heldout_gap_before, held_best.heldout_gap_after, wall,
                                  dict(best.uncertainty or {}), d.ranking.combination.names))
        if progress:
            print(f"{case}: truth {truth['effect']}, diagnosed {d.winner} ({wall:.0f} s)", flush=True)
    labels = tuple(["none"] + [e.name for e in CATALOGUE])
    confusion = {t: {p: 0 for p in labels} for t in labels}
    for c in results:
        confusion[c.truth][c.diagnosed] += 1
    result = TrialResult(tuple(results), labels, confusion)
    from ..files import write_json
    write_json(root / "blind_trial.json", result.to_json())
    return result
