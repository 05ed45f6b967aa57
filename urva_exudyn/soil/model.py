"""The one door into the soil: a Green's-function protocol and the soil model object.

Every soil computation (``foundation``, ``propagate``, ``coupling``,
``surface_map``, the falling-weight check, the command line) takes a
:class:`GroundModel`: a Green's function (what the soil is) and the options of
the subdisk method (how a foundation on it is solved).  A bare
:class:`~urva_exudyn.soil.params.Soil` or
:class:`~urva_exudyn.soil.layered.LayeredSoil` is accepted wherever a model
is, and means :func:`ground_model` of it (the paper's law for a homogeneous
soil, the layered Green's function for a profile).

A Green's function (:class:`GreensFunction`) gives the surface compliance,
vertical displacement per unit vertical force (m/N) against distance and
frequency, and what the subdisk method needs besides.  Three
implementations: :class:`PaperGreen` (eq. 3-6, Table 1), :class:`LambGreen`
(the exact homogeneous halfspace, ``lamb.py``) and
:class:`~urva_exudyn.soil.layered_green.LayeredGreen` (layers over a
halfspace).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Protocol, runtime_checkable


from ..errors import InputError
from .greens import PAPER_CONSTANTS, GreensConstants, disk_compliance, disk_propagation
from .params import Soil

__all__ = ["DEFAULT_BLOCK_ELEMENTS", "SELF_TERMS", "GREENS", "GreensFunction", "PaperGreen", "LambGreen",
           "GroundModel", "ground_model", "as_ground_model", "mesh_speed_m_s"]

#: Bound on the number of complex values in one temporary block (frequency x source x receiver).
DEFAULT_BLOCK_ELEMENTS = 2**20

#: a subdisk's own compliance: the paper's eq. 3, or from its rectangle (``foundation.self_compliance``)
SELF_TERMS = ("paper", "cell")
#: the Green's functions by name (``ground_model``)
GREENS = ("paper", "exact", "layered")


@runtime_checkable
class GreensFunction(Protocol):
    """What the subdisk method needs from a soil.

    Attributes
    ----------
    name : str
        "paper", "exact" or "layered" (recorded in results).
    surface : Soil
        The material at the surface (static self-terms, ``self_term="cell"``).
    mesh_speed_m_s : float
        Wave speed of the shortest wavelength, lambda_min = c / f_max, for
        the mesh rule of eq. 11.
    slowest_speed_m_s : float
        Speed of the slowest arrival, for the padding of a record.
    """

    name: str

    @property
    def surface(self) -> Soil: ...

    @property
    def mesh_speed_m_s(self) -> float: ...

    @property
    def slowest_speed_m_s(self) -> float: ...

    def point(self, distance_m, frequency_hz, radius_m):
        """Vertical displacement per unit vertical force at a distance from a loaded subdisk.

        The off-diagonal terms m_ij of the influence matrix (eq. 7) and the
        transfer to receivers.

        Parameters
        ----------
        distance_m : array_like
            Distance r > 0 from the subdisk's centre, m.
        frequency_hz : array_like
            Frequency, Hz (>= 0); broadcast against ``distance_m``.
        radius_m : float or array_like
            Radius of the loaded subdisk, m (an implementation may ignore it).

        Returns
        -------
        numpy.ndarray
            Complex compliance w / P, m/N, of the broadcast shape.
        """

    def disk(self, frequency_hz, radius_m):
        """A subdisk's own compliance, the diagonal m_ii of the influence matrix (eq. 7).

        Parameters
        ----------
        frequency_hz : array_like
            Frequency, Hz (>= 0).
        radius_m : float or array_like
            Subdisk radius, m.

        Returns
        -------
        numpy.ndarray
            Complex compliance w0 / P, m/N.
        """

    def undamped(self) -> "GreensFunction":
        """The same soil without material damping."""

    def prepare(self, frequency_hz, distance_max_m: float) -> None:
        """Compute ahead, in one go, what these frequencies up to that distance will need.

        A no-op where nothing is worth it; the wavenumber integrals of a
        layered ground are batched here.

        Parameters
        ----------
        frequency_hz : array_like
            The frequencies that will be asked for, Hz.
        distance_max_m : float
            The largest distance that will be asked for, m.
        """


@dataclass(frozen=True)
class PaperGreen:
    """The paper's approximate Green's functions of a disk (eq. 3-6, Table 1, constant-Q damping).

    Attributes
    ----------
    soil : Soil
        The homogeneous halfspace (its measured Cr is the Rayleigh speed of Table 1).
    constants : GreensConstants
        beta, beta', gamma and delta_phi of eq. 5 (default the paper's values).
    damping : bool
        Apply the constant-Q material damping exp(-pi eta f r / Cr) (section 3.1).
    name : str
        "paper" (recorded in results).
    """

    soil: Soil
    constants: GreensConstants = PAPER_CONSTANTS
    damping: bool = True
    name: str = "paper"

    @property
    def surface(self) -> Soil:
        return self.soil

    @property
    def mesh_speed_m_s(self) -> float:
        return self.soil.c_rayleigh_m_s

    @property
    def slowest_speed_m_s(self) -> float:
        return self.constants.gamma * self.soil.c_rayleigh_m_s

    def point(self, distance_m, frequency_hz, radius_m):
        """w / P at a distance from a disk carrying force P: eq. 3 times eq. 4 (Table 1, eq. 5-6).

        Parameters
        ----------
        distance_m : array_like
            Distance r > 0 from the disk's centre, m.
        frequency_hz : array_like
            Frequency, Hz (>= 0); broadcast against ``distance_m``.
        radius_m : float or array_like
            Disk radius r0, m.

        Returns
        -------
        numpy.ndarray
            Complex compliance, m/N.
        """
        return disk_compliance(frequency_hz, radius_m, self.soil) * self.propagation(
            distance_m, frequency_hz, radius_m)

    def propagation(self, distance_m, frequency_hz, radius_m):
        """w / w0 of eq. 4 alone (Table 1, eq. 5-6, with the material damping); ``point`` is eq. 3 times it.

        Parameters
        ----------
        distance_m : array_like
            Distance r > 0 from the disk's centre, m.
        frequency_hz : array_like
            Frequency, Hz (>= 0); broadcast against ``distance_m``.
        radius_m : float or array_like
            Disk radius r0, m.

        Returns
        -------
        numpy.ndarray
            Complex, dimensionless ratio A exp(-i phi) exp(-alpha r).
        """
        return disk_propagation(distance_m, frequency_hz, radius_m, self.soil, self.constants,
                                damping=self.damping)

    def disk(self, frequency_hz, radius_m):
        """A subdisk's own compliance w0 / P = 1 / (K (1 + 0.74 i a0)) (eq. 3).

        Parameters
        ----------
        frequency_hz : array_like
            Frequency, Hz (>= 0).
        radius_m : float or array_like
            Subdisk radius r0, m.

        Returns
        -------
        numpy.ndarray
            Complex compliance, m/N.
        """
        return disk_compliance(frequency_hz, radius_m, self.soil)

    def undamped(self) -> "PaperGreen":
        """The same Green's function without material damping."""
        return replace(self, damping=False)

    def prepare(self, frequency_hz, distance_max_m: float) -> None:
        """Nothing to compute ahead (closed forms).

        Parameters
        ----------
        frequency_hz : array_like
            Ignored, Hz.
        distance_max_m : float
            Ignored, m.
        """
        return None


@dataclass(frozen=True)
class LambGreen:
    """The exact homogeneous halfspace (Lamb's problem, ``lamb.py``); self-term eq. 3.

    Attributes
    ----------
    soil : Soil
        The homogeneous halfspace (the exact solution's Rayleigh speed is the
        root of eq. 13 for its Cs/Cp, not its ``c_rayleigh_m_s``).
    damping : bool
        Use the loss factor (complex moduli G (1 + i eta)).
    name : str
        "exact" (recorded in results).
    """

    soil: Soil
    damping: bool = True
    name: str = "exact"

    @property
    def surface(self) -> Soil:
        return self.soil

    @property
    def mesh_speed_m_s(self) -> float:
        return self.soil.c_rayleigh_m_s

    @property
    def slowest_speed_m_s(self) -> float:
        return PAPER_CONSTANTS.gamma * self.soil.c_rayleigh_m_s

    def point(self, distance_m, frequency_hz, radius_m=None):
        """w / P of the exact point-load solution, the subdisk's force taken at its centre.

        Parameters
        ----------
        distance_m : array_like
            Distance r > 0 from the subdisk's centre, m.
        frequency_hz : array_like
            Frequency, Hz (>= 0); broadcast against ``distance_m``.
        radius_m : float, optional
            Subdisk radius, m; ignored (a point load).

        Returns
        -------
        numpy.ndarray
            Complex compliance, m/N (:func:`urva_exudyn.soil.lamb.lamb_green`).
        """
        from .lamb import lamb_green

        return lamb_green(distance_m, frequency_hz, self.soil, damping=self.damping)

    def disk(self, frequency_hz, radius_m):
        """A subdisk's own compliance, eq. 3 (the exact solution is singular at r = 0).

        Parameters
        ----------
        frequency_hz : array_like
            Frequency, Hz (>= 0).
        radius_m : float or array_like
            Subdisk radius r0, m.

        Returns
        -------
        numpy.ndarray
            Complex compliance, m/N.
        """
        return disk_compliance(frequency_hz, radius_m, self.soil)

    def undamped(self) -> "LambGreen":
        """The same Green's function without material damping."""
        return replace(self, damping=False)

    def prepare(self, frequency_hz, distance_max_m: float) -> None:
        """Nothing to compute ahead (the tables of g(s) are built and memoised on first use).

        Parameters
        ----------
        frequency_hz : array_like
            Ignored, Hz.
        distance_max_m : float
            Ignored, m.
        """
        return None


@dataclass(frozen=True)
class GroundModel:
    """The soil model: a Green's function and the options of the subdisk method.

    Parameters
    ----------
    green : GreensFunction
        What the soil is (``PaperGreen``, ``LambGreen``, ``LayeredGreen``).
    self_term : str
        A subdisk's own compliance: "paper" (eq. 3 for the disk of equal
        area) or "cell" (the mean static displacement of its uniformly loaded
        rectangle plus the Green's function's dynamic increment).
    richardson : bool
        Extrapolate every foundation to zero cell size from its mesh and the
        twice-finer one (``foundation.py``).
    coupling : bool
        Couple all sleepers through the soil (``coupling.py``); not with
        ``richardson``.
    block_elements : int
        Bound on the complex values of one temporary block.

    Raises
    ------
    InputError
        An unknown ``self_term``, a ``green`` that is not a Green's function,
        or ``coupling`` together with ``richardson``.
    """

    green: GreensFunction
    self_term: str = "paper"
    richardson: bool = False
    coupling: bool = False
    block_elements: int = field(default=DEFAULT_BLOCK_ELEMENTS, compare=False)

    def __post_init__(self):
        if self.self_term not in SELF_TERMS:
            raise InputError("must be \"paper\" (eq. 3 for the subdisk of equal area) or \"cell\" "
                             "(mean displacement of the uniformly loaded sub-rectangle)",
                             field="self_term", value=self.self_term)
        if not isinstance(self.green, GreensFunction):
            raise InputError("must be a Green's function (PaperGreen, LambGreen, LayeredGreen)",
                             field="green", value=type(self.green).__name__)
        if self.coupling and self.richardson:
            raise InputError("is not available with coupling=True (the coupled solve is already the "
                             "costliest; refine the mesh instead)", field="richardson",
                             value=self.richardson)

    @property
    def surface(self) -> Soil:
        return self.green.surface

    @property
    def mesh_speed_m_s(self) -> float:
        return self.green.mesh_speed_m_s

    @property
    def slowest_speed_m_s(self) -> float:
        return self.green.slowest_speed_m_s

    def undamped(self) -> "GroundModel":
        """The same model on the same soil without material damping."""
        return replace(self, green=self.green.undamped())

    def describe(self) -> dict:
        """The model in words (for ``summary.json``)."""
        return {"green": self.green.name, "self_term": self.self_term,
                "richardson": self.richardson, "coupling": self.coupling}


def ground_model(soil, green: str | None = None, **options) -> GroundModel:
    """The soil model of a soil, with a Green's function chosen by name.

    Parameters
    ----------
    soil : Soil or LayeredSoil
        A homogeneous halfspace or a layered profile.
    green : str, optional
        "paper" (eq. 3-6, Table 1; the default for a homogeneous soil),
        "exact" (Lamb's problem, ``lamb.py``) or "layered" (wavenumber
        integration, ``layered_green.py``; the default, and the only one, for
        a :class:`~urva_exudyn.soil.layered.LayeredSoil`; a homogeneous soil
        then becomes a profile without layers).
    **options
        ``self_term``, ``richardson``, ``coupling``, ``block_elements`` of
        :class:`GroundModel`.

    Returns
    -------
    GroundModel
        The model.

    Raises
    ------
    InputError
        An unknown ``green``, a ``green`` other than "layered" for a layered
        soil, "exact" or "layered" for a soil whose damping law is not constant Q,
        a ``soil`` of another type, an unknown ``self_term``, or
        ``coupling`` with ``richardson``.
    """
    from .layered import LayeredSoil, halfspace_profile
    from .layered_green import LayeredGreen

    if green is not None and green not in GREENS:
        raise InputError("must be \"paper\" (eq. 4, Table 1), \"exact\" (Lamb's problem) or "
                         "\"layered\"", field="green", value=green)
    if isinstance(soil, LayeredSoil):
        if green not in (None, "layered"):
            raise InputError("a layered soil has the layered Green's function only", field="green",
                             value=green)
        return GroundModel(LayeredGreen(soil), **options)
    if not isinstance(soil, Soil):
        raise InputError("must be a Soil, a LayeredSoil or a GroundModel", field="soil",
                         value=type(soil).__name__)
    if green in ("exact", "layered") and not soil.constant_q:
        raise InputError(f"the {green} Green's function takes constant-Q damping only; damping_law = "
                         f"\"{soil.damping_law}\" needs green = \"paper\"", field="green", value=green)
    if green == "exact":
        return GroundModel(LambGreen(soil), **options)
    if green == "layered":
        return GroundModel(LayeredGreen(halfspace_profile(soil)), **options)
    return GroundModel(PaperGreen(soil), **options)


def as_ground_model(soil) -> GroundModel:
    """What every soil computation calls on its ``soil`` argument: a :class:`GroundModel`.

    Parameters
    ----------
    soil : GroundModel, GreensFunction, Soil or LayeredSoil
        A model is returned as it is; a Green's function gets the default
        options; a soil or profile means ``ground_model(soil)``.

    Returns
    -------
    GroundModel
        The model.

    Raises
    ------
    InputError
        ``soil`` is none of these.
    """
    if isinstance(soil, GroundModel):
        return soil
    if isinstance(soil, GreensFunction) and not isinstance(soil, Soil):
        return GroundModel(soil)
    return ground_model(soil)


def mesh_speed_m_s(soil) -> float:
    """The wave speed c of the mesh rule's shortest wavelength lambda_min = c / f_max (eq. 11).

    Parameters
    ----------
    soil : GroundModel, GreensFunction, Soil or LayeredSoil
        The soil (as for :func:`as_ground_model`).

    Returns
    -------
    float
        m/s: Cr of a homogeneous soil, the slowest material's Rayleigh speed of a layered one.
    """
    return as_ground_model(soil).mesh_speed_m_s

