"""The travelling track window against the full-track pass-by it replaces (and its parts against theory)."""
from __future__ import annotations

import numpy as np
import pytest

from urva_exudyn.passby import _static_settings, _unloaded_track_state, simulate
from urva_exudyn.passby_plan import plan_of_scenario, resolve_coarse_time_step
from urva_exudyn.passby_window import window_chunks, window_end_loads, window_track
from urva_exudyn.scenario import load_scenario
from urva_exudyn.track import build_track, element_end_forces, new_system

WINDOW_M = 6.0


def compare(full, windowed) -> dict:
    """Relative peak differences of every body acceleration and contact force, and the sleeper-force error.

    The sleeper-force error is the RMS over all sleepers and times of the
    difference, over the RMS of the full-track forces (the soil's input).
    """
    peaks = {}
    for name in full.bodies:
        a = np.abs(full.bodies[name].acceleration_m_s2).max()
        peaks[f"{name} acceleration"] = np.abs(windowed.bodies[name].acceleration_m_s2).max() / a - 1
    for a, b in zip(full.wheels, windowed.wheels):
        peaks[f"{a.name} contact force"] = b.force_n.max() / a.force_n.max() - 1
    peaks["sleeper force"] = windowed.sleeper_force_n.max() / full.sleeper_force_n.max() - 1
    error = windowed.sleeper_force_n - full.sleeper_force_n
    rms = float(np.sqrt(np.mean(error ** 2)) / np.sqrt(np.mean(full.sleeper_force_n ** 2)))
    return {"peaks": peaks, "sleeper_rms": rms}


def test_element_end_forces_vanish_for_rigid_motion_and_match_a_cantilever():
    rail = load_scenario(None, []).track.rail
    length = 0.36
    for rigid in ([1e-3, 0.0, 1e-3, 0.0], [0.0, 2e-3, 2e-3 * length, 2e-3]):   # translation, rotation
        assert np.allclose(element_end_forces(rail, length, rigid, gravity_m_s2=0.0), 0.0, atol=1e-9)
    # a cantilever clamped at a with a tip force P at b deflects P L^3 / (3 EI) with slope P L^2 / (2 EI):
    # the element's force on b is then -P (it holds the tip load)
    p, ei = 1e3, rail.bending_stiffness_n_m2
    tip = [0.0, 0.0, p * length ** 3 / (3 * ei), p * length ** 2 / (2 * ei)]
    forces = element_end_forces(rail, length, tip, gravity_m_s2=0.0)
    assert forces[2] == pytest.approx(-p, rel=1e-9)
    assert forces[3] == pytest.approx(0.0, abs=1e-9 * p * length)


def test_end_loads_keep_a_window_of_the_unloaded_track_in_the_full_tracks_static_state():
    scenario = load_scenario(None, ["simulation.settle_distance_m=8"])
    geometry, *_ = plan_of_scenario(scenario, scenario.simulation, None, None)
    unloaded = _unloaded_track_state(geometry.track)
    window = window_track(geometry.track, 0.0, 6.0)
    errors = []
    for loaded in (False, True):
        _, mbs = new_system()
        model = build_track(mbs, window)
        if loaded:
            from urva_exudyn.passby import _add_end_loads
            _add_end_loads(mbs, model, window_end_loads(window, unloaded))
        mbs.Assemble()
        model.read_indices(mbs)
        assert mbs.SolveStatic(_static_settings())
        y = np.asarray(mbs.systemData.GetODE2Coordinates())[model.rail_vertical_index]
        full = np.interp(model.node_x_m, unloaded["node_x_m"], unloaded["deflection_m"])
        errors.append(np.abs(y - full).max())
    free, loaded = errors
    assert loaded < 0.1 * free     # the cut rail, held by the forces of the rail beyond it, stays where it was


def test_window_chunks_cover_the_record_and_the_wheels():
    scenario = load_scenario(None, ["simulation.settle_distance_m=20", f"simulation.track_window_m={WINDOW_M}"])
    settings = resolve_coarse_time_step(scenario.simulation, scenario.track, scenario.soil_model.frequency_max_hz)
    geometry, vehicle, *_ = plan_of_scenario(scenario, settings, None, None)
    wheels = [geometry.x_reference_start_m + b.x_m for b in vehicle.contact_bodies]
    v = scenario.conditions.speed_m_s
    chunks = window_chunks(geometry, wheels, v, settings)
    assert chunks[0].start_s == 0.0 and chunks[-1].end_s == pytest.approx(geometry.end_time_s, abs=settings.time_step_s)
    for before, after in zip(chunks, chunks[1:]):
        assert after.start_s == before.end_s
    for chunk in chunks:
        x = chunk.track.positions_m
        assert x[0] <= max(min(wheels) + v * chunk.start_s - WINDOW_M + chunk.track.nominal_spacing_m,
                           geometry.track.positions_m[0])
        assert x[-1] >= min(max(wheels) + v * chunk.end_s + WINDOW_M - chunk.track.nominal_spacing_m,
                            geometry.track.positions_m[-1])
    assert max(len(c.track.supports) for c in chunks) < 0.6 * len(geometry.track.supports)


def _pair(settle_m: float):
    base = [f"simulation.settle_distance_m={settle_m}"]
    full = simulate(load_scenario(None, base))
    windowed = simulate(load_scenario(None, base + [f"simulation.track_window_m={WINDOW_M}"]))
    return full, windowed


@pytest.mark.slow
def test_a_windowed_passby_reproduces_the_full_track():
    full, windowed = _pair(8.0)
    assert windowed.info["track_window"]["chunks"] > 2
    result = compare(full, windowed)
    for name, difference in result["peaks"].items():
        assert abs(difference) < 0.001, name   # 0.5 % asked; the tyre: 0.26 % without the impact reach, 0.0012 % with
    assert result["sleeper_rms"] < 0.01
    assert windowed.sleeper_force_n.shape == full.sleeper_force_n.shape


@pytest.mark.slow
def test_a_windowed_passby_reproduces_the_full_track_over_40_m():
    full, windowed = _pair(38.0)
    assert full.speed_m_s * full.time_s[-1] > 40.0
    result = compare(full, windowed)
    for name, difference in result["peaks"].items():
        assert abs(difference) < 0.001, name   # 0.5 % asked; the tyre: 0.30 % without the impact reach, 0.032 % with it
    assert result["sleeper_rms"] < 0.01


def test_a_short_windowed_passby_carries_the_weight_on_fewer_sleepers():
    # without the impact reach: on this short record the window around the impacts would be the whole track
    scenario = load_scenario(None, ["simulation.settle_distance_m=8", f"simulation.track_window_m={WINDOW_M}",
                                    "simulation.track_window_impact_m=0"])
    windowed = simulate(scenario)
    window = windowed.info["track_window"]
    assert window["chunks"] >= 2 and window["largest_window_sleepers"] < windowed.info["sleepers"]
    assert windowed.sleeper_force_n.shape == (len(windowed.sleeper_x_m), len(windowed.time_s))
    # at t = 0 the window's static state plus the unloaded sleepers outside it carry vehicle, rail and sleepers
    assert windowed.static_ballast_force_n == pytest.approx(windowed.weight_n, rel=1e-5)
    assert sum(windowed.static_wheel_loads_n.values()) == pytest.approx(
        windowed.weight_n - windowed.track.rail.mass_per_length_kg_m * 9.81
        * (windowed.track.rail_end_m - windowed.track.rail_start_m)
        - sum(s.sleeper_mass_kg for s in windowed.track.present) * 9.81, rel=1e-6)


def test_the_window_reaches_farther_around_a_wheel_in_an_impact():
    from types import SimpleNamespace
    from urva_exudyn.passby_plan import wheel_impacts
    scenario = load_scenario(None, ["simulation.settle_distance_m=20", f"simulation.track_window_m={WINDOW_M}"])
    settings = resolve_coarse_time_step(scenario.simulation, scenario.track, scenario.soil_model.frequency_max_hz)
    geometry, vehicle, localised, phases = plan_of_scenario(scenario, settings, None, None)
    wheels = [geometry.x_reference_start_m + b.x_m for b in vehicle.contact_bodies]
    v = scenario.conditions.speed_m_s
    impacts = wheel_impacts(SimpleNamespace(settings=settings, geometry=geometry, phases_m=phases, speed_m_s=v,
                                            localised=localised,
                                            contact=SimpleNamespace(wheels=[SimpleNamespace(x_start_m=x)
                                                                            for x in wheels])))
    assert len(impacts) == len(wheels)
    chunks = window_chunks(geometry, wheels, v, settings, (), impacts)
    plain = window_chunks(geometry, wheels, v, settings)
    reach, bay = settings.track_window_impact_m, geometry.track.nominal_spacing_m
    full = geometry.track.positions_m
    for x0, lo, hi in impacts:
        for chunk in chunks:
            if lo < chunk.end_s and hi > chunk.start_s:   # the cut ends stay R from the wheel while it is in the impact
                x = chunk.track.positions_m
                assert x[0] <= max(x0 + v * max(lo, chunk.start_s) - reach + bay, full[0])
                assert x[-1] >= min(x0 + v * min(hi, chunk.end_s) + reach - bay, full[-1])
    fronts = [c.track.positions_m[-1] for c in chunks]
    assert fronts == sorted(fronts)                        # the front never moves back
    assert sum(len(c.track.supports) for c in chunks) > sum(len(c.track.supports) for c in plain)
