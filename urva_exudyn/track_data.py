"""The track as data: rail, supports, layout (paper section 2.1, appendix), read from a track TOML file.

A rail (Euler-Bernoulli, the paper's, or Timoshenko) on discrete supports:
under each rail seat the railpad (k_p, and its damping d_p or loss factor),
the sleeper mass m (half a sleeper) and the ballast (k_b, d_b or a loss
factor), the "2-layer" track of Figure 1.  Any layout (a list of sleeper
positions) and any per-sleeper properties (overrides by sleeper index, e.g. a
voided sleeper) can be given.  :mod:`urva_exudyn.track` builds it in Exudyn
(and re-exports these names).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .tomlio import Table

__all__ = ["DEFAULT_LOSS_FACTOR_FREQUENCY_HZ", "GRAVITY_M_S2", "RAIL_THEORIES", "SUPPORT_FIELDS", "Rail", "Support",
           "Track", "load_track", "track_from_table"]

#: gravitational acceleration (m/s^2)
GRAVITY_M_S2 = 9.81

#: the support properties that can be overridden per sleeper, with their meaning
SUPPORT_FIELDS = {
    "k_pad_n_per_m": "railpad stiffness k_p (eq. 2)",
    "c_pad_n_s_per_m": "railpad damping d_p (eq. 2)",
    "k_ballast_n_per_m": "ballast stiffness k_b (eq. 2)",
    "c_ballast_n_s_per_m": "ballast damping d_b (eq. 2)",
    "sleeper_mass_kg": "half-sleeper mass m (appendix)",
    "pad_loss_factor": "railpad loss factor eta_p: hysteretic k_p (1 + i eta_p), instead of d_p",
    "ballast_loss_factor": "ballast loss factor eta_b: hysteretic k_b (1 + i eta_b), instead of d_b",
}

#: the rail theories: the paper's Euler-Bernoulli ANCF cable, or a Timoshenko beam
RAIL_THEORIES = ("euler_bernoulli", "timoshenko")
#: where the time-domain pass-by turns loss factors into viscous dampers when nobody says otherwise (Hz)
DEFAULT_LOSS_FACTOR_FREQUENCY_HZ = 100.0


@dataclass(frozen=True)
class Rail:
    """Rail section (appendix): Young's modulus E, second moment I, area A_r, density rho_r.

    ``theory`` is ``"euler_bernoulli"`` (the paper's rail) or ``"timoshenko"``,
    which needs the shear modulus G (Pa) and the shear coefficient kappa
    (shear stiffness kappa G A) and has rotary inertia rho I unless
    ``rotary_inertia`` is False.  ``loss_factor`` (eta_r, ``rail_loss_factor``
    in a track file) makes the rail's stiffness hysteretic, EI (1 + i eta_r).

    Attributes
    ----------
    youngs_modulus_pa : float
        E, Pa.
    second_moment_m4 : float
        I of the section, m^4.
    area_m2 : float
        A_r, m^2.
    density_kg_m3 : float
        rho_r, kg/m^3.
    theory : str
        "euler_bernoulli" or "timoshenko".
    shear_modulus_pa : float, optional
        G, Pa (Timoshenko only).
    shear_coefficient : float, optional
        kappa, dimensionless (Timoshenko only).
    rotary_inertia : bool
        Timoshenko: include the rotary inertia rho I.
    loss_factor : float
        eta_r >= 0, dimensionless.

    Raises
    ------
    InputError
        An unknown theory, a Timoshenko rail without G or kappa > 0, or a
        negative loss factor.
    """

    youngs_modulus_pa: float = 210e9
    second_moment_m4: float = 1.9878e-5
    area_m2: float = 0.00638
    density_kg_m3: float = 7850.0
    theory: str = "euler_bernoulli"
    shear_modulus_pa: float | None = None
    shear_coefficient: float | None = None
    rotary_inertia: bool = True
    loss_factor: float = 0.0

    def __post_init__(self):
        if self.theory not in RAIL_THEORIES:
            raise InputError(f"must be one of {', '.join(RAIL_THEORIES)}", field="rail.theory", value=self.theory)
        if self.theory == "timoshenko":
            for name in ("shear_modulus_pa", "shear_coefficient"):
                value = getattr(self, name)
                if value is None or not value > 0:
                    raise InputError("a Timoshenko rail needs a value > 0", field=f"rail.{name}", value=value)
        if not self.loss_factor >= 0:
            raise InputError("must be >= 0", field="rail.rail_loss_factor", value=self.loss_factor)

    @property
    def bending_stiffness_n_m2(self) -> float:
        """EI, N m^2."""
        return self.youngs_modulus_pa * self.second_moment_m4

    @property
    def axial_stiffness_n(self) -> float:
        """EA, N."""
        return self.youngs_modulus_pa * self.area_m2

    @property
    def mass_per_length_kg_m(self) -> float:
        """rho A, kg/m."""
        return self.density_kg_m3 * self.area_m2

    @property
    def shear_stiffness_n(self) -> float:
        """kappa G A (N); infinite for an Euler-Bernoulli rail."""
        if self.theory != "timoshenko":
            return float("inf")
        return self.shear_coefficient * self.shear_modulus_pa * self.area_m2

    @property
    def rotary_inertia_kg_m(self) -> float:
        """rho I (kg m), the cross-section's rotary inertia per length; 0 when switched off."""
        return self.density_kg_m3 * self.second_moment_m4 if self.rotary_inertia else 0.0

    def pinned_pinned_frequency_hz(self, span_m: float) -> float:
        """First bending frequency of a simply supported span of this rail (Hz).

        Euler-Bernoulli: f = (pi/L)^2 sqrt(EI/(rho A)) / (2 pi).  Timoshenko: the
        flexural branch of the dispersion relation at k = pi / L
        (:func:`urva_exudyn.rail_theory.pinned_pinned_frequency_hz`).

        Parameters
        ----------
        span_m : float
            The span L (the sleeper spacing), m.

        Returns
        -------
        float
            The frequency, Hz.
        """
        if self.theory == "timoshenko":
            from .rail_theory import pinned_pinned_frequency_hz
            return pinned_pinned_frequency_hz(self, span_m)
        return (np.pi / span_m) ** 2 * np.sqrt(self.bending_stiffness_n_m2 / self.mass_per_length_kg_m) / (2 * np.pi)

    def describe(self) -> str:
        """One line: the theory and its parameters."""
        if self.theory != "timoshenko":
            text = "Euler-Bernoulli rail"
        else:
            text = (f"Timoshenko rail (G = {self.shear_modulus_pa:g} Pa, kappa = {self.shear_coefficient:g}, "
                    f"rotary inertia {'on' if self.rotary_inertia else 'off'})")
        return text + (f", loss factor {self.loss_factor:g}" if self.loss_factor else "")


@dataclass(frozen=True)
class Support:
    """One rail support: railpad, sleeper mass, ballast (eq. 2 values for Haeren).

    Attributes
    ----------
    position_m : float
        The sleeper's position along the track, m.
    k_pad_n_per_m, c_pad_n_s_per_m : float
        Railpad stiffness k_p (N/m) and viscous damping d_p (N s/m).
    k_ballast_n_per_m, c_ballast_n_s_per_m : float
        Ballast stiffness k_b (N/m) and viscous damping d_b (N s/m).
    sleeper_mass_kg : float
        The sleeper mass m under one rail (half a sleeper), kg.
    missing : bool
        No support here (a voided or removed sleeper).
    pad_loss_factor, ballast_loss_factor : float
        Hysteretic loss factors, k (1 + i eta), instead of the viscous dampers.
    ballast_gap_m : float
        A hanging sleeper: the gap between the sleeper at rest and the ballast, m
        (>= 0; 0: the ballast always touches).  The ballast spring-damper then
        acts only in compression, once the sleeper has moved down by the gap
        (a unilateral contact, nonlinear: the time-domain pass-by takes it; the
        linearised track and the receptance see the sleeper hanging, without ballast).

    Raises
    ------
    InputError
        A pad or ballast with both a viscous damping and a loss factor, or a
        negative or non-finite gap.
    """

    position_m: float
    k_pad_n_per_m: float
    c_pad_n_s_per_m: float
    k_ballast_n_per_m: float
    c_ballast_n_s_per_m: float
    sleeper_mass_kg: float
    missing: bool = False
    pad_loss_factor: float = 0.0
    ballast_loss_factor: float = 0.0
    ballast_gap_m: float = 0.0

    def __post_init__(self):
        if not (math.isfinite(self.ballast_gap_m) and self.ballast_gap_m >= 0):
            raise InputError("must be a finite number >= 0 (m)", field="supports.ballast_gap_m",
                             value=self.ballast_gap_m)
        for element, viscous, loss in (("pad", self.c_pad_n_s_per_m, self.pad_loss_factor),
                                       ("ballast", self.c_ballast_n_s_per_m, self.ballast_loss_factor)):
            if viscous and loss:
                raise InputError(f"a {element} has either viscous damping or a loss factor, not both "
                                 f"(c = {viscous:g} N s/m, eta = {loss:g})", field=f"supports.{element}")

    @property
    def hysteretic(self) -> bool:
        """True when pad or ballast damping is given as a loss factor."""
        return bool(self.pad_loss_factor or self.ballast_loss_factor)

    def series_stiffness_n_per_m(self) -> float:
        """Static stiffness of pad and ballast in series, N/m."""
        return 1.0 / (1.0 / self.k_pad_n_per_m + 1.0 / self.k_ballast_n_per_m)


@dataclass(frozen=True)
class Track:
    """A rail on discrete supports.  Positions are along the track (x, m), sorted.

    Attributes
    ----------
    rail : Rail
        The rail section.
    supports : tuple of Support
        One per sleeper, sorted by position.
    elements_per_bay : int
        Rail elements per sleeper bay.
    end_overhang_m : float
        Rail beyond the first and the last sleeper, m.
    sleeper_width_m, sleeper_length_m : float
        The sleeper's foundation on the ground (along and across the track), m.
    nominal_spacing_m : float
        The regular sleeper spacing, m.
    source : str
        The track file, for messages.
    default_support : Support, optional
        The ``[supports]`` values, for sleepers laid anew.
    """

    rail: Rail
    supports: tuple[Support, ...]
    elements_per_bay: int = 2
    end_overhang_m: float = 0.36
    sleeper_width_m: float = 0.24
    sleeper_length_m: float = 2.6
    nominal_spacing_m: float = 0.72
    source: str = "<built in>"
    default_support: Support | None = None   # the [supports] values, for sleepers laid anew

    @property
    def positions_m(self) -> np.ndarray:
        """Sleeper positions, m."""
        return np.array([s.position_m for s in self.supports])

    @property
    def present(self) -> tuple[Support, ...]:
        """The supports that exist (not marked missing)."""
        return tuple(s for s in self.supports if not s.missing)

    @property
    def has_loss_factors(self) -> bool:
        """True when the rail or any support is damped by a loss factor (hysteretic)."""
        return bool(self.rail.loss_factor) or any(s.hysteretic for s in self.present)

    def damping_description(self, loss_factor_frequency_hz: float | None = None) -> str:
        """How the track is damped, in words; with a frequency, how a time-domain model represents it.

        Parameters
        ----------
        loss_factor_frequency_hz : float, optional
            Where a time-domain model turns loss factors into viscous dampers
            c = eta k / (2 pi f), Hz.

        Returns
        -------
        str
            One sentence.
        """
        if not self.has_loss_factors:
            return "viscous dampers (c_pad, c_ballast)"
        template = self.default_support or self.present[0]
        parts = [f"{name} {value:g}" for name, value in (("rail", self.rail.loss_factor),
                                                          ("pad", template.pad_loss_factor),
                                                          ("ballast", template.ballast_loss_factor)) if value]
        text = "hysteretic loss factors (" + ", ".join(parts) + ")"
        if loss_factor_frequency_hz is not None:
            text += (f" replaced by equivalent viscous dampers c = eta k / (2 pi f) at f = "
                     f"{loss_factor_frequency_hz:g} Hz (simulation.loss_factor_frequency_hz); the damping is "
                     "right at that frequency, too low below it and too high above it")
        return text

    @property
    def rail_start_m(self) -> float:
        """Where the rail begins, m."""
        return self.supports[0].position_m - self.end_overhang_m

    @property
    def rail_end_m(self) -> float:
        """Where the rail ends, m."""
        return self.supports[-1].position_m + self.end_overhang_m

    def middle_support_index(self) -> int:
        """Index of the present support closest to the middle of the track."""
        middle = 0.5 * (self.supports[0].position_m + self.supports[-1].position_m)
        candidates = [i for i, s in enumerate(self.supports) if not s.missing]
        return min(candidates, key=lambda i: abs(self.supports[i].position_m - middle))

    def node_positions_m(self) -> np.ndarray:
        """x of every rail node (m): supports, ``elements_per_bay`` elements per bay, overhangs at the ends."""
        pieces = []
        edges = [self.rail_start_m, *self.positions_m, self.rail_end_m]
        for i, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
            is_overhang = i == 0 or i == len(edges) - 2
            if b - a <= 1e-12:
                continue
            n = max(1, int(np.ceil(self.elements_per_bay * (b - a) / self.nominal_spacing_m))) \
                if is_overhang else self.elements_per_bay
            pieces.append(np.linspace(a, b, n + 1)[:-1])
        pieces.append([edges[-1]])
        return np.concatenate(pieces)

    def scaled(self, **factors: float) -> "Track":
        """A copy with support properties multiplied by factors, e.g. ``scaled(k_pad_n_per_m=1.2)``.

        Parameters
        ----------
        **factors : float
            A factor (dimensionless) per support property of ``SUPPORT_FIELDS``;
            every sleeper and the default support are scaled.

        Returns
        -------
        Track
            The scaled copy.

        Raises
        ------
        InputError
            An unknown support property.
        """
        for name in factors:
            if name not in SUPPORT_FIELDS:
                raise InputError(f"unknown support property (allowed: {', '.join(SUPPORT_FIELDS)})",
                                 field=name)
        def scale(s: Support) -> Support:
            return dataclasses.replace(s, **{n: getattr(s, n) * f for n, f in factors.items()})
        default = None if self.default_support is None else scale(self.default_support)
        return dataclasses.replace(self, supports=tuple(scale(s) for s in self.supports), default_support=default)

    def with_sleeper_count(self, count: int) -> "Track":
        """A regular track of ``count`` sleepers with this track's default support (or its first).

        Parameters
        ----------
        count : int
            Number of sleepers, at x = 0, L, 2 L, ... (L the nominal spacing).

        Returns
        -------
        Track
            The new layout, the rest of this track unchanged.
        """
        template = self.default_support or self.supports[0]
        supports = tuple(dataclasses.replace(template, position_m=i * self.nominal_spacing_m, missing=False)
                         for i in range(count))
        return dataclasses.replace(self, supports=supports)


# ---------------------------------------------------------------------------
# Reading a track from TOML
# ---------------------------------------------------------------------------

def load_track(path: str | Path) -> Track:
    """Read a track TOML file (see ``models/haeren_track.toml``).

    Parameters
    ----------
    path : str or pathlib.Path
        The track file.

    Returns
    -------
    Track
        The track, SI units.

    Raises
    ------
    InputError
        A missing or unreadable file, or a missing, unknown or out-of-range
        key, naming the file, the key and its line.
    """
    table = Table.from_file(path)
    track = track_from_table(table)
    table.finish()
    return track


def track_from_table(table: Table) -> Track:
    """Build a :class:`Track` from a TOML table with ``[rail]``, ``[supports]``, ``[sleeper]``.

    ``[supports]`` gives the default properties, and either ``spacing_m`` and
    ``count`` (regular layout, sleepers at whole multiples of the spacing from
    x = 0) or ``positions_m`` (any layout).  ``[[supports.override]]`` entries
    change one sleeper, by ``index``: an absolute value (``k_ballast_n_per_m``),
    a factor (``k_ballast_scale = 0.1``), ``missing = true``, or a hanging
    sleeper's ``ballast_gap_m`` (the ballast touches once the sleeper has moved
    down by it).

    Parameters
    ----------
    table : Table
        The track's table (a track file's root, or a scenario's ``[track]``).

    Returns
    -------
    Track
        The track, SI units.

    Raises
    ------
    InputError
        A missing, unknown or out-of-range key, a bad layout or override, or
        every sleeper missing, naming the file, the key and its line.
    """
    rail = _rail_from_table(table.table("rail"))
    sup_t = table.table("supports", required=True)
    spacing = sup_t.positive("spacing_m", Track.nominal_spacing_m)
    defaults = {
        "k_pad_n_per_m": sup_t.positive("k_pad_n_per_m"),
        "k_ballast_n_per_m": sup_t.positive("k_ballast_n_per_m"),
        "sleeper_mass_kg": sup_t.positive("sleeper_mass_kg"),
    }
    for element in ("pad", "ballast"):
        defaults.update(_damping_from_table(sup_t, element))
    elements_per_bay = sup_t.integer("elements_per_bay", Track.elements_per_bay, minimum=1, maximum=64)
    if sup_t.has("positions_m"):
        if sup_t.has("count"):
            raise sup_t.error("count", "give either positions_m or count, not both")
        positions = np.array(sup_t.numbers("positions_m"))
        if len(positions) < 2:
            raise sup_t.error("positions_m", "needs at least 2 sleepers", list(positions))
        if np.any(np.diff(positions) <= 0):
            raise sup_t.error("positions_m", "must be strictly increasing", list(positions))
    else:
        count = sup_t.integer("count", 20, minimum=2, maximum=2000)
        positions = spacing * np.arange(count)
    overhang = sup_t.nonnegative("end_overhang_m", spacing / 2)

    supports = [Support(position_m=float(x), **defaults) for x in positions]
    for over in sup_t.tables("override"):
        supports = _apply_override(supports, over)
    sup_t.finish()

    sl_t = table.table("sleeper")
    width = sl_t.positive("width_m", Track.sleeper_width_m)
    length = sl_t.positive("length_m", Track.sleeper_length_m)
    sl_t.nonnegative("height_m", 0.14)  # documented in the file; not used by the 2D track model
    sl_t.finish()
    if all(s.missing for s in supports):
        raise sup_t.error("override", "every sleeper is marked missing; at least one must support the rail")
    return Track(rail=rail, supports=tuple(supports), elements_per_bay=elements_per_bay,
                 end_overhang_m=overhang, sleeper_width_m=width, sleeper_length_m=length,
                 nominal_spacing_m=spacing, source=table.source,
                 default_support=Support(position_m=0.0, **defaults))


def _rail_from_table(rail_t: Table) -> Rail:
    """The ``[rail]`` table: section, theory (with G and kappa for Timoshenko) and loss factor."""
    theory = rail_t.string("theory", "euler_bernoulli", choices=RAIL_THEORIES)
    shear = {}
    for key, maximum in (("shear_modulus_pa", None), ("shear_coefficient", 1.0)):
        given = rail_t.raw(key, None) is not None       # always asked for, so that --set knows the key
        if theory == "timoshenko":
            shear[key] = rail_t.number(key, minimum=0.0, maximum=maximum, exclusive_minimum=True)
        elif given:
            raise rail_t.error(key, 'only with theory = "timoshenko" (the Euler-Bernoulli rail has no shear '
                                    'deformation)', rail_t.raw(key))
    rotary = rail_t.boolean("rotary_inertia", True)
    if theory != "timoshenko" and rail_t.has("rotary_inertia"):
        raise rail_t.error("rotary_inertia", 'only with theory = "timoshenko"', rotary)
    rail = Rail(
        youngs_modulus_pa=rail_t.positive("youngs_modulus_pa", Rail.youngs_modulus_pa),
        second_moment_m4=rail_t.positive("second_moment_m4", Rail.second_moment_m4),
        area_m2=rail_t.positive("area_m2", Rail.area_m2),
        density_kg_m3=rail_t.positive("density_kg_m3", Rail.density_kg_m3),
        theory=theory, rotary_inertia=rotary,
        loss_factor=rail_t.nonnegative("rail_loss_factor", 0.0), **shear,
    )
    rail_t.finish()
    return rail


def _damping_from_table(sup_t: Table, element: str) -> dict:
    """The damping of the railpads or the ballast: a viscous ``c_<element>_n_s_per_m`` or a
    hysteretic ``<element>_loss_factor``, exactly one of the two."""
    viscous, loss = f"c_{element}_n_s_per_m", f"{element}_loss_factor"
    has_viscous, has_loss = sup_t.has(viscous), sup_t.has(loss)
    if has_viscous and has_loss:
        raise sup_t.error(loss, f"give either {viscous} (viscous) or {loss} (hysteretic), not both",
                          sup_t.raw(loss))
    if not has_viscous and not has_loss:
        sup_t.raw(loss, None)
        raise sup_t.error(viscous, f"is required (or, instead, {loss} for hysteretic damping)")
    return {viscous: sup_t.nonnegative(viscous, 0.0), loss: sup_t.nonnegative(loss, 0.0)}


def _apply_override(supports: list[Support], over: Table) -> list[Support]:
    index = over.integer("index", minimum=0)
    if index >= len(supports):
        raise over.error("index", f"no such sleeper: the track has sleepers 0 to {len(supports) - 1}", index)
    changes: dict = {}
    if over.boolean("missing", False):
        changes["missing"] = True
    if over.has("ballast_gap_m"):
        changes["ballast_gap_m"] = over.nonnegative("ballast_gap_m")
    for element in ("pad", "ballast"):
        viscous, loss = f"c_{element}_n_s_per_m", f"{element}_loss_factor"
        if over.has(viscous) and over.has(loss):
            raise over.error(loss, f"give either {viscous} or {loss}, not both", over.raw(loss))
        if over.has(viscous):        # this sleeper's element is viscous ...
            changes[loss] = 0.0
        if over.has(loss):           # ... or hysteretic
            changes[viscous] = 0.0
    for name in SUPPORT_FIELDS:
        allow_zero = name.startswith("c_") or name.endswith("_loss_factor")
        if over.has(name):
            changes[name] = over.nonnegative(name) if allow_zero else over.positive(name)
        scale_key = name.replace("_n_per_m", "").replace("_n_s_per_m", "").replace("_kg", "") + "_scale"
        if over.has(scale_key):
            factor = over.nonnegative(scale_key) if allow_zero else over.positive(scale_key)
            changes[name] = changes.get(name, getattr(supports[index], name)) * factor
    over.finish()
    supports = list(supports)
    supports[index] = dataclasses.replace(supports[index], **changes)
    return supports
