"""Where the gap lies: simulated against measured, by sensor x one-third-octave band x time window.

Input: one :class:`~urva_exudyn.diagnosis.align.Aligned` per run (simulation
and measurement on one time grid, band-limited, in one quantity per channel)
and the simulation's contact phase times (paper Figure 11; they are on the
simulation's clock, which is the clock of ``Aligned.time_s``, so the
alignment shift is already applied).

Cells.  For every channel, time window and band the *energy*
``E = sum_k x_k^2 dt`` of the window's samples that falls in the band
(FFT of the window zero-padded to at least 8x its length, rectangular
window, Parseval-scaled so the band energies of a white record sum to its
energy).  Windows (:func:`phase_windows`):

* ``before``: record start to the encounter of the leading wheel with the step;
* ``contact_leading``: encounter to departure of the leading wheel, at least
  ``min_window_s`` (default 20 ms: the impact and the first ring-down; the
  contact itself lasts a few ms);
* ``between``: from there to the encounter of the trailing wheel;
* ``contact_trailing``: as for the leading wheel;
* ``decay``: from the end of the last contact window to the record's end.

Windows of a run that the record does not reach (a short record holds only
the leading wheel) or that are shorter than 2 ms are left out.

Gap of a cell: ``gap_db = 10 log10((E_meas + eps) / (E_sim + eps))``:
positive where the measurement holds more energy than the model.  ``eps`` is
``DYNAMIC_RANGE`` (1e-4, 40 dB) times the largest measured cell energy of the
channel: cells quieter than that count as empty on both sides.

Weights and the scalar gap.  Each cell's weight is
``w = max(E_meas, E_sim) / sum(E_meas over the channel's cells)``, so every
channel of every run weighs about the same whatever its unit, and cells with
little energy on both sides (noise) weigh little.  The scalar gap used for
ranking is the energy-weighted RMS of the cell gaps,

    G = sqrt( sum_c w_c gap_c^2 / sum_c w_c )   [dB]

over all cells of all runs considered (:func:`scalar_gap`), and the
least-squares residual vector is ``sqrt(w_c / sum w) gap_c``
(:func:`residual_vector`), so that ``|r|^2 = G^2``.

Share of the residual: the band energy of ``meas - sim`` in a cell divided
by the channel's measured energy, normalised so that the shares of all cells
sum to 1.

Noise: the measured ``before`` window holds the sensor noise (and whatever
unmodelled excitation runs before the step).  Scaled to the other windows'
lengths it bounds the noise energy ``N`` of a cell; :func:`noise_gap_db` is
the energy-weighted RMS of ``10 log10(1 + N / E_meas)`` over the cells after
the encounter: the gap a perfect model would still show if all of the
pre-event content were noise.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.fft import next_fast_len, rfft, rfftfreq

from ..metrics import ThirdOctaveBands, third_octave_bands

__all__ = ["DEFAULT_BANDS_HZ", "DYNAMIC_RANGE", "MIN_WINDOW_S", "PATH_THRESHOLD_DB", "SHORTEST_WINDOW_S", "SILENT_FRACTION", "WINDOW_NAMES", "Cell", "GapMap", "RunGap", "Window", "along_path", "balanced_gap", "band_energies", "cells", "gap_map", "noise_gap_db", "phase_windows", "plot_gap_map", "residual_vector", "run_gap", "scalar_gap", "sensor_gaps", "signed_gap", "silent_share", "wheel_groups", "window_order"]

DYNAMIC_RANGE = 1e-4
DEFAULT_BANDS_HZ = (16.0, 500.0)
MIN_WINDOW_S = 0.02
SHORTEST_WINDOW_S = 0.002
WINDOW_NAMES = ("before", "contact_leading", "between", "contact_trailing", "decay")
#: a cell where the model holds less than this fraction of the measured energy: the model predicts none there
SILENT_FRACTION = 0.01


@dataclass(frozen=True)
class Window:
    """A time window on the simulation's clock, [start_s, end_s).

    Attributes
    ----------
    name : str
        ``before``, ``contact_leading``, ..., ``decay``, ``unsimulated_before``/``_after``.
    start_s, end_s : float
        Its ends, s.
    """

    name: str
    start_s: float
    end_s: float


@dataclass(frozen=True)
class RunGap:
    """The cells of one run: arrays of shape (n_channels, n_windows, n_bands).

    Attributes
    ----------
    run : str
        The run's name.
    channels : tuple of str
        Its channels.
    windows : tuple of Window
        Its windows, in time order.
    bands : ThirdOctaveBands
        The bands.
    meas_energy, sim_energy, residual_energy : numpy.ndarray
        Band energies of measurement, model and their difference (u^2 s).
    gap_db : numpy.ndarray
        Cell gaps, dB.
    weight : numpy.ndarray
        Cell weights (module docstring).
    shift_s : float
        The alignment's shift, s.
    correlation : float
        The alignment's correlation.
    """

    run: str
    channels: tuple[str, ...]
    windows: tuple[Window, ...]
    bands: ThirdOctaveBands
    meas_energy: np.ndarray
    sim_energy: np.ndarray
    residual_energy: np.ndarray
    gap_db: np.ndarray
    weight: np.ndarray
    shift_s: float
    correlation: float

    @property
    def window_names(self) -> tuple[str, ...]:
        """The windows' names, in time order."""
        return tuple(w.name for w in self.windows)


def wheel_groups(phase_times_s: Sequence[np.ndarray | None], *, min_window_s: float = MIN_WINDOW_S
                 ) -> list[tuple[float, float]]:
    """The contact spans of the wheel groups: wheels whose contact windows overlap or lie closer than
    ``min_window_s`` form one group (e.g. the two wheels of an axle, or wheels of a bogie at speed).

    Parameters
    ----------
    phase_times_s : sequence of array (4,) or None
        The four contact phase times (paper Figure 11) of each contact wheel, in s; None for a wheel
        that does not meet the step.
    min_window_s : float
        Shortest contact window, in s.

    Returns
    -------
    list of (float, float)
        (start, end) of each group's contact window, in time order, in s.
    """
    spans = sorted((float(p[0]), max(float(p[3]), float(p[0]) + min_window_s))
                   for p in phase_times_s if p is not None)
    groups: list[list[float]] = []
    for start, end in spans:
        if groups and start < groups[-1][1] + min_window_s:
            groups[-1][1] = max(groups[-1][1], end)
        else:
            groups.append([start, end])
    return [(a, b) for a, b in groups]


def _contact_names(n: int) -> list[str]:
    if n == 1:
        return ["contact_leading"]
    return ["contact_leading"] + [f"contact_{k}" for k in range(2, n)] + ["contact_trailing"]


def phase_windows(time_s: np.ndarray, phase_times_s: Sequence[np.ndarray | None], *,
                  min_window_s: float = MIN_WINDOW_S,
                  simulated_s: tuple[float, float] | None = None) -> tuple[Window, ...]:
    """The time windows of a record (module docstring).

    Parameters
    ----------
    time_s : array
        The record's uniform time axis, in s (simulation's clock).
    phase_times_s : sequence of array (4,) or None
        The four contact phase times of each contact wheel (leading first), in s.
    min_window_s : float
        Shortest contact window, in s.
    simulated_s : (float, float), optional
        The simulated span, in s: outside it the windows are ``unsimulated_before`` and
        ``unsimulated_after`` (the model silent there); default: the whole record is simulated.

    Returns
    -------
    tuple of Window
        ``before``, then each wheel group's contact (``contact_leading``, ``contact_2`` ...,
        ``contact_trailing``) with ``between`` (one gap) or ``between_1`` ... (several) between
        them, then ``decay``; windows the record does not reach or shorter than 2 ms are left out.
    """
    dt = float(time_s[1] - time_s[0])
    t0, t1 = float(time_s[0]), float(time_s[-1]) + dt
    s0, s1 = (t0, t1) if simulated_s is None else (max(t0, float(simulated_s[0])),
                                                    min(t1, float(simulated_s[1]) + dt))
    groups = [g for g in wheel_groups(phase_times_s, min_window_s=min_window_s) if g[0] < s1]
    windows: list[Window] = [Window("unsimulated_before", t0, s0)]
    if not groups:
        windows.append(Window("decay", s0, s1))
    else:
        names = _contact_names(len(groups))
        windows.append(Window("before", s0, groups[0][0]))
        cursor = groups[0][0]
        for k, ((start, end), name) in enumerate(zip(groups, names)):
            start = max(cursor, start)
            if k:
                between = "between" if len(groups) == 2 else f"between_{k}"
                windows.append(Window(between, cursor, start))
            windows.append(Window(name, start, max(end, start + min_window_s)))
            cursor = max(end, start + min_window_s)
        windows.append(Window("decay", cursor, s1))
    windows.append(Window("unsimulated_after", s1, t1))
    out = []
    for w in windows:
        lo = max(w.start_s, t0 if w.name.startswith("unsimulated") else s0)
        hi = min(w.end_s, t1 if w.name.startswith("unsimulated") else s1)
        if hi - lo >= SHORTEST_WINDOW_S:
            out.append(Window(w.name, lo, hi))
    return tuple(out)


def band_energies(x: np.ndarray, rate_hz: float, time_s: np.ndarray, windows: Sequence[Window],
                  bands: ThirdOctaveBands) -> np.ndarray:
    """Band energies (n_channels, n_windows, n_bands) of ``x`` (n_channels, n_t) in each window.

    Energy ``sum x^2 dt`` of the window's samples, split over the bands by the
    periodogram of the zero-padded window (one FFT per window, all channels at once).

    Parameters
    ----------
    x : array (n_channels, n_t)
        The signals (any unit u).
    rate_hz : float
        Sample rate, Hz.
    time_s : array (n_t,)
        Their time axis, s.
    windows : sequence of Window
        The windows.
    bands : ThirdOctaveBands
        The bands.

    Returns
    -------
    numpy.ndarray
        Energies, u^2 s.
    """
    x = np.atleast_2d(np.asarray(x, dtype=float))
    dt = 1.0 / rate_hz
    out = np.zeros((x.shape[0], len(windows), bands.centre_hz.size))
    for j, w in enumerate(windows):
        i0 = int(np.searchsorted(time_s, w.start_s - 0.5 * dt))
        i1 = int(np.searchsorted(time_s, w.end_s - 0.5 * dt))
        seg = x[:, i0:i1]
        if seg.shape[1] < 2:
            continue
        n_fft = next_fast_len(max(8 * seg.shape[1], int(8 * rate_hz / bands.lower_hz[0])))
        spectrum = rfft(seg, n_fft, axis=1)
        f = rfftfreq(n_fft, dt)
        density = np.abs(spectrum) ** 2 * (dt / n_fft)   # sum over a one-sided spectrum x2 = energy
        density[:, 1:] *= 2.0
        if n_fft % 2 == 0:
            density[:, -1] /= 2.0
        index = np.searchsorted(bands.upper_hz, f, side="right")   # band of each bin (by its upper edge)
        inside = (f >= bands.lower_hz[0]) & (index < bands.centre_hz.size)
        for_bins = np.zeros((bands.centre_hz.size, f.size))
        for_bins[index[inside], np.flatnonzero(inside)] = 1.0
        out[:, j, :] = density @ for_bins.T
    return out


def run_gap(aligned, phase_times_s: Sequence[np.ndarray | None], *, run: str = "",
            bands_hz: tuple[float, float] = DEFAULT_BANDS_HZ, min_window_s: float = MIN_WINDOW_S,
            simulated_s: tuple[float, float] | None = None) -> RunGap:
    """The cells of one aligned run (module docstring).

    Parameters
    ----------
    aligned : Aligned
        Simulation and measurement of the run on one grid.
    phase_times_s : sequence of array (4,) or None
        Contact phase times of the wheels, leading first, in s (simulation's clock).
    run : str
        The run's name.
    bands_hz : (float, float)
        Range of the one-third-octave bands, in Hz.
    min_window_s : float
        Shortest contact window, in s.
    simulated_s : (float, float), optional
        The simulated span, in s (outside it: ``unsimulated_*`` windows).

    Returns
    -------
    RunGap
        The run's cells.
    """
    channels = tuple(aligned.meas)
    bands = third_octave_bands(*bands_hz)
    windows = phase_windows(aligned.time_s, phase_times_s, min_window_s=min_window_s, simulated_s=simulated_s)
    sim = np.vstack([aligned.sim[c] for c in channels])
    meas = np.vstack([aligned.meas[c] for c in channels])
    e_sim = band_energies(sim, aligned.rate_hz, aligned.time_s, windows, bands)
    e_meas = band_energies(meas, aligned.rate_hz, aligned.time_s, windows, bands)
    e_res = band_energies(meas - sim, aligned.rate_hz, aligned.time_s, windows, bands)
    return cells(run, channels, windows, bands, e_meas, e_sim, e_res, aligned.shift_s, aligned.correlation)


def cells(run, channels, windows, bands, e_meas, e_sim, e_res, shift_s=0.0, correlation=float("nan")) -> RunGap:
    """A :class:`RunGap` from band energies: gap in dB and weights (module docstring).

    Parameters
    ----------
    run : str
        The run's name.
    channels, windows, bands
        Names of the channels, the windows and the bands.
    e_meas, e_sim, e_res : array (n_channels, n_windows, n_bands)
        Band energies of the measurement, the model and their difference.
    shift_s : float
        The alignment's shift, s.
    correlation : float
        The alignment's correlation.

    Returns
    -------
    RunGap
        The cells.
    """
    peak = e_meas.reshape(e_meas.shape[0], -1).max(axis=1)
    eps = DYNAMIC_RANGE * np.maximum(peak, 1e-300)[:, None, None]
    gap = 10.0 * np.log10((e_meas + eps) / (e_sim + eps))
    total = np.maximum(e_meas.reshape(e_meas.shape[0], -1).sum(axis=1), 1e-300)[:, None, None]
    weight = np.maximum(e_meas, e_sim) / total
    return RunGap(run=run, channels=tuple(channels), windows=tuple(windows), bands=bands, meas_energy=e_meas,
                  sim_energy=e_sim, residual_energy=e_res, gap_db=gap, weight=weight, shift_s=float(shift_s),
                  correlation=float(correlation))


def scalar_gap(gaps: Sequence[RunGap], channels: Sequence[str] | None = None) -> float:
    """Energy-weighted RMS of the cell gaps in dB over runs (and optionally some channels only).

    Parameters
    ----------
    gaps : sequence of RunGap
        The runs' cells.
    channels : sequence of str, optional
        Only these channels.

    Returns
    -------
    float
        The scalar gap, dB.
    """
    num = den = 0.0
    for g in gaps:
        rows = [i for i, c in enumerate(g.channels) if channels is None or c in channels]
        w, d = g.weight[rows], g.gap_db[rows]
        num += float(np.sum(w * d * d))
        den += float(np.sum(w))
    return float(np.sqrt(num / den)) if den > 0 else 0.0


def signed_gap(gaps: Sequence[RunGap], channels: Sequence[str]) -> float:
    """Energy-weighted mean cell gap in dB (positive: the measurement is louder than the model).

    Parameters
    ----------
    gaps : sequence of RunGap
        The runs' cells.
    channels : sequence of str
        The channels.

    Returns
    -------
    float
        The signed gap, dB.
    """
    num = den = 0.0
    for g in gaps:
        rows = [i for i, c in enumerate(g.channels) if c in channels]
        num += float(np.sum(g.weight[rows] * g.gap_db[rows]))
        den += float(np.sum(g.weight[rows]))
    return num / den if den > 0 else 0.0


def residual_vector(gaps: Sequence[RunGap]) -> np.ndarray:
    """``sqrt(w / sum w) * gap`` over all cells of all runs: its squared norm is ``scalar_gap**2``.

    Parameters
    ----------
    gaps : sequence of RunGap
        The runs' cells.

    Returns
    -------
    numpy.ndarray
        The residual vector, dB.
    """
    den = sum(float(np.sum(g.weight)) for g in gaps) or 1.0
    return np.concatenate([(np.sqrt(g.weight / den) * g.gap_db).ravel() for g in gaps])


def noise_gap_db(gaps: Sequence[RunGap]) -> float:
    """The gap that pre-event content taken as noise would leave with a perfect model (module docstring).

    Parameters
    ----------
    gaps : sequence of RunGap
        The runs' cells.

    Returns
    -------
    float
        The noise gap, dB (0 without a ``before`` window).
    """
    num = den = 0.0
    for g in gaps:
        names = g.window_names
        if "before" not in names:
            continue
        b = names.index("before")
        before_len = g.windows[b].end_s - g.windows[b].start_s
        for j, w in enumerate(g.windows):
            if j == b:
                continue
            noise = g.meas_energy[:, b, :] * (w.end_s - w.start_s) / before_len
            excess = 10.0 * np.log10(1.0 + noise / np.maximum(g.meas_energy[:, j, :], 1e-300))
            num += float(np.sum(g.weight[:, j, :] * excess ** 2))
            den += float(np.sum(g.weight[:, j, :]))
    return float(np.sqrt(num / den)) if den > 0 else 0.0


# ---------------------------------------------------------------------------
# the map over runs, in words


@dataclass(frozen=True)
class Cell:
    """One cell of the map that holds much of the gap.

    Attributes
    ----------
    sensor : str
        The sensor's name.
    band_hz : float
        Nominal centre frequency of the one-third-octave band, Hz.
    window : str
        The time window's name.
    gap_db : float
        The cell's gap (energy-weighted mean over runs), dB.
    share : float
        Its share of the residual energy, 0 to 1.
    """

    sensor: str
    band_hz: float
    window: str
    gap_db: float
    share: float

    def text(self) -> str:
        """The cell in words: sensor, band, window, gap and share of the residual."""
        return (f"{self.sensor}, {self.band_hz:g} Hz band, {self.window}: {self.gap_db:+.1f} dB, "
                f"{100 * self.share:.0f} % of the residual")


@dataclass(frozen=True)
class GapMap:
    """The gap over all runs by sensor x window x band, and along the path.

    ``gap_db``: energy-weighted mean over runs of each cell's gap (NaN where no
    run has the window); ``share``: each cell's share of the residual energy
    (sums to 1); ``gap``: the scalar gap (dB) of all cells; ``by_sensor``:
    the scalar gap and the signed mean gap of each sensor; ``path``: source
    (vehicle sensors), track_to_soil (the ground sensor nearest the track),
    propagation (the change of the signed gap from the nearest to the farthest
    ground sensor), each in dB, and ``verdict`` in words.

    Attributes
    ----------
    sensors : tuple of str
        The sensors, in the order of the map's first axis.
    windows : tuple of str
        The time windows in time order (:func:`window_order`), the second axis.
    band_hz : numpy.ndarray
        Nominal centre frequencies of the one-third-octave bands, Hz, the third axis.
    gap_db : numpy.ndarray
        Energy-weighted mean gap of each cell over runs, dB, shape (sensors, windows, bands); NaN where
        no run has the window.
    share : numpy.ndarray
        Each cell's share of the residual energy (sums to 1), same shape.
    gap : float
        The scalar gap of all cells (:func:`scalar_gap`), dB.
    by_sensor : mapping of str to mapping
        Sensor -> ``gap_db`` (its scalar gap) and ``signed_gap_db`` (its signed mean gap), dB.
    top_cells : tuple of Cell
        The cells with the largest shares of the residual, largest first.
    path : mapping of str to object
        The gap along the path (:func:`along_path`): stage gaps in dB and ``verdict`` in words.
    noise_gap_db : float
        The gap that pre-event noise would leave with a perfect model (:func:`noise_gap_db`), dB.
    silent_share : float
        Share of the measured energy where the model predicts none (:func:`silent_share`), 0 to 1.
    balanced_gap : float
        The sensor-balanced gap (:func:`balanced_gap`), dB.
    """

    sensors: tuple[str, ...]
    windows: tuple[str, ...]
    band_hz: np.ndarray
    gap_db: np.ndarray
    share: np.ndarray
    gap: float
    by_sensor: Mapping[str, Mapping[str, float]]
    top_cells: tuple[Cell, ...]
    path: Mapping[str, object]
    noise_gap_db: float
    silent_share: float = 0.0
    balanced_gap: float = 0.0

    @property
    def silent_text(self) -> str:
        """``"x % of the measured energy lies where the model predicts none"``."""
        return f"{100 * self.silent_share:.1f} % of the measured energy lies where the model predicts none"

    def to_json(self) -> dict:
        """The map as JSON-ready dicts and lists (NaN as null)."""
        return {
            "gap_db": self.gap, "balanced_gap_db": self.balanced_gap, "noise_gap_db": self.noise_gap_db,
            "silent_share": self.silent_share, "silent_text": self.silent_text,
            "sensors": list(self.sensors), "windows": list(self.windows),
            "bands_hz": [float(b) for b in self.band_hz],
            "map_db": _nan_to_none(np.round(self.gap_db, 3)),
            "share_of_residual": _nan_to_none(np.round(self.share, 5)),
            "by_sensor": {k: dict(v) for k, v in self.by_sensor.items()},
            "top_cells": [{"sensor": c.sensor, "band_hz": c.band_hz, "window": c.window,
                           "gap_db": round(c.gap_db, 3), "share": round(c.share, 4), "text": c.text()}
                          for c in self.top_cells],
            "path": dict(self.path),
        }


def _nan_to_none(a: np.ndarray):
    a = np.asarray(a, dtype=float)
    return np.where(np.isfinite(a), a, None).tolist()


def gap_map(gaps: Sequence[RunGap], *, ground_distance_m: Mapping[str, float] | None = None,
            top: int = 5, noise_db: float | None = None) -> GapMap:
    """Combine the runs' cells into the map, the named top cells and the path (see :class:`GapMap`).

    Parameters
    ----------
    gaps : sequence of RunGap
        The runs' cells.
    ground_distance_m : mapping of str to float, optional
        Distance of each ground sensor from the track centreline, m; sensors not in it are vehicle
        (source) sensors.
    top : int
        Cells named.
    noise_db : float, optional
        The noise gap, dB (default: computed from ``gaps``).

    Returns
    -------
    GapMap
        The map, with the silent-energy share and the sensor-balanced gap.
    """
    sensors = tuple(dict.fromkeys(c for g in gaps for c in g.channels))
    windows = window_order(gaps)
    bands = gaps[0].bands
    shape = (len(sensors), len(windows), bands.centre_hz.size)
    num, den, res = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    for g in gaps:
        total = np.maximum(g.meas_energy.reshape(len(g.channels), -1).sum(axis=1), 1e-300)
        for i, c in enumerate(g.channels):
            for j, w in enumerate(g.window_names):
                k, m = sensors.index(c), windows.index(w)
                num[k, m] += g.weight[i, j] * g.gap_db[i, j]
                den[k, m] += g.weight[i, j]
                res[k, m] += g.residual_energy[i, j] / total[i]
    with np.errstate(invalid="ignore"):
        mean = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)
    share = res / max(float(res.sum()), 1e-300)
    order = np.argsort(share, axis=None)[::-1][:top]
    top_cells = tuple(Cell(sensors[k], float(bands.nominal_hz[b]), windows[m], float(mean[k, m, b]),
                           float(share[k, m, b]))
                      for k, m, b in (np.unravel_index(i, shape) for i in order))
    by_sensor = {s: {"gap_db": scalar_gap(gaps, [s]), "signed_gap_db": signed_gap(gaps, [s])} for s in sensors}
    distances = dict(ground_distance_m or {})
    path = along_path(gaps, sensors, distances)
    return GapMap(sensors=sensors, windows=windows, band_hz=bands.nominal_hz, gap_db=mean, share=share,
                  gap=scalar_gap(gaps), by_sensor=by_sensor, top_cells=top_cells, path=path,
                  noise_gap_db=noise_gap_db(gaps) if noise_db is None else noise_db,
                  silent_share=silent_share(gaps), balanced_gap=balanced_gap(gaps))


def window_order(gaps: Sequence[RunGap]) -> tuple[str, ...]:
    """The window names of all runs in time order (each run's windows are in time order; runs with more
    wheel groups or unsimulated spans add their names where they fall).

    Parameters
    ----------
    gaps : sequence of RunGap
        The runs' cells.

    Returns
    -------
    tuple of str
        Every window name once.
    """
    order: list[str] = []
    for g in gaps:
        previous = None
        for name in g.window_names:
            if name not in order:
                order.insert(order.index(previous) + 1 if previous is not None else 0, name)
            previous = name
    return tuple(order)


def silent_share(gaps: Sequence[RunGap], channels: Sequence[str] | None = None) -> float:
    """Share of the measured energy in cells where the model predicts none (less than
    :data:`SILENT_FRACTION` of the measured energy, outside the simulated span included).

    Each channel of each run counts alike: the share is the mean over channels of the measured energy
    in such cells over the channel's measured energy.

    Parameters
    ----------
    gaps : sequence of RunGap
        The runs' cells.
    channels : sequence of str, optional
        Only these channels.

    Returns
    -------
    float
        The share, 0 to 1.
    """
    shares = []
    for g in gaps:
        for i, c in enumerate(g.channels):
            if channels is not None and c not in channels:
                continue
            e_meas, e_sim = g.meas_energy[i], g.sim_energy[i]
            total = float(e_meas.sum())
            if total > 0:
                shares.append(float(e_meas[e_sim < SILENT_FRACTION * e_meas].sum()) / total)
    return float(np.mean(shares)) if shares else 0.0


def sensor_gaps(gaps: Sequence[RunGap]) -> dict[str, float]:
    """The scalar gap of each sensor over the runs, in dB.

    Parameters
    ----------
    gaps : sequence of RunGap
        The runs' cells.

    Returns
    -------
    dict of str to float
        Sensor name -> :func:`scalar_gap` over its cells, dB.
    """
    sensors = dict.fromkeys(c for g in gaps for c in g.channels)
    return {s: scalar_gap(gaps, [s]) for s in sensors}


def balanced_gap(gaps: Sequence[RunGap]) -> float:
    """The sensor-balanced gap: RMS over sensors of each sensor's scalar gap, in dB (every sensor weighs
    the same, whatever its energy: the decision's gap).

    Parameters
    ----------
    gaps : sequence of RunGap
        The runs' cells.

    Returns
    -------
    float
        ``sqrt(mean_s G_s^2)``, dB.
    """
    values = list(sensor_gaps(gaps).values())
    return float(np.sqrt(np.mean(np.square(values)))) if values else 0.0


#: a path stage whose gap is below this (dB) holds no gap of its own
PATH_THRESHOLD_DB = 1.0


def along_path(gaps: Sequence[RunGap], sensors: Sequence[str], distance_m: Mapping[str, float]) -> dict:
    """The gap along the path: source (vehicle sensors), track-to-soil (nearest ground sensor),
    propagation (signed gap change from the nearest to the farthest ground sensor), in words.

    Parameters
    ----------
    gaps : sequence of RunGap
        The runs' cells.
    sensors : sequence of str
        The sensors.
    distance_m : mapping of str to float
        Distance of each ground sensor from the centreline, m.

    Returns
    -------
    dict
        ``source_db``, ``track_to_soil_db``, ``propagation_change_db`` (dB or None), the sensor lists and
        ``verdict``.
    """
    vehicle = [s for s in sensors if s not in distance_m]
    ground = sorted((s for s in sensors if s in distance_m), key=lambda s: abs(distance_m[s]))
    out: dict = {"source_sensors": vehicle, "ground_sensors": ground}
    source = scalar_gap(gaps, vehicle) if vehicle else None
    near = scalar_gap(gaps, ground[:1]) if ground else None
    change = None
    if len(ground) >= 2:
        change = signed_gap(gaps, ground[-1:]) - signed_gap(gaps, ground[:1])
    out.update(source_db=source, track_to_soil_db=near, propagation_change_db=change)
    words = []
    if source is not None and source >= PATH_THRESHOLD_DB:
        words.append(f"the gap is already in the vehicle ({source:.1f} dB in {', '.join(vehicle)}): it lies in "
                     "the source (vehicle, contact, irregularity)")
    elif near is not None and near >= PATH_THRESHOLD_DB:
        words.append(f"the vehicle matches ({0.0 if source is None else source:.1f} dB) but the ground near the "
                     f"track does not ({near:.1f} dB in {ground[0]}): it lies in the track-to-soil link")
    if change is not None and abs(change) >= PATH_THRESHOLD_DB:
        words.append(f"the gap changes by {change:+.1f} dB from {ground[0]} to {ground[-1]}: part of it lies in "
                     "the propagation (layering, damping)")
    if not words:
        words.append("no stage of the path holds a gap above "
                     f"{PATH_THRESHOLD_DB:g} dB")
    out["verdict"] = "; ".join(words)
    return out


def plot_gap_map(gmap: GapMap, path, *, title: str = "gap: measured minus model (dB)") -> None:
    """Heat maps, one per sensor: windows (rows) x bands (columns), colour = gap in dB.

    Parameters
    ----------
    gmap : GapMap
        The map.
    path : path
        The PNG file.
    title : str
        The figure's title.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(gmap.sensors)
    fig, axes = plt.subplots(n, 1, figsize=(9, 1.2 + 1.1 * n * max(1, len(gmap.windows)) / 2.5), squeeze=False)
    limit = max(3.0, float(np.nanmax(np.abs(gmap.gap_db))) if np.isfinite(gmap.gap_db).any() else 3.0)
    image = None
    for k, ax in enumerate(axes[:, 0]):
        image = ax.imshow(gmap.gap_db[k], aspect="auto", cmap="RdBu_r", vmin=-limit, vmax=limit,
                          interpolation="nearest")
        ax.set_yticks(range(len(gmap.windows)), gmap.windows, fontsize=7)
        ax.set_xticks(range(len(gmap.band_hz)), [f"{b:g}" for b in gmap.band_hz], fontsize=6, rotation=90)
        ax.set_title(gmap.sensors[k], fontsize=8)
    axes[-1, 0].set_xlabel("one-third-octave band (Hz)")
    fig.suptitle(f"{title}; overall {gmap.gap:.2f} dB", fontsize=9)
    fig.colorbar(image, ax=axes[:, 0].tolist(), label="dB")
    fig.savefig(path, dpi=110)
    plt.close(fig)
