"""The vehicle under a run's conditions, and its own linear model (independent of Exudyn).

The vehicle itself is data (:mod:`urva_exudyn.vehicle_data`: bodies,
connectors, the resilient tyre; read from TOML by :mod:`urva_exudyn.vehicle_file`);
:func:`with_conditions` applies a scenario's or measurement's ``[conditions]`` to it.

The rigid-rail static loads and the vehicle's own M, K, D matrices are built
here independently of Exudyn (:func:`vehicle_matrices`), so that the Exudyn
build (:mod:`urva_exudyn.vehicle_build`) can be checked against them and the
frequency-domain check of the coupled model has a vehicle receptance
(:func:`contact_receptance`).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .track_data import GRAVITY_M_S2
from .vehicle_data import Vehicle

__all__ = ["with_conditions", "VehicleMatrices", "vehicle_matrices", "StaticSolution", "static_solution",
           "static_contact_loads", "contact_receptance", "dof_receptance"]


# ---------------------------------------------------------------------------
# Conditions of a run
# ---------------------------------------------------------------------------
def with_conditions(vehicle: Vehicle, *, tyre_stiffness_n_per_m: float | None = None,
                    wheel_radius_m: float | None = None) -> Vehicle:
    """The vehicle under a scenario's or measurement's ``[conditions]``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle as read from its file (left unchanged).
    tyre_stiffness_n_per_m : float, optional
        Replaces the stiffness k_t (N/m) of every resilient-tyre connector
        named in ``[tyre]`` (e.g. 13e6 for the resilient wheel of section 4);
        None keeps the vehicle's value.
    wheel_radius_m : float, optional
        Sets the radius (m) of every contact body (not given in the paper);
        None keeps the vehicle's value.

    Returns
    -------
    Vehicle
        A copy with those values.

    Raises
    ------
    InputError
        When a value is not a finite number > 0, or a tyre stiffness is given
        for a vehicle without a ``[tyre]`` table.
    """
    if tyre_stiffness_n_per_m is not None:
        _check_condition("tyre_stiffness_n_per_m", tyre_stiffness_n_per_m, vehicle)
        if vehicle.tyre is None:
            raise InputError("the vehicle has no [tyre] table naming its resilient-tyre connectors",
                             source=vehicle.source, field="conditions.tyre_stiffness_n_per_m",
                             value=tyre_stiffness_n_per_m)
        tyres = set(vehicle.tyre.connectors)
        vehicle = dataclasses.replace(vehicle, connectors=tuple(
            dataclasses.replace(c, stiffness_n_per_m=float(tyre_stiffness_n_per_m)) if c.name in tyres else c
            for c in vehicle.connectors))
    if wheel_radius_m is not None:
        _check_condition("wheel_radius_m", wheel_radius_m, vehicle)
        vehicle = dataclasses.replace(vehicle, bodies=tuple(
            dataclasses.replace(b, wheel_radius_m=float(wheel_radius_m)) if b.contact else b
            for b in vehicle.bodies))
    return vehicle


def _check_condition(key: str, value, vehicle: Vehicle) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value) and value > 0
    if not ok:
        raise InputError("must be a finite number > 0", source=vehicle.source, field=f"conditions.{key}",
                         value=value)


# ---------------------------------------------------------------------------
# The vehicle's own linear model (independent of Exudyn)
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class VehicleMatrices:
    """Linear vertical model of the vehicle: M q'' + D q' + K q = f_gravity.

    ``dofs[i]`` is ``(body, "vertical")`` or ``(body, "pitch")``; q are the
    displacements from the (unstressed) reference configuration (m for a
    vertical coordinate, rad for a pitch).

    Attributes
    ----------
    dofs : tuple of (str, str)
        The coordinates, in body order, a rigid body's pitch after its vertical.
    M : numpy.ndarray
        Mass matrix, (n_dofs, n_dofs), diagonal: kg, or kg m^2 for a pitch.
    K : numpy.ndarray
        Stiffness matrix, (n_dofs, n_dofs): N/m, N/rad, N m/rad.
    D : numpy.ndarray
        Damping matrix, (n_dofs, n_dofs): N s/m and the like.
    gravity_force_n : numpy.ndarray
        Gravity load -m g at every vertical coordinate (N), 0 at a pitch.
    contact_mask : numpy.ndarray of bool
        True at the vertical coordinate of each contact body.
    """

    dofs: tuple[tuple[str, str], ...]
    M: np.ndarray
    K: np.ndarray
    D: np.ndarray
    gravity_force_n: np.ndarray
    contact_mask: np.ndarray       # True at the vertical dof of each contact body

    def index(self, body: str, dof: str = "vertical") -> int:
        """Position of a coordinate in :attr:`dofs`.

        Parameters
        ----------
        body : str
            A body name.
        dof : str
            ``"vertical"`` or ``"pitch"`` (rigid bodies only).

        Returns
        -------
        int
            The row/column of that coordinate in M, K, D.

        Raises
        ------
        ValueError
            When the vehicle has no such coordinate.
        """
        return self.dofs.index((body, dof))


def vehicle_matrices(vehicle: Vehicle, g: float = GRAVITY_M_S2) -> VehicleMatrices:
    """Assemble M, K, D of the free vehicle from its bodies and connectors.

    A connector at x_c between bodies u (upper) and l (lower) stretches by
    e = (y_u + phi_u (x_c - x_u)) - (y_l + phi_l (x_c - x_l)) (pitch terms
    for rigid bodies only, small angles, as in the paper's model), so it adds
    k b b^T to K and d b b^T to D with b = de/dq.  These are the matrices of
    eq. (1)'s form for the vehicle, built without Exudyn.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    g : float
        Gravitational acceleration (m/s^2) of the gravity load.

    Returns
    -------
    VehicleMatrices
        M, K, D, the gravity load and the contact coordinates.
    """
    dofs: list[tuple[str, str]] = []
    masses: list[float] = []
    for body in vehicle.bodies:
        dofs.append((body.name, "vertical"))
        masses.append(body.mass_kg)
        if body.is_rigid:
            dofs.append((body.name, "pitch"))
            masses.append(body.inertia_kg_m2)
    n = len(dofs)
    where = {d: i for i, d in enumerate(dofs)}
    B = np.zeros((len(vehicle.connectors), n))
    for row, c in enumerate(vehicle.connectors):
        for body_name, sign in ((c.upper, 1.0), (c.lower, -1.0)):
            body = vehicle.body(body_name)
            B[row, where[(body_name, "vertical")]] += sign
            if body.is_rigid:
                B[row, where[(body_name, "pitch")]] += sign * (c.x_m - body.x_m)
    k = np.array([c.stiffness_n_per_m for c in vehicle.connectors])
    d = np.array([c.damping_n_s_per_m for c in vehicle.connectors])
    gravity = np.array([-vehicle.body(b).mass_kg * g if dof == "vertical" else 0.0 for b, dof in dofs])
    contact = np.array([dof == "vertical" and vehicle.body(b).contact for b, dof in dofs], dtype=bool)
    return VehicleMatrices(dofs=tuple(dofs), M=np.diag(masses), K=B.T @ (k[:, None] * B),
                           D=B.T @ (d[:, None] * B), gravity_force_n=gravity, contact_mask=contact)


@dataclass(frozen=True)
class StaticSolution:
    """Static equilibrium of the vehicle on its support (linear, small displacements).

    On a rigid rail the contact bodies have zero displacement; on a support of
    stiffness k_s they sink by load / k_s (the wheels pressed into the rail).

    Attributes
    ----------
    loads_n : dict of str to float
        Contact load per contact body (N, positive in compression).
    vertical_m : dict of str to float
        Vertical displacement of every body from the unstressed reference (m,
        up positive).
    pitch_rad : dict of str to float
        Pitch of every rigid body (rad, counter-clockwise).
    support_stiffness_n_per_m : float or None
        The support stiffness k_s under every contact body (N/m); None for a
        rigid rail.
    """

    loads_n: dict[str, float]
    vertical_m: dict[str, float]
    pitch_rad: dict[str, float]
    support_stiffness_n_per_m: float | None


def static_solution(vehicle: Vehicle, g: float = GRAVITY_M_S2, *,
                    support_stiffness_n_per_m: float | None = None) -> StaticSolution:
    """Solve the vehicle's own linear statics under gravity (not Exudyn).

    On a rigid rail (``support_stiffness_n_per_m=None``) the contact
    coordinates are held at zero: K_ff q_f = f_f, and the load at contact c is
    R_c = K_cf q_f - f_c.  With a finite support stiffness k_s under every
    contact body the whole system (K + k_s P P^T) q = f is solved and
    R_c = -k_s q_c.  Holds for statically indeterminate vehicles as well.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    g : float
        Gravitational acceleration (m/s^2).
    support_stiffness_n_per_m : float, optional
        Stiffness k_s (N/m) of a spring under every contact body; None for a
        rigid rail.

    Returns
    -------
    StaticSolution
        Contact loads (N) and body displacements (m, rad).

    Raises
    ------
    InputError
        When ``support_stiffness_n_per_m`` is given and is not a finite
        number > 0.
    """
    m = vehicle_matrices(vehicle, g)
    if support_stiffness_n_per_m is not None:
        if not (np.isfinite(support_stiffness_n_per_m) and support_stiffness_n_per_m > 0):
            raise InputError("must be a finite number > 0 (None for a rigid rail)",
                             field="support_stiffness_n_per_m", value=support_stiffness_n_per_m)
        k_s = float(support_stiffness_n_per_m)
        q = np.linalg.solve(m.K + np.diag(m.contact_mask * k_s), m.gravity_force_n)
        loads = -k_s * q[m.contact_mask]
    else:
        free = ~m.contact_mask
        q = np.zeros(len(m.dofs))
        q[free] = np.linalg.solve(m.K[np.ix_(free, free)], m.gravity_force_n[free])
        loads = m.K[np.ix_(m.contact_mask, free)] @ q[free] - m.gravity_force_n[m.contact_mask]
    names = [m.dofs[i][0] for i in np.flatnonzero(m.contact_mask)]
    return StaticSolution(
        loads_n={name: float(load) for name, load in zip(names, loads)},
        vertical_m={b: float(v) for (b, dof), v in zip(m.dofs, q) if dof == "vertical"},
        pitch_rad={b: float(v) for (b, dof), v in zip(m.dofs, q) if dof == "pitch"},
        support_stiffness_n_per_m=support_stiffness_n_per_m)


def static_contact_loads(vehicle: Vehicle, g: float = GRAVITY_M_S2, *,
                         support_stiffness_n_per_m: float | None = None) -> dict[str, float]:
    """Static wheel loads (N, positive in compression) of the vehicle standing on the rail.

    ``static_solution(...).loads_n``: a linear static solve of the vehicle's
    own stiffness matrix (not Exudyn), rigid rail by default, so it holds for
    statically indeterminate vehicles too.  The loads sum to the weight.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    g : float
        Gravitational acceleration (m/s^2).
    support_stiffness_n_per_m : float, optional
        Stiffness k_s (N/m) of a spring under every contact body; None for a
        rigid rail.

    Returns
    -------
    dict of str to float
        Contact body name -> static load (N, positive in compression).

    Raises
    ------
    InputError
        As :func:`static_solution`.
    """
    return static_solution(vehicle, g, support_stiffness_n_per_m=support_stiffness_n_per_m).loads_n


def contact_receptance(vehicle: Vehicle, frequencies_hz) -> np.ndarray:
    """Receptance of the free vehicle at its contact bodies, H(f)[i, j] = y_i / F_j (m/N).

    H = P^T (K - w^2 M + j w D)^-1 P at the vertical coordinates of the contact
    bodies (order of :attr:`Vehicle.contact_bodies`), the vehicle receptance of
    eq. (1)'s form for the frequency-domain check of the coupled model.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    frequencies_hz : array_like
        Frequencies f (Hz), each finite and > 0 (the free vehicle has
        rigid-body modes).

    Returns
    -------
    numpy.ndarray
        Complex receptance (m/N), shape (n_frequencies, n_contacts, n_contacts).

    Raises
    ------
    InputError
        When a frequency is not finite or not > 0.
    """
    m = vehicle_matrices(vehicle)
    return dof_receptance(vehicle, frequencies_hz)[:, m.contact_mask, :]


def dof_receptance(vehicle: Vehicle, frequencies_hz) -> np.ndarray:
    """Receptance of the free vehicle from upward forces at its contact bodies to every coordinate.

    H = (K - w^2 M + j w D)^-1 P, the columns of eq. (1)'s inverse at the
    contact bodies' vertical coordinates (order of
    :attr:`Vehicle.contact_bodies`), the rows every coordinate (order of
    :attr:`VehicleMatrices.dofs`).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    frequencies_hz : array_like
        Frequencies f (Hz), each finite and > 0 (the free vehicle has
        rigid-body modes).

    Returns
    -------
    numpy.ndarray
        Complex receptance, shape (n_frequencies, n_dofs, n_contacts): m/N
        for a vertical coordinate, rad/N for a pitch.

    Raises
    ------
    InputError
        When a frequency is not finite or not > 0.
    """
    f = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    if np.any(f <= 0) or not np.all(np.isfinite(f)):
        raise InputError("must be finite and > 0 Hz (the free vehicle has rigid-body modes)",
                         field="frequencies_hz", value=f.tolist())
    m = vehicle_matrices(vehicle)
    w = 2 * np.pi * f[:, None, None]
    A = m.K[None] - w**2 * m.M[None] + 1j * w * m.D[None]
    P = np.eye(len(m.dofs))[:, m.contact_mask]
    return np.linalg.solve(A, np.broadcast_to(P, A.shape[:1] + P.shape))
