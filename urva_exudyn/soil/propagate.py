"""From sleeper force histories to ground motion at surface receivers (paper section 3.1).

Steps (all vectorised, chunked over frequency so memory stays bounded):

1. Check the record: a uniform time grid, finite forces, one row per sleeper.
2. Fourier transform of each sleeper force.  The record is split into its
   first value F0 (the static load at the start; the ground is taken at rest
   under it, like the track model's static equilibrium) and the rest
   F1 = F - F0, which starts at zero.  F1 is padded: held at its last value
   for a delay D (the slowest arrival r_max / c_slow plus 0.05 s, c_slow the
   soil model's slowest speed: gamma Cr with the paper's or the exact Green's
   function, 0.7 times the slowest Rayleigh speed with the layered one),
   brought back to zero by a raised-cosine ramp (0.05 s), then zeros for D
   again, then zeros up to a fast FFT length.  No window touches the record itself;
   the periodic extension is continuous, and whatever the ramp radiates
   arrives after the record and dies out before the wrap-around.  F0 enters
   the zero-frequency bin (its response is the static one).
3. The spectrum is low-passed by a raised-cosine taper from
   ``lowpass_start_fraction * f_max`` to ``f_max`` (the subdisk mesh is only
   valid up to f_max, eq. 11); nothing above f_max is computed.
4. Each sleeper is a rigid foundation (eq. 7-10) split into subdisks; the
   sleepers are independent (paper: no coupling through the soil; the soil
   model's ``coupling=True``: all sleepers coupled, ``coupling.py``); every
   subdisk radiates with the soil model's Green's function (the paper's
   eq. 4 / Table 1 with constant-Q damping; the exact halfspace, ``lamb.py``;
   a layered halfspace, ``layered_green.py``).
5. Inverse FFT: vertical displacement, and velocity as i omega times it
   (the paper derives the model displacement, section 4).

The transfer of step 4 is computed at every frequency of the padded record
(``transfer_grid="record"``, the default), or on the grid of its own impulse
response, whose span is D, and resampled (``"response"``, faster on long
records: :func:`response_transfer`).

Sign convention: ``sleeper_forces_n`` is the force that a sleeper puts on the
ground, positive DOWNWARD (compression: the tram's weight gives positive
forces); displacement and velocity are positive UPWARD, so a
static load gives a negative displacement.  The force is applied to the whole
sleeper as it is (the paper's reading; no factor 2 for a second rail).
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np
import scipy.fft

from ..errors import InputError
from ..kept import Kept
from .foundation import RectangleMesh, advise_mesh, check_mesh, foundation_response, transfer_to_points
from .model import GroundModel, as_ground_model

__all__ = ["TAIL_S", "RAMP_S", "EXACT_BELOW_HZ", "GroundMotion", "RecordSpectra", "check_record", "record_spectra",
           "record_from_spectra", "lowpass_taper", "receiver_spectra", "PRECURSOR_S", "TRANSFER_GRIDS",
           "response_samples", "response_transfer", "TransferCache", "TRANSFERS", "propagate",
           "SurfaceMap", "surface_map"]

#: Extra time after the slowest arrival, and the length of the return ramp (s).
TAIL_S = 0.05
RAMP_S = 0.05
#: the time before zero that a resampled transfer's impulse response keeps, s: the precursor of
#: constant-Q damping (not causal) and the ringing of the low-pass taper (:func:`response_transfer`)
PRECURSOR_S = 0.2
#: where ``propagate`` computes the transfer (see its ``transfer_grid``)
TRANSFER_GRIDS = ("response", "record")
#: below this frequency (Hz) a resampled transfer is computed at the record's own frequencies: constant-Q
#: damping makes H jump at f = 0 (real there, complex just above), a 1/t tail that no response span holds
EXACT_BELOW_HZ = 10.0
#: bound on the values of one block of resampled impulse responses
RESAMPLE_BLOCK_VALUES = 2**22


def response_samples(delay_s: float, time_step_s: float) -> int:
    """Samples of a transfer's impulse response: the delay D of the padding (module docstring, step 2)
    plus :data:`PRECURSOR_S`, rounded up to a fast FFT length.

    Parameters
    ----------
    delay_s : float
        D, s: the slowest arrival plus :data:`TAIL_S`.
    time_step_s : float
        Sampling step, s.

    Returns
    -------
    int
        The impulse response's length in samples.
    """
    return scipy.fft.next_fast_len(int(math.ceil((delay_s + PRECURSOR_S) / time_step_s)), real=True)


@dataclass(frozen=True)
class GroundMotion:
    """Vertical ground motion at surface receivers (positive up).

    Attributes
    ----------
    time_s : numpy.ndarray
        (n_t,) the record's time grid, s.
    displacement_m : numpy.ndarray
        (n_receivers, n_t) vertical displacement, m, positive up.
    velocity_m_s : numpy.ndarray
        (n_receivers, n_t) vertical velocity, m/s, positive up.
    receivers_xy_m : numpy.ndarray
        (n_receivers, 2) x along the track and y from the centreline, m.
    mesh : RectangleMesh
        The subdisk mesh of one sleeper.
    frequency_max_hz : float
        Nothing above it is in the result, Hz.
    lowpass_start_hz : float
        The raised-cosine taper runs from here to ``frequency_max_hz``, Hz.
    n_fft : int
        FFT length of the padded record.
    padding_s : float
        Hold, ramp and zeros appended to the record before rounding to ``n_fft``, s.
    ramp_s : float
        Length of the raised-cosine return ramp, s.
    padding : str
        What was done to the record, in words.
    model : GroundModel or None
        The soil model that computed it.
    """

    time_s: np.ndarray             # (n_t,)
    displacement_m: np.ndarray     # (n_receivers, n_t)
    velocity_m_s: np.ndarray       # (n_receivers, n_t)
    receivers_xy_m: np.ndarray     # (n_receivers, 2): x along the track, y from the centreline
    mesh: RectangleMesh            # subdisk mesh of one sleeper
    frequency_max_hz: float        # nothing above is in the result
    lowpass_start_hz: float        # raised-cosine taper from here to frequency_max_hz
    n_fft: int                     # FFT length of the padded record
    padding_s: float               # hold + ramp + zeros appended to the record (before FFT rounding)
    ramp_s: float
    padding: str                   # what was done to the record, in words
    model: GroundModel | None = None   # the soil model that computed it


@dataclass(frozen=True)
class RecordSpectra:
    """Padded, transformed sleeper forces (see module docstring, step 2).

    Attributes
    ----------
    frequency_hz : numpy.ndarray
        (n_fft // 2 + 1,) the rfft frequencies, Hz.
    spectra : numpy.ndarray
        (n_sleepers, n_freq) complex rfft (unnormalised) of F0 + padded F1, N.
    n_fft : int
        FFT length.
    n_record : int
        Samples of the record itself.
    time_step_s : float
        Sampling step, s.
    padding_s : float
        Hold, ramp and zeros appended (before rounding to a fast FFT length), s.
    ramp_s : float
        Length of the return ramp, s.
    """

    frequency_hz: np.ndarray       # (n_fft // 2 + 1,)
    spectra: np.ndarray            # (n_sleepers, n_freq) complex, rfft of F0 + padded F1
    n_fft: int
    n_record: int
    time_step_s: float
    padding_s: float
    ramp_s: float


def check_record(time_s, forces_n, *, name: str = "sleeper_forces_n") -> tuple[np.ndarray, np.ndarray, float]:
    """A uniform time grid and a finite (n_sleepers, n_times) force record, or InputError.

    Parameters
    ----------
    time_s : array_like
        (n_t,) times, s: at least 4, increasing with a uniform step (within 1e-6 of it).
    forces_n : array_like
        (n_sleepers, n_t) forces, N (a 1D record is one sleeper).
    name : str
        Field name of the forces in messages.

    Returns
    -------
    tuple
        (time (n_t,), forces (n_sleepers, n_t), time step in s).

    Raises
    ------
    InputError
        Too few, non-finite, non-increasing or non-uniform times; forces of the
        wrong shape or with NaN or inf, naming the first bad entry.
    """
    t = np.asarray(time_s, dtype=float)
    if t.ndim != 1 or t.size < 4:
        raise InputError("must be a 1D array of at least 4 times", field="time_s", value=t.shape)
    if not np.all(np.isfinite(t)):
        k = int(np.flatnonzero(~np.isfinite(t))[0])
        raise InputError("must be finite", field=f"time_s[{k}]", value=float(t[k]))
    steps = np.diff(t)
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0:
        raise InputError("must increase", field="time_s", value=(float(t[0]), float(t[-1])))
    bad = np.flatnonzero(np.abs(steps - dt) > 1e-6 * dt)
    if bad.size:
        k = int(bad[0])
        raise InputError(f"time step must be uniform (mean {dt:.6g} s); resample the record first",
                         field=f"time_s[{k + 1}] - time_s[{k}]", value=float(steps[k]))
    f = np.asarray(forces_n, dtype=float)
    if f.ndim == 1:
        f = f[None, :]
    if f.ndim != 2 or f.shape[1] != t.size:
        raise InputError(f"must have shape (n_sleepers, {t.size}) to match time_s", field=name,
                         value=f.shape)
    if not np.all(np.isfinite(f)):
        s, k = (int(v[0]) for v in np.nonzero(~np.isfinite(f)))
        raise InputError("must be finite (NaN or inf in the record)", field=f"{name}[{s}, {k}]",
                         value=float(f[s, k]))
    return t, f, float(dt)


def record_spectra(forces_n: np.ndarray, time_step_s: float, delay_s: float,
                   ramp_s: float = RAMP_S) -> RecordSpectra:
    """Transform a force record with the padding of step 2 (module docstring).

    Loses nothing: ``record_from_spectra`` of the result gives the record back.

    Parameters
    ----------
    forces_n : numpy.ndarray
        (n_sleepers, n_t) forces, N.
    time_step_s : float
        Sampling step, s.
    delay_s : float
        The hold at the record's last value, and the zeros after the ramp, s.
    ramp_s : float
        Raised-cosine ramp back to zero, s (at least two samples).

    Returns
    -------
    RecordSpectra
        The spectra and their frequency grid.
    """
    n_s, n_t = forces_n.shape
    n_delay = int(math.ceil(delay_s / time_step_s))
    n_ramp = max(2, int(math.ceil(ramp_s / time_step_s)))
    n_fft = scipy.fft.next_fast_len(n_t + 2 * n_delay + n_ramp, real=True)
    f0 = forces_n[:, :1]
    padded = np.zeros((n_s, n_fft))
    padded[:, :n_t] = forces_n - f0
    last = padded[:, n_t - 1:n_t]
    padded[:, n_t:n_t + n_delay] = last
    ramp = 0.5 * (1.0 + np.cos(np.pi * (np.arange(1, n_ramp + 1) / n_ramp)))
    padded[:, n_t + n_delay:n_t + n_delay + n_ramp] = last * ramp
    spectra = scipy.fft.rfft(padded, axis=1)
    spectra[:, 0] += f0[:, 0] * n_fft
    freq = scipy.fft.rfftfreq(n_fft, time_step_s)
    return RecordSpectra(freq, spectra, n_fft, n_t, time_step_s,
                         (2 * n_delay + n_ramp) * time_step_s, n_ramp * time_step_s)


def record_from_spectra(spectra: np.ndarray, n_fft: int, n_record: int) -> np.ndarray:
    """Inverse of ``record_spectra`` on the record's time span: irfft, first n_record samples.

    Parameters
    ----------
    spectra : numpy.ndarray
        (..., n_fft // 2 + 1) complex spectra (as ``RecordSpectra.spectra``).
    n_fft : int
        FFT length.
    n_record : int
        Samples to keep.

    Returns
    -------
    numpy.ndarray
        (..., n_record) real time histories, in the unit of the spectra's record.
    """
    return scipy.fft.irfft(spectra, n=n_fft, axis=-1)[..., :n_record]


def lowpass_taper(frequency_hz, frequency_max_hz: float, start_fraction: float = 0.8) -> np.ndarray:
    """1 up to start_fraction f_max, raised cosine down to 0 at f_max, 0 above.

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies, Hz.
    frequency_max_hz : float
        f_max, Hz.
    start_fraction : float
        Where the taper starts, as a fraction of f_max (1: a sharp cut at f_max).

    Returns
    -------
    numpy.ndarray
        The taper (dimensionless, 0 to 1).
    """
    f = np.asarray(frequency_hz, dtype=float)
    f1 = start_fraction * frequency_max_hz
    if start_fraction >= 1.0:
        return (f <= frequency_max_hz).astype(float)
    x = np.clip((f - f1) / (frequency_max_hz - f1), 0.0, 1.0)
    return np.where(f >= frequency_max_hz, 0.0, 0.5 * (1.0 + np.cos(np.pi * x)))


def _sleeper_mesh(soil, width, length, frequency_max_hz, subdivisions, strict_mesh):
    for name, value in (("sleeper_width_m", width), ("sleeper_length_m", length)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise InputError("must be a finite length > 0 (the track's sleeper size)", field=name,
                             value=value)
    if subdivisions is None:
        return advise_mesh(width, length, frequency_max_hz, soil)
    mesh = RectangleMesh(width, length, *subdivisions)
    check_mesh(mesh, frequency_max_hz, soil, strict=strict_mesh)
    return mesh


def _relative_positions(receivers, sleeper_x, mesh):
    """Folded, de-duplicated receiver-sleeper positions: (unique (n_u, 2), index (n_r, n_s))."""
    rel = np.empty((receivers.shape[0], sleeper_x.size, 2))
    rel[..., 0] = np.abs(receivers[:, None, 0] - sleeper_x[None, :])
    rel[..., 1] = np.abs(receivers[:, None, 1])
    inside = (rel[..., 0] < 0.5 * mesh.length_x_m) & (rel[..., 1] < 0.5 * mesh.length_y_m)
    if np.any(inside):
        r, s = (int(v[0]) for v in np.nonzero(inside))
        raise InputError(f"lies inside sleeper {s} (centred at x = {sleeper_x[s]:g} m, "
                         f"{mesh.length_x_m:g} m x {mesh.length_y_m:g} m); receivers must be "
                         "outside the sleepers", field=f"receivers_xy_m[{r}]",
                         value=tuple(receivers[r].tolist()))
    key = np.round(rel.reshape(-1, 2) / (1e-9 + 1e-12 * np.abs(rel).max()))
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return rel.reshape(-1, 2)[first], inverse.reshape(receivers.shape[0], sleeper_x.size)


def receiver_spectra(frequency_hz, force_spectra, sleeper_x_m, soil, receivers_xy_m,
                     mesh: RectangleMesh, *, progress=None) -> np.ndarray:
    """Upward displacement spectra (n_receivers, n_f) from downward sleeper force spectra (n_s, n_f).

    Sleepers independent: u_r(f) = -sum_s H(x_r - x_s, f) F_s(f), with H the
    rigid-sleeper transfer (``transfer_to_points``) of the soil model ``soil``.
    Loops over blocks of frequencies only; within a block everything is numpy
    broadcasting.

    Parameters
    ----------
    frequency_hz : array_like
        (n_f,) frequencies, Hz.
    force_spectra : numpy.ndarray
        (n_sleepers, n_f) complex spectra of the downward sleeper forces, N.
    sleeper_x_m : array_like
        (n_sleepers,) sleeper centres on the centreline, m.
    soil : GroundModel, Soil or LayeredSoil
        The soil model.
    receivers_xy_m : array_like
        (n_receivers, 2) receivers (x, y), m, outside the sleepers.
    mesh : RectangleMesh
        The subdisk mesh of one sleeper.
    progress : tqdm.tqdm, optional
        Advanced by the number of frequencies of each block.

    Returns
    -------
    numpy.ndarray
        (n_receivers, n_f) complex spectra of the upward displacement, m (with the force spectra's
        normalisation).

    Raises
    ------
    InputError
        A receiver inside a sleeper.
    """
    model = as_ground_model(soil)
    f = np.asarray(frequency_hz, dtype=float)
    receivers = np.asarray(receivers_xy_m, dtype=float)
    sleeper_x = np.asarray(sleeper_x_m, dtype=float)
    unique, index = _relative_positions(receivers, sleeper_x, mesh)
    step = _frequency_step(model, mesh, unique, index, f.size)
    blocks = TRANSFERS.blocks(model, mesh, f, unique, step)
    return _applied(blocks, index, force_spectra, progress)


def _frequency_step(model, mesh, points_xy, index, n_f: int) -> int:
    """Frequencies per block of a transfer, within the soil model's bound on a temporary block."""
    per_frequency = max(points_xy.shape[0] * mesh.n_subdisks, index.size)
    return max(1, min(n_f, 4 * model.block_elements // per_frequency))


def _applied(blocks, index, force_spectra, progress=None) -> np.ndarray:
    """u_r(f) = -sum_s H(x_r - x_s, f) F_s(f): the transfer's blocks (each (n_fc, n_u)) on the force spectra."""
    out = np.empty((index.shape[0], force_spectra.shape[1]), dtype=complex)
    start = 0
    for h in blocks:
        fs = force_spectra[:, start:start + h.shape[0]]
        out[:, start:start + h.shape[0]] = -np.einsum("frs,sf->rf", h[:, index], fs)
        start += h.shape[0]
        if progress is not None:
            progress.update(h.shape[0])
    return out


def response_transfer(model, mesh, points_xy, time_step_s: float, n_response: int, n_fft: int,
                      frequency_index, frequency_max_hz: float, lowpass_start_fraction: float,
                      progress=None) -> np.ndarray:
    """The tapered transfer H(x, f) at the record's frequencies, from H on the response's own grid.

    H is computed at the frequencies of ``n_response`` samples, rfftfreq(n_response, dt), up to
    f_max and times the low-pass taper; its inverse FFT is the band-limited impulse response over
    n_response dt, of which the last :data:`PRECURSOR_S` are read as times before zero (the
    precursor of constant-Q damping and of the taper).  Zero-padded to ``n_fft`` samples and
    transformed, it gives H at the record's frequencies rfftfreq(n_fft, dt).  This is exact when
    the impulse response lies within [-PRECURSOR_S, n_response dt - PRECURSOR_S], as the record's
    padding assumes (module docstring, step 2), and takes n_fft / n_response times fewer Green's
    function evaluations and rigid solves.  Constant-Q damping breaks it near f = 0 (H is real at
    0 and complex just above: a tail like 1/t), so below :data:`EXACT_BELOW_HZ` H is computed at
    the record's own frequencies (on a 4 s pass-by this took the velocity's difference from 0.4-3.8 %
    to 0.05-0.3 % with the paper's law, and from 9-27 % to 0.2-0.6 % with a slow layer).

    Parameters
    ----------
    model : GroundModel
        The soil model.
    mesh : RectangleMesh
        The subdisk mesh of one sleeper.
    points_xy : numpy.ndarray
        (n_u, 2) receiver positions relative to a sleeper's centre, m.
    time_step_s : float
        The record's sampling step, s.
    n_response : int
        Samples of the impulse response (at most ``n_fft``).
    n_fft : int
        FFT length of the padded record.
    frequency_index : array_like of int
        The wanted bins of rfftfreq(n_fft, dt).
    frequency_max_hz, lowpass_start_fraction : float
        The low-pass taper (:func:`lowpass_taper`).
    progress : tqdm.tqdm, optional
        Reset to the number of frequencies computed, and advanced by them.

    Returns
    -------
    numpy.ndarray
        (len(frequency_index), n_u) complex transfer times the taper, m/N.
    """
    f = scipy.fft.rfftfreq(n_response, time_step_s)
    taper = lowpass_taper(f, frequency_max_hz, lowpass_start_fraction)
    kept = np.flatnonzero(taper > 0)
    step = _frequency_step(model, mesh, points_xy, np.empty(0), kept.size)
    index = np.asarray(frequency_index, dtype=int)
    fine = index / (n_fft * time_step_s)
    low = np.flatnonzero(fine < EXACT_BELOW_HZ)
    if progress is not None:
        progress.reset(total=kept.size + low.size)
    coarse = np.zeros((f.size, points_xy.shape[0]), dtype=complex)
    if kept.size:
        half_diagonal = 0.5 * math.hypot(mesh.length_x_m, mesh.length_y_m)
        model.green.prepare(f[kept], float(np.max(np.hypot(points_xy[:, 0], points_xy[:, 1]))) + half_diagonal)
        blocks = TRANSFERS.blocks(model, mesh, f[kept], points_xy, step)
        coarse[kept] = np.concatenate(blocks) * taper[kept, None]
        if progress is not None:
            progress.update(kept.size)
    n_pre = min(n_response // 2, int(math.ceil(PRECURSOR_S / time_step_s)))
    out = np.empty((index.size, points_xy.shape[0]), dtype=complex)
    columns = max(1, RESAMPLE_BLOCK_VALUES // n_fft)
    for c in range(0, points_xy.shape[0], columns):
        impulse = scipy.fft.irfft(coarse[:, c:c + columns], n=n_response, axis=0)
        padded = np.zeros((n_fft, impulse.shape[1]))
        padded[:n_response - n_pre] = impulse[:n_response - n_pre]
        padded[n_fft - n_pre:] = impulse[n_response - n_pre:]
        out[:, c:c + columns] = scipy.fft.rfft(padded, axis=0)[index]
    if low.size:
        direct = np.concatenate(TRANSFERS.blocks(model, mesh, fine[low], points_xy, step))
        out[low] = direct * lowpass_taper(fine[low], frequency_max_hz, lowpass_start_fraction)[:, None]
        if progress is not None:
            progress.update(low.size)
    return out


class TransferCache:
    """The rigid-sleeper transfers of recent soil stages, kept for the next pass-by on the same ground.

    :func:`receiver_spectra`'s transfer H(x_r - x_s, f) depends only on the
    soil model, the subdisk mesh, the frequencies and the receiver-sleeper
    positions, not on the forces: the diagnosis's track and source effects
    (a new pass-by of the same run on the same soil, hence the same time grid
    and sleepers) reuse it.  Entries are keyed by value (a soil model that
    cannot be hashed is never kept); the least recently used go first beyond
    ``max_bytes``.  One cache per process (:data:`TRANSFERS`); the blocks are
    the same arrays a fresh computation gives, block for block.

    Parameters
    ----------
    max_bytes : int
        Largest total size of the kept transfers, bytes (0: keep none).
    """

    def __init__(self, max_bytes: int = 256 * 2**20):
        self._kept = Kept(int(max_bytes), size=lambda blocks: sum(h.nbytes for h in blocks))

    @property
    def max_bytes(self) -> int:
        """Largest total size of the kept transfers, bytes (settable; 0: keep none)."""
        return self._kept.max_size

    @max_bytes.setter
    def max_bytes(self, value: int) -> None:
        self._kept.max_size = int(value)

    @property
    def hits(self) -> int:
        """Transfers served from the cache."""
        return self._kept.hits

    @property
    def misses(self) -> int:
        """Transfers computed."""
        return self._kept.misses

    def blocks(self, model, mesh: RectangleMesh, frequency_hz: np.ndarray, points_xy: np.ndarray,
               step: int) -> list[np.ndarray]:
        """The transfer to ``points_xy`` (n_u, 2) in blocks of ``step`` frequencies, each (n_fc, n_u) complex.

        Parameters
        ----------
        model : GroundModel
            The soil model.
        mesh : RectangleMesh
            The subdisk mesh of one sleeper.
        frequency_hz : numpy.ndarray
            (n_f,) frequencies, Hz.
        points_xy : numpy.ndarray
            (n_u, 2) receiver positions relative to a sleeper's centre, m.
        step : int
            Frequencies per block.

        Returns
        -------
        list of numpy.ndarray
            The blocks, in frequency order (read only: shared with later calls).
        """
        key = self._key(model, mesh, frequency_hz, points_xy, step)
        kept = self._kept.get(key) if key is not None else None
        if kept is not None:
            return kept
        if key is None:
            self._kept.misses += 1
        blocks = []
        for start in range(0, frequency_hz.size, step):
            h = transfer_to_points(foundation_response(mesh, model, frequency_hz[start:start + step]), points_xy)
            h.flags.writeable = False
            blocks.append(h)
        if key is not None:
            self._kept.put(key, blocks)
        return blocks

    @staticmethod
    def _key(model, mesh, frequency_hz, points_xy, step):
        try:
            hash((model, mesh))
        except TypeError:                                   # a soil model with unhashable parts: not kept
            return None
        digest = hashlib.blake2b(np.ascontiguousarray(frequency_hz).tobytes(), digest_size=16)
        digest.update(np.ascontiguousarray(points_xy).tobytes())
        return model, mesh, int(step), frequency_hz.size, points_xy.shape, digest.hexdigest()

    def clear(self) -> None:
        """Forget every kept transfer."""
        self._kept.clear()


#: this process's cache of soil transfers (:class:`TransferCache`)
TRANSFERS = TransferCache()


def propagate(time_s, sleeper_forces_n, sleeper_x_m, soil, receivers_xy_m, *,
              sleeper_width_m: float, sleeper_length_m: float, frequency_max_hz: float = 500.0,
              lowpass_start_fraction: float = 0.8, subdivisions: tuple[int, int] | None = None,
              strict_mesh: bool = False, quiet: bool = True, transfer_grid: str = "record") -> GroundMotion:
    """Ground motion at surface receivers from sleeper force histories (section 3.1).

    Parameters
    ----------
    time_s : array (n_t,)
        Uniform time grid, s.
    sleeper_forces_n : array (n_sleepers, n_t)
        Force on the ground, N, positive downward.
    sleeper_x_m : array (n_sleepers,)
        Sleeper centres on the centreline y = 0, m; long side along y.
    soil : GroundModel, Soil or LayeredSoil
        The soil model (:mod:`~urva_exudyn.soil.model`: Green's function,
        self-term, Richardson extrapolation, coupling of the sleepers); a soil
        or profile means its default model (the paper's law for a homogeneous
        soil).
    receivers_xy_m : array (n, 2)
        Points (x along the track, y from the centreline), m, outside the sleepers.
    sleeper_width_m, sleeper_length_m : float
        The track's sleeper size, m (along x and along y).
    frequency_max_hz : float
        Nothing above is computed; the subdisk mesh is advised for it (eq. 11).
    lowpass_start_fraction : float
        Raised-cosine taper from this fraction of ``frequency_max_hz`` to it.
    subdivisions : (n_x, n_y), optional
        Subdisk mesh of a sleeper (default: advised for ``frequency_max_hz``,
        eq. 11); a mesh that breaks the rules of eq. 11 warns, or raises with
        ``strict_mesh``.
    strict_mesh : bool
        A given mesh that breaks the rules of eq. 11 is an InputError, not a
        :class:`~urva_exudyn.soil.foundation.MeshWarning`.
    quiet : bool
        No progress bar.
    transfer_grid : {"record", "response"}
        Where the soil's transfer is computed: "record" (default) at each of
        the padded record's frequencies; "response" at the frequencies of its
        own impulse response (the delay D of the padding plus
        :data:`PRECURSOR_S`), resampled to the record's, except below
        :data:`EXACT_BELOW_HZ` (:func:`response_transfer`): about
        n_fft / n_response times fewer evaluations.  On a 4 s pass-by over
        60 sleepers (``benchmarks/bench_transfer_grid.py``) it took 0.17 of
        the time with the paper's law and 0.22 with a 0.9 m layer at 75 m/s,
        and the velocity at 2, 8 and 20 m differed by 0.05-0.3 % and
        0.2-0.6 % (RMS).  With coupling it is always "record".  The
        diagnosis's start searches of soil effects use "response".

    Returns
    -------
    GroundMotion
        Vertical displacement (m) and velocity (m/s), positive up.  See the
        module docstring for padding, taper and sign convention.

    Raises
    ------
    InputError
        A bad record (:func:`check_record`), sleeper positions or receivers; a
        receiver inside a sleeper; ``frequency_max_hz`` outside (0, Nyquist];
        ``lowpass_start_fraction`` outside (0, 1]; a bad sleeper size or mesh;
        coupling beyond its bound on the unknowns.
    """
    model = as_ground_model(soil)
    t, forces, dt = check_record(time_s, sleeper_forces_n)
    sleeper_x = np.atleast_1d(np.asarray(sleeper_x_m, dtype=float))
    if sleeper_x.shape != (forces.shape[0],) or not np.all(np.isfinite(sleeper_x)):
        raise InputError(f"must be {forces.shape[0]} finite positions (one per force row)",
                         field="sleeper_x_m", value=sleeper_x.shape)
    receivers = np.asarray(receivers_xy_m, dtype=float)
    if receivers.ndim == 1 and receivers.size == 2:
        receivers = receivers[None, :]
    if receivers.ndim != 2 or receivers.shape[1] != 2 or not np.all(np.isfinite(receivers)):
        raise InputError("must be an (n, 2) array of finite (x, y) in m", field="receivers_xy_m",
                         value=receivers.shape)
    _check_band(dt, frequency_max_hz, lowpass_start_fraction)
    if transfer_grid not in TRANSFER_GRIDS:
        raise InputError("must be \"response\" (the transfer on its impulse response's grid, resampled) "
                         "or \"record\" (at every frequency of the padded record)", field="transfer_grid",
                         value=transfer_grid)
    mesh = _sleeper_mesh(model, sleeper_width_m, sleeper_length_m, frequency_max_hz, subdivisions,
                         strict_mesh)
    r_max = (np.max(np.hypot(receivers[:, None, 0] - sleeper_x[None, :], np.abs(receivers[:, None, 1])))
             + 0.5 * math.hypot(sleeper_width_m, sleeper_length_m))
    delay = r_max / model.slowest_speed_m_s + TAIL_S
    record = record_spectra(forces, dt, delay)
    taper = lowpass_taper(record.frequency_hz, frequency_max_hz, lowpass_start_fraction)
    keep = np.flatnonzero(taper > 0)
    n_response = response_samples(delay, dt)
    resampled = transfer_grid == "response" and not model.coupling and n_response < record.n_fft
    progress = None
    if not quiet:
        from tqdm import tqdm
        progress = tqdm(total=keep.size, desc="soil", unit="freq")
    spectra = np.zeros((receivers.shape[0], record.frequency_hz.size), dtype=complex)
    if resampled:
        unique, index = _relative_positions(receivers, sleeper_x, mesh)
        h = response_transfer(model, mesh, unique, dt, n_response, record.n_fft, keep, frequency_max_hz,
                              lowpass_start_fraction, progress)
        step = _frequency_step(model, mesh, unique, index, keep.size)
        spectra[:, keep] = _applied([h[k:k + step] for k in range(0, keep.size, step)], index,
                                    record.spectra[:, keep])
        grid = (f"the transfer computed at the {n_response}-sample impulse response's frequencies "
                f"({n_response * dt:.3g} s) and resampled to the record's")
    else:
        model.green.prepare(record.frequency_hz[keep], r_max)
        grid = "the transfer computed at the record's frequencies"
        if model.coupling:
            from .coupling import coupled_receiver_spectra

            _relative_positions(receivers, sleeper_x, mesh)       # receivers outside the sleepers
            spectra[:, keep] = coupled_receiver_spectra(
                record.frequency_hz[keep], record.spectra[:, keep] * taper[keep], sleeper_x, model,
                receivers, mesh, progress=progress)
        else:
            spectra[:, keep] = receiver_spectra(record.frequency_hz[keep],
                                                record.spectra[:, keep] * taper[keep], sleeper_x, model,
                                                receivers, mesh, progress=progress)
    if progress is not None:
        progress.close()
    omega = 2.0 * np.pi * record.frequency_hz
    displacement = record_from_spectra(spectra, record.n_fft, t.size)
    velocity = record_from_spectra(1j * omega * spectra, record.n_fft, t.size)
    words = (f"record split into its first value (static) and the rest; the rest held at its last "
             f"value, returned to zero by a {record.ramp_s:.3g} s raised-cosine ramp and zero-padded "
             f"to {record.n_fft} samples ({record.padding_s:.3g} s appended before rounding); "
             f"no window on the record; raised-cosine low-pass from "
             f"{lowpass_start_fraction * frequency_max_hz:g} to {frequency_max_hz:g} Hz; {grid}")
    return GroundMotion(t, displacement, velocity, receivers, mesh, float(frequency_max_hz),
                        float(lowpass_start_fraction * frequency_max_hz), record.n_fft,
                        record.padding_s, record.ramp_s, words, model)


def _grid_motion(t, forces, dt, sleeper_x, model: GroundModel, receivers, frame_index, width, length,
                 frequency_max_hz, lowpass_start_fraction, subdivisions, points_per_block):
    """Displacement and velocity (n_frames, n_receivers) at the samples ``frame_index`` of the record.

    ``propagate``'s padding, taper and transfer, with the inverse real DFT
    x[n] = (1/N) sum_k w_k Re(X_k exp(2 pi i k n / N)) (w_k = 2, 1 for the
    zero and Nyquist bins) evaluated at the frames only.
    """
    _check_band(dt, frequency_max_hz, lowpass_start_fraction)
    mesh = _sleeper_mesh(model, width, length, frequency_max_hz, subdivisions, False)
    r_max = (np.max(np.hypot(receivers[:, None, 0] - sleeper_x[None, :], np.abs(receivers[:, None, 1])))
             + 0.5 * math.hypot(width, length))
    record = record_spectra(forces, dt, r_max / model.slowest_speed_m_s + TAIL_S)
    taper = lowpass_taper(record.frequency_hz, frequency_max_hz, lowpass_start_fraction)
    keep = np.flatnonzero(taper > 0)
    unique, index = _relative_positions(receivers, sleeper_x, mesh)
    model.green.prepare(record.frequency_hz[keep], r_max)
    n_r, n_s = index.shape
    displacement = np.zeros((frame_index.size, n_r))
    velocity = np.zeros((frame_index.size, n_r))
    n = record.n_fft
    step = max(1, min(keep.size, 4 * model.block_elements // max(unique.shape[0], points_per_block * n_s)))
    for k0 in range(0, keep.size, step):
        k = keep[k0:k0 + step]
        fk = record.frequency_hz[k]
        response = foundation_response(mesh, model, fk)
        h = transfer_to_points(response, unique)                                  # (n_k, n_u)
        fs = record.spectra[:, k] * taper[k]                                       # (n_s, n_k)
        weight = np.where((k == 0) | (2 * k == n), 1.0, 2.0) / n
        kernel = weight[:, None] * np.exp(2j * np.pi * np.outer(k, frame_index) / n)  # (n_k, n_fr)
        kernel_v = (2j * np.pi * fk)[:, None] * kernel
        for p0 in range(0, n_r, points_per_block):
            block = index[p0:p0 + points_per_block]
            spectra = -np.einsum("frs,sf->rf", h[:, block], fs)                       # (n_b, n_k)
            displacement[:, p0:p0 + points_per_block] += (spectra @ kernel).real.T
            velocity[:, p0:p0 + points_per_block] += (spectra @ kernel_v).real.T
    words = (f"record split into its first value (static) and the rest; the rest held at its last "
             f"value, returned to zero by a {record.ramp_s:.3g} s raised-cosine ramp and zero-padded "
             f"to {record.n_fft} samples ({record.padding_s:.3g} s appended before rounding); "
             f"no window on the record; raised-cosine low-pass from "
             f"{lowpass_start_fraction * frequency_max_hz:g} to {frequency_max_hz:g} Hz")
    return displacement, velocity, words


@dataclass(frozen=True)
class SurfaceMap:
    """Vertical surface motion on a grid at selected frame times (paper Figure 4).

    Attributes
    ----------
    x_m : numpy.ndarray
        (n_x,) grid positions along the track, m.
    y_m : numpy.ndarray
        (n_y,) grid positions from the centreline, m.
    time_s : numpy.ndarray
        (n_frames,) frame times, s.
    displacement_m : numpy.ndarray
        (n_frames, n_y, n_x) vertical displacement, m, positive up; NaN inside a sleeper.
    velocity_m_s : numpy.ndarray
        (n_frames, n_y, n_x) vertical velocity, m/s; NaN inside a sleeper.
    sleeper_x_m : numpy.ndarray
        Sleeper centres, m.
    sleeper_width_m, sleeper_length_m : float
        The sleeper size, m (along x and along y).
    padding : str
        What was done to the record, in words.
    """

    x_m: np.ndarray                # (n_x,) along the track
    y_m: np.ndarray                # (n_y,) from the centreline
    time_s: np.ndarray             # (n_frames,)
    displacement_m: np.ndarray     # (n_frames, n_y, n_x), positive up
    velocity_m_s: np.ndarray       # (n_frames, n_y, n_x)
    sleeper_x_m: np.ndarray
    sleeper_width_m: float
    sleeper_length_m: float
    padding: str


def surface_map(time_s, sleeper_forces_n, sleeper_x_m, soil, x_m, y_m, *,
                sleeper_width_m: float, sleeper_length_m: float, n_frames: int = 100,
                time_window_s: tuple[float, float] | None = None, frequency_max_hz: float = 500.0,
                lowpass_start_fraction: float = 0.8, subdivisions: tuple[int, int] | None = None,
                points_per_block: int = 512) -> SurfaceMap:
    """Surface motion on the grid x_m x y_m at ``n_frames`` times within ``time_window_s``.

    The force record is cut to start one slowest travel time (r_max / c_slow
    + 0.05 s, module docstring) before the window, so that every wave reaching
    the grid within the window is included, and ends with the window.  Grid points inside a
    sleeper are left out (NaN).  The same result as ``propagate`` on all the
    grid's points at once (the padding of the cut record is the whole grid's),
    computed faster: the sleeper's rigid solve once per frequency, the
    transfer once per distinct receiver-sleeper position of the whole grid,
    and the inverse Fourier transform evaluated at the frame times only.
    Memory is bounded whatever the grid: frequencies in blocks of the soil
    model's ``block_elements`` values, the grid in blocks of ``points_per_block``
    points.

    Parameters
    ----------
    time_s : array_like
        (n_t,) uniform time grid, s.
    sleeper_forces_n : array_like
        (n_sleepers, n_t) force on the ground, N, positive downward.
    sleeper_x_m : array_like
        (n_sleepers,) sleeper centres on the centreline y = 0, m.
    soil : GroundModel, Soil or LayeredSoil
        The soil model, as for :func:`propagate`.
    x_m : array_like
        (n_x,) grid positions along the track, m.
    y_m : array_like
        (n_y,) grid positions from the centreline, m.
    sleeper_width_m, sleeper_length_m : float
        The track's sleeper size, m (along x and along y).
    n_frames : int
        Frames, evenly spaced over the window (rounded to record samples, duplicates dropped).
    time_window_s : (float, float), optional
        (start, stop) within the record, s; default the whole record.
    frequency_max_hz : float
        Nothing above is computed, Hz; the mesh is advised for it (eq. 11).
    lowpass_start_fraction : float
        Raised-cosine taper from this fraction of ``frequency_max_hz`` to it.
    subdivisions : (n_x, n_y), optional
        Subdisk mesh of a sleeper (default: advised; a mesh breaking eq. 11 warns).
    points_per_block : int
        Grid points per block of the inverse transform (memory bound).

    Returns
    -------
    SurfaceMap
        Displacement (m) and velocity (m/s) per frame and grid point, positive up.

    Raises
    ------
    InputError
        A bad record, a window outside the record, ``frequency_max_hz`` above
        the record's Nyquist frequency, or a bad sleeper size or mesh.
    """
    model = as_ground_model(soil)
    t, forces, dt = check_record(time_s, sleeper_forces_n)
    x = np.atleast_1d(np.asarray(x_m, dtype=float))
    y = np.atleast_1d(np.asarray(y_m, dtype=float))
    sleeper_x = np.atleast_1d(np.asarray(sleeper_x_m, dtype=float))
    gx, gy = np.meshgrid(x, y)
    points = np.column_stack([gx.ravel(), gy.ravel()])
    inside = np.zeros(points.shape[0], dtype=bool)
    for xs in sleeper_x:   # loop over sleepers, not over points or frequencies
        inside |= ((np.abs(points[:, 0] - xs) < 0.5 * sleeper_width_m)
                   & (np.abs(points[:, 1]) < 0.5 * sleeper_length_m))
    start, stop = (t[0], t[-1]) if time_window_s is None else time_window_s
    if not (t[0] <= start < stop <= t[-1]):
        raise InputError(f"must lie within the record [{t[0]:g}, {t[-1]:g}] s with start < stop",
                         field="time_window_s", value=time_window_s)
    r_max = (np.max(np.hypot(points[:, None, 0] - sleeper_x[None, :], points[:, None, 1]))
             + 0.5 * math.hypot(sleeper_width_m, sleeper_length_m))
    lead = r_max / model.slowest_speed_m_s + TAIL_S
    first = max(0, int(np.searchsorted(t, start - lead)))
    last = int(np.searchsorted(t, stop, side="right"))
    frames = np.unique(np.linspace(np.searchsorted(t, start), last - 1, n_frames).round().astype(int))
    outside = np.flatnonzero(~inside)
    displacement = np.full((frames.size, points.shape[0]), np.nan)
    velocity = np.full((frames.size, points.shape[0]), np.nan)
    padding = ""
    if outside.size:
        d, v, padding = _grid_motion(t[first:last], forces[:, first:last], dt, sleeper_x, model,
                                     points[outside], frames - first, sleeper_width_m,
                                     sleeper_length_m, frequency_max_hz, lowpass_start_fraction,
                                     subdivisions, points_per_block)
        displacement[:, outside] = d
        velocity[:, outside] = v
    shape = (frames.size, y.size, x.size)
    return SurfaceMap(x, y, t[frames], displacement.reshape(shape), velocity.reshape(shape),
                      sleeper_x, sleeper_width_m, sleeper_length_m,
                      f"record cut to [{t[first]:g}, {t[last - 1]:g}] s; " + padding)


def _check_band(dt: float, frequency_max_hz: float, lowpass_start_fraction: float) -> None:
    """The result's band: 0 < f_max <= Nyquist of the record, and a taper start fraction in (0, 1]."""
    nyquist = 0.5 / dt
    if not (math.isfinite(frequency_max_hz) and 0 < frequency_max_hz <= nyquist):
        raise InputError(f"must be in (0, {nyquist:g}] Hz (the record's Nyquist frequency)",
                         field="frequency_max_hz", value=frequency_max_hz)
    if not 0.0 < lowpass_start_fraction <= 1.0:
        raise InputError("must be in (0, 1]", field="lowpass_start_fraction",
                         value=lowpass_start_fraction)
