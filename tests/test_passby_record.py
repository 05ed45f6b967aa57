"""The pass-by's record at a chosen output rate: the same signals as the fine record, at fewer samples."""
from __future__ import annotations

import numpy as np
import pytest

from urva_exudyn.errors import InputError
from urva_exudyn.passby import simulate
from urva_exudyn.passby_plan import bounded_segments
from urva_exudyn.scenario import load_scenario


def test_bounded_segments_cut_on_whole_steps():
    pieces = bounded_segments([(0.0, 0.3, 1e-4), (0.3, 0.30004, 2e-5)], max_steps=1000)
    assert pieces[:3] == [(0.0, pytest.approx(0.1), 1e-4), (pytest.approx(0.1), pytest.approx(0.2), 1e-4),
                          (pytest.approx(0.2), 0.3, 1e-4)]
    assert pieces[3] == (0.3, 0.30004, 2e-5)


def test_output_rate_keeps_the_fine_records_values_at_its_times():
    base = ["simulation.settle_distance_m=1", "simulation.coarse_time_step_s=0"]
    fine = simulate(load_scenario(None, base))
    rate = simulate(load_scenario(None, base + ["simulation.output_rate_hz=10000"]))
    assert len(rate.time_s) == pytest.approx(len(fine.time_s) / 5, abs=1)
    at = np.searchsorted(fine.time_s, rate.time_s - 1e-9)
    assert np.allclose(fine.time_s[at], rate.time_s, atol=1e-12)
    # the solve restarts every 5000 steps with an output rate (Exudyn stores every step of a solve)
    for name, signals in fine.bodies.items():
        a = signals.acceleration_m_s2[at]
        assert np.abs(rate.bodies[name].acceleration_m_s2 - a).max() < 1e-4 * np.abs(a).max(), name
    assert np.abs(rate.sleeper_force_n - fine.sleeper_force_n[:, at]).max() < 1e-4 * np.abs(fine.sleeper_force_n).max()
    for a, b in zip(fine.wheels, rate.wheels):
        assert np.abs(b.force_n - a.force_n[at]).max() < 1e-4 * a.force_n.max()


def test_an_output_rate_above_the_step_rate_is_refused():
    with pytest.raises(InputError, match="output_rate_hz"):
        simulate(load_scenario(None, ["simulation.settle_distance_m=1", "simulation.output_rate_hz=1e6"]))
