"""Exact vertical surface Green's function of a homogeneous, hysteretically damped halfspace (Lamb's problem).

Beyond the paper: the vertical displacement
u_z(r) at the surface, at distance r from a vertical harmonic point load P on
the surface, exp(+i omega t) time convention, positive in the load's direction
(downward, like ``greens.disk_green``).  It can replace the paper's eq. 4 /
Table 1 for subdisk coupling and receivers (``green="exact"`` in
``foundation_response``, ``transfer_to_points`` and ``propagate``).

Formulation (Hankel transform; e.g. Kausel, *Fundamental Solutions in
Elastodynamics*, 2006, the vertical point load on a halfspace):

    u_z(r) = P / (2 pi G*) int_0^inf  -k_s*^2 alpha k / D(k)  J0(k r) dk,
    D(k) = (2 k^2 - k_s*^2)^2 - 4 k^2 alpha beta,
    alpha = sqrt(k^2 - k_p*^2),  beta = sqrt(k^2 - k_s*^2)  (Re >= 0),

with hysteretic damping by complex moduli G* = G (1 + i eta) (the same eta
on both wave types, so nu stays real): k_s* = omega / (Cs sqrt(1 + i eta)),
k_p* likewise.  Each wave then decays as exp(-pi eta f r / c), the paper's
constant-Q law.  Scaled by k_s = omega / Cs (xi = k / k_s, s = k_s r):

    g(s) = u_z G r / P = s / (2 pi (1 + i eta)) int_0^inf F(xi) J0(xi s) dxi,
    F(xi) = -xi_s^2 xi a / d,  xi_s = 1/sqrt(1 + i eta),  xi_p = chi xi_s,

so one table g(s) per (nu, eta) serves every frequency and distance.

How the integral is evaluated (along the REAL wavenumber axis, no contour
deformation): two terms with known transforms are subtracted from F and
added back in closed form,

* the large-xi expansion c0 + c2 / xi^2: c0 = F(inf) = 1 - nu, whose
  transform gives Boussinesq's u = P (1 - nu) / (2 pi G* r), and c2 (by
  Richardson extrapolation) through c2 xi / (xi^2 + 1)^(3/2) -> c2 exp(-s);
* the Rayleigh pole, R xi [1/(xi^2 - xi_R^2) - 1/(xi^2 + 1) - (xi_R^2 + 1) /
  (xi^2 + 1)^2], whose transform is R [-(i pi / 2) H0^(2)(xi_R s) - K0(s) -
  (xi_R^2 + 1) s K1(s) / 2] (the last two terms only make the subtracted
  function decay as xi^-5).  xi_R = (Cs/Cr) / sqrt(1 + i eta) lies
  below the real axis for eta > 0, on it for eta = 0; the closed form is the
  limit from below (outgoing waves), so eta = 0 is exact too.

The remainder is smooth except for the square-root branch points at xi_p and
xi_s, which end cosine-mapped intervals (the map's Jacobian removes the
square-root behaviour), then 10-point Gauss-Legendre panels up to
``XI_MAX`` with one panel per oscillation of J0(xi s).  The far field is the
pole term alone: g_R(s) = -i s R H0^(2)(xi_R s) / (4 (1 + i eta)).

For speed, g(s) exp(+i Re(xi_R) s) (slowly varying) is tabulated on a grid
of step ``S_STEP`` and interpolated linearly (``lamb_green``); tables are
memoised per (nu, eta, s range).  The exact function knows nothing of the
soil's c_rayleigh_m_s: its Rayleigh speed is the root of eq. 13 for Cs/Cp
(156.16 m/s for Haeren against the measured 156 m/s that eq. 4 uses).

What it changes (checked by ``tests/test_soil_lamb.py``):
the paper's point-source law lies -0.51 to +2.75 dB from the exact one
(worst at 1.57 Rayleigh wavelengths), phase within 6.6 degrees, far field
1.208 x the exact Rayleigh wave (beta = 0.4376 instead of 0.3 would remove
it).  ``benchmarks/bench_soil_exact.py`` measures the effect on a Haeren
pass-by (peak ground velocity, exact against the paper's law) and the cost
(building the table, and the pass-by's wall time); the README's soil
section gives the numbers.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.special

from .layered_stiffness import root
from .params import Soil, rayleigh_ratio

__all__ = ["XI_MAX", "S_STEP", "LambConstants", "LambTable", "lamb_dimensionless", "rayleigh_dimensionless",
           "lamb_table", "lamb_green"]

#: Upper end of the wavenumber integral (in units of k_s); the neglected tail is O(XI_MAX^-3).
XI_MAX = 20.0
#: Grid step of the tabulated g(s) (s = omega r / Cs).
S_STEP = 0.05
_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)
#: Bound on the number of J0 values in one temporary block.
_BLOCK = 2**22


@dataclass(frozen=True)
class LambConstants:
    """Dimensionless constants of one halfspace (nu from chi = Cs/Cp, loss factor eta).

    Wavenumbers are in units of k_s = omega / Cs (module docstring).

    Attributes
    ----------
    chi : float
        Speed ratio Cs/Cp (dimensionless, 0 < chi < 1/sqrt 2).
    loss_factor : float
        eta, dimensionless (complex moduli G (1 + i eta)).
    """

    chi: float
    loss_factor: float

    @property
    def poisson_ratio(self) -> float:
        return (1.0 - 2.0 * self.chi**2) / (2.0 * (1.0 - self.chi**2))

    @property
    def xi_s(self) -> complex:
        return 1.0 / np.sqrt(1.0 + 1j * self.loss_factor)

    @property
    def xi_p(self) -> complex:
        return self.chi * self.xi_s

    @property
    def xi_rayleigh(self) -> complex:
        """Rayleigh pole k_R / k_s = (Cs / Cr) / sqrt(1 + i eta), Cr/Cs the root of eq. 13."""
        return self.xi_s / rayleigh_ratio(self.chi)

    def integrand(self, xi):
        """F(xi) = -xi_s^2 xi a / d, the kernel of the Hankel transform (module docstring).

        Parameters
        ----------
        xi : array_like
            Dimensionless wavenumber k / k_s (real or complex).

        Returns
        -------
        numpy.ndarray
            F(xi), complex, dimensionless.
        """
        xi = np.asarray(xi, dtype=complex)
        a, b = root(xi**2 - self.xi_p**2), root(xi**2 - self.xi_s**2)
        d = (2.0 * xi**2 - self.xi_s**2) ** 2 - 4.0 * xi**2 * a * b
        return -self.xi_s**2 * xi * a / d

    @property
    def c0(self) -> float:
        """F(inf) = 1 - nu (its transform is Boussinesq's solution)."""
        return 1.0 - self.poisson_ratio

    @property
    def c2(self) -> complex:
        """The xi^-2 coefficient of F - c0 at large xi (Richardson extrapolation at xi = 1e3, 2e3)."""
        v1, v2 = (x**2 * (complex(self.integrand(x)) - self.c0) for x in (1e3, 2e3))
        return (4.0 * v2 - v1) / 3.0

    @property
    def residue(self) -> complex:
        """R with F(xi) ~ R xi / (xi^2 - xi_R^2) near the pole: R = -2 xi_R xi_s^2 a(xi_R) / d'(xi_R)."""
        xr = self.xi_rayleigh
        a, b = root(xr**2 - self.xi_p**2), root(xr**2 - self.xi_s**2)
        d_prime = (8.0 * xr * (2.0 * xr**2 - self.xi_s**2) - 8.0 * xr * a * b
                   - 4.0 * xr**3 * (b / a + a / b))
        return complex(-2.0 * xr * self.xi_s**2 * a / d_prime)


def _nodes(c: LambConstants, s_max: float, xi_max: float):
    """Quadrature nodes and weights on the real xi axis for J0(xi s) with s <= s_max."""
    per_length = max(s_max, 2.0 * np.pi) / (2.0 * np.pi)     # oscillations of J0 per unit xi
    edges = [0.0, c.xi_p.real, c.xi_s.real, c.xi_s.real + 1.0]
    xs, ws = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):                # cosine-mapped, ends clustered
        n = max(8, int(math.ceil(per_length * (hi - lo) * np.pi / 2)) + 4)
        u0 = np.arange(n) / n
        u = (u0[:, None] + (_GL_X[None, :] + 1) / (2 * n)).ravel()
        w = np.tile(_GL_W / (2 * n), n)
        xs.append(lo + (hi - lo) * 0.5 * (1 - np.cos(np.pi * u)))
        ws.append(w * (hi - lo) * 0.5 * np.pi * np.sin(np.pi * u))
    lo = edges[-1]
    n = max(8, int(math.ceil(per_length * (xi_max - lo))) + 4)
    x0 = lo + (xi_max - lo) * np.arange(n) / n
    h = (xi_max - lo) / n
    xs.append((x0[:, None] + h * (_GL_X[None, :] + 1) / 2).ravel())
    ws.append(np.tile(_GL_W * h / 2, n))
    return np.concatenate(xs), np.concatenate(ws)


def _remainder(c: LambConstants, xi):
    """F minus its large-xi expansion (c0 + c2 / xi^2) and its Rayleigh pole (module docstring)."""
    xr, r = c.xi_rayleigh, c.residue
    return (c.integrand(xi) - c.c0 - c.c2 * xi / (xi**2 + 1.0) ** 1.5
            - r * xi * (1.0 / (xi**2 - xr**2) - 1.0 / (xi**2 + 1.0)
                        - (xr**2 + 1.0) / (xi**2 + 1.0) ** 2))


def _added_back(c: LambConstants, s):
    """Closed-form Hankel transforms of the subtracted terms, s > 0."""
    return (c.c0 / s + c.c2 * np.exp(-s)
            + c.residue * (-0.5j * np.pi * scipy.special.hankel2(0, c.xi_rayleigh * s)
                           - scipy.special.k0(s) - (c.xi_rayleigh**2 + 1.0) * 0.5 * s
                           * scipy.special.k1(s)))


def _xi_max(s_hi: float, xi_max: float | None) -> float:
    """Upper end of the integral for s <= s_hi: XI_MAX up to s = 16, then XI_MAX sqrt(16 / s), >= 8
    (the neglected tail falls as s^-1/2 for large s)."""
    if xi_max is not None:
        return xi_max
    return max(8.0, XI_MAX * math.sqrt(16.0 / max(s_hi, 16.0)))


def lamb_dimensionless(s, chi: float, loss_factor: float = 0.0, *, xi_max: float | None = None):
    """g(s) = u_z G r / P of the exact point-load solution, s = omega r / Cs >= 0 (module docstring).

    Direct evaluation (no table); vectorised over ``s`` in bands of s (ratio
    1.25), each with nodes fine enough for its largest s.  Accuracy (against
    doubling the nodes and xi_max): about 1e-4 of the static value
    (1 - nu) / (2 pi) in absolute terms.

    Parameters
    ----------
    s : array_like
        Dimensionless distance omega r / Cs (>= 0).
    chi : float
        Speed ratio Cs/Cp (dimensionless).
    loss_factor : float
        eta (dimensionless, default 0: elastic).
    xi_max : float, optional
        Upper end of the wavenumber integral in units of k_s (default
        ``XI_MAX`` up to s = 16, then falling as 1/sqrt(s), at least 8).

    Returns
    -------
    numpy.ndarray
        g(s), complex, dimensionless, shape of ``s`` (at least 1D); at s = 0 the
        static value (1 - nu) / (2 pi (1 + i eta)).
    """
    s = np.atleast_1d(np.asarray(s, dtype=float))
    c = LambConstants(float(chi), float(loss_factor))
    flat = s.ravel()
    result = np.zeros(flat.shape, dtype=complex)
    order = np.argsort(flat)
    bounds = [0.0, 8.0]
    while bounds[-1] < flat.max():
        bounds.append(1.25 * bounds[-1])
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        in_band = (flat[order] > lo) & (flat[order] <= hi) if lo > 0 else flat[order] <= hi
        idx = order[in_band]
        if idx.size == 0:
            continue
        x, w = _nodes(c, hi, _xi_max(hi, xi_max))
        weighted = w * _remainder(c, x)
        step = max(1, _BLOCK // x.size)
        for k in range(0, idx.size, step):
            sk = flat[idx[k:k + step]]
            result[idx[k:k + step]] = scipy.special.j0(sk[:, None] * x[None, :]) @ weighted
    out = result.reshape(s.shape)
    static = (1.0 - c.poisson_ratio) / (2 * np.pi * (1 + 1j * c.loss_factor))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        g = s / (2 * np.pi * (1 + 1j * c.loss_factor)) * (out + _added_back(c, s))
    return np.where(s == 0, static, g)


def rayleigh_dimensionless(s, chi: float, loss_factor: float = 0.0):
    """The Rayleigh-pole (far-field) term alone: g_R(s) = -i s R H0^(2)(xi_R s) / (4 (1 + i eta)).

    Parameters
    ----------
    s : array_like
        Dimensionless distance omega r / Cs (> 0).
    chi : float
        Speed ratio Cs/Cp (dimensionless).
    loss_factor : float
        eta (dimensionless, default 0).

    Returns
    -------
    numpy.ndarray
        g_R(s), complex, dimensionless (compare :func:`lamb_dimensionless`).
    """
    c = LambConstants(float(chi), float(loss_factor))
    s = np.asarray(s, dtype=float)
    return -1j * s * c.residue * scipy.special.hankel2(0, c.xi_rayleigh * s) / (
        4.0 * (1.0 + 1j * c.loss_factor))


@dataclass(frozen=True)
class LambTable:
    """g(s) exp(+i Re(xi_R) s) on s = 0, S_STEP, ..., s_max (linear interpolation in between).

    Calling the table with an array of s (dimensionless, within [0, s_max])
    returns g(s), complex.

    Attributes
    ----------
    constants : LambConstants
        The halfspace.
    s_step : float
        Grid step in s (dimensionless).
    demodulated : numpy.ndarray
        g(s) exp(+i Re(xi_R) s) on the grid (complex, slowly varying).
    """

    constants: LambConstants
    s_step: float
    demodulated: np.ndarray

    @property
    def s_max(self) -> float:
        return self.s_step * (self.demodulated.size - 1)

    def __call__(self, s):
        s = np.asarray(s, dtype=float)
        grid = np.arange(self.demodulated.size) * self.s_step
        values = (np.interp(s, grid, self.demodulated.real)
                  + 1j * np.interp(s, grid, self.demodulated.imag))
        return values * np.exp(-1j * self.constants.xi_rayleigh.real * s)


@functools.lru_cache(maxsize=16)
def lamb_table(chi: float, loss_factor: float, s_max: float, s_step: float = S_STEP) -> LambTable:
    """The memoised table of g(s) for 0 <= s <= s_max (callers round s_max up to a multiple of 32).

    Parameters
    ----------
    chi : float
        Speed ratio Cs/Cp (dimensionless).
    loss_factor : float
        eta (dimensionless).
    s_max : float
        Largest dimensionless distance omega r / Cs covered.
    s_step : float
        Grid step in s (default ``S_STEP``).

    Returns
    -------
    LambTable
        The table (built with :func:`lamb_dimensionless`; up to 16 are kept).
    """
    c = LambConstants(float(chi), float(loss_factor))
    s = np.arange(int(math.ceil(s_max / s_step)) + 1) * s_step
    g = lamb_dimensionless(s, chi, loss_factor)
    return LambTable(c, s_step, g * np.exp(1j * c.xi_rayleigh.real * s))


def _table_for(soil: Soil, damping: bool, s_needed: float) -> LambTable:
    s_max = 32.0 * max(1, math.ceil(s_needed / 32.0))
    return lamb_table(soil.speed_ratio, soil.loss_factor if damping else 0.0, s_max)


def lamb_green(distance_m, frequency_hz, soil: Soil, *, damping: bool = True):
    """u_z / P of a vertical point load, exact halfspace (Lamb), in m/N; broadcast over r and f.

    ``distance_m`` > 0.  ``damping=False`` drops the loss factor.  At f = 0
    the soil is elastic (Boussinesq with the real G): hysteretic damping
    G (1 + i eta) acts on vibration, and the paper's law has no damping at
    f = 0 either; for f > 0 the modulus is G (1 + i eta).  Uses the
    memoised table of g(s) (module docstring): u / P = g(omega r / Cs) / (G r).

    Parameters
    ----------
    distance_m : array_like
        Distance r > 0 from the load, m.
    frequency_hz : array_like
        Frequency, Hz (>= 0); broadcast against ``distance_m``.
    soil : Soil
        The halfspace (rho, Cp, Cs, eta; its ``c_rayleigh_m_s`` is not used:
        the Rayleigh pole is the root of eq. 13).
    damping : bool
        Use the loss factor.

    Returns
    -------
    numpy.ndarray
        Complex compliance u_z / P, m/N, positive in the load's direction.
    """
    r = np.asarray(distance_m, dtype=float)
    f = np.asarray(frequency_hz, dtype=float)
    s = (2.0 * np.pi / soil.c_s_m_s) * f * r
    table = _table_for(soil, damping, float(np.max(s)) if s.size else 0.0)
    u = table(s) / (soil.shear_modulus_pa * r)
    if damping and soil.loss_factor > 0 and np.any(f == 0):
        u = np.where(f == 0, _boussinesq(r, soil), u)      # static: elastic (see docstring)
    return u


def _boussinesq(distance_m, soil: Soil):
    """Static surface displacement per unit vertical point force, u / P = (1 - nu) / (2 pi G r)."""
    return (1.0 - soil.poisson_ratio) / (2.0 * np.pi * soil.shear_modulus_pa
                                         * np.asarray(distance_m, dtype=float))
