"""The track in Exudyn: a discretely supported rail (paper section 2.1).

The rail is an Euler-Bernoulli beam of ``ObjectANCFCable2D`` elements
(``elements_per_bay`` per sleeper bay, N_n of the paper), with a node above
every sleeper.  Under each rail-seat node: the railpad spring-damper (k_p,
d_p) to the sleeper mass m (half a sleeper), and the ballast spring-damper
(k_b, d_b) from the sleeper to the ground, the "2-layer" track of Figure 1.
The track as data (:class:`Rail`, :class:`Support`, :class:`Track`,
:func:`load_track`) lives in :mod:`urva_exudyn.track_data` and is re-exported
here.

Exudyn conventions (shared with vehicle.py and contact.py): the x-y plane,
x along the track, y vertical **up**; rail node coordinates [x, y, x', y'],
so vertical displacement is coordinate 1 and slope coordinate 3.

Beyond the paper, ``[rail] theory = "timoshenko"`` builds the rail of
Exudyn's shear-deformable ``ObjectBeamGeometricallyExact2D`` (3-node
quadratic elements, ``NodeRigidBody2D`` coordinates [x, y, theta]), and the
supports and the rail take hysteretic loss factors instead of viscous
dampers (``pad_loss_factor``, ``ballast_loss_factor``, ``rail_loss_factor``).
:class:`RailInterpolation` says, for either rail, which coordinates and
weights give the vertical deflection at a point (the contact and the
receptance use it).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from .track_data import (DEFAULT_LOSS_FACTOR_FREQUENCY_HZ, GRAVITY_M_S2, RAIL_THEORIES, SUPPORT_FIELDS,
                         Rail, Support, Track, load_track, track_from_table)

__all__ = [  # the track as data, re-exported, and its Exudyn build
    "DEFAULT_LOSS_FACTOR_FREQUENCY_HZ", "GRAVITY_M_S2", "RAIL_THEORIES", "SUPPORT_FIELDS", "Rail", "Support", "Track",
    "load_track", "track_from_table", "RailInterpolation", "hermite_shape", "lagrange_shape", "TrackModel",
    "build_track", "hanging_ballast_force", "element_end_forces", "LinearisedTrack", "linearised_matrices",
    "new_system",
]

#: drawing (Exudyn graphics only): the rail is a band this high centred on its axis (y = 0), its head at
#: RAIL_TOP_M; a sleeper box stands SLEEPER_DRAW_GAP_M below the rail's foot
RAIL_DRAW_HEIGHT_M = 0.15
RAIL_TOP_M = 0.5 * RAIL_DRAW_HEIGHT_M
SLEEPER_DRAW_HEIGHT_M = 0.14
SLEEPER_DRAW_GAP_M = 0.1

# ---------------------------------------------------------------------------
# The rail's vertical deflection at a point: weights on coordinates
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class RailInterpolation:
    """Which rail coordinates, with which weights, give the vertical deflection at a point x.

    The two rails interpolate differently:

    * Euler-Bernoulli (``ObjectANCFCable2D``): element e spans nodes e and
      e + 1; the deflection is the cubic Hermite interpolation of (y_a, y'_a,
      y_b, y'_b), :func:`hermite_shape`;
    * Timoshenko (``ObjectBeamGeometricallyExact2D`` with 3 nodes): element e
      spans nodes 2e, 2e + 1 (its middle) and 2e + 2; the deflection is the
      quadratic Lagrange interpolation of their y alone (the rotations do not
      enter the displacement field), :func:`lagrange_shape`.

    ``entries(e)`` lists (node index, kind) pairs, kind 0 for the vertical
    coordinate y and 1 for the second coordinate of the node (the slope y' of
    an ANCF node); ``weights(e, x)`` gives the matching weights as Python
    floats.  By the principle of virtual work the same weights distribute a
    vertical point force at x onto those coordinates.

    Attributes
    ----------
    theory : str
        ``"euler_bernoulli"`` or ``"timoshenko"``.
    element_x_m : tuple of float
        The element ends, increasing, in m.
    """

    theory: str
    element_x_m: tuple[float, ...]    # the element ends, increasing

    @classmethod
    def of(cls, theory: str, node_x_m) -> "RailInterpolation":
        """The interpolation of a rail with nodes at ``node_x_m`` (Timoshenko: ends and middles)."""
        nodes = [float(x) for x in node_x_m]
        return cls(theory, tuple(nodes[::2] if theory == "timoshenko" else nodes))

    @property
    def element_count(self) -> int:
        return len(self.element_x_m) - 1

    def element_of(self, x_m: float) -> int:
        """Index of the element containing x (clipped to the rail).

        Parameters
        ----------
        x_m : float
            Position, in m.

        Returns
        -------
        int
            The element index.
        """
        i = int(np.searchsorted(self.element_x_m, x_m, side="right")) - 1
        return min(max(i, 0), self.element_count - 1)

    def entries(self, element: int) -> tuple[tuple[int, int], ...]:
        """(node index, kind) of the coordinates the deflection in an element depends on.

        Parameters
        ----------
        element : int
            Element index.

        Returns
        -------
        tuple of tuple
            (node index, kind) pairs, kind 0 for y and 1 for the node's second coordinate.
        """
        if self.theory == "timoshenko":
            return ((2 * element, 0), (2 * element + 1, 0), (2 * element + 2, 0))
        return ((element, 0), (element, 1), (element + 1, 0), (element + 1, 1))

    def weights(self, element: int, x_m: float) -> tuple[float, ...]:
        """The weights of :meth:`entries` at x (scalar arithmetic, for the contact's inner loop).

        Parameters
        ----------
        element : int
            Element index.
        x_m : float
            Position inside it, in m.

        Returns
        -------
        tuple of float
            One weight per entry (slope weights in m).
        """
        a, b = self.element_x_m[element], self.element_x_m[element + 1]
        length = b - a
        xi = (x_m - a) / length
        if self.theory == "timoshenko":
            return _lagrange_weights(2.0 * xi - 1.0)
        return _hermite_weights(xi, length)


def _hermite_weights(xi, length: float) -> tuple:
    """Cubic Hermite weights of (y_a, y'_a, y_b, y'_b) at xi = (x - x_a) / length (scalars or arrays)."""
    xi2 = xi * xi
    xi3 = xi2 * xi
    return (1 - 3 * xi2 + 2 * xi3, length * (xi - 2 * xi2 + xi3), 3 * xi2 - 2 * xi3, length * (xi3 - xi2))


def _lagrange_weights(s) -> tuple:
    """Quadratic Lagrange weights of (y_a, y_mid, y_b) at s in [-1, 1] (scalars or arrays)."""
    return (0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0))


def hermite_shape(x_m, x_a: float, x_b: float) -> np.ndarray:
    """Cubic Hermite shape functions of a beam element [x_a, x_b] at x (ANCFCable2D interpolation).

    Returns the weights of (y_a, y'_a, y_b, y'_b): the vertical deflection at x
    and, by the principle of virtual work, the share of a vertical point force at
    x that goes to each of the four coordinates.  Vectorised over x.

    Parameters
    ----------
    x_m : array_like
        Positions, in m.
    x_a, x_b : float
        The element's ends, in m.

    Returns
    -------
    numpy.ndarray
        (..., 4) weights of (y_a, y'_a, y_b, y'_b).
    """
    length = x_b - x_a
    return np.stack(_hermite_weights((np.asarray(x_m, dtype=float) - x_a) / length, length), axis=-1)


def lagrange_shape(x_m, x_a: float, x_b: float) -> np.ndarray:
    """Quadratic Lagrange shape functions of a 3-node element [x_a, x_b] (nodes at the ends and the middle).

    The weights of (y_a, y_mid, y_b), the displacement interpolation of
    Exudyn's 3-node ``ObjectBeamGeometricallyExact2D``.  Vectorised over x.

    Parameters
    ----------
    x_m : array_like
        Positions, in m.
    x_a, x_b : float
        The element's ends, in m.

    Returns
    -------
    numpy.ndarray
        (..., 3) weights of (y_a, y_mid, y_b).
    """
    return np.stack(_lagrange_weights(2.0 * (np.asarray(x_m, dtype=float) - x_a) / (x_b - x_a) - 1.0), axis=-1)


# ---------------------------------------------------------------------------
# The track in Exudyn
# ---------------------------------------------------------------------------

@dataclass
class TrackModel:
    """Handles to a track built into an Exudyn ``MainSystem`` (stays inside the build modules).

    ``rail_nodes[i]`` is the node at ``node_x_m[i]`` (for a Timoshenko rail the
    element ends and middles, alternately); ``support_rail_node[j]`` the index
    (into ``rail_nodes``) of the node above support j; ``sleeper_nodes[j]``
    the sleeper's Node1D (None when the support is missing).  Coordinate
    indices (``*_index``) are global ODE2 indices, filled by :meth:`read_indices`
    after ``mbs.Assemble()``.  ``rail_slope_index`` is each node's second
    coordinate: the slope y' of an ANCF node, the rotation theta of a
    Timoshenko node.

    Attributes
    ----------
    track : Track
        The track built.
    node_x_m : numpy.ndarray
        Rail node positions, in m.
    rail_nodes, elements : list of int
        Exudyn node and object numbers of the rail.
    support_rail_node : list of int
        Per support, the index of the rail node above it.
    sleeper_nodes, pad_connectors, ballast_connectors : list
        Per support, Exudyn numbers (None for a missing support).
    rail_vertical_index, rail_slope_index, sleeper_index : numpy.ndarray
        Global ODE2 indices (after :meth:`read_indices`; -1 for a missing sleeper).
    """

    track: Track
    node_x_m: np.ndarray
    rail_nodes: list[int]
    elements: list[int]
    support_rail_node: list[int]
    sleeper_nodes: list[int | None]
    pad_connectors: list[int | None]
    ballast_connectors: list[int | None]
    rail_vertical_index: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    rail_slope_index: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    sleeper_index: np.ndarray = field(default_factory=lambda: np.zeros(0, int))

    @functools.cached_property
    def interpolation(self) -> RailInterpolation:
        return RailInterpolation.of(self.track.rail.theory, self.node_x_m)

    @property
    def _second_coordinate(self) -> int:
        """Local index of a rail node's second vertical-problem coordinate: y' (ANCF) or theta."""
        return 2 if self.track.rail.theory == "timoshenko" else 3

    def read_indices(self, mbs) -> None:
        """Fill the global coordinate indices (call after ``mbs.Assemble()``).

        Parameters
        ----------
        mbs : exudyn.MainSystem
            The assembled system.
        """
        starts = np.array([mbs.GetNodeODE2Index(n) for n in self.rail_nodes])
        self.rail_vertical_index = starts + 1
        self.rail_slope_index = starts + self._second_coordinate
        self.sleeper_index = np.array([mbs.GetNodeODE2Index(n) if n is not None else -1
                                       for n in self.sleeper_nodes])

    def vertical_indices(self) -> np.ndarray:
        """All coordinates of the vertical problem: rail y and y' (or theta) of each node, and every sleeper."""
        return np.concatenate([np.column_stack([self.rail_vertical_index, self.rail_slope_index]).ravel(),
                               self.sleeper_index[self.sleeper_index >= 0]])

    def vertical_interpolation(self, x_m: float) -> tuple[int, tuple[int, ...], tuple[float, ...]]:
        """(element, global ODE2 indices, weights): the rail's vertical deflection at x is
        sum(weights * q[indices]) (after :meth:`read_indices`).

        Parameters
        ----------
        x_m : float
            Position, in m.

        Returns
        -------
        tuple
            (element index, global ODE2 indices, weights).
        """
        interpolation = self.interpolation
        element = interpolation.element_of(x_m)
        indices = tuple(int((self.rail_vertical_index if kind == 0 else self.rail_slope_index)[node])
                        for node, kind in interpolation.entries(element))
        return element, indices, interpolation.weights(element, x_m)

    def element_of(self, x_m: float) -> int:
        """Index of the rail element containing x (clipped to the rail).

        Parameters
        ----------
        x_m : float
            Position, in m.

        Returns
        -------
        int
            The element index.
        """
        return self.interpolation.element_of(x_m)

    def element_coordinates(self, element: int) -> tuple[list[int], tuple[int, ...]]:
        """The rail nodes of an element and where its interpolation's coordinates sit among theirs.

        Parameters
        ----------
        element : int
            Rail element index.

        Returns
        -------
        nodes : list of int
            Exudyn node numbers of the element's nodes, in order.
        positions : tuple of int
            For each entry of :meth:`RailInterpolation.entries`, its position in
            the nodes' coordinates laid end to end (ANCF nodes have 4: x, y, x',
            y'; Timoshenko nodes 3: x, y, theta).
        """
        entries = self.interpolation.entries(element)
        node_index = sorted({node for node, _ in entries})
        per_node = 3 if self.track.rail.theory == "timoshenko" else 4
        local = {0: 1, 1: self._second_coordinate}
        positions = tuple(node_index.index(node) * per_node + local[kind] for node, kind in entries)
        return [self.rail_nodes[i] for i in node_index], positions

    def shape_at(self, x_m: float) -> tuple[int, np.ndarray]:
        """(element, N): the rail's vertical deflection at x is N @ the element's coordinates of
        :meth:`RailInterpolation.entries` ([y_a, y'_a, y_b, y'_b] for ANCF).

        Parameters
        ----------
        x_m : float
            Position, in m.

        Returns
        -------
        tuple
            (element index, numpy.ndarray of weights).
        """
        element = self.element_of(x_m)
        return element, np.array(self.interpolation.weights(element, x_m))


def element_end_forces(rail, length_m: float, coordinates, gravity_m_s2: float = GRAVITY_M_S2) -> np.ndarray:
    """Forces that an Euler-Bernoulli rail element exerts on its two end nodes (linear beam theory).

    The element's vertical coordinates (y_a, y'_a, y_b, y'_b) (m and slope)
    give the nodal forces -K_e q_e of the cubic Hermite element, K_e = EI/L^3
    [[12, 6L, -12, 6L], [6L, 4L^2, -6L, 2L^2], [-12, -6L, 12, -6L],
    [6L, 2L^2, -6L, 4L^2]], plus the consistent load of its weight
    (-wL/2, -wL^2/12, -wL/2, +wL^2/12), w = rho A g.  A track window puts the
    part on the end node as a constant load where it cuts the rail, so the
    rail it keeps feels the rail it dropped (or not yet laid) as it was.

    Parameters
    ----------
    rail : urva_exudyn.track_data.Rail
        The rail (EI in N m^2, mass per length in kg/m).
    length_m : float
        Element length, in m.
    coordinates : array_like
        (y_a, y'_a, y_b, y'_b): displacements in m, slopes dimensionless.
    gravity_m_s2 : float
        Gravity, in m/s^2.

    Returns
    -------
    numpy.ndarray
        (4,) generalised forces on (y_a, y'_a, y_b, y'_b): N, and N m per unit slope.
    """
    L = float(length_m)
    k = rail.bending_stiffness_n_m2 / L ** 3 * np.array([[12, 6 * L, -12, 6 * L],
                                                         [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                                                         [-12, -6 * L, 12, -6 * L],
                                                         [6 * L, 2 * L * L, -6 * L, 4 * L * L]])
    w = rail.mass_per_length_kg_m * gravity_m_s2
    weight = np.array([-w * L / 2, -w * L * L / 12, -w * L / 2, w * L * L / 12])
    return -k @ np.asarray(coordinates, dtype=float) + weight


def _viscous_equivalent(damping: float, loss_factor: float, stiffness: float, frequency_hz: float | None) -> float:
    """The viscous damping of an element in the time domain: as given, or eta k / (2 pi f) for a loss factor.

    ``frequency_hz`` None: the loss factor is left out (the receptance takes it as a complex stiffness).
    """
    if not loss_factor or frequency_hz is None:
        return damping
    return loss_factor * stiffness / (2 * np.pi * frequency_hz)


def hanging_ballast_force(gap_m: float):
    """The spring-force user function of a hanging sleeper's ballast (``Support.ballast_gap_m``).

    Exudyn's ``CoordinateSpringDamper`` force is k (u - offset) + d v with u the
    sleeper's upward displacement (ground marker first).  With a gap g the
    ballast touches only for u < -g, and then pushes, never pulls:
    f = min(0, k (u + g) + d v) for u < -g, else 0.

    Parameters
    ----------
    gap_m : float
        The gap g between the sleeper at rest and the ballast, m (> 0).

    Returns
    -------
    callable
        ``f(mbs, t, itemNumber, u, v, k, d, offset)`` -> force, N.
    """
    def force(mbs, t, item, u, v, k, d, offset):
        if u >= -gap_m:
            return 0.0
        return min(0.0, k * (u + gap_m) + d * v)
    return force


def build_track(mbs, track: Track, *, gravity_m_s2: float = GRAVITY_M_S2,
                loss_factor_frequency_hz: float | None = DEFAULT_LOSS_FACTOR_FREQUENCY_HZ) -> TrackModel:
    """Add the rail, railpads, sleepers and ballast of ``track`` to the Exudyn system ``mbs``.

    Each rail node above a support is tied by a railpad ``CoordinateSpringDamper``
    (vertical coordinate) to the sleeper's ``Mass1D``, tied in turn by the ballast
    spring-damper to the ground.  The rail is held longitudinally by one
    coordinate constraint on the x of the node above the middle support (it
    removes the axial rigid-body mode; axial motion is otherwise decoupled from
    the vertical problem).  Gravity acts on rail and sleepers when
    ``gravity_m_s2`` is non-zero.

    Loss factors (hysteretic damping, a frequency-domain notion) become, in
    Exudyn, equivalent viscous dampers that dissipate the same energy per
    cycle at ``loss_factor_frequency_hz``: c = eta k / (2 pi f) for a pad or
    the ballast, bending (and shear) damping eta EI / (2 pi f) (eta kGA /
    (2 pi f)) for the rail.  ``None`` leaves them out, for a receptance that
    takes them as complex stiffnesses instead.  A hanging sleeper
    (``Support.ballast_gap_m`` > 0) gets a ballast that acts in compression
    only, past the gap (:func:`hanging_ballast_force`).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system to add to (before ``Assemble``).
    track : Track
        The track.
    gravity_m_s2 : float
        Gravity, in m/s^2 (0: none).
    loss_factor_frequency_hz : float or None
        Frequency at which loss factors become viscous dampers, in Hz.

    Returns
    -------
    TrackModel
        Handles to the rail, sleepers and connectors (call ``read_indices`` after ``Assemble``).
    """
    from exudyn.itemInterface import (CoordinateConstraint, CoordinateSpringDamper, LoadCoordinate,
                                      MarkerNodeCoordinate, Node1D, NodePointGround, ObjectMass1D)
    import exudyn.graphics as graphics

    if track.rail.theory == "timoshenko":
        node_x, rail_nodes, elements = _add_timoshenko_rail(mbs, track, gravity_m_s2, loss_factor_frequency_hz)
    else:
        node_x = track.node_positions_m()
        rail_nodes, elements = _add_ancf_rail(mbs, track, node_x, gravity_m_s2, loss_factor_frequency_hz)

    ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    ground_marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    vertical_up = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # Mass1D local x -> global y
    # a box (local x = up, local y = backward, local z = across) under the rail's foot
    sleeper_top = -0.5 * RAIL_DRAW_HEIGHT_M - SLEEPER_DRAW_GAP_M + 0.2
    sleeper_drawing = {"show": True, "graphicsData": [graphics.Brick(
        centerPoint=[sleeper_top - 0.5 * SLEEPER_DRAW_HEIGHT_M, 0.0, -0.5 * track.sleeper_length_m],
        size=[SLEEPER_DRAW_HEIGHT_M, track.sleeper_width_m, track.sleeper_length_m],
        color=[0.55, 0.5, 0.45, 1.0])]}
    support_node, sleepers, pads, ballasts = [], [], [], []
    for support in track.supports:
        i_node = int(np.argmin(np.abs(node_x - support.position_m)))
        support_node.append(i_node)
        if support.missing:
            sleepers.append(None)
            pads.append(None)
            ballasts.append(None)
            continue
        sleeper = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
        mbs.AddObject(ObjectMass1D(mass=support.sleeper_mass_kg, nodeNumber=sleeper,
                                   referencePosition=[support.position_m, -0.2, 0.0],
                                   referenceRotation=vertical_up, visualization=sleeper_drawing))
        sleeper_marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=sleeper, coordinate=0))
        rail_marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=rail_nodes[i_node], coordinate=1))
        pads.append(mbs.AddObject(CoordinateSpringDamper(
            markerNumbers=[sleeper_marker, rail_marker], stiffness=support.k_pad_n_per_m,
            damping=_viscous_equivalent(support.c_pad_n_s_per_m, support.pad_loss_factor,
                                        support.k_pad_n_per_m, loss_factor_frequency_hz))))
        ballast_damping = _viscous_equivalent(support.c_ballast_n_s_per_m, support.ballast_loss_factor,
                                              support.k_ballast_n_per_m, loss_factor_frequency_hz)
        gap = {"springForceUserFunction": hanging_ballast_force(support.ballast_gap_m)} \
            if support.ballast_gap_m > 0 else {}
        ballasts.append(mbs.AddObject(CoordinateSpringDamper(
            markerNumbers=[ground_marker, sleeper_marker], stiffness=support.k_ballast_n_per_m,
            damping=ballast_damping, **gap)))
        if gravity_m_s2:
            mbs.AddLoad(LoadCoordinate(markerNumber=sleeper_marker,
                                       load=-support.sleeper_mass_kg * gravity_m_s2))
        sleepers.append(sleeper)

    held = support_node[track.middle_support_index()]
    x_marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=rail_nodes[held], coordinate=0))
    mbs.AddObject(CoordinateConstraint(markerNumbers=[ground_marker, x_marker]))
    return TrackModel(track=track, node_x_m=node_x, rail_nodes=rail_nodes, elements=elements,
                      support_rail_node=support_node, sleeper_nodes=sleepers,
                      pad_connectors=pads, ballast_connectors=ballasts)


def _add_ancf_rail(mbs, track: Track, node_x: np.ndarray, gravity_m_s2: float,
                   loss_factor_frequency_hz: float | None) -> tuple[list[int], list[int]]:
    """The paper's Euler-Bernoulli rail: ``ObjectANCFCable2D`` elements between ``node_x``."""
    from exudyn.itemInterface import LoadMassProportional, MarkerBodyMass, NodePoint2DSlope1, ObjectANCFCable2D

    rail = track.rail
    bending_damping = _viscous_equivalent(0.0, rail.loss_factor, rail.bending_stiffness_n_m2,
                                          loss_factor_frequency_hz)
    rail_nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[float(x), 0.0, 1.0, 0.0]))
                  for x in node_x]
    elements = []
    for i in range(len(node_x) - 1):
        elements.append(mbs.AddObject(ObjectANCFCable2D(
            length=float(node_x[i + 1] - node_x[i]),
            massPerLength=rail.mass_per_length_kg_m,
            bendingStiffness=rail.bending_stiffness_n_m2,
            axialStiffness=rail.axial_stiffness_n,
            bendingDamping=bending_damping,
            nodeNumbers=[rail_nodes[i], rail_nodes[i + 1]],
            visualization={"show": True, "drawHeight": RAIL_DRAW_HEIGHT_M, "color": [0.3, 0.3, 0.35, 1.0]})))
        if gravity_m_s2:
            marker = mbs.AddMarker(MarkerBodyMass(bodyNumber=elements[-1]))
            mbs.AddLoad(LoadMassProportional(markerNumber=marker, loadVector=[0.0, -gravity_m_s2, 0.0]))
    return rail_nodes, elements


def _add_timoshenko_rail(mbs, track: Track, gravity_m_s2: float,
                         loss_factor_frequency_hz: float | None) -> tuple[np.ndarray, list[int], list[int]]:
    """A Timoshenko rail: 3-node ``ObjectBeamGeometricallyExact2D`` elements (quadratic, shear-deformable).

    The element ends are those of the Euler-Bernoulli rail
    (:meth:`Track.node_positions_m`); each element gets a middle node.  Node
    coordinates [x, y, theta] (``NodeRigidBody2D``); element parameters
    rho A, rho I (rotary inertia, 0 when switched off), EI, EA and the shear
    stiffness kappa G A.  Exudyn integrates the shear term with reduced
    order, so the element does not lock; 2-node (linear) elements converge
    too slowly (pinned-pinned frequency 6.5 % high with 4 per bay, 0.4 % with
    16), 3-node ones fast (0.9 % with 2 per bay, 0.06 % with 4).
    Returns (node x, node numbers, element numbers).
    """
    from exudyn.itemInterface import (LoadMassProportional, MarkerBodyMass, NodeRigidBody2D,
                                      ObjectBeamGeometricallyExact2D)

    rail = track.rail
    ends = track.node_positions_m()
    node_x = np.empty(2 * len(ends) - 1)
    node_x[0::2] = ends
    node_x[1::2] = 0.5 * (ends[:-1] + ends[1:])
    damping = {name: _viscous_equivalent(0.0, rail.loss_factor, stiffness, loss_factor_frequency_hz)
               for name, stiffness in (("bendingDamping", rail.bending_stiffness_n_m2),
                                       ("shearDamping", rail.shear_stiffness_n))}
    rail_nodes = [mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[float(x), 0.0, 0.0])) for x in node_x]
    elements = []
    for e in range(len(ends) - 1):
        elements.append(mbs.AddObject(ObjectBeamGeometricallyExact2D(
            nodeNumbers=[rail_nodes[2 * e], rail_nodes[2 * e + 1], rail_nodes[2 * e + 2]],
            length=float(ends[e + 1] - ends[e]),
            massPerLength=rail.mass_per_length_kg_m,
            crossSectionInertia=rail.rotary_inertia_kg_m,
            bendingStiffness=rail.bending_stiffness_n_m2,
            axialStiffness=rail.axial_stiffness_n,
            shearStiffness=rail.shear_stiffness_n,
            **damping,
            visualization={"show": True, "drawHeight": RAIL_DRAW_HEIGHT_M, "color": [0.3, 0.3, 0.35, 1.0]})))
        if gravity_m_s2:
            marker = mbs.AddMarker(MarkerBodyMass(bodyNumber=elements[-1]))
            mbs.AddLoad(LoadMassProportional(markerNumber=marker, loadVector=[0.0, -gravity_m_s2, 0.0]))
    return node_x, rail_nodes, elements


@dataclass(frozen=True)
class LinearisedTrack:
    """The vertical track problem of one Exudyn build (dense numpy matrices, axial coordinates dropped).

    Coordinates: y and y' (ANCF) or y and theta (Timoshenko) of every rail
    node, in node order (``rail_dof[i] = (2i, 2i + 1)``), then the sleepers of
    the present supports.  ``support_dof[j]`` = (rail y, sleeper) positions of
    support j (-1 for the sleeper of a missing one).

    Attributes
    ----------
    mass, stiffness, damping : numpy.ndarray
        Mass (kg), stiffness (N/m) and damping (N s/m) matrices.
    node_x_m : numpy.ndarray
        Rail node positions, in m.
    rail_dof : numpy.ndarray
        (n_nodes, 2) positions of each node's y and second coordinate.
    support_dof : numpy.ndarray
        (n_supports, 2) positions of each support's rail y and sleeper.
    """

    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    node_x_m: np.ndarray
    rail_dof: np.ndarray
    support_dof: np.ndarray


def linearised_matrices(track: Track) -> LinearisedTrack:
    """The vertical track problem from Exudyn's ComputeLinearizedSystem (see :class:`LinearisedTrack`).

    The track is built without gravity and linearised about the reference
    configuration, its loss factors left out (see :func:`build_track`); the
    axial coordinates (x, x' of every rail node, exactly uncoupled from the
    vertical ones) are dropped.

    Parameters
    ----------
    track : Track
        The track.

    Returns
    -------
    LinearisedTrack
        Mass (kg), stiffness (N/m) and damping (N s/m) of the vertical problem.
    """
    import exudyn as exu
    _, mbs = new_system()
    model = build_track(mbs, track, gravity_m_s2=0.0, loss_factor_frequency_hz=None)
    mbs.Assemble()
    model.read_indices(mbs)
    settings = exu.SimulationSettings()
    settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    mass, stiffness, damping = mbs.ComputeLinearizedSystem(settings)
    keep = model.vertical_indices()
    pick = np.ix_(keep, keep)
    n_nodes = len(model.rail_nodes)
    rail_dof = np.arange(2 * n_nodes).reshape(n_nodes, 2)
    present = np.array([n is not None for n in model.sleeper_nodes])
    sleeper_dof = np.where(present, 2 * n_nodes + np.cumsum(present) - 1, -1)
    support_dof = np.column_stack([rail_dof[model.support_rail_node, 0], sleeper_dof])
    return LinearisedTrack(mass[pick], stiffness[pick], damping[pick], model.node_x_m, rail_dof, support_dof)


def new_system():
    """A fresh Exudyn (SystemContainer, MainSystem) pair, with the renderer suppressed (headless).

    Returns
    -------
    tuple
        (exudyn.SystemContainer, exudyn.MainSystem).
    """
    import exudyn as exu
    ui = getattr(getattr(exu, "special", None), "userInterface", None)
    if ui is not None:
        ui.suppressRenderer = True
        ui.suppressSolutionViewer = True
    container = exu.SystemContainer()
    return container, container.AddSystem()
