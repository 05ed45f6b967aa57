"""Bring a simulated and a measured run onto one time base: resample, band-limit, convert, align.

The steps, in the order :func:`align` applies them:

1. **Resample** each record to a common rate (:func:`resample`:
   ``scipy.signal.resample_poly``, polyphase FIR with a Kaiser window, so
   anti-aliased when the rate goes down).  The rate ratio is taken as a
   fraction with denominator <= 100000 and must match to 1e-6 relative.
2. **Band-limit and convert** (:func:`band_limit`, :func:`convert_quantity`):
   in the frequency domain, zero phase.  The gain is exactly 1 in the band
   ``[f_lo, f_hi]`` (default 4-500 Hz) and falls to 0 with a raised-cosine
   taper over ``taper_octaves`` (default one third octave) *outside* the
   band, so in-band content is untouched.  The record is zero-padded to at
   least twice its length, so the filter does not wrap around; a record that
   does not start and end quiet carries end effects within about ``4 / f_lo``
   seconds of its ends (1 s at 4 Hz; measured: < 1e-3 of a sine's amplitude
   beyond 1 s for 20-450 Hz).  Integration and differentiation
   (acceleration <-> velocity <-> displacement) multiply the same spectrum
   by ``(j 2 pi f)^k``: integration is drift-safe because the band gain is
   zero at and near 0 Hz (no constant of integration, no 1/f blow-up, a DC
   offset or a slow sensor drift is removed, not integrated into a ramp).
3. **Align** by cross-correlation (:func:`align`): the shift ``shift_s`` is
   the time of an event on the measurement's clock minus its time on the
   simulation's clock (the measurement's time origin is arbitrary).  All
   channels of one run share a clock, so one common shift is found from the
   sum of the channels' normalised cross-correlations, searched within
   ``expected_shift_s +- max_shift_s``, refined to a fraction of a sample by
   a parabola through the peak and its two neighbours.  The measurement is
   then shifted onto the simulation's time grid (the fractional part by an
   exact, band-limited phase shift) and both are cut to their overlap.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import numpy as np
from scipy.fft import irfft, next_fast_len, rfft, rfftfreq
from scipy.signal import correlate, correlation_lags, firwin, kaiserord, resample_poly

from ..errors import InputError
from ..csvfile import check_time_axis
from ..measurement import QUANTITIES, Run

__all__ = ["DEFAULT_BAND_HZ", "DEFAULT_TAPER_OCTAVES", "DERIVATIVE_ORDER", "RATE_TOLERANCE", "RESAMPLE_PASS", "RESAMPLE_STOP_DB", "Aligned", "align", "align_run", "band_gain", "band_limit", "check_band", "conversion_response", "convert_quantity", "fractional_shift", "noise_std", "rate_ratio", "resample", "spectral_filter"]

DEFAULT_BAND_HZ = (4.0, 500.0)
DEFAULT_TAPER_OCTAVES = 1.0 / 3.0

#: time-derivative order of each quantity relative to displacement
DERIVATIVE_ORDER = {"displacement": 0, "velocity": 1, "acceleration": 2}

RATE_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Aligned:
    """Simulated and measured channels on one time grid, band-limited, in one quantity each.

    ``time_s`` is on the simulation's clock; ``shift_s`` is measurement time
    minus simulation time of the same event (add it to ``time_s`` to get the
    measurement's clock).  ``correlation`` is the mean over channels of the
    normalised correlation ``<sim, meas> / (|sim| |meas|)`` on the overlap
    (1: identical up to a gain); ``correlation_by_channel`` per channel.
    ``quantities`` is the quantity in which each channel is compared (None: not known, only
    band-limited).
    ``shift_at_bound`` is True when the correlation peak lies at the edge of
    the allowed shift window (the true shift may lie outside: widen
    ``max_shift_s``).

    Attributes
    ----------
    time_s : numpy.ndarray
        The common time grid of the overlap, s, on the simulation's clock.
    sim, meas : mapping of str to numpy.ndarray
        Channel name -> simulated / measured samples on ``time_s``, band-limited, in the channel's
        compared quantity (m, m/s or m/s^2).
    quantities : mapping of str to str or None
        Channel name -> ``displacement``, ``velocity`` or ``acceleration`` (None: not known).
    shift_s : float
        Measurement time minus simulation time of the same event, s.
    correlation : float
        Mean over channels of the normalised correlation on the overlap, -1 to 1.
    correlation_by_channel : mapping of str to float
        Channel name -> its normalised correlation, -1 to 1.
    rate_hz : float
        The common sampling rate, Hz.
    band_hz : (float, float)
        The comparison band (low, high), Hz.
    shift_at_bound : bool
        Whether the correlation peak lies at the edge of the allowed shift window.
    """

    time_s: np.ndarray
    sim: Mapping[str, np.ndarray]
    meas: Mapping[str, np.ndarray]
    quantities: Mapping[str, str]
    shift_s: float
    correlation: float
    correlation_by_channel: Mapping[str, float]
    rate_hz: float
    band_hz: tuple[float, float]
    shift_at_bound: bool


# ---------------------------------------------------------------------------
# resampling


def rate_ratio(rate_in_hz: float, rate_out_hz: float) -> Fraction:
    """``rate_out / rate_in`` as a fraction (up / down) exact to :data:`RATE_TOLERANCE`.

    Parameters
    ----------
    rate_in_hz : float
        Input sampling rate, Hz.
    rate_out_hz : float
        Output sampling rate, Hz.

    Returns
    -------
    fractions.Fraction
        The ratio, denominator <= 100000.

    Raises
    ------
    InputError
        (field ``rate_hz``) when no such fraction matches the ratio to :data:`RATE_TOLERANCE` relative.
    """
    ratio = Fraction(rate_out_hz / rate_in_hz).limit_denominator(100_000)
    if abs(float(ratio) * rate_in_hz / rate_out_hz - 1.0) > RATE_TOLERANCE:
        raise InputError(f"cannot resample from {rate_in_hz:.9g} Hz to {rate_out_hz:.9g} Hz: the ratio is not "
                         "a fraction with denominator <= 100000; choose a common rate that is",
                         field="rate_hz", value=rate_out_hz)
    return ratio


#: the resampling filter passes [0, RESAMPLE_PASS * Nyquist] flat (ripple 1e-4) and stops
#: everything above the (lower) Nyquist frequency by RESAMPLE_STOP_DB
RESAMPLE_PASS = 0.8
RESAMPLE_STOP_DB = 80.0


@lru_cache(maxsize=16)
def _resampling_filter(up: int, down: int) -> np.ndarray:
    """Kaiser-window low-pass FIR for ``resample_poly``, at the upsampled rate.

    On a frequency scale where the upsampled rate is ``2 max(up, down)``, the
    lower of the input and output Nyquist frequencies is 1: the filter is
    flat up to RESAMPLE_PASS and RESAMPLE_STOP_DB down from 1 on.
    (``resample_poly`` multiplies the coefficients by ``up`` itself.)
    """
    fs_up = 2.0 * max(up, down)
    numtaps, beta = kaiserord(RESAMPLE_STOP_DB, (1.0 - RESAMPLE_PASS) / (fs_up / 2.0))
    numtaps |= 1  # odd: linear phase with a whole-sample delay, which resample_poly removes
    return firwin(numtaps, 0.5 * (1.0 + RESAMPLE_PASS), window=("kaiser", beta), fs=fs_up)


def resample(x: np.ndarray, rate_in_hz: float, rate_out_hz: float, *, axis: int = -1) -> np.ndarray:
    """Resample evenly spaced samples from ``rate_in_hz`` to ``rate_out_hz`` (anti-aliased, polyphase FIR).

    Sample 0 keeps its time; sample k of the result lies at ``k / rate_out_hz``
    after it.  ``scipy.signal.resample_poly`` with a Kaiser-window FIR
    (:func:`_resampling_filter`): flat within 1e-4 up to 0.8 of the lower
    Nyquist frequency, 80 dB down above it (SciPy's default filter loses 4 %
    at half the Nyquist frequency, too much for a 500 Hz band at 2 kHz).
    Ends: within the filter's half length (about 3 / (0.2 Nyquist) seconds)
    of the record's ends the result carries end effects.

    Parameters
    ----------
    x : numpy.ndarray
        The samples (any unit), evenly spaced along ``axis``.
    rate_in_hz : float
        Their sampling rate, Hz.
    rate_out_hz : float
        The wanted sampling rate, Hz.
    axis : int
        The time axis of ``x``.

    Returns
    -------
    numpy.ndarray
        The resampled record, in ``x``'s unit (a copy when the rates are equal).

    Raises
    ------
    InputError
        When the rate ratio is no fraction with denominator <= 100000 (:func:`rate_ratio`).
    """
    x = np.asarray(x, dtype=float)
    ratio = rate_ratio(rate_in_hz, rate_out_hz)
    if ratio == 1:
        return x.copy()
    up, down = ratio.numerator, ratio.denominator
    return resample_poly(x, up, down, axis=axis, window=_resampling_filter(up, down))


# ---------------------------------------------------------------------------
# band limit and quantity conversion (frequency domain, zero phase)


def band_gain(frequency_hz: np.ndarray, band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
              taper_octaves: float = DEFAULT_TAPER_OCTAVES) -> np.ndarray:
    """Zero-phase gain: 1 on ``[f_lo, f_hi]``, raised-cosine (in log frequency) to 0 over
    ``taper_octaves`` below ``f_lo`` and above ``f_hi``, 0 elsewhere (0 Hz included).

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Frequencies, Hz.
    band_hz : (float, float)
        The band (f_lo, f_hi), Hz.
    taper_octaves : float
        Width of each taper, octaves.

    Returns
    -------
    numpy.ndarray
        The gain at each frequency, 0 to 1.
    """
    f_lo, f_hi = band_hz
    f = np.asarray(frequency_hz, dtype=float)
    r = 2.0 ** taper_octaves
    gain = ((f >= f_lo) & (f <= f_hi)).astype(float)
    low = (f > f_lo / r) & (f < f_lo)
    gain[low] = 0.5 - 0.5 * np.cos(np.pi * np.log(f[low] * r / f_lo) / np.log(r))
    high = (f > f_hi) & (f < f_hi * r)
    gain[high] = 0.5 + 0.5 * np.cos(np.pi * np.log(f[high] / f_hi) / np.log(r))
    return gain


def check_band(band_hz: tuple[float, float], rate_hz: float, taper_octaves: float = DEFAULT_TAPER_OCTAVES
               ) -> tuple[float, float]:
    """The band as floats; an error when it is empty or its upper taper passes the Nyquist frequency.

    Parameters
    ----------
    band_hz : (float, float)
        The band (low, high), Hz.
    rate_hz : float
        The sampling rate, Hz (its half, the Nyquist frequency, bounds the upper taper).
    taper_octaves : float
        Width of each taper, octaves (>= 0).

    Returns
    -------
    (float, float)
        The band (low, high), Hz.

    Raises
    ------
    InputError
        When the band is not two frequencies with 0 < low < high, the taper is negative, or
        ``high 2^taper_octaves`` exceeds ``rate_hz / 2``.
    """
    try:
        f_lo, f_hi = (float(v) for v in band_hz)
    except (TypeError, ValueError):
        raise InputError("must be two frequencies (low, high) in Hz", field="band_hz", value=band_hz) from None
    if not (0.0 < f_lo < f_hi and np.isfinite(f_hi)):
        raise InputError("must satisfy 0 < low < high", field="band_hz", value=band_hz)
    if taper_octaves < 0:
        raise InputError("must be >= 0", field="taper_octaves", value=taper_octaves)
    top = f_hi * 2.0 ** taper_octaves
    if top > rate_hz / 2.0:
        raise InputError(f"its upper taper ends at {top:.4g} Hz, above the Nyquist frequency {rate_hz / 2:.4g} Hz "
                         f"of the common rate {rate_hz:.6g} Hz: lower the band or raise the rate",
                         field="band_hz", value=band_hz)
    return f_lo, f_hi


def _padded_length(n: int) -> int:
    return next_fast_len(2 * n)


def spectral_filter(x: np.ndarray, rate_hz: float, response, *, axis: int = -1) -> np.ndarray:
    """Apply a frequency response ``response(f_hz) -> complex`` along ``axis`` by FFT of the
    zero-padded record (zero phase when the response is real).

    Parameters
    ----------
    x : numpy.ndarray
        The samples, evenly spaced along ``axis``.
    rate_hz : float
        Their sampling rate, Hz.
    response : callable
        ``response(frequency_hz) -> numpy.ndarray`` of complex gains at the FFT's frequencies (Hz).
    axis : int
        The time axis of ``x``.

    Returns
    -------
    numpy.ndarray
        The filtered record, same shape as ``x`` (unit: ``x``'s times the response's).
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[axis]
    n_fft = _padded_length(n)
    spectrum = rfft(x, n_fft, axis=axis)
    h = response(rfftfreq(n_fft, 1.0 / rate_hz))
    shape = [1] * x.ndim
    shape[axis] = h.size
    y = irfft(spectrum * h.reshape(shape), n_fft, axis=axis)
    return np.take(y, np.arange(n), axis=axis)


def band_limit(x: np.ndarray, rate_hz: float, band_hz: tuple[float, float] = DEFAULT_BAND_HZ, *,
               taper_octaves: float = DEFAULT_TAPER_OCTAVES, axis: int = -1) -> np.ndarray:
    """Zero-phase band limit in the frequency domain (gain :func:`band_gain`).

    Parameters
    ----------
    x : numpy.ndarray
        The samples (any unit), evenly spaced along ``axis``.
    rate_hz : float
        Their sampling rate, Hz.
    band_hz : (float, float)
        The band (low, high), Hz.
    taper_octaves : float
        Width of each taper, octaves.
    axis : int
        The time axis of ``x``.

    Returns
    -------
    numpy.ndarray
        The band-limited record, same shape and unit as ``x``.

    Raises
    ------
    InputError
        For a bad band (:func:`check_band`).
    """
    band = check_band(band_hz, rate_hz, taper_octaves)
    return spectral_filter(x, rate_hz, lambda f: band_gain(f, band, taper_octaves), axis=axis)


def conversion_response(frequency_hz: np.ndarray, from_quantity: str, to_quantity: str,
                        band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
                        taper_octaves: float = DEFAULT_TAPER_OCTAVES) -> np.ndarray:
    """Band gain times ``(j 2 pi f)^k``, k = order(to) - order(from): k < 0 integrates, k > 0
    differentiates.  Zero where the band gain is zero (0 Hz included): drift-safe.

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Frequencies, Hz.
    from_quantity, to_quantity : str
        ``displacement``, ``velocity`` or ``acceleration``.
    band_hz : (float, float)
        The band (low, high), Hz.
    taper_octaves : float
        Width of each taper, octaves.

    Returns
    -------
    numpy.ndarray
        Complex response at each frequency, in (s^-1)^k (e.g. s for acceleration -> velocity).

    Raises
    ------
    InputError
        For an unknown quantity.
    """
    for q in (from_quantity, to_quantity):
        if q not in DERIVATIVE_ORDER:
            raise InputError(f"unknown quantity (allowed: {', '.join(QUANTITIES)})", field="quantity", value=q)
    k = DERIVATIVE_ORDER[to_quantity] - DERIVATIVE_ORDER[from_quantity]
    gain = band_gain(frequency_hz, band_hz, taper_octaves).astype(complex)
    if k:
        inside = gain != 0
        gain[inside] *= (2j * np.pi * np.asarray(frequency_hz)[inside]) ** k
    return gain


def convert_quantity(x: np.ndarray, rate_hz: float, from_quantity: str, to_quantity: str,
                     band_hz: tuple[float, float] = DEFAULT_BAND_HZ, *,
                     taper_octaves: float = DEFAULT_TAPER_OCTAVES, axis: int = -1) -> np.ndarray:
    """Band-limit ``x`` and convert it between acceleration, velocity and displacement
    (frequency-domain integration/differentiation, :func:`conversion_response`).

    Parameters
    ----------
    x : numpy.ndarray
        The samples in ``from_quantity`` (m, m/s or m/s^2), evenly spaced along ``axis``.
    rate_hz : float
        Their sampling rate, Hz.
    from_quantity, to_quantity : str
        ``displacement``, ``velocity`` or ``acceleration``.
    band_hz : (float, float)
        The band (low, high), Hz.
    taper_octaves : float
        Width of each taper, octaves.
    axis : int
        The time axis of ``x``.

    Returns
    -------
    numpy.ndarray
        The band-limited record in ``to_quantity`` (m, m/s or m/s^2), same shape as ``x``.

    Raises
    ------
    InputError
        For a bad band (:func:`check_band`) or an unknown quantity.
    """
    band = check_band(band_hz, rate_hz, taper_octaves)
    return spectral_filter(x, rate_hz,
                           lambda f: conversion_response(f, from_quantity, to_quantity, band, taper_octaves),
                           axis=axis)


def fractional_shift(x: np.ndarray, samples: float, *, axis: int = -1) -> np.ndarray:
    """``y[i] = x(i + samples)`` for band-limited ``x`` (exact phase shift of the zero-padded record).

    Parameters
    ----------
    x : numpy.ndarray
        The samples (any unit), evenly spaced along ``axis``.
    samples : float
        The shift, in samples (may be fractional; positive: later samples move earlier).
    axis : int
        The time axis of ``x``.

    Returns
    -------
    numpy.ndarray
        The shifted record, same shape and unit as ``x``.
    """
    return spectral_filter(x, 1.0, lambda f: np.exp(2j * np.pi * f * samples), axis=axis)


# ---------------------------------------------------------------------------
# alignment


def noise_std(x: np.ndarray) -> float:
    """Robust white-noise level of a record: 1.4826 median |diff x| / sqrt 2 (an impact or a
    short event barely moves the median).

    Parameters
    ----------
    x : numpy.ndarray
        A 1D record (any unit).

    Returns
    -------
    float
        The noise's standard deviation, in ``x``'s unit (the plain standard deviation of the differences
        when their median is zero, 1.0 when that is zero too).
    """
    d = np.diff(np.asarray(x, dtype=float))
    return float(1.4826 * np.median(np.abs(d)) / math.sqrt(2.0)) or float(np.std(d)) or 1.0


def _rate_of(time_s: np.ndarray, source: str) -> float:
    time_s = np.asarray(time_s, dtype=float)
    if time_s.ndim != 1 or time_s.size < 4:
        raise InputError("needs a 1D time axis of at least 4 samples", source=source, field="time_s")
    check_time_axis(time_s, lambda problem, i: InputError(problem, source=source, field=f"time_s[{i}]",
                                                          value=float(time_s[i])))
    return (time_s.size - 1) / float(time_s[-1] - time_s[0])


def _stack(signals: Mapping[str, np.ndarray], names: list[str], n: int, source: str) -> np.ndarray:
    rows = []
    for name in names:
        x = np.asarray(signals[name], dtype=float)
        if x.shape != (n,):
            raise InputError(f"has {x.shape} samples, the time axis has {n}", source=source, field=name)
        if not np.isfinite(x).all():
            raise InputError("holds NaN or inf", source=source, field=name)
        rows.append(x)
    return np.vstack(rows)


def align(sim_time_s: np.ndarray, sim_signals: Mapping[str, np.ndarray],
          meas_time_s: np.ndarray, meas_signals: Mapping[str, np.ndarray], *,
          sim_quantities: Mapping[str, str] | None = None, meas_quantities: Mapping[str, str] | None = None,
          compare_as: str = "simulation", rate_hz: float | None = None,
          band_hz: tuple[float, float] = DEFAULT_BAND_HZ, taper_octaves: float = DEFAULT_TAPER_OCTAVES,
          max_shift_s: float | None = None, expected_shift_s: float | None = None) -> Aligned:
    """Align simulated and measured channels of one run with one common time shift.

    Channels are matched by name (every measured channel needs a simulated
    one; simulated channels without a measured twin are ignored).
    ``sim_quantities`` / ``meas_quantities`` name each channel's quantity
    (default: the same on both sides, nothing converted); where they differ,
    both are compared in the quantity of ``compare_as`` (``"simulation"``:
    the measurement is integrated or differentiated into the model's output
    quantity; ``"measurement"``: the other way).  ``rate_hz`` is the common
    rate (default: the measurement's).  ``expected_shift_s`` (default:
    measurement start minus simulation start) and ``max_shift_s`` (default:
    any shift that keeps half the shorter record overlapping) bound the
    search.  See the module docstring for the method.

    Parameters
    ----------
    sim_time_s : numpy.ndarray
        The simulation's uniform time axis, s.
    sim_signals : mapping of str to numpy.ndarray
        Channel name -> simulated samples (m, m/s or m/s^2).
    meas_time_s : numpy.ndarray
        The measurement's uniform time axis, s (any origin).
    meas_signals : mapping of str to numpy.ndarray
        Channel name -> measured samples (m, m/s or m/s^2).
    sim_quantities, meas_quantities : mapping of str to str, optional
        Channel name -> ``displacement``, ``velocity`` or ``acceleration`` on each side.
    compare_as : str
        ``simulation`` or ``measurement``: whose quantity a channel is compared in.
    rate_hz : float, optional
        The common rate, Hz (default: the measurement's).
    band_hz : (float, float)
        The comparison band (low, high), Hz.
    taper_octaves : float
        Width of each band taper, octaves.
    max_shift_s : float, optional
        Largest distance of the shift from ``expected_shift_s``, s (>= 0).
    expected_shift_s : float, optional
        Centre of the shift search, s.

    Returns
    -------
    Aligned
        Both records on the overlap, with the shift and the correlations.

    Raises
    ------
    InputError
        For no measured channel, a measured channel without a simulated twin, a bad ``compare_as``,
        time axis, band or ``max_shift_s``, a channel of the wrong length, with NaN or inf, or zero in
        the band, and for a shift window that leaves no half overlap.
    """
    names = list(meas_signals)
    if not names:
        raise InputError("no measured channel to align", field="meas_signals")
    missing = [n for n in names if n not in sim_signals]
    if missing:
        raise InputError(f"measured channel has no simulated channel of that name (simulated: "
                         f"{', '.join(sim_signals) or 'none'})", field="sim_signals", value=missing[0])
    if compare_as not in ("simulation", "measurement"):
        raise InputError("must be simulation or measurement", field="compare_as", value=compare_as)
    sim_q = {n: (sim_quantities or {}).get(n) for n in names}
    meas_q = {n: (meas_quantities or {}).get(n) for n in names}
    known = {n: sim_q[n] or meas_q[n] for n in names}
    for n in names:  # a channel of unknown quantity on both sides is only band-limited
        sim_q[n] = sim_q[n] or meas_q[n] or "velocity"
        meas_q[n] = meas_q[n] or sim_q[n]
    quantities = {n: sim_q[n] if compare_as == "simulation" else meas_q[n] for n in names}
    reported = {n: quantities[n] if known[n] else None for n in names}

    sim_time_s, meas_time_s = np.asarray(sim_time_s, float), np.asarray(meas_time_s, float)
    sim_rate, meas_rate = _rate_of(sim_time_s, "simulation"), _rate_of(meas_time_s, "measurement")
    rate = float(rate_hz) if rate_hz is not None else float(f"{meas_rate:.9g}")  # 2000.0000000000032 -> 2000
    band = check_band(band_hz, rate, taper_octaves)

    def prepare(time_s, signals, own_q, in_rate, source):
        x = _stack(signals, names, time_s.size, source)
        x = resample(x, in_rate, rate, axis=-1)
        out = np.empty_like(x)
        for q_from in set(own_q.values()):  # one FFT pass per distinct conversion
            for q_to in set(quantities.values()):
                rows = [i for i, n in enumerate(names) if own_q[n] == q_from and quantities[n] == q_to]
                if rows:
                    out[rows] = convert_quantity(x[rows], rate, q_from, q_to, band, taper_octaves=taper_octaves)
        return out

    s = prepare(sim_time_s, sim_signals, sim_q, sim_rate, "simulation")
    m = prepare(meas_time_s, meas_signals, meas_q, meas_rate, "measurement")
    ns, nm = s.shape[1], m.shape[1]
    start_offset = float(meas_time_s[0] - sim_time_s[0])  # shift of lag 0

    norms = np.linalg.norm(s, axis=1) * np.linalg.norm(m, axis=1)
    if (norms == 0).any():
        dead = names[int(np.argmax(norms == 0))]
        raise InputError("is zero in the band after band-limiting: nothing to align", field=dead,
                         value=band)
    lags = correlation_lags(nm, ns)  # c[lag] = sum_n m[n + lag] s[n]
    c = sum(correlate(m[k], s[k], mode="full", method="fft") / norms[k] for k in range(len(names))) / len(names)
    expected = start_offset if expected_shift_s is None else float(expected_shift_s)
    centre = (expected - start_offset) * rate
    half_overlap = min(ns, nm) // 2
    allowed = (lags >= -(ns - half_overlap)) & (lags <= nm - half_overlap)
    if max_shift_s is not None:
        if not max_shift_s >= 0:
            raise InputError("must be >= 0", field="max_shift_s", value=max_shift_s)
        allowed &= np.abs(lags - centre) <= max_shift_s * rate + 1e-9
    if not allowed.any():
        raise InputError("leaves no shift at which the records overlap by half the shorter one",
                         field="max_shift_s", value=max_shift_s)
    candidates = np.flatnonzero(allowed)
    i = candidates[np.argmax(c[candidates])]
    at_bound = i in (candidates[0], candidates[-1])
    delta = 0.0
    if not at_bound:
        y0, y1, y2 = c[i - 1], c[i], c[i + 1]
        curvature = y0 - 2.0 * y1 + y2
        if curvature < 0:
            delta = float(np.clip(0.5 * (y0 - y2) / curvature, -0.5, 0.5))
    lag = int(lags[i])
    shift_s = start_offset + (lag + delta) / rate

    # measurement onto the simulation's grid: meas index = sim index + lag + delta
    m_shifted = fractional_shift(m, delta, axis=-1)
    first = max(0, -lag)
    last = min(ns, nm - lag)  # exclusive
    if delta > 0:  # the last measured sample would need a value past the record's end
        last = min(last, nm - lag - 1)
    elif delta < 0:
        first = max(first, 1 - lag)
    sim_cut = s[:, first:last]
    meas_cut = m_shifted[:, first + lag:last + lag]
    time_s = sim_time_s[0] + np.arange(first, last) / rate
    dots = np.einsum("ij,ij->i", sim_cut, meas_cut)
    denom = np.linalg.norm(sim_cut, axis=1) * np.linalg.norm(meas_cut, axis=1)
    by_channel = {n: float(dots[k] / denom[k]) if denom[k] > 0 else 0.0 for k, n in enumerate(names)}
    return Aligned(time_s=time_s, sim={n: sim_cut[k] for k, n in enumerate(names)},
                   meas={n: meas_cut[k] for k, n in enumerate(names)}, quantities=reported,
                   shift_s=float(shift_s), correlation=float(np.mean(list(by_channel.values()))),
                   correlation_by_channel=by_channel, rate_hz=rate, band_hz=band, shift_at_bound=bool(at_bound))


def align_run(run: Run, sim_time_s: np.ndarray, sim_signals: Mapping[str, np.ndarray], *,
              sim_quantities: Mapping[str, str] | None = None, **options) -> Aligned:
    """:func:`align` for a measured :class:`~urva_exudyn.measurement.Run`: the measured quantities
    come from its sensors; ``sim_quantities`` defaults to the same (the model output the
    sensor's quantity).

    Parameters
    ----------
    run : Run
        The measured run (time axis in s, signals, sensors with their quantities).
    sim_time_s : numpy.ndarray
        The simulation's uniform time axis, s.
    sim_signals : mapping of str to numpy.ndarray
        Channel name -> simulated samples (m, m/s or m/s^2).
    sim_quantities : mapping of str to str, optional
        Channel name -> the simulated quantity (default: the sensors').
    **options
        Further keyword arguments of :func:`align` (``compare_as``, ``rate_hz``, ``band_hz``,
        ``taper_octaves``, ``max_shift_s``, ``expected_shift_s``).

    Returns
    -------
    Aligned
        Both records on the overlap, with the shift and the correlations.

    Raises
    ------
    InputError
        As :func:`align`.
    """
    meas_q = {s.name: s.quantity for s in run.sensors}
    return align(sim_time_s, sim_signals, run.time_s, run.signals, sim_quantities=sim_quantities or meas_q,
                 meas_quantities=meas_q, **options)
