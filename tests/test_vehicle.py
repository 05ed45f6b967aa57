"""Vehicles as data (urva_exudyn.vehicle): loading, validation, static loads, Exudyn build.

References the code did not produce: the paper's appendix values, the moment
balance of the bogie by hand, the analytic load split of a rigid beam on three
springs, the analytic 2-DOF receptance, hand-built mass/stiffness matrices of
the bogie, and Exudyn's own static solver and linearisation.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import exudyn as exu
from exudyn.itemInterface import (MarkerNodeCoordinate, NodePointGround,
                                  ObjectConnectorCoordinateSpringDamper)

from urva_exudyn.errors import InputError
from urva_exudyn.vehicle import contact_receptance, static_contact_loads, static_solution, vehicle_matrices, with_conditions
from urva_exudyn.vehicle_file import load_vehicle
from urva_exudyn.vehicle_build import add_body_sensors, build_vehicle, read_body_signals
from urva_exudyn.builtin import builtin_dir

if hasattr(exu.special, "userInterface"):
    exu.special.userInterface.suppressRenderer = True
    exu.special.userInterface.suppressSolutionViewer = True

MODELS = builtin_dir()
BOGIE = MODELS / "t2000_bogie.toml"
TRAM = MODELS / "t2000_tram.toml"
G = 9.81

# Appendix of the paper (List of symbols), typed in independently of the model file.
MC, MB, IB, MM, MT, MD = 7580.0, 1800.0, 300.0, 1890.0, 80.0, 160.0
K2, D2, KM, DM, KD, DD, KT, DT = 96e4, 56250.0, 4.408e7, 18e3, 5.876e6, 6e3, 145e6, 3e3
LM, LD = 0.57, -1.13


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
MINIMAL = """\
name = "mini"

[[body]]
name = "box"
kind = "rigid"
mass_kg = 100.0
inertia_kg_m2 = 10.0
x_m = 0.0

[[body]]
name = "front"
kind = "mass"
mass_kg = 10.0
x_m = 1.0
contact = true

[[body]]
name = "rear"
kind = "mass"
mass_kg = 10.0
x_m = -1.0
contact = true

[[connector]]
name = "spring_front"
bodies = ["box", "front"]
stiffness_n_per_m = 1e6
damping_n_s_per_m = 1e3
x_m = 1.0

[[connector]]
name = "spring_rear"
bodies = ["box", "rear"]
stiffness_n_per_m = 1e6
damping_n_s_per_m = 1e3
x_m = -1.0
"""


def write(tmp_path: Path, text: str, name: str = "vehicle.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def static_settings():
    settings = exu.SimulationSettings()
    settings.staticSolver.newton.absoluteTolerance = 1e-3   # round-off with 1e9 N/m springs is ~1e-5 N
    settings.staticSolver.verboseMode = 0
    settings.solution.file.write = False
    settings.solution.sensors.active = False
    return settings


def build_on_ground_springs(vehicle, k_ground):
    """Test scaffolding: the vehicle on a linear spring to ground under each contact body."""
    system = exu.SystemContainer()
    mbs = system.AddSystem()
    handles = build_vehicle(mbs, vehicle)
    ground = mbs.AddNode(NodePointGround())
    ground_marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    springs = {c.body: mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
        markerNumbers=[ground_marker, c.marker_vertical], stiffness=k_ground)) for c in handles.contacts}
    mbs.Assemble()
    return system, mbs, handles, springs


def exudyn_vertical_matrices(mbs, handles):
    """Exudyn's linearised M, K, D restricted to the vertical and pitch coordinates (x is constrained)."""
    M, K, D = mbs.ComputeLinearizedSystem()
    coords = handles.coordinate_indices(mbs)
    index, labels = [], []
    for name, c in coords.items():
        index.append(c.vertical)
        labels.append((name, "vertical"))
        if c.pitch is not None:
            index.append(c.pitch)
            labels.append((name, "pitch"))
    ix = np.ix_(index, index)
    return labels, np.asarray(M)[ix], np.asarray(K)[ix], np.asarray(D)[ix]


# ---------------------------------------------------------------------------
# loading
# ---------------------------------------------------------------------------
def test_bogie_file_holds_the_appendix_values():
    v = load_vehicle(BOGIE)
    assert [b.name for b in v.bodies] == ["car", "bogie", "motor_wheel", "tyre", "driving_wheel"]
    masses = {b.name: b.mass_kg for b in v.bodies}
    assert masses == {"car": MC, "bogie": MB, "motor_wheel": MM, "tyre": MT, "driving_wheel": MD}
    assert v.body("bogie").kind == "rigid" and v.body("bogie").inertia_kg_m2 == IB
    assert v.body("car").kind == "mass"
    assert {b.name for b in v.contact_bodies} == {"tyre", "driving_wheel"}
    assert v.body("motor_wheel").x_m == LM and v.body("tyre").x_m == LM and v.body("driving_wheel").x_m == LD
    springs = {c.name: (c.upper, c.lower, c.stiffness_n_per_m, c.damping_n_s_per_m, c.x_m) for c in v.connectors}
    assert springs == {"secondary": ("car", "bogie", K2, D2, 0.0),
                       "primary_motor": ("bogie", "motor_wheel", KM, DM, LM),
                       "primary_driving": ("bogie", "driving_wheel", KD, DD, LD),
                       "resilient_tyre": ("motor_wheel", "tyre", KT, DT, LM)}
    assert v.tyre.connectors == ("resilient_tyre",)
    assert v.tyre.nominal_stiffness_n_per_m == 145e6 and v.tyre.resilient_stiffness_n_per_m == 13e6


def test_every_model_value_has_a_source_comment():
    for path in (BOGIE, TRAM):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            key = line.split("=")[0].strip()
            if key.endswith(("_kg", "_kg_m2", "_n_per_m", "_n_s_per_m", "radius_m")):
                assert "#" in line, f"{path.name}:{number} has no source comment: {line}"


def test_with_conditions_sets_tyre_stiffness_and_radius():
    v = load_vehicle(BOGIE)
    r = with_conditions(v, tyre_stiffness_n_per_m=v.tyre.resilient_stiffness_n_per_m, wheel_radius_m=0.30)
    assert r.connector("resilient_tyre").stiffness_n_per_m == 13e6
    assert r.connector("primary_motor").stiffness_n_per_m == KM          # others untouched
    assert all(b.wheel_radius_m == 0.30 for b in r.contact_bodies)
    assert v.connector("resilient_tyre").stiffness_n_per_m == KT          # the original is unchanged
    assert with_conditions(v) == v
    tram = with_conditions(load_vehicle(TRAM), tyre_stiffness_n_per_m=13e6)
    assert sorted(c.name for c in tram.connectors if c.stiffness_n_per_m == 13e6) == [
        "resilient_tyre_1", "resilient_tyre_2", "resilient_tyre_3"]


@pytest.mark.parametrize("kwargs", [dict(tyre_stiffness_n_per_m=0.0), dict(tyre_stiffness_n_per_m=-1e6),
                                    dict(wheel_radius_m=float("nan")), dict(wheel_radius_m="0.3")])
def test_with_conditions_rejects_bad_values(kwargs):
    with pytest.raises(InputError, match="conditions.*must be a finite number > 0"):
        with_conditions(load_vehicle(BOGIE), **kwargs)


def test_with_conditions_without_tyre_table(tmp_path):
    with pytest.raises(InputError, match=r"mini.*tyre_stiffness_n_per_m.*no \[tyre\] table"):
        with_conditions(load_vehicle(write(tmp_path, MINIMAL, "mini.toml")), tyre_stiffness_n_per_m=13e6)


# ---------------------------------------------------------------------------
# validation: each bad input gets one clear error naming file, field, value and what is allowed
# ---------------------------------------------------------------------------
BAD = {
    "unknown body in connector": (('bodies = ["box", "front"]', 'bodies = ["box", "frnt"]'),
                                  r"connector\[0\]\.bodies = \['box', 'frnt'\].*unknown body 'frnt' "
                                  r"\(bodies: box, front, rear\)"),
    "duplicate body": (('name = "rear"', 'name = "front"'), r"body\[2\]\.name = 'front'.*duplicate body name"),
    "duplicate connector": (('name = "spring_rear"', 'name = "spring_front"'),
                            r"connector\[1\]\.name = 'spring_front'.*duplicate connector name"),
    "zero mass": (("mass_kg = 10.0\nx_m = 1.0", "mass_kg = 0.0\nx_m = 1.0"), r"body\[1\]\.mass_kg = 0\.0.*must be > 0"),
    "negative mass": (("mass_kg = 100.0", "mass_kg = -100.0"), r"body\[0\]\.mass_kg = -100\.0.*must be > 0"),
    "zero stiffness": (("stiffness_n_per_m = 1e6\ndamping_n_s_per_m = 1e3\nx_m = -1.0",
                        "stiffness_n_per_m = 0\ndamping_n_s_per_m = 1e3\nx_m = -1.0"),
                       r"connector\[1\]\.stiffness_n_per_m = 0.*must be > 0"),
    "negative damping": (("damping_n_s_per_m = 1e3\nx_m = 1.0", "damping_n_s_per_m = -5.0\nx_m = 1.0"),
                         r"connector\[0\]\.damping_n_s_per_m = -5\.0.*must be >= 0"),
    "rigid without inertia": (("inertia_kg_m2 = 10.0\n", ""),
                              r"body\[0\]\.inertia_kg_m2.*required for kind = \"rigid\""),
    "zero inertia": (("inertia_kg_m2 = 10.0", "inertia_kg_m2 = 0.0"), r"body\[0\]\.inertia_kg_m2 = 0\.0.*> 0"),
    "inertia on a mass point": (("mass_kg = 10.0\nx_m = -1.0", "mass_kg = 10.0\ninertia_kg_m2 = 1.0\nx_m = -1.0"),
                                r"body\[2\]\.inertia_kg_m2 = 1\.0.*only allowed for kind = \"rigid\""),
    "unknown kind": (('kind = "rigid"', 'kind = "flexible"'), r"body\[0\]\.kind = 'flexible'.*one of mass, rigid"),
    "no contact body": (("contact = true", "contact = false"), r"vehicle\.toml: body: no body has contact = true"),
    "body not connected": (('bodies = ["box", "rear"]', 'bodies = ["box", "front"]'),
                           r"body\[2\]\.name = 'rear'.*not connected to anything"),
    "same body twice": (('bodies = ["box", "rear"]', 'bodies = ["rear", "rear"]'),
                        r"connector\[1\]\.bodies.*two different bodies"),
    "unknown key": (("x_m = 0.0", "x_m = 0.0\nstifness = 3"), r"body\[0\]\.stifness.*unknown key"),
    "radius on a non-contact body": (("inertia_kg_m2 = 10.0", "inertia_kg_m2 = 10.0\nwheel_radius_m = 0.3"),
                                     r"body\[0\]\.wheel_radius_m = 0\.3.*only allowed for a body with contact"),
    "mechanism": (("x_m = -1.0\n", "x_m = 1.0\n"),  # the rear spring moves onto the front one's x
                  r"vehicle\.toml: connector: the vehicle is a mechanism on a rigid rail: body 'box' can pitch about x = 1 m"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_validation_errors(tmp_path, case):
    (old, new), pattern = BAD[case]
    if case == "mechanism":  # the last x_m = -1.0 is spring_rear's attachment
        head, _, tail = MINIMAL.rpartition(old)
        text = head + new + tail
    else:
        assert old in MINIMAL, old
        text = MINIMAL.replace(old, new, 1 if case not in ("no contact body",) else -1)
    path = write(tmp_path, text)
    with pytest.raises(InputError, match=pattern) as info:
        load_vehicle(path)
    assert str(path) in str(info.value)


def test_minimal_file_is_valid(tmp_path):
    v = load_vehicle(write(tmp_path, MINIMAL))
    assert v.name == "mini" and len(v.bodies) == 3 and len(v.connectors) == 2


def test_bad_tyre_table(tmp_path):
    text = MINIMAL + '\n[tyre]\nconnectors = ["spring_middle"]\nnominal_stiffness_n_per_m = 1e6\n' \
                     'resilient_stiffness_n_per_m = 1e5\n'
    with pytest.raises(InputError, match=r"tyre\.connectors.*unknown connector 'spring_middle'"):
        load_vehicle(write(tmp_path, text))


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        load_vehicle(tmp_path / "nope.toml")
    with pytest.raises(InputError, match="not valid TOML"):
        load_vehicle(write(tmp_path, "[[body]\nname = 1"))


# ---------------------------------------------------------------------------
# static loads on a rigid rail, by hand
# ---------------------------------------------------------------------------
def test_bogie_static_loads_sum_to_weight_and_split_by_moment_balance():
    loads = static_contact_loads(load_vehicle(BOGIE), g=G)
    # Moment balance of the bogie about its centre: car and bogie weight at the centre, the motor wheel
    # and tyre at L_m hang directly on the tyre contact, the driving wheel at L_d on its own contact.
    on_centre = (MC + MB) * G
    motor = on_centre * (-LD) / (LM - LD) + (MM + MT) * G
    driving = on_centre * LM / (LM - LD) + MD * G
    assert loads["tyre"] == pytest.approx(motor, rel=1e-12)
    assert loads["driving_wheel"] == pytest.approx(driving, rel=1e-12)
    assert sum(loads.values()) == pytest.approx((MC + MB + MM + MT + MD) * G, rel=1e-12)
    # an independent build gave 80.5 kN and 32.4 kN
    assert round(loads["tyre"] / 1e3, 1) == 80.5 and round(loads["driving_wheel"] / 1e3, 1) == 32.4


def test_tram_static_loads_sum_to_weight_and_cars_split_by_moments():
    tram = load_vehicle(TRAM)
    loads = static_contact_loads(tram, g=G)
    assert set(loads) == {f"{w}_{i}" for w in ("tyre", "driving_wheel") for i in (1, 2, 3)}
    assert sum(loads.values()) == pytest.approx(tram.mass_kg * G, rel=1e-12)
    # each car rests on two bogie centres: half its weight on each (c.g. midway); the middle bogie gets two halves
    car = tram.body("car_a").mass_kg * G
    bogie_load = {1: car / 2 + MB * G, 2: car + MB * G, 3: car / 2 + MB * G}
    for i, on_centre in bogie_load.items():
        assert loads[f"tyre_{i}"] == pytest.approx(on_centre * 1.13 / 1.70 + (MM + MT) * G, rel=1e-12)
        assert loads[f"driving_wheel_{i}"] == pytest.approx(on_centre * 0.57 / 1.70 + MD * G, rel=1e-12)


def test_indeterminate_rigid_beam_on_three_springs(tmp_path):
    """A rigid car on three wheels (statically indeterminate): loads from the rigid-beam translation/rotation."""
    xs, e, k, m_car, m_w = (-2.0, 0.5, 3.0), 0.4, 2e6, 1000.0, 20.0
    text = f'[[body]]\nname = "car"\nkind = "rigid"\nmass_kg = {m_car}\ninertia_kg_m2 = 500.0\nx_m = {e}\n'
    for i, x in enumerate(xs):
        text += (f'[[body]]\nname = "w{i}"\nkind = "mass"\nmass_kg = {m_w}\nx_m = {x}\ncontact = true\n'
                 f'[[connector]]\nname = "s{i}"\nbodies = ["car", "w{i}"]\nstiffness_n_per_m = {k}\n'
                 f'damping_n_s_per_m = 0.0\nx_m = {x}\n')
    loads = static_contact_loads(load_vehicle(write(tmp_path, text)), g=G)
    # springs k (u + theta x_i) carry W = m_car g at x = e: sum = W, sum x_i F_i = W e (about x = 0)
    x = np.array(xs)
    W = m_car * G
    A = np.array([[len(x) * k, k * x.sum()], [k * x.sum(), k * (x**2).sum()]])
    u, theta = np.linalg.solve(A, [W, W * e])
    expected = k * (u + theta * x) + m_w * G
    assert [loads[f"w{i}"] for i in range(3)] == pytest.approx(expected.tolist(), rel=1e-12)


def test_static_solution_on_rigid_rail_and_bad_support():
    v = load_vehicle(BOGIE)
    rigid = static_solution(v, g=G)
    assert rigid.vertical_m["tyre"] == 0.0 and rigid.vertical_m["driving_wheel"] == 0.0
    # the car sinks by its weight over k2 plus the bogie centre's sag: car spring carries m_c g exactly
    assert (rigid.vertical_m["bogie"] - rigid.vertical_m["car"]) * K2 == pytest.approx(MC * G, rel=1e-12)
    pressed = static_solution(v, g=G, support_stiffness_n_per_m=1e9)
    assert -pressed.vertical_m["tyre"] * 1e9 == pytest.approx(pressed.loads_n["tyre"], rel=1e-12)
    with pytest.raises(InputError, match="support_stiffness_n_per_m"):
        static_solution(v, support_stiffness_n_per_m=0.0)


def test_support_stiffness_tends_to_the_rigid_rail():
    v = load_vehicle(TRAM)
    rigid = static_contact_loads(v)
    soft = static_contact_loads(v, support_stiffness_n_per_m=1e9)
    assert sum(soft.values()) == pytest.approx(sum(rigid.values()), rel=1e-12)
    for name in rigid:   # this tram is statically determinate: the support stiffness does not matter
        assert soft[name] == pytest.approx(rigid[name], rel=1e-9)


# ---------------------------------------------------------------------------
# Exudyn build
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("path", [BOGIE, TRAM], ids=["bogie", "tram"])
def test_exudyn_static_solve_gives_the_contact_loads(path):
    vehicle = load_vehicle(path)
    k_ground = 1e9
    _, mbs, handles, springs = build_on_ground_springs(vehicle, k_ground)
    mbs.SolveStatic(static_settings())
    expected = static_contact_loads(vehicle, g=G, support_stiffness_n_per_m=k_ground)
    coords = handles.coordinate_indices(mbs)
    q = mbs.systemData.GetODE2Coordinates()
    for body, spring in springs.items():
        force = -mbs.GetObjectOutput(spring, exu.OutputVariableType.Force)   # compression positive
        assert force == pytest.approx(expected[body], rel=1e-9)
        assert -k_ground * q[coords[body].vertical] == pytest.approx(expected[body], rel=1e-9)
    assert sum(-mbs.GetObjectOutput(s, exu.OutputVariableType.Force) for s in springs.values()) == \
        pytest.approx(vehicle.mass_kg * G, rel=1e-9)
    # every body's displacement and pitch agree with the numpy statics; the held x stay at zero
    solution = static_solution(vehicle, g=G, support_stiffness_n_per_m=k_ground)
    values = handles.initial_values(mbs, solution)
    assert len(values) == len(vehicle_matrices(vehicle).dofs)
    # Exudyn's connectors are geometrically exact (offsets turn by sin/cos phi), the numpy model is linear:
    # they differ by O(phi^2) relative (phi^2/6 = 1.2e-8 for the bogie's 2.7e-4 rad)
    phi_max = max(abs(p) for p in solution.pitch_rad.values())
    for index, value in values.items():
        assert q[index] == pytest.approx(value, rel=max(phi_max**2, 1e-12), abs=1e-15)
    held = [c.longitudinal for c in coords.values() if c.longitudinal is not None]
    assert len(held) == sum(b.is_rigid for b in vehicle.bodies) and np.all(q[held] == 0.0)


def test_exudyn_linearisation_matches_vehicle_matrices():
    """The Exudyn build and the numpy model of the free vehicle are two independent implementations."""
    for path in (BOGIE, TRAM):
        vehicle = load_vehicle(path)
        system = exu.SystemContainer()
        mbs = system.AddSystem()
        handles = build_vehicle(mbs, vehicle)
        mbs.Assemble()
        labels, M, K, D = exudyn_vertical_matrices(mbs, handles)
        ours = vehicle_matrices(vehicle)
        order = [ours.dofs.index(label) for label in labels]
        ix = np.ix_(order, order)
        np.testing.assert_allclose(M, ours.M[ix], rtol=1e-12, atol=0)
        np.testing.assert_allclose(K, ours.K[ix], rtol=1e-10, atol=1e-6)
        np.testing.assert_allclose(D, ours.D[ix], rtol=1e-10, atol=1e-9)


def test_bogie_eigenfrequencies_on_rigid_ground_against_hand_built_matrices():
    vehicle = load_vehicle(BOGIE)
    system = exu.SystemContainer()
    mbs = system.AddSystem()
    handles = build_vehicle(mbs, vehicle)
    mbs.Assemble()
    labels, M, K, _ = exudyn_vertical_matrices(mbs, handles)
    keep = [i for i, (name, dof) in enumerate(labels) if name not in ("tyre", "driving_wheel")]  # rigid ground
    order = [labels.index(x) for x in [("car", "vertical"), ("bogie", "vertical"), ("bogie", "pitch"),
                                        ("motor_wheel", "vertical")]]
    assert sorted(order) == sorted(keep)
    ix = np.ix_(order, order)
    from scipy.linalg import eigh
    f_exudyn = np.sqrt(eigh(K[ix], M[ix], eigvals_only=True)) / (2 * np.pi)
    # hand-built: q = [y_c, y_b, phi_b, y_m], tyre and driving wheel held at zero
    M_hand = np.diag([MC, MB, IB, MM])
    K_hand = np.array([
        [K2, -K2, 0.0, 0.0],
        [-K2, K2 + KM + KD, KM * LM + KD * LD, -KM],
        [0.0, KM * LM + KD * LD, KM * LM**2 + KD * LD**2, -KM * LM],
        [0.0, -KM, -KM * LM, KM + KT]])
    f_hand = np.sqrt(eigh(K_hand, M_hand, eigvals_only=True)) / (2 * np.pi)
    np.testing.assert_allclose(f_exudyn, f_hand, rtol=1e-9)
    # car bounce: primary suspensions ~40x stiffer than k2, so close to (and below) sqrt(k2/mc)/2pi = 1.79 Hz,
    # and above the value with the primary suspension in series taken as a rigid-pitch-free bound
    f_car = math.sqrt(K2 / MC) / (2 * math.pi)
    k_series = 1 / (1 / K2 + 1 / (KM * KT / (KM + KT) + KD))
    assert math.sqrt(k_series / (MC + MB)) / (2 * math.pi) < f_exudyn[0] < f_car
    assert f_exudyn[0] == pytest.approx(f_car, rel=0.02)


def test_contact_receptance_of_a_two_mass_vehicle(tmp_path):
    """Analytic 2-DOF: wheel m1 (contact) under a mass m2 on (k, d); H11 = Z2 / (Z1 Z2 + Z1 Zk + Z2 Zk)-form."""
    m1, m2, k, d = 50.0, 500.0, 1e6, 2e3
    text = (f'[[body]]\nname = "top"\nkind = "mass"\nmass_kg = {m2}\nx_m = 0.0\n'
            f'[[body]]\nname = "wheel"\nkind = "mass"\nmass_kg = {m1}\nx_m = 0.0\ncontact = true\n'
            f'[[connector]]\nname = "s"\nbodies = ["top", "wheel"]\nstiffness_n_per_m = {k}\n'
            f'damping_n_s_per_m = {d}\nx_m = 0.0\n')
    f = np.array([1.0, 7.1, 50.0, 300.0])
    H = contact_receptance(load_vehicle(write(tmp_path, text)), f)
    w = 2 * np.pi * f
    kc = k + 1j * w * d
    # force F on the wheel: (kc - w^2 m1) y1 - kc y2 = F, -kc y1 + (kc - w^2 m2) y2 = 0
    expected = (kc - w**2 * m2) / ((kc - w**2 * m1) * (kc - w**2 * m2) - kc**2)
    np.testing.assert_allclose(H[:, 0, 0], expected, rtol=1e-12)
    with pytest.raises(InputError, match="frequencies_hz"):
        contact_receptance(load_vehicle(write(tmp_path, text)), [0.0, 1.0])


def test_sensors_at_rest_and_in_free_fall():
    """From the static equilibrium the vehicle stays at rest; without support every body falls at -g."""
    vehicle = load_vehicle(BOGIE)
    settings = static_settings()
    settings.timeIntegration.numberOfSteps = 50
    settings.timeIntegration.endTime = 0.01
    settings.timeIntegration.verboseMode = 0
    settings.timeIntegration.newton.absoluteTolerance = 1e-3
    settings.solution.sensors.active = True
    settings.solution.sensors.writePeriod = 2e-4

    _, mbs, handles, springs = build_on_ground_springs(vehicle, 1e9)
    sensors = add_body_sensors(mbs, handles)
    mbs.Assemble()
    mbs.SolveStatic(settings)
    q_static = np.array(mbs.systemData.GetODE2Coordinates())
    mbs.systemData.SetODE2Coordinates(q_static.tolist(), configuration=exu.ConfigurationType.Initial)
    mbs.SolveDynamic(settings)
    signals = read_body_signals(mbs, sensors)
    coords = handles.coordinate_indices(mbs)
    assert len(signals["car"].time_s) > 40
    for name, s in signals.items():
        assert np.allclose(s.displacement_m, q_static[coords[name].vertical], rtol=1e-9, atol=1e-12)
        assert np.max(np.abs(s.acceleration_m_s2)) < 1e-6
        assert np.max(np.abs(s.velocity_m_s)) < 1e-8
    assert signals["bogie"].pitch_rad is not None and signals["car"].pitch_rad is None

    system = exu.SystemContainer()
    mbs = system.AddSystem()
    handles = build_vehicle(mbs, vehicle)
    sensors = add_body_sensors(mbs, handles)
    mbs.Assemble()
    mbs.SolveDynamic(settings)
    signals = read_body_signals(mbs, sensors)
    for name, s in signals.items():
        np.testing.assert_allclose(s.acceleration_m_s2[1:], -G, rtol=1e-9)
        np.testing.assert_allclose(s.displacement_m, -0.5 * G * s.time_s**2, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(signals["bogie"].pitch_rad, 0.0, atol=1e-14)


def test_handles_expose_contacts_and_connectors():
    vehicle = load_vehicle(BOGIE)
    system = exu.SystemContainer()
    mbs = system.AddSystem()
    handles = build_vehicle(mbs, vehicle)
    mbs.Assemble()
    assert [c.body for c in handles.contacts] == ["tyre", "driving_wheel"]
    assert [c.x_m for c in handles.contacts] == [LM, LD]
    assert [c.wheel_radius_m for c in handles.contacts] == [0.34, 0.34]
    assert set(handles.connectors) == {"secondary", "primary_motor", "primary_driving", "resilient_tyre"}
    coords = handles.coordinate_indices(mbs)
    indices = [c.vertical for c in coords.values()] + [coords["bogie"].pitch]
    assert len(set(indices)) == len(indices) and coords["car"].pitch is None
    assert mbs.systemData.ODE2Size() == 5 + 2     # four mass points, one rigid body (x, y, phi)
