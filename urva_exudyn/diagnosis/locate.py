"""Where an unmodelled effect shows: the residual (measured - base model) of a run, located along the track.

The effects of the catalogue that have a place or a time (a wheel flat's
impacts, a voided sleeper, further wheel groups) start their fit where the
residual points, not on a blind grid: a misplaced impact of a few centimetres,
or a bogie a metre off, leaves a gap that the least-squares steps cannot see
through.  Everything here works on one run's base alignment
(:meth:`~urva_exudyn.diagnosis.fit.Evaluator.aligned` of ``none``): the
measured and simulated channels on the simulation's clock, band-limited.

A residual's peak need not be where the effect sits (a flat's impact peaks at
an edge of its chord, or where it meets the step); :func:`amplitude_misfit`
and :func:`scanned_minima` then place the effect with the model itself: trial
positions simulated and compared with the residual, the effect's size
profiled out.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .align import noise_std
from .model import NONE

__all__ = ["RunResidual", "run_residual", "lead_x_m", "envelope", "folded_peak_x_m", "located_x_m",
           "delay_correlation", "amplitude_misfit", "scanned_minima"]


@dataclass(frozen=True)
class RunResidual:
    """One run's residual against the base model, on the simulation's clock.

    Attributes
    ----------
    time_s : numpy.ndarray
        Simulation time, s.
    residual : dict
        Channel name -> measured - base model (the channel's quantity, SI units).
    base : dict
        Channel name -> the base model's signal.
    noise : dict
        Channel name -> the measured channel's noise standard deviation
        (:func:`~urva_exudyn.diagnosis.align.noise_std`).
    ground : tuple of str
        The ground channels, nearest the track first.
    vehicle : tuple of str
        The vehicle channels.
    distance_m : dict
        Ground channel name -> its distance from the track centreline |y|, m.
    """

    time_s: np.ndarray
    residual: dict
    base: dict
    noise: dict
    ground: tuple
    vehicle: tuple
    distance_m: dict

    @property
    def rate_hz(self) -> float:
        """Sample rate, Hz."""
        return 1.0 / float(self.time_s[1] - self.time_s[0])


def run_residual(ev, i: int) -> RunResidual:
    """The residual of run ``i`` of the evaluator ``ev`` against the base model.

    Parameters
    ----------
    ev : Evaluator
        The runs against the model (:class:`~urva_exudyn.diagnosis.fit.Evaluator`).
    i : int
        Index of the run.

    Returns
    -------
    RunResidual
        Its channels' residuals, base signals and noise levels.
    """
    model = ev.models[i]
    aligned, _ = ev.aligned(NONE, {}, i)
    residual, base, noise = {}, {}, {}
    for name in aligned.meas:
        residual[name] = np.asarray(aligned.meas[name]) - np.asarray(aligned.sim[name])
        base[name] = np.asarray(aligned.sim[name])
        noise[name] = max(noise_std(aligned.meas[name]), 1e-300)
    ground = tuple(s.name for s in sorted(model.ground_sensors, key=lambda s: abs(s.y_m)) if s.name in residual)
    vehicle = tuple(s.name for s in model.body_sensors if s.name in residual)
    distance = {s.name: abs(s.y_m) for s in model.ground_sensors}
    return RunResidual(np.asarray(aligned.time_s), residual, base, noise, ground, vehicle, distance)


def lead_x_m(model, time_s) -> np.ndarray:
    """Position along the track of the leading contact wheel's centre at simulation time ``time_s``.

    Parameters
    ----------
    model : RunModel
        The run's model.
    time_s : float or array_like
        Simulation time, s.

    Returns
    -------
    numpy.ndarray
        x, m (the sensors' and the step's origin).
    """
    return model.lead_path_m[0] + model.speed_m_s * np.asarray(time_s, dtype=float)


def envelope(x: np.ndarray, rate_hz: float, window_s: float) -> np.ndarray:
    """Moving mean of x^2 over ``window_s`` (the signal's energy envelope, centred).

    Parameters
    ----------
    x : numpy.ndarray
        A signal.
    rate_hz : float
        Its sample rate, Hz.
    window_s : float
        Window length, s (at least one sample).

    Returns
    -------
    numpy.ndarray
        The envelope, in the unit of x squared, of the length of x.
    """
    n = max(1, int(round(window_s * rate_hz)))
    return np.convolve(np.asarray(x, float) ** 2, np.ones(n) / n, mode="same")


def located_x_m(model, res: RunResidual, channels, *, wave_speed_m_s: float | None = None) -> tuple[float, float]:
    """The leading wheel's position at the largest residual relative to noise, over ``channels``.

    A ground channel's residual arrives ``|y| / wave_speed_m_s`` after the
    wheel's passage (when ``wave_speed_m_s`` is given).

    Parameters
    ----------
    model : RunModel
        The run's model.
    res : RunResidual
        Its residual.
    channels : sequence of str
        The channels to look at.
    wave_speed_m_s : float, optional
        Speed of the ground waves, m/s, for the delay of ground channels.

    Returns
    -------
    (float, float)
        x of the leading wheel (m) and the residual's peak over its noise level (dimensionless; 0 without
        channels).
    """
    best, x_best = 0.0, math.nan
    for name in channels:
        z = np.abs(res.residual[name]) / res.noise[name]
        k = int(np.argmax(z))
        if z[k] > best:
            delay = res.distance_m.get(name, 0.0) / wave_speed_m_s if wave_speed_m_s else 0.0
            best, x_best = float(z[k]), float(lead_x_m(model, res.time_s[k] - delay))
    return x_best, best


def folded_peak_x_m(model, res: RunResidual, channels, period_m: float, *, bin_m: float = 0.005,
                    wave_speed_m_s: float | None = None) -> tuple[float, float]:
    """Where in a period along the track the residual peaks once per pass (a wheel flat: period 2 pi R).

    The residual over noise, squared, is binned by the leading wheel's position
    modulo ``period_m``; each pass over a bin contributes its largest value, and
    the passes add.  An impact that recurs every period thus adds up at one
    phase, noise does not.

    Parameters
    ----------
    model : RunModel
        The run's model.
    res : RunResidual
        Its residual.
    channels : sequence of str
        The channels to look at.
    period_m : float
        The period along the track, m.
    bin_m : float
        Bin width, m.
    wave_speed_m_s : float, optional
        Speed of the ground waves, m/s, for the delay of ground channels.

    Returns
    -------
    (float, float)
        x of a peak (m, the first one in the record: the phase plus a whole number of periods) and its
        score: the (residual / noise)^2 of the best phase (the phase whose passes sum highest), averaged
        over the passes (channels x turns) that cover it.
    """
    n_bins = max(1, int(round(period_m / bin_m)))
    score = np.zeros(n_bins)
    passes = np.zeros(n_bins)
    first_x = np.full(n_bins, np.inf)
    for name in channels:
        delay = res.distance_m.get(name, 0.0) / wave_speed_m_s if wave_speed_m_s else 0.0
        x = lead_x_m(model, res.time_s - delay)
        z = (res.residual[name] / res.noise[name]) ** 2
        turn = np.floor(x / period_m).astype(int)
        turn -= turn.min()
        b = np.minimum((np.mod(x, period_m) / period_m * n_bins).astype(int), n_bins - 1)
        peak = np.zeros((int(turn.max()) + 1, n_bins))
        covered = np.zeros(peak.shape, dtype=bool)
        np.maximum.at(peak, (turn, b), z)
        covered[turn, b] = True
        score += peak.sum(axis=0)
        passes += covered.sum(axis=0)
        np.minimum.at(first_x, b, x)
    j = int(np.argmax(score))
    return float(first_x[j]), float(score[j] / max(passes[j], 1))


def delay_correlation(res: RunResidual, channels, delays_s) -> np.ndarray:
    """<residual(t), base(t - delay)> / <base, base>, summed over ``channels``, at each delay.

    The least-squares amplitude of a delayed copy of the base event in the
    residual: a further wheel group ``delay`` later with load ratio a gives a.

    Parameters
    ----------
    res : RunResidual
        The run's residual.
    channels : sequence of str
        The channels (ground channels: the soil stage is linear).
    delays_s : array_like
        Delays, s (>= 0).

    Returns
    -------
    numpy.ndarray
        The mean amplitude over the channels at each delay (dimensionless).
    """
    from scipy.signal import correlate
    delays = np.asarray(delays_s, dtype=float)
    out = np.zeros(delays.shape)
    if not channels:
        return out
    lag = delays * res.rate_hz
    for name in channels:
        r, b = res.residual[name], res.base[name]
        c = correlate(r, b, mode="full", method="fft")[b.size - 1:] / max(float(b @ b), 1e-300)
        out += np.interp(lag, np.arange(c.size), c, right=0.0)
    return out / len(channels)


def amplitude_misfit(residual, change, noise) -> tuple[float, float]:
    """Whitened misfit of a residual by a model change scaled by its best non-negative amplitude.

    With ``d`` the residual and ``u`` the change (both over each channel's
    noise level, all channels of ``change`` together), the least-squares
    amplitude is ``a = max(<d, u>, 0) / <u, u>`` and the misfit
    ``|d - a u|^2``: minus twice the log-likelihood of white noise, with the
    change's size profiled out (a located event need not have the size it was
    simulated with).

    Parameters
    ----------
    residual : mapping of str to numpy.ndarray
        Channel name -> measured minus base model (the channel's quantity).
    change : mapping of str to numpy.ndarray
        Channel name -> the effect's change of the model (effect minus base model) on the same samples.
    noise : mapping of str to float
        Channel name -> its noise level (the channel's quantity).

    Returns
    -------
    (float, float)
        The misfit (dimensionless: a sum of squared noise levels) and the amplitude a (dimensionless;
        0 when the change is zero or points away from the residual).
    """
    dd = du = uu = 0.0
    for name, u in change.items():
        sigma = noise[name]
        d = np.asarray(residual[name], dtype=float) / sigma
        u = np.asarray(u, dtype=float) / sigma
        dd += float(d @ d)
        du += float(d @ u)
        uu += float(u @ u)
    amplitude = max(du, 0.0) / uu if uu > 0 else 0.0
    return dd - 2.0 * amplitude * du + amplitude * amplitude * uu, amplitude


def scanned_minima(evaluate, starts, *, step_m: float, reach_m: float, halvings: int) -> dict:
    """Minima of several one-dimensional functions, each scanned around its start, searched together.

    Each function is evaluated every ``step_m`` from its start to ``reach_m``
    either side (a scan, not a descent: a misfit with its size profiled out
    is flat wherever the trial event misses the measured one, so a local
    search started there stays there); then ``halvings`` times the step is
    halved and the points half a step either side of the best are tried.  The
    best point tried is the result.  The functions are evaluated in rounds,
    one point of each function per call of ``evaluate`` (so that one call can
    simulate all of them at once).

    Parameters
    ----------
    evaluate : callable
        ``evaluate({key: x})`` -> ``{key: (value, extra)}``: each function's value at its point, and
        anything to keep with it.
    starts : mapping
        key -> the start x of that function.
    step_m : float
        The scan's step (in the unit of x, > 0).
    reach_m : float
        The scan reaches this far either side of the start (same unit).
    halvings : int
        Times the step is halved after the scan.

    Returns
    -------
    dict
        key -> ``(x, value, extra)`` at the best point tried.
    """
    tried = {k: {} for k in starts}

    def run(wanted):
        """Evaluate every key's wanted points, one point per key per call."""
        wanted = {k: list(dict.fromkeys(round(x, 9) for x in xs if round(x, 9) not in tried[k]))
                  for k, xs in wanted.items()}
        while any(wanted.values()):
            points = {k: xs.pop(0) for k, xs in wanted.items() if xs}
            for k, (value, extra) in evaluate(points).items():
                tried[k][points[k]] = (value, extra)

    def best(k):
        return min(tried[k], key=lambda x: tried[k][x][0])

    n = int(math.floor(reach_m / step_m + 1e-9))
    run({k: [x0 + j * step_m for j in range(-n, n + 1)] for k, x0 in starts.items()})
    h = step_m
    for _ in range(int(halvings)):
        h /= 2.0
        run({k: [best(k) - h, best(k) + h] for k in starts})
    return {k: (best(k), *tried[k][best(k)]) for k in starts}
