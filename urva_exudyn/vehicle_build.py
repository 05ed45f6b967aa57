"""The vehicle in Exudyn: bodies, spring-dampers and sensors from a :class:`~urva_exudyn.vehicle_data.Vehicle`.

How the bodies are drawn, and the replay of a solution file, are in
:mod:`urva_exudyn.vehicle_graphics`.

Conventions (shared with the track): Exudyn 2D in the x-y plane, y vertical
up, gravity -y.  The bodies do not move in x (the travel x0 + v t is kinematic
and belongs to the contact); a mass point has one coordinate, its vertical
displacement; a rigid body has x (held by a constraint), y and the pitch
angle.  Springs are at rest in the reference configuration (all bodies at
y = 0).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .vehicle import StaticSolution
from .track_data import GRAVITY_M_S2
from .vehicle_data import Vehicle

__all__ = [
    "BodyHandle", "ContactHandle", "BodyCoordinates", "VehicleHandles", "build_vehicle",
    "BodySensors", "BodySignals", "add_body_sensors", "read_body_signals",
]

#: Rotation that maps the local x axis of an ObjectMass1D onto global y (vertical up).
_LOCAL_X_TO_GLOBAL_Y = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]


@dataclass(frozen=True)
class BodyHandle:
    """Exudyn items of one body.

    ``vertical_coordinate`` / ``pitch_coordinate`` are the node-local
    coordinate indices (Node1D: 0; NodeRigidBody2D: 1 and 2); the global
    ODE2 indices follow after ``mbs.Assemble()`` (:meth:`VehicleHandles.coordinate_indices`).

    Attributes
    ----------
    name, kind : str
        The body's name and kind (``"mass"`` or ``"rigid"``).
    node, object : int
        Exudyn node and object numbers.
    marker_position : int
        MarkerBodyPosition at the centre of mass.
    marker_vertical : int
        MarkerNodeCoordinate of the vertical displacement.
    marker_pitch : int or None
        MarkerNodeCoordinate of the pitch (rigid bodies only).
    vertical_coordinate : int
        Node-local index of the vertical displacement (m).
    pitch_coordinate : int or None
        Node-local index of the pitch (rad); None for a mass point.
    gravity_load : int or None
        The LoadMassProportional number; None when built without gravity.
    """

    name: str
    kind: str
    node: int
    object: int
    marker_position: int           # MarkerBodyPosition at the centre of mass
    marker_vertical: int           # MarkerNodeCoordinate of the vertical displacement
    marker_pitch: int | None       # MarkerNodeCoordinate of the pitch (rigid bodies)
    vertical_coordinate: int
    pitch_coordinate: int | None
    gravity_load: int | None


@dataclass(frozen=True)
class ContactHandle:
    """Where the contact acts: a vertical force on ``node``'s vertical coordinate.

    Attributes
    ----------
    body : str
        Name of the contact body.
    x_m : float
        Its longitudinal position relative to the vehicle reference (m).
    wheel_radius_m : float or None
        Its wheel radius (m); None when the vehicle gives none.
    mass_kg : float
        Its mass (kg).
    node : int
        Its Exudyn node.
    marker_position : int
        Marker for a LoadForceVector [0, F, 0] (N).
    marker_vertical : int
        Marker for a LoadCoordinate F (N) or a coordinate connector.
    vertical_coordinate : int
        Node-local index of the vertical displacement.
    """

    body: str
    x_m: float
    wheel_radius_m: float | None
    mass_kg: float
    node: int
    marker_position: int           # apply a LoadForceVector [0, F, 0] here ...
    marker_vertical: int           # ... or a LoadCoordinate F here / connect coordinate connectors
    vertical_coordinate: int


@dataclass(frozen=True)
class BodyCoordinates:
    """Global ODE2 indices of a body (valid after mbs.Assemble()).

    Attributes
    ----------
    vertical : int
        Index of the vertical displacement (m).
    pitch : int or None
        Index of the pitch (rad); None for a mass point.
    longitudinal : int or None
        Index of a rigid body's x (m), held by a constraint (drop it from M, K);
        None for a mass point.
    """

    vertical: int
    pitch: int | None
    longitudinal: int | None = None   # a rigid body's x, held by a constraint (drop it from M, K)


@dataclass(frozen=True)
class VehicleHandles:
    """Everything :func:`build_vehicle` added to the MainSystem.

    Attributes
    ----------
    bodies : Mapping of str to BodyHandle
        Body name -> its Exudyn items.
    contacts : tuple of ContactHandle
        The contact bodies, in the order of :attr:`Vehicle.contact_bodies`.
    connectors : Mapping of str to int
        Connector name -> ObjectConnectorCartesianSpringDamper number.
    constraints : tuple of int
        The CoordinateConstraints that hold the rigid bodies' x.
    ground_node : int
        The NodePointGround those constraints hold to.
    """

    bodies: Mapping[str, BodyHandle]
    contacts: tuple[ContactHandle, ...]
    connectors: Mapping[str, int]   # connector name -> ObjectConnectorCartesianSpringDamper number
    constraints: tuple[int, ...]    # CoordinateConstraints that hold the rigid bodies' x
    ground_node: int

    @property
    def connector_objects(self) -> list[int]:
        """The spring-damper object numbers, in connector order."""
        return list(self.connectors.values())

    def coordinate_indices(self, mbs) -> dict[str, BodyCoordinates]:
        """Global ODE2 coordinate indices of every body; call after ``mbs.Assemble()``.

        Parameters
        ----------
        mbs : exudyn.MainSystem
            The assembled system the vehicle was built into.

        Returns
        -------
        dict of str to BodyCoordinates
            Body name -> its global indices.
        """
        out = {}
        for name, h in self.bodies.items():
            start = mbs.GetNodeODE2Index(h.node)
            rigid = h.pitch_coordinate is not None
            out[name] = BodyCoordinates(vertical=start + h.vertical_coordinate,
                                        pitch=start + h.pitch_coordinate if rigid else None,
                                        longitudinal=start if rigid else None)
        return out

    def initial_values(self, mbs, solution: StaticSolution) -> dict[int, float]:
        """Global ODE2 index -> value of a static solution (to start a solve near equilibrium).

        Call after ``mbs.Assemble()``; write the values into the initial
        coordinates of the assembled system (together with the track's).

        Parameters
        ----------
        mbs : exudyn.MainSystem
            The assembled system the vehicle was built into.
        solution : urva_exudyn.vehicle.StaticSolution
            From :func:`urva_exudyn.vehicle.static_solution`.

        Returns
        -------
        dict of int to float
            Global ODE2 index -> vertical displacement (m) or pitch (rad).
        """
        out = {}
        for name, c in self.coordinate_indices(mbs).items():
            out[c.vertical] = solution.vertical_m[name]
            if c.pitch is not None:
                out[c.pitch] = solution.pitch_rad[name]
        return out


def build_vehicle(mbs, vehicle: Vehicle, *, gravity: float = GRAVITY_M_S2) -> VehicleHandles:
    """Add the vehicle to an Exudyn ``MainSystem``: mass points, 2D rigid bodies, spring-dampers.

    - ``kind = "mass"``: Node1D + ObjectMass1D whose local axis is turned onto
      global y (its one coordinate is the vertical displacement), at
      [x_m, 0, 0].
    - ``kind = "rigid"``: NodeRigidBody2D + ObjectRigidBody2D at [x_m, 0], its
      x held by a CoordinateConstraint to a ground node (the vehicle does not
      move in x inside Exudyn), leaving y and the pitch.
    - connectors: ObjectConnectorCartesianSpringDamper between
      MarkerBodyPosition markers (on rigid bodies at x_c - x_body from the
      centre), stiffness and damping in y only, zero offset: at rest in the
      reference configuration.
    - gravity: LoadMassProportional [0, -g, 0] on every body (``gravity=0``
      adds none).

    No contact is added: the returned :class:`ContactHandle` entries say where
    the contact force goes.  The matrices of this build are those of
    :func:`urva_exudyn.vehicle.vehicle_matrices` (the test suite checks the
    linearised build against them).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system added to (before ``mbs.Assemble()``).
    vehicle : urva_exudyn.vehicle_data.Vehicle
        The vehicle (with the run's conditions).
    gravity : float
        Gravitational acceleration g (m/s^2); 0 adds no gravity load.

    Returns
    -------
    VehicleHandles
        The node, object, marker and load numbers added.
    """
    from exudyn.itemInterface import (CoordinateConstraint, LoadMassProportional, MarkerBodyMass,
                                      MarkerBodyPosition, MarkerNodeCoordinate, Node1D, NodePointGround,
                                      NodeRigidBody2D, ObjectConnectorCartesianSpringDamper, ObjectMass1D,
                                      ObjectRigidBody2D)

    ground_node = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0],
                                              name=f"{vehicle.name}_ground"))
    ground_x = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground_node, coordinate=0))
    bodies: dict[str, BodyHandle] = {}
    constraints: list[int] = []
    for body in vehicle.bodies:
        label = f"{vehicle.name}_{body.name}"
        if body.is_rigid:
            node = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[body.x_m, 0.0, 0.0], name=label))
            obj = mbs.AddObject(ObjectRigidBody2D(mass=body.mass_kg, inertia=body.inertia_kg_m2,
                                                  nodeNumber=node, name=label))
            vertical, pitch = 1, 2
            body_x = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
            constraints.append(mbs.AddObject(CoordinateConstraint(markerNumbers=[ground_x, body_x],
                                                                  name=f"{label}_hold_x")))
        else:
            node = mbs.AddNode(Node1D(referenceCoordinates=[0.0], name=label))
            obj = mbs.AddObject(ObjectMass1D(mass=body.mass_kg, nodeNumber=node,
                                             referencePosition=[body.x_m, 0.0, 0.0],
                                             referenceRotation=_LOCAL_X_TO_GLOBAL_Y, name=label))
            vertical, pitch = 0, None
        marker_position = mbs.AddMarker(MarkerBodyPosition(bodyNumber=obj, localPosition=[0.0, 0.0, 0.0]))
        marker_vertical = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=vertical))
        marker_pitch = (mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=pitch))
                        if pitch is not None else None)
        load = None
        if gravity:
            load = mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=obj)),
                                                    loadVector=[0.0, -float(gravity), 0.0]))
        bodies[body.name] = BodyHandle(name=body.name, kind=body.kind, node=node, object=obj,
                                       marker_position=marker_position, marker_vertical=marker_vertical,
                                       marker_pitch=marker_pitch, vertical_coordinate=vertical,
                                       pitch_coordinate=pitch, gravity_load=load)

    connectors: dict[str, int] = {}
    for c in vehicle.connectors:
        markers = []
        for body_name in (c.upper, c.lower):
            body = vehicle.body(body_name)
            h = bodies[body_name]
            if body.is_rigid and c.x_m != body.x_m:
                markers.append(mbs.AddMarker(MarkerBodyPosition(bodyNumber=h.object,
                                                                localPosition=[c.x_m - body.x_m, 0.0, 0.0])))
            else:
                markers.append(h.marker_position)
        # marker 0 = lower, marker 1 = upper: force on upper = -k (y_upper - y_lower) in y.
        connectors[c.name] = mbs.AddObject(ObjectConnectorCartesianSpringDamper(
            markerNumbers=[markers[1], markers[0]], stiffness=[0.0, c.stiffness_n_per_m, 0.0],
            damping=[0.0, c.damping_n_s_per_m, 0.0], offset=[0.0, 0.0, 0.0],
            name=f"{vehicle.name}_{c.name}"))

    contacts = tuple(ContactHandle(body=b.name, x_m=b.x_m, wheel_radius_m=b.wheel_radius_m, mass_kg=b.mass_kg,
                                   node=bodies[b.name].node, marker_position=bodies[b.name].marker_position,
                                   marker_vertical=bodies[b.name].marker_vertical,
                                   vertical_coordinate=bodies[b.name].vertical_coordinate)
                     for b in vehicle.contact_bodies)
    return VehicleHandles(bodies=bodies, contacts=contacts, connectors=connectors,
                          constraints=tuple(constraints), ground_node=ground_node)


# -- sensors -----------------------------------------------------------------

@dataclass(frozen=True)
class BodySensors:
    """SensorNode numbers of one body: coordinates, their velocities and accelerations.

    Attributes
    ----------
    name : str
        The body's name.
    displacement, velocity, acceleration : int
        SensorNode numbers of the node's coordinates, their first and second
        time derivatives.
    vertical_component : int
        Column (after time) of the vertical coordinate in the sensor data.
    pitch_component : int or None
        Column (after time) of the pitch; None for a mass point.
    """

    name: str
    displacement: int
    velocity: int
    acceleration: int
    vertical_component: int        # column (after time) of the vertical coordinate in the sensor data
    pitch_component: int | None


@dataclass(frozen=True)
class BodySignals:
    """Stored time histories of one body (vertical up; accelerations are dynamic: zero at rest).

    Attributes
    ----------
    name : str
        The body's name.
    time_s : numpy.ndarray
        Sample times (s), (n_samples,).
    displacement_m, velocity_m_s, acceleration_m_s2 : numpy.ndarray
        Vertical displacement from the reference configuration (m), velocity
        (m/s) and acceleration (m/s^2), each (n_samples,).
    pitch_rad, pitch_rate_rad_s, pitch_acceleration_rad_s2 : numpy.ndarray or None
        Pitch (rad, counter-clockwise), its rate (rad/s) and acceleration
        (rad/s^2) of a rigid body; None for a mass point.
    """

    name: str
    time_s: np.ndarray
    displacement_m: np.ndarray
    velocity_m_s: np.ndarray
    acceleration_m_s2: np.ndarray
    pitch_rad: np.ndarray | None = None
    pitch_rate_rad_s: np.ndarray | None = None
    pitch_acceleration_rad_s2: np.ndarray | None = None


def add_body_sensors(mbs, handles: VehicleHandles, *, store_internal: bool = True,
                     write_to_file: bool = False, file_prefix: str = "") -> dict[str, BodySensors]:
    """Add displacement/velocity/acceleration node sensors to every body.

    Set ``simulationSettings.solution.sensors.writePeriod`` to the time step
    to record every step (the default 0.01 s misses an impact).  Read the data
    with :func:`read_body_signals`.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system the vehicle was built into (before ``mbs.Assemble()``).
    handles : VehicleHandles
        From :func:`build_vehicle`.
    store_internal : bool
        Keep the data in memory (needed by :func:`read_body_signals`).
    write_to_file : bool
        Also write each sensor to ``<file_prefix><body>_<quantity>.txt``.
    file_prefix : str
        Path prefix of those files (a folder ending in ``/`` or a name stem).

    Returns
    -------
    dict of str to BodySensors
        Body name -> its sensor numbers.
    """
    import exudyn as exu
    from exudyn.itemInterface import SensorNode

    kinds = {"displacement": exu.OutputVariableType.Coordinates,
             "velocity": exu.OutputVariableType.Coordinates_t,
             "acceleration": exu.OutputVariableType.Coordinates_tt}
    out = {}
    for name, h in handles.bodies.items():
        numbers = {key: mbs.AddSensor(SensorNode(nodeNumber=h.node, outputVariableType=variable,
                                                 storeInternal=store_internal, writeToFile=write_to_file,
                                                 fileName=f"{file_prefix}{name}_{key}.txt" if write_to_file else "",
                                                 name=f"{name}_{key}"))
                   for key, variable in kinds.items()}
        out[name] = BodySensors(name=name, vertical_component=h.vertical_coordinate,
                                pitch_component=h.pitch_coordinate, **numbers)
    return out


def read_body_signals(mbs, sensors: Mapping[str, BodySensors]) -> dict[str, BodySignals]:
    """Stored sensor data (``storeInternal=True``) as :class:`BodySignals` per body.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The solved system.
    sensors : Mapping of str to BodySensors
        From :func:`add_body_sensors`.

    Returns
    -------
    dict of str to BodySignals
        Body name -> its time histories (s, m, m/s, m/s^2; rad, rad/s, rad/s^2).
    """
    out = {}
    for name, s in sensors.items():
        data = {key: np.asarray(mbs.GetSensorStoredData(getattr(s, key)))
                for key in ("displacement", "velocity", "acceleration")}
        v, p = 1 + s.vertical_component, None if s.pitch_component is None else 1 + s.pitch_component
        out[name] = BodySignals(
            name=name, time_s=data["displacement"][:, 0], displacement_m=data["displacement"][:, v],
            velocity_m_s=data["velocity"][:, v], acceleration_m_s2=data["acceleration"][:, v],
            pitch_rad=None if p is None else data["displacement"][:, p],
            pitch_rate_rad_s=None if p is None else data["velocity"][:, p],
            pitch_acceleration_rad_s2=None if p is None else data["acceleration"][:, p])
    return out
