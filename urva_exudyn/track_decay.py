"""Vertical track decay rate (TDR) as EN 15461 defines it, from the model's transfer receptances.

A unit vertical force at x_0 (by default mid-span) gives the transfer
receptances A(x_n) along the rail; the decay rate is

    TDR = 4.343 / sum_n |A(x_n) / A(x_0)|^2 dx_n        (dB/m)

with dx_n the length of rail each position stands for.  For a single wave
exp(-i k x) this is 8.686 Im(-k), its decay in dB per metre.  In a
one-third-octave band the squared magnitudes are averaged over the band (on
``points_per_band`` frequencies spaced evenly in hertz across it) before the
ratio is taken, as a measured accelerance would be.  The positions here are
every quarter bay from the force to ``max_distance_m`` (a denser sampling of
the same sum than a measurement's), on one side (the track is symmetric).

Two track models give the transfer receptances (both rail theories, both
damping kinds): ``"exudyn"``, the finite Exudyn track laid long enough
(the force ``ABSORBING_ENDS_M`` + 3 m from one rail end, the farthest
position as far from the other) with absorbing rail ends
(:func:`urva_exudyn.track_receptance.linearise_track`), and ``"periodic"``, the
infinite periodically supported rail (:mod:`urva_exudyn.receptance_periodic`).

When the response at the farthest position is still within 20 dB of that at
the force, the sum is cut short and the TDR comes out too high; the result
carries that level per band (``tail_level_db``) to show it.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .metrics import third_octave_bands
from .track_data import Track

#: 20 log10(e) / 2: dB per metre of a decaying intensity, the numerator of the TDR
TDR_NUMERATOR_DB = 10.0 / np.log(10.0)     # 4.343
#: absorbing rail ends of the Exudyn track used for decay rates (m)
ABSORBING_ENDS_M = 12.0
#: rail left beyond the absorbing zone and beyond the farthest position (m)
_MARGIN_M = 3.0

__all__ = ["TDR_NUMERATOR_DB", "ABSORBING_ENDS_M", "DecayRate", "decay_rate_per_frequency", "band_decay_rate",
           "track_decay_rate", "plot_decay_rate"]


@dataclass(frozen=True)
class DecayRate:
    """A track decay rate by one-third-octave band, and per frequency (dB/m).

    Attributes
    ----------
    band_hz : numpy.ndarray
        Nominal band centres, Hz.
    centre_hz : numpy.ndarray
        Exact band centres, Hz.
    tdr_db_per_m : numpy.ndarray
        Decay rate per band, dB/m (EN 15461).
    tail_level_db : numpy.ndarray
        Per band, the level at the farthest position re the force point, dB;
        above -20 dB the sum is cut short and the TDR too high.
    frequency_hz : numpy.ndarray
        The frequencies the bands are averaged over, Hz.
    tdr_per_frequency_db_per_m : numpy.ndarray
        Decay rate at each of those frequencies, dB/m.
    distances_m : numpy.ndarray
        Positions from the force, m (every quarter bay).
    method : str
        "exudyn" or "periodic".
    source_position : str
        "midspan" or "sleeper".
    rail_theory : str
        "euler_bernoulli" or "timoshenko".
    """

    band_hz: np.ndarray                 # nominal band centres (Hz)
    centre_hz: np.ndarray               # exact band centres (Hz)
    tdr_db_per_m: np.ndarray            # per band
    tail_level_db: np.ndarray           # per band: level at the farthest position re the force point
    frequency_hz: np.ndarray            # the frequencies the bands are averaged over
    tdr_per_frequency_db_per_m: np.ndarray
    distances_m: np.ndarray
    method: str
    source_position: str
    rail_theory: str

    def columns(self) -> dict[str, np.ndarray]:
        """``tdr.csv``: band_hz, tdr_db_per_m."""
        return {"band_hz": self.band_hz, "tdr_db_per_m": self.tdr_db_per_m}


def _position_weights(distances_m: np.ndarray) -> np.ndarray:
    """dx_n: the length each position stands for (half the gaps to its neighbours; half a gap at the ends)."""
    gaps = np.diff(distances_m)
    weights = np.zeros_like(distances_m)
    weights[:-1] += 0.5 * gaps
    weights[1:] += 0.5 * gaps
    return weights


def _check_distances(distances_m) -> np.ndarray:
    distances = np.asarray(distances_m, dtype=float)
    if distances.ndim != 1 or distances.size < 2 or distances[0] != 0 or np.any(np.diff(distances) <= 0):
        raise InputError("must start at 0 (the force) and increase", field="distances_m")
    return distances


def decay_rate_per_frequency(distances_m, transfer) -> np.ndarray:
    """TDR = 4.343 / sum_n |A(x_n)/A(x_0)|^2 dx_n at each frequency (dB/m).

    Parameters
    ----------
    distances_m : array_like
        Distances of the positions from the force (m), increasing from 0.
    transfer : array_like
        Transfer receptances (or mobilities, accelerances: only ratios count),
        shape (n_f, n_x), column 0 at the force.

    Returns
    -------
    numpy.ndarray
        The decay rate per frequency, dB/m.

    Raises
    ------
    InputError
        Distances that do not start at 0 and increase.
    """
    distances = _check_distances(distances_m)
    energy = np.abs(np.asarray(transfer)) ** 2
    return TDR_NUMERATOR_DB / np.sum(energy / energy[:, :1] * _position_weights(distances), axis=-1)


def _band_frequencies_hz(bands, points_per_band: int) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies, band index of each): ``points_per_band`` evenly spaced in Hz inside each band."""
    fraction = (np.arange(points_per_band) + 0.5) / points_per_band
    frequency = bands.lower_hz[:, None] + (bands.upper_hz - bands.lower_hz)[:, None] * fraction[None, :]
    band = np.repeat(np.arange(len(bands.centre_hz)), points_per_band)
    return frequency.ravel(), band


def band_decay_rate(band_index, distances_m, transfer) -> tuple[np.ndarray, np.ndarray]:
    """Band TDR from the band-averaged |A(x_n)|^2, and the level at the farthest position (dB re x_0).

    Parameters
    ----------
    band_index : array_like
        The band (0, 1, ...) of each row of ``transfer``.
    distances_m : array_like
        Distances from the force (m), increasing from 0.
    transfer : array_like
        Transfer receptances, shape (n_f, n_x).

    Returns
    -------
    tuple of numpy.ndarray
        TDR per band (dB/m) and the tail level per band (dB).

    Raises
    ------
    InputError
        Distances that do not start at 0 and increase.
    """
    distances = _check_distances(distances_m)
    band_index = np.asarray(band_index)
    energy = np.abs(np.asarray(transfer)) ** 2
    member = (band_index[None, :] == np.arange(band_index.max() + 1)[:, None]).astype(float)
    mean = (member @ energy) / member.sum(axis=1)[:, None]          # (n_bands, n_x)
    ratio = mean / mean[:, :1]
    tdr = TDR_NUMERATOR_DB / np.sum(ratio * _position_weights(distances), axis=-1)
    return tdr, 10 * np.log10(ratio[:, -1])


def track_decay_rate(track: Track, *, method: str = "exudyn", f_min_hz: float = 100.0, f_max_hz: float = 3150.0,
                     max_distance_m: float = 30.0, points_per_band: int = 12, position: str = "midspan",
                     elements_per_bay: int | None = None) -> DecayRate:
    """The vertical decay rate of a regular track in one-third-octave bands (EN 15461 definition).

    Parameters
    ----------
    track : urva_exudyn.track.Track
        A regular track (identical supports at one spacing), either rail theory and damping kind.
    method : str
        ``"exudyn"`` (the finite Exudyn track, laid long enough, with absorbing
        ends) or ``"periodic"`` (the infinite periodic track).
    f_min_hz, f_max_hz : float
        The bands whose nominal centres lie between them (Hz).
    max_distance_m : float
        Farthest position from the force (m).
    points_per_band : int
        Frequencies each band is averaged over.
    position : str
        Where the force acts: ``"midspan"`` or ``"sleeper"``.
    elements_per_bay : int, optional
        Rail elements per sleeper bay of the Exudyn track (default: the track's).

    Returns
    -------
    DecayRate
        Band and per-frequency decay rates, dB/m.

    Raises
    ------
    InputError
        An unknown method or position, ``max_distance_m`` <= 0,
        ``points_per_band`` < 1, or a track that is not regular.
    SolverError
        ``"periodic"``: waves that do not decay (a track without damping).
    """
    if method not in ("exudyn", "periodic"):
        raise InputError("must be exudyn or periodic", field="method", value=method)
    if position not in ("midspan", "sleeper"):
        raise InputError("must be midspan or sleeper", field="position", value=position)
    if not max_distance_m > 0:
        raise InputError("must be > 0", field="max_distance_m", value=max_distance_m)
    if not (isinstance(points_per_band, int) and points_per_band >= 1):
        raise InputError("must be an integer >= 1", field="points_per_band", value=points_per_band)
    from .receptance_periodic import periodic_support
    _, spacing = periodic_support(track)               # the decay rate is that of a regular track
    bands = third_octave_bands(f_min_hz, f_max_hz)
    frequency_hz, band_index = _band_frequencies_hz(bands, points_per_band)
    step = spacing / 4
    distances = step * np.arange(int(np.ceil(max_distance_m / step)) + 1)
    offset = 0.5 * spacing if position == "midspan" else 0.0
    if method == "periodic":
        from .receptance_periodic import periodic_transfer_receptance
        transfer, _ = periodic_transfer_receptance(track, frequency_hz, offset, offset + distances)
    else:
        transfer = _exudyn_transfer(track, spacing, offset, distances, frequency_hz, elements_per_bay)
    tdr, tail = band_decay_rate(band_index, distances, transfer)
    return DecayRate(band_hz=bands.nominal_hz, centre_hz=bands.centre_hz, tdr_db_per_m=tdr, tail_level_db=tail,
                     frequency_hz=frequency_hz,
                     tdr_per_frequency_db_per_m=decay_rate_per_frequency(distances, transfer),
                     distances_m=distances, method=method, source_position=position, rail_theory=track.rail.theory)


def _exudyn_transfer(track: Track, spacing: float, offset: float, distances: np.ndarray, frequency_hz,
                     elements_per_bay: int | None) -> np.ndarray:
    """Transfer receptances of a finite Exudyn track laid for the positions, with absorbing ends."""
    from .track_receptance import linearise_track, transfer_receptance
    before = int(np.ceil((ABSORBING_ENDS_M + _MARGIN_M) / spacing))
    after = int(np.ceil((distances[-1] + _MARGIN_M + ABSORBING_ENDS_M) / spacing)) + 1
    laid = track.with_sleeper_count(before + after)
    if elements_per_bay is not None:
        laid = dataclasses.replace(laid, elements_per_bay=elements_per_bay)
    source = laid.supports[before].position_m + offset
    linear = linearise_track(laid, absorbing_ends_m=ABSORBING_ENDS_M)
    return transfer_receptance(linear, frequency_hz, source, source + distances)


def plot_decay_rate(results: list[DecayRate], path: str | Path, *, labels: list[str] | None = None,
                    title: str = "Vertical track decay rate") -> None:
    """Plot band decay rates against frequency (log axes), one line per result.

    Parameters
    ----------
    results : list of DecayRate
        The decay rates to draw.
    path : str or pathlib.Path
        The image file to write (PNG).
    labels : list of str, optional
        One legend entry per result (default: its rail theory and method).
    title : str
        The figure's title.
    """
    from .plots import decay_rate_figure
    figure = decay_rate_figure(results, labels=labels, title=title)
    figure.savefig(path, dpi=120)
    import matplotlib.pyplot as plt
    plt.close(figure)
