"""The model simulates the whole span of every measured run, found from a coarse first alignment."""
from __future__ import annotations


import numpy as np
import pytest

from urva_exudyn.diagnosis import evaluator as E
from urva_exudyn.diagnosis.blind import TRIAL_OVERRIDES, virtual_campaign
from urva_exudyn.diagnosis.gap import gap_map, scalar_gap
from urva_exudyn.diagnosis.model import NONE
from urva_exudyn.measurement import Measurement, read_measurement
from urva_exudyn.scenario import load_scenario


@pytest.fixture(scope="module")
def long_campaign(tmp_path_factory):
    """Two runs 0.3 s long (settle 0.5 m), diagnosed with a base scenario whose own pass-by is 0.12 s."""
    base = load_scenario(None, TRIAL_OVERRIDES)
    long = load_scenario(None, {**TRIAL_OVERRIDES, "simulation.settle_distance_m": 0.5,
                                "simulation.duration_s": 0.3})
    folder = tmp_path_factory.mktemp("long")
    virtual_campaign(long, "none", {}, folder, rng=np.random.default_rng(5))
    m = read_measurement(folder, base_conditions=base.conditions)
    runs = tuple(r for r in m.runs if "kt145" in r.name)
    return base, Measurement(m.source, runs)


@pytest.mark.slow
def test_the_span_grows_to_cover_the_record_and_the_base_model_then_matches_it(long_campaign):
    base, m = long_campaign
    ev = E.Evaluator(m, base, workers=1)
    for i, run in enumerate(ev.runs):
        span = ev.spans[i]
        assert span.covers and span.iterations >= 2 and not span.limited
        assert span.measured_end_s - span.measured_start_s == pytest.approx(run.duration_s, abs=1e-6)
        a, _ = ev.aligned(NONE, {}, i)
        assert a.time_s.size == run.time_s.size          # the whole measured record is compared
    gaps = ev.gaps(NONE, {}, range(len(ev.runs)))
    assert scalar_gap(gaps) < 0.3                         # the same model: only noise is left
    assert gap_map(gaps).silent_share < 0.02


@pytest.mark.slow
def test_beyond_the_span_limit_the_rest_is_unsimulated_and_its_energy_counted(long_campaign, monkeypatch):
    base, m = long_campaign
    monkeypatch.setattr(E, "MAX_SPAN_S", 0.2)
    ev = E.Evaluator(m, base, workers=1)
    gaps = ev.gaps(NONE, {}, range(len(ev.runs)))
    for i, g in enumerate(gaps):
        assert ev.spans[i].limited and not ev.spans[i].covers
        assert ev.spans[i].end_s - ev.spans[i].start_s == pytest.approx(0.2, abs=1e-3)
        assert "unsimulated_after" in g.window_names
        assert g.windows[0].start_s == pytest.approx(ev.aligned(NONE, {}, i)[0].time_s[0])
    assert gap_map(gaps).silent_share > 0.0
    assert scalar_gap(gaps) > 0.3


@pytest.mark.slow
def test_a_soil_effect_s_points_made_in_the_workers_are_the_records_made_here(long_campaign):
    from urva_exudyn.diagnosis.effects import effect
    base, m = long_campaign
    damping = effect("soil_damping")
    points = [{"quality_factor": q, "q_exponent": n} for q, n in ((8.0, 0.0), (15.0, 0.3), (30.0, -0.2))]
    here = E.Evaluator(m, base, workers=1)
    there = E.Evaluator(m, base, workers=2)
    runs = range(len(m.runs))
    try:
        there.prefetch_points(damping, points, runs)
        for values in points:
            key = damping.record_key(values)
            for i in runs:
                assert there.models[i].has_record(key)               # made in a worker, one task per point
                made, local = damping.apply(there.models[i], values), damping.apply(here.models[i], values)
                for name in local.signals:
                    np.testing.assert_allclose(made.signals[name], local.signals[name], rtol=0,
                                               atol=1e-12 * np.abs(local.signals[name]).max())
    finally:
        there.close()
