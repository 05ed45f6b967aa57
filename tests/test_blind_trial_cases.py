"""Three more blind-trial cases: a tram's second bogie, a void of two sleepers, and a campaign whose only
difference from the diagnosis's model is model-form error.

Each case is made by the trial's generator (:func:`~urva_exudyn.diagnosis.blind.generate_case`: the
four standard runs, noise, a random time origin and cut, the truth sealed) and diagnosed, without the
truth, without the forward selection, as in the small trial (``tests/test_blind_trial.py``), with a
catalogue of effects at more than one stage of the path, smaller than the small trial's for time:

* The second bogie: the campaign's vehicle has a further bogie 9 m behind, at 0.9 times the modelled
  bogie's force; the records cover it (1.5-2.2 s: the generator extends them by the hidden
  effect's trailing time), and the diagnosis simulates their whole span.  Catalogue
  ``other_wheels`` (source), ``track_stiffness`` (track), ``soil_damping`` (soil): about 60 s on 2
  cores with the soil transfer and the wheel path kept between pass-bys.  ``soil_layer`` is left
  out: its layered Green's function costs minutes on records this long (a table per frequency).
* The void: two adjacent sleepers at a tenth of the ballast stiffness, from the sleeper at the step;
  its rival is a global ballast softening (``track_stiffness``).  Catalogue ``CATALOGUE``, the
  effects of the track and the soil stages.
* Model-form error (:func:`~urva_exudyn.diagnosis.blind.model_form_scenario`): the campaign comes from
  the exact Lamb soil, with pad and ballast stiffness and the soil's wave speeds 2-5 % off; no effect.
  Effects at every stage shrink part of that gap (``soil_layer`` and ``soil_damping`` in the soil,
  ``track_stiffness`` in the track): the stage rule (:func:`~urva_exudyn.diagnosis.fit.stage_ambiguity`)
  keeps the diagnosis at ``none``.

The small trial's source effects (``wheel_flat``, ``rail_roughness``) are left out of the last two
for time (the flat's location alone costs 18 pass-bys a run).  With the small trial's whole
catalogue of six, the void and the model-form case were diagnosed the same way (void: held-out gap
7.82 -> 0.06 dB, the flat and the roughness 6.94 and 8.14; model-form: ``none``, the flat and the
roughness left 1.69 and 1.66 dB of 1.71, sensor-balanced), at about 150 CPU s a case.  The cases run
in their own module so that the test workers can run them beside the small trial.
"""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from urva_exudyn.diagnosis.blind import TRIAL_OVERRIDES, generate_case
from urva_exudyn.diagnosis.report import diagnose
from urva_exudyn.scenario import load_scenario

CATALOGUE = ["voided_sleeper", "track_stiffness", "soil_damping", "soil_layer"]


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(None, TRIAL_OVERRIDES)


def _diagnosed(scenario, folder, catalogue=CATALOGUE):
    d = diagnose(folder / "measurement", scenario, out=folder / "diagnosis", plots=False, effects=catalogue,
                 combine=False)
    truth = json.loads((folder / "sealed" / "truth.json").read_text())      # unsealed only now
    return d, truth


@pytest.mark.slow
def test_a_trams_second_bogie_9_m_behind_is_named_from_the_whole_record(scenario, tmp_path):
    whole_vehicle = dataclasses.replace(scenario.simulation, duration_s=None, decay_time_s=0.1)
    campaign = dataclasses.replace(scenario, simulation=whole_vehicle)
    generate_case(campaign, tmp_path, rng=np.random.default_rng(1), effect_name="other_wheels",
                  values={"spacing_m": 9.0, "load_ratio": 0.9, "count": 1.0})
    d, truth = _diagnosed(scenario, tmp_path, ["other_wheels", "track_stiffness", "soil_damping"])
    best = d.ranking.fits[0]
    assert (d.winner, truth["effect"]) == ("other_wheels", "other_wheels"), d.ranking.fits
    assert min(s.end_s - s.start_s for s in d.evaluator.spans) > 1.4  # whole records: the bogie is in them
    assert best.parameters["count"] == 1
    for name in ("spacing_m", "load_ratio"):                         # within 2 reported standard deviations
        assert abs(best.parameters[name] - truth["parameters"][name]) <= 2 * best.uncertainty[name], name
    assert best.heldout_gap_after < 0.2 * best.heldout_gap_before
    for rival in (f for f in d.ranking.fits if f.effect in ("track_stiffness", "soil_damping")):
        assert rival.decision_after - best.decision_after >= d.ranking.threshold_db


@pytest.mark.slow
def test_a_void_of_two_sleepers_is_named_with_its_place_and_length(scenario, tmp_path):
    generate_case(scenario, tmp_path, rng=np.random.default_rng(1), effect_name="voided_sleeper",
                  values={"sleeper_offset": 0.0, "count": 2.0, "stiffness_ratio": 0.1, "ballast_gap_m": 0.0})
    d, truth = _diagnosed(scenario, tmp_path)
    best = d.ranking.fits[0]
    assert (d.winner, truth["effect"]) == ("voided_sleeper", "voided_sleeper"), d.ranking.fits
    assert (best.parameters["sleeper_offset"], best.parameters["count"]) == (0, 2), best.parameters
    assert best.heldout_gap_after < 0.5 * best.heldout_gap_before
    rival = next(f for f in d.ranking.fits if f.effect == "track_stiffness")
    assert rival.decision_after - best.decision_after >= d.ranking.threshold_db


@pytest.mark.slow
def test_a_campaign_with_only_model_form_error_is_not_pinned_on_an_effect(scenario, tmp_path):
    truth = generate_case(scenario, tmp_path, rng=np.random.default_rng(1), effect_name="none",
                          mode="model_form_error")
    assert truth["model_form_error"]["green"] == "exact"
    d, _ = _diagnosed(scenario, tmp_path)
    assert d.winner == "none", d.ranking.fits
    # the gap is there, and effects shrink part of it: it is the stage rule that holds
    best = min((f for f in d.ranking.fits if f.effect != "none"), key=lambda f: f.decision_after)
    assert best.decision_before - best.decision_after >= d.ranking.threshold_db
    assert "not pinned on one stage" in (tmp_path / "diagnosis" / "report.md").read_text()
