"""How a pass-by is drawn in Exudyn: the vehicle's bodies, the rail-head profile, and the replay.

The bodies do not move in x inside Exudyn: the vehicle's travel x0 + v t lives
in the contact.  Each body is therefore drawn by a ground object whose
graphics user function puts the body's shape where the body is on the track,
at x0 + x_body + v t, read from the visualization state (time and the body's
node coordinates), so that Exudyn's renderer and SolutionViewer show the
vehicle running along the rail.

The bodies themselves are built by :mod:`urva_exudyn.vehicle_build`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .track import RAIL_TOP_M, hermite_shape
from .vehicle_data import Vehicle
from .vehicle_build import VehicleHandles

__all__ = ["BodyShape", "PassByGraphics", "add_passby_graphics", "prepare_replay"]

_WHEEL_COLOUR = [0.25, 0.25, 0.3, 1.0]
_HUB_COLOUR = [0.85, 0.45, 0.1, 1.0]
_FRAME_COLOUR = [0.2, 0.45, 0.75, 1.0]
_CAR_COLOUR = [0.75, 0.8, 0.85, 1.0]
_RAIL_HEAD_COLOUR = [0.9, 0.1, 0.1, 1.0]


@dataclass(frozen=True)
class BodyShape:
    """How one body is drawn, in its drawing frame (origin at the body's x and nominal height).

    Attributes
    ----------
    body : str
        The body's name.
    kind : str
        ``"disc"`` or ``"box"``.
    size_m : tuple of float
        (radius,) of a disc or (length, height) of a box (m).
    x_offset_m : float
        Centre of the shape from the body's x (m).
    height_m : float
        Nominal height of the origin above the rail axis y = 0 (m).
    z_m : (float, float)
        Front and back of the solid across the view (m).
    colour : (float, float, float, float)
        RGBA, each 0-1.
    """

    body: str
    kind: str
    size_m: tuple[float, ...]
    x_offset_m: float
    height_m: float
    z_m: tuple[float, float]
    colour: tuple[float, float, float, float]


def _body_shapes(vehicle: Vehicle, default_wheel_radius_m: float) -> dict[str, BodyShape]:
    """The drawing of every body: wheels as discs, the other bodies as boxes.

    * contact bodies: a disc of the wheel radius standing on the rail head
      (centre ``RAIL_TOP_M + R`` above the rail axis);
    * a mass point at a wheel's x (a wheel centre on a resilient tyre, a motor):
      a smaller disc (0.6 R) in front of that wheel, same centre;
    * rigid bodies (a bogie frame): a box over the x range of their connectors
      plus 0.3 m, at axle height;
    * other mass points (the car): boxes 1.0 m high above the axles, over the
      vehicle's x range plus 0.5 m, stacked when there are several.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (bodies, connectors).
    default_wheel_radius_m : float
        Radius (m) of a contact body that gives none (the scenario's ``conditions.wheel_radius_m``).

    Returns
    -------
    dict
        Body name -> :class:`BodyShape`.
    """
    wheels = {b.name: b.wheel_radius_m or default_wheel_radius_m for b in vehicle.contact_bodies}
    axle = RAIL_TOP_M + max(wheels.values())
    xs = [b.x_m for b in vehicle.bodies] + [c.x_m for c in vehicle.connectors]
    span = (min(xs) - 0.5, max(xs) + 0.5)
    shapes, stacked = {}, 0
    for body in vehicle.bodies:
        if body.name in wheels:
            r = wheels[body.name]
            shapes[body.name] = BodyShape(body.name, "disc", (r,), 0.0, RAIL_TOP_M + r, (-0.06, -0.16), _WHEEL_COLOUR)
            continue
        under = [c for c in vehicle.contact_bodies if abs(c.x_m - body.x_m) < 1e-9]
        if under and not body.is_rigid:
            r = wheels[under[0].name]
            shapes[body.name] = BodyShape(body.name, "disc", (0.6 * r,), 0.0, RAIL_TOP_M + r, (-0.03, -0.06),
                                          _HUB_COLOUR)
        elif body.is_rigid:
            ends = [c.x_m for c in vehicle.connectors if body.name in c.bodies] or [body.x_m]
            lo, hi = min(ends) - 0.3, max(ends) + 0.3
            shapes[body.name] = BodyShape(body.name, "box", (hi - lo, 0.3), 0.5 * (lo + hi) - body.x_m, axle,
                                          (-0.2, -0.4), _FRAME_COLOUR)
        else:
            height = axle + 0.45 + 0.5 + 1.2 * stacked
            stacked += 1
            shapes[body.name] = BodyShape(body.name, "box", (span[1] - span[0], 1.0),
                                          0.5 * (span[0] + span[1]) - body.x_m, height, (-0.5, -1.0), _CAR_COLOUR)
    return shapes


def _shape_graphics(shape: BodyShape) -> list:
    """exudyn.graphics data of a shape, in its drawing frame."""
    import exudyn.graphics as gr
    front, back = shape.z_m
    if shape.kind == "disc":
        return [gr.Cylinder(pAxis=[shape.x_offset_m, 0.0, back], vAxis=[0.0, 0.0, front - back],
                            radius=shape.size_m[0], color=list(shape.colour), nTiles=32)]
    length, height = shape.size_m
    return [gr.Brick(centerPoint=[shape.x_offset_m, 0.0, 0.5 * (front + back)],
                     size=[length, height, front - back], color=list(shape.colour))]


@dataclass
class PassByGraphics:
    """The drawing of a pass-by model: one graphics object per body and the rail head (mutable view state).

    ``scale`` multiplies the rail-head profile (the step) as drawn; it is the
    factor by which a replay multiplies the solution's coordinates
    (:func:`prepare_replay`).  ``reference`` holds the drawn static position
    (vertical, pitch) of every body once a replay has set it: bodies that do
    not touch the rail are then drawn at their nominal height, moved with the
    line through the wheels' drawn static sag plus their motion about their
    own static position, so that the static compression of a suspension (cm)
    is not exaggerated with the rail deflection (mm).

    Attributes
    ----------
    x_start_m : float
        Position of the vehicle reference at t = 0 (m).
    speed_m_s : float
        Travel speed (m/s).
    shapes : dict of str to BodyShape
        How each body is drawn.
    body_objects : dict of str to int
        Body name -> the ObjectGround that draws it.
    rail_head_object : int or None
        The ObjectGround that draws the rail-head profile; None on a smooth rail.
    contact_bodies, rigid_bodies : tuple of str
        Names of the contact bodies and of the rigid bodies.
    body_x_m : dict of str to float
        Body name -> its x relative to the vehicle reference (m).
    scale : float
        Drawing scale of the displacements and of the rail-head profile,
        dimensionless.
    reference : dict of str to (float, float) or None
        Body name -> drawn static (vertical (m), pitch (rad)); None until a
        replay sets it.
    errors : list of Exception
        Errors raised inside the graphics functions (see :meth:`guarded`).
    """

    x_start_m: float
    speed_m_s: float
    shapes: dict
    body_objects: dict                 # body name -> ObjectGround number that draws it
    rail_head_object: int | None = None
    contact_bodies: tuple[str, ...] = ()
    rigid_bodies: tuple[str, ...] = ()
    body_x_m: dict = field(default_factory=dict)
    scale: float = 1.0
    reference: dict | None = None      # body name -> (vertical, pitch) of the drawn static state
    errors: list = field(default_factory=list)

    def guarded(self, function):
        """A graphics user function that draws nothing and keeps the error instead of raising.

        An exception raised inside a graphics user function during a window-less
        render makes Exudyn 1.13.6 hang; the renderer's callers check ``errors``.

        Parameters
        ----------
        function : callable
            A graphics user function ``function(mbs, item) -> list`` of
            exudyn.graphics data.

        Returns
        -------
        callable
            The same function, returning ``[]`` and appending the exception to
            :attr:`errors` when it raises.
        """
        def draw(mbs, item):
            try:
                return function(mbs, item)
            except Exception as exc:   # noqa: BLE001 - reported through self.errors
                self.errors.append(exc)
                return []
        return draw

    def drawn_pose(self, name: str, vertical: float, pitch: float) -> tuple[float, float]:
        """(vertical, pitch) at which body ``name`` is drawn, from its (drawn) coordinates.

        A contact body, or any body before a replay has set :attr:`reference`,
        is drawn at its coordinates; any other body at the line through the
        contact bodies' drawn static sag at its x, plus its motion about its
        own drawn static position (a mass point does not pitch with that line).

        Parameters
        ----------
        name : str
            The body's name.
        vertical : float
            Its vertical coordinate as drawn (m, x the drawing scale).
        pitch : float
            Its pitch as drawn (rad, x the drawing scale).

        Returns
        -------
        (float, float)
            The drawn vertical offset from its nominal height (m) and pitch (rad).
        """
        if self.reference is None or name in self.contact_bodies:
            return vertical, pitch
        y0, p0 = self.reference[name]
        sag, slope = self._wheel_line(self.body_x_m[name])
        if name not in self.rigid_bodies:   # a mass point does not pitch
            slope = 0.0
        return sag + vertical - y0, slope + pitch - p0

    def _wheel_line(self, x_m: float) -> tuple[float, float]:
        x = np.array([self.body_x_m[n] for n in self.contact_bodies])
        y = np.array([self.reference[n][0] for n in self.contact_bodies])
        if len(x) < 2 or np.ptp(x) == 0:
            return float(np.mean(y)), 0.0
        slope, offset = np.polyfit(x, y, 1)
        return float(offset + slope * x_m), float(slope)


def add_passby_graphics(mbs, handles: VehicleHandles, vehicle: Vehicle, track_model, profile, *,
                        x_start_m: float, speed_m_s: float, wheel_radius_m: float,
                        x_range_m: tuple[float, float]) -> PassByGraphics:
    """Add the drawing of a pass-by: every body at x0 + x_body + v t, and the rail-head profile.

    Call before ``mbs.Assemble()``.  Each body gets an ``ObjectGround`` whose
    ``graphicsDataUserFunction`` draws the body's :class:`BodyShape` at its place:
    x = ``x_start_m`` + x_body + ``speed_m_s`` * t (t of the visualization
    state), y = the shape's nominal height + the body's vertical coordinate,
    turned by its pitch (see :meth:`PassByGraphics.drawn_pose`).  The rail-head
    profile (e.g. the step) over ``x_range_m`` is drawn as a red strip on the
    rail head, following the rail's deflection, ``scale`` times its height.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The system with the vehicle (``handles``) and the track (``track_model``).
    handles : VehicleHandles
        From :func:`build_vehicle`.
    vehicle : Vehicle
        The vehicle built (with the scenario's conditions).
    track_model : urva_exudyn.track.TrackModel
        The rail (node positions, nodes).
    profile : urva_exudyn.rail_profile.RailProfile
        Rail-head geometry (``height(x)``, ``breakpoints``), m.
    x_start_m : float
        Position of the vehicle reference at t = 0, m.
    speed_m_s : float
        Travel speed, m/s.
    wheel_radius_m : float
        Radius of contact bodies that give none, m.
    x_range_m : (float, float)
        Part of the rail the wheels run over, m (where the rail head is drawn).

    Returns
    -------
    PassByGraphics
        Object numbers and the (mutable) view state.
    """
    import exudyn as exu
    from exudyn.itemInterface import ObjectGround, VObjectGround

    shapes = _body_shapes(vehicle, wheel_radius_m)
    graphics = PassByGraphics(x_start_m=x_start_m, speed_m_s=speed_m_s, shapes=shapes, body_objects={},
                              contact_bodies=tuple(b.name for b in vehicle.contact_bodies),
                              rigid_bodies=tuple(b.name for b in vehicle.bodies if b.is_rigid),
                              body_x_m={b.name: b.x_m for b in vehicle.bodies})
    visual = exu.ConfigurationType.Visualization
    for body in vehicle.bodies:
        handle = handles.bodies[body.name]
        drawing = _shape_graphics(shapes[body.name])

        @graphics.guarded
        def draw(mbs_, item, body=body, handle=handle, drawing=drawing):
            import exudyn.graphics as gr
            t = mbs_.systemData.GetTime(visual)
            q = np.atleast_1d(mbs_.GetNodeOutput(handle.node, exu.OutputVariableType.Coordinates, visual))
            pitch = float(q[handle.pitch_coordinate]) if handle.pitch_coordinate is not None else 0.0
            vertical, pitch = graphics.drawn_pose(body.name, float(q[handle.vertical_coordinate]), pitch)
            position = [x_start_m + body.x_m + speed_m_s * t, shapes[body.name].height_m + vertical, 0.0]
            return [gr.Move(g, position, gr.RotationMatrixZ(pitch)) for g in drawing]

        mbs.SetObjectParameter(handle.object, "Vshow", False)   # drawn by its graphics object instead
        graphics.body_objects[body.name] = mbs.AddObject(ObjectGround(
            referencePosition=[0.0, 0.0, 0.0], visualization=VObjectGround(graphicsDataUserFunction=draw),
            name=f"{vehicle.name}_{body.name}_graphics"))
    graphics.rail_head_object = _add_rail_head_graphics(mbs, track_model, profile, x_range_m, graphics)
    return graphics


def _add_rail_head_graphics(mbs, track_model, profile, x_range_m, graphics: PassByGraphics) -> int | None:
    """A strip of the rail-head profile's height x ``graphics.scale`` on the deflected rail head (None: smooth)."""
    import exudyn as exu
    from exudyn.itemInterface import ObjectGround, VObjectGround

    lo, hi = max(x_range_m[0], track_model.node_x_m[0]), min(x_range_m[1], track_model.node_x_m[-1])
    x = np.unique(np.concatenate([np.linspace(lo, hi, int(np.ceil((hi - lo) / 0.005)) + 1),
                                  profile.breakpoints(lo, hi), profile.breakpoints(lo, hi) - 1e-9]))
    x = x[(x >= lo) & (x <= hi)]
    height = np.asarray(profile.height(x), dtype=float)
    keep = np.convolve(height != 0, [1, 1, 1], mode="same") > 0   # raised samples and their neighbours
    if not np.any(keep):
        return None
    raised = np.flatnonzero((height[1:] != 0) & (height[:-1] == 0)) + 1
    markers = x[raised] if len(raised) <= 10 else np.zeros(0)   # point at a step or joint, not at roughness
    x, height = x[keep], height[keep]
    element = np.clip(np.searchsorted(track_model.node_x_m, x, side="right") - 1, 0, len(track_model.elements) - 1)
    weights = hermite_shape(x, track_model.node_x_m[element], track_model.node_x_m[element + 1])
    nodes = np.unique(np.concatenate([element, element + 1]))
    visual = exu.ConfigurationType.Visualization
    # quads between consecutive samples that lie next to each other (not across a gap left out)
    joined = np.flatnonzero(np.diff(np.flatnonzero(keep)) == 1)
    colour = np.tile(_RAIL_HEAD_COLOUR, (2 * len(x), 1))
    normals = np.tile([0.0, 0.0, 1.0], (2 * len(x), 1))
    triangles = np.column_stack([2 * joined, 2 * joined + 2, 2 * joined + 3,
                                 2 * joined, 2 * joined + 3, 2 * joined + 1]).reshape(-1, 3)

    @graphics.guarded
    def draw(mbs_, item):
        q = {n: mbs_.GetNodeOutput(track_model.rail_nodes[n], exu.OutputVariableType.Coordinates, visual)
             for n in nodes}
        y = np.array([[q[e][1], q[e][3], q[e + 1][1], q[e + 1][3]] for e in element])
        base = RAIL_TOP_M + np.einsum("ij,ij->i", weights, y)
        points = np.column_stack([np.repeat(x, 2), np.column_stack([base, base + graphics.scale * height]).ravel(),
                                  np.full(2 * len(x), 0.01)])
        import exudyn.graphics as gr
        marks = [gr.Text(point=[float(xm), -0.5, 0.02], text="^ irregularity", color=_RAIL_HEAD_COLOUR) for xm in markers]
        return [{"type": "TriangleList", "points": points, "colors": colour, "normals": normals,
                 "triangles": triangles}, *marks]

    return mbs.AddObject(ObjectGround(referencePosition=[0.0, 0.0, 0.0],
                                      visualization=VObjectGround(graphicsDataUserFunction=draw),
                                      name="rail_head_graphics"))


def prepare_replay(mbs, handles: VehicleHandles, graphics: PassByGraphics, solution: dict, scale: float) -> dict:
    """A copy of ``solution`` (``exudyn.utilities.LoadSolutionFile``) with every coordinate x ``scale``, for viewing.

    The rail's and sleepers' deflections and the bodies' motions are then
    drawn ``scale`` times their size by Exudyn's own graphics (the rail band,
    the sleeper boxes) and by the bodies' graphics functions; the rail-head
    profile is drawn ``scale`` times its height; the bodies that do not touch
    the rail keep their static suspension compression unexaggerated (frame 0
    of the solution is the static equilibrium, see :class:`PassByGraphics`).
    Velocities and accelerations in the file are left as they are.  Call after
    ``mbs.Assemble()``; sets ``graphics.scale`` and ``graphics.reference``.

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The assembled pass-by system that wrote the solution.
    handles : VehicleHandles
        From :func:`build_vehicle`.
    graphics : PassByGraphics
        From :func:`add_passby_graphics` (changed in place).
    solution : dict
        From ``exudyn.utilities.LoadSolutionFile`` (times in s, coordinates in
        m and rad); its row 0 is taken as the static equilibrium.
    scale : float
        Drawing scale of the displacements, dimensionless.

    Returns
    -------
    dict
        A copy of ``solution`` with the coordinate columns x ``scale``.
    """
    n_coordinates = int(solution["columnsExported"][0])
    data = np.array(solution["data"], dtype=float, copy=True)
    data[:, 1:1 + n_coordinates] *= scale
    static = data[0, 1:1 + n_coordinates]
    graphics.reference = {name: (float(static[c.vertical]), 0.0 if c.pitch is None else float(static[c.pitch]))
                          for name, c in handles.coordinate_indices(mbs).items()}
    graphics.scale = float(scale)
    return dict(solution, data=data)
