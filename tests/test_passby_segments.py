"""Fine time steps where the wheels meet an irregularity, coarse ones elsewhere: which, and what it costs in accuracy."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from urva_exudyn.passby import simulate
from urva_exudyn.passby_plan import irregularity_ranges
from urva_exudyn.rail_profile import SteppedJoint
from urva_exudyn.scenario import load_scenario

MODELS = Path(__file__).resolve().parents[1] / "models"


def scenario_with(tmp_path, irregularity: str, *overrides):
    text = (MODELS / "haeren_t2000.toml").read_text()
    for part in ("haeren_track.toml", "t2000_bogie.toml", "haeren_soil.toml"):
        text = text.replace(f'"{part}"', f'"{MODELS / part}"')
    path = tmp_path / "scenario.toml"
    path.write_text(text + "\n[[irregularity]]\n" + irregularity)
    return load_scenario(str(path), list(overrides))


def test_a_joint_is_reached_from_the_envelope_of_the_wheel():
    joint = SteppedJoint(position_m=3.0, height_m=4e-4)
    (lo, hi), = irregularity_ranges([joint], 0.34, 0.0, 10.0)
    reach = math.sqrt(2 * 0.34 * 4e-4)          # where a circular wheel first touches a corner 0.4 mm high
    assert lo == pytest.approx(3.0 - reach - 1e-3, abs=1e-9) and hi == pytest.approx(3.0 + reach + 1e-3, abs=1e-9)
    assert irregularity_ranges([joint], 0.34, 5.0, 10.0) == []


def test_dense_irregularities_get_the_fine_step_throughout(tmp_path):
    rough = scenario_with(tmp_path, 'kind = "roughness"\npsd_level_m3 = 1e-10\nslope = 2.5\nseed = 1\n'
                                    'wavelength_min_m = 0.01\nwavelength_max_m = 1.0\nx_start_m = -20.0\nx_end_m = 30.0\n')
    assert irregularity_ranges(rough.irregularities, 0.34, -10.0, 10.0) is None


def test_fine_steps_follow_a_joint_and_keep_its_peaks(tmp_path):
    position = load_scenario(None, []).conditions.step_position_m + 0.5
    joint = f'kind = "stepped_joint"\nposition_m = {position}\nheight_m = -5e-4\n'
    adaptive = simulate(scenario_with(tmp_path, joint))
    fine = simulate(scenario_with(tmp_path, joint, "simulation.coarse_time_step_s=0"))
    segments = adaptive.info["segments"]
    assert len(segments) > 3     # coarse, fine at the step and at the joint for each wheel, merged where they meet
    for wheel in adaptive.wheels:
        t_joint = (position - wheel.x_start_m) / adaptive.speed_m_s
        assert any(t0 <= t_joint <= t1 and h == adaptive.time_step_s for t0, t1, h in segments), wheel.name
    for name in ("motor_wheel", "tyre"):
        a, b = (np.abs(p.bodies[name].acceleration_m_s2).max() for p in (adaptive, fine))
        assert a == pytest.approx(b, rel=1e-3), name
    for wa, wb in zip(adaptive.wheels, fine.wheels):
        assert wa.force_n.max() == pytest.approx(wb.force_n.max(), rel=1e-3), wa.name


def test_auto_coarse_step_follows_the_highest_frequency_the_outputs_need():
    from urva_exudyn.errors import InputError
    from urva_exudyn.passby_plan import auto_coarse_time_step, resolve_coarse_time_step, support_resonance_hz
    scenario = load_scenario(None, [])
    settings, track = scenario.simulation, scenario.track
    assert settings.coarse_time_step_s == "auto"                    # the default
    assert support_resonance_hz(track) == pytest.approx(346.6, abs=0.1)   # rail bay on the pad over the sleeper
    # the default scenario: the soil's 500 Hz at 20 steps per period, today's default coarse step
    assert resolve_coarse_time_step(settings, track, 500.0).coarse_time_step_s == pytest.approx(1e-4, rel=1e-12)
    assert auto_coarse_time_step(settings, track, 1000.0)[0] == pytest.approx(4e-5, rel=1e-12)
    step, why = auto_coarse_time_step(settings, track, 5.0)       # the sleeper forces still ring at 347 Hz
    assert why["set_by"] == "support_resonance_hz" and step == pytest.approx(1.4e-4, rel=1e-12)
    rate = load_scenario(None, ["simulation.coarse_time_step_s=auto", "simulation.output_rate_hz=10000"]).simulation
    assert auto_coarse_time_step(rate, track, 500.0)[0] is None     # a 5 kHz record: the fine step throughout
    for bad in ("fast", "-1", "true"):
        with pytest.raises(InputError, match='simulation.coarse_time_step_s.*"auto"'):
            load_scenario(None, [f"simulation.coarse_time_step_s={bad}"])
