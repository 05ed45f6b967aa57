"""Surface stiffness of a horizontally layered ground in the wavenumber domain.

The profile is a :class:`urva_exudyn.soil.layered.LayeredSoil`.  Wavenumber
kernel (direct stiffness method, plane P-SV waves exp(i (omega t - k x)), z down).  With the real-valued variables
u~x = -i u_x and tau~ = -i sigma_xz the layer and halfspace stiffness
matrices are real for real k, omega and elastic layers, and symmetric
(reciprocity).  In a layer the field is a sum of down-going waves
exp(-nu z) and up-going waves exp(nu (z - h)), nu_p = sqrt(k^2 - k_p^2),
nu_s = sqrt(k^2 - k_s^2) with Re nu >= 0: each amplitude is normalised at
the face it leaves, so only exp(-nu h) (modulus <= 1) appears: the layer
matrices are free of growing exponentials and stable for any thickness and
wavenumber.  Eigenvectors (u~x, u_z, tau~, sigma_zz) for exp(gamma z):

    P: (-k, gamma, -2 mu k gamma, mu (2 k^2 - k_s^2)),   gamma = -+ nu_p
    S: (-gamma, k, -mu (2 k^2 - k_s^2), 2 mu k gamma),   gamma = -+ nu_s

Layer: K = T D^-1 with D (face displacements) and T (face forces) from the
eigenvectors; halfspace: K = -T_d U_d^-1 (down-going waves only).  The
surface impedance is condensed from the halfspace up (2 x 2 blocks only):
Z <- K_11 - K_12 (K_22 + Z)^-1 K_21; its inverse is the surface
flexibility, whose (z, z) entry F(k, omega) gives the vertical surface
displacement of a vertical point load P (m/N):

    u_z(r) = P / (2 pi) int_0^inf F(k, omega) J0(k r) k dk.

Constant-Q (hysteretic) damping: complex moduli G (1 + i eta), lambda (1 + i eta)
per layer.  Precision: the P and S eigenvectors become parallel for
k >> k_s, which costs about (k / k_s)^2 in relative precision (1e-6 at
k = 1e4 k_s).
"""
from __future__ import annotations

import numpy as np

from .layered import Layer, LayeredSoil

__all__ = ["root", "moduli", "layer_stiffness", "global_determinant", "surface_flexibility",
           "vertical_flexibility"]

# 2 x 2 matrices are tuples (a00, a01, a10, a11) of broadcast arrays.

def _mm(a, b):
    return (a[0] * b[0] + a[1] * b[2], a[0] * b[1] + a[1] * b[3],
            a[2] * b[0] + a[3] * b[2], a[2] * b[1] + a[3] * b[3])


def _inv(a):
    det = a[0] * a[3] - a[1] * a[2]
    return (a[3] / det, -a[1] / det, -a[2] / det, a[0] / det)


def _add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def _sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def _neg(a):
    return tuple(-x for x in a)


def _cols(a, d0, d1):
    """a @ diag(d0, d1)."""
    return (a[0] * d0, a[1] * d1, a[2] * d0, a[3] * d1)


def root(z):
    """sqrt with Re >= 0, and +i |.| on the negative real axis (waves going down, or decaying).

    The branch of every vertical wavenumber nu = sqrt(k^2 - k_s^2) in the soil
    package: the waves radiate into the ground or decay with depth (the
    layered kernel here, and the homogeneous halfspace of :mod:`urva_exudyn.soil.lamb`).

    Parameters
    ----------
    z : array_like
        Complex numbers (e.g. k^2 - k_s^2, 1/m^2).

    Returns
    -------
    numpy.ndarray
        Their square roots on that branch, complex.
    """
    w = np.sqrt(np.asarray(z, dtype=complex))
    return np.where((w.real == 0) & (w.imag < 0), -w, w)


def moduli(medium: Layer, omega, damping: bool):
    """mu*, k_s^2, k_p^2 of one medium at a (complex) angular frequency.

    Parameters
    ----------
    medium : Layer
        The material.
    omega : complex or array_like
        Angular frequency, rad/s.
    damping : bool
        Complex moduli G (1 + i eta), lambda (1 + i eta); False: elastic.

    Returns
    -------
    tuple
        Shear modulus mu* (Pa) and the squared shear and compression
        wavenumbers k_s^2 = rho omega^2 / mu*, k_p^2 (1/m^2).
    """
    factor = 1.0 + 1j * medium.loss_factor if damping else 1.0
    mu = medium.shear_modulus_pa * factor
    m = medium.density_kg_m3 * medium.c_p_m_s**2 * factor
    rho_w2 = medium.density_kg_m3 * omega**2
    return mu, rho_w2 / mu, rho_w2 / m


def _wave_blocks(k, mu, ks2, kp2):
    """(U_d, T_d, U_u, T_u, nu_p, nu_s): displacement and traction rows of the down- and up-going waves."""
    nu_p, nu_s = root(k * k - kp2), root(k * k - ks2)
    two = mu * (2.0 * k * k - ks2)
    u_d = (-k, nu_s, -nu_p, k)
    t_d = (2.0 * mu * k * nu_p, -two, two, -2.0 * mu * k * nu_s)
    u_u = (-k, -nu_s, nu_p, k)
    t_u = (-2.0 * mu * k * nu_p, -two, two, 2.0 * mu * k * nu_s)
    return u_d, t_d, u_u, t_u, nu_p, nu_s


def _halfspace_stiffness(k, omega, medium: Layer, *, damping: bool = True):
    """2 x 2 stiffness (force on the halfspace per surface displacement), K = -T_d U_d^-1."""
    u_d, t_d, _, _, _, _ = _wave_blocks(k, *moduli(medium, omega, damping))
    return _neg(_mm(t_d, _inv(u_d)))


def layer_stiffness(k, omega, medium: Layer, *, damping: bool = True, denominator: bool = False):
    """The layer's 4 x 4 stiffness as 2 x 2 blocks (K11, K12, K21, K22): top/bottom face forces per
    top/bottom face displacements (exponential-free: module docstring).

    ``denominator=True`` returns (blocks, d) with d = det D / (nu_p nu_s k^2) times the phase
    factor |e_p e_s| / (e_p e_s), e = exp(-nu h): real for an elastic layer, zero where the layer
    with both faces fixed resonates (the poles of K), and bounded.

    Parameters
    ----------
    k : complex or array_like
        Horizontal wavenumber, 1/m.
    omega : complex or array_like
        Angular frequency, rad/s; broadcast against ``k``.
    medium : Layer
        The layer (finite thickness).
    damping : bool
        Use its loss factor.
    denominator : bool
        Also return d (above).

    Returns
    -------
    tuple
        (K11, K12, K21, K22), each a 2 x 2 block as a tuple (a00, a01, a10, a11)
        of arrays: face tractions per face displacements (Pa/m), in the
        real-valued variables of the module docstring; with ``denominator``,
        (blocks, d).
    """
    u_d, t_d, u_u, t_u, nu_p, nu_s = _wave_blocks(k, *moduli(medium, omega, damping))
    e_p, e_s = np.exp(-nu_p * medium.thickness_m), np.exp(-nu_s * medium.thickness_m)
    # D = [[A, B], [C, E]] = [[U_d, U_u L], [U_d L, U_u]], T = [[-T_d, -T_u L], [T_d L, T_u]]
    a_inv = _inv(u_d)
    b, c = _cols(u_u, e_p, e_s), _cols(u_d, e_p, e_s)
    schur = _sub(u_u, _mm(c, _mm(a_inv, b)))
    s_inv = _inv(schur)
    ca = _mm(c, a_inv)
    x21 = _neg(_mm(s_inv, ca))
    x22 = s_inv
    x12 = _neg(_mm(a_inv, _mm(b, s_inv)))
    x11 = _sub(a_inv, _mm(x12, ca))
    t_ul, t_dl = _cols(t_u, e_p, e_s), _cols(t_d, e_p, e_s)
    k11 = _neg(_add(_mm(t_d, x11), _mm(t_ul, x21)))
    k12 = _neg(_add(_mm(t_d, x12), _mm(t_ul, x22)))
    k21 = _add(_mm(t_dl, x11), _mm(t_u, x21))
    k22 = _add(_mm(t_dl, x12), _mm(t_u, x22))
    if not denominator:
        return k11, k12, k21, k22
    phase = np.exp(1j * np.imag((nu_p + nu_s) * medium.thickness_m))       # |e_p e_s| / (e_p e_s)
    det_d = (u_d[0] * u_d[3] - u_d[1] * u_d[2]) * (schur[0] * schur[3] - schur[1] * schur[2])
    return (k11, k12, k21, k22), det_d / (nu_p * nu_s * k * k) * phase


def _surface_impedance(k, omega, profile: LayeredSoil, *, damping: bool = True):
    """2 x 2 surface stiffness of the whole profile (condensed from the halfspace up)."""
    z = _halfspace_stiffness(k, omega, profile.halfspace, damping=damping)
    for medium in reversed(profile.layers):
        k11, k12, k21, k22 = layer_stiffness(k, omega, medium, damping=damping)
        z = _sub(k11, _mm(k12, _mm(_inv(_add(k22, z)), k21)))
    return z


def global_determinant(k, omega, profile: LayeredSoil, *, damping: bool = False):
    """det of the assembled global stiffness (every interface free), normalised by (G k)^2 per node,
    times each layer's denominator (``layer_stiffness``).

    By the Schur complement det K is det Z times the determinants of the
    condensation pivots K_22 + Z: zero where a free-surface mode exists (the
    Rayleigh modes); the pivots' poles and the layers' own poles (which sit
    right next to the roots of modes trapped in a soft layer under a stiffer,
    evanescent one) are gone, so that every root is a sign change.

    Parameters
    ----------
    k : complex or array_like
        Horizontal wavenumber, 1/m.
    omega : array_like
        Angular frequency, rad/s; broadcast against ``k``.
    profile : LayeredSoil
        The profile.
    damping : bool
        Use the loss factors (default False: the elastic modes).

    Returns
    -------
    numpy.ndarray
        The normalised determinant (dimensionless; real for an elastic profile
        at real k and omega).
    """
    z = _halfspace_stiffness(k, omega, profile.halfspace, damping=damping)
    scale = profile.halfspace.shear_modulus_pa * k
    product = 1.0
    for medium in reversed(profile.layers):
        (k11, k12, k21, k22), d = layer_stiffness(k, omega, medium, damping=damping, denominator=True)
        pivot = _add(k22, z)
        product = product * d * (pivot[0] * pivot[3] - pivot[1] * pivot[2]) / scale**2
        z = _sub(k11, _mm(k12, _mm(_inv(pivot), k21)))
        scale = medium.shear_modulus_pa * k
    return product * (z[0] * z[3] - z[1] * z[2]) / scale**2


def surface_flexibility(k, omega, profile: LayeredSoil, *, damping: bool = True):
    """2 x 2 surface flexibility of the profile (the inverse of its condensed surface stiffness).

    Parameters
    ----------
    k : complex or array_like
        Horizontal wavenumber, 1/m.
    omega : complex or array_like
        Angular frequency, rad/s; broadcast against ``k``.
    profile : LayeredSoil
        The profile.
    damping : bool
        Use the loss factors.

    Returns
    -------
    tuple
        (a00, a01, a10, a11) of arrays, surface displacement per unit surface
        traction amplitude (m/Pa) in the variables (u~x, u_z) of the module
        docstring; a11 is F_zz.
    """
    return _inv(_surface_impedance(k, omega, profile, damping=damping))


def vertical_flexibility(k, omega, profile: LayeredSoil, *, damping: bool = True):
    """F_zz(k, omega): vertical surface displacement per unit vertical surface traction amplitude.

    The kernel of u_z(r) / P = (1 / 2 pi) int_0^inf F(k, omega) J0(k r) k dk (module docstring).

    Parameters
    ----------
    k : complex or array_like
        Horizontal wavenumber, 1/m.
    omega : complex or array_like
        Angular frequency, rad/s; broadcast against ``k``.
    profile : LayeredSoil
        The profile.
    damping : bool
        Use the loss factors.

    Returns
    -------
    numpy.ndarray
        F_zz, complex, m/Pa.
    """
    z = _surface_impedance(k, omega, profile, damping=damping)
    return z[0] / (z[0] * z[3] - z[1] * z[2])
