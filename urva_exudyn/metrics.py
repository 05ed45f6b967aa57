"""Standard vibration indicators of a ground channel (DIN 4150-2, ISO 2631, FTA): bands, levels, summary.

Everything here is a small pure numpy/scipy function over uniformly sampled
records; signals may be 1D (one channel) or N-D with time along the **last**
axis (e.g. channels x time), and every function is vectorised over the leading
axes.  SI units in and out unless a name says otherwise.  :func:`indicators`
gives every scalar indicator of a channel; the time-domain ones (PPV, running
r.m.s., KB_F, Wm, VDV) are computed by :mod:`urva_exudyn.time_indicators`.

Standards and formulas
----------------------
* **One-third-octave bands**, IEC 61260-1:2014 base-10 system: exact mid-band
  frequencies ``f_m = 10**(n/10)`` Hz (n integer; n = 0..24 is 1-250 Hz),
  band edges ``f_m * 10**(+-1/20)``, nominal labels 1, 1.25, 1.6, 2, 2.5,
  3.15, 4, 5, 6.3, 8 x 10^k.  The band filter is an **ideal (brick-wall)
  band-pass applied in the frequency domain** (FFT of the zero-padded record,
  bins with ``f_lower <= f < f_upper``), not an IEC class-1 filter: the ideal
  bands partition the spectrum exactly, so band energies add up to the total
  energy (Parseval) and a short transient record has no filter start-up
  transient; the price is that a tone close to a band edge is assigned wholly
  to one band where a class filter would share it.
* **Levels**: ``L = 20 log10(v_rms / v_ref)``: velocity in dB re 1e-9 m/s
  (ISO 1683), FTA VdB re 1 micro-inch/s = 2.54e-8 m/s (FTA Transit Noise and
  Vibration Impact Assessment Manual), acceleration in dB re 1e-6 m/s^2.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft as sp_fft

from .errors import InputError
from .record_checks import record_on_axis, uniform_time_axis, window_samples
from .time_indicators import (KB_TAU_S, kb_f, peak_particle_velocity, running_mean_square, running_rms,
                              vibration_dose_value, wm_weighted_acceleration)

__all__ = [
    "V_REF_DB_M_S", "V_REF_VDB_M_S", "A_REF_DB_M_S2", "ThirdOctaveBands", "ThirdOctaveSpectrum",
    "level_db", "velocity_level_db", "velocity_level_vdb", "acceleration_level_db", "third_octave_bands",
    "third_octave_spectrum", "indicators",
]

#: Reference velocity of dB levels, ISO 1683 (m/s).
V_REF_DB_M_S = 1e-9
#: Reference velocity of FTA VdB: 1 micro-inch/s (m/s).
V_REF_VDB_M_S = 2.54e-8
#: Reference acceleration of dB levels, ISO 1683 (m/s^2).
A_REF_DB_M_S2 = 1e-6

_NOMINAL_MANTISSA = (1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)


# --------------------------------------------------------------------------- results

@dataclass(frozen=True)
class ThirdOctaveBands:
    """IEC 61260-1 base-10 one-third-octave bands: index n, exact f_m = 10^(n/10).

    Attributes
    ----------
    index : numpy.ndarray of int
        The band numbers n.
    centre_hz : numpy.ndarray
        Exact mid-band frequencies 10^(n/10), in Hz.
    nominal_hz : numpy.ndarray
        Nominal labels (1, 1.25, 1.6, ... x 10^k), in Hz.
    lower_hz, upper_hz : numpy.ndarray
        Band edges 10^((n -+ 1/2)/10), in Hz.
    """

    index: np.ndarray
    centre_hz: np.ndarray
    nominal_hz: np.ndarray
    lower_hz: np.ndarray
    upper_hz: np.ndarray


@dataclass(frozen=True)
class ThirdOctaveSpectrum:
    """Band mean squares of a signal (unit^2), shape (..., bands).

    ``mean_square`` is the mean square of the band-filtered signal over the
    whole record (``window_s`` None: energy-equivalent, Leq) or the maximum of
    its running mean square over ``window_s`` (Lmax).

    Attributes
    ----------
    bands : ThirdOctaveBands
        The bands.
    mean_square : numpy.ndarray
        Band mean squares, shape (..., bands), in the signal's unit squared.
    window_s : float or None
        The running window, in s (None: over the whole record).
    centre_hz, nominal_hz : numpy.ndarray
        The bands' exact and nominal centres, in Hz.
    rms : numpy.ndarray
        ``sqrt(mean_square)``, in the signal's unit.
    """

    bands: ThirdOctaveBands
    mean_square: np.ndarray
    window_s: float | None

    @property
    def centre_hz(self) -> np.ndarray:
        """Exact mid-band frequencies, in Hz."""
        return self.bands.centre_hz

    @property
    def nominal_hz(self) -> np.ndarray:
        """Nominal mid-band labels, in Hz."""
        return self.bands.nominal_hz

    @property
    def rms(self) -> np.ndarray:
        """Band r.m.s. values, in the signal's unit."""
        return np.sqrt(self.mean_square)

    def level_db(self, reference: float) -> np.ndarray:
        """Band levels 20 log10(rms / reference) in dB (-inf for an empty band).

        Parameters
        ----------
        reference : float
            The reference r.m.s., in the signal's unit (e.g.
            :data:`V_REF_DB_M_S` = 1e-9 m/s for a velocity).

        Returns
        -------
        numpy.ndarray
            Levels in dB, shape (..., bands).
        """
        return level_db(self.rms, reference)


# --------------------------------------------------------------------------- levels

def level_db(rms, reference: float) -> np.ndarray:
    """Level ``20 log10(rms / reference)`` in dB; -inf where rms is 0.

    Parameters
    ----------
    rms : array_like
        r.m.s. values, in any unit.
    reference : float
        The reference value, in the same unit.

    Returns
    -------
    numpy.ndarray
        Levels in dB.
    """
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(np.asarray(rms, dtype=float) / reference)


def velocity_level_db(rms_m_s) -> np.ndarray:
    """Velocity level in dB re 1e-9 m/s (ISO 1683).

    Parameters
    ----------
    rms_m_s : array_like
        r.m.s. velocity, in m/s.

    Returns
    -------
    numpy.ndarray
        Levels in dB re 1e-9 m/s.
    """
    return level_db(rms_m_s, V_REF_DB_M_S)


def velocity_level_vdb(rms_m_s) -> np.ndarray:
    """FTA velocity level in VdB re 1 micro-inch/s = 2.54e-8 m/s.

    ``VdB = dB(re 1e-9 m/s) - 20 log10(25.4) = dB - 28.10``.

    Parameters
    ----------
    rms_m_s : array_like
        r.m.s. velocity, in m/s.

    Returns
    -------
    numpy.ndarray
        Levels in VdB.
    """
    return level_db(rms_m_s, V_REF_VDB_M_S)


def acceleration_level_db(rms_m_s2) -> np.ndarray:
    """Acceleration level in dB re 1e-6 m/s^2 (ISO 1683).

    Parameters
    ----------
    rms_m_s2 : array_like
        r.m.s. acceleration, in m/s^2.

    Returns
    -------
    numpy.ndarray
        Levels in dB re 1e-6 m/s^2.
    """
    return level_db(rms_m_s2, A_REF_DB_M_S2)


# --------------------------------------------------------------------------- bands

def third_octave_bands(f_min_hz: float = 1.0, f_max_hz: float = 250.0) -> ThirdOctaveBands:
    """IEC 61260-1 base-10 one-third-octave bands whose nominal centres span [f_min, f_max].

    Band n has the exact mid-band frequency ``f_m = 10**(n/10)`` Hz and edges
    ``10**((n -+ 1/2)/10)``, so adjacent bands share their edges exactly.
    The band numbers run from round(10 log10 f_min) to round(10 log10 f_max).

    Parameters
    ----------
    f_min_hz : float, optional
        Lowest nominal centre, in Hz (> 0).
    f_max_hz : float, optional
        Highest nominal centre, in Hz (>= ``f_min_hz``).

    Returns
    -------
    ThirdOctaveBands
        The bands, lowest first.

    Raises
    ------
    InputError
        When ``f_min_hz`` is not a positive finite frequency or ``f_max_hz``
        is below it.
    """
    if not (np.isfinite(f_min_hz) and f_min_hz > 0):
        raise InputError("must be a positive frequency in Hz", field="f_min_hz", value=f_min_hz)
    if not (np.isfinite(f_max_hz) and f_max_hz >= f_min_hz):
        raise InputError(f"must be a frequency >= f_min_hz = {f_min_hz!r}", field="f_max_hz",
                         value=f_max_hz)
    n = np.arange(int(round(10 * np.log10(f_min_hz))), int(round(10 * np.log10(f_max_hz))) + 1)
    centre = 10.0 ** (n / 10.0)
    mantissa = np.array(_NOMINAL_MANTISSA)[np.mod(n, 10)]
    nominal = mantissa * 10.0 ** np.floor_divide(n, 10).astype(float)
    edges = 10.0 ** ((np.append(n, n[-1] + 1) - 0.5) / 10.0)
    return ThirdOctaveBands(index=n, centre_hz=centre, nominal_hz=nominal,
                            lower_hz=edges[:-1], upper_hz=edges[1:])


def _padded_length(n: int, dt: float, bands: ThirdOctaveBands, zero_pad: bool) -> int:
    if not zero_pad:
        return n
    # at least 4 x the record and 8 FFT bins in the narrowest (lowest) band
    df = np.min(bands.upper_hz - bands.lower_hz) / 8.0
    return sp_fft.next_fast_len(max(4 * n, int(np.ceil(1.0 / (df * dt)))), real=True)


def third_octave_spectrum(time_s, signal, *, f_min_hz: float = 1.0, f_max_hz: float = 250.0,
                          zero_pad: bool = True, window_s: float | None = None,
                          name: str = "signal") -> ThirdOctaveSpectrum:
    """One-third-octave band mean squares of any channel (velocity, acceleration, force...).

    Ideal FFT-domain band-pass (see module docstring).  With ``zero_pad`` the
    record is padded with zeros to at least 4 times its length and so that
    the narrowest band holds >= 8 FFT bins: the bin sums then approximate the
    band integrals of the record's continuous spectrum, the signal being
    zero outside the record (right for a pass-by that starts and ends at
    rest; a steady tone cut by the record leaks about
    ``1/(pi^2 T) (1/(2 d_lo) + 1/(2 d_hi))`` of its energy out of its band,
    d the distances to the band edges); without it the record is treated
    as one period of a periodic signal (exact for tones with whole periods in
    the record).  Band energies are normalised by the **record** duration:
    ``mean_square[b] = (1/n) sum_{k in b} w_k |X_k|^2 / N_fft`` (w_k = 2 for
    the one-sided bins, 1 for DC and Nyquist), so that summed over all bins
    they give ``mean(x^2)`` (Parseval).  With ``window_s`` the result is
    instead the maximum over time of the running mean square (window
    ``window_s``) of each band signal (needs the band signals: memory
    ``bands x N_fft`` per channel).

    Bands must lie below the Nyquist frequency; the lowest bands are only
    meaningful for records longer than about 1/bandwidth (4.3 s at 1 Hz).

    Parameters
    ----------
    time_s : array_like
        Sample times, 1D, strictly increasing and uniform (steps within 1e-4
        of dt), in s.
    signal : array_like
        The record, time along the last axis (..., n), in any unit.
    f_min_hz, f_max_hz : float, optional
        Lowest and highest nominal band centre, in Hz (see :func:`third_octave_bands`).
    zero_pad : bool, optional
        Pad with zeros (a transient record) rather than treat the record as
        periodic.
    window_s : float, optional
        Running window for the maximum mean square (Lmax), in s; None for the
        energy-equivalent mean square over the whole record.
    name : str, optional
        The signal's name in error messages.

    Returns
    -------
    ThirdOctaveSpectrum
        Band mean squares, shape (..., bands), in the signal's unit squared.

    Raises
    ------
    InputError
        When ``time_s`` is not a 1D, finite, strictly increasing, uniform
        axis of at least 2 samples, or the signal's last axis does not match
        it or holds NaN or inf; when the highest band reaches above the
        Nyquist frequency; when ``window_s`` is not between one time step and
        the record length.
    """
    t, dt = uniform_time_axis(time_s)
    x = record_on_axis(signal, t.size, name)
    bands = third_octave_bands(f_min_hz, f_max_hz)
    nyquist = 0.5 / dt
    if bands.upper_hz[-1] > nyquist * (1 + 1e-12):
        raise InputError(f"band {bands.nominal_hz[-1]:g} Hz reaches {bands.upper_hz[-1]:.4g} Hz, "
                         f"above the Nyquist frequency {nyquist:.4g} Hz of time_s; lower "
                         "f_max_hz or sample faster", field="f_max_hz", value=f_max_hz)
    n = t.size
    n_fft = _padded_length(n, dt, bands, zero_pad)
    spec = sp_fft.rfft(x, n=n_fft, axis=-1)
    freq = np.fft.rfftfreq(n_fft, dt)
    edges = np.append(bands.lower_hz, bands.upper_hz[-1])
    idx = np.searchsorted(freq, edges, side="left")      # bins with lower <= f < upper
    if window_s is None:
        weight = np.full(freq.size, 2.0)
        weight[0] = 1.0
        if n_fft % 2 == 0:
            weight[-1] = 1.0
        energy = weight * np.abs(spec) ** 2 / n_fft       # sum over bins = sum(x_padded^2)
        cum = np.concatenate([np.zeros(x.shape[:-1] + (1,)), np.cumsum(energy, axis=-1)], axis=-1)
        mean_square = np.diff(cum[..., idx], axis=-1) / n
        return ThirdOctaveSpectrum(bands=bands, mean_square=mean_square, window_s=None)
    m = window_samples(window_s, dt, n)
    member = (np.arange(freq.size) >= idx[:-1, None]) & (np.arange(freq.size) < idx[1:, None])
    band_signals = sp_fft.irfft(spec[..., None, :] * member, n=n_fft, axis=-1)[..., :n]
    ms = running_mean_square(band_signals, m)
    return ThirdOctaveSpectrum(bands=bands, mean_square=ms.max(axis=-1), window_s=float(window_s))


# --------------------------------------------------------------------------- summary

def _jsonable(value: np.ndarray):
    value = np.asarray(value, dtype=float)
    return float(value) if value.ndim == 0 else value.tolist()


def indicators(time_s, velocity_m_s, *, window_s: float = 1.0, f_min_hz: float = 1.0,
               f_max_hz: float = 250.0) -> dict:
    """All scalar indicators of one ground-velocity channel (or of each row of channels x time).

    Parameters
    ----------
    time_s : array_like
        Sample times, 1D, strictly increasing and uniform (steps within 1e-4
        of dt), in s.
    velocity_m_s : array_like
        Ground velocity, 1D (n,) or channels x time (c, n), in m/s.
    window_s : float, optional
        Running r.m.s. window, in s.
    f_min_hz, f_max_hz : float, optional
        Lowest and highest nominal one-third-octave centre, in Hz.

    Returns
    -------
    dict
        JSON-ready (floats; lists per channel for 2D input, per band for
        spectra; -inf levels become null in write_json), with these keys:

        - ``ppv_m_s``: peak particle velocity;
        - ``rms_max_m_s``, ``rms_max_db_re_1e_9_m_s``, ``rms_max_vdb``: maximum of
          the linear running r.m.s. over ``window_s`` (1 s) and its levels;
        - ``kb_f_max_m_s`` and ``kb_f_max`` (DIN 4150-2 dimensionless KB = mm/s);
        - ``wm_weighted_acc_rms_max_m_s2``: maximum running r.m.s. over
          ``window_s`` (the MTVV for 1 s) of the Wm-weighted acceleration, the
          acceleration obtained from the velocity by **spectral
          differentiation**; ``wm_weighted_acc_rms_m_s2``: its r.m.s. over the
          record; ``vdv_m_s1_75``: its VDV over the record;
        - ``third_octave_centre_hz`` (exact), ``third_octave_nominal_hz``,
          ``third_octave_level_db_re_1e_9_m_s`` and ``third_octave_vdb``:
          energy-equivalent band levels over the whole record (zero-padded ideal
          bands, :func:`third_octave_spectrum`);
        - ``rms_window_s``, ``kb_tau_s``: the settings used.

    Raises
    ------
    InputError
        When ``time_s`` is not a 1D, finite, strictly increasing, uniform
        axis of at least 2 samples, or the signal's last axis does not match
        it or holds NaN or inf; when the highest band reaches above the
        Nyquist frequency; when ``window_s`` is not between one time step and
        the record length.
    """
    t, _ = uniform_time_axis(time_s)
    v = record_on_axis(velocity_m_s, t.size, "velocity_m_s")
    run = running_rms(t, v, window_s, name="velocity_m_s")
    kb = kb_f(t, v)
    a_w = wm_weighted_acceleration(t, v, quantity="velocity")
    run_aw = running_rms(t, a_w, window_s, name="velocity_m_s")
    spectrum = third_octave_spectrum(t, v, f_min_hz=f_min_hz, f_max_hz=f_max_hz,
                                     name="velocity_m_s")
    return {
        "ppv_m_s": _jsonable(peak_particle_velocity(v)),
        "rms_max_m_s": _jsonable(run.maximum),
        "rms_max_db_re_1e_9_m_s": _jsonable(velocity_level_db(run.maximum)),
        "rms_max_vdb": _jsonable(velocity_level_vdb(run.maximum)),
        "kb_f_max_m_s": _jsonable(kb.kb_f_max),
        "kb_f_max": _jsonable(1000.0 * kb.kb_f_max),
        "wm_weighted_acc_rms_max_m_s2": _jsonable(run_aw.maximum),
        "wm_weighted_acc_rms_m_s2": _jsonable(np.sqrt(np.mean(a_w ** 2, axis=-1))),
        "vdv_m_s1_75": _jsonable(vibration_dose_value(t, a_w, name="velocity_m_s")),
        "third_octave_centre_hz": spectrum.centre_hz.tolist(),
        "third_octave_nominal_hz": spectrum.nominal_hz.tolist(),
        "third_octave_level_db_re_1e_9_m_s": spectrum.level_db(V_REF_DB_M_S).tolist(),
        "third_octave_vdb": spectrum.level_db(V_REF_VDB_M_S).tolist(),
        "rms_window_s": float(window_s),
        "kb_tau_s": KB_TAU_S,
    }
