"""Viewing and exports, headless: the solution file, the bodies' graphics, a rendered frame, the VTK series.

References the code did not produce: Exudyn's own reader of the solution file
(``LoadSolutionFile``) against the rail history recorded from the solver's
coordinates; the travel x0 + v t and the Hermite shape of the rail written out
by hand; a minimal XML/base64 parse of the VTK files written here (and VTK's
own reader through pyvista, when installed).
"""
from __future__ import annotations

import base64
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from urva_exudyn.export import rail_polyline, write_rail_vtk, write_surface_vtk
from urva_exudyn.viewer import render_frame, replay_model
from urva_exudyn.passby import build_passby, simulate
from urva_exudyn.soil.propagate import SurfaceMap
from urva_exudyn.track import hermite_shape


@pytest.fixture(scope="module")
def scenario(short_scenario):
    return short_scenario()


@pytest.fixture(scope="module")
def run_with_file(scenario, tmp_path_factory):
    path = tmp_path_factory.mktemp("export") / "passby.sol"
    return simulate(scenario, solution_file=path), path


def load_solution(path):
    from exudyn.utilities import LoadSolutionFile
    return LoadSolutionFile(str(path), verbose=False)


# -- the solution file ---------------------------------------------------------

def test_solution_file_reads_back_whole_with_the_rail_history_of_the_record(run_with_file, scenario):
    passby, path = run_with_file
    assert len(passby.info["segments"]) > 1          # coarse / fine / coarse: the file is joined from segments
    solution = load_solution(path)
    model = build_passby(scenario)
    n = model.mbs.systemData.ODE2Size()
    assert solution["columnsExported"][0] == n
    assert solution["data"].shape[1] == 1 + sum(solution["columnsExported"])
    t = solution["data"][:, 0]
    assert t[0] == 0.0 and t[-1] == pytest.approx(passby.time_s[-1], abs=1e-12)
    assert np.all(np.diff(t) > 0)                     # no repeated segment joins
    period = scenario.simulation.solution_period_s
    segments = len(passby.info["segments"])
    # a frame every period from each segment's start, plus the segments' ends
    assert len(t) <= int(np.ceil(t[-1] / period)) + 2 * segments
    assert len(t) >= int(t[-1] / period)
    # the rail history (read from the solver's coordinates while solving) is the file's rail, frame by frame
    rail = passby.rail
    np.testing.assert_array_equal(rail.time_s, t)
    vertical = model.track_model.rail_vertical_index
    np.testing.assert_array_equal(rail.deflection_m, solution["data"][:, 1 + vertical])
    np.testing.assert_array_equal(rail.slope, solution["data"][:, 1 + model.track_model.rail_slope_index])
    np.testing.assert_array_equal(rail.node_x_m, model.track_model.node_x_m)
    # frame 0 is the static equilibrium: the rail sags under the motor wheel by about F / k_track (80.5 kN / 49 MN/m = 1.6 mm; 1.8 mm with the other wheel)
    assert -3e-3 < rail.deflection_m[0].min() < -0.5e-3


# -- graphics --------------------------------------------------------------------

def _user_function(mbs, number):
    return mbs.GetObject(number)["VgraphicsDataUserFunction"]["function"]


def test_every_body_sleeper_and_the_rail_have_graphics(scenario):
    model = build_passby(scenario)
    mbs, graphics = model.mbs, model.graphics
    assert set(graphics.body_objects) == {b.name for b in model.vehicle.bodies}
    for name, number in graphics.body_objects.items():
        drawing = _user_function(mbs, number)(mbs, number)
        assert drawing and all(d["type"] == "TriangleList" for d in drawing), name
    for element in model.track_model.elements:
        assert mbs.GetObject(element)["VdrawHeight"] > 0
    sleeper_nodes = {int(n) for n in model.track_model.sleeper_nodes if n is not None}
    sleepers = [i for i in range(mbs.systemData.NumberOfObjects())
                if mbs.GetObject(i)["objectType"] == "Mass1D" and int(mbs.GetObject(i)["nodeNumber"]) in sleeper_nodes]
    assert len(sleepers) == sum(1 for s in model.geometry.track.supports if not s.missing)
    for number in sleepers:
        assert mbs.GetObject(number, addGraphicsData=True)["VgraphicsData"][0]["type"] == "TriangleList"
    assert graphics.rail_head_object is not None        # the default scenario has a step


def test_bodies_are_drawn_where_they_run_and_the_wheels_on_the_rail(scenario):
    """The wheel disc is centred at x0 + x_body + v t and R above the rail head, whatever time is shown."""
    import exudyn as exu
    model = build_passby(scenario)
    mbs, graphics = model.mbs, model.graphics
    speed = scenario.conditions.speed_m_s
    tyre = model.vehicle.body("tyre")
    radius = tyre.wheel_radius_m or scenario.conditions.wheel_radius_m
    number = graphics.body_objects["tyre"]
    for t in (0.0, 0.05):
        mbs.systemData.SetTime(t, exu.ConfigurationType.Visualization)
        points = np.asarray(_user_function(mbs, number)(mbs, number)[0]["points"]).reshape(-1, 3)
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        assert centre[0] == pytest.approx(model.geometry.x_reference_start_m + tyre.x_m + speed * t, abs=1e-6)
        assert centre[1] == pytest.approx(0.075 + radius, abs=1e-6)   # at rest at y = 0: on the rail head
        assert np.ptp(points[:, 0]) == pytest.approx(2 * radius, rel=1e-3)
    assert not graphics.errors


def test_replay_scales_the_coordinates_and_keeps_the_static_suspension_unexaggerated(run_with_file, scenario):
    passby, path = run_with_file
    model, solution = replay_model(scenario, path, scale=50.0)
    raw = load_solution(path)
    n = int(raw["columnsExported"][0])
    np.testing.assert_allclose(solution["data"][:, 1:1 + n], 50.0 * raw["data"][:, 1:1 + n])
    np.testing.assert_array_equal(solution["data"][:, 0], raw["data"][:, 0])
    graphics = model.graphics
    # at the static state the car is drawn at its nominal height plus the wheels' drawn sag at its x,
    # not at 50 x its ~8 cm static sag on the secondary suspension
    indices = model.handles.coordinate_indices(model.mbs)
    static = solution["data"][0, 1:1 + n]
    car_y, _ = graphics.drawn_pose("car", float(static[indices["car"].vertical]), 0.0)
    wheels = [float(static[indices[w].vertical]) for w in graphics.contact_bodies]
    assert min(wheels) - 1e-9 <= car_y <= max(wheels) + 1e-9
    assert abs(static[indices["car"].vertical]) > 50 * 0.05        # the exaggeration it avoids: > 2.5 m
    tyre_y, _ = graphics.drawn_pose("tyre", 0.123, 0.0)
    assert tyre_y == 0.123                                          # wheels: drawn as the (scaled) data say


def test_rendered_frames_show_the_wheel_moving_along(run_with_file, scenario, tmp_path):
    """Headless ray-traced frames: the wheels' pixels move right by v * dt (at the image's metres per pixel)."""
    _, path = run_with_file
    model, solution = replay_model(scenario, path)
    width_px, width_m = 800, 4.0
    def hub(image):   # the motor wheel's orange hub disc, as the ray tracer shades it
        image = image.astype(float)
        return (image[..., 0] > 200) & (image[..., 1] > 100) & (image[..., 1] < 190) & (image[..., 2] < 120)

    centres = []
    times = (0.02, 0.07)
    for k, t in enumerate(times):
        image = render_frame(model, solution, tmp_path / f"frame{k}.png", time_s=t, size_px=(width_px, 450),
                             width_m=width_m)
        assert (tmp_path / f"frame{k}.png").stat().st_size > 1000
        wheel = hub(image)
        assert wheel.sum() > 200
        centres.append(np.nonzero(wheel)[1].mean())
    # the view is centred on the vehicle: the wheels stay in place on the image ...
    assert abs(centres[1] - centres[0]) < 0.05 * width_px
    # ... while the whole-rail view shows them travelling
    image0 = render_frame(model, solution, tmp_path / "a.png", time_s=times[0], size_px=(width_px, 450))
    image1 = render_frame(model, solution, tmp_path / "b.png", time_s=times[1], size_px=(width_px, 450))
    shift = [np.nonzero(hub(i))[1].mean() for i in (image0, image1)]
    rail = model.track_model.node_x_m
    px_per_m = width_px / (1.05 * (rail[-1] - rail[0]))
    expected = scenario.conditions.speed_m_s * (times[1] - times[0]) * px_per_m
    assert shift[1] - shift[0] == pytest.approx(expected, rel=0.1)


# -- VTK ---------------------------------------------------------------------------

def read_array(element: ET.Element) -> np.ndarray:
    """A binary inline DataArray: base64 of [UInt64 byte count][little-endian values]."""
    raw = base64.b64decode(element.text.strip())
    size = int(np.frombuffer(raw[:8], "<u8")[0])
    kind = {"Float64": "<f8", "Int64": "<i8"}[element.get("type")]
    values = np.frombuffer(raw[8:8 + size], kind)
    assert len(raw) == 8 + size
    components = int(element.get("NumberOfComponents", "1"))
    return values.reshape(-1, components) if components > 1 else values


def read_collection(pvd):
    root = ET.parse(pvd).getroot()
    assert root.get("type") == "Collection"
    return [(float(d.get("timestep")), pvd.parent / d.get("file")) for d in root.iter("DataSet")]


def arrays_of(path, section: str) -> dict:
    root = ET.parse(path).getroot()
    return {a.get("Name"): read_array(a) for a in root.iter("DataArray")
            if a in list(root.find(f".//{section}"))}


def test_rail_vtk_holds_every_frame_with_the_record_s_deflection(run_with_file, tmp_path):
    passby, _ = run_with_file
    scale = 100.0
    pvd = write_rail_vtk(passby, tmp_path, scale=scale, points_per_element=4)
    frames = read_collection(pvd)
    rail = passby.rail
    assert len(frames) == len(rail.time_s)
    np.testing.assert_array_equal([t for t, _ in frames], rail.time_s)
    n_nodes = len(rail.node_x_m)
    n_points = 4 * (n_nodes - 1) + 1
    nodes = np.arange(0, n_points, 4)
    for k in (0, len(frames) // 2, len(frames) - 1):
        t, path = frames[k]
        root = ET.parse(path).getroot()
        assert root.get("type") == "PolyData"
        piece = root.find(".//Piece")
        assert int(piece.get("NumberOfPoints")) == n_points and int(piece.get("NumberOfLines")) == 1
        point_data = arrays_of(path, "PointData")
        assert set(point_data) == {"deflection_m", "displacement_m"}
        deflection = point_data["deflection_m"]
        np.testing.assert_array_equal(deflection[nodes], rail.deflection_m[k])      # the nodes: the record
        # half-way along element 3: the cubic Hermite shape of its nodes' deflections and slopes
        e = 3
        mid = 0.5 * (rail.node_x_m[e] + rail.node_x_m[e + 1])
        weights = hermite_shape(mid, rail.node_x_m[e], rail.node_x_m[e + 1])
        expected = weights @ [rail.deflection_m[k, e], rail.slope[k, e], rail.deflection_m[k, e + 1],
                              rail.slope[k, e + 1]]
        assert deflection[4 * e + 2] == pytest.approx(expected, abs=1e-15)
        np.testing.assert_array_equal(point_data["displacement_m"][:, 1], deflection)
        points = read_array(root.find(".//Points/DataArray"))
        np.testing.assert_allclose(points[nodes, 0], rail.node_x_m)
        np.testing.assert_allclose(points[:, 1], scale * deflection)
        lines = {a.get("Name"): read_array(a) for a in root.find(".//Lines")}
        np.testing.assert_array_equal(lines["connectivity"], np.arange(n_points))
        np.testing.assert_array_equal(lines["offsets"], [n_points])
        field_data = arrays_of(path, "FieldData")
        assert field_data["TimeValue"][0] == t and field_data["deflection_scale"][0] == scale


def _surface() -> SurfaceMap:
    x, y, t = np.linspace(0.0, 4.0, 5), np.linspace(-2.0, 2.0, 3), np.array([0.0, 0.01, 0.02, 0.03])
    shape = (len(t), len(y), len(x))
    displacement = np.arange(np.prod(shape), dtype=float).reshape(shape) * 1e-9
    velocity = -displacement * 10
    displacement[:, 1, 2] = np.nan   # a point inside a sleeper
    velocity[:, 1, 2] = np.nan
    return SurfaceMap(x, y, t, displacement, velocity, np.array([2.0]), 0.24, 2.6, "")


def test_surface_vtk_is_a_structured_grid_per_frame_with_both_fields(tmp_path):
    surface = _surface()
    pvd = write_surface_vtk(surface, tmp_path)
    frames = read_collection(pvd)
    np.testing.assert_array_equal([t for t, _ in frames], surface.time_s)
    for k, (t, path) in enumerate(frames):
        root = ET.parse(path).getroot()
        assert root.get("type") == "StructuredGrid"
        assert root.find("StructuredGrid").get("WholeExtent") == "0 4 0 2 0 0"
        points = read_array(root.find(".//Points/DataArray"))
        assert points.shape == (15, 3)
        data = arrays_of(path, "PointData")
        assert set(data) == {"displacement_m", "velocity_m_s"}
        # VTK order: x fastest, then y; NaN kept
        for i, j in ((0, 0), (3, 1), (4, 2)):
            p = j * 5 + i
            assert tuple(points[p]) == (surface.x_m[i], surface.y_m[j], 0.0)
            assert data["displacement_m"][p] == surface.displacement_m[k, j, i]
            assert data["velocity_m_s"][p] == surface.velocity_m_s[k, j, i]
        assert np.isnan(data["displacement_m"][1 * 5 + 2])
        assert arrays_of(path, "FieldData")["TimeValue"][0] == t


def test_pyvista_reads_the_series(run_with_file, tmp_path):
    """VTK's own readers (through pyvista, the [vtk] extra) open the files written without VTK."""
    pv = pytest.importorskip("pyvista")
    passby, _ = run_with_file
    rail_pvd = write_rail_vtk(passby, tmp_path, scale=100.0, points_per_element=2)
    surface = _surface()
    surface_pvd = write_surface_vtk(surface, tmp_path)
    reader = pv.get_reader(str(rail_pvd))
    assert len(reader.time_values) == len(passby.rail.time_s)
    reader.set_active_time_value(reader.time_values[-1])
    mesh = reader.read()[0]
    _, deflection = rail_polyline(passby.rail, 2)
    np.testing.assert_array_equal(mesh.point_data["deflection_m"], deflection[-1])
    assert mesh.n_lines == 1
    grid = pv.read(str(surface_pvd.parent / "ground_surface" / "surface_00002.vts"))
    assert grid.dimensions == (5, 3, 1)
    np.testing.assert_array_equal(grid.point_data["velocity_m_s"], surface.velocity_m_s[2].ravel())
