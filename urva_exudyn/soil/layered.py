"""Horizontally layered ground: N viscoelastic layers over a halfspace, and its surface stiffness.

Beyond the paper (which takes a homogeneous halfspace).  A profile is a
:class:`LayeredSoil`: layers from the surface down (:class:`Layer`: thickness,
density, shear and compression speeds, constant-Q loss factor), then the
halfspace.  Soil files hold it as TOML::

    [[layer]]                       # from the surface down
    thickness_m = 1.5
    density_kg_m3 = 1800.0
    c_s_m_s = 100.0
    c_p_m_s = 200.0                 # or poisson_ratio = 0.33
    quality_factor = 20.0           # Q = 1/eta; or loss_factor; neither: undamped

    [halfspace]                     # the same keys, no thickness
    density_kg_m3 = 2000.0
    c_s_m_s = 169.0
    c_p_m_s = 305.0
    quality_factor = 12.5

Its surface stiffness in the wavenumber domain (the direct stiffness method)
is :mod:`urva_exudyn.soil.layered_stiffness`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..tomlio import Table
from .params import MAX_SPEED_RATIO, Soil, rayleigh_ratio, soil_from_speeds

__all__ = ["Layer", "LayeredSoil", "halfspace_profile", "one_layer_profile", "is_layered_table",
           "layered_soil_from_table", "load_layered_soil"]


@dataclass(frozen=True)
class Layer:
    """One horizontal layer (or, with ``thickness_m = inf``, the halfspace), SI units.

    Attributes
    ----------
    thickness_m : float
        Thickness, m (> 0; inf for the halfspace).
    density_kg_m3 : float
        Density rho, kg/m^3.
    c_s_m_s, c_p_m_s : float
        Shear and compression wave speeds, m/s (Cs < Cp / sqrt 2: Poisson ratio >= 0).
    loss_factor : float
        Constant-Q loss factor eta = 1/Q in [0, 1), dimensionless.

    Raises
    ------
    InputError
        A value that is not finite and positive, Cs >= Cp / sqrt 2, or a loss
        factor outside [0, 1).
    """

    thickness_m: float
    density_kg_m3: float
    c_s_m_s: float
    c_p_m_s: float
    loss_factor: float = 0.0

    def __post_init__(self):
        for name in ("density_kg_m3", "c_s_m_s", "c_p_m_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError("must be a finite number > 0", field=name, value=value)
        if not (isinstance(self.thickness_m, (int, float)) and self.thickness_m > 0):
            raise InputError("must be a length > 0 (inf for the halfspace)", field="thickness_m",
                             value=self.thickness_m)
        if not self.c_s_m_s < self.c_p_m_s * MAX_SPEED_RATIO:
            raise InputError(f"must be below c_p_m_s/sqrt(2) = {self.c_p_m_s * MAX_SPEED_RATIO:.6g} "
                             "(Poisson ratio >= 0)", field="c_s_m_s", value=self.c_s_m_s)
        if not (isinstance(self.loss_factor, (int, float)) and 0 <= self.loss_factor < 1):
            raise InputError("must be a finite number in [0, 1)", field="loss_factor",
                             value=self.loss_factor)

    @property
    def shear_modulus_pa(self) -> float:
        """G = rho Cs^2 (eq. 14)."""
        return self.density_kg_m3 * self.c_s_m_s**2

    @property
    def c_rayleigh_m_s(self) -> float:
        """Rayleigh speed of this material as a halfspace (root of eq. 13)."""
        return self.c_s_m_s * rayleigh_ratio(self.c_s_m_s / self.c_p_m_s)

    @property
    def quality_factor(self) -> float:
        """Q = 1/eta (inf for an undamped material)."""
        return math.inf if self.loss_factor == 0 else 1.0 / self.loss_factor

    def material(self) -> Soil:
        """This material as a homogeneous halfspace (Cr from eq. 13)."""
        return soil_from_speeds(self.density_kg_m3, self.c_p_m_s, self.c_s_m_s,
                                loss_factor=self.loss_factor)


@dataclass(frozen=True)
class LayeredSoil:
    """Layers (surface first) over a halfspace.

    Attributes
    ----------
    layers : tuple of Layer
        From the surface down, each of finite thickness (may be empty).
    halfspace : Layer
        The material under them (``thickness_m`` inf).
    source : str
        Where it comes from (a file name), for messages.

    Raises
    ------
    InputError
        A halfspace with a finite thickness, or a layer with an infinite one.
    """

    layers: tuple[Layer, ...]
    halfspace: Layer
    source: str = ""

    def __post_init__(self):
        if not math.isinf(self.halfspace.thickness_m):
            raise InputError("the halfspace has no thickness", field="halfspace.thickness_m",
                             value=self.halfspace.thickness_m, source=self.source or None)
        for i, layer in enumerate(self.layers):
            if not math.isfinite(layer.thickness_m):
                raise InputError("must be a finite length > 0", field=f"layer[{i}].thickness_m",
                                 value=layer.thickness_m, source=self.source or None)

    @property
    def media(self) -> tuple[Layer, ...]:
        """Layers, then the halfspace."""
        return (*self.layers, self.halfspace)

    @property
    def surface(self) -> Soil:
        """The material at the surface, as a homogeneous halfspace."""
        return self.media[0].material()

    @property
    def depths_m(self) -> np.ndarray:
        """Depths of the layer interfaces (the last one is the top of the halfspace)."""
        return np.cumsum([layer.thickness_m for layer in self.layers])

    @property
    def min_c_s_m_s(self) -> float:
        """The slowest shear speed of any material, m/s."""
        return min(m.c_s_m_s for m in self.media)

    @property
    def min_c_rayleigh_m_s(self) -> float:
        """The slowest Rayleigh speed of any of the materials taken as a halfspace."""
        return min(m.c_rayleigh_m_s for m in self.media)

    @property
    def min_loss_factor(self) -> float:
        """The smallest loss factor of any material."""
        return min(m.loss_factor for m in self.media)

    def undamped(self) -> "LayeredSoil":
        """The same profile without material damping (every loss factor 0)."""
        return self.with_loss_factor(0.0)

    def with_loss_factor(self, loss_factor: float) -> "LayeredSoil":
        """Every layer and the halfspace with the same loss factor eta = 1/Q.

        Parameters
        ----------
        loss_factor : float
            eta in [0, 1), dimensionless.

        Returns
        -------
        LayeredSoil
            The profile with that loss factor everywhere.
        """
        return replace(self, layers=tuple(replace(m, loss_factor=loss_factor) for m in self.layers),
                       halfspace=replace(self.halfspace, loss_factor=loss_factor))

    def with_top_layer(self, layer: Layer) -> "LayeredSoil":
        """The profile with one more layer on top.

        Parameters
        ----------
        layer : Layer
            The new surface layer (finite thickness).

        Returns
        -------
        LayeredSoil
            ``layer``, then this profile's layers, over its halfspace.
        """
        return replace(self, layers=(layer, *self.layers))

    def key(self) -> tuple:
        """Hashable description (for caches)."""
        return tuple((m.thickness_m, m.density_kg_m3, m.c_s_m_s, m.c_p_m_s, m.loss_factor)
                     for m in self.media)

    def describe(self) -> dict:
        """The profile as plain data (for JSON)."""
        def one(m):
            return {"density_kg_m3": m.density_kg_m3, "c_s_m_s": m.c_s_m_s, "c_p_m_s": m.c_p_m_s,
                    "quality_factor": m.quality_factor}
        return {"layers": [{"thickness_m": m.thickness_m, **one(m)} for m in self.layers],
                "halfspace": one(self.halfspace)}


def halfspace_profile(soil: Soil) -> LayeredSoil:
    """A homogeneous soil as a profile with no layer (its Cr is then that of eq. 13).

    Parameters
    ----------
    soil : Soil
        The homogeneous halfspace (its ``c_rayleigh_m_s`` is dropped).

    Returns
    -------
    LayeredSoil
        No layers, the soil's material as the halfspace.
    """
    return LayeredSoil((), Layer(math.inf, soil.density_kg_m3, soil.c_s_m_s, soil.c_p_m_s,
                                 soil.loss_factor), soil.source)


def one_layer_profile(base: Soil | LayeredSoil, thickness_m: float, c_s_m_s: float,
                      quality_factor: float | None = None) -> LayeredSoil:
    """A layer on top of ``base`` with the surface material's density and Poisson ratio.

    The layer's Cp keeps the surface material's Cp/Cs; ``quality_factor``
    None keeps its loss factor.  Used by the diagnosis's ``soil_layer`` effect.

    Parameters
    ----------
    base : Soil or LayeredSoil
        What the layer lies on (a homogeneous soil as :func:`halfspace_profile`).
    thickness_m : float
        Layer thickness, m.
    c_s_m_s : float
        Layer shear speed, m/s.
    quality_factor : float, optional
        Layer Q = 1/eta (dimensionless); None: the surface material's.

    Returns
    -------
    LayeredSoil
        ``base`` with the new layer on top.
    """
    profile = base if isinstance(base, LayeredSoil) else halfspace_profile(base)
    top = profile.media[0]
    eta = top.loss_factor if quality_factor is None else 1.0 / quality_factor
    return profile.with_top_layer(Layer(float(thickness_m), top.density_kg_m3, float(c_s_m_s),
                                        float(c_s_m_s) * top.c_p_m_s / top.c_s_m_s, eta))


# -- TOML ---------------------------------------------------------------------------------------

def is_layered_table(table: Table | dict) -> bool:
    """Whether a soil table is a layered profile (``[[layer]]`` or ``[halfspace]`` tables).

    Parameters
    ----------
    table : Table or dict
        A soil's table, or its data.

    Returns
    -------
    bool
        True for a layered profile.
    """
    data = table.data if isinstance(table, Table) else table
    return "layer" in data or "halfspace" in data


def _layer_from_table(table: Table, *, halfspace: bool) -> Layer:
    thickness = math.inf if halfspace else table.positive("thickness_m")
    rho = table.positive("density_kg_m3")
    c_s = table.positive("c_s_m_s")
    if table.has("c_p_m_s") == table.has("poisson_ratio"):
        raise table.error("c_p_m_s", "give c_p_m_s or poisson_ratio (one of them)")
    if table.has("c_p_m_s"):
        c_p = table.positive("c_p_m_s")
        if not c_s < c_p * MAX_SPEED_RATIO:
            raise table.error("c_s_m_s", f"must be below c_p_m_s/sqrt(2) = {c_p * MAX_SPEED_RATIO:.6g} "
                              "(Poisson ratio >= 0)", c_s)
    else:
        nu = table.number("poisson_ratio", minimum=0.0, maximum=0.499)
        c_p = c_s * math.sqrt(2.0 * (1.0 - nu) / (1.0 - 2.0 * nu))
    if table.has("quality_factor") and table.has("loss_factor"):
        raise table.error("loss_factor", "give quality_factor or loss_factor, not both",
                          table.data["loss_factor"])
    q = table.number("quality_factor", None, minimum=1.0, exclusive_minimum=True)
    eta = 1.0 / q if q is not None else table.number("loss_factor", 0.0, minimum=0.0, maximum=0.999)
    table.finish()
    return Layer(thickness, rho, c_s, c_p, eta)


def layered_soil_from_table(table: Table) -> LayeredSoil:
    """A profile from a soil table with ``[[layer]]`` entries and a ``[halfspace]`` (module docstring).

    Calls ``table.finish()`` (unknown keys are errors).  Each material takes
    ``density_kg_m3``, ``c_s_m_s``, one of ``c_p_m_s`` or ``poisson_ratio``,
    and at most one of ``quality_factor`` or ``loss_factor``; a layer also
    ``thickness_m``.

    Parameters
    ----------
    table : Table
        The soil's table.

    Returns
    -------
    LayeredSoil
        The profile, SI units.

    Raises
    ------
    InputError
        No ``[halfspace]``, or a missing, unknown or out-of-range key, naming
        the file, the key and its line.
    """
    layers = tuple(_layer_from_table(t, halfspace=False) for t in table.tables("layer"))
    if not table.has("halfspace"):
        raise table.error("halfspace", "a layered soil needs a [halfspace] table under its layers")
    base = _layer_from_table(table.table("halfspace"), halfspace=True)
    table.finish()
    return LayeredSoil(layers, base, table.source)


def load_layered_soil(path: str | Path) -> LayeredSoil:
    """Read a layered soil file (``[[layer]]`` entries over a ``[halfspace]``).

    Parameters
    ----------
    path : str or pathlib.Path
        The soil TOML file (e.g. ``models/soft_layer_soil.toml``).

    Returns
    -------
    LayeredSoil
        The profile, SI units.

    Raises
    ------
    InputError
        A missing or unreadable file, or a bad key (as :func:`layered_soil_from_table`).
    """
    return layered_soil_from_table(Table.from_file(path))
