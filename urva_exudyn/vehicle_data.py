"""Vehicles as data: bodies, suspensions and the resilient tyre.

The vehicle of the paper (section 2.1, Figure 1, values in the appendix) is a
car (m_c) on a secondary suspension (k_2, d_2) to a bogie (m_b, I_b) that
carries a motor wheel (m_m) at L_m by a primary suspension (k_m, d_m) and a
driving wheel (m_d) at L_d by (k_d, d_d); the motor wheel wears a steel tyre
(m_t) on a resilient layer (k_t, d_t).  Here any vehicle of that kind is data
(:class:`Vehicle`: :class:`Body`, :class:`Connector`, :class:`Tyre`).

Conventions (shared with the track): Exudyn 2D in the x-y plane, y vertical
up, gravity -y.  The bodies do not move in x (the travel x0 + v t is kinematic
and belongs to the contact); a mass point has one coordinate, its vertical
displacement; a rigid body has x (held by a constraint), y and the pitch
angle (counter-clockwise, so a point at +dx rises by phi dx).  Springs are at
rest in the reference configuration (all bodies at y = 0): nothing is
pre-stressed, the static equilibrium is solved on the assembled system.

A vehicle file (TOML) is read by :mod:`urva_exudyn.vehicle_file`; the vehicle under a
run's conditions and its own linear model are in :mod:`urva_exudyn.vehicle`, its
Exudyn build in :mod:`urva_exudyn.vehicle_build`.
"""
from __future__ import annotations

from dataclasses import dataclass

from .track_data import GRAVITY_M_S2

__all__ = ["Body", "Connector", "Tyre", "Vehicle"]


# ---------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Body:
    """One body of the vehicle (paper section 2.1, Figure 1: car, bogie, wheels, tyre).

    Attributes
    ----------
    name : str
        Unique within the vehicle.
    kind : str
        ``"mass"`` (a mass point, vertical motion only) or ``"rigid"``
        (vertical motion and pitch).
    mass_kg : float
        Mass (kg), > 0.
    x_m : float
        Longitudinal position of the centre of mass relative to the vehicle
        reference point (m), positive forward (+x).
    inertia_kg_m2 : float or None
        Pitch moment of inertia about the centre of mass (kg m^2); rigid
        bodies only.
    contact : bool
        True for a body that touches the rail (a wheel or a steel tyre).
    wheel_radius_m : float or None
        Wheel radius (m) of a contact body; None when not given.
    """

    name: str
    kind: str                      # "mass" (vertical only) | "rigid" (vertical + pitch)
    mass_kg: float
    x_m: float                     # centre of mass, relative to the vehicle reference, + forward
    inertia_kg_m2: float | None = None   # pitch inertia about the centre of mass (rigid only)
    contact: bool = False          # touches the rail (wheel or steel tyre)
    wheel_radius_m: float | None = None  # contact bodies only; None = not given

    @property
    def is_rigid(self) -> bool:
        """True for a ``"rigid"`` body (vertical motion and pitch), False for a mass point."""
        return self.kind == "rigid"


@dataclass(frozen=True)
class Connector:
    """A linear vertical spring-damper between two bodies, at rest in the reference configuration.

    Attributes
    ----------
    name : str
        Unique within the vehicle.
    upper, lower : str
        Names of the body above and of the body below.
    stiffness_n_per_m : float
        Stiffness k (N/m), > 0.
    damping_n_s_per_m : float
        Viscous damping d (N s/m), >= 0.
    x_m : float
        Longitudinal attachment position relative to the vehicle reference
        (m), positive forward; on a rigid body the lever arm is
        ``x_m - body.x_m``.
    """

    name: str
    upper: str
    lower: str
    stiffness_n_per_m: float
    damping_n_s_per_m: float
    x_m: float                     # attachment position relative to the vehicle reference

    @property
    def bodies(self) -> tuple[str, str]:
        """(upper, lower) body names."""
        return (self.upper, self.lower)


@dataclass(frozen=True)
class Tyre:
    """The resilient-tyre connectors and the two tyre stiffnesses of the paper (145 and 13 MN/m).

    Attributes
    ----------
    connectors : tuple of str
        Names of the connectors between a wheel and its steel tyre (the paper's
        k_t, d_t).
    nominal_stiffness_n_per_m : float
        k_t of the nominal wheel (N/m); the appendix gives 145e6.
    resilient_stiffness_n_per_m : float
        k_t of the resilient wheel (N/m); section 4 gives 13e6.
    """

    connectors: tuple[str, ...]
    nominal_stiffness_n_per_m: float     # k_t of the nominal wheel, appendix: 145e6
    resilient_stiffness_n_per_m: float   # k_t of the resilient wheel, section 4: 13e6


@dataclass(frozen=True)
class Vehicle:
    """A vehicle: bodies, connectors and (optionally) which connectors are resilient tyres.

    Made by :func:`load_vehicle` or :func:`vehicle_from_table`, which check it;
    :func:`with_conditions` gives a copy under a run's conditions.

    Attributes
    ----------
    name : str
        The vehicle's name (default the file's stem).
    bodies : tuple of Body
        Its bodies, in file order.
    connectors : tuple of Connector
        Its spring-dampers, in file order.
    tyre : Tyre or None
        Which connectors are the resilient tyres, and their two stiffnesses.
    source : str
        The file it was read from (for error messages).
    """

    name: str
    bodies: tuple[Body, ...]
    connectors: tuple[Connector, ...]
    tyre: Tyre | None = None
    source: str = "<vehicle>"

    def body(self, name: str) -> Body:
        """The body called ``name``.

        Parameters
        ----------
        name : str
            A body name.

        Returns
        -------
        Body
            That body.

        Raises
        ------
        KeyError
            When the vehicle has no body of that name.
        """
        for body in self.bodies:
            if body.name == name:
                return body
        raise KeyError(name)

    def connector(self, name: str) -> Connector:
        """The connector called ``name``.

        Parameters
        ----------
        name : str
            A connector name.

        Returns
        -------
        Connector
            That connector.

        Raises
        ------
        KeyError
            When the vehicle has no connector of that name.
        """
        for connector in self.connectors:
            if connector.name == name:
                return connector
        raise KeyError(name)

    @property
    def contact_bodies(self) -> tuple[Body, ...]:
        """The bodies that touch the rail (``contact = true``), in file order."""
        return tuple(b for b in self.bodies if b.contact)

    @property
    def leading_contact(self) -> Body:
        """The contact body farthest forward (+x): the first to meet the step."""
        return max(self.contact_bodies, key=lambda b: b.x_m)

    @property
    def motor_body(self) -> Body:
        """The body whose vertical acceleration is the paper's "motor acceleration" (Figure 11).

        The motor is fixed on the leading contact wheel: that wheel's body, or,
        when the leading contact body is a resilient tyre (the lower body of a
        ``[tyre]`` connector), the wheel the tyre is mounted on (the
        connector's upper body).  For the T2000 bogie: ``motor_wheel``.
        """
        lead = self.leading_contact
        if self.tyre is not None:
            for name in self.tyre.connectors:
                connector = self.connector(name)
                if connector.lower == lead.name:
                    return self.body(connector.upper)
        return lead

    @property
    def mass_kg(self) -> float:
        """Total mass of the bodies (kg)."""
        return float(sum(b.mass_kg for b in self.bodies))

    def weight_n(self, g: float = GRAVITY_M_S2) -> float:
        """Total weight of the vehicle, mass x g.

        Parameters
        ----------
        g : float
            Gravitational acceleration (m/s^2).

        Returns
        -------
        float
            The weight (N).
        """
        return self.mass_kg * g
