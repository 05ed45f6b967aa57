"""Soil parameters of a homogeneous halfspace (paper section 3.2, eq. 12-14).

A soil is given by its density, its compression and shear wave speeds and a
material damping law: the paper's constant Q (loss factor eta = 1/Q, the
default), a frequency-independent attenuation exp(-alpha r), or a Q that
follows a power law of frequency, Q(f) = Q0 (f / f0)^n (:data:`DAMPING_LAWS`).  The Rayleigh speed is either given (the paper uses
the measured Cr = 156 m/s at Haeren) or taken from the root of the Rayleigh
equation (eq. 13, read with kappa = Cr/Cs: the paper misprints kappa^2 = Cr/Cs).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..errors import InputError
from ..tomlio import Table

__all__ = ["MAX_SPEED_RATIO", "DAMPING_LAWS", "DEFAULT_Q_REFERENCE_HZ", "MAX_Q_EXPONENT", "poisson_ratio_from_speed_ratio", "rayleigh_ratio", "speed_ratio_from_rayleigh",
           "Soil", "soil_from_speeds", "homogeneous_soil_from_table"]

#: Largest Cs/Cp for a non-negative Poisson ratio (eq. 12 gives nu = 0 at chi = 1/sqrt(2)).
MAX_SPEED_RATIO = 1.0 / math.sqrt(2.0)

#: The material damping laws of a homogeneous soil, alpha(f) the attenuation rate in exp(-alpha r):
#: ``constant_q`` alpha = pi eta f / Cr (section 3.1, the paper's); ``constant_alpha`` alpha =
#: ``attenuation_per_m``, the same at every frequency; ``power_q`` Q(f) = Q0 (f / f0)^n with Q0 = 1/eta,
#: f0 = ``q_reference_hz`` and n = ``q_exponent``, i.e. alpha = pi eta f0^n f^(1-n) / Cr.
DAMPING_LAWS = ("constant_q", "constant_alpha", "power_q")
#: Reference frequency f0 of the ``power_q`` law when none is given, Hz.
DEFAULT_Q_REFERENCE_HZ = 50.0
#: Largest |n| of the ``power_q`` law: alpha = pi eta f0^n f^(1-n) / Cr stays finite at f = 0 for n <= 1
#: (n = 1 is a frequency-independent attenuation, n = 0 constant Q).
MAX_Q_EXPONENT = 1.0


def poisson_ratio_from_speed_ratio(chi: float) -> float:
    """Poisson ratio nu from chi = Cs/Cp (eq. 12): nu = (1 - 2 chi^2) / (2 (1 - chi^2)).

    Parameters
    ----------
    chi : float
        Speed ratio Cs/Cp (dimensionless, 0 < chi < 1).

    Returns
    -------
    float
        The Poisson ratio (dimensionless).
    """
    return (1.0 - 2.0 * chi**2) / (2.0 * (1.0 - chi**2))


def rayleigh_ratio(chi: float) -> float:
    """kappa = Cr/Cs, the root in (0, 1) of the Rayleigh equation (eq. 13).

    kappa^6 - 8 kappa^4 + (24 - 16 chi^2) kappa^2 + 16 (chi^2 - 1) = 0 with
    chi = Cs/Cp.  The cubic in x = kappa^2 is negative at x = 0 and equals 1 at
    x = 1, and has exactly one root in between for 0 < chi < 1.

    Parameters
    ----------
    chi : float
        Speed ratio Cs/Cp (dimensionless).

    Returns
    -------
    float
        kappa = Cr/Cs (dimensionless); 0.9240 for Haeren's 169/305.

    Raises
    ------
    ValueError
        ``chi`` outside (0, 1).
    """
    if not 0.0 < chi < 1.0:
        raise ValueError(f"chi = Cs/Cp must lie in (0, 1), got {chi!r}")

    def cubic(x: float) -> float:
        return x**3 - 8.0 * x**2 + (24.0 - 16.0 * chi**2) * x + 16.0 * (chi**2 - 1.0)

    return math.sqrt(brentq(cubic, 0.0, 1.0, xtol=1e-15))


def speed_ratio_from_rayleigh(c_p_m_s: float, c_rayleigh_m_s: float) -> float:
    """chi = Cs/Cp such that kappa(chi) * chi = Cr/Cp (eq. 13 inverted, Cs from Cp and Cr).

    Cr/Cp = kappa(chi) chi grows monotonically with chi; for nu in [0, 0.5) it
    lies between 0 and kappa(1/sqrt 2) / sqrt 2 = 0.6256.

    Parameters
    ----------
    c_p_m_s : float
        Compression wave speed Cp, m/s.
    c_rayleigh_m_s : float
        Rayleigh wave speed Cr, m/s.

    Returns
    -------
    float
        chi = Cs/Cp (dimensionless).

    Raises
    ------
    ValueError
        Cr/Cp outside (0, 0.6256) (no Poisson ratio in [0, 0.5) gives it).
    """
    target = c_rayleigh_m_s / c_p_m_s
    upper = MAX_SPEED_RATIO
    top = rayleigh_ratio(upper) * upper
    if not 0.0 < target < top:
        raise ValueError(f"Cr/Cp = {target:.4g} must lie in (0, {top:.4f}) for 0 <= nu < 0.5")
    return brentq(lambda chi: rayleigh_ratio(chi) * chi - target, 1e-9, upper, xtol=1e-15)


@dataclass(frozen=True)
class Soil:
    """A homogeneous, hysteretically damped halfspace, in SI units.

    ``c_rayleigh_m_s`` is the Rayleigh speed that the Green's functions use
    (Table 1); ``loss_factor`` is eta = 1/Q of the constant-Q material damping
    exp(-pi eta f r / Cr) (section 3.1), the default ``damping_law``.  The
    other laws (:data:`DAMPING_LAWS`) change the attenuation of the paper's
    Green's functions (:func:`urva_exudyn.soil.greens.attenuation_per_m`);
    the exact and layered Green's functions take constant Q only.

    Attributes
    ----------
    density_kg_m3 : float
        Density rho, kg/m^3.
    c_p_m_s, c_s_m_s : float
        Compression and shear wave speeds Cp and Cs, m/s (Cs < Cp / sqrt 2: nu >= 0).
    c_rayleigh_m_s : float
        Rayleigh wave speed Cr, m/s (< Cs): measured, or the root of eq. 13.
    loss_factor : float
        eta = 1/Q in [0, 1), dimensionless.
    source : str
        Where it comes from (a file name), for messages.
    damping_law : str
        One of :data:`DAMPING_LAWS` (default ``constant_q``, the paper's).
    attenuation_per_m : float
        alpha of the ``constant_alpha`` law, 1/m (>= 0; unused by the other laws).
    q_exponent : float
        n of the ``power_q`` law, dimensionless, in [-1, 1] (unused by the other laws).
    q_reference_hz : float
        f0 of the ``power_q`` law, Hz (> 0), where Q(f0) = 1/eta.

    Raises
    ------
    InputError
        A value that is not finite and positive, Cs >= Cp / sqrt 2, Cr >= Cs,
        a loss factor outside [0, 1), an unknown damping law, a negative
        attenuation, an exponent outside [-1, 1] or a reference frequency <= 0.
    """

    density_kg_m3: float
    c_p_m_s: float
    c_s_m_s: float
    c_rayleigh_m_s: float
    loss_factor: float
    source: str = ""
    damping_law: str = "constant_q"
    attenuation_per_m: float = 0.0
    q_exponent: float = 0.0
    q_reference_hz: float = DEFAULT_Q_REFERENCE_HZ

    def __post_init__(self):
        _check_soil(self.density_kg_m3, self.c_p_m_s, self.c_s_m_s, self.c_rayleigh_m_s,
                    self.loss_factor, source=self.source or None)
        _check_damping_law(self.damping_law, self.attenuation_per_m, self.q_exponent, self.q_reference_hz,
                           source=self.source or None)

    @property
    def constant_q(self) -> bool:
        """True for the paper's constant-Q damping (the only law of the exact and layered Green's functions)."""
        return self.damping_law == "constant_q"

    def quality_factor_at(self, frequency_hz):
        """Q(f) of the damping law: pi f / (alpha(f) Cr) (inf where alpha = 0).

        Parameters
        ----------
        frequency_hz : float or array_like
            Frequency f, Hz (> 0).

        Returns
        -------
        numpy.ndarray
            Q(f), dimensionless.
        """
        f = np.asarray(frequency_hz, dtype=float)
        alpha = self.attenuation_rate_per_m(f)
        with np.errstate(divide="ignore"):
            return np.where(alpha > 0, np.pi * f / (np.where(alpha > 0, alpha, 1.0) * self.c_rayleigh_m_s), np.inf)

    def attenuation_rate_per_m(self, frequency_hz):
        """alpha(f) of exp(-alpha r), the material damping of the damping law (:data:`DAMPING_LAWS`), 1/m.

        Parameters
        ----------
        frequency_hz : float or array_like
            Frequency f, Hz (>= 0).

        Returns
        -------
        numpy.ndarray
            alpha(f), 1/m, of the shape of ``frequency_hz``.
        """
        f = np.asarray(frequency_hz, dtype=float)
        if self.damping_law == "constant_alpha":
            return np.full(f.shape, float(self.attenuation_per_m))
        if self.damping_law == "power_q":
            n, f0 = self.q_exponent, self.q_reference_hz
            return (np.pi * self.loss_factor * f0 ** n / self.c_rayleigh_m_s) * np.power(np.abs(f), 1.0 - n)
        return (np.pi * self.loss_factor / self.c_rayleigh_m_s) * f

    @property
    def speed_ratio(self) -> float:
        """chi = Cs/Cp (eq. 12)."""
        return self.c_s_m_s / self.c_p_m_s

    @property
    def poisson_ratio(self) -> float:
        """nu from chi = Cs/Cp (eq. 12)."""
        return poisson_ratio_from_speed_ratio(self.speed_ratio)

    @property
    def shear_modulus_pa(self) -> float:
        """G = rho Cs^2 (eq. 14)."""
        return self.density_kg_m3 * self.c_s_m_s**2

    @property
    def kappa(self) -> float:
        """kappa = Cr/Cs with the Cr in use (measured or eq. 13)."""
        return self.c_rayleigh_m_s / self.c_s_m_s

    @property
    def kappa_rayleigh_equation(self) -> float:
        """kappa from the root of eq. 13 for this soil's Cs/Cp (independent of the Cr in use)."""
        return rayleigh_ratio(self.speed_ratio)

    @property
    def quality_factor(self) -> float:
        """Q = 1/eta (inf for an undamped soil)."""
        return math.inf if self.loss_factor == 0 else 1.0 / self.loss_factor

    def rayleigh_wavelength_m(self, frequency_hz):
        """lambda_r = Cr / f (Table 1, appendix).

        Parameters
        ----------
        frequency_hz : float or array_like
            Frequency, Hz (> 0).

        Returns
        -------
        float or numpy.ndarray
            The Rayleigh wavelength, m.
        """
        return self.c_rayleigh_m_s / frequency_hz


def _check_soil(rho, c_p, c_s, c_r, eta, *, source=None, fields=None):
    fields = fields or {}

    def bad(name, value, problem):
        return InputError(problem, source=source, field=fields.get(name, name), value=value)

    for name, value in (("density_kg_m3", rho), ("c_p_m_s", c_p), ("c_s_m_s", c_s),
                        ("c_rayleigh_m_s", c_r)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise bad(name, value, "must be a finite number > 0")
    if not c_s < c_p * MAX_SPEED_RATIO:
        raise bad("c_s_m_s", c_s, f"must be below c_p_m_s/sqrt(2) = {c_p * MAX_SPEED_RATIO:.6g} "
                  "(Cs < Cp, and Poisson ratio >= 0 by eq. 12)")
    if not c_r < c_s:
        raise bad("c_rayleigh_m_s", c_r, f"must be below c_s_m_s = {c_s:g} (Cr < Cs)")
    if not (isinstance(eta, (int, float)) and math.isfinite(eta) and 0 <= eta < 1):
        raise bad("loss_factor", eta, "must be a finite number in [0, 1)")


def _check_damping_law(law, alpha, n, f0, *, source=None, fields=None):
    fields = fields or {}

    def bad(name, value, problem):
        return InputError(problem, source=source, field=fields.get(name, name), value=value)

    if law not in DAMPING_LAWS:
        raise bad("damping_law", law, f"must be one of {', '.join(DAMPING_LAWS)}")
    if not (isinstance(alpha, (int, float)) and math.isfinite(alpha) and alpha >= 0):
        raise bad("attenuation_per_m", alpha, "must be a finite number >= 0 (1/m)")
    if not (isinstance(n, (int, float)) and math.isfinite(n) and abs(n) <= MAX_Q_EXPONENT):
        raise bad("q_exponent", n, f"must be a finite number in [-{MAX_Q_EXPONENT:g}, {MAX_Q_EXPONENT:g}]")
    if not (isinstance(f0, (int, float)) and math.isfinite(f0) and f0 > 0):
        raise bad("q_reference_hz", f0, "must be a finite number > 0 (Hz)")


def soil_from_speeds(density_kg_m3: float, c_p_m_s: float, c_s_m_s: float | None = None, *,
                     c_rayleigh_m_s: float | None = None, loss_factor: float = 0.0,
                     quality_factor: float | None = None, source: str = "", damping_law: str = "constant_q",
                     attenuation_per_m: float = 0.0, q_exponent: float = 0.0,
                     q_reference_hz: float = DEFAULT_Q_REFERENCE_HZ) -> Soil:
    """A soil from rho and two of the three wave speeds (eq. 12-14).

    Without ``c_rayleigh_m_s`` it is Cs times the root of eq. 13; without
    ``c_s_m_s`` the shear speed follows from Cp and Cr by inverting eq. 13
    (how the paper got Cs = 169 m/s from Cp = 305 and Cr = 156 m/s).
    ``quality_factor`` Q, if given, sets eta = 1/Q.

    Parameters
    ----------
    density_kg_m3 : float
        Density rho, kg/m^3.
    c_p_m_s : float
        Compression wave speed Cp, m/s.
    c_s_m_s : float, optional
        Shear wave speed Cs, m/s; None: from Cp and Cr (eq. 13 inverted).
    c_rayleigh_m_s : float, optional
        Rayleigh wave speed Cr, m/s; None: Cs times the root of eq. 13.
    loss_factor : float
        eta = 1/Q, dimensionless (default 0: no material damping).
    quality_factor : float, optional
        Q > 1 (dimensionless); overrides ``loss_factor``.
    source : str
        Where the values come from, for messages.
    damping_law, attenuation_per_m, q_exponent, q_reference_hz
        The material damping law and its parameters (:class:`Soil`).

    Returns
    -------
    Soil
        The soil.

    Raises
    ------
    InputError
        Neither Cs nor Cr, a value that is not finite and positive, Q <= 1,
        Cs >= Cp / sqrt 2, or a Cr that no Poisson ratio in [0, 0.5) gives.
    """
    if quality_factor is not None:
        if not (math.isfinite(quality_factor) and quality_factor > 1):
            raise InputError("must be a finite number > 1", source=source or None,
                             field="quality_factor", value=quality_factor)
        loss_factor = 1.0 / quality_factor
    for name, value in (("density_kg_m3", density_kg_m3), ("c_p_m_s", c_p_m_s)):
        if not (math.isfinite(value) and value > 0):
            raise InputError("must be a finite number > 0", source=source or None, field=name,
                             value=value)
    if c_s_m_s is None:
        if c_rayleigh_m_s is None:
            raise InputError("give c_s_m_s or c_rayleigh_m_s (two of the three wave speeds)",
                             source=source or None, field="c_s_m_s")
        if not (math.isfinite(c_rayleigh_m_s) and c_rayleigh_m_s > 0):
            raise InputError("must be a finite number > 0", source=source or None,
                             field="c_rayleigh_m_s", value=c_rayleigh_m_s)
        try:
            c_s_m_s = c_p_m_s * speed_ratio_from_rayleigh(c_p_m_s, c_rayleigh_m_s)
        except ValueError as exc:
            raise InputError(str(exc), source=source or None, field="c_rayleigh_m_s",
                             value=c_rayleigh_m_s) from None
    elif c_rayleigh_m_s is None:
        if not (math.isfinite(c_s_m_s) and c_s_m_s > 0):
            raise InputError("must be a finite number > 0", source=source or None,
                             field="c_s_m_s", value=c_s_m_s)
        if not c_s_m_s < c_p_m_s * MAX_SPEED_RATIO:
            raise InputError(f"must be below c_p_m_s/sqrt(2) = {c_p_m_s * MAX_SPEED_RATIO:.6g} "
                             "(Cs < Cp, and Poisson ratio >= 0 by eq. 12)",
                             source=source or None, field="c_s_m_s", value=c_s_m_s)
        c_rayleigh_m_s = c_s_m_s * rayleigh_ratio(c_s_m_s / c_p_m_s)
    return Soil(float(density_kg_m3), float(c_p_m_s), float(c_s_m_s), float(c_rayleigh_m_s),
                float(loss_factor), source, damping_law, float(attenuation_per_m), float(q_exponent),
                float(q_reference_hz))


def homogeneous_soil_from_table(table: Table) -> Soil:
    """A homogeneous soil from one TOML table; calls ``table.finish()`` (unknown keys are errors).

    Keys: ``density_kg_m3`` (required), ``c_p_m_s`` (required), ``c_s_m_s`` and
    ``c_rayleigh_m_s`` (at least one; a missing Cr comes from eq. 13, a missing
    Cs from eq. 13 inverted), and one of ``quality_factor`` (Q > 1) or
    ``loss_factor`` (eta in [0, 1)); neither means no material damping.
    ``damping_law`` (:data:`DAMPING_LAWS`, default ``constant_q``) with
    ``attenuation_per_m`` (``constant_alpha``) or ``q_exponent`` and
    ``q_reference_hz`` (``power_q``, Q(f) = Q0 (f / f0)^n with Q0 the
    ``quality_factor``).

    Parameters
    ----------
    table : Table
        The soil's table (a soil file's root, or a scenario's inline ``[soil]``).

    Returns
    -------
    Soil
        The soil (:func:`soil_from_speeds`).

    Raises
    ------
    InputError
        A missing, unknown or out-of-range key, naming the file, the key and its line.
    """
    rho = table.positive("density_kg_m3")
    c_p = table.positive("c_p_m_s")
    c_s = table.positive("c_s_m_s", None)
    c_r = table.positive("c_rayleigh_m_s", None)
    if table.has("quality_factor") and table.has("loss_factor"):
        raise table.error("loss_factor", "give quality_factor or loss_factor, not both",
                          table.data["loss_factor"])
    q = table.number("quality_factor", None, minimum=1.0, exclusive_minimum=True)
    eta = table.number("loss_factor", 0.0, minimum=0.0, maximum=0.999)
    law = table.string("damping_law", "constant_q", choices=DAMPING_LAWS)
    alpha = table.number("attenuation_per_m", 0.0, minimum=0.0)
    n = table.number("q_exponent", 0.0, minimum=-MAX_Q_EXPONENT, maximum=MAX_Q_EXPONENT)
    f0 = table.positive("q_reference_hz", DEFAULT_Q_REFERENCE_HZ)
    for key, needed_by in (("attenuation_per_m", "constant_alpha"), ("q_exponent", "power_q"),
                           ("q_reference_hz", "power_q")):
        if table.has(key) and law != needed_by:
            raise table.error(key, f"belongs to damping_law = \"{needed_by}\" (this soil's law is \"{law}\")",
                              table.data[key])
    table.finish()
    if c_s is None and c_r is None:
        raise table.error(None, "give c_s_m_s or c_rayleigh_m_s (two of the three wave speeds)")
    fields = {name: table.field(name) for name in
              ("density_kg_m3", "c_p_m_s", "c_s_m_s", "c_rayleigh_m_s", "loss_factor")}

    def located(name):
        return table.line_of(name)

    try:
        return soil_from_speeds(rho, c_p, c_s, c_rayleigh_m_s=c_r, loss_factor=eta,
                                quality_factor=q, source=table.source, damping_law=law, attenuation_per_m=alpha,
                                q_exponent=n, q_reference_hz=f0)
    except InputError as exc:
        name = exc.field or ""
        raise InputError(exc.problem, source=table.source, field=fields.get(name, name) or None,
                         value=exc.value, line=located(name) if name else None,
                         has_value=exc.value is not None) from None
