"""A ground-vibration survey: ground sensors only, no vehicle sensor."""
from __future__ import annotations

import json

import numpy as np
import pytest

from urva_exudyn.diagnosis.blind import TRIAL_OVERRIDES, generate_case
from urva_exudyn.diagnosis.fit import ROUGHNESS_WITHOUT_VEHICLE_SENSOR
from urva_exudyn.diagnosis.report import NO_VEHICLE_SENSOR, diagnose
from urva_exudyn.scenario import load_scenario


@pytest.mark.slow
def test_with_ground_sensors_only_the_diagnosis_names_a_soil_effect_and_says_what_it_cannot_tell(tmp_path):
    scenario = load_scenario(None, TRIAL_OVERRIDES)
    truth = generate_case(scenario, tmp_path / "case", rng=np.random.default_rng(2), effect_name="soil_damping",
                          ground_only=True)
    d = diagnose(tmp_path / "case" / "measurement", scenario, out=tmp_path / "d", plots=False,
                 effects=["soil_damping", "rail_roughness"], max_evaluations=4, combine=False)
    assert not d.evaluator.has_vehicle_sensor
    assert d.winner == "soil_damping"
    q = d.ranking.fits[0].parameters["quality_factor"]
    assert q == pytest.approx(truth["parameters"]["quality_factor"], rel=0.25)
    out = json.loads((tmp_path / "d" / "diagnosis.json").read_text())
    assert out["runs"]["vehicle_sensor"] is False
    assert out["where"]["path"]["source_db"] is None          # no vehicle sensor: the source leg is unknown
    rough = next(f for f in out["ranking"] if f["effect"] == "rail_roughness")
    assert ROUGHNESS_WITHOUT_VEHICLE_SENSOR in rough["note"] and "band levels" in rough["note"]
    report = (tmp_path / "d" / "report.md").read_text()
    assert NO_VEHICLE_SENSOR in report
