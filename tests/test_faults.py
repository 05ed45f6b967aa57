"""`urva run` at the edges of physics, and a solver that does not converge.

Every edge ends one of three ways, never with a traceback, a NaN or exit code 1:
exit 0 with a finite ``summary.json`` and ``signals.csv``; exit 2 (bad input) or
exit 3 (the solver failed) with one line on stderr that names the field, or the
simulated time reached, and what to change.  Where a run succeeds, the test also
checks what should physically happen (the wheel leaves the rail and lands, the
wheels meet the step when the geometry says, a soft tyre isolates the motor).
"""
from __future__ import annotations

import csv
import json
import math
import re

import numpy as np
import pytest

import urva_exudyn.passby as simulate_module
from urva_exudyn.cli import main
from urva_exudyn.errors import SolverError
from urva_exudyn.metrics import indicators
from urva_exudyn.files import write_json
from urva_exudyn.job import check_record_length
from urva_exudyn.scenario import load_scenario

from conftest import SHORT_RECORD, set_arguments


def run_edge(tmp_path, capsys, overrides: dict, name: str = "out"):
    """``urva run --quiet`` with the short record and ``overrides``; returns (code, out dir, stdout, stderr)."""
    out = tmp_path / name
    values = {**SHORT_RECORD, **overrides}
    code = main(["run", "--out", str(out), "--quiet", "--no-plots", "--no-solution-file", *set_arguments(values)])
    captured = capsys.readouterr()
    return code, out, captured.out, captured.err


def finite_numbers(value, where: str = "summary") -> list[str]:
    """Paths of every number in a JSON tree that is not finite (None is JSON null: allowed)."""
    bad = []
    if isinstance(value, dict):
        for key, item in value.items():
            bad += finite_numbers(item, f"{where}.{key}")
    elif isinstance(value, list):
        for k, item in enumerate(value):
            bad += finite_numbers(item, f"{where}[{k}]")
    elif isinstance(value, float) and not math.isfinite(value):
        bad.append(where)
    return bad


def read_signals(out) -> dict[str, np.ndarray]:
    with open(out / "signals.csv") as handle:
        header = next(csv.reader(handle))
    data = np.loadtxt(out / "signals.csv", delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, k] for k, name in enumerate(header)}


def check_outcome(code: int, out, stdout: str, stderr: str) -> dict | None:
    """The contract of an edge: exit 0 with finite results, or exit 2/3 with one line; the summary or None."""
    assert code in (0, 2, 3), (code, stderr)
    assert "Traceback" not in stderr and stdout == "", (stdout, stderr)
    if code != 0:
        assert stderr.count("\n") == 1 and stderr.startswith("urva run: "), stderr
        assert ("solver error" in stderr) == (code == 3), stderr
        assert not out.exists()
        return None
    assert stderr == ""
    summary = json.loads((out / "summary.json").read_text())
    assert finite_numbers(summary) == []
    for key in ("motor_wheel_acc_peak_m_s2", "contact_force_peak_n", "sleeper_force_peak_n",
                "ground_vel_peak_2m_m_s", "ground_vel_peak_8m_m_s"):
        assert isinstance(summary[key], float), key
    signals = read_signals(out)
    bad = [name for name, column in signals.items() if not np.all(np.isfinite(column))]
    assert bad == []
    return summary


# -- edges that simulate ---------------------------------------------------------

def flights(t: np.ndarray, force: np.ndarray) -> list[tuple[float, float]]:
    """(start, end) of every interval with no contact force."""
    off = np.concatenate([[False], force <= 0, [False]]).astype(int)
    starts, ends = np.flatnonzero(np.diff(off) == 1), np.flatnonzero(np.diff(off) == -1)
    return [(t[a], t[min(b, t.size - 1)]) for a, b in zip(starts, ends)]


@pytest.mark.slow
def test_two_centimetre_step_throws_the_wheel_off_the_rail_and_it_lands_again(tmp_path, capsys):
    """A 2 cm step: the tyre is thrown off the rail and lands later, in what was a coarse step segment; the
    pass-by is then solved with the fine step throughout, so the flight is that of a fine-step solve."""
    overrides = {"conditions.step_height_m": 0.02, "simulation.duration_s": 0.16}
    summary = check_outcome(*run_edge(tmp_path, capsys, overrides))
    assert summary["contact_lost"]["tyre"]
    signals = read_signals(tmp_path / "out")
    t, force = signals["time_s"], signals["contact_force_tyre_n"]
    start, end = max(flights(t, force), key=lambda f: f[1] - f[0])
    assert end - start > 0.02                          # a real flight (tens of ms), not contact chatter
    assert start < summary["contact_phase_times_s"]["tyre"][3]      # thrown off while running over the step
    assert end < t[-1] - 1e-3                          # and down again before the record ends,
    assert force[t > end].max() > summary["static_wheel_loads_n"]["tyre"]   # landing with an impact
    # the same pass-by with the fine step throughout: the same record (the coarse solve was redone)
    fine = simulate_module.simulate(load_scenario(None, {**SHORT_RECORD, **overrides,
                                                         "simulation.coarse_time_step_s": 0}))
    assert "fine_throughout" not in fine.info
    np.testing.assert_allclose(force, fine.wheel("tyre").force_n, rtol=1e-8, atol=1e-3)


def test_contact_loss_in_a_coarse_segment_is_found():
    segments = [(0.0, 0.01, 1e-4), (0.01, 0.02, 2e-5), (0.02, 0.03, 1e-4)]
    times = [0.0, 0.005, 0.01, 0.015, 0.025]
    values = [[[1.0, 1.0], [1e-4, 1e-4], [0.0, 0.0]] for _ in times]
    from urva_exudyn.passby_plan import contact_lost_in_coarse_steps as find
    assert find(segments, 2e-5, times, values) is None
    values[3][1][0] = -1e-5                     # off the rail in the fine segment: fine
    assert find(segments, 2e-5, times, values) is None
    values[4][1][1] = 0.0                       # off the rail in the last coarse segment
    assert find(segments, 2e-5, times, values) == pytest.approx(0.025)


def test_30_m_s_meets_the_step_where_the_geometry_says(tmp_path, capsys):
    summary = check_outcome(*run_edge(tmp_path, capsys, {"conditions.speed_m_s": 30.0,
                                                         "simulation.duration_s": 0.05}))
    # the leading wheel meets the step after settle_distance_m = 0.3 m of travel, at 30 m/s
    assert summary["contact_phase_times_s"]["tyre"][0] == pytest.approx(0.3 / 30.0, abs=1e-9)
    assert summary["simulated_time_s"] == pytest.approx(0.05, abs=2e-5)
    # the impact on the step adds to the static load of the leading wheel
    assert summary["contact_force_peak_by_wheel_n"]["tyre"] > summary["static_wheel_loads_n"]["tyre"]


def test_1e5_n_per_m_tyre_isolates_the_motor_wheel(tmp_path, capsys):
    summary = check_outcome(*run_edge(tmp_path, capsys, {"conditions.tyre_stiffness_n_per_m": 1e5}))
    vehicle = load_scenario().vehicle
    loads = summary["static_wheel_loads_n"]
    assert sum(loads.values()) == pytest.approx(vehicle.weight_n(9.81), rel=1e-6)   # the loads carry the weight
    acc = summary["acc_peak_by_body_m_s2"]
    # the tyre (80 kg) rings on the rail; the motor wheel (1890 kg) on a 1e5 N/m spring barely moves
    assert acc["motor_wheel"] < 0.01 * acc["tyre"]


def test_1_n_per_m_ballast_is_one_line_saying_the_supports_are_too_soft(tmp_path, capsys):
    code, out, stdout, err = run_edge(tmp_path, capsys, {"track.supports.k_ballast_n_per_m": 1.0})
    check_outcome(code, out, stdout, err)
    assert code == 3                                  # the static equilibrium cannot be found
    assert "track.supports.k_ballast_n_per_m" in err and "too soft" in err and "t = 0 s" in err
    # the deflection it quotes is that of a beam on elastic foundation under the two static wheel loads
    scenario = load_scenario(None, {"track.supports.k_ballast_n_per_m": 1.0})
    support, rail = scenario.track.supports[0], scenario.track.rail
    k_f = support.series_stiffness_n_per_m() / scenario.track.nominal_spacing_m
    beta = (k_f / (4 * rail.bending_stiffness_n_m2)) ** 0.25
    g, x_motor, x_driving = 9.81, 0.57, -1.13          # the bogie file: wheels 0.57 m ahead, 1.13 m behind
    sprung = (7580.0 + 1800.0) * g                      # car and bogie, on the bogie centre: the lever rule
    motor = sprung * -x_driving / (x_motor - x_driving) + (1890.0 + 80.0) * g
    driving = sprung * x_motor / (x_motor - x_driving) + 160.0 * g
    a = beta * (x_motor - x_driving)
    sink = beta / (2 * k_f) * (motor + driving * math.exp(-a) * (math.cos(a) + math.sin(a)))
    quoted = float(re.search(r"sink by about ([0-9.e+-]+) m", err).group(1))
    assert quoted == pytest.approx(sink, rel=2e-3)


def test_1e_3_s_time_step_is_refused_with_the_step_the_contact_needs(tmp_path, capsys):
    code, out, stdout, err = run_edge(tmp_path, capsys, {"simulation.time_step_s": 1e-3})
    check_outcome(code, out, stdout, err)
    assert code == 2 and "simulation.time_step_s = 0.001" in err
    # a circular wheel (R = 0.34 m) touches the 1 mm x 5 mm step's corner sqrt(2Rh - h^2) before and after
    reach = math.sqrt(2 * 0.34 * 0.001 - 0.001 ** 2)
    limit = (2 * reach + 0.005) / 10.0 / 20
    assert f"simulation.time_step_s <= {limit:.3g}" in err


def test_step_of_zero_length_is_a_smooth_rail(tmp_path, capsys):
    summary = check_outcome(*run_edge(tmp_path, capsys, {"conditions.step_length_m": 0.0}, "zero_length"))
    assert summary["contact_phase_times_s"] == {"tyre": None, "driving_wheel": None}
    assert not any(summary["contact_lost"].values())
    flat = check_outcome(*run_edge(tmp_path, capsys, {"conditions.step_height_m": 0.0}, "zero_height"))
    assert flat["motor_wheel_acc_peak_m_s2"] == summary["motor_wheel_acc_peak_m_s2"]   # the same rail
    assert (tmp_path / "zero_length" / "signals.csv").read_bytes() == \
        (tmp_path / "zero_height" / "signals.csv").read_bytes()


@pytest.mark.parametrize("position_m", [1000.0, -3.0])
def test_step_off_a_track_used_as_given_names_the_step_position(tmp_path, capsys, position_m):
    code, out, stdout, err = run_edge(tmp_path, capsys, {"conditions.step_position_m": position_m,
                                                         "simulation.track_layout": '"as_given"'})
    check_outcome(code, out, stdout, err)
    assert code == 2 and f"conditions.step_position_m = {position_m!r}" in err and "off the track" in err
    assert "-0.36 to 14.04 m" in err                  # the rail of the 20-sleeper track file


def test_step_far_from_the_origin_on_the_endless_track_runs(tmp_path, capsys):
    summary = check_outcome(*run_edge(tmp_path, capsys, {"conditions.step_position_m": -50.4}))
    assert summary["receivers"]["ground_vel_z_2m"]["x_m"] == -50.4   # the receivers face the step


def test_soil_limit_of_5_hz_on_a_short_record_is_refused(tmp_path, capsys):
    code, out, stdout, err = run_edge(tmp_path, capsys, {"soil_model.frequency_max_hz": 5.0})
    check_outcome(code, out, stdout, err)
    duration = SHORT_RECORD["simulation.duration_s"]
    assert code == 2 and "soil_model.frequency_max_hz = 5.0" in err
    assert f">= {10 / duration:.3g} Hz" in err and "at least 2 s long" in err


@pytest.mark.slow
def test_soil_limit_of_5_hz_on_a_two_second_record_runs(tmp_path, capsys):
    summary = check_outcome(*run_edge(tmp_path, capsys, {"soil_model.frequency_max_hz": 5.0,
                                                         "simulation.duration_s": 2.0}))
    assert summary["soil"]["frequency_max_hz"] == 5.0


def test_record_length_check_follows_ten_periods_of_the_limit():
    dt = 2e-5
    check_record_length(np.arange(100_001) * dt, 5.0)            # 2 s: ten periods of 5 Hz
    with pytest.raises(Exception, match="soil_model.frequency_max_hz"):
        check_record_length(np.arange(99_000) * dt, 5.0)
    with pytest.raises(Exception, match="simulation.duration_s = 2e-05"):
        check_record_length(np.arange(2) * dt, 500.0)            # no frequency limit fits one step


def test_too_short_a_record_names_the_duration(tmp_path, capsys):
    code, out, stdout, err = run_edge(tmp_path, capsys, {"simulation.duration_s": 2e-5})
    check_outcome(code, out, stdout, err)
    assert code == 2 and "simulation.duration_s" in err and "simulation.duration_s >= 0.02" in err


def test_vehicle_at_rest_gives_a_finite_summary(tmp_path, capsys):
    summary = check_outcome(*run_edge(tmp_path, capsys, {"conditions.speed_m_s": 0.0,
                                                         "simulation.duration_s": 0.05}))
    assert summary["contact_phase_times_s"] == {"tyre": None, "driving_wheel": None}
    assert summary["motor_wheel_acc_peak_m_s2"] < 1e-6     # at rest in its static equilibrium


def test_indicators_of_a_silent_channel_have_no_nan(tmp_path):
    t = np.arange(50_001) * 2e-5
    values = indicators(t, np.zeros_like(t))
    for key in ("ppv_m_s", "rms_max_m_s", "kb_f_max", "wm_weighted_acc_rms_max_m_s2", "vdv_m_s1_75"):
        assert values[key] == 0.0, key
    levels = np.array(values["third_octave_level_db_re_1e_9_m_s"] + [values["rms_max_vdb"]])
    assert not np.any(np.isnan(levels)) and np.all(levels == -np.inf)   # no level: -inf dB ...
    write_json(tmp_path / "silent.json", values)
    written = json.loads((tmp_path / "silent.json").read_text())
    assert written["rms_max_vdb"] is None and set(written["third_octave_vdb"]) == {None}   # ... null in JSON


# -- a solver that does not converge ---------------------------------------------

def starved_newton(monkeypatch, failing: str):
    """Make Newton fail (one iteration, an unreachable tolerance) in the fine or the coarse segments that
    start after t = 0; the others solve as usual."""
    original = simulate_module.dynamic_settings
    fine_step_s = load_scenario().simulation.time_step_s

    def settings(end_time_s, time_step_s, **kwargs):
        result = original(end_time_s, time_step_s, **kwargs)
        fine = time_step_s <= fine_step_s * (1 + 1e-9)
        if kwargs.get("start_time_s", 0.0) > 0 and fine == (failing == "fine"):
            result.timeIntegration.newton.maxIterations = 1
            result.timeIntegration.newton.absoluteTolerance = 1e-12
            result.timeIntegration.newton.relativeTolerance = 1e-14
        return result

    monkeypatch.setattr(simulate_module, "dynamic_settings", settings)


@pytest.mark.parametrize("failing, field", [("fine", "simulation.time_step_s = 2e-05 s"),
                                            ("coarse", "simulation.coarse_time_step_s = 0.0001 s")])
def test_no_convergence_says_the_time_reached_and_what_to_change(tmp_path, capsys, monkeypatch, failing, field):
    starved_newton(monkeypatch, failing)
    scenario = load_scenario(None, SHORT_RECORD)
    model = simulate_module.build_passby(scenario)
    segments = simulate_module.time_segments(model)
    first = next(t0 for t0, _, h in segments if t0 > 0 and (h <= 2.00001e-5) == (failing == "fine"))
    with pytest.raises(SolverError) as error:
        simulate_module.simulate(scenario)
    assert error.value.time_reached_s == pytest.approx(first, abs=1e-9)   # the last step that converged
    code, out, stdout, err = run_edge(tmp_path, capsys, {})
    check_outcome(code, out, stdout, err)
    assert code == 3 and "did not converge" in err
    assert f"at t = {first:.6g} s of simulated time" in err and field in err and "set a smaller one" in err
