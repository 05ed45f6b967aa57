"""Time-domain vibration indicators of a record: PPV, running r.m.s., KB_F, Wm weighting, VDV.

Small pure numpy/scipy functions over uniformly sampled records; signals may
be 1D (one channel) or N-D with time along the **last** axis (e.g. channels x
time), and every function is vectorised over the leading axes.  SI units in
and out unless a name says otherwise; every record is checked by
:mod:`urva_exudyn.record_checks`.  One-third-octave bands, levels and the
summary of a ground channel (:func:`urva_exudyn.metrics.indicators`) are in
:mod:`urva_exudyn.metrics`.

Standards and formulas
----------------------
* **PPV**: ``max_t |v(t)|``.
* **Running r.m.s.** (ISO 2631-1:1997 6.3.1, linear integration):
  ``a(t0) = sqrt(1/tau * integral_{t0-tau}^{t0} a(t)^2 dt)``, tau = 1 s by
  default; its maximum is the MTVV.
* **DIN 4150-2:1999 KB_F(t)**: velocity weighted with the first-order
  high-pass ``H_KB(s) = s / (s + 2 pi f0)``, ``|H_KB| = 1/sqrt(1+(f0/f)^2)``,
  f0 = 5.6 Hz, then the exponential ("Fast") running r.m.s.
  ``KB_F(t) = sqrt(1/tau * integral_0^t exp(-(t-xi)/tau) KB(xi)^2 dxi)``,
  tau = 0.125 s; KB_Fmax is its maximum.  DIN 4150-2 states KB as a
  dimensionless number equal to the velocity in mm/s.
* **ISO 2631-2:2003 / ISO 8041:2005 weighting Wm** (any direction, people in
  buildings): ``Wm(s) = H_h(s) H_l(s) H_t(s)`` with the band-limiting
  high-pass ``s^2/(s^2 + w1 s/Q1 + w1^2)`` and low-pass
  ``w2^2/(s^2 + w2 s/Q2 + w2^2)`` (f1 = 10^-0.1 Hz, f2 = 100 Hz,
  Q1 = Q2 = 1/sqrt 2; nominal band 1-80 Hz) and the acceleration-velocity
  transition ``(1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)`` with
  f3 = f4 = 1/(0.028 * 2 pi) = 5.684 Hz, Q4 = 0.5; no upward step, K = 1.
* **VDV** (ISO 2631-1:1997 6.3.2): ``(integral a_w(t)^4 dt)^(1/4)`` in
  m/s^1.75.

Analog weightings (KB, Wm) are applied **in the frequency domain**: the record
is zero-padded by enough time for the slowest pole to decay (exp(-25)), the
complex analog transfer function ``H(j 2 pi f)`` multiplies its FFT, and the
first ``n`` samples of the inverse FFT are kept.  That is causal filtering
from rest (the signal is taken as zero before the record, as for a meter
switched on in quiet), with the exact analog magnitude and phase at every
frequency up to Nyquist -- no bilinear frequency warping.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft as sp_fft
from scipy.signal import lfilter

from .errors import InputError
from .record_checks import record_on_axis, uniform_time_axis, window_samples

__all__ = [
    "KB_F0_HZ", "KB_TAU_S", "WM_F1_HZ", "WM_F2_HZ", "WM_Q1", "WM_Q2", "WM_F3_HZ", "WM_F4_HZ", "WM_Q4",
    "RunningRms", "KbF", "running_mean_square", "peak_particle_velocity", "running_rms", "exponential_rms",
    "vibration_dose_value", "kb_weighting", "wm_weighting", "kb_weighted_velocity", "kb_f", "wm_weighted_acceleration",
]

#: DIN 4150-2 KB weighting corner frequency (Hz) and "Fast" time constant (s).
KB_F0_HZ = 5.6
KB_TAU_S = 0.125

#: ISO 8041:2005 Table (ISO 2631-2:2003 Annex A) parameters of weighting Wm.
WM_F1_HZ = 10.0 ** -0.1
WM_F2_HZ = 100.0
WM_Q1 = 1.0 / np.sqrt(2.0)
WM_Q2 = 1.0 / np.sqrt(2.0)
WM_F3_HZ = 1.0 / (0.028 * 2.0 * np.pi)
WM_F4_HZ = 1.0 / (0.028 * 2.0 * np.pi)
WM_Q4 = 0.5
_SETTLE_DECAYS = 25.0                    # padding: slowest pole decays by exp(-25)


# --------------------------------------------------------------------------- results

@dataclass(frozen=True)
class RunningRms:
    """A running r.m.s. ``rms`` (..., m) at ``time_s`` (m,), and its maximum (...).

    Attributes
    ----------
    time_s : numpy.ndarray
        The end time of each window, in s.
    rms : numpy.ndarray
        The running r.m.s., shape (..., m), in the signal's unit.
    maximum : numpy.ndarray
        Its maximum over time (the MTVV for a weighted acceleration), shape (...).
    window_s : float
        The window length, in s.
    """

    time_s: np.ndarray
    rms: np.ndarray
    maximum: np.ndarray
    window_s: float


@dataclass(frozen=True)
class KbF:
    """DIN 4150-2 KB_F(t) (input units, e.g. m/s) at ``time_s``, and KB_Fmax.

    Attributes
    ----------
    time_s : numpy.ndarray
        The sample times, in s.
    kb_f : numpy.ndarray
        KB_F(t), shape (..., n), in the velocity's unit.
    kb_f_max : numpy.ndarray
        KB_Fmax, the maximum of KB_F(t), shape (...).
    weighted_velocity : numpy.ndarray
        The KB-weighted velocity KB(t), shape (..., n).
    """

    time_s: np.ndarray
    kb_f: np.ndarray
    kb_f_max: np.ndarray
    weighted_velocity: np.ndarray


# --------------------------------------------------------------------------- time statistics

def peak_particle_velocity(velocity_m_s) -> np.ndarray:
    """PPV = max_t |v(t)| along the last axis (m/s).

    Parameters
    ----------
    velocity_m_s : array_like
        Velocity record, time along the last axis (..., n), in m/s.

    Returns
    -------
    numpy.ndarray
        The peak particle velocity, shape (...), in m/s.

    Raises
    ------
    InputError
        When the record is empty or holds NaN or inf.
    """
    v = np.asarray(velocity_m_s, dtype=float)
    if v.ndim == 0 or v.shape[-1] == 0:
        raise InputError("must be a non-empty array with time along the last axis",
                         field="velocity_m_s")
    if not np.all(np.isfinite(v)):
        raise InputError("is not finite (NaN or inf)", field="velocity_m_s")
    return np.max(np.abs(v), axis=-1)


def running_mean_square(x: np.ndarray, m: int) -> np.ndarray:
    """Mean of x^2 over the m samples ending at each sample m-1..n-1 (cumulative sums).

    Parameters
    ----------
    x : numpy.ndarray
        The record, time along the last axis (..., n), in any unit.
    m : int
        The window, in samples (1 <= m <= n).

    Returns
    -------
    numpy.ndarray
        The running mean square, shape (..., n - m + 1), in the unit squared.
    """
    cum = np.cumsum(np.square(x), axis=-1)
    cum = np.concatenate([np.zeros(x.shape[:-1] + (1,)), cum], axis=-1)
    return np.maximum(cum[..., m:] - cum[..., :-m], 0.0) / m


def running_rms(time_s, signal, window_s: float = 1.0, *, name: str = "signal") -> RunningRms:
    """Linear running r.m.s. (ISO 2631-1:1997 6.3.1, rectangle rule) and its maximum.

    ``rms[k] = sqrt(mean(x[k : k+m]^2))`` with ``m = round(window_s / dt)``
    samples, reported at the window's end time ``t[k+m-1]``; only windows that
    lie wholly inside the record (the record must be at least one window long).

    Parameters
    ----------
    time_s : array_like
        Sample times, 1D, strictly increasing and uniform (steps within 1e-4
        of dt), in s.
    signal : array_like
        The record, time along the last axis (..., n), in any unit.
    window_s : float, optional
        Window length, in s (1 s: ISO 2631-1's MTVV).
    name : str, optional
        The signal's name in error messages.

    Returns
    -------
    RunningRms
        The running r.m.s. at each window's end time, and its maximum.

    Raises
    ------
    InputError
        When ``time_s`` is not a 1D, finite, strictly increasing, uniform
        axis of at least 2 samples, or the signal's last axis does not match
        it or holds NaN or inf; when ``window_s`` is not
        between one time step and the record length.
    """
    t, dt = uniform_time_axis(time_s)
    x = record_on_axis(signal, t.size, name)
    m = window_samples(window_s, dt, t.size)
    rms = np.sqrt(running_mean_square(x, m))
    return RunningRms(time_s=t[m - 1:], rms=rms, maximum=rms.max(axis=-1), window_s=float(window_s))


def exponential_rms(time_s, signal, tau_s: float, *, name: str = "signal") -> np.ndarray:
    """Exponentially time-weighted r.m.s. (IEC 61672-1 / DIN 4150-2 "F" with tau = 0.125 s).

    ``y(t) = sqrt(1/tau * integral_0^t exp(-(t-xi)/tau) x(xi)^2 dxi)``, from
    rest at the first sample.  The recursion is the exact solution of
    ``tau y2' + y2 = x^2`` for x^2 linear between samples:
    ``y2[k] = a y2[k-1] + b0 x2[k] + b1 x2[k-1]``, ``a = exp(-dt/tau)``,
    ``b0 = 1 - (1-a) tau/dt``, ``b1 = (1-a) tau/dt - a``.

    Parameters
    ----------
    time_s : array_like
        Sample times, 1D, strictly increasing and uniform (steps within 1e-4
        of dt), in s.
    signal : array_like
        The record, time along the last axis (..., n), in any unit.
    tau_s : float
        Time constant, in s (> 0).
    name : str, optional
        The signal's name in error messages.

    Returns
    -------
    numpy.ndarray
        y(t), shape (..., n), in the signal's unit.

    Raises
    ------
    InputError
        When ``time_s`` is not a 1D, finite, strictly increasing, uniform
        axis of at least 2 samples, or the signal's last axis does not match
        it or holds NaN or inf; when ``tau_s`` is not a
        positive finite number.
    """
    t, dt = uniform_time_axis(time_s)
    x = record_on_axis(signal, t.size, name)
    if not (np.isfinite(tau_s) and tau_s > 0):
        raise InputError("must be a positive time constant in s", field="tau_s", value=tau_s)
    h = dt / tau_s
    a = np.exp(-h)
    b0 = 1.0 - (1.0 - a) / h
    b1 = (1.0 - a) / h - a
    y2 = lfilter([b0, b1], [1.0, -a], np.square(x), axis=-1)
    return np.sqrt(np.maximum(y2, 0.0))


def vibration_dose_value(time_s, weighted_acceleration_m_s2, *,
                         name: str = "weighted_acceleration_m_s2") -> np.ndarray:
    """VDV = (integral a_w(t)^4 dt)^(1/4) in m/s^1.75 (ISO 2631-1:1997 6.3.2; rectangle rule).

    Parameters
    ----------
    time_s : array_like
        Sample times, 1D, strictly increasing and uniform (steps within 1e-4
        of dt), in s.
    weighted_acceleration_m_s2 : array_like
        Frequency-weighted acceleration a_w(t), time along the last axis
        (..., n), in m/s^2.
    name : str, optional
        The signal's name in error messages.

    Returns
    -------
    numpy.ndarray
        The vibration dose value, shape (...), in m/s^1.75.

    Raises
    ------
    InputError
        When ``time_s`` is not a 1D, finite, strictly increasing, uniform
        axis of at least 2 samples, or the signal's last axis does not match
        it or holds NaN or inf.
    """
    t, dt = uniform_time_axis(time_s)
    a = record_on_axis(weighted_acceleration_m_s2, t.size, name)
    return (np.sum(a ** 4, axis=-1) * dt) ** 0.25


# --------------------------------------------------------------------------- weightings

def kb_weighting(frequency_hz) -> np.ndarray:
    """DIN 4150-2 KB weighting ``H(j w) = j w / (j w + 2 pi f0)``, f0 = 5.6 Hz.

    Its magnitude is ``1/sqrt(1 + (f0/f)^2)``.

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies, in Hz.

    Returns
    -------
    numpy.ndarray of complex
        H_KB at each frequency (dimensionless).
    """
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
    return s / (s + 2.0 * np.pi * KB_F0_HZ)


def wm_weighting(frequency_hz) -> np.ndarray:
    """ISO 2631-2:2003 / ISO 8041:2005 weighting Wm(j w) (acceleration in, weighted acceleration out).

    ``H_h H_l H_t`` with the constants ``WM_*`` of this module (see module
    docstring); |Wm| is 0.833 at 1 Hz, 0.582 at 7.94 Hz, 0.0604 at 79.4 Hz.

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies, in Hz.

    Returns
    -------
    numpy.ndarray of complex
        Wm at each frequency (dimensionless: acceleration to weighted acceleration).
    """
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
    w1, w2 = 2 * np.pi * WM_F1_HZ, 2 * np.pi * WM_F2_HZ
    w3, w4 = 2 * np.pi * WM_F3_HZ, 2 * np.pi * WM_F4_HZ
    high = s ** 2 / (s ** 2 + w1 * s / WM_Q1 + w1 ** 2)
    low = w2 ** 2 / (s ** 2 + w2 * s / WM_Q2 + w2 ** 2)
    transition = (1 + s / w3) / (1 + s / (WM_Q4 * w4) + s ** 2 / w4 ** 2)
    return high * low * transition


def _wm_slowest_decay_rate() -> float:
    """Slowest pole decay rate (1/s) of Wm: the band-limiting high-pass, zeta w1."""
    return 2 * np.pi * WM_F1_HZ / (2 * WM_Q1)


def _apply_transfer(x: np.ndarray, dt: float, transfer, settle_s: float) -> np.ndarray:
    """Causal filtering from rest by ``transfer(f_hz)`` in the frequency domain (zero-padded)."""
    n = x.shape[-1]
    n_fft = sp_fft.next_fast_len(n + int(np.ceil(settle_s / dt)), real=True)
    spec = sp_fft.rfft(x, n=n_fft, axis=-1)
    h = transfer(np.fft.rfftfreq(n_fft, dt))
    return sp_fft.irfft(spec * h, n=n_fft, axis=-1)[..., :n]


def kb_weighted_velocity(time_s, velocity_m_s) -> np.ndarray:
    """Velocity weighted with the DIN 4150-2 KB high-pass (same unit as the input).

    Causal filtering from rest by :func:`kb_weighting` in the frequency
    domain (see the module docstring).

    Parameters
    ----------
    time_s : array_like
        Sample times, 1D, strictly increasing and uniform (steps within 1e-4
        of dt), in s.
    velocity_m_s : array_like
        Velocity record, time along the last axis (..., n), in m/s.

    Returns
    -------
    numpy.ndarray
        KB(t), shape (..., n), in m/s.

    Raises
    ------
    InputError
        When ``time_s`` is not a 1D, finite, strictly increasing, uniform
        axis of at least 2 samples, or the signal's last axis does not match
        it or holds NaN or inf.
    """
    t, dt = uniform_time_axis(time_s)
    v = record_on_axis(velocity_m_s, t.size, "velocity_m_s")
    return _apply_transfer(v, dt, kb_weighting, _SETTLE_DECAYS / (2 * np.pi * KB_F0_HZ))


def kb_f(time_s, velocity_m_s, tau_s: float = KB_TAU_S) -> KbF:
    """DIN 4150-2 KB_F(t) and KB_Fmax of a velocity record (in the velocity's unit).

    KB-weighted velocity (first-order high-pass, f0 = 5.6 Hz), then the
    exponential running r.m.s. with tau = 0.125 s.  For a steady sine of
    amplitude A at f the time mean of KB_F^2 is ``(A |H_KB(f)|)^2 / 2``
    (16 Hz, 1 mm/s: KB_F = 0.667 mm/s); KB_F(t) itself ripples at 2f, so
    ``KB_Fmax = A |H_KB| / sqrt 2 * sqrt(1 + 1/sqrt(1 + (4 pi f tau)^2))``
    (2.0 % above 0.667 at 16 Hz).  Multiply m/s by 1000 for DIN's
    dimensionless KB value.

    Parameters
    ----------
    time_s : array_like
        Sample times, 1D, strictly increasing and uniform (steps within 1e-4
        of dt), in s.
    velocity_m_s : array_like
        Velocity record, time along the last axis (..., n), in m/s.
    tau_s : float, optional
        Time constant of the running r.m.s., in s (DIN's "Fast", 0.125 s).

    Returns
    -------
    KbF
        KB_F(t), KB_Fmax and the weighted velocity, in m/s.

    Raises
    ------
    InputError
        When ``time_s`` is not a 1D, finite, strictly increasing, uniform
        axis of at least 2 samples, or the signal's last axis does not match
        it or holds NaN or inf; when ``tau_s`` is not a
        positive finite number.
    """
    t, _ = uniform_time_axis(time_s)
    weighted = kb_weighted_velocity(t, velocity_m_s)
    value = exponential_rms(t, weighted, tau_s, name="velocity_m_s")
    return KbF(time_s=t, kb_f=value, kb_f_max=value.max(axis=-1), weighted_velocity=weighted)


def wm_weighted_acceleration(time_s, signal, *, quantity: str = "acceleration") -> np.ndarray:
    """ISO 2631-2 Wm-weighted acceleration a_w(t) (m/s^2) of an acceleration or velocity record.

    ``quantity="velocity"`` differentiates spectrally: ``a_w = IFFT(j w Wm(j w) V)``
    (exact for the band-limited signal, no finite-difference error; the
    velocity is taken as zero before the record).

    Parameters
    ----------
    time_s : array_like
        Sample times, 1D, strictly increasing and uniform (steps within 1e-4
        of dt), in s.
    signal : array_like
        Acceleration (m/s^2) or velocity (m/s) record, time along the last
        axis (..., n).
    quantity : str, optional
        ``"acceleration"`` or ``"velocity"``: what ``signal`` is.

    Returns
    -------
    numpy.ndarray
        a_w(t), shape (..., n), in m/s^2.

    Raises
    ------
    InputError
        When ``time_s`` is not a 1D, finite, strictly increasing, uniform
        axis of at least 2 samples, or the signal's last axis does not match
        it or holds NaN or inf; when ``quantity`` is
        neither ``"acceleration"`` nor ``"velocity"``.
    """
    if quantity not in ("acceleration", "velocity"):
        raise InputError("must be 'acceleration' or 'velocity'", field="quantity", value=quantity)
    t, dt = uniform_time_axis(time_s)
    name = "acceleration_m_s2" if quantity == "acceleration" else "velocity_m_s"
    x = record_on_axis(signal, t.size, name)
    if quantity == "acceleration":
        transfer = wm_weighting
    else:
        def transfer(f):
            return 2j * np.pi * f * wm_weighting(f)
    return _apply_transfer(x, dt, transfer, _SETTLE_DECAYS / _wm_slowest_decay_rate())
