"""Short synthetic campaigns for the effect tests, made by a route independent of the effects' own code.

Each run is simulated directly (``passby.simulate`` + ``job.ground_motion``) with a hand-built
scenario or wheel (a track whose supports are edited by hand, a soil with a damping law set by
hand, a flatted wheel placed by hand) at a finer time step than the diagnosis uses, resampled
with scipy's polyphase filter, given 1 % white noise of each channel's peak, a random time
origin, and written in the measurement format.  The diagnosis reads them back as a user's
measurement would be read.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.signal import resample_poly

from urva_exudyn.diagnosis.fit import Evaluator, fit_effect, parameter_uncertainty, split_runs
from urva_exudyn.diagnosis.model import NONE
from urva_exudyn.job import ground_motion
from urva_exudyn.measurement import Run, Sensor, read_measurement, write_measurement
from urva_exudyn.passby import simulate
from urva_exudyn.scenario import load_scenario

#: the diagnosis's model of the campaigns: short records, time step 1e-4 s
MODEL_OVERRIDES = {"simulation.settle_distance_m": 0.3, "simulation.duration_s": 0.12,
                   "simulation.time_step_s": 1e-4}
#: the two runs (speed m/s, tyre stiffness N/m): one fitted, one held out
TWO_RUNS = ((5.56, 1.45e8), (8.33, 1.3e7))
RATE_HZ = 2000


def model_scenario(**overrides):
    """The diagnosis's base scenario (``MODEL_OVERRIDES`` plus ``overrides``, dotted keys)."""
    return load_scenario(None, {**MODEL_OVERRIDES, **overrides})


def sensors_for(scenario, distances_m=(2.0, 8.0), vehicle=True):
    x = scenario.conditions.step_position_m
    out = [Sensor("motor_wheel_acc_z", "acceleration", "m/s^2", body=scenario.vehicle.motor_body.name)] if vehicle \
        else []
    return tuple(out + [Sensor(f"ground_vel_z_{d:g}m", "velocity", "m/s", x_m=x, y_m=d) for d in distances_m])


def write_campaign(folder, scenario, truth, *, runs=TWO_RUNS, noise=0.01, seed=0, time_step_s=5e-5,
                   vehicle=True, distances_m=(2.0, 8.0)) -> Path:
    """Simulate ``runs`` with ``truth(sc) -> (scenario, simulate keyword arguments)`` and write them.

    ``scenario`` is the base scenario with the run's conditions applied per run; ``truth`` returns
    the scenario that makes the measurement (its soil is the measured one) and the keyword
    arguments of ``simulate`` (``wheel_geometry``, ``profile``).
    """
    rng = np.random.default_rng(seed)
    folder = Path(folder)
    for speed, kt in runs:
        sc = scenario.with_conditions(speed_m_s=speed, tyre_stiffness_n_per_m=kt)
        sc = _with_time_step(sc, time_step_s)
        true_sc, kwargs = truth(sc)
        sensors = sensors_for(sc, distances_m, vehicle)
        pb = simulate(true_sc, **kwargs)
        ground = [s for s in sensors if s.on_ground]
        g = ground_motion(true_sc, pb, receivers_xy_m=np.array([[s.x_m, s.y_m] for s in ground]))
        rate_in = round(1.0 / float(pb.time_s[1] - pb.time_s[0]))
        signals = {}
        for s in sensors:
            x = pb.bodies[s.body].acceleration_m_s2 if s.body else g.velocity_m_s[ground.index(s)]
            x = resample_poly(x, RATE_HZ, rate_in)
            signals[s.name] = x + rng.normal(0.0, noise * float(np.max(np.abs(x))), x.size)
        n = min(v.size for v in signals.values())
        time_s = float(rng.uniform(0.0, 50.0)) + np.arange(n) / RATE_HZ
        name = f"run_v{speed:g}_kt{kt / 1e6:g}MN"
        write_measurement(folder / name, Run(name, folder / name, sc.conditions, sensors, time_s,
                                             {k: v[:n] for k, v in signals.items()}))
    return folder


def _with_time_step(sc, dt):
    import dataclasses
    return dataclasses.replace(sc, simulation=dataclasses.replace(sc.simulation, time_step_s=dt))


def fit_on(folder, scenario, effect, **fit_options):
    """Prepare and fit ``effect`` on the campaign in ``folder``: (fit, uncertainty, evaluator, prepared effect)."""
    ev = Evaluator(read_measurement(folder), scenario, workers=1)
    fit_runs, held = split_runs(ev.runs)
    prepared = effect.prepared(ev, fit_runs)
    result = fit_effect(ev, prepared, fit_runs, held, **fit_options)
    std = parameter_uncertainty(ev, prepared, result.parameters, fit_runs)
    return result, std, ev, prepared


__all__ = ["MODEL_OVERRIDES", "TWO_RUNS", "model_scenario", "sensors_for", "write_campaign", "fit_on", "NONE",
           "with_second_vehicle"]


def with_second_vehicle(vehicle, spacing_m: float, suffix: str = "_2"):
    """The vehicle followed by a copy of itself ``spacing_m`` behind (an independent second wheel group)."""
    import dataclasses
    from urva_exudyn.vehicle_data import Vehicle
    bodies = list(vehicle.bodies) + [dataclasses.replace(b, name=b.name + suffix, x_m=b.x_m - spacing_m)
                                     for b in vehicle.bodies]
    connectors = list(vehicle.connectors) + [
        dataclasses.replace(c, name=c.name + suffix, upper=c.upper + suffix, lower=c.lower + suffix,
                            x_m=c.x_m - spacing_m) for c in vehicle.connectors]
    tyre = None if vehicle.tyre is None else dataclasses.replace(
        vehicle.tyre, connectors=tuple(vehicle.tyre.connectors) + tuple(c + suffix for c in vehicle.tyre.connectors))
    return Vehicle(vehicle.name + "_and_another", tuple(bodies), tuple(connectors), tyre, vehicle.source)
