"""Blind trial: virtual campaigns (four standard runs, short records) with a hidden effect, diagnosed and scored.

A small trial (two source effects, a soil effect and none) runs here; every other effect of the
catalogue is checked by ``benchmarks/bench_blind_trial.py`` (a case takes about a minute on
2 cores, too long for all of them in the test suite).  Every diagnosis ranks the whole catalogue.  The virtual measurements come
from the same model (inverse crime, apart from noise, time origin and the
roughness realisation): these tests check the diagnosis, not the model.
"""
from __future__ import annotations

import argparse
import json

import pytest

from urva_exudyn.diagnosis.blind import TRIAL_OVERRIDES, blind_trial
from urva_exudyn.scenario import load_scenario


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(None, TRIAL_OVERRIDES)


@pytest.fixture(scope="module")
def trial(scenario, tmp_path_factory):
    out = tmp_path_factory.mktemp("blind")
    return out, blind_trial(scenario, out, effects=["wheel_flat", "soil_damping", "none", "rail_roughness"], seed=11)


@pytest.mark.slow
def test_small_blind_trial_identifies_every_case(trial):
    out, result = trial
    assert [c.truth for c in result.cases] == ["wheel_flat", "soil_damping", "none", "rail_roughness"]
    assert result.accuracy == 1.0, result.table()
    for c in result.cases:
        if c.truth != "none":
            assert c.heldout_reduction >= 0.5, result.table()
    scored = json.loads((out / "blind_trial.json").read_text())
    assert scored["confusion"]["wheel_flat"]["wheel_flat"] == 1 and scored["top1_accuracy"] == 1.0
    truth = json.loads((out / "case_00" / "sealed" / "truth.json").read_text())
    assert truth["effect"] == "wheel_flat"
    # the diagnosis of case 0 found the flat where it was put: its depth, and each run's first impact
    found = result.cases[0].parameters
    assert found["depth_m"] == pytest.approx(truth["parameters"]["depth_m"], rel=0.3)
    diagnosis = json.loads((out / "case_00" / "diagnosis" / "diagnosis.json").read_text())
    derived = next(e for e in diagnosis["ranking"] if e["effect"] == "wheel_flat")["derived"]
    first_impacts = {k: v for k, v in derived.items() if k.startswith("first_impact_x_m[")}
    assert first_impacts, derived
    for value in first_impacts.values():      # m from the step
        assert value == pytest.approx(truth["parameters"]["impact_x_m"], abs=0.03), first_impacts


@pytest.mark.slow
def test_diagnosis_json_report_and_figures_follow_the_contract(trial, scenario, tmp_path):
    out, _ = trial
    from urva_exudyn.diagnosis.cli import register
    parser = argparse.ArgumentParser()
    commands = parser.add_subparsers(dest="command", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--quiet", action="store_true")
    register(commands, common)
    args = parser.parse_args(["diagnose", str(out / "case_01" / "measurement"), "--out", str(tmp_path / "d"),
                              "--effects", "soil_damping", "soil_layer", "--quiet", "--no-combine",
                              *[f"--set={k}={v}" for k, v in TRIAL_OVERRIDES.items()]])
    args.func(args)
    d = json.loads((tmp_path / "d" / "diagnosis.json").read_text())
    assert set(d) >= {"where", "ranking", "combination"}
    # --no-combine: the winner alone, no second effect tried
    assert [e["effect"] for e in d["combination"]["effects"]] == ["soil_damping"] and not d["combination"]["tried"]
    assert set(d["where"]) >= {"map_db", "share_of_residual", "top_cells", "path", "sensors", "bands_hz", "windows"}
    for entry in d["ranking"]:
        assert set(entry) >= {"effect", "parameters", "gap_before", "gap_after", "heldout_gap_after"}
    assert d["ranking"][0]["effect"] == "soil_damping"
    assert "parameters_std" in d["ranking"][0]
    report = (tmp_path / "d" / "report.md").read_text()
    assert "soil_damping" in report and "held-out gap from" in report
    for name in ("gap_map_before.png", "gap_map_after.png"):
        assert (tmp_path / "d" / name).stat().st_size > 1000
    assert len(list((tmp_path / "d").glob("overlay_*.png"))) == 4
    from urva_exudyn.errors import InputError
    bad = parser.parse_args(["diagnose", str(out / "case_01" / "measurement"), "--out", str(tmp_path / "e"),
                             "--effects", "moon_phase"])
    with pytest.raises(InputError, match="unknown effect"):
        bad.func(bad)
    assert not (tmp_path / "e").exists()
