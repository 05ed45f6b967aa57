"""The whole measured record: windows per wheel group, unsimulated windows, silent energy, padding,
the sensor-balanced decision with its veto, and combining two effects."""
from __future__ import annotations

import numpy as np
import pytest

from urva_exudyn.diagnosis.evaluator import padded_record
from urva_exudyn.diagnosis.fit import EffectFit, decide, vetoed
from urva_exudyn.diagnosis.gap import (balanced_gap, band_energies, cells, phase_windows, silent_share,
                                      wheel_groups, window_order)
from urva_exudyn.diagnosis.model import SimRecord
from urva_exudyn.metrics import third_octave_bands

RATE = 2000.0


def _phases(t):
    return np.array([t, t + 0.0026, t + 0.0031, t + 0.0057])


def test_windows_follow_every_wheel_group_of_a_whole_tram():
    t = np.arange(int(4.5 * RATE)) / RATE
    # a tram: three bogies of two wheels each (1.8 m apart), bogies 8 m apart, at 5 m/s
    wheels = [_phases(0.2 + b * 1.6 + w * 0.36) for b in range(3) for w in range(2)]
    names = [w.name for w in phase_windows(t, wheels)]
    assert names[0] == "before" and names[-1] == "decay"
    contacts = [n for n in names if n.startswith("contact")]
    assert contacts == ["contact_leading", "contact_2", "contact_3", "contact_4", "contact_5", "contact_trailing"]
    assert [n for n in names if n.startswith("between")] == [f"between_{k}" for k in range(1, 6)]
    # two wheels of an axle (the same encounter) are one group
    assert len(wheel_groups([_phases(0.2), _phases(0.2005)])) == 1


def test_outside_the_simulated_span_the_windows_are_unsimulated_and_cover_the_record():
    t = np.arange(int(2.0 * RATE)) / RATE
    w = phase_windows(t, [_phases(0.3)], simulated_s=(0.1, 1.0))
    assert [x.name for x in w] == ["unsimulated_before", "before", "contact_leading", "decay", "unsimulated_after"]
    assert w[0].start_s == 0.0 and w[-1].end_s == pytest.approx(2.0)
    assert all(a.end_s == pytest.approx(b.start_s) for a, b in zip(w[:-1], w[1:]))     # no hole, no overlap


def _gap(meas, sim, t, windows):
    bands = third_octave_bands(16, 500)
    e = lambda x: band_energies(x, RATE, t, windows, bands)
    return cells("r", ["a", "b"], windows, bands, e(meas), e(sim), e(meas - sim))


def test_energy_where_the_model_is_silent_is_reported_as_a_share_of_the_measured_energy():
    rng = np.random.default_rng(0)
    t = np.arange(int(2.0 * RATE)) / RATE
    event = rng.normal(size=(2, t.size)) * ((t > 0.3) & (t < 0.5))
    second = rng.normal(size=(2, t.size)) * ((t > 1.3) & (t < 1.5))      # a second bogie the model lacks
    windows = phase_windows(t, [_phases(0.3)], simulated_s=(0.0, 1.0))
    g = _gap(event + second, event, t, windows)
    assert silent_share([g]) == pytest.approx(0.5, abs=0.05)
    assert silent_share([_gap(event, event, t, windows)]) == 0.0
    assert window_order([g])[-1] == "unsimulated_after"


def test_sensor_balanced_gap_weighs_every_sensor_the_same():
    rng = np.random.default_rng(1)
    t = np.arange(800) / RATE
    sim = rng.normal(size=(2, t.size)) * np.array([[1.0], [1e-3]])
    meas = sim * np.array([[2.0], [1.0]])                  # 6 dB in sensor a, none in b
    windows = phase_windows(t, [_phases(0.05)])
    g = _gap(meas, sim, t, windows)
    assert balanced_gap([g]) == pytest.approx(20 * np.log10(2.0) / np.sqrt(2.0), abs=0.05)


def _fit(name, stage, before, after, by_before, by_after):
    return EffectFit(name, stage, {}, {}, before, after, before, after, 1, heldout_balanced_before=before,
                     heldout_balanced_after=after, heldout_by_sensor_before=by_before,
                     heldout_by_sensor_after=by_after)


def test_a_source_effect_that_makes_a_matching_sensor_worse_cannot_win():
    base = {"motor": 0.7, "g2m": 3.0, "g8m": 6.0}
    flat = _fit("wheel_flat", "source", 4.0, 2.4, base, {"motor": 2.0, "g2m": 2.5, "g8m": 2.0})
    damping = _fit("soil_damping", "soil", 4.0, 2.8, base, {"motor": 0.7, "g2m": 2.8, "g8m": 2.9})
    assert "motor" in vetoed(flat) and vetoed(damping) == ""
    flat = EffectFit(**{**flat.__dict__, "vetoed": True})
    none = _fit("none", "none", 4.0, 4.0, base, base)
    ranked, winner, _ = decide([none, flat, damping], 4.0, noise_db=0.2)
    assert winner == "soil_damping" and ranked[0].effect == "soil_damping"
    # a soil effect is not vetoed for its vehicle sensor, and a source effect that spares it is not either
    spared = _fit("wheel_flat", "source", 4.0, 2.4, base, {"motor": 0.8, "g2m": 2.5, "g8m": 2.0})
    assert vetoed(spared) == ""


def test_padded_record_is_zero_outside_the_simulated_samples():
    t = 0.1 + np.arange(100) / RATE
    rec = SimRecord(t, {"a": np.ones(100)}, {"a": "velocity"}, ())
    p = padded_record(rec, 0.0, 0.2)
    assert p.time_s[0] <= 0.0 + 1e-12 and p.time_s[-1] >= 0.2 - 1e-12
    np.testing.assert_allclose(np.diff(p.time_s), 1 / RATE)
    inside = (p.time_s > 0.1 - 1e-9) & (p.time_s < t[-1] + 1e-9)
    assert np.all(p.signals["a"][inside] == 1.0) and np.all(p.signals["a"][~inside] == 0.0)
    assert padded_record(rec, 0.1, t[-1]) is rec


def test_an_unreachable_dask_scheduler_is_an_input_error_naming_it(monkeypatch):
    from pathlib import Path

    from urva_exudyn.diagnosis.evaluator import Evaluator
    from urva_exudyn.errors import InputError
    from urva_exudyn.measurement import Measurement
    from urva_exudyn.sweeps import executors
    monkeypatch.setattr(executors, "CONNECT_TIMEOUT_S", 1.0)     # the default 10 s, waited in vain
    with pytest.raises(InputError, match="--scheduler"):
        Evaluator(Measurement(Path("."), ()), None, scheduler="tcp://127.0.0.1:9")
