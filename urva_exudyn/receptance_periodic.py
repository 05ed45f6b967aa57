"""Receptance of an infinite, periodically supported rail: a semi-analytic check of the finite Exudyn track.

The rail is an infinite free beam (Euler-Bernoulli or Timoshenko, with its
loss factor) whose point-force Green's function is known in closed form,
G(x) = sum_r a_r exp(-beta_r |x|) (:mod:`urva_exudyn.rail_theory`).  Identical
supports at x_n = n L act on it with the force -s w_n, s the dynamic stiffness
of pad, sleeper and ballast:

    s = k_p* (k_b* - m omega^2) / (k_p* + k_b* - m omega^2),   k* = k (1 + i eta) + i omega c

A unit force at x0 (0 <= x0 < L) gives w(x) = G(x - x0) - s sum_n w_n G(x - x_n),
and at the supports the convolution sum_n (delta_mn + s G((m - n) L)) w_n = G(m L - x0).
Periodicity (Floquet) solves it: with the z-transform over the support index,

    W(zeta) = B(zeta) / (1 + s Gamma(zeta)),
    Gamma(zeta) = sum_r a_r (1 - z_r^2) / ((1 - z_r / zeta)(1 - z_r zeta)),
    B(zeta) = sum_r a_r [exp(-beta_r (L - x0)) / (zeta - z_r) + exp(-beta_r x0) / (1 - z_r zeta)],

z_r = exp(-beta_r L), both lattice sums in closed form.  The support
displacements w_n are the inverse transform on the unit circle, taken with N
equally spaced Floquet wavenumbers (one FFT), which gives exactly
sum_p w_(n + p N): the infinite track's response folded onto N bays (a ring of
N bays), off by the response N bays away.  N (2048 to start with) is
quadrupled until the response half-way round is below 1e-10 of that under
the load, checked per frequency; a track whose waves do not decay (no damping
at all) is refused.  The rail displacement anywhere then follows from the
direct sum over the supports.  Nothing here comes from Exudyn: it is
independent of the finite-element track, free of end reflections, and has no
discretisation.

It needs a regular track (identical supports at one spacing).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .errors import InputError, SolverError
from .rail_theory import green_coefficients
from .track_data import Support, Track

#: the response half-way round the ring, relative to that under the load, below which the ring is infinite
RING_TOLERANCE = 1e-10
#: Floquet wavenumbers (bays of the ring) to start with, and at most
RING_BAYS_START = 2048
RING_BAYS_MAX = 2 ** 18
#: complex numbers held at once (frequencies x ring bays) in one vectorised block
_BLOCK = 2 ** 22

__all__ = ["RING_TOLERANCE", "RING_BAYS_START", "RING_BAYS_MAX", "support_dynamic_stiffness", "periodic_support",
           "periodic_receptance", "periodic_transfer_receptance", "periodic_static_stiffness_n_per_m"]


def support_dynamic_stiffness(support: Support, frequency_hz) -> np.ndarray:
    """s(omega): force on the rail per unit rail displacement at a support (N/m), complex.

    Pad k_p* in series with the sleeper mass m on the ballast k_b*, each spring
    k* = k (1 + i eta) + i omega c (loss factor or viscous damper).

    Parameters
    ----------
    support : urva_exudyn.track.Support
        Pad, sleeper and ballast properties.
    frequency_hz : array_like
        Frequencies (Hz).

    Returns
    -------
    numpy.ndarray
        The dynamic stiffness, complex, N/m.
    """
    omega = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
    pad = support.k_pad_n_per_m * (1 + 1j * support.pad_loss_factor) + 1j * omega * support.c_pad_n_s_per_m
    ballast = (support.k_ballast_n_per_m * (1 + 1j * support.ballast_loss_factor)
               + 1j * omega * support.c_ballast_n_s_per_m)
    below = ballast - support.sleeper_mass_kg * omega ** 2
    return pad * below / (pad + below)


def periodic_support(track: Track) -> tuple[Support, float]:
    """(support, spacing L) of a regular track; an InputError names what breaks the periodicity.

    Parameters
    ----------
    track : urva_exudyn.track.Track
        The track.

    Returns
    -------
    tuple
        (the support every sleeper has (:class:`~urva_exudyn.track.Support`),
        the spacing L in m).

    Raises
    ------
    InputError
        Sleepers not at one regular spacing, a sleeper that differs from
        the others (an override, a missing sleeper), or hanging sleepers.
    """
    positions = track.positions_m
    spacing = track.nominal_spacing_m
    if len(positions) > 1 and not np.allclose(np.diff(positions), spacing, rtol=0, atol=1e-9):
        raise InputError("the periodic method needs sleepers at one regular spacing (supports.spacing_m); "
                         "this track has an irregular layout (positions_m)", source=track.source,
                         field="supports.positions_m")
    template = track.default_support or track.supports[0]
    for index, support in enumerate(track.supports):
        if support.missing or _properties(support) != _properties(template):
            raise InputError(f"the periodic method needs identical supports; sleeper {index} differs "
                             "(a supports.override): use --method exudyn", source=track.source,
                             field=f"supports.override (sleeper {index})")
    if template.ballast_gap_m > 0:
        raise InputError("the periodic method is linear and cannot take hanging sleepers (ballast_gap_m > 0): "
                         "use --method exudyn", source=track.source, field="supports.ballast_gap_m",
                         value=template.ballast_gap_m)
    return template, spacing


def _properties(support: Support) -> tuple:
    return (support.k_pad_n_per_m, support.c_pad_n_s_per_m, support.pad_loss_factor, support.k_ballast_n_per_m,
            support.c_ballast_n_s_per_m, support.ballast_loss_factor, support.sleeper_mass_kg, support.ballast_gap_m)


def _source_offset(position, spacing: float) -> tuple[float, str]:
    """x0 in [0, L) from a receptance position: ``"sleeper"`` (0), ``"midspan"`` (L/2) or metres after a sleeper."""
    if isinstance(position, str):
        if position == "sleeper":
            return 0.0, position
        if position == "midspan":
            return 0.5 * spacing, position
        raise InputError("must be 'sleeper', 'midspan' or a distance after a sleeper in m", field="position",
                         value=position)
    return float(np.mod(float(position), spacing)), "x"


def _lattice_terms(a, beta, spacing, x0, theta):
    """Gamma and B on the unit circle zeta = exp(i theta), shape (n_f, N)."""
    z = np.exp(-beta * spacing)[:, :, None]                         # (n_f, 2, 1)
    zeta = np.exp(1j * theta)[None, None, :]
    cos = np.cos(theta)[None, None, :]
    a3 = a[:, :, None]
    gamma = np.sum(a3 * (1 - z * z) / (1 - 2 * z * cos + z * z), axis=1)
    near = np.exp(-beta * (spacing - x0))[:, :, None]
    far = np.exp(-beta * x0)[:, :, None]
    b = np.sum(a3 * (near / (zeta - z) + far / (1 - z * zeta)), axis=1)
    return gamma, b


def _support_displacements(a, beta, s, spacing, x0, bays):
    """w_n (n_f, bays) of a ring of ``bays`` supports (index n mod bays), and the ring residual per frequency."""
    theta = 2 * np.pi * np.arange(bays) / bays
    gamma, b = _lattice_terms(a, beta, spacing, x0, theta)
    w = np.fft.ifft(b / (1 + s[:, None] * gamma), axis=-1)
    half = bays // 2
    residual = np.max(np.abs(w[:, half - 2:half + 3]), axis=-1) / np.max(np.abs(w), axis=-1)
    return w, residual


def _converged_supports(a, beta, s, spacing, x0) -> tuple[np.ndarray, np.ndarray]:
    """Support displacements w_n, n = -M..M (n_f, 2M + 1), the ring grown until converged per frequency,
    and the ring residual per frequency.  Entries below 1e-14 of the largest are dropped (zero)."""
    n_f = len(s)
    rings: list = [None] * n_f
    residual = np.full(n_f, np.inf)
    todo = np.arange(n_f)
    bays = RING_BAYS_START
    while todo.size and bays <= RING_BAYS_MAX:
        chunk = max(1, _BLOCK // bays)
        for start in range(0, todo.size, chunk):
            pick = todo[start:start + chunk]
            w, res = _support_displacements(a[pick], beta[pick], s[pick], spacing, x0, bays)
            better = res < residual[pick]
            residual[pick[better]] = res[better]
            for row, f in zip(w[better], pick[better]):      # bookkeeping: keep each frequency's ring
                rings[f] = row
        todo = todo[residual[todo] > RING_TOLERANCE]
        bays *= 4
    halves = []
    for ring in rings:
        index = np.flatnonzero(np.abs(ring) > 1e-14 * np.max(np.abs(ring)))
        signed = np.where(index < ring.size // 2, index, index - ring.size)
        halves.append(int(np.max(np.abs(signed))))
    half = max(halves)
    window = np.zeros((n_f, 2 * half + 1), dtype=complex)
    n = np.arange(-half, half + 1)
    for f, ring in enumerate(rings):
        inside = np.abs(n) <= min(half, ring.size // 2 - 1)
        window[f, inside] = ring[n[inside] % ring.size]
    return window, residual


def _grid_step(spacing: float, x: np.ndarray) -> int | None:
    """q such that every x is a whole multiple of L / q (q <= 16), or None."""
    for q in (1, 2, 4, 8, 16):
        steps = x * q / spacing
        if np.allclose(steps, np.round(steps), rtol=0, atol=1e-9):
            return q
    return None


def _green(a, beta, distance):
    """G at |distance| for every frequency: a (n_f, 2), beta (n_f, 2), distance (d,) -> (n_f, d)."""
    return np.einsum("fr,frd->fd", a, np.exp(-beta[:, :, None] * np.abs(distance)[None, None, :]))


def _rail_displacement(a, beta, s, spacing, x0, window, x):
    """w(x) = G(x - x0) - s sum_n w_n G(x - n L) for each frequency (n_f, n_x).

    Positions on a grid of L / q (q <= 16) take the support sum as one FFT
    convolution over the fine grid; other positions sum directly.
    """
    half = (window.shape[1] - 1) // 2
    direct = _green(a, beta, (x - x0))
    q = _grid_step(spacing, x)
    if q is None:
        n = np.arange(-half, half + 1)
        supports = np.stack([np.einsum("fn,fn->f", _green(a, beta, xi - n * spacing), window) for xi in x],
                            axis=-1)   # a few positions off the grid: one vectorised sum each
        return direct - s[:, None] * supports
    import scipy.signal
    step = spacing / q
    p = np.round(x / step).astype(int)
    fine = np.zeros((len(s), 2 * q * half + 1), dtype=complex)
    fine[:, ::q] = window
    reach = int(np.max(np.abs(p))) + q * half
    green = _green(a, beta, step * np.arange(-reach, reach + 1))
    total = scipy.signal.fftconvolve(fine, green, axes=-1)
    return direct - s[:, None] * total[:, p + q * half + reach]


def _solve(track: Track, frequency_hz, x0: float, x_m):
    support, spacing = periodic_support(track)
    frequency_hz = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if np.any(frequency_hz <= 0) or not np.all(np.isfinite(frequency_hz)):
        raise InputError("the periodic method needs frequencies > 0 (use a small one for the static limit)",
                         field="frequency_hz")
    x = np.atleast_1d(np.asarray(x_m, dtype=float))
    a, beta = green_coefficients(track.rail, frequency_hz)
    s = support_dynamic_stiffness(support, frequency_hz)
    out = np.empty((frequency_hz.size, x.size), dtype=complex)
    residual = np.empty(frequency_hz.size)
    for start in range(0, frequency_hz.size, 32):     # blocks of frequencies share one support window
        block = slice(start, start + 32)
        window, residual[block] = _converged_supports(a[block], beta[block], s[block], spacing, x0)
        out[block] = _rail_displacement(a[block], beta[block], s[block], spacing, x0, window, x)
    if not np.all(np.isfinite(out)):
        raise SolverError("the periodic receptance produced non-finite values",
                          advice="check the track for a zero stiffness or an undamped track")
    if np.any(residual > RING_TOLERANCE):
        worst = frequency_hz[residual > RING_TOLERANCE]
        raise SolverError(f"the waves of the infinite periodic track do not decay within {RING_BAYS_MAX} bays at "
                          f"{worst.size} frequencies ({worst.min():.4g} to {worst.max():.4g} Hz)",
                          advice="give the track some damping (dampers or loss factors), or use --method exudyn")
    return out, residual


def periodic_receptance(track: Track, frequency_hz, position="sleeper"):
    """Direct receptance of the infinite periodically supported rail (m/N) at ``position``.

    Parameters
    ----------
    track : urva_exudyn.track.Track
        A regular track (identical supports, one spacing); its rail theory,
        damping kind and loss factors are used, its length is not (the rail is
        infinite).
    frequency_hz : array_like
        Frequencies (Hz, > 0).
    position : str or float
        ``"sleeper"`` (above a support), ``"midspan"``, or a distance after a
        support (m).

    Returns
    -------
    urva_exudyn.track_receptance.Receptance
        With ``position_m`` the distance of the force from the support before it
        (:func:`periodic_transfer_receptance` also returns the ring residual).

    Raises
    ------
    InputError
        A track that is not regular, a frequency <= 0, or an unknown position.
    SolverError
        Waves that do not decay within ``RING_BAYS_MAX`` bays (no damping), or
        non-finite values.
    """
    from .track_receptance import Receptance
    _, spacing = periodic_support(track)
    x0, label = _source_offset(position, spacing)
    values, _ = _solve(track, frequency_hz, x0, [x0])
    return Receptance(frequency_hz=np.atleast_1d(np.asarray(frequency_hz, float)), value_m_per_n=values[:, 0],
                      position_m=x0, position=label)


def periodic_transfer_receptance(track: Track, frequency_hz, source_m: float, positions_m):
    """Transfer receptances u(x) / F(x_source) of the infinite periodic track (m/N), shape (n_f, n_x).

    Parameters
    ----------
    track : urva_exudyn.track.Track
        A regular track (see :func:`periodic_receptance`).
    frequency_hz : array_like
        Frequencies (Hz, > 0).
    source_m : float
        Where the force acts, measured from a support (m); any real number.
    positions_m : array_like
        Where the displacement is taken, on the same axis (m).

    Returns
    -------
    tuple
        (receptances (n_f, n_x) complex, ring residual per frequency: the
        response half-way round the ring of the Floquet sum relative to the
        largest, an upper bound of its relative error).

    Raises
    ------
    InputError
        A track that is not regular, or a frequency <= 0.
    SolverError
        Waves that do not decay within ``RING_BAYS_MAX`` bays (no damping), or
        non-finite values.
    """
    _, spacing = periodic_support(track)
    shift = np.floor(float(source_m) / spacing) * spacing
    x0 = float(source_m) - shift
    return _solve(track, frequency_hz, x0, np.asarray(positions_m, dtype=float) - shift)


def periodic_static_stiffness_n_per_m(track: Track, position="sleeper", frequency_hz: float = 0.1) -> float:
    """Quasi-static track stiffness F/u of the infinite track, from the undamped receptance at 0.1 Hz (N/m).

    The free rail's Green's function has no static limit, so the stiffness is
    taken at a frequency far below the first track resonance (at 0.1 Hz the
    inertia terms are below 1e-5 of the stiffness for ballasted tracks), with
    the loss factors set to zero: a hysteretic spring k (1 + i eta) keeps its
    loss down to zero frequency, so the static stiffness is that of k alone,
    as the finite track's K is.

    Parameters
    ----------
    track : urva_exudyn.track.Track
        A regular track (see :func:`periodic_receptance`).
    position : str or float
        ``"sleeper"`` (above a support), ``"midspan"``, or a distance after a support (m).
    frequency_hz : float
        The quasi-static frequency, Hz (default 0.1).

    Returns
    -------
    float
        The stiffness F/u, N/m.

    Raises
    ------
    InputError
        A track that is not regular, or an unknown position.
    SolverError
        Waves that do not decay within ``RING_BAYS_MAX`` bays.
    """
    support, _ = periodic_support(track)
    undamped = dataclasses.replace(support, c_pad_n_s_per_m=0.0, pad_loss_factor=0.0, c_ballast_n_s_per_m=0.0,
                                   ballast_loss_factor=0.0)
    plain = dataclasses.replace(track, rail=dataclasses.replace(track.rail, loss_factor=0.0),
                                supports=(undamped,), default_support=undamped)
    return float(1.0 / abs(periodic_receptance(plain, [frequency_hz], position).value_m_per_n[0]))
