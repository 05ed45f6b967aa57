"""Reading a vehicle file (TOML) into a :class:`~urva_exudyn.vehicle_data.Vehicle`, with its checks.

A vehicle file holds these tables (SI units):

``[[body]]``
    ``name``, ``kind`` = ``"mass"`` (vertical-only mass point) or ``"rigid"``
    (vertical motion and pitch), ``mass_kg``, ``inertia_kg_m2`` (rigid only,
    about the centre of mass), ``x_m`` (longitudinal position of the centre of
    mass relative to the vehicle reference point, positive forward = +x, the
    direction of travel for a positive speed), ``contact = true`` for the
    bodies that touch the rail, with an optional ``wheel_radius_m``.
``[[connector]]``
    ``name``, ``bodies = [upper, lower]``, ``stiffness_n_per_m``,
    ``damping_n_s_per_m``, ``x_m`` (longitudinal attachment position relative
    to the vehicle reference).  A linear vertical spring-damper; on a rigid
    body it attaches at ``x_m - body.x_m`` from the centre, so it acts on the
    pitch.
``[tyre]``
    ``connectors`` (names of the resilient-tyre connectors),
    ``nominal_stiffness_n_per_m`` and ``resilient_stiffness_n_per_m`` (the
    paper's k_t = 145 MN/m (appendix) and 13 MN/m (section 4)).

Every value is checked on reading (an error names the file, the line and
the field), and so is the whole: every body connected, and no mechanism on
a rigid rail (the vehicle's stiffness matrix, :func:`urva_exudyn.vehicle.vehicle_matrices`).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .tomlio import Table
from .vehicle import vehicle_matrices
from .vehicle_data import Body, Connector, Tyre, Vehicle

__all__ = ["load_vehicle", "vehicle_from_table"]

_BODY_KINDS = ("mass", "rigid")


# ---------------------------------------------------------------------------
# Loading and validation
# ---------------------------------------------------------------------------
def load_vehicle(path: str | Path) -> Vehicle:
    """Read and check a vehicle TOML file (see the module docstring for the format).

    Parameters
    ----------
    path : str or pathlib.Path
        The vehicle TOML file.

    Returns
    -------
    Vehicle
        The checked vehicle.

    Raises
    ------
    InputError
        When the file cannot be read or parsed, or fails a check of
        :func:`vehicle_from_table`.
    """
    return vehicle_from_table(Table.from_file(path))


def vehicle_from_table(table: Table) -> Vehicle:
    """Build a checked :class:`Vehicle` from a :class:`~urva_exudyn.tomlio.Table`.

    Parameters
    ----------
    table : urva_exudyn.tomlio.Table
        The vehicle's root table (``name``, ``description``, ``[[body]]``,
        ``[[connector]]``, ``[tyre]``; see the module docstring for the keys
        and their units).

    Returns
    -------
    Vehicle
        The checked vehicle; its ``source`` is the table's file.

    Raises
    ------
    InputError
        Naming file, field, value and what is allowed, for unknown keys,
        duplicate names, non-positive masses, inertias or stiffnesses,
        negative damping, a rigid body without inertia (or a mass point with
        one), a wheel radius on a body without contact, a connector to an
        unknown body (or twice the same body), a ``[tyre]`` naming an unknown
        connector, a vehicle without contact body, a body not connected to
        anything, and a vehicle that is a mechanism on a rigid rail (a
        coordinate that no connector holds).
    """
    default_name = Path(table.source).stem if table.source else "vehicle"
    name = table.string("name", default_name)
    table.string("description", "")
    body_tables = table.tables("body")
    connector_tables = table.tables("connector")
    tyre_table = table.table("tyre") if table.has("tyre") else None
    table.finish()

    if not body_tables:
        raise table.error("body", "at least one [[body]] is required")
    bodies: list[Body] = []
    seen: dict[str, int] = {}
    for t in body_tables:
        body = _body_from_table(t)
        if body.name in seen:
            raise t.error("name", f"duplicate body name (already used by {t.path.split('[')[0]}[{seen[body.name]}])",
                          body.name)
        seen[body.name] = len(bodies)
        bodies.append(body)
    if not any(b.contact for b in bodies):
        raise table.error("body", "no body has contact = true; at least one body (a wheel or tyre) "
                                  "must touch the rail")

    connectors: list[Connector] = []
    seen_c: dict[str, int] = {}
    names = [b.name for b in bodies]
    for t in connector_tables:
        connector = _connector_from_table(t, names)
        if connector.name in seen_c:
            raise t.error("name", f"duplicate connector name (already used by connector[{seen_c[connector.name]}])",
                          connector.name)
        seen_c[connector.name] = len(connectors)
        connectors.append(connector)

    connected = {n for c in connectors for n in c.bodies}
    for t, body in zip(body_tables, bodies):
        if body.name not in connected:
            raise t.error("name", "body is not connected to anything: every body needs at least one "
                                  "[[connector]] naming it in bodies", body.name)

    tyre = _tyre_from_table(tyre_table, connectors) if tyre_table is not None else None
    vehicle = Vehicle(name=name, bodies=tuple(bodies), connectors=tuple(connectors), tyre=tyre,
                      source=table.source)
    _check_not_a_mechanism(vehicle, table)
    return vehicle


def _body_from_table(t: Table) -> Body:
    name = t.string("name")
    if not name:
        raise t.error("name", "must be a non-empty string", name)
    kind = t.string("kind", choices=_BODY_KINDS)
    mass = t.positive("mass_kg")
    x = t.number("x_m")
    contact = t.boolean("contact", False)
    inertia = None
    if kind == "rigid":
        if not t.has("inertia_kg_m2"):
            raise t.error("inertia_kg_m2", "is required for kind = \"rigid\" (pitch inertia about the "
                                           "centre of mass, > 0 kg m^2)")
        inertia = t.positive("inertia_kg_m2")
    elif t.has("inertia_kg_m2"):
        raise t.error("inertia_kg_m2", "is only allowed for kind = \"rigid\" (a \"mass\" body has no pitch)",
                      t.data["inertia_kg_m2"])
    radius = None
    if t.has("wheel_radius_m"):
        if not contact:
            raise t.error("wheel_radius_m", "is only allowed for a body with contact = true",
                          t.data["wheel_radius_m"])
        radius = t.positive("wheel_radius_m")
    t.finish()
    return Body(name=name, kind=kind, mass_kg=mass, x_m=x, inertia_kg_m2=inertia, contact=contact,
                wheel_radius_m=radius)


def _connector_from_table(t: Table, body_names: list[str]) -> Connector:
    name = t.string("name")
    if not name:
        raise t.error("name", "must be a non-empty string", name)
    pair = t.raw("bodies")
    if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(p, str) for p in pair)):
        raise t.error("bodies", "must be a list of two body names [upper, lower]", pair)
    for p in pair:
        if p not in body_names:
            raise t.error("bodies", f"unknown body {p!r} (bodies: {', '.join(body_names)})", pair)
    if pair[0] == pair[1]:
        raise t.error("bodies", "must name two different bodies", pair)
    stiffness = t.positive("stiffness_n_per_m")
    damping = t.nonnegative("damping_n_s_per_m")
    x = t.number("x_m")
    t.finish()
    return Connector(name=name, upper=pair[0], lower=pair[1], stiffness_n_per_m=stiffness,
                     damping_n_s_per_m=damping, x_m=x)


def _tyre_from_table(t: Table, connectors: list[Connector]) -> Tyre:
    names = t.raw("connectors")
    known = [c.name for c in connectors]
    if not (isinstance(names, list) and names and all(isinstance(n, str) for n in names)):
        raise t.error("connectors", "must be a non-empty list of connector names", names)
    for n in names:
        if n not in known:
            raise t.error("connectors", f"unknown connector {n!r} (connectors: {', '.join(known)})", names)
    if len(set(names)) != len(names):
        raise t.error("connectors", "names a connector twice", names)
    tyre = Tyre(connectors=tuple(names), nominal_stiffness_n_per_m=t.positive("nominal_stiffness_n_per_m"),
                resilient_stiffness_n_per_m=t.positive("resilient_stiffness_n_per_m"))
    t.finish()
    return tyre


def _check_not_a_mechanism(vehicle: Vehicle, table: Table) -> None:
    """On a rigid rail every free coordinate must be held by some connector (K_ff regular)."""
    m = vehicle_matrices(vehicle)
    free = ~m.contact_mask
    k_ff = m.K[np.ix_(free, free)]
    if k_ff.size == 0:
        return
    eigenvalues, vectors = np.linalg.eigh(k_ff)
    scale = max(float(np.abs(np.diag(m.K)).max()), 1.0)
    if eigenvalues[0] > 1e-9 * scale:
        return
    labels = [m.dofs[i] for i in np.flatnonzero(free)]
    mode = dict(zip(labels, vectors[:, 0]))
    name, _ = labels[int(np.argmax(np.abs(vectors[:, 0])))]
    body = vehicle.body(name)
    y, phi = mode.get((name, "vertical"), 0.0), mode.get((name, "pitch"), 0.0)
    if body.is_rigid and abs(phi) > 1e-9 * max(abs(y), 1e-300):
        motion = f"pitch about x = {body.x_m - y / phi:.6g} m"
    else:
        motion = "move vertically"
    raise table.error("connector", f"the vehicle is a mechanism on a rigid rail: body {name!r} can {motion} "
                      "without deforming any connector (every body needs a path of connectors to the contact "
                      "bodies that holds its vertical motion, and a rigid body connectors at two different x_m)")
