"""Standard vibration indicators against hand-computed values on sines and known signals."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import signal as sps

from urva_exudyn import InputError
from urva_exudyn import metrics as m
from urva_exudyn import time_indicators as ti


def sine_record(freq_hz, amplitude, duration_s, fs_hz, phase=0.0):
    t = np.arange(int(round(duration_s * fs_hz))) / fs_hz
    return t, amplitude * np.sin(2 * np.pi * freq_hz * t + phase)


# --------------------------------------------------------------------------- DIN 4150-2 KB_F

def test_kb_f_of_steady_16hz_sine_is_0667_mm_s():
    # DIN 4150-2: 1 mm/s at 16 Hz -> KB = 1/sqrt2 / sqrt(1 + (5.6/16)^2) = 0.667 mm/s.
    t, v = sine_record(16.0, 1e-3, 4.0, 2000.0)
    kb = ti.kb_f(t, v)
    steady = t >= 2.0                       # 16 tau after the start: start-up gone (e^-16)
    kb_f_mean = np.sqrt(np.mean(kb.kb_f[steady] ** 2))
    assert abs(kb_f_mean - 0.667e-3) / 0.667e-3 < 0.005
    exact = 1e-3 / np.sqrt(2) / np.sqrt(1 + (5.6 / 16.0) ** 2)
    assert kb_f_mean == pytest.approx(exact, rel=1e-4)


def test_kb_f_max_of_sine_follows_the_exponential_ripple():
    # tau y2' + y2 = (A|H|)^2 sin^2: steady state (A|H|)^2/2 (1 - cos(2wt - phi)/sqrt(1+(2w tau)^2)),
    # so KB_Fmax = A|H|/sqrt2 * sqrt(1 + 1/sqrt(1 + (2 w tau)^2)).
    for f in (8.0, 16.0, 40.0):
        t, v = sine_record(f, 2e-3, 3.0, 4000.0)
        gain = 1 / np.sqrt(1 + (5.6 / f) ** 2)
        ripple = 1 / np.sqrt(1 + (2 * 2 * np.pi * f * 0.125) ** 2)
        expected = 2e-3 * gain / np.sqrt(2) * np.sqrt(1 + ripple)
        assert ti.kb_f(t, v).kb_f_max == pytest.approx(expected, rel=2e-3)


def test_kb_weighting_magnitude():
    f = np.array([1.0, 5.6, 16.0, 100.0])
    assert np.abs(ti.kb_weighting(f)) == pytest.approx(1 / np.sqrt(1 + (5.6 / f) ** 2), rel=1e-12)
    assert abs(ti.kb_weighting(5.6)) == pytest.approx(1 / np.sqrt(2), rel=1e-12)


def test_exponential_rms_decays_with_tau():
    # constant input from rest: 1 - y^2 decays as exp(-t/tau) exactly
    t = np.arange(2000) / 1000.0
    y2 = ti.exponential_rms(t, np.ones_like(t), 0.125) ** 2
    ratio = (1 - y2[600]) / (1 - y2[100])
    assert ratio == pytest.approx(np.exp(-0.5 / 0.125), rel=1e-9)
    assert y2[-1] == pytest.approx(1.0, abs=1e-6)


# --------------------------------------------------------------------------- weightings vs independent filter

def _wm_polynomials():
    w1, w2 = 2 * np.pi * 10 ** -0.1, 2 * np.pi * 100.0
    w4 = w3 = 1 / 0.028
    q = 1 / np.sqrt(2)
    num = np.polymul(np.polymul([1, 0, 0], [w2 ** 2]), [1 / w3, 1])
    den = np.polymul(np.polymul([1, w1 / q, w1 ** 2], [1, w2 / q, w2 ** 2]),
                     [1 / w4 ** 2, 1 / (0.5 * w4), 1])
    return num, den


@pytest.mark.parametrize("which", ["kb", "wm"])
def test_frequency_domain_weighting_matches_scipy_lsim(which):
    # Independent implementation: scipy's state-space simulation of the analog transfer function.
    fs = 4000.0
    t = np.arange(int(8 * fs)) / fs
    rng = np.random.default_rng(1)
    freqs = rng.uniform(0.5, 40.0, 12)
    x = sum(a * np.sin(2 * np.pi * f * t + p)
            for a, f, p in zip(rng.uniform(0.2, 1, 12), freqs, rng.uniform(0, 6, 12)))
    x *= np.minimum(1.0, t / 1.0)             # ramp in: a smooth start from rest
    if which == "kb":
        num, den = [1.0, 0.0], [1.0, 2 * np.pi * 5.6]
        ours = ti.kb_weighted_velocity(t, x)
    else:
        num, den = _wm_polynomials()
        ours = ti.wm_weighted_acceleration(t, x)
    _, ref, _ = sps.lsim((num, den), x, t)
    err = np.sqrt(np.mean((ours - ref) ** 2)) / np.sqrt(np.mean(ref ** 2))
    # lsim interpolates the input linearly: relative error <= (pi f dt)^2 / 2 = 4.9e-4 at 40 Hz
    assert err < 5e-4


# ISO 2631-2:2003 table of the Wm frequency weighting factors at the exact one-third-octave
# mid-band frequencies 10^(n/10) Hz, n = 0..19 (1 to 80 Hz nominal), 3 significant figures.
# (Transcribed from the standard's table as known to the author; no copy of the standard was
# available here.  The filter constants were checked against ISO 8041's parameter table.)
WM_TABLE = {1.0: 0.833, 1.25: 0.907, 1.6: 0.934, 2.0: 0.932, 2.5: 0.910, 3.15: 0.872,
            4.0: 0.818, 5.0: 0.750, 6.3: 0.669, 8.0: 0.582, 10.0: 0.494, 12.5: 0.411,
            16.0: 0.337, 20.0: 0.274, 25.0: 0.220, 31.5: 0.176, 40.0: 0.140, 50.0: 0.109,
            63.0: 0.0834, 80.0: 0.0604}


def test_wm_factors_match_the_iso_2631_2_table():
    bands = m.third_octave_bands(1.0, 80.0)
    published = np.array([WM_TABLE[f] for f in bands.nominal_hz])
    ours = np.abs(ti.wm_weighting(bands.centre_hz))
    # within the rounding of the table (half a unit of its 3rd significant digit) -- far
    # inside ISO 8041's instrument tolerance on the weighting
    half_unit = 0.5 * 10.0 ** (np.floor(np.log10(published)) - 2)
    assert np.all(np.abs(ours - published) <= half_unit * (1 + 1e-9)), ours


def test_wm_weighted_sine_has_table_rms_from_acceleration_and_from_velocity():
    f, amp, fs = 7.943282347242815, 0.3, 2000.0        # band n = 9 (nominal 8 Hz)
    t, a = sine_record(f, amp, 20.0, fs)
    v = -amp / (2 * np.pi * f) * np.cos(2 * np.pi * f * t)  # dv/dt = a
    late = t >= 10.0                                        # start-up decays as exp(-3.5 t)
    expected = 0.582 * amp / np.sqrt(2)
    for aw in (ti.wm_weighted_acceleration(t, a),
               ti.wm_weighted_acceleration(t, v, quantity="velocity")):
        assert np.sqrt(np.mean(aw[late] ** 2)) == pytest.approx(expected, rel=1e-3)


# --------------------------------------------------------------------------- one-third octaves

NOMINAL_1_250 = [1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 25, 31.5, 40, 50,
                 63, 80, 100, 125, 160, 200, 250]


def test_third_octave_bands_follow_iec_61260_base_10():
    bands = m.third_octave_bands()
    assert bands.nominal_hz.tolist() == NOMINAL_1_250
    n = np.arange(25)
    assert bands.centre_hz == pytest.approx(10 ** (n / 10), rel=1e-12)
    assert bands.upper_hz / bands.lower_hz == pytest.approx(10 ** 0.1, rel=1e-12)
    assert np.sqrt(bands.upper_hz * bands.lower_hz) == pytest.approx(bands.centre_hz, rel=1e-12)
    assert np.array_equal(bands.upper_hz[:-1], bands.lower_hz[1:])     # contiguous
    # nominal labels within 2 % of the exact mid-band frequencies (IEC 61260 Annex E)
    assert np.all(np.abs(bands.nominal_hz / bands.centre_hz - 1) < 0.02)


@pytest.mark.parametrize("n_band, f_max", [(0, 10.0), (12, 250.0), (24, 250.0)])
def test_band_level_of_a_pure_tone_at_band_centre(n_band, f_max):
    # a tone with whole periods in the record: rms A/sqrt2 entirely in its band
    f = 10 ** (n_band / 10)
    amp = 2.5e-4
    n = 8192
    t = np.arange(n) * (100 / f) / n                 # 100 periods
    v = amp * np.sin(2 * np.pi * f * t + 0.3)
    spec = m.third_octave_spectrum(t, v, f_max_hz=f_max, zero_pad=False)
    levels = spec.level_db(1e-9)
    k = int(np.flatnonzero(spec.bands.index == n_band)[0])
    assert levels[k] == pytest.approx(20 * np.log10(amp / np.sqrt(2) / 1e-9), abs=1e-9)
    others = np.delete(spec.mean_square, k)
    assert np.all(others < 1e-20 * spec.mean_square[k])


@pytest.mark.parametrize("phase", [0.0, 0.7, np.pi / 2])
def test_band_level_of_a_tone_cut_by_a_zero_padded_record(phase):
    # Default (zero-padded) spectrum of a 10 s tone at the 16 Hz band centre: the record's
    # rectangular window leaks sum over both sides of 2 int_{dT}^inf sinc^2 = 1/(2 pi^2 d T)
    # of the tone's energy out of the band (d: distances to the band edges, 1.72 and 1.93 Hz),
    # 0.55 %.  The asymptotic estimate is good to O(1/(pi d T)) = 2 %.
    f, amp, T = 10 ** 1.2, 1e-3, 10.0
    t, v = sine_record(f, amp, T, 1000.0, phase)
    spec = m.third_octave_spectrum(t, v)
    k = int(np.flatnonzero(spec.bands.index == 12)[0])
    d_lo, d_hi = f * (1 - 10 ** -0.05), f * (10 ** 0.05 - 1)
    leak = (1 / (2 * d_lo) + 1 / (2 * d_hi)) / (np.pi ** 2 * T)
    assert 1 - spec.mean_square[k] / np.mean(v ** 2) == pytest.approx(leak, rel=0.05)
    # the band level: the record's level less the leak (5 % of 0.024 dB = 0.0012 dB)
    expected = 10 * np.log10(np.mean(v ** 2) / 1e-18) + 10 * np.log10(1 - leak)
    assert spec.level_db(1e-9)[k] == pytest.approx(expected, abs=0.0015)


def test_band_energies_sum_to_the_in_band_energy_of_broadband_noise():
    fs, n = 1024.0, 20480
    t = np.arange(n) / fs
    x = np.random.default_rng(7).standard_normal((3, n))
    spec = m.third_octave_spectrum(t, x, zero_pad=False)
    # independent: two-sided complex FFT, ideal band-limit to [lower(1 Hz), upper(250 Hz)),
    # back to time, mean square over time
    lo, hi = spec.bands.lower_hz[0], spec.bands.upper_hz[-1]
    f = np.abs(np.fft.fftfreq(n, 1 / fs))
    y = np.fft.ifft(np.fft.fft(x, axis=-1) * ((f >= lo) & (f < hi)), axis=-1).real
    assert spec.mean_square.sum(axis=-1) == pytest.approx(np.mean(y ** 2, axis=-1), rel=1e-10)
    # and the bands hold (250.2 - 0.89)/512 of white noise's energy, to sampling error
    assert spec.mean_square.sum(axis=-1) == pytest.approx((hi - lo) / (fs / 2), rel=0.03)


def test_running_max_band_level_of_a_burst():
    # a 2 s, 40 Hz burst inside a 10 s record: Leq over the record is 10 log10(2/10) below
    # the 1 s running maximum, which sees the tone's full rms.
    fs = 1000.0
    t = np.arange(int(10 * fs)) / fs
    f = 10 ** 1.6
    v = np.where((t >= 4) & (t < 6), 1e-3 * np.sin(2 * np.pi * f * (t - 4)), 0.0)
    k = 16
    leq = m.third_octave_spectrum(t, v).level_db(1e-9)[k]
    lmax = m.third_octave_spectrum(t, v, window_s=1.0).level_db(1e-9)[k]
    full = 20 * np.log10(1e-3 / np.sqrt(2) / 1e-9)
    # Lmax: the band signal's ringing at the burst edges (about the leaked energy) may add
    # or remove up to ~0.1 dB in the 1 s window
    assert lmax == pytest.approx(full, abs=0.1)
    # Leq: less the energy leaked out of the band by the 2 s cut (see the test above), 1.1 %
    d_lo, d_hi = f * (1 - 10 ** -0.05), f * (10 ** 0.05 - 1)
    leak = (1 / (2 * d_lo) + 1 / (2 * d_hi)) / (np.pi ** 2 * 2.0)
    assert leq == pytest.approx(full + 10 * np.log10(2 / 10 * (1 - leak)), abs=0.005)


# --------------------------------------------------------------------------- time statistics

def test_running_rms_of_a_sine_matches_the_discrete_sum():
    # mean over m samples of sin^2(w t_j) = 1/2 - Re[e^{2i w t_k}(1 - e^{2i w m dt})/(1 - e^{2i w dt})]/(2m)
    fs, f, amp = 500.0, 3.3, 0.02
    t, x = sine_record(f, amp, 5.0, fs)
    run = ti.running_rms(t, x, 1.0)
    mm, dt, w = 500, 1 / fs, 2 * np.pi * f
    k = np.arange(t.size - mm + 1)
    geom = np.exp(2j * w * t[k]) * (1 - np.exp(2j * w * mm * dt)) / (1 - np.exp(2j * w * dt))
    expected = amp * np.sqrt(0.5 - geom.real / (2 * mm))
    assert run.rms == pytest.approx(expected, rel=1e-9)
    assert run.time_s[0] == pytest.approx(t[mm - 1])
    assert run.maximum == pytest.approx(expected.max(), rel=1e-9)
    # whole periods in the window: exactly A/sqrt2 everywhere
    t, x = sine_record(4.0, amp, 3.0, fs)
    assert ti.running_rms(t, x, 1.0).rms == pytest.approx(amp / np.sqrt(2), rel=1e-9)


def test_vdv_of_a_sine():
    # integral of A^4 sin^4 over whole periods = 3 A^4 T / 8
    amp, T = 0.5, 8.0
    t, a = sine_record(10.0, amp, T, 1000.0)
    assert ti.vibration_dose_value(t, a) == pytest.approx(amp * (3 * T / 8) ** 0.25, rel=1e-12)


def test_ppv_of_a_known_signal():
    t = np.arange(1000) / 1000.0
    v = 1e-3 * np.exp(-t) * np.sin(2 * np.pi * 5 * t)
    v[321] = -3.2e-3                               # the peak is negative
    assert ti.peak_particle_velocity(v) == 3.2e-3
    both = ti.peak_particle_velocity(np.vstack([v, 0.5 * v]))
    assert both.tolist() == [3.2e-3, 1.6e-3]


def test_level_conversions():
    # 1 in/s = 0.0254 m/s is 120 VdB re 1 micro-in/s; 1 m/s is 180 dB re 1e-9 m/s
    assert m.velocity_level_vdb(0.0254) == pytest.approx(120.0, abs=1e-12)
    assert m.velocity_level_db(1.0) == pytest.approx(180.0, abs=1e-12)
    assert m.acceleration_level_db(1.0) == pytest.approx(120.0, abs=1e-12)
    v = np.array([1e-6, 3e-4, 2e-2])
    assert m.velocity_level_db(v) - m.velocity_level_vdb(v) == pytest.approx(
        20 * np.log10(25.4) * np.ones(3), abs=1e-12)
    assert 20 * np.log10(25.4) == pytest.approx(28.097, abs=1e-3)


# --------------------------------------------------------------------------- summary

def test_indicators_of_a_sine_and_of_channels():
    # 1 mm/s at 16 Hz, raised-cosine ramp-in over the first second (no start-up transient
    # of the weighting filters), fs = 1024 Hz so that crests fall on samples
    t, v = sine_record(16.0, 1e-3, 6.0, 1024.0)
    env = np.where(t < 1.0, 0.5 * (1 - np.cos(np.pi * t)), 1.0)
    v = v * env
    one = m.indicators(t, v)
    assert one["ppv_m_s"] == pytest.approx(1e-3, rel=1e-12)
    assert one["rms_max_m_s"] == pytest.approx(1e-3 / np.sqrt(2), rel=1e-9)
    assert one["rms_max_vdb"] == pytest.approx(20 * np.log10(1e-3 / np.sqrt(2) / 2.54e-8))
    assert one["kb_f_max"] == pytest.approx(1000 * one["kb_f_max_m_s"])
    ripple = 1 / np.sqrt(1 + (4 * np.pi * 16 * 0.125) ** 2)
    kb_mean = 1 / np.sqrt(2) / np.sqrt(1 + (5.6 / 16) ** 2)          # 0.6674 mm/s
    assert one["kb_f_max"] == pytest.approx(kb_mean * np.sqrt(1 + ripple), rel=1e-3)
    acc = 1e-3 * 2 * np.pi * 16                      # acceleration amplitude by hand
    wm16 = abs(ti.wm_weighting(16.0))
    assert one["wm_weighted_acc_rms_max_m_s2"] == pytest.approx(wm16 * acc / np.sqrt(2), rel=1e-4)
    # VDV = |Wm| a (3/8 int env^4 dt)^(1/4), slowly-varying-envelope approximation (the
    # ramp's env' sin term, 1/16 of the amplitude during 1 s, changes it by < 1e-3)
    vdv = wm16 * acc * (3 / 8 * np.sum(env ** 4) * (t[1] - t[0])) ** 0.25
    assert one["vdv_m_s1_75"] == pytest.approx(vdv, rel=1e-3)
    assert one["third_octave_nominal_hz"] == NOMINAL_1_250
    levels = np.array(one["third_octave_level_db_re_1e_9_m_s"])
    assert np.argmax(levels) == 12
    assert np.array(one["third_octave_vdb"]) == pytest.approx(levels - 20 * np.log10(25.4))
    # channels x time: each row as if alone, twice the amplitude 6.02 dB up
    two = m.indicators(t, np.vstack([v, 2 * v]))
    for key in ("ppv_m_s", "rms_max_m_s", "kb_f_max", "vdv_m_s1_75"):
        assert two[key][0] == pytest.approx(one[key], rel=1e-12)
        assert two[key][1] == pytest.approx(2 * one[key], rel=1e-12)
    assert np.array(two["third_octave_level_db_re_1e_9_m_s"][1]) == pytest.approx(
        levels + 20 * np.log10(2))


# --------------------------------------------------------------------------- bad input

def test_bad_input_names_the_argument():
    t, v = sine_record(10.0, 1e-3, 2.0, 1000.0)
    jittered = t.copy()
    jittered[100] += 3e-4
    with pytest.raises(InputError, match="time_s.*not uniformly sampled"):
        m.indicators(jittered, v)
    bad = v.copy()
    bad[50] = np.nan
    with pytest.raises(InputError, match=r"velocity_m_s.*not finite.*\(50,\)"):
        m.indicators(t, bad)
    with pytest.raises(InputError, match="window_s = 5.*longer than the record"):
        m.indicators(t, v, window_s=5.0)
    with pytest.raises(InputError, match="velocity_m_s.*2000 samples"):
        m.indicators(t, v[:-1])
    with pytest.raises(InputError, match="time_s.*increase strictly"):
        ti.running_rms(t[::-1], v)
    with pytest.raises(InputError, match="f_max_hz.*Nyquist"):
        m.third_octave_spectrum(t[::4], v[::4])      # fs 250 Hz: the 250 Hz band is above Nyquist
    with pytest.raises(InputError, match="quantity"):
        ti.wm_weighted_acceleration(t, v, quantity="displacement")
