"""Hertzian wheel/rail contact at points that move along the rail (paper section 2.1).

For each contact wheel w at x_w(t) = x_w0 + v t the interpenetration is

    d_w = u_rail(x_w) + z_c,w(x_w) - y_w

with u_rail the rail's vertical deflection under the wheel (N(x)^T q_e, the
rail element's own interpolation: Hermite on the nodal y and y' of the ANCF
rail, quadratic Lagrange on the nodal y of the Timoshenko rail; see
:class:`urva_exudyn.track.RailInterpolation`), z_c the wheel-centre
path over the rail-head and wheel geometry (:mod:`urva_exudyn.wheel`:
the envelope of the wheel over a step, a joint, roughness, a flat) and y_w the
wheel's vertical displacement, all vertical up and zero in the unloaded
reference state.  The Hertz law gives

    F_w = C_H max(0, d_w)^1.5                                   (contact force, >= 0)

which pushes the wheel up and, through the same shape functions N(x), the
rail down.  Contact is lost when d_w < 0 and found again when it is positive.

Exudyn route: a Python ``PreNewtonResidualUserFunction`` computes the forces
before every residual evaluation and writes each wheel's into one
``ObjectGenericODE2`` per wheel (no mass, stiffness or damping; its
``forceVector`` spans the rail nodes the wheel passes over and the wheel's
node, :func:`add_contact_elements`): one ``SetObjectParameter`` call per wheel
and evaluation.  (One object per wheel and element costs about 0.4 us per
object and step in Exudyn's residual: a long track pays for it.)  A
``SystemJacobianUserFunction`` adds the contact stiffness
k = 1.5 C_H d^0.5 g g^T (g = dd/dq).  Element, shape functions and geometry
are computed once per time step (the first evaluation at a new time); per
evaluation the work is a few scalar operations and nothing is allocated.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from operator import mul

import numpy as np

from .errors import InputError

__all__ = ["LINEARISED_HERTZ_STIFFNESS_N_PER_M", "hertz_constant_from_linear_stiffness", "hertz_constant_from_radii",
           "hertz_force", "ContactElement", "add_contact_elements", "ContactWheel", "MovingContact"]

#: the paper's linearised Hertz stiffness at the static wheel load (appendix, k_Hz)
LINEARISED_HERTZ_STIFFNESS_N_PER_M = 1e9


def hertz_constant_from_linear_stiffness(static_load_n: float,
                                         linear_stiffness_n_per_m: float = LINEARISED_HERTZ_STIFFNESS_N_PER_M
                                         ) -> float:
    """C_H such that dF/dd = k_lin at F = static_load (the paper's k_Hz = 1e9 N/m).

    F = C d^1.5 and k = 1.5 C d^0.5 give d0 = 1.5 F0 / k and C = F0 / d0^1.5.

    Parameters
    ----------
    static_load_n : float
        Static wheel load, in N.
    linear_stiffness_n_per_m : float
        Linearised contact stiffness at that load, in N/m.

    Returns
    -------
    float
        C_H, in N/m^1.5.

    Raises
    ------
    InputError
        When a value is not > 0.
    """
    if static_load_n <= 0 or linear_stiffness_n_per_m <= 0:
        raise InputError("static load and linearised stiffness must be > 0", field="hertz",
                         value=(static_load_n, linear_stiffness_n_per_m))
    d0 = 1.5 * static_load_n / linear_stiffness_n_per_m
    return static_load_n / d0 ** 1.5


def hertz_constant_from_radii(wheel_radius_m: float, rail_crown_radius_m: float = 0.3,
                              youngs_modulus_pa: float = 210e9, poisson_ratio: float = 0.3) -> float:
    """C_H of Hertz theory for a wheel (rolling radius R_w) on a rail head of crown radius R_r.

    Steel on steel, E* = E / (2 (1 - nu^2)); the elliptical contact of two
    crossed cylinders is replaced by the sphere of the same Gaussian curvature,
    R_e = sqrt(R_w R_r), so F = (4/3) E* sqrt(R_e) d^1.5 (Johnson, Contact
    Mechanics, eq. 4.22 with the equivalent-radius approximation; exact for
    R_w = R_r, a few per cent off for the wheel/rail radius ratios of trams).

    Parameters
    ----------
    wheel_radius_m, rail_crown_radius_m : float
        Rolling radius and rail-head crown radius, in m.
    youngs_modulus_pa : float
        Young's modulus of steel, in Pa.
    poisson_ratio : float
        Poisson's ratio.

    Returns
    -------
    float
        C_H, in N/m^1.5.

    Raises
    ------
    InputError
        When a radius or the modulus is not > 0.
    """
    for name, value in (("wheel_radius_m", wheel_radius_m), ("rail_crown_radius_m", rail_crown_radius_m),
                        ("youngs_modulus_pa", youngs_modulus_pa)):
        if not value > 0:
            raise InputError("must be > 0", field=name, value=value)
    e_star = youngs_modulus_pa / (2 * (1 - poisson_ratio ** 2))
    return 4.0 / 3.0 * e_star * math.sqrt(math.sqrt(wheel_radius_m * rail_crown_radius_m))


def hertz_force(penetration_m, hertz_constant: float):
    """F = C_H max(0, d)^1.5, vectorised.

    Parameters
    ----------
    penetration_m : array_like
        Interpenetration d, in m (negative: out of contact).
    hertz_constant : float
        C_H, in N/m^1.5.

    Returns
    -------
    numpy.ndarray
        Contact force, in N (>= 0).
    """
    d = np.maximum(np.asarray(penetration_m, dtype=float), 0.0)
    return hertz_constant * d * np.sqrt(d)


@dataclass(frozen=True)
class ContactElement:
    """Where one wheel's force over one rail element goes in the wheel's Exudyn force object.

    The object is an ``ObjectGenericODE2`` without mass, stiffness or damping
    over the rail nodes of the wheel's travel and the wheel's node: its
    constant ``forceVector`` carries the contact force of the wheel on the
    element's rail coordinates (-F N) and on the wheel (+F), written in one
    call per residual evaluation.

    Attributes
    ----------
    object : int
        Exudyn object number.
    size : int
        Length of the force vector (the coordinates of its nodes).
    rail_positions : tuple of int
        Positions in the force vector of the rail coordinates, in the order of
        :meth:`urva_exudyn.track.RailInterpolation.entries`.
    wheel_position : int
        Position of the wheel's vertical coordinate in the force vector.
    """

    object: int
    size: int
    rail_positions: tuple[int, ...]
    wheel_position: int


def add_contact_elements(mbs, rail, wheel_node: int, wheel_vertical_coordinate: int, x_from_m: float,
                         x_to_m: float) -> dict[int, ContactElement]:
    """The force object of a wheel over the rail elements it meets between two x, and each element's place in it.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system (before ``Assemble``).
    rail : urva_exudyn.track.TrackModel
        The rail built into ``mbs``.
    wheel_node : int
        Exudyn node of the wheel.
    wheel_vertical_coordinate : int
        Node-local index of the wheel's vertical displacement.
    x_from_m, x_to_m : float
        The range of the wheel centre, in m.

    Returns
    -------
    dict of int to ContactElement
        Rail element index -> its positions in the wheel's force object (one object for all).
    """
    from exudyn.itemInterface import ObjectGenericODE2, VObjectGenericODE2

    interpolation = rail.interpolation
    wheel_size = len(mbs.GetNode(wheel_node)["referenceCoordinates"])
    first = interpolation.element_of(x_from_m)
    last = interpolation.element_of(x_to_m)
    nodes, offsets, size = [], {}, 0
    for element in range(first, last + 1):
        for node in rail.element_coordinates(element)[0]:
            if node not in offsets:
                offsets[node] = size
                nodes.append(node)
                size += len(mbs.GetNode(node)["referenceCoordinates"])
    obj = mbs.AddObject(ObjectGenericODE2(nodeNumbers=[*nodes, wheel_node], forceVector=[0.0] * (size + wheel_size),
                                          visualization=VObjectGenericODE2(show=False)))
    out = {}
    for element in range(first, last + 1):
        element_nodes, rail_positions = rail.element_coordinates(element)
        per_node = len(mbs.GetNode(element_nodes[0])["referenceCoordinates"])
        positions = tuple(offsets[element_nodes[p // per_node]] + p % per_node for p in rail_positions)
        out[element] = ContactElement(obj, size + wheel_size, positions, size + wheel_vertical_coordinate)
    return out


@dataclass
class ContactWheel:
    """One contact wheel as the user functions see it (plain Python numbers and lists).

    Attributes
    ----------
    name : str
        Name of the contact body.
    vertical_index : int
        Global ODE2 index of the wheel's vertical displacement.
    x_start_m : float
        Wheel-centre position at t = 0, in m.
    hertz_constant : float
        C_H, in N/m^1.5.
    centre_path : urva_exudyn.wheel.CentrePathTable
        z_c(x), in m, with a fast scalar ``value``.
    elements : dict of int to ContactElement
        Rail element -> the wheel's force object over it (:func:`add_contact_elements`).
    """

    name: str
    vertical_index: int
    x_start_m: float
    hertz_constant: float
    centre_path: object
    elements: dict


class MovingContact:
    """The Python side of the Hertz contact of several wheels on one rail (either rail theory).

    Built by :mod:`urva_exudyn.passby`; ``pre_newton`` and ``jacobian`` are
    registered with Exudyn (``SetPreNewtonResidualUserFunction`` and
    ``SetSystemJacobianUserFunction``).  Per time step (the first call at a new
    time) each wheel's element, shape weights and centre-path height are found
    and the force template of its element's object is filled; per residual
    evaluation the work is, per wheel, a dot product of four numbers, the Hertz
    law and one ``SetObjectParameter`` call that writes the whole force vector.

    Parameters
    ----------
    wheels : list of ContactWheel
        The contact wheels.
    speed_m_s : float
        Vehicle speed, in m/s.
    rail : urva_exudyn.track.TrackModel
        The rail, after ``read_indices``.
    system_size : int
        Number of ODE2 coordinates of the system.
    """

    def __init__(self, wheels: list[ContactWheel], speed_m_s: float, rail, system_size: int):
        self.wheels = wheels
        self.speed = float(speed_m_s)
        self.rail = rail
        self._interpolation = rail.interpolation
        element_x = self._interpolation.element_x_m
        self._rail_from, self._rail_to = element_x[0], element_x[-1]
        self._element_x = element_x
        self.size = int(system_size)
        n = len(wheels)
        # per-wheel state, refreshed once per time step
        self._t = None
        self._element = [-1] * n
        self._object = [None] * n          # ContactElement in use
        self._shape = [()] * n
        self._dofs = [()] * n
        self._z = [0.0] * n
        self._template = [np.zeros(0)] * n  # force vector per newton of contact force
        self._buffer = [np.zeros(0)] * n
        # last evaluated values (the converged ones once a step ends)
        self.force = [0.0] * n
        self.penetration = [0.0] * n
        self.rail_deflection = [0.0] * n
        self.calls = 0
        self.jacobian_calls = 0
        self.static = False   # True during the static solve: wheels held at their t = 0 positions

    # -- geometry, once per time step --------------------------------------
    def _update_positions(self, t: float, mbs) -> None:
        """Element, shape functions and geometry of every wheel at time t.

        When a wheel moves to another element, the force vector of the element
        it left is set to zero.
        """
        self._t = t
        element_x = self._element_x
        for k, wheel in enumerate(self.wheels):
            x = wheel.x_start_m + self.speed * t
            e = self._element[k]
            if e < 0 or not element_x[e] <= x <= element_x[e + 1]:
                e = self._enter_element(k, wheel, x, mbs)
            shape = self._interpolation.weights(e, x)
            self._shape[k] = shape
            self._z[k] = wheel.centre_path.value(x)
            template = self._template[k]
            for position, share in zip(self._object[k].rail_positions, shape):
                template[position] = -share

    def _enter_element(self, k: int, wheel: ContactWheel, x: float, mbs) -> int:
        """Move wheel k onto the element at x: its dofs, force object and buffers; zero the one it left."""
        if not self._rail_from <= x <= self._rail_to:
            raise InputError(f"wheel {wheel.name!r} left the rail (x = {x:.3f} m; rail "
                             f"{self._rail_from:.3f} to {self._rail_to:.3f} m): lengthen the track or "
                             "shorten the simulated time", field="simulation")
        e, self._dofs[k], _ = self.rail.vertical_interpolation(x)
        target = wheel.elements.get(e)
        if target is None:
            raise InputError(f"wheel {wheel.name!r} at x = {x:.3f} m is outside the rail stretch prepared "
                             "for contact forces", field="simulation")
        left = self._object[k]
        if left is not None:
            mbs.SetObjectParameter(left.object, "forceVector", np.zeros(left.size))
        self._element[k], self._object[k] = e, target
        self._template[k] = np.zeros(target.size)
        self._template[k][target.wheel_position] = 1.0
        self._buffer[k] = np.zeros(target.size)
        return e

    # -- Exudyn user functions ----------------------------------------------
    def pre_newton(self, mbs, t, newton_iteration, discontinuous_iteration) -> None:
        """Contact forces at the current coordinates, written into the wheels' force objects.

        Parameters
        ----------
        mbs : exudyn.MainSystem
            The system.
        t : float
            Time, in s (the end of the current step).
        newton_iteration, discontinuous_iteration : int
            Exudyn's counters (unused).
        """
        self.calls += 1
        if self.static:
            t = 0.0
        if t != self._t:
            self._update_positions(t, mbs)
        q = mbs.systemData.GetODE2Coordinates(copy=False)
        set_parameter = mbs.SetObjectParameter
        force_out, penetration_out, deflection_out = self.force, self.penetration, self.rail_deflection
        for k, wheel in enumerate(self.wheels):
            u = sum(map(mul, self._shape[k], map(q.__getitem__, self._dofs[k])))   # n0 q0 + n1 q1 + ...
            d = u + self._z[k] - q[wheel.vertical_index]
            force = wheel.hertz_constant * d * math.sqrt(d) if d > 0.0 else 0.0
            force_out[k], penetration_out[k], deflection_out[k] = force, d, u
            buffer = self._buffer[k]
            np.multiply(self._template[k], force, out=buffer)
            set_parameter(self._object[k].object, "forceVector", buffer)

    def jacobian(self, mbs, t, factor_ode2, factor_ode2_t, factor_ode1):
        """Contact stiffness, RHS convention: -factor * k g g^T, g = dd/dq = (N on the rail, -1 on the wheel).

        Parameters
        ----------
        mbs : exudyn.MainSystem
            The system.
        t : float
            Time, in s.
        factor_ode2, factor_ode2_t, factor_ode1 : float
            Exudyn's factors on the stiffness, damping and ODE1 parts.

        Returns
        -------
        exudyn.MatrixContainer
            The sparse contact stiffness (system size).
        """
        import exudyn as exu
        self.jacobian_calls += 1
        if self.static:
            t = 0.0
        if t != self._t:
            self._update_positions(t, mbs)
        triplets = []
        for k, wheel in enumerate(self.wheels):
            d = self.penetration[k]
            if d <= 0.0:
                continue
            stiffness = 1.5 * wheel.hertz_constant * math.sqrt(d)
            dofs = (*self._dofs[k], wheel.vertical_index)
            g = (*self._shape[k], -1.0)
            scale = -factor_ode2 * stiffness
            for r, gr in zip(dofs, g):
                for c, gc in zip(dofs, g):
                    triplets.append([r, c, scale * gr * gc])
        matrix = exu.MatrixContainer()
        if triplets:
            matrix.SetWithSparseMatrix(np.array(triplets), self.size, self.size, useDenseMatrix=False)
        else:
            matrix.Initialize(self.size, self.size, False)
        return matrix
