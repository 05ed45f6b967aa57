"""Track receptance (paper eq. 1), static stiffness and resonance peaks.

The track is built in Exudyn (:func:`urva_exudyn.track.build_track`) and
linearised by Exudyn's own ``ComputeLinearizedSystem``; the axial coordinates
(x, x' of the rail nodes, exactly uncoupled from the vertical ones) are
dropped, and the direct receptance at a point x of the rail is

    H(omega) = b^T (K + j omega D - omega^2 M)^-1 b          (eq. 1)

with b the Hermite shape-function vector of the rail at x (a node above a
sleeper, or mid-span inside an element).  One sparse LU factorisation per
frequency: the one loop over frequency in the package, because each
frequency is a different matrix.

Because K, D and M are linear in the support properties, :class:`LinearTrack`
keeps them as a rail part plus one pattern per support group (railpads,
ballast, sleeper masses), each obtained from Exudyn builds.  Track
identification (:mod:`urva_exudyn.identify`) rescales the patterns without
rebuilding the Exudyn model.

Hysteretic damping (loss factors eta of the rail, the pads, the ballast)
enters as complex stiffness, each element's stiffness times (1 + i eta):

    H(omega) = b^T (K + i K_loss + j omega D - omega^2 M)^-1 b

with K_loss the rail's Exudyn stiffness times eta_r plus each support's
pad and ballast stiffness patterns times its own eta (the patterns of one
support touch only its rail node and its sleeper, so the weighting is exact
for any per-sleeper loss factors).  The receptance works for the
Euler-Bernoulli (ANCF) and the Timoshenko rail alike; the load vector b is
that rail's own interpolation (:class:`urva_exudyn.track.RailInterpolation`).
"""
from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.signal
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import InputError
from .track import RailInterpolation, Track, linearised_matrices

__all__ = ["RECEPTANCE_SLEEPERS", "SCALE_NAMES", "LinearTrack", "ABSORBING_END_LOSS_FACTOR", "linearise_track",
           "Receptance", "position_x", "default_frequencies_hz", "receptance", "receptance_matrix",
           "transfer_receptance", "static_stiffness_n_per_m", "find_peaks_hz", "track_for_receptance",
           "plot_receptance"]

#: sleepers used for receptance work when the caller does not choose: a 20-sleeper
#: track reflects waves from its free rail ends and errs by 20-130 % above 600 Hz;
#: 80 sleepers put the ends 28 m away, and the receptance between 10 and 2000 Hz
#: then agrees with a 160-sleeper track (the test suite checks it to 2 %).
RECEPTANCE_SLEEPERS = 80

#: the support groups whose properties enter K, D and M linearly
SCALE_NAMES = ("k_pad", "c_pad", "k_ballast", "c_ballast", "sleeper_mass")


@dataclass(frozen=True)
class LinearTrack:
    """The vertical track problem M q'' + D q' + K q = f, from Exudyn, split by support group.

    ``K = stiffness_rail + k_pad * stiffness_pad + k_ballast * stiffness_ballast`` with
    the factors relative to the track's own values (1 = as built), and likewise D and M.
    The coordinates are the rail's vertical ones (y and its slope or rotation at
    every node) and the sleepers' heights; matrices in SI units (kg, N/m, N s/m).

    Attributes
    ----------
    track : Track
        The track that was linearised.
    node_x_m : numpy.ndarray
        x of the rail nodes, m.
    rail_dof : numpy.ndarray
        (n_nodes, 2): index of each node's y and y' (or theta) in the reduced system.
    mass_rail, mass_sleeper : scipy.sparse.csc_matrix
        Mass of the rail, and of the sleepers (scaled by ``sleeper_mass``), kg.
    stiffness_rail, stiffness_pad, stiffness_ballast : scipy.sparse.csc_matrix
        Stiffness of the rail, the railpads and the ballast, N/m.
    damping_pad, damping_ballast : scipy.sparse.csc_matrix
        Viscous damping of the railpads and the ballast, N s/m.
    loss_pad, loss_ballast : scipy.sparse.csc_matrix or None
        Each support's pad (ballast) stiffness times its loss factor, N/m; None
        when every loss factor is zero.
    loss_ends : scipy.sparse.csc_matrix or None
        The absorbing rail ends' loss stiffness (see :func:`linearise_track`), N/m.
    """

    track: Track
    node_x_m: np.ndarray
    rail_dof: np.ndarray            # (n_nodes, 2): positions of y and y' (or theta) in the reduced system
    mass_rail: sp.csc_matrix
    mass_sleeper: sp.csc_matrix
    stiffness_rail: sp.csc_matrix
    stiffness_pad: sp.csc_matrix
    stiffness_ballast: sp.csc_matrix
    damping_pad: sp.csc_matrix
    damping_ballast: sp.csc_matrix
    loss_pad: sp.csc_matrix | None = None       # each support's pad stiffness times its loss factor
    loss_ballast: sp.csc_matrix | None = None
    loss_ends: sp.csc_matrix | None = None      # absorbing rail ends (see :func:`linearise_track`)

    def matrices(self, k_pad: float = 1.0, c_pad: float = 1.0, k_ballast: float = 1.0,
                 c_ballast: float = 1.0, sleeper_mass: float = 1.0):
        """(M, K, D) as sparse matrices with the support groups scaled by the given factors.

        Parameters
        ----------
        k_pad, c_pad, k_ballast, c_ballast, sleeper_mass : float
            Factors on the railpad stiffness and damping, the ballast stiffness
            and damping and the sleeper masses, relative to the track's (1 = as built).

        Returns
        -------
        tuple of scipy.sparse.csc_matrix
            Mass (kg), stiffness (N/m) and damping (N s/m).
        """
        mass = self.mass_rail + sleeper_mass * self.mass_sleeper
        stiffness = self.stiffness_rail + k_pad * self.stiffness_pad + k_ballast * self.stiffness_ballast
        damping = c_pad * self.damping_pad + c_ballast * self.damping_ballast
        return mass.tocsc(), stiffness.tocsc(), damping.tocsc()

    def loss_matrix(self, k_pad: float = 1.0, k_ballast: float = 1.0, **_) -> sp.csc_matrix | None:
        """K_loss, the imaginary part of the complex stiffness (None without loss factors).

        The rail's stiffness times its loss factor, plus the pad and ballast
        loss patterns scaled with their stiffness factors (a loss factor
        belongs to its spring: scaling k scales k eta).

        Parameters
        ----------
        k_pad, k_ballast : float
            Factors on the railpad and ballast stiffness (1 = as built).
        **_
            Other scale factors (damping, masses), which do not enter K_loss.

        Returns
        -------
        scipy.sparse.csc_matrix or None
            K_loss, N/m.
        """
        eta_rail = self.track.rail.loss_factor
        parts = [eta_rail * self.stiffness_rail] if eta_rail else []
        parts += [factor * m for factor, m in ((k_pad, self.loss_pad), (k_ballast, self.loss_ballast),
                                               (1.0, self.loss_ends)) if m is not None]
        return sum(parts[1:], parts[0]).tocsc() if parts else None

    @functools.cached_property
    def interpolation(self) -> RailInterpolation:
        """The rail's own shape functions between its nodes (Hermite or Timoshenko)."""
        return RailInterpolation.of(self.track.rail.theory, self.node_x_m)

    def load_vector(self, x_m: float) -> np.ndarray:
        """b: the generalised force of a unit vertical point force at x (also the output map).

        Parameters
        ----------
        x_m : float
            Position along the rail, m.

        Returns
        -------
        numpy.ndarray
            b over the reduced coordinates (1 on heights, m on slopes or rotations).

        Raises
        ------
        InputError
            If ``x_m`` is off the rail.
        """
        if not self.node_x_m[0] <= x_m <= self.node_x_m[-1]:
            raise InputError(f"must lie on the rail, between {self.node_x_m[0]:g} and {self.node_x_m[-1]:g} m",
                             field="position_m", value=x_m)
        interpolation = self.interpolation
        element = interpolation.element_of(x_m)
        b = np.zeros(self.mass_rail.shape[0])
        for (node, kind), weight in zip(interpolation.entries(element), interpolation.weights(element, x_m)):
            b[self.rail_dof[node, kind]] = weight
        return b


#: loss factor at the very ends of an absorbing rail end (it grows as the square of the depth into the zone)
ABSORBING_END_LOSS_FACTOR = 1.0


def linearise_track(track: Track, *, absorbing_ends_m: float = 0.0) -> LinearTrack:
    """Build ``track`` in Exudyn four times and return its linear vertical problem by support group.

    ``absorbing_ends_m`` > 0 adds, in the frequency domain, a rail loss factor
    growing from 0 to 1 (as the square of the depth) over that length at each
    rail end: waves going out are absorbed there instead of coming back, so a
    finite track answers like an endless one even with an undamped rail
    (without it, a 160-sleeper track with an undamped rail on Thompson's
    standard supports still errs by 1-4 dB above 1 kHz).  The time-domain
    pass-by never sees it.

    Parameters
    ----------
    track : Track
        The track to linearise.
    absorbing_ends_m : float
        Length of each absorbing rail end, m; 0 for none.

    Returns
    -------
    LinearTrack
        M, K, D (and the loss patterns) split by support group.
    """
    base = linearised_matrices(track)
    pads = linearised_matrices(track.scaled(k_pad_n_per_m=2.0, c_pad_n_s_per_m=2.0))
    ballast = linearised_matrices(track.scaled(k_ballast_n_per_m=2.0, c_ballast_n_s_per_m=2.0))
    mass = linearised_matrices(track.scaled(sleeper_mass_kg=2.0))
    m0, k0, d0 = base.mass, base.stiffness, base.damping
    stiffness_pad, damping_pad = pads.stiffness - k0, pads.damping - d0
    stiffness_ballast, damping_ballast = ballast.stiffness - k0, ballast.damping - d0
    mass_sleeper = mass.mass - m0
    csc = sp.csc_matrix
    loss_pad, loss_ballast = _loss_patterns(track, base.support_dof, stiffness_pad, stiffness_ballast)
    return LinearTrack(
        track=track, node_x_m=base.node_x_m, rail_dof=base.rail_dof,
        mass_rail=csc(m0 - mass_sleeper), mass_sleeper=csc(mass_sleeper),
        stiffness_rail=csc(k0 - stiffness_pad - stiffness_ballast),
        stiffness_pad=csc(stiffness_pad), stiffness_ballast=csc(stiffness_ballast),
        damping_pad=csc(damping_pad), damping_ballast=csc(damping_ballast),
        loss_pad=loss_pad, loss_ballast=loss_ballast,
        loss_ends=_absorbing_ends(base, k0 - stiffness_pad - stiffness_ballast, absorbing_ends_m))


def _absorbing_ends(base, stiffness_rail: np.ndarray, length_m: float) -> sp.csc_matrix | None:
    """diag(sqrt eta) K_rail diag(sqrt eta) with eta = eta_max (1 - d / length)^2 within ``length_m`` of an end."""
    if not length_m > 0:
        return None
    x = base.node_x_m
    depth = np.clip(1.0 - np.minimum(x - x[0], x[-1] - x) / length_m, 0.0, 1.0)
    weight = np.zeros(stiffness_rail.shape[0])
    weight[base.rail_dof] = (ABSORBING_END_LOSS_FACTOR * depth ** 2)[:, None]
    root = np.sqrt(weight)
    return sp.csc_matrix(root[:, None] * stiffness_rail * root[None, :])


def _loss_patterns(track: Track, support_dof: np.ndarray, stiffness_pad: np.ndarray,
                   stiffness_ballast: np.ndarray) -> tuple[sp.csc_matrix | None, sp.csc_matrix | None]:
    """Each support's pad and ballast stiffness pattern weighted by its own loss factor.

    A pad's pattern couples only its rail node's y and its sleeper, a ballast
    spring's only its sleeper: with w the loss factor on those coordinates,
    diag(sqrt w) P diag(sqrt w) multiplies each support's block by its eta.
    """
    out = []
    for name, pattern, columns in (("pad_loss_factor", stiffness_pad, (0, 1)),
                                   ("ballast_loss_factor", stiffness_ballast, (1,))):
        weight = np.zeros(pattern.shape[0])
        for support, dofs in zip(track.supports, support_dof):
            if not support.missing:
                weight[dofs[list(columns)]] = getattr(support, name)
        if not weight.any():
            out.append(None)
            continue
        root = np.sqrt(weight)
        out.append(sp.csc_matrix(root[:, None] * pattern * root[None, :]))
    return out[0], out[1]


@dataclass(frozen=True)
class Receptance:
    """Direct vertical receptance x/F of the rail at one point (eq. 1), complex, m/N.

    Attributes
    ----------
    frequency_hz : numpy.ndarray
        Frequencies, Hz.
    value_m_per_n : numpy.ndarray
        Complex receptance at each frequency, m/N.
    position_m : float
        Where force and displacement are taken (x along the rail), m.
    position : str
        How the position was named: "sleeper", "midspan" or "x" (given in m).
    """

    frequency_hz: np.ndarray
    value_m_per_n: np.ndarray
    position_m: float
    position: str  # "sleeper" or "midspan" or "x"

    @property
    def magnitude_m_per_n(self) -> np.ndarray:
        """|x/F|, m/N."""
        return np.abs(self.value_m_per_n)

    @property
    def phase_rad(self) -> np.ndarray:
        """The phase of x/F, rad."""
        return np.angle(self.value_m_per_n)

    def peaks_hz(self, **kwargs) -> np.ndarray:
        """Resonance frequencies: local maxima of the magnitude (see :func:`find_peaks_hz`).

        Parameters
        ----------
        **kwargs
            Passed to :func:`find_peaks_hz` (``prominence_db``).

        Returns
        -------
        numpy.ndarray
            Peak frequencies, Hz.
        """
        return find_peaks_hz(self.frequency_hz, self.magnitude_m_per_n, **kwargs)

    @property
    def mobility_m_per_s_per_n(self) -> np.ndarray:
        """The point mobility v/F = j omega x/F (m/(s N)), complex."""
        return 2j * np.pi * self.frequency_hz * self.value_m_per_n

    def columns(self) -> dict[str, np.ndarray]:
        """The CSV columns of the command-line contract."""
        return {"frequency_hz": self.frequency_hz, "magnitude_m_per_n": self.magnitude_m_per_n,
                "phase_rad": self.phase_rad}

    def mobility_columns(self) -> dict[str, np.ndarray]:
        """``mobility.csv``: frequency, |v/F| and its phase (rad)."""
        mobility = self.mobility_m_per_s_per_n
        return {"frequency_hz": self.frequency_hz, "magnitude_m_per_s_per_n": np.abs(mobility),
                "phase_rad": np.angle(mobility)}


def position_x(track: Track, position: str | float) -> tuple[float, str]:
    """x of a named receptance position.

    Parameters
    ----------
    track : Track
        The track.
    position : str or float
        ``"sleeper"`` (above the middle sleeper), ``"midspan"`` (the middle of
        the bay after it), or x itself, m.

    Returns
    -------
    tuple of (float, str)
        x, m, and the position's label ("sleeper", "midspan" or "x").

    Raises
    ------
    InputError
        If ``position`` is a string other than "sleeper" and "midspan".
    """
    if isinstance(position, str):
        middle = track.middle_support_index()
        x_sleeper = track.supports[middle].position_m
        if position == "sleeper":
            return x_sleeper, position
        if position == "midspan":
            following = track.supports[middle + 1] if middle + 1 < len(track.supports) else track.supports[middle - 1]
            return 0.5 * (x_sleeper + following.position_m), position
        raise InputError("must be 'sleeper', 'midspan' or a position in m", field="position", value=position)
    return float(position), "x"


def default_frequencies_hz(f_min: float = 10.0, f_max: float = 2000.0, per_decade: int = 400,
                           points: int | None = None) -> np.ndarray:
    """Log-spaced frequencies, dense enough to resolve the lightly damped pinned-pinned peak.

    Parameters
    ----------
    f_min, f_max : float
        The first and the last frequency, Hz.
    per_decade : int
        Frequencies per decade.
    points : int, optional
        The number of frequencies, instead of ``per_decade``.

    Returns
    -------
    numpy.ndarray
        Frequencies, Hz, evenly spaced on a log scale.
    """
    count = int(np.ceil(per_decade * np.log10(f_max / f_min))) + 1 if points is None else int(points)
    return np.geomspace(f_min, f_max, count)


def receptance(track: Track | LinearTrack, frequency_hz=None, position: str | float = "sleeper",
               **scales: float) -> Receptance:
    """Direct vertical receptance of the rail (eq. 1) at ``position`` over ``frequency_hz``.

    Parameters
    ----------
    track : Track or LinearTrack
        The track (linearised here when a :class:`Track`).
    frequency_hz : array_like, optional
        Frequencies, Hz; default :func:`default_frequencies_hz` (10-2000 Hz).
    position : str or float
        "sleeper", "midspan" or x in m (:func:`position_x`).
    **scales : float
        Factors on the support groups (see :meth:`LinearTrack.matrices`).

    Returns
    -------
    Receptance
        x/F at the position, m/N.

    Raises
    ------
    InputError
        If the position is not allowed or off the rail.
    """
    linear = track if isinstance(track, LinearTrack) else linearise_track(track)
    frequency_hz = default_frequencies_hz() if frequency_hz is None else np.asarray(frequency_hz, float)
    x_m, label = position_x(linear.track, position)
    b = linear.load_vector(x_m)
    mass, stiffness, damping = linear.matrices(**scales)
    values = _response_matrix(mass, stiffness, damping, b[:, None], 2 * np.pi * frequency_hz,
                              loss=linear.loss_matrix(**scales))[:, 0, 0]
    return Receptance(frequency_hz=frequency_hz, value_m_per_n=values, position_m=x_m, position=label)


def _response_matrix(mass, stiffness, damping, loads: np.ndarray, omega: np.ndarray, *, loss=None,
                     outputs: np.ndarray | None = None) -> np.ndarray:
    """C^T (K + i K_loss + j w D - w^2 M)^-1 B for every w, B = ``loads`` (n_coordinates, n_in),
    C = ``outputs`` (n_coordinates, n_out; default B).

    One sparse LU per frequency; the matrices are laid on one common
    sparsity pattern once, so that building the dynamic stiffness of a
    frequency is one vector operation.  ``loss`` None: no hysteretic damping.
    """
    outputs = loads if outputs is None else outputs
    parts = (stiffness, damping, mass) if loss is None else (stiffness, damping, mass, loss)
    pattern = sum((abs(m) for m in parts[1:]), abs(parts[0])).tocsc()
    pattern.sort_indices()
    coo = pattern.tocoo()
    values = [np.asarray(m.tocsr()[coo.row, coo.col]).ravel() for m in parts]
    k_values, d_values, m_values = values[:3]
    if loss is not None:
        k_values = k_values + 1j * values[3]
    rhs = loads.astype(complex)
    out = np.empty((len(omega), outputs.shape[1], loads.shape[1]), dtype=complex)
    for i, w in enumerate(omega):
        data = k_values + (1j * w) * d_values - (w * w) * m_values
        dynamic = sp.csc_matrix((data, pattern.indices, pattern.indptr), shape=pattern.shape)
        out[i] = outputs.T @ spla.splu(dynamic).solve(rhs)
    return out


def receptance_matrix(track: Track | LinearTrack, positions_m, frequency_hz, **scales: float) -> np.ndarray:
    """Point and cross receptances between rail points, H[f, i, j] = u(x_i) / F(x_j) (m/N).

    Parameters
    ----------
    track : Track or LinearTrack
        The track (linearised here when a :class:`Track`).
    positions_m : array_like
        Rail points x, m.
    frequency_hz : array_like
        Frequencies, Hz.
    **scales : float
        Factors on the support groups (see :meth:`LinearTrack.matrices`).

    Returns
    -------
    numpy.ndarray
        Complex receptances, m/N, shape (n_f, n_x, n_x).

    Raises
    ------
    InputError
        If a position is off the rail.
    """
    linear = track if isinstance(track, LinearTrack) else linearise_track(track)
    loads = np.column_stack([linear.load_vector(float(x)) for x in np.atleast_1d(positions_m)])
    mass, stiffness, damping = linear.matrices(**scales)
    return _response_matrix(mass, stiffness, damping, loads, 2 * np.pi * np.atleast_1d(frequency_hz),
                            loss=linear.loss_matrix(**scales))


def transfer_receptance(track: Track | LinearTrack, frequency_hz, source_m: float, positions_m) -> np.ndarray:
    """Transfer receptances u(x_n) / F(x_source) along the rail (m/N), shape (n_f, n_x).

    Parameters
    ----------
    track : Track or LinearTrack
        The track (linearised here when a :class:`Track`).
    frequency_hz : array_like
        Frequencies (Hz).
    source_m : float
        Where the unit vertical force acts (x, m).
    positions_m : array_like
        Where the displacement is taken (x, m).

    Returns
    -------
    numpy.ndarray
        Complex receptances; one sparse solve per frequency for all positions.

    Raises
    ------
    InputError
        If the source or a position is off the rail.
    """
    linear = track if isinstance(track, LinearTrack) else linearise_track(track)
    outputs = np.column_stack([linear.load_vector(float(x)) for x in np.atleast_1d(positions_m)])
    mass, stiffness, damping = linear.matrices()
    return _response_matrix(mass, stiffness, damping, linear.load_vector(float(source_m))[:, None],
                            2 * np.pi * np.atleast_1d(np.asarray(frequency_hz, float)),
                            loss=linear.loss_matrix(), outputs=outputs)[:, :, 0]


def static_stiffness_n_per_m(track: Track | LinearTrack, position: str | float = "sleeper",
                             **scales: float) -> float:
    """Static track stiffness F/x at ``position`` (above the middle sleeper by default).

    Parameters
    ----------
    track : Track or LinearTrack
        The track (linearised here when a :class:`Track`).
    position : str or float
        "sleeper", "midspan" or x in m (:func:`position_x`).
    **scales : float
        Factors on the support groups (see :meth:`LinearTrack.matrices`).

    Returns
    -------
    float
        F/x, N/m.

    Raises
    ------
    InputError
        If the position is not allowed or off the rail.
    """
    linear = track if isinstance(track, LinearTrack) else linearise_track(track)
    x_m, _ = position_x(linear.track, position)
    b = linear.load_vector(x_m)
    _, stiffness, _ = linear.matrices(**scales)
    return float(1.0 / (b @ spla.spsolve(stiffness.tocsc(), b)))


def find_peaks_hz(frequency_hz: np.ndarray, magnitude: np.ndarray, *, prominence_db: float = 0.5) -> np.ndarray:
    """Frequencies of the local maxima of a receptance magnitude.

    A maximum counts when it stands at least ``prominence_db`` dB above its
    surroundings (scipy.signal.find_peaks on 20 log10 |H|); its frequency is
    refined by a parabola through the three samples around it (on log f), so
    the result does not depend on the grid to first order.

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Frequencies, Hz (increasing).
    magnitude : numpy.ndarray
        |H| at those frequencies (any unit).
    prominence_db : float
        How far a maximum must stand above its surroundings, dB.

    Returns
    -------
    numpy.ndarray
        Peak frequencies, Hz.
    """
    level = 20 * np.log10(np.asarray(magnitude))
    logf = np.log(np.asarray(frequency_hz))
    index, _ = scipy.signal.find_peaks(level, prominence=prominence_db)
    peaks = []
    for i in index:
        (x0, x1, x2), (y0, y1, y2) = logf[i - 1:i + 2], level[i - 1:i + 2]
        denom = (x0 - x1) * (x0 - x2) * (x1 - x2)
        a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denom
        b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denom
        peaks.append(np.exp(-b / (2 * a)) if a < 0 else np.exp(x1))
    return np.array(peaks)


def track_for_receptance(track: Track, sleeper_count: int | None = RECEPTANCE_SLEEPERS) -> Track:
    """The track used for receptance work.

    The given layout is extended to ``sleeper_count`` regular sleepers when it
    is a regular track (even spacing, identical supports) with fewer: a
    measured receptance comes from an in effect endless track.  Any other
    track is kept as it is.

    Parameters
    ----------
    track : Track
        The track.
    sleeper_count : int or None
        Sleepers wanted; None keeps the track as it is.

    Returns
    -------
    Track
        The track to linearise.
    """
    if sleeper_count is None or len(track.supports) >= sleeper_count:
        return track
    regular = np.allclose(np.diff(track.positions_m), track.nominal_spacing_m)
    uniform = len({dataclasses.replace(s, position_m=0.0) for s in track.supports}) == 1
    if not (regular and uniform):
        return track
    return track.with_sleeper_count(sleeper_count)


def plot_receptance(curves: list[Receptance], path: str | Path, *, title: str = "Direct vertical track receptance",
                    measured: Receptance | None = None) -> None:
    """Magnitude (log scale) and phase against frequency, as the paper's Figure 2.

    Parameters
    ----------
    curves : list of Receptance
        The curves to draw.
    path : str or Path
        The PNG file to write.
    title : str
        The figure's title.
    measured : Receptance, optional
        A measured receptance, drawn as points.
    """
    from .plots import receptance_figure
    figure = receptance_figure(curves, title=title, measured=measured)
    figure.savefig(path, dpi=120)
    import matplotlib.pyplot as plt
    plt.close(figure)
