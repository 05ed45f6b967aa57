"""The checks every vibration indicator applies to its record: a uniform time axis, a finite
record along it, a running window that fits.

Used by :mod:`urva_exudyn.time_indicators` and :mod:`urva_exudyn.metrics`; each raises an
:class:`~urva_exudyn.errors.InputError` that names the argument and what is allowed.
"""
from __future__ import annotations

import numpy as np

from .errors import InputError

__all__ = ["UNIFORM_RTOL", "uniform_time_axis", "record_on_axis", "window_samples"]

#: allowed spread of the time steps of a record, relative to dt
UNIFORM_RTOL = 1e-4


def uniform_time_axis(time_s) -> tuple[np.ndarray, float]:
    """The time axis of a record, checked: 1D, finite, strictly increasing and uniform.

    Parameters
    ----------
    time_s : array_like
        Sample times, in s; the steps may spread by ``UNIFORM_RTOL`` x dt.

    Returns
    -------
    (numpy.ndarray, float)
        The times as floats, in s, and the mean step dt, in s.

    Raises
    ------
    InputError
        On ``time_s`` when it is not 1D, has fewer than 2 samples, holds NaN
        or inf, does not increase strictly or is not uniform.
    """
    t = np.asarray(time_s, dtype=float)
    if t.ndim != 1:
        raise InputError(f"must be a 1D array of times, got shape {t.shape}", field="time_s")
    if t.size < 2:
        raise InputError(f"needs at least 2 samples, got {t.size}", field="time_s")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise InputError(f"is not finite at sample {bad[0]} (value {t[bad[0]]!r})", field="time_s")
    steps = np.diff(t)
    dt = (t[-1] - t[0]) / (t.size - 1)
    if np.any(steps <= 0.0):
        k = int(np.flatnonzero(steps <= 0.0)[0])
        raise InputError(f"must increase strictly: t[{k}] = {t[k]!r}, t[{k + 1}] = {t[k + 1]!r}",
                         field="time_s")
    spread = np.max(np.abs(steps - dt))
    if spread > UNIFORM_RTOL * dt:
        raise InputError(f"is not uniformly sampled: steps range from {steps.min():.6g} to "
                         f"{steps.max():.6g} s (allowed spread {UNIFORM_RTOL:g} x dt); "
                         "resample onto a uniform grid first", field="time_s")
    return t, float(dt)


def record_on_axis(signal, n: int, name: str) -> np.ndarray:
    """A record checked against its time axis: time along the last axis, every value finite.

    Parameters
    ----------
    signal : array_like
        The record (..., n), in any unit.
    n : int
        The number of samples of the time axis.
    name : str
        The record's name in error messages.

    Returns
    -------
    numpy.ndarray
        The record as floats.

    Raises
    ------
    InputError
        On ``name`` when the last axis does not hold ``n`` samples or a value is NaN or inf.
    """
    x = np.asarray(signal, dtype=float)
    if x.ndim == 0 or x.shape[-1] != n:
        raise InputError(f"must have time along its last axis with {n} samples like time_s, "
                         f"got shape {x.shape}", field=name)
    bad = ~np.isfinite(x)
    if bad.any():
        where = np.unravel_index(int(np.flatnonzero(bad)[0]), x.shape)
        raise InputError(f"is not finite (NaN or inf) at index {tuple(int(i) for i in where)}",
                         field=name)
    return x


def window_samples(window_s: float, dt: float, n: int, name: str = "window_s") -> int:
    """The number of samples of a running window.

    Parameters
    ----------
    window_s : float
        The window, in s.
    dt : float
        The time step, in s.
    n : int
        The record's number of samples.
    name : str
        The window's name in error messages.

    Returns
    -------
    int
        round(window_s / dt), between 1 and ``n``.

    Raises
    ------
    InputError
        On ``name`` when the window is not a positive number of seconds, is
        shorter than one step or longer than the record.
    """
    if not np.isfinite(window_s) or window_s <= 0.0:
        raise InputError("must be a positive number of seconds", field=name, value=window_s)
    m = int(round(window_s / dt))
    if m < 1:
        raise InputError(f"is shorter than one time step ({dt:g} s)", field=name, value=window_s)
    if m > n:
        raise InputError(f"is longer than the record ({n} samples, {n * dt:g} s): pass a "
                         "shorter window or a longer record", field=name, value=window_s)
    return m
