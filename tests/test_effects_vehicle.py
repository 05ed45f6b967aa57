"""Source effects at full scale: a wheel flat that strikes every 2 pi R with a phase of its own in
every run, and the rest of the vehicle (further wheel groups 1-40 m behind); the catalogue's
``confused_with`` texts.

The campaigns (``effects_campaign``) are simulated by hand: a flatted wheel placed at a different
angle in each run, a second copy of the bogie 2.6 m behind the first (a two-vehicle pass-by in
Exudyn, not a superposition).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from urva_exudyn.diagnosis.effects import CATALOGUE, effect
from urva_exudyn.diagnosis.effects_vehicle import wheel_groups
from urva_exudyn.wheel import FlattedWheel

#: first flat-centre contact (m along the track) in each run, by speed: the 8.33 m/s run strikes twice
FIRST_IMPACT_X_M = {5.56: 7.5, 8.33: 6.95}
FLAT_DEPTH_M = 3e-4


def test_every_effect_says_what_it_cannot_be_told_apart_from_and_what_separates_them():
    for e in CATALOGUE:
        assert "cannot be told apart from" in e.confused_with and "separated by" in e.confused_with, e.name


def test_wheel_groups_of_the_example_tram_are_its_three_bogies_9_m_apart():
    from urva_exudyn.vehicle_file import load_vehicle
    from urva_exudyn.scenario import load_scenario
    tram = load_vehicle(load_scenario(None).vehicle.source.replace("t2000_bogie", "t2000_tram"))
    groups = wheel_groups(tram)
    assert len(groups) == 3
    np.testing.assert_allclose([g[0] for g in groups], [0.57, -8.43, -17.43])
    assert len(wheel_groups(load_scenario(None).vehicle)) == 1


def test_delay_correlation_returns_the_amplitude_and_delay_of_a_copy_in_the_residual():
    from urva_exudyn.diagnosis.locate import RunResidual, delay_correlation
    rate = 2000.0
    t = np.arange(4000) / rate
    base = np.exp(-((t - 0.3) / 0.02) ** 2) * np.sin(2 * np.pi * 60 * t)
    delay, amplitude = 0.8125, 0.7
    copy = amplitude * np.interp(t - delay, t, base, left=0.0)
    res = RunResidual(t, {"g": copy}, {"g": base}, {"g": 1.0}, ("g",), (), {"g": 2.0})
    delays = np.arange(0.1, 1.5, 0.5 / rate)
    c = delay_correlation(res, ("g",), delays)
    k = int(np.argmax(c))
    assert delays[k] == pytest.approx(delay, abs=1 / rate)
    assert c[k] == pytest.approx(amplitude, rel=0.01)


def _flat_campaign(folder, scenario, vehicle=True):
    from effects_campaign import write_campaign
    radius = scenario.vehicle.leading_contact.wheel_radius_m

    def truth(s):
        angle = FIRST_IMPACT_X_M[s.conditions.speed_m_s] / radius
        return s, {"wheel_geometry": {s.vehicle.leading_contact.name: FlattedWheel(radius, FLAT_DEPTH_M, angle)}}
    return write_campaign(folder, scenario, truth, vehicle=vehicle)


def _assert_flat_located(ev, e):
    """Each run's flat centre, searched with the model around the folded residual peak (2.5 mm
    resolution), and the depth that starts the fit."""
    located = {run.conditions.speed_m_s: e.phases_x_m[run.name] for run in ev.runs}
    for speed, x in FIRST_IMPACT_X_M.items():
        assert abs(x - located[speed]) <= 0.005, (speed, located)
    assert e.depth_start_m == pytest.approx(FLAT_DEPTH_M, rel=0.3)


def test_wheel_flat_impacts_are_located_in_each_runs_own_residual_with_ground_sensors_only(tmp_path):
    from effects_campaign import model_scenario
    from urva_exudyn.diagnosis.fit import Evaluator, split_runs
    from urva_exudyn.measurement import read_measurement
    scenario = model_scenario(**{"simulation.duration_s": 0.3})
    ev = Evaluator(read_measurement(_flat_campaign(tmp_path / "m", scenario, vehicle=False)), scenario, workers=1)
    _assert_flat_located(ev, effect("wheel_flat").prepared(ev, split_runs(ev.runs)[0]))


@pytest.mark.slow
def test_wheel_flat_depth_is_shared_and_each_runs_phase_is_its_own(tmp_path):
    """With an axle-box sensor: located (as with ground sensors only), then fitted."""
    from effects_campaign import fit_on, model_scenario
    scenario = model_scenario(**{"simulation.duration_s": 0.3})
    period = 2 * math.pi * scenario.vehicle.leading_contact.wheel_radius_m
    assert 6.95 + period < 6.874 + 8.33 * 0.3     # the fast run holds two impacts
    fit, std, ev, e = fit_on(_flat_campaign(tmp_path / "m", scenario), scenario, effect("wheel_flat"))
    _assert_flat_located(ev, e)
    assert abs(fit.parameters["depth_m"] - FLAT_DEPTH_M) <= 3 * std["depth_m"], (fit.parameters, std)
    assert fit.parameters["depth_m"] == pytest.approx(FLAT_DEPTH_M, rel=0.1)
    step = scenario.conditions.step_position_m
    for run in ev.runs:
        found = fit.derived[f"first_impact_x_m[{run.name}]"] + step
        assert found == pytest.approx(FIRST_IMPACT_X_M[run.conditions.speed_m_s], abs=0.01)
    assert fit.heldout_gap_after < 0.3 * fit.heldout_gap_before


@pytest.mark.slow
def test_other_wheels_finds_a_second_vehicle_simulated_behind_the_first(tmp_path):
    import dataclasses
    from effects_campaign import fit_on, model_scenario, with_second_vehicle, write_campaign
    scenario = model_scenario(**{"simulation.duration_s": 0.6})
    spacing = 2.6
    folder = write_campaign(tmp_path / "m", scenario, lambda s: (
        dataclasses.replace(s, vehicle=with_second_vehicle(s.vehicle, spacing)), {}))
    fit, std, _, e = fit_on(folder, scenario, effect("other_wheels"))
    assert e.located[0][0] == pytest.approx(spacing, abs=0.1)          # located before the fit
    assert fit.derived["located_spacing_m"] == pytest.approx(spacing, abs=0.1)
    p = fit.parameters
    assert (p["count"], abs(p["spacing_m"] - spacing) <= 3 * std["spacing_m"]) == (1, True), (p, std)
    assert abs(p["load_ratio"] - 1.0) <= 3 * std["load_ratio"], (p, std)
    assert fit.heldout_gap_after < 0.3 * fit.heldout_gap_before


def test_other_wheels_reports_the_located_spacing_nearest_the_fitted_one():
    from urva_exudyn.diagnosis.effects_vehicle import OtherWheels
    values = {"spacing_m": 13.41, "load_ratio": 1.0, "count": 2}
    located = OtherWheels(located=((12.05, 0.2), (13.85, 0.22), (15.6, 0.2))).derived(values)
    assert located == {"group_1_behind_m": 13.41, "group_2_behind_m": 26.82, "located_spacing_m": 13.85}
    assert "located_spacing_m" not in OtherWheels().derived(values)       # not located: nothing to report


def test_a_delay_longer_than_the_record_leaves_nothing_and_a_fraction_of_a_sample_is_exact():
    from urva_exudyn.diagnosis.effects_vehicle import delayed
    dt = 1e-3
    t = np.arange(1000) * dt
    x = np.exp(-((t - 0.3) / 0.01) ** 2)
    assert np.all(delayed(x, 1.7, dt) == 0.0)                     # an FFT shift would wrap it around
    y = delayed(x, 0.2345, dt)
    np.testing.assert_allclose(y, np.exp(-((t - 0.5345) / 0.01) ** 2), atol=1e-6)


def test_a_virtual_flat_strikes_where_its_truth_says_in_every_run(short_scenario):
    """``virtual_effect`` turns a truth's impact_x_m into the flat's phase: the same pass-by as a
    hand-placed FlattedWheel."""
    from urva_exudyn.diagnosis.effects import virtual_effect
    from urva_exudyn.diagnosis.model import RunModel
    from urva_exudyn.measurement import Run
    from urva_exudyn.passby import simulate
    from effects_campaign import sensors_for
    sc = short_scenario(simulation__duration_s=0.12, simulation__time_step_s=1e-4)
    sensors = sensors_for(sc)
    run = Run("virtual", None, sc.conditions, sensors, np.arange(4) / 2000.0, {s.name: np.zeros(4) for s in sensors})
    e, values = virtual_effect("wheel_flat", {"depth_m": 3e-4, "impact_x_m": 0.1})
    assert values == {"depth_m": 3e-4}
    rec = e.apply(RunModel(run, sc), values)
    radius = sc.vehicle.leading_contact.wheel_radius_m
    wheel = FlattedWheel(radius, 3e-4, (sc.conditions.step_position_m + 0.1) / radius)
    direct = simulate(sc, wheel_geometry={sc.vehicle.leading_contact.name: wheel})
    np.testing.assert_array_equal(rec.signals["motor_wheel_acc_z"], direct.bodies[sc.vehicle.motor_body.name].acceleration_m_s2)


def test_with_a_whole_tram_as_the_vehicle_a_second_unit_starts_the_fit():
    """The base model of a whole tram holds its bogies; other_wheels then tries the next unit:
    the tram's length (first to last wheel, 19.7 m) plus one bogie pitch (9 m)."""
    from types import SimpleNamespace as NS
    from urva_exudyn.diagnosis.effects import OtherWheels
    from urva_exudyn.scenario import load_scenario
    from urva_exudyn.vehicle_file import load_vehicle
    tram = load_vehicle(load_scenario(None).vehicle.source.replace("t2000_bogie", "t2000_tram"))
    rate = 2000.0
    t = np.arange(4000) / rate
    base = np.exp(-((t - 0.3) / 0.02) ** 2) * np.sin(2 * np.pi * 60 * t)
    noise = np.random.default_rng(0).normal(0.0, 1e-3, t.size)
    aligned = NS(meas={"g": base + noise}, sim={"g": base}, time_s=t)
    sensor = NS(name="g", y_m=2.0, on_ground=True)
    model = NS(scenario=NS(vehicle=tram), speed_m_s=8.0, ground_sensors=(sensor,), body_sensors=())
    ev = NS(models=[model], aligned=lambda effect, values, i: (aligned, ()))
    located = OtherWheels().prepared(ev, [0]).located
    assert located[-1] == pytest.approx((0.57 + 19.13 + 9.0, 1.0))


def test_folded_residual_finds_an_impact_that_recurs_every_period_and_not_one_in_noise():
    from types import SimpleNamespace as NS
    from urva_exudyn.diagnosis.effects_vehicle import FLAT_MIN_SCORE
    from urva_exudyn.diagnosis.locate import RunResidual, folded_peak_x_m
    rate, speed, period = 4096.0, 8.0, 2.136
    t = np.arange(int(0.9 * rate)) / rate
    model = NS(lead_path_m=(5.0, 5.0 + speed * t[-1]), speed_m_s=speed)
    x = 5.0 + speed * t
    rng = np.random.default_rng(3)
    noise = rng.normal(0.0, 1.0, t.size)
    impacts = sum(30.0 * np.exp(-((x - x0) / 0.004) ** 2) for x0 in (5.7, 5.7 + period))
    res = RunResidual(t, {"a": noise + impacts}, {"a": 0 * t}, {"a": 1.0}, (), ("a",), {})
    found, score = folded_peak_x_m(model, res, ("a",), period)
    assert found == pytest.approx(5.7, abs=0.005) and score > FLAT_MIN_SCORE
    quiet = RunResidual(t, {"a": noise}, {"a": 0 * t}, {"a": 1.0}, (), ("a",), {})
    assert folded_peak_x_m(model, quiet, ("a",), period)[1] < FLAT_MIN_SCORE
