"""Rayleigh-wave dispersion curves of a layered ground (beyond the paper).

The modes are the real roots c of det Z(k = omega / c, omega) = 0, Z the
elastic surface impedance of ``layered.py`` (the surface free of traction,
motion evanescent in the halfspace), searched as the zeros of the global
stiffness determinant (``layered_stiffness.global_determinant``: det Z times the
condensation pivots, whose poles would otherwise sit right next to the roots
of modes trapped in a soft layer under a stiffer one): phase velocities between 0.75 times the
slowest shear speed and the halfspace's shear speed (leaky modes, faster,
are not normal modes and are left out).  Per frequency the secular function
is evaluated on a grid of ``grid_points`` speeds; every sign change is
refined by bisection, and kept only if the function vanishes there (a sign
change across a pole of the condensed impedance is not a root).  Mode 0 is
the slowest root at each frequency (the fundamental mode), mode 1 the next,
and so on; a mode that does not exist at a frequency (below its cut-off) is
NaN.  A homogeneous halfspace has one mode, the Rayleigh speed (eq. 13).

Checked against ``disba`` (an independent implementation, Dunkin's
delta-matrix method) in ``tests/test_dispersion.py``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .layered import LayeredSoil
from .layered_stiffness import global_determinant

__all__ = ["LOWEST_FRACTION", "DispersionCurves", "dispersion_curves", "fundamental_mode", "surface_wave_content",
           "plot_dispersion"]

#: lowest phase velocity searched, as a fraction of the slowest shear speed (Rayleigh speeds are
#: above 0.874 Cs for a Poisson ratio >= 0)
LOWEST_FRACTION = 0.75


@dataclass(frozen=True)
class DispersionCurves:
    """Phase velocities of the Rayleigh modes against frequency.

    Attributes
    ----------
    frequency_hz : numpy.ndarray
        (n_f,) frequencies, Hz.
    phase_velocity_m_s : numpy.ndarray
        (n_f, n_modes) phase velocities, m/s, mode 0 the slowest (fundamental);
        NaN where a mode does not exist.
    profile : LayeredSoil
        The profile they belong to.
    """

    frequency_hz: np.ndarray          # (n_f,)
    phase_velocity_m_s: np.ndarray    # (n_f, n_modes), NaN where a mode does not exist
    profile: LayeredSoil

    @property
    def fundamental_m_s(self) -> np.ndarray:
        """Mode 0 (the fundamental Rayleigh mode), m/s."""
        return self.phase_velocity_m_s[:, 0]

    @property
    def n_modes(self) -> int:
        """Number of modes kept."""
        return self.phase_velocity_m_s.shape[1]

    def columns(self) -> dict[str, np.ndarray]:
        """``dispersion.csv``: ``frequency_hz``, then ``phase_velocity_m_s_mode_<j>``."""
        out = {"frequency_hz": self.frequency_hz}
        for j in range(self.n_modes):
            out[f"phase_velocity_m_s_mode_{j}"] = self.phase_velocity_m_s[:, j]
        return out


def _secular(frequency_hz, phase_velocity_m_s, profile: LayeredSoil) -> np.ndarray:
    """The elastic profile's global stiffness determinant at k = omega / c (real; broadcast)."""
    f = np.asarray(frequency_hz, dtype=float)
    c = np.asarray(phase_velocity_m_s, dtype=float)
    omega = 2 * np.pi * f
    return np.real(global_determinant(omega / c + 0j, omega, profile, damping=False))


def _check(frequency_hz) -> np.ndarray:
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f) & (f > 0)):
        raise InputError("must be frequencies > 0 in Hz (a 1D list)", field="frequency_hz",
                         value=f.tolist() if f.size < 8 else f"{f.size} values")
    return f


def _speed_grid(profile: LayeredSoil, grid_points: int) -> np.ndarray:
    lo = LOWEST_FRACTION * profile.min_c_s_m_s
    hi = profile.halfspace.c_s_m_s * (1 - 1e-9)
    if not hi > lo:
        return np.array([])
    grid = np.linspace(lo, hi, grid_points)
    # keep off the layers' own wave speeds (their eigenvectors coalesce there)
    for speed in {m.c_s_m_s for m in profile.media} | {m.c_p_m_s for m in profile.media}:
        near = np.abs(grid - speed) < 1e-7 * speed
        grid[near] *= 1 + 1e-6
    return grid


def _roots(f: np.ndarray, grid: np.ndarray, profile: LayeredSoil, iterations: int = 60):
    """All roots at each frequency: list of arrays (ascending)."""
    values = _secular(f[:, None], grid[None, :], profile)                   # (n_f, n_c)
    change = np.signbit(values[:, :-1]) != np.signbit(values[:, 1:])
    rows, cols = np.nonzero(change)
    lo, hi = grid[cols].copy(), grid[cols + 1].copy()
    f_lo = values[rows, cols]
    ends = np.minimum(np.abs(values[rows, cols]), np.abs(values[rows, cols + 1]))
    freq = f[rows]
    for _ in range(iterations):                                            # vectorised bisection
        mid = 0.5 * (lo + hi)
        f_mid = _secular(freq, mid, profile)
        same = np.signbit(f_mid) == np.signbit(f_lo)
        lo, f_lo = np.where(same, mid, lo), np.where(same, f_mid, f_lo)
        hi = np.where(same, hi, mid)
    root = 0.5 * (lo + hi)
    genuine = np.abs(_secular(freq, root, profile)) < 1e-3 * ends               # not a pole
    out = [[] for _ in range(f.size)]
    for r, c in zip(rows[genuine], root[genuine]):
        out[r].append(c)
    return [np.sort(np.asarray(v)) for v in out]


def dispersion_curves(profile: LayeredSoil, frequency_hz, *, modes: int = 5,
                      grid_points: int = 800) -> DispersionCurves:
    """Phase velocities of the first ``modes`` Rayleigh modes at each frequency (module docstring).

    Parameters
    ----------
    profile : LayeredSoil
        The layered ground (its damping is ignored: elastic modes).
    frequency_hz : array (n_f,)
        Frequencies > 0, Hz.
    modes : int
        Number of modes kept (mode 0 is the fundamental one).
    grid_points : int
        Speeds per frequency in the root search (two roots closer than a grid
        step may be missed).

    Returns
    -------
    DispersionCurves
        Phase velocity (m/s) per frequency and mode, NaN where a mode does not exist.

    Raises
    ------
    InputError
        Frequencies that are not a 1D list of finite values > 0, or ``modes`` < 1.
    """
    f = _check(frequency_hz)
    if isinstance(modes, bool) or not isinstance(modes, int) or modes < 1:
        raise InputError("must be an integer >= 1", field="modes", value=modes)
    grid = _speed_grid(profile, grid_points)
    velocity = np.full((f.size, modes), np.nan)
    if grid.size:
        for i, roots in enumerate(_roots(f, grid, profile)):
            n = min(modes, roots.size)
            velocity[i, :n] = roots[:n]
    return DispersionCurves(f, velocity, profile)


def fundamental_mode(profile: LayeredSoil, frequency_hz, *, grid_points: int = 400) -> np.ndarray:
    """Phase velocity of the fundamental mode (m/s), NaN where it is leaky.

    Parameters
    ----------
    profile : LayeredSoil
        The layered ground (elastic modes: its damping is ignored).
    frequency_hz : array_like
        Frequencies > 0, Hz.
    grid_points : int
        Speeds per frequency in the root search.

    Returns
    -------
    numpy.ndarray
        (n_f,) phase velocity of mode 0, m/s.

    Raises
    ------
    InputError
        Frequencies that are not a 1D list of finite values > 0.
    """
    return dispersion_curves(profile, frequency_hz, modes=1, grid_points=grid_points).fundamental_m_s


def surface_wave_content(profile: LayeredSoil, frequency_hz, phase_velocity_m_s) -> np.ndarray:
    """|k F_zz(k, omega)| at k = omega / c, normalised to 1 per frequency (n_f, n_c).

    The layered Green's function's kernel along real wavenumbers, with the
    profile's damping (Q = 50 in every layer if it has none, so that the
    peaks have a width): its peaks are the surface-wave modes that the Green's
    function carries, and their heights say how much each mode is excited by a
    vertical surface load.

    Parameters
    ----------
    profile : LayeredSoil
        The layered ground.
    frequency_hz : array_like
        (n_f,) frequencies > 0, Hz.
    phase_velocity_m_s : array_like
        (n_c,) phase velocities c, m/s.

    Returns
    -------
    numpy.ndarray
        (n_f, n_c), dimensionless, the largest value of each frequency 1.

    Raises
    ------
    InputError
        Frequencies that are not a 1D list of finite values > 0.
    """
    from .layered_stiffness import vertical_flexibility

    shown = profile if profile.min_loss_factor > 0 else profile.with_loss_factor(0.02)
    f = _check(frequency_hz)[:, None]
    c = np.asarray(phase_velocity_m_s, dtype=float)[None, :]
    omega = 2 * np.pi * f
    k = omega / c
    value = np.abs(k * vertical_flexibility(k + 0j, omega, shown, damping=True))
    return value / value.max(axis=1, keepdims=True)


def plot_dispersion(curves: DispersionCurves, path, *, content_points: int = 300):
    """Plot the modes over the surface-wave content of the layered Green's function (f-c plane).

    Parameters
    ----------
    curves : DispersionCurves
        The modes (:func:`dispersion_curves`).
    path : str or pathlib.Path
        The image file to write (PNG).
    content_points : int
        Phase velocities of the background map (:func:`surface_wave_content`),
        from 0.75 times the slowest to 1.2 times the fastest shear speed.

    Returns
    -------
    str or pathlib.Path
        ``path``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    profile = curves.profile
    c = np.linspace(LOWEST_FRACTION * profile.min_c_s_m_s,
                    1.2 * max(m.c_s_m_s for m in profile.media), content_points)
    content = surface_wave_content(profile, curves.frequency_hz, c)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    mesh = ax.pcolormesh(curves.frequency_hz, c, content.T, shading="auto", cmap="Greys", vmin=0, vmax=1)
    fig.colorbar(mesh, ax=ax, label="|k F_zz| of the Green's function (per frequency)")
    for j in range(curves.n_modes):
        ax.plot(curves.frequency_hz, curves.phase_velocity_m_s[:, j], lw=1.5, label=f"mode {j}")
    ax.axhline(profile.halfspace.c_s_m_s, color="k", ls=":", lw=0.8, label="halfspace Cs")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("phase velocity (m/s)")
    ax.set_title(f"Rayleigh modes, {len(profile.layers)} layer(s) over a halfspace")
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path

