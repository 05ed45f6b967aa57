"""Two effects at once: forward selection reports the pair in ``combination``."""
from __future__ import annotations

import json

import numpy as np
import pytest

from urva_exudyn.diagnosis.blind import DRAW, TRIAL_OVERRIDES, virtual_campaign
from urva_exudyn.diagnosis.effects import EFFECTS, virtual_effect
from urva_exudyn.diagnosis.model import OnTop
from urva_exudyn.diagnosis.report import diagnose
from urva_exudyn.scenario import load_scenario


@pytest.mark.slow
def test_a_wheel_flat_and_a_soil_damping_change_are_reported_as_that_pair(tmp_path):
    """The trial's own draw of a flat (a phase per run) under a soil damping change.  Fitted alone, the soil
    damping takes up part of the flat's impacts (Q0 8.6 and a frequency exponent of -0.25 against 5 and
    0), and the flat on top of it then shrank the gap by 0.44 dB, short of the second threshold (0.67
    dB): the pair is found only with the backfitting step (the soil damping refitted on top of the
    flat)."""
    scenario = load_scenario(None, TRIAL_OVERRIDES)
    rng = np.random.default_rng(21)
    flat = DRAW["wheel_flat"](rng)
    q = {"quality_factor": 5.0}
    flat_effect, flat_values = virtual_effect("wheel_flat", flat)   # the truth's first impacts -> the flat's phases
    both = OnTop.of(flat_effect, flat_values, EFFECTS["soil_damping"])
    virtual_campaign(scenario, "soil_damping", q, tmp_path / "m", rng=rng, effect=both)
    d = diagnose(tmp_path / "m", scenario, out=tmp_path / "d", plots=False,
                 effects=["wheel_flat", "soil_damping"])
    out = json.loads((tmp_path / "d" / "diagnosis.json").read_text())
    names = [e["effect"] for e in out["combination"]["effects"]]
    assert sorted(names) == ["soil_damping", "wheel_flat"], out["combination"]
    steps = out["combination"]["steps"]
    assert [len(s["effects"]) for s in steps] == [0, 1, 2]
    gaps = [s["heldout_balanced_gap"] for s in steps]
    assert gaps[0] - gaps[1] >= d.ranking.threshold_db
    assert gaps[1] - gaps[2] >= out["combination"]["second_threshold_db"] >= 0.5
    found = {e["effect"]: e for e in out["combination"]["effects"]}
    truth = {"soil_damping": {"quality_factor": 5.0, "q_exponent": 0.0}, "wheel_flat": {"depth_m": flat["depth_m"]}}
    for name, values in truth.items():                     # within 2 reported standard deviations
        for parameter, value in values.items():
            fitted, std = found[name]["parameters"][parameter], found[name]["parameters_std"][parameter]
            assert abs(fitted - value) <= 2 * std, (name, parameter, fitted, std, value)
    assert "backfitting" in found[names[0]]["note"]
    assert [f["effect"] for f in out["ranking"]][0] == names[0]          # ranking kept as it was
