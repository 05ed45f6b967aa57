"""The track as data and in Exudyn, checked against analytic beam results and the paper's numbers."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from urva_exudyn.errors import InputError
from urva_exudyn.track_receptance import (default_frequencies_hz, linearise_track, receptance,
                                    static_stiffness_n_per_m)
from urva_exudyn.passby import dynamic_settings
from urva_exudyn.track import Rail, build_track, hermite_shape, load_track, new_system
from urva_exudyn.builtin import builtin_dir

MODELS = builtin_dir()
HAEREN = MODELS / "haeren_track.toml"


@pytest.fixture(scope="module")
def haeren():
    return load_track(HAEREN)


def write_variant(tmp_path, old: str, new: str, name="track.toml") -> Path:
    text = HAEREN.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


# -- data ---------------------------------------------------------------------

def test_haeren_values_are_the_papers(haeren):
    s = haeren.supports[0]
    assert (s.k_pad_n_per_m, s.c_pad_n_s_per_m, s.k_ballast_n_per_m, s.c_ballast_n_s_per_m) == (9e7, 3e4, 2.55e7, 4e4)
    assert s.sleeper_mass_kg == 45.42
    assert len(haeren.supports) == 20 and haeren.elements_per_bay == 2
    assert np.allclose(np.diff(haeren.positions_m), 0.72)
    assert haeren.rail.mass_per_length_kg_m == pytest.approx(7850 * 0.00638)
    with pytest.raises(dataclasses.FrozenInstanceError):
        haeren.elements_per_bay = 3


def test_analytic_pinned_pinned_frequency_of_the_rail():
    # f = (pi/L)^2 sqrt(EI/(rho A)) / (2 pi) = 874.8 Hz for the appendix's rail and L = 0.72 m 
    assert Rail().pinned_pinned_frequency_hz(0.72) == pytest.approx(874.8, abs=0.05)


def test_overrides_by_sleeper_index(tmp_path):
    path = write_variant(tmp_path, "# [[supports.override]]\n# index = 12\n# k_ballast_scale = 0.1",
                         "[[supports.override]]\nindex = 12\nk_ballast_scale = 0.1\n"
                         "[[supports.override]]\nindex = 3\nmissing = true\n"
                         "[[supports.override]]\nindex = 5\nk_pad_n_per_m = 1.5e8")
    track = load_track(path)
    assert track.supports[12].k_ballast_n_per_m == pytest.approx(2.55e6)
    assert track.supports[3].missing and not track.supports[4].missing
    assert track.supports[5].k_pad_n_per_m == 1.5e8
    assert track.supports[6].k_pad_n_per_m == 9e7


def test_any_layout_from_positions(tmp_path):
    path = write_variant(tmp_path, "count = 20 ", "positions_m = [0.0, 0.6, 1.3, 2.0, 2.6, 3.3] #")
    track = load_track(path)
    assert np.allclose(track.positions_m, [0.0, 0.6, 1.3, 2.0, 2.6, 3.3])
    nodes = track.node_positions_m()
    for x in track.positions_m:  # a node above every sleeper
        assert np.min(np.abs(nodes - x)) < 1e-12


@pytest.mark.parametrize("old,new,field", [
    ("k_pad_n_per_m = 9.0e7", "k_pad_n_per_m = -9.0e7", "supports.k_pad_n_per_m"),
    ("k_ballast_n_per_m = 2.55e7", "k_ballast_n_per_m = 0", "supports.k_ballast_n_per_m"),
    ("sleeper_mass_kg = 45.42", "sleeper_mass_kg = 0.0", "supports.sleeper_mass_kg"),
    ("spacing_m = 0.72", "spacing_m = -0.72", "supports.spacing_m"),
    ("density_kg_m3 = 7850.0", "density_kg_m3 = 7850.0\ndensityy = 1", "rail.densityy"),
    ("# [[supports.override]]\n# index = 12", "[[supports.override]]\nindex = 20", "supports.override[0].index"),
    ("c_pad_n_s_per_m = 3.0e4", "c_pad_n_s_per_m = \"soft\"", "supports.c_pad_n_s_per_m"),
])
def test_bad_track_files_name_file_field_and_rule(tmp_path, old, new, field):
    path = write_variant(tmp_path, old, new)
    with pytest.raises(InputError) as info:
        load_track(path)
    message = str(info.value)
    assert str(path) in message and field in message
    assert "line" in message
    assert any(word in message for word in ("must be", "unknown key", "no such sleeper"))


# -- Exudyn model and receptance ------------------------------------------------

def test_haeren_static_stiffness_and_first_mode(haeren):
    """Errata 10-11: 48.9 MN/m above a sleeper (not the paper's "order of 60") and a first mode near 71 Hz."""
    linear = linearise_track(haeren.with_sleeper_count(60))
    stiffness = static_stiffness_n_per_m(linear)
    assert stiffness == pytest.approx(48.9e6, rel=2e-3)
    # continuous beam on elastic foundation with the series pad-ballast stiffness smeared over L:
    # K = 2 k / beta, beta = (k / (4 EI))^(1/4) -> 48.7 MN/m
    k = haeren.supports[0].series_stiffness_n_per_m() / 0.72
    beta = (k / (4 * haeren.rail.bending_stiffness_n_m2)) ** 0.25
    assert stiffness == pytest.approx(2 * k / beta, rel=0.01)
    peaks = receptance(linear, default_frequencies_hz(10, 300)).peaks_hz()
    assert peaks[0] == pytest.approx(71.0, abs=1.0)


def test_receptance_tends_to_static_compliance(haeren):
    linear = linearise_track(haeren)
    low = receptance(linear, [0.01, 0.1])
    compliance = 1 / static_stiffness_n_per_m(linear)
    assert low.magnitude_m_per_n[0] == pytest.approx(compliance, rel=1e-6)
    assert abs(low.phase_rad[0]) < 1e-4


def test_pinned_pinned_frequency_on_stiff_supports(haeren):
    """Rail on near-rigid supports: the first bending pass band starts at the pinned-pinned frequency,
    so the lowest resonance of the mid-span receptance above 700 Hz is f_pp (the higher ones are the
    other modes of the band)."""
    stiff = dataclasses.replace(haeren.with_sleeper_count(40).scaled(
        k_pad_n_per_m=1e4, k_ballast_n_per_m=1e4, c_pad_n_s_per_m=1e-3, c_ballast_n_s_per_m=1e-3),
        elements_per_bay=4)
    curve = receptance(stiff, np.linspace(700, 1000, 1501), "midspan")
    analytic = stiff.rail.pinned_pinned_frequency_hz(0.72)
    assert curve.peaks_hz()[0] == pytest.approx(analytic, rel=0.005)


def test_static_deflection_matches_beam_on_elastic_foundation(haeren):
    """Densely supported rail (5 cm spacing) vs Hetenyi's w(x) = P beta/(2k) exp(-beta x)(cos + sin)."""
    spacing, k_foundation = 0.05, 5e7  # N/m per m of rail
    dense = dataclasses.replace(haeren, nominal_spacing_m=spacing, elements_per_bay=1, end_overhang_m=0.0)
    dense = dense.with_sleeper_count(301).scaled(k_pad_n_per_m=1e5, k_ballast_n_per_m=1.0)
    dense = dense.scaled(k_ballast_n_per_m=k_foundation * spacing / dense.supports[0].k_ballast_n_per_m)
    linear = linearise_track(dense)
    _, stiffness, _ = linear.matrices()
    x_load = dense.supports[150].position_m
    q = spla.spsolve(stiffness.tocsc(), linear.load_vector(x_load))
    series = dense.supports[0].series_stiffness_n_per_m() / spacing
    beta = (series / (4 * dense.rail.bending_stiffness_n_m2)) ** 0.25
    distance = np.array([0.0, 0.3, 0.8, 1.5, 2.5])
    numeric = np.array([linear.load_vector(x_load + d) @ q for d in distance])
    analytic = beta / (2 * series) * np.exp(-beta * distance) * (np.cos(beta * distance) + np.sin(beta * distance))
    assert numeric == pytest.approx(analytic, rel=0.01, abs=0.01 * analytic[0])
    assert analytic[4] < 0  # the test reaches the uplift zone of the exact solution, with its sign


def test_long_track_removes_end_reflections(haeren):
    """Above 600 Hz a 20-sleeper track errs by tens of per cent; 80 sleepers agree with 160."""
    f = default_frequencies_hz(600, 2000, 100)
    reference = receptance(haeren.with_sleeper_count(160), f).magnitude_m_per_n
    short = receptance(haeren, f).magnitude_m_per_n
    default_long = receptance(haeren.with_sleeper_count(80), f).magnitude_m_per_n
    assert np.max(np.abs(short / reference - 1)) > 0.15
    assert np.max(np.abs(default_long / reference - 1)) < 0.02


def test_hermite_shape_functions_reproduce_cubics():
    x_a, x_b = 1.0, 1.72
    cubic = lambda x: 0.3 - 2 * x + 0.5 * x ** 2 + 0.7 * x ** 3  # noqa: E731
    slope = lambda x: -2 + x + 2.1 * x ** 2  # noqa: E731
    x = np.linspace(x_a, x_b, 7)
    nodal = np.array([cubic(x_a), slope(x_a), cubic(x_b), slope(x_b)])
    assert hermite_shape(x, x_a, x_b) @ nodal == pytest.approx(cubic(x), rel=1e-12)


def test_exudyn_harmonic_response_agrees_with_receptance(haeren):
    """Time-domain generalized-alpha response to F0 sin(w t) above the middle sleeper vs |H| and arg H."""
    import exudyn as exu
    from exudyn.itemInterface import LoadCoordinate, MarkerNodeCoordinate, SensorNode

    frequency, amplitude = 120.0, 1000.0
    _, mbs = new_system()
    model = build_track(mbs, haeren, gravity_m_s2=0.0)
    node = model.rail_nodes[model.support_rail_node[haeren.middle_support_index()]]
    marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=1))
    omega = 2 * np.pi * frequency
    mbs.AddLoad(LoadCoordinate(markerNumber=marker, loadUserFunction=lambda mbs_, t, load: amplitude * np.sin(omega * t)))
    sensor = mbs.AddSensor(SensorNode(nodeNumber=node, storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    step = 1 / (frequency * 80)
    settings = dynamic_settings(0.25, step, spectral_radius=1.0)
    mbs.SolveDynamic(settings)
    data = mbs.GetSensorStoredData(sensor)
    t, y = data[:, 0], data[:, 2]
    last = t >= 0.25 - 10 / frequency  # ten periods after the transients have decayed
    basis = np.column_stack([np.sin(omega * t[last]), np.cos(omega * t[last])])
    (a_sin, a_cos), *_ = np.linalg.lstsq(basis, y[last], rcond=None)
    measured = (a_sin + 1j * a_cos) / amplitude  # y = Re{H F0 e^{j(wt - pi/2)}}
    expected = receptance(haeren, [frequency]).value_m_per_n[0]
    assert abs(measured) == pytest.approx(abs(expected), rel=0.01)
    assert np.angle(measured / expected) == pytest.approx(0.0, abs=np.radians(2))


# -- rail theory and loss factors in the track file -----------------------------

def test_rail_theory_and_loss_factors_from_the_file(tmp_path):
    path = write_variant(tmp_path, "density_kg_m3 = 7850.0 ",
                         'density_kg_m3 = 7850.0\ntheory = "timoshenko"\nshear_modulus_pa = 8.1e10\n'
                         'shear_coefficient = 0.4\nrotary_inertia = false\nrail_loss_factor = 0.02 #')
    text = path.read_text().replace("c_pad_n_s_per_m = 3.0e4", "pad_loss_factor = 0.25")
    path.write_text(text)
    track = load_track(path)
    rail, support = track.rail, track.supports[0]
    assert (rail.theory, rail.shear_modulus_pa, rail.shear_coefficient, rail.rotary_inertia, rail.loss_factor) == \
        ("timoshenko", 8.1e10, 0.4, False, 0.02)
    assert rail.shear_stiffness_n == pytest.approx(0.4 * 8.1e10 * 0.00638) and rail.rotary_inertia_kg_m == 0.0
    assert (support.pad_loss_factor, support.c_pad_n_s_per_m, support.c_ballast_n_s_per_m) == (0.25, 0.0, 4e4)
    assert track.has_loss_factors and "pad 0.25" in track.damping_description()
    default = load_track(HAEREN)
    assert default.rail.theory == "euler_bernoulli" and not default.has_loss_factors


@pytest.mark.parametrize("old,new,field,words", [
    ("c_pad_n_s_per_m = 3.0e4", "c_pad_n_s_per_m = 3.0e4\npad_loss_factor = 0.2", "supports.pad_loss_factor",
     "not both"),
    ("c_ballast_n_s_per_m = 4.0e4", "", "supports.c_ballast_n_s_per_m", "ballast_loss_factor"),
    ("density_kg_m3 = 7850.0", 'density_kg_m3 = 7850.0\nshear_modulus_pa = 8.1e10', "rail.shear_modulus_pa",
     "only with theory"),
    ("density_kg_m3 = 7850.0", 'density_kg_m3 = 7850.0\ntheory = "timoshenko"\nshear_coefficient = 0.4',
     "rail.shear_modulus_pa", "required"),
    ("density_kg_m3 = 7850.0", 'density_kg_m3 = 7850.0\ntheory = "timoshenko"\nshear_modulus_pa = 8e10\n'
     'shear_coefficient = 1.5', "rail.shear_coefficient", "<= 1"),
    ("density_kg_m3 = 7850.0", 'density_kg_m3 = 7850.0\ntheory = "rayleigh"', "rail.theory", "euler_bernoulli"),
    ("density_kg_m3 = 7850.0", "density_kg_m3 = 7850.0\nrail_loss_factor = -0.1", "rail.rail_loss_factor", ">= 0"),
    ("# [[supports.override]]\n# index = 12", "[[supports.override]]\nindex = 12\nc_pad_n_s_per_m = 1.0\n"
     "pad_loss_factor = 0.1", "supports.override[0].pad_loss_factor", "not both"),
])
def test_bad_damping_or_theory_names_file_field_and_rule(tmp_path, old, new, field, words):
    path = write_variant(tmp_path, old, new)
    with pytest.raises(InputError) as info:
        load_track(path)
    message = str(info.value)
    assert str(path) in message and field in message and words in message


def test_an_override_switches_one_sleeper_to_the_other_damping_kind(tmp_path):
    path = write_variant(tmp_path, "# [[supports.override]]\n# index = 12",
                         "[[supports.override]]\nindex = 12\npad_loss_factor = 0.3")
    track = load_track(path)
    assert (track.supports[12].pad_loss_factor, track.supports[12].c_pad_n_s_per_m) == (0.3, 0.0)
    assert track.supports[11].c_pad_n_s_per_m == 3e4 and track.has_loss_factors


def test_loss_factors_are_complex_stiffness_in_the_receptance(haeren):
    """At one frequency f0 a loss factor eta and a viscous damper c = eta k / (2 pi f0) are the same complex
    stiffness k + i eta k: the receptances agree there (to round-off) and not at 2 f0; the rail's loss factor
    (EI (1 + i eta), nothing viscous to compare with) changes the receptance too."""
    f0 = 250.0
    eta_pad, eta_ballast, eta_rail = 0.25, 1.0, 0.02
    hysteretic = haeren.scaled(c_pad_n_s_per_m=0.0, c_ballast_n_s_per_m=0.0)
    hysteretic = dataclasses.replace(hysteretic, rail=dataclasses.replace(haeren.rail, loss_factor=eta_rail),
                                     supports=tuple(dataclasses.replace(s, pad_loss_factor=eta_pad,
                                                                        ballast_loss_factor=eta_ballast)
                                                    for s in hysteretic.supports))
    omega = 2 * np.pi * f0
    viscous = haeren.scaled(c_pad_n_s_per_m=eta_pad * 9e7 / omega / 3e4,
                            c_ballast_n_s_per_m=eta_ballast * 2.55e7 / omega / 4e4)
    for position in ("sleeper", "midspan"):
        h_loss = receptance(hysteretic, [f0, 2 * f0], position).value_m_per_n
        no_rail = receptance(dataclasses.replace(hysteretic, rail=haeren.rail), [f0, 2 * f0], position).value_m_per_n
        h_visc = receptance(viscous, [f0, 2 * f0], position).value_m_per_n
        assert no_rail[0] == pytest.approx(h_visc[0], rel=1e-9)
        assert abs(no_rail[1] / h_visc[1] - 1) > 1e-2
        assert abs(h_loss[0] / no_rail[0] - 1) > 1e-4


def test_time_domain_loss_factors_are_the_stated_equivalent_dampers(short_scenario):
    """A pass-by with loss factors uses c = eta k / (2 pi f) at simulation.loss_factor_frequency_hz: with eta chosen
    so that these are the Haeren dampers, it is the Haeren pass-by, and the summary says how it was damped."""
    from urva_exudyn.job import run
    f = 80.0
    eta = {"pad": 3e4 * 2 * np.pi * f / 9e7, "ballast": 4e4 * 2 * np.pi * f / 2.55e7}
    viscous = run(short_scenario())
    scenario = short_scenario(extra={"simulation.loss_factor_frequency_hz": f})
    supports = tuple(dataclasses.replace(s, c_pad_n_s_per_m=0.0, c_ballast_n_s_per_m=0.0,
                                         pad_loss_factor=eta["pad"], ballast_loss_factor=eta["ballast"])
                     for s in scenario.track.supports)
    default = dataclasses.replace(scenario.track.default_support, c_pad_n_s_per_m=0.0, c_ballast_n_s_per_m=0.0,
                                  pad_loss_factor=eta["pad"], ballast_loss_factor=eta["ballast"])
    scenario = dataclasses.replace(scenario, track=dataclasses.replace(scenario.track, supports=supports,
                                                                       default_support=default))
    hysteretic = run(scenario)
    a, b = viscous.summary(), hysteretic.summary()
    for key in ("motor_wheel_acc_peak_m_s2", "contact_force_peak_n", "sleeper_force_peak_n"):
        assert b[key] == pytest.approx(a[key], rel=1e-6)
    assert "track_model" not in a
    assert "equivalent viscous dampers" in b["track_model"]["damping"] and "f = 80 Hz" in b["track_model"]["damping"]
