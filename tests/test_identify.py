"""Track identification: a round trip from known parameters, and the measured-CSV checks."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from urva_exudyn.errors import InputError
from urva_exudyn.files import write_csv
from urva_exudyn.identify import identify_track, read_receptance_csv
from urva_exudyn.track_receptance import default_frequencies_hz, receptance
from urva_exudyn.track import load_track
from urva_exudyn.builtin import builtin_dir

MODELS = builtin_dir()


@pytest.fixture(scope="module")
def truth():
    return load_track(MODELS / "haeren_track.toml").with_sleeper_count(40)


def noisy_measurement(track, rng, *, with_phase=True):
    frequency = default_frequencies_hz(10, 1500, 150)
    clean = receptance(track, frequency)
    noisy = clean.value_m_per_n * (1 + 0.03 * rng.standard_normal(len(frequency)))
    columns = {"frequency_hz": frequency, "magnitude_m_per_n": np.abs(noisy)}
    if with_phase:
        columns["phase_rad"] = np.angle(noisy)
    return columns


@pytest.mark.parametrize("with_phase", [True, False])
def test_round_trip_recovers_parameters_from_noisy_receptance(truth, tmp_path, with_phase):
    """3 % multiplicative noise, 10-1500 Hz only, start a factor 2 off: kp, kb within 5 %, dp, db within 15 %."""
    path = tmp_path / "measured.csv"
    write_csv(path, noisy_measurement(truth, np.random.default_rng(7), with_phase=with_phase))
    measured = read_receptance_csv(path)
    start = truth.scaled(k_pad_n_per_m=2.0, c_pad_n_s_per_m=0.5, k_ballast_n_per_m=0.5, c_ballast_n_s_per_m=2.0)
    result = identify_track(measured, start)
    s = truth.supports[0]
    assert result.values["k_pad_n_per_m"] == pytest.approx(s.k_pad_n_per_m, rel=0.05)
    assert result.values["k_ballast_n_per_m"] == pytest.approx(s.k_ballast_n_per_m, rel=0.05)
    assert result.values["c_pad_n_s_per_m"] == pytest.approx(s.c_pad_n_s_per_m, rel=0.15)
    assert result.values["c_ballast_n_s_per_m"] == pytest.approx(s.c_ballast_n_s_per_m, rel=0.15)
    # the residual is the noise: ln(1 + 0.03 e) has an RMS of about 0.03
    assert 0.015 < result.residual < 0.05
    # the uncertainty estimate is of the size of the actual error (not zero, not huge)
    for key in ("k_pad_n_per_m", "k_ballast_n_per_m"):
        error = abs(result.values[key] - getattr(s, key))
        assert 0 < result.std[key] < 0.05 * getattr(s, key)
        assert error < 5 * result.std[key]
    summary = result.summary()
    for key in ("k_pad_n_per_m", "c_pad_n_s_per_m", "k_ballast_n_per_m", "c_ballast_n_s_per_m", "residual"):
        assert key in summary
        assert key == "residual" or f"{key}_std" in summary


def test_updated_track_toml_reloads_with_the_fitted_values(truth, tmp_path):
    exact = receptance(truth, default_frequencies_hz(10, 1500, 60))
    start = truth.scaled(k_pad_n_per_m=1.3, k_ballast_n_per_m=0.8)
    result = identify_track(exact, start)
    path = tmp_path / "identified.toml"
    path.write_text(result.track_toml())
    reloaded = load_track(path)
    assert reloaded.supports[7].k_pad_n_per_m == pytest.approx(truth.supports[7].k_pad_n_per_m, rel=1e-5)
    assert reloaded.supports[7].k_ballast_n_per_m == pytest.approx(truth.supports[7].k_ballast_n_per_m, rel=1e-5)
    assert len(reloaded.supports) == len(truth.supports)
    assert result.residual < 1e-6


@pytest.mark.parametrize("content,problem", [
    ("frequency_hz,phase_rad\n10,0\n20,0\n30,0\n", "missing column 'magnitude_m_per_n'"),
    ("frequency_hz,magnitude_m_per_n\n10,1e-8\n20,nan\n30,1e-8\n", "must be a finite number"),
    ("frequency_hz,magnitude_m_per_n\n10,1e-8\n30,1e-8\n20,1e-8\n", "must increase"),
    ("frequency_hz,magnitude_m_per_n\n10,1e-8\n20,abc\n30,1e-8\n", "is not a number"),
    ("frequency_hz,magnitude_m_per_n\n10,1e-8\n20,-1e-8\n30,1e-8\n", "must be > 0"),
    ("frequency_hz,magnitude_m_per_n\n10,1e-8\n20,1e-8\n30\n", "truncated last line"),
])
def test_malformed_receptance_csv_is_one_clear_error(tmp_path, content, problem):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(InputError) as info:
        read_receptance_csv(path)
    assert problem in str(info.value)
    assert str(path) in str(info.value) and "line" in str(info.value)


def test_magnitude_only_measurement_has_no_phase(tmp_path):
    path = tmp_path / "mag.csv"
    path.write_text("frequency_hz,magnitude_m_per_n\n10,2e-8\n20,2.1e-8\n40,2.3e-8\n")
    measured = read_receptance_csv(path)
    assert np.all(np.isnan(measured.phase_rad))
    assert measured.magnitude_m_per_n == pytest.approx([2e-8, 2.1e-8, 2.3e-8])
    assert dataclasses.replace(measured, frequency_hz=measured.frequency_hz[:2],
                               value_m_per_n=measured.value_m_per_n[:2]).phase_rad.shape == (2,)
