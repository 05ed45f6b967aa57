"""The pass-by (vehicle + track + Hertz contact in Exudyn), checked against references it did not produce."""
from __future__ import annotations

import math

import numpy as np
import pytest

from urva_exudyn.errors import InputError
from urva_exudyn.rail_profile import SampledProfile
from urva_exudyn.wheel import FlattedWheel
from urva_exudyn.track_receptance import receptance_matrix
from urva_exudyn.scenario import load_scenario

from conftest import SHORT_RECORD
from urva_exudyn.passby import simulate
from urva_exudyn.vehicle import contact_receptance
from urva_exudyn.builtin import builtin_dir

G = 9.81
SETTLE_M = SHORT_RECORD["simulation.settle_distance_m"]


def short_passby(*overrides, **kwargs):
    """A short record: the leading wheel meets the step after the short settle distance and the record
    ends 20 ms after it has left it (the trailing wheel's impact is not needed for these checks)."""
    extra = [f"simulation.settle_distance_m={SETTLE_M}", *overrides]
    c = load_scenario(None, extra).conditions
    duration_s = (SETTLE_M + 2 * math.sqrt(2 * c.wheel_radius_m * c.step_height_m) + c.step_length_m) \
        / c.speed_m_s + 0.02
    scenario = load_scenario(None, extra + [f"simulation.duration_s={duration_s}"])
    return simulate(scenario, **kwargs)


@pytest.fixture(scope="module")
def nominal():
    return short_passby()


def test_static_wheel_loads_follow_the_bogie_moment_balance(nominal):
    mc, mb, mm, mt, md = 7580, 1800, 1890, 80, 160
    lm, ld = 0.57, 1.13
    tyre = (mc + mb) * G * ld / (lm + ld) + (mm + mt) * G
    driving = (mc + mb) * G * lm / (lm + ld) + md * G
    loads = nominal.static_wheel_loads_n
    assert loads["tyre"] == pytest.approx(tyre, rel=1e-7)
    assert loads["driving_wheel"] == pytest.approx(driving, rel=1e-7)
    assert sum(loads.values()) == pytest.approx((mc + mb + mm + mt + md) * G, rel=1e-7)


def test_ballast_carries_vehicle_rail_and_sleepers(nominal):
    track = nominal.track
    rail = track.rail.mass_per_length_kg_m * (track.rail_end_m - track.rail_start_m) * G
    sleepers = sum(s.sleeper_mass_kg for s in track.present) * G
    vehicle = 11510 * G
    assert nominal.static_ballast_force_n == pytest.approx(vehicle + rail + sleepers, rel=1e-7)
    # the first recorded sleeper forces are the static ones
    assert nominal.sleeper_force_n[:, 0].sum() == pytest.approx(nominal.static_ballast_force_n, rel=1e-6)


def test_at_rest_without_discontinuity_nothing_moves():
    scenario = load_scenario(None, ["conditions.speed_m_s=0.0", "conditions.step_height_m=0.0",
                                    "simulation.duration_s=0.02"])
    passby = simulate(scenario)
    for name, body in passby.bodies.items():
        assert np.max(np.abs(body.acceleration_m_s2)) < 1e-6, name
        assert np.ptp(body.displacement_m) < 1e-12, name
    for wheel in passby.wheels:
        assert np.ptp(wheel.force_n) < 1e-6 * wheel.static_load_n


def peaks(passby):
    return (np.max(np.abs(passby.bodies["motor_wheel"].acceleration_m_s2)), passby.wheel("tyre").force_n.max())


def test_time_step_convergence(nominal):
    """Peak motor-wheel acceleration and contact force move by < 1 % from dt = 2e-5 s to 1e-5 s."""
    fine = short_passby("simulation.time_step_s=1e-5")
    for coarse_value, fine_value in zip(peaks(nominal), peaks(fine)):
        assert coarse_value == pytest.approx(fine_value, rel=0.01)


def test_resilient_tyre_lowers_motor_acceleration_and_sleeper_force(nominal):
    resilient = short_passby("conditions.tyre_stiffness_n_per_m=1.3e7")
    assert peaks(resilient)[0] < 0.5 * peaks(nominal)[0]
    assert resilient.sleeper_force_n.max() < nominal.sleeper_force_n.max()


def test_peak_motor_acceleration_grows_with_speed():
    accelerations = [peaks(short_passby(f"conditions.speed_m_s={v}"))[0] for v in (3.0, 7.0, 11.0)]
    assert accelerations[0] < accelerations[1] < accelerations[2]


def test_contact_phases_are_where_the_geometry_says(nominal):
    """Before the encounter the wheel feels only the sleeper passing; the step acts from the encounter on."""
    times = nominal.phase_times_s("tyre")
    t = nominal.time_s
    force = nominal.wheel("tyre").force_n
    static = nominal.static_wheel_loads_n["tyre"]
    before = t < times[0] - 1e-4
    assert np.max(np.abs(force[before] / static - 1)) < 0.02     # sleeper-passing ripple only
    rising = (t > times[0]) & (t < times[1])
    assert np.max(force[rising]) > 1.5 * static                   # the wheel climbs onto the front corner
    # the contact point reaches the corner exactly at encounter: the penetration jumps from there on
    first = np.argmax(force / static - 1 > 0.05)
    assert times[0] <= t[first] <= times[0] + 0.1 * (times[1] - times[0])


def test_wheel_flat_impacts_recur_once_per_revolution():
    speed, radius = 15.0, 0.34
    flat = FlattedWheel(radius, depth_m=3e-4, angle_rad=0.0)
    scenario = load_scenario(None, [f"conditions.speed_m_s={speed}", "conditions.step_height_m=0.0",
                                    "simulation.duration_s=0.36"])
    passby = simulate(scenario, wheel_geometry={"tyre": flat})
    force = passby.wheel("tyre").force_n
    t = passby.time_s
    # impacts: the largest force peaks, at least a third of a revolution apart
    order = np.argsort(force)[::-1]
    impacts = []
    for i in order:
        if force[i] < 1.3 * passby.static_wheel_loads_n["tyre"]:
            break
        if all(abs(t[i] - t[j]) > 0.3 * 2 * np.pi * radius / speed for j in impacts):
            impacts.append(i)
    impacts = np.sort(t[impacts])
    assert len(impacts) >= 2
    assert np.diff(impacts) == pytest.approx(2 * np.pi * radius / speed, rel=0.01)


def test_linear_contact_agrees_with_frequency_domain_solution():
    """Small harmonic roughness, contact never lost: the time-domain dynamic contact force amplitude equals
    F = (A_track + A_vehicle + 1/k_H)^-1 z from the track receptance (averaged over a sleeper bay), the
    free vehicle's receptance and the linearised Hertz springs, within 5 %."""
    speed, wavelength, amplitude = 2.0, 0.025, 5e-6            # 80 Hz, 5 micrometres
    x = np.arange(-5.0, 25.0, 2.5e-4)
    profile = SampledProfile(x, amplitude * np.sin(2 * np.pi * x / wavelength))
    scenario = load_scenario(None, [f"conditions.speed_m_s={speed}", "conditions.step_height_m=0.0",
                                    "simulation.duration_s=0.8", "simulation.time_step_s=5e-5"])
    passby = simulate(scenario, profile=profile)
    frequency = speed / wavelength
    t = passby.time_s
    window = t > 0.2                                            # after the start-up transient
    basis = np.column_stack([np.sin(2 * np.pi * frequency * t[window]), np.cos(2 * np.pi * frequency * t[window]),
                             np.ones(window.sum())])
    vehicle = scenario.vehicle
    names = [b.name for b in vehicle.contact_bodies]
    measured = []
    for name in names:
        wheel = passby.wheel(name)
        assert wheel.in_contact.all()
        (s, c, _), *_ = np.linalg.lstsq(basis, wheel.force_n[window], rcond=None)
        measured.append(math.hypot(s, c))
    # frequency domain: wheels at their mean positions over the window, track receptance averaged over a bay
    x_wheels = np.array([passby.wheel(n).x_start_m for n in names]) + speed * 0.5
    bay = passby.track.nominal_spacing_m
    shifts = np.linspace(0, bay, 6, endpoint=False)
    track = np.mean([receptance_matrix(passby.track, x_wheels + d, [frequency])[0] for d in shifts], axis=0)
    vehicle_h = contact_receptance(vehicle, [frequency])[0]
    hertz = np.diag([1.5 * passby.wheel(n).hertz_constant ** (2 / 3) * passby.wheel(n).static_load_n ** (1 / 3)
                     for n in names])
    z = amplitude * np.exp(1j * 2 * np.pi * x_wheels / wavelength)
    expected = np.abs(np.linalg.solve(track + vehicle_h + np.linalg.inv(hertz), z))
    assert np.array(measured) == pytest.approx(expected, rel=0.05)


def test_too_coarse_time_step_is_refused_with_what_to_change():
    scenario = load_scenario(None, ["simulation.time_step_s=5e-4"])
    with pytest.raises(InputError) as info:
        simulate(scenario)
    assert "simulation.time_step_s" in str(info.value) and "<=" in str(info.value)


def test_too_short_track_is_refused_with_what_to_change():
    scenario = load_scenario(None, ['simulation.track_layout="as_given"', "track.supports.count=8"])
    with pytest.raises(InputError) as info:
        simulate(scenario)
    message = str(info.value)
    assert "too short" in message and "add sleepers" in message


def test_coarse_steps_away_from_the_impacts_agree_with_fine_steps_throughout(nominal):
    """The default solve uses 1e-4 s steps before the encounter and in the decay; all-fine steps agree."""
    assert len(nominal.info["segments"]) > 1 and nominal.info["segments"][0][2] > nominal.time_step_s
    fine = short_passby("simulation.coarse_time_step_s=0")
    assert len(fine.info["segments"]) == 1
    for a, b in zip(peaks(nominal), peaks(fine)):
        assert a == pytest.approx(b, rel=1e-3)
    assert nominal.sleeper_force_n.max() == pytest.approx(fine.sleeper_force_n.max(), rel=1e-3)
    motor, motor_fine = (p.bodies["motor_wheel"].acceleration_m_s2 for p in (nominal, fine))
    assert np.max(np.abs(motor - motor_fine)) < 0.01 * np.max(np.abs(motor_fine))


def test_a_whole_tram_runs_without_new_code():
    """models/t2000_tram.toml (two cars on three bogies) through the same simulate: loads sum to its weight."""
    scenario = load_scenario(None, ['vehicle="t2000_tram.toml"', "conditions.step_height_m=0.0",
                                    "simulation.duration_s=0.01"])
    passby = simulate(scenario)
    assert len(passby.wheels) == 6
    weight = scenario.vehicle.weight_n(G)
    assert sum(passby.static_wheel_loads_n.values()) == pytest.approx(weight, rel=1e-7)
    assert passby.static_ballast_force_n > weight


def test_any_support_layout_is_simulated_as_given(tmp_path):
    """Sleepers off the regular grid (here 0.6-0.8 m apart) are used as they are, not re-laid."""
    models = builtin_dir()
    rng = np.random.default_rng(3)
    positions = np.concatenate([[0.0], np.cumsum(rng.uniform(0.6, 0.8, 24))])
    text = (models / "haeren_track.toml").read_text().replace(
        "count = 20 ", "positions_m = [" + ", ".join(f"{x:.4f}" for x in positions) + "] #")
    (tmp_path / "track.toml").write_text(text)
    scenario = load_scenario(None, {**SHORT_RECORD, "track": str(tmp_path / "track.toml"),
                                    "conditions.step_position_m": 8.0, "simulation.duration_s": 0.06})
    passby = simulate(scenario)
    assert np.allclose(passby.sleeper_x_m, np.round(positions, 4))
    assert sum(passby.static_wheel_loads_n.values()) == pytest.approx(scenario.vehicle.weight_n(G), rel=1e-7)


def test_hertz_from_radii_is_an_alternative_that_the_output_names():
    """Hertz theory (equal radii: a sphere on a flat, F = 4/3 E* sqrt(R) d^1.5) as the option to k_Hz = 1e9 N/m."""
    from urva_exudyn.contact import hertz_constant_from_radii
    e_star = 210e9 / (2 * (1 - 0.3 ** 2))
    assert hertz_constant_from_radii(0.3, 0.3) == pytest.approx(4 / 3 * e_star * math.sqrt(0.3), rel=1e-12)
    scenario = load_scenario(None, ['simulation.hertz="radii"', "conditions.step_height_m=0.0",
                                    "simulation.duration_s=0.01"])
    passby = simulate(scenario)
    assert "Hertz theory" in passby.hertz_source
    tyre = passby.wheel("tyre")
    linearised = 1.5 * tyre.hertz_constant ** (2 / 3) * tyre.static_load_n ** (1 / 3)
    # the paper's linearised stiffness (appendix, k_Hz = 1e9 N/m) is recovered within 30 % by Hertz theory
    assert linearised == pytest.approx(1e9, rel=0.3)
