"""VTK series of a pass-by for ParaView (plain numpy; the Exudyn viewer is :mod:`urva_exudyn.viewer`).

* :func:`write_rail_vtk` and :func:`write_surface_vtk` write time series of
  VTK XML files with a ``.pvd`` collection that ParaView opens as one
  animated data set: the rail's deflection (``PolyData``, a polyline) and the
  ground-surface motion of a :class:`urva_exudyn.soil.SurfaceMap`
  (``StructuredGrid``).  The writer is plain numpy (inline base64
  binary, little endian, UInt64 headers), so no VTK library is needed; NaN (grid points inside a sleeper) is kept as NaN.
"""
from __future__ import annotations

import base64
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["RAIL_POINTS_PER_ELEMENT", "rail_polyline", "write_rail_vtk", "write_surface_vtk"]

#: points drawn per rail element in the VTK polyline (the element's cubic Hermite shape)
RAIL_POINTS_PER_ELEMENT = 4


# ---------------------------------------------------------------------------
# VTK XML series
# ---------------------------------------------------------------------------

def _data_array(values: np.ndarray, name: str | None = None, components: int = 1) -> str:
    """A <DataArray> element, inline binary: base64 of [UInt64 byte count][little-endian data]."""
    values = np.ascontiguousarray(values)
    kind = {np.dtype("float64"): "Float64", np.dtype("int64"): "Int64"}[values.dtype]
    raw = values.astype(values.dtype.newbyteorder("<"), copy=False).tobytes()
    encoded = base64.b64encode(np.uint64(len(raw)).tobytes() + raw).decode("ascii")
    label = "" if name is None else f" Name={quoteattr(name)}"
    return (f'<DataArray type="{kind}"{label} NumberOfComponents="{components}" format="binary">'
            f"{encoded}</DataArray>")


def _field_data(time_s: float, extra: dict[str, float]) -> str:
    arrays = [_data_array(np.array([time_s], dtype=float), "TimeValue")]
    arrays += [_data_array(np.array([value], dtype=float), name) for name, value in extra.items()]
    return "<FieldData>" + "".join(arrays) + "</FieldData>"


def _vtk_file(kind: str, body: str) -> str:
    return (f'<?xml version="1.0"?>\n<VTKFile type="{kind}" version="1.0" byte_order="LittleEndian" '
            f'header_type="UInt64">\n{body}\n</VTKFile>\n')


def _write_collection(pvd_path: Path, times_s, files: list[Path]) -> None:
    entries = "".join(f'<DataSet timestep="{t!r}" group="" part="0" file={quoteattr(f.relative_to(pvd_path.parent).as_posix())}/>\n'
                      for t, f in zip(map(float, times_s), files))
    pvd_path.write_text(f'<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
                        f"<Collection>\n{entries}</Collection>\n</VTKFile>\n")


def rail_polyline(rail, points_per_element: int = RAIL_POINTS_PER_ELEMENT) -> tuple[np.ndarray, np.ndarray]:
    """(x, deflection) of the rail on a polyline through its nodes, the elements' Hermite shape in between.

    Each element between nodes x_i and x_i+1 is cut into ``points_per_element``
    equal segments; the deflection at a point is the element's cubic Hermite
    interpolation of the two nodes' deflections and slopes
    (:func:`urva_exudyn.track.hermite_shape`), so the polyline follows the
    beam's own shape rather than straight chords.

    Parameters
    ----------
    rail : urva_exudyn.passby.RailHistory
        Node positions ``node_x_m`` (m), deflections ``deflection_m`` (m, up
        positive) and slopes ``slope`` (dimensionless, dy/dx) per frame.
    points_per_element : int
        Segments per element, a count (1: the nodes only).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        x (m), shape (n_points,) with n_points = points_per_element *
        (n_nodes - 1) + 1, every node among the points; deflection (m, up
        positive, gravity included), shape (n_frames, n_points).
    """
    from .track import hermite_shape
    nodes = rail.node_x_m
    fraction = np.arange(points_per_element) / points_per_element
    x = np.append((nodes[:-1, None] + np.diff(nodes)[:, None] * fraction[None, :]).ravel(), nodes[-1])
    element = np.minimum(np.arange(len(x)) // points_per_element, len(nodes) - 2)
    weights = hermite_shape(x, nodes[element], nodes[element + 1])          # (n_points, 4)
    y, s = rail.deflection_m, rail.slope
    coefficients = np.stack([y[:, element], s[:, element], y[:, element + 1], s[:, element + 1]], axis=-1)
    return x, np.einsum("fpk,pk->fp", coefficients, weights)


def write_rail_vtk(passby, folder: str | Path, *, scale: float = 100.0,
                   points_per_element: int = RAIL_POINTS_PER_ELEMENT) -> Path:
    """The rail's deflection over time: ``rail_deflection.pvd`` and one ``.vtp`` polyline per frame.

    Points lie at (x, ``scale`` * deflection, 0), so that the deflection is
    seen as it is opened; point data ``deflection_m`` (the true vertical
    deflection, m, up positive, gravity included) and ``displacement_m``
    (the true displacement vector (0, w, 0), m); field data ``TimeValue`` (s)
    and ``deflection_scale``.  Frames are those of the solution file
    (``simulation.solution_period_s``).

    Parameters
    ----------
    passby : urva_exudyn.passby.PassBy
        With its rail history (``passby.rail``, a
        :class:`urva_exudyn.passby.RailHistory`).
    folder : str or pathlib.Path
        Folder written into (created); the frames go to ``rail_deflection/``.
    scale : float
        Vertical exaggeration of the point coordinates, dimensionless (the
        point data stay true to size, m).
    points_per_element : int
        Polyline segments per rail element, a count (see :func:`rail_polyline`).

    Returns
    -------
    pathlib.Path
        The ``.pvd`` collection, ``folder/rail_deflection.pvd``.

    Raises
    ------
    InputError
        When the pass-by has no rail history (``passby.rail`` is None).
    """
    from .errors import InputError
    if passby.rail is None:
        raise InputError("the pass-by has no rail history", field="passby.rail", value=None)
    folder = Path(folder)
    frames = folder / "rail_deflection"
    frames.mkdir(parents=True, exist_ok=True)
    x, deflection = rail_polyline(passby.rail, points_per_element)
    n = len(x)
    connectivity = _data_array(np.arange(n, dtype=np.int64), "connectivity")
    offsets = _data_array(np.array([n], dtype=np.int64), "offsets")
    files = []
    for k, (t, w) in enumerate(zip(passby.rail.time_s, deflection)):
        zeros = np.zeros(n)
        points = np.column_stack([x, scale * w, zeros]).ravel()
        vector = np.column_stack([zeros, w, zeros]).ravel()
        body = (f"<PolyData>\n{_field_data(t, {'deflection_scale': scale})}\n"
                f'<Piece NumberOfPoints="{n}" NumberOfVerts="0" NumberOfLines="1" NumberOfStrips="0" '
                f'NumberOfPolys="0">\n<PointData Scalars="deflection_m" Vectors="displacement_m">'
                f'{_data_array(w, "deflection_m")}{_data_array(vector, "displacement_m", 3)}</PointData>\n'
                f"<Points>{_data_array(points, None, 3)}</Points>\n"
                f"<Lines>{connectivity}{offsets}</Lines>\n</Piece>\n</PolyData>")
        path = frames / f"rail_{k:05d}.vtp"
        path.write_text(_vtk_file("PolyData", body))
        files.append(path)
    pvd = folder / "rail_deflection.pvd"
    _write_collection(pvd, passby.rail.time_s, files)
    return pvd


def write_surface_vtk(surface, folder: str | Path) -> Path:
    """The ground-surface motion over time: ``ground_surface.pvd`` and one ``.vts`` grid per frame.

    A structured grid of the map's points at z = 0 (x along the track, y
    across it, m), point data ``displacement_m`` and ``velocity_m_s``
    (vertical, up positive; NaN inside a sleeper), field data ``TimeValue`` (s).

    Parameters
    ----------
    surface : urva_exudyn.soil.SurfaceMap
        From :func:`urva_exudyn.soil.surface_map` (e.g.
        :func:`urva_exudyn.job.wave_field_map`): grid ``x_m``, ``y_m`` (m),
        frame times ``time_s`` (s), ``displacement_m`` (m) and
        ``velocity_m_s`` (m/s), each (n_frames, n_y, n_x).
    folder : str or pathlib.Path
        Folder written into (created); the frames go to ``ground_surface/``.

    Returns
    -------
    pathlib.Path
        The ``.pvd`` collection, ``folder/ground_surface.pvd``.
    """
    folder = Path(folder)
    frames = folder / "ground_surface"
    frames.mkdir(parents=True, exist_ok=True)
    nx, ny = len(surface.x_m), len(surface.y_m)
    gx, gy = np.meshgrid(surface.x_m, surface.y_m)              # (ny, nx): x runs fastest, as VTK wants
    points = _data_array(np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)]).ravel(), None, 3)
    extent = f"0 {nx - 1} 0 {ny - 1} 0 0"
    files = []
    for k, t in enumerate(surface.time_s):
        body = (f'<StructuredGrid WholeExtent="{extent}">\n{_field_data(t, {})}\n<Piece Extent="{extent}">\n'
                f'<PointData Scalars="velocity_m_s">{_data_array(surface.displacement_m[k].ravel(), "displacement_m")}'
                f'{_data_array(surface.velocity_m_s[k].ravel(), "velocity_m_s")}</PointData>\n'
                f"<Points>{points}</Points>\n</Piece>\n</StructuredGrid>")
        path = frames / f"surface_{k:05d}.vts"
        path.write_text(_vtk_file("StructuredGrid", body))
        files.append(path)
    pvd = folder / "ground_surface.pvd"
    _write_collection(pvd, surface.time_s, files)
    return pvd
