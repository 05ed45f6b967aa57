"""`urva run` end to end on a shortened scenario: the files of the contract and the physics relations."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from urva_exudyn.cli import main
from urva_exudyn.builtin import builtin_dir

from conftest import SHORT_RECORD, set_arguments

SHORT = set_arguments(SHORT_RECORD)


def run_cli(tmp_path, name, *extra):
    out = tmp_path / name
    code = main(["run", "--out", str(out), "--quiet", *SHORT, *extra])
    return code, out


@pytest.fixture(scope="module")
def nominal_and_resilient(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    nominal = run_cli(tmp, "nominal")
    resilient = run_cli(tmp, "resilient", "--set", "conditions.tyre_stiffness_n_per_m=1.3e7")
    return nominal, resilient


def test_run_writes_the_contract(nominal_and_resilient):
    (code, out), _ = nominal_and_resilient
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    for key, kind in SUMMARY_KEYS.items():
        assert isinstance(summary[key], kind), key
    assert summary["motor_wheel_body"] == "motor_wheel"
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "signals.csv", "passby.sol", "motor_acceleration.png", "ground_velocity.png",
            "contact_force.png", "sleeper_forces.png", "third_octave.png"} <= names
    summary = json.loads((out / "summary.json").read_text())
    for key in ("motor_wheel_acc_peak_m_s2", "contact_force_peak_n", "sleeper_force_peak_n",
                "ground_vel_peak_2m_m_s", "ground_vel_peak_8m_m_s", "simulated_time_s", "wall_time_s"):
        assert isinstance(summary[key], float) and summary[key] > 0, key
    assert set(summary["stage_times_s"]) == {"passby", "soil", "metrics", "plots"}
    indicators = summary["indicators"]["ground_vel_z_2m"]
    for key in ("ppv_m_s", "rms_max_m_s", "kb_f_max", "third_octave_vdb", "vdv_m_s1_75",
                "wm_weighted_acc_rms_max_m_s2"):
        assert key in indicators
    assert indicators["ppv_m_s"] == pytest.approx(summary["ground_vel_peak_2m_m_s"])
    with open(out / "signals.csv") as handle:
        header = next(csv.reader(handle))
    assert header[0] == "time_s"
    assert {"motor_wheel_acc_m_s2", "ground_vel_z_2m_m_s", "ground_vel_z_8m_m_s", "contact_force_tyre_n"} <= set(header)
    data = np.loadtxt(out / "signals.csv", delimiter=",", skiprows=1)
    motor = data[:, header.index("motor_wheel_acc_m_s2")]
    assert np.max(np.abs(motor)) == pytest.approx(summary["motor_wheel_acc_peak_m_s2"], rel=1e-6)
    assert summary["simulated_time_s"] == pytest.approx(0.09, abs=2e-5)


#: every documented key of summary.json (README, "Output files and keys"), with its JSON type
SUMMARY_KEYS = {
    "motor_wheel_acc_peak_m_s2": float, "motor_wheel_body": str, "acc_peak_by_body_m_s2": dict,
    "contact_force_peak_n": float, "contact_force_peak_by_wheel_n": dict, "contact_lost": dict,
    "sleeper_force_peak_n": float, "ground_vel_peak_2m_m_s": float, "ground_vel_peak_8m_m_s": float,
    "indicators": dict, "indicator_window_s": float, "receivers": dict, "conditions": dict,
    "static_wheel_loads_n": dict, "hertz": str, "contact_phase_times_s": dict, "sleepers": int,
    "time_step_s": float, "simulated_time_s": float, "soil": dict, "passby_cpu_s_per_simulated_s": float,
    "stage_times_s": dict, "wall_time_s": float,
}


def test_a_whole_tram_through_urva_run_writes_every_documented_key(tmp_path):
    """The whole-tram example (two cars on three bogies): the motor is the leading bogie's motor wheel."""
    code, out = run_cli(tmp_path, "tram", "--set", 'vehicle="t2000_tram.toml"', "--no-plots",
                        "--no-solution-file")
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    for key, kind in SUMMARY_KEYS.items():
        assert isinstance(summary[key], kind), key
    from urva_exudyn.scenario import load_scenario
    vehicle = load_scenario(None, {"vehicle": "t2000_tram.toml"}).vehicle
    lead = vehicle.leading_contact.name
    assert summary["motor_wheel_body"] == vehicle.motor_body.name != lead
    assert vehicle.connector("resilient_tyre_1").bodies == (summary["motor_wheel_body"], lead)
    assert set(summary["acc_peak_by_body_m_s2"]) == {b.name for b in vehicle.bodies}
    assert summary["motor_wheel_acc_peak_m_s2"] == summary["acc_peak_by_body_m_s2"][summary["motor_wheel_body"]]
    assert len(summary["contact_force_peak_by_wheel_n"]) == 6
    header = (out / "signals.csv").read_text().splitlines()[0].split(",")
    motor = np.loadtxt(out / "signals.csv", delimiter=",", skiprows=1)[:, header.index(
        f"{summary['motor_wheel_body']}_acc_m_s2")]
    assert np.max(np.abs(motor)) == pytest.approx(summary["motor_wheel_acc_peak_m_s2"], rel=1e-6)


def test_ground_vibration_falls_with_distance_and_with_resilient_wheels(nominal_and_resilient):
    (_, nominal), (code, resilient) = nominal_and_resilient
    assert code == 0
    n = json.loads((nominal / "summary.json").read_text())
    r = json.loads((resilient / "summary.json").read_text())
    assert n["ground_vel_peak_8m_m_s"] < n["ground_vel_peak_2m_m_s"]
    assert r["ground_vel_peak_8m_m_s"] < r["ground_vel_peak_2m_m_s"]
    assert r["motor_wheel_acc_peak_m_s2"] < n["motor_wheel_acc_peak_m_s2"]
    assert r["ground_vel_peak_2m_m_s"] < n["ground_vel_peak_2m_m_s"]


@pytest.mark.parametrize("override,words", [
    ("conditions.sped_m_s=3", ["--set", "conditions.sped_m_s", "unknown scenario key", "speed_m_s"]),
    ("conditions.speed_m_s=fast", ["--set", "conditions.speed_m_s", "must be a number"]),
    ("track.supports.k_pad_n_per_m=-1", ["--set", "track.supports.k_pad_n_per_m", "must be > 0"]),
])
def test_bad_overrides_exit_2_and_write_nothing(tmp_path, capsys, override, words):
    code, out = run_cli(tmp_path, "bad", "--set", override)
    assert code == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    for word in words:
        assert word in err


def test_receiver_on_the_track_is_refused(tmp_path, capsys):
    models = builtin_dir()
    text = (models / "haeren_t2000.toml").read_text()
    for part in ("haeren_track.toml", "t2000_bogie.toml", "haeren_soil.toml"):
        text = text.replace(f'"{part}"', f'"{models / part}"')
    scenario = tmp_path / "scenario.toml"
    scenario.write_text(text + "\n[[receiver]]\nname = \"on_track\"\ny_m = 0.5\n")
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "receiver[0].y_m" in err and "lies on the track" in err and "line" in err
    assert not out.exists()


def test_sweep_of_real_runs_resumes_without_recomputing(tmp_path):
    """Two short real cases (urva_exudyn.job:run_case) on the local pool; a second start computes nothing."""

    from urva_exudyn import sweep
    models = builtin_dir()
    path = tmp_path / "study.toml"
    path.write_text(f'scenario = "{models / "haeren_t2000.toml"}"\n[sweep]\nname = "speeds"\n'
                    f'output = "{tmp_path / "out"}"\n[grid]\n"conditions.speed_m_s" = [8.0, 10.0]\n'
                    + "".join(f'"{k}" = [{v}]\n' for k, v in SHORT_RECORD.items()))
    first = sweep(path, workers=2, quiet=True)
    assert (first.computed, first.skipped, first.failed) == (2, 0, 0)
    with open(first.csv_path) as handle:
        rows = list(csv.DictReader(handle))
    peaks = [float(r["motor_wheel_acc_peak_m_s2"]) for r in rows]
    assert peaks[0] < peaks[1]                       # faster over the step, larger motor acceleration
    again = sweep(path, workers=2, quiet=True)
    assert (again.computed, again.skipped) == (0, 2)
