"""Blind trial: virtual campaigns (four standard runs, short records) with a hidden effect, diagnosed and scored.

A small trial runs here, a source effect (wheel_flat) and a soil effect (soil_damping), each
diagnosis ranking a catalogue of six (those two, rail_roughness, and a rival of each:
track_stiffness, voided_sleeper, soil_layer) without the forward selection, which
``tests/test_diagnosis_*.py`` test on their own: ranking the whole catalogue with the selection
takes about two minutes a case on 2 cores, and the whole suite must stay under 10 minutes.
``none``, ``rail_roughness`` and every other effect are checked by
``benchmarks/bench_blind_trial.py``.  The virtual measurements come from the same model (inverse
crime, apart from noise, time origin and the roughness realisation): these tests check the
diagnosis, not the model.

The flat case is the hard one: on these short records (0.12 s, 0.67-1.0 m of travel, shorter
than 2 pi R = 2.14 m) each run holds one impact.  The trial now draws each run's phase on its own
(within 0.2 m of the step), as a real flat strikes.  When it drew one phase per case, this seed's
flat first struck 0.3 mm before the step in every run, so that a dip in the rail at the step, which
the roughness estimate from the fitted runs becomes, predicted the held-out runs too (held-out gap
0.61 dB from 2.62 dB); the exact flat model told them apart only at each run's own flat centre:
located at the folded residual peak, the centres were 1.4-4 cm off (the residual of a flat striking
at the step peaks where flat and step meet), and the flat left 0.81 dB; located with the model (a
probe flat scanned around the peak), they were within 2.5 mm and the flat left 0.09 dB (depth
0.230 mm against 0.239 mm).  With a phase per run the flat is named as well.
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
    catalogue = ["wheel_flat", "rail_roughness", "soil_damping", "track_stiffness", "voided_sleeper", "soil_layer"]
    return out, blind_trial(scenario, out, effects=["wheel_flat", "soil_damping"], seed=11,
                            diagnose_options={"effects": catalogue, "combine": False})


@pytest.mark.slow
def test_small_blind_trial_names_the_soil_effect_and_scores_the_trial(trial):
    out, result = trial
    assert [c.truth for c in result.cases] == ["wheel_flat", "soil_damping"]
    soil = result.cases[1]
    assert soil.diagnosed == "soil_damping" and soil.heldout_reduction >= 0.5, result.table()
    scored = json.loads((out / "blind_trial.json").read_text())
    assert scored["confusion"]["soil_damping"]["soil_damping"] == 1
    assert scored["top1_accuracy"] == pytest.approx(result.accuracy)
    truth = json.loads((out / "case_00" / "sealed" / "truth.json").read_text())
    assert truth["effect"] == "wheel_flat"


@pytest.mark.slow
def test_small_blind_trial_names_the_wheel_flat(trial):
    out, result = trial
    flat = result.cases[0]
    assert flat.diagnosed == "wheel_flat", result.table()
    assert flat.heldout_reduction >= 0.5, result.table()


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
                              "--effects", "soil_damping", "--quiet", "--no-combine",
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
    # each fitted effect's wall time, within the diagnosis's; none is not fitted
    fitted = {e["effect"]: e for e in d["ranking"]}
    assert 0 < fitted["soil_damping"]["wall_s"] < d["timing"]["wall_s"] and "wall_s" not in fitted["none"]
    report = (tmp_path / "d" / "report.md").read_text()
    assert "soil_damping" in report and "held-out gap from" in report
    assert " It cannot be told apart from soil_layer" in report     # the summary's sentence on what it is confused with
    assert f"each effect's fit: soil_damping {fitted['soil_damping']['wall_s']:.0f} s." in report
    for name in ("gap_map_before.png", "gap_map_after.png"):
        assert (tmp_path / "d" / name).stat().st_size > 1000
    assert len(list((tmp_path / "d").glob("overlay_*.png"))) == 4
    from urva_exudyn.errors import InputError
    bad = parser.parse_args(["diagnose", str(out / "case_01" / "measurement"), "--out", str(tmp_path / "e"),
                             "--effects", "moon_phase"])
    with pytest.raises(InputError, match="unknown effect"):
        bad.func(bad)
    assert not (tmp_path / "e").exists()
