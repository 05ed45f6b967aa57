"""Approximate Green's functions of a rigid disk on a homogeneous halfspace (paper eq. 3-6, Table 1).

Time convention exp(+i omega t) (that of numpy's ``irfft``): a delay is
exp(-i phi).  All functions broadcast over their array arguments, so that a
frequency axis, a source axis and a receiver axis can be combined with numpy
broadcasting; callers chunk them to bound memory (see ``foundation.py``).

Readings of the paper used here (each checked numerically against an independent implementation):

* Table 1, near-field amplitude A = 2 r0 / (pi r) on r;
  far-field amplitude A = 2 r0 / (pi sqrt(r_f rbar)) with
  rbar = r - (1 - 2/pi) r0 / (r/r0)^2 (eq. 6; the appendix misprints the denominator as (pi/r0)^2).
* Amplitude switches at r = r_f = beta lambda_r, phase at r* = r'_f =
  beta' lambda_r, lambda_r = Cr / f; eq. 5 values beta = 0.3, beta' = 1.5,
  gamma = 12/13, delta_phi = pi/4 (given by the paper for nu = 1/3 and used by
  it for Haeren's nu = 0.28).
* Constant-Q material damping exp(-pi eta f r / Cr) on every term at distance
  r from the source (r, not r*: the paper does not say which).  A soil with
  another damping law (``Soil.damping_law``: a frequency-independent
  attenuation exp(-alpha r), or Q(f) = Q0 (f / f0)^n) gets exp(-alpha(f) r)
  instead (:func:`attenuation_per_m`), on the same distance r.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import Soil

__all__ = ["DISK_DAMPING_COEFFICIENT", "GreensConstants", "PAPER_CONSTANTS", "disk_static_stiffness",
           "disk_compliance", "attenuation_per_m", "material_damping", "disk_propagation", "disk_green"]

#: Radiation-damping coefficient of eq. 3 (the exact low-frequency value is 0.786).
DISK_DAMPING_COEFFICIENT = 0.74


@dataclass(frozen=True)
class GreensConstants:
    """The constants of eq. 5 (paper: for nu = 1/3).

    Attributes
    ----------
    beta : float
        r_f / lambda_r, where the amplitude switches from near to far field (Table 1).
    beta_prime : float
        r'_f / lambda_r, where the phase switches from near to far field.
    gamma : float
        Near-field phase speed gamma Cr, as a fraction of Cr.
    delta_phi_rad : float
        Far-field phase offset, rad.
    """

    beta: float = 0.3                 # r_f / lambda_r, amplitude near/far limit
    beta_prime: float = 1.5           # r'_f / lambda_r, phase near/far limit
    gamma: float = 12.0 / 13.0        # near-field speed correction: phase speed gamma Cr
    delta_phi_rad: float = math.pi / 4.0   # far-field phase offset


PAPER_CONSTANTS = GreensConstants()


def disk_static_stiffness(radius_m, soil: Soil):
    """K = 4 G r0 / (1 - nu), static vertical stiffness of a rigid disk (eq. 3).

    Parameters
    ----------
    radius_m : float or array_like
        Disk radius r0, m.
    soil : Soil
        The halfspace (G and nu from eq. 12 and 14).

    Returns
    -------
    numpy.ndarray
        K, N/m.
    """
    return 4.0 * soil.shear_modulus_pa * np.asarray(radius_m, dtype=float) / (1.0 - soil.poisson_ratio)


def disk_compliance(frequency_hz, radius_m, soil: Soil):
    """w0 / P = 1 / (K (1 + 0.74 i a0)), a0 = omega r0 / Cs (eq. 3): a rigid disk's own compliance.

    Parameters
    ----------
    frequency_hz : float or array_like
        Frequency, Hz (>= 0).
    radius_m : float or array_like
        Disk radius r0, m; broadcast against ``frequency_hz``.
    soil : Soil
        The halfspace.

    Returns
    -------
    numpy.ndarray
        Complex compliance, m/N.
    """
    f = np.asarray(frequency_hz, dtype=float)
    r0 = np.asarray(radius_m, dtype=float)
    a0 = 2.0 * np.pi * f * r0 / soil.c_s_m_s
    return 1.0 / (disk_static_stiffness(r0, soil) * (1.0 + 1j * DISK_DAMPING_COEFFICIENT * a0))


def attenuation_per_m(frequency_hz, soil: Soil):
    """alpha(f) of the material damping exp(-alpha r) under the soil's damping law, 1/m.

    ``constant_q`` (the paper's, section 3.1): alpha = pi eta f / Cr;
    ``constant_alpha``: the soil's ``attenuation_per_m`` at every frequency;
    ``power_q``: Q(f) = Q0 (f / f0)^n, alpha = pi f / (Q(f) Cr)
    (:data:`urva_exudyn.soil.params.DAMPING_LAWS`).

    Parameters
    ----------
    frequency_hz : float or array_like
        Frequency f, Hz (>= 0).
    soil : Soil
        The halfspace (its damping law, loss factor and Rayleigh speed Cr).

    Returns
    -------
    numpy.ndarray
        alpha(f), 1/m.
    """
    return soil.attenuation_rate_per_m(frequency_hz)


def material_damping(distance_m, frequency_hz, soil: Soil):
    """exp(-alpha r): alpha = pi eta f / Cr for constant Q (section 3.1), else the soil's law.

    The factor that :func:`disk_propagation` applies with ``damping=True``.

    Parameters
    ----------
    distance_m : float or array_like
        Distance r from the source, m.
    frequency_hz : float or array_like
        Frequency f, Hz; broadcast against ``distance_m``.
    soil : Soil
        The halfspace (loss factor eta and Rayleigh speed Cr).

    Returns
    -------
    numpy.ndarray
        The amplitude factor (dimensionless, <= 1).
    """
    f = np.asarray(frequency_hz, dtype=float)
    if not soil.constant_q:
        return np.exp(-attenuation_per_m(f, soil) * np.asarray(distance_m, dtype=float))
    return np.exp(-np.pi * soil.loss_factor * f * np.asarray(distance_m, dtype=float)
                  / soil.c_rayleigh_m_s)


def disk_propagation(distance_m, frequency_hz, radius_m, soil: Soil,
                     constants: GreensConstants = PAPER_CONSTANTS, *, damping: bool = True):
    """w / w0 = A exp(-i phi) exp(-alpha r) at distance r from a disk of radius r0 (eq. 4-6, Table 1).

    ``distance_m`` must be > 0 (the disk's own displacement is ``disk_compliance``).
    Frequency 0 gives the static near field 2 r0 / (pi r) (Boussinesq's 1/r law
    once multiplied by the static compliance).  Terms that depend on r only
    are computed on r's shape before broadcasting; the phase is reduced modulo
    2 pi in float64 and its cosine and sine taken in float32 (phase error
    below 1e-6 rad).

    Parameters
    ----------
    distance_m : array_like
        Distance r > 0 from the disk's centre, m.
    frequency_hz : array_like
        Frequency f, Hz (>= 0); broadcast against ``distance_m``.
    radius_m : float or array_like
        Disk radius r0, m.
    soil : Soil
        The halfspace (its measured Cr sets lambda_r = Cr / f).
    constants : GreensConstants
        beta, beta', gamma, delta_phi of eq. 5 (default the paper's).
    damping : bool
        Apply the material damping exp(-alpha(f) r) of the soil's damping law
        (exp(-pi eta f r / Cr) for constant Q).

    Returns
    -------
    numpy.ndarray
        Complex, dimensionless w / w0, of the broadcast shape.
    """
    r = np.asarray(distance_m, dtype=float)
    f = np.asarray(frequency_hz, dtype=float)
    r0 = np.asarray(radius_m, dtype=float)
    c_r = soil.c_rayleigh_m_s
    two_r0_pi = 2.0 * r0 / np.pi
    # amplitude (Table 1, first row): near on r, far on rbar (eq. 6)
    r_bar = r - (1.0 - 2.0 / np.pi) * r0 / (r / r0) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        far_factor = two_r0_pi / np.sqrt(constants.beta * c_r * r_bar)
    near = two_r0_pi / r
    amplitude = np.where(r * f <= constants.beta * c_r, near, np.sqrt(f) * far_factor)
    if damping and soil.constant_q:
        amplitude = amplitude * np.exp((-np.pi * soil.loss_factor / c_r) * f * r)
    elif damping:
        amplitude = amplitude * np.exp(-attenuation_per_m(f, soil) * r)
    # phase (Table 1, second row) on r* (eq. 6)
    r_star = r - two_r0_pi
    omega = 2.0 * np.pi * f
    near_phase = r_star * f <= constants.beta_prime * c_r     # r* <= r'_f
    slope = np.where(near_phase, 1.0 / (constants.gamma * c_r), 1.0 / c_r)
    phase = omega * r_star * slope
    phase = np.where(near_phase, phase, phase + constants.delta_phi_rad)
    phase = np.remainder(phase, 2.0 * np.pi).astype(np.float32)
    result = np.empty(np.broadcast_shapes(amplitude.shape, phase.shape), dtype=complex)
    np.multiply(amplitude, np.cos(phase), out=result.real)
    np.multiply(amplitude, -np.sin(phase), out=result.imag)
    return result


def disk_green(distance_m, frequency_hz, radius_m, soil: Soil,
               constants: GreensConstants = PAPER_CONSTANTS, *, damping: bool = True):
    """w / P at distance r from a disk of radius r0 carrying force P (eq. 3 x eq. 4), in m/N.

    Parameters
    ----------
    distance_m : array_like
        Distance r > 0 from the disk's centre, m.
    frequency_hz : array_like
        Frequency, Hz (>= 0); broadcast against ``distance_m``.
    radius_m : float or array_like
        Disk radius r0, m.
    soil : Soil
        The halfspace.
    constants : GreensConstants
        The constants of eq. 5 (default the paper's).
    damping : bool
        Apply the material damping.

    Returns
    -------
    numpy.ndarray
        Complex compliance, m/N.
    """
    return disk_compliance(frequency_hz, radius_m, soil) * disk_propagation(
        distance_m, frequency_hz, radius_m, soil, constants, damping=damping)
