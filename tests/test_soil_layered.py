"""Layered halfspace: stiffness matrices, Green's function by wavenumber integration, soil files."""
import math

import numpy as np
import pytest

from urva_exudyn.errors import InputError
from urva_exudyn.soil import (Layer, LayeredSoil, RectangleMesh, foundation_response, ground_model, haeren_soil,
                              load_soil, propagate, transfer_to_points)
from urva_exudyn.soil.coupling import coupled_subdisk_forces
from urva_exudyn.soil.lamb import LambConstants, lamb_green
from urva_exudyn.soil.layered import halfspace_profile
from urva_exudyn.soil.layered_stiffness import layer_stiffness, surface_flexibility, vertical_flexibility
from urva_exudyn.soil.layered_green import TABLES, LayeredGreen, Quadrature

HAEREN = haeren_soil()
BASE = Layer(math.inf, 2000.0, 169.0, 305.0, 0.08)          # the Haeren material (Cr from eq. 13)
SAME = LayeredSoil((Layer(1.3, 2000.0, 169.0, 305.0, 0.08),), BASE)
SOFT = LayeredSoil((Layer(1.5, 1800.0, 100.0, 200.0, 0.05),), BASE)
R = np.array([0.05, 0.3, 1.0, 2.0, 4.0, 8.0, 16.0])
F = np.array([0.0, 2.0, 10.0, 50.0, 120.0, 250.0, 500.0])[:, None]


def db(a, b):
    return 20 * np.log10(np.abs(a) / np.abs(b))


def above_noise(r, f, c_m_s, loss_factor, floor=1e-3):
    """Where constant-Q damping has not yet taken the wave below ``floor`` of its undamped size."""
    return np.exp(-np.pi * loss_factor * f * r / c_m_s) > floor


def test_kernel_of_a_halfspace_is_lambs():
    # F_zz G* k of the stiffness method against the closed-form Lamb integrand (lamb.py)
    c = LambConstants(169.0 / 305.0, 0.08)
    omega = 2 * np.pi * 50.0
    xi = np.array([0.2, 0.6, 0.97, 1.1, 1.3, 3.0, 40.0])
    k = xi * omega / 169.0
    g = 2000.0 * 169.0**2 * (1 + 0.08j)
    for profile in (halfspace_profile(BASE.material()), SAME):
        np.testing.assert_allclose(vertical_flexibility(k, omega, profile) * g * k, c.integrand(xi),
                                   rtol=1e-10)


def test_stiffness_matrices_are_symmetric_and_real_reciprocity():
    # Betti: the layer stiffness is symmetric and, for an elastic layer, real; so is the surface
    # flexibility of the whole profile (horizontal response to a vertical load = vertical to horizontal)
    elastic = Layer(1.1, 1800.0, 100.0, 230.0)
    omega = 2 * np.pi * 70.0
    k = np.array([0.5, 3.0, 4.4, 6.0, 20.0])            # propagating and evanescent in the layer
    k11, k12, k21, k22 = layer_stiffness(k + 0j, omega, elastic, damping=False)
    scale = np.abs(k11[0]).max()
    assert np.abs(k11[1] - k11[2]).max() < 1e-12 * scale and np.abs(k22[1] - k22[2]).max() < 1e-12 * scale
    np.testing.assert_allclose(k12[1], k21[2], atol=1e-12 * scale)       # K12 = K21^T
    np.testing.assert_allclose(k12[2], k21[1], atol=1e-12 * scale)
    assert max(np.abs(np.asarray(b).imag).max() for b in (k11, k12, k22)) < 1e-10 * scale
    flex = surface_flexibility(k + 0j, omega, SOFT)
    np.testing.assert_allclose(flex[1], flex[2], rtol=1e-10)
    # and in space: the compliance matrix of three unevenly spaced sleepers is symmetric
    _, u = coupled_subdisk_forces([30.0], [0.0, 0.72, 2.5], ground_model(SOFT), RectangleMesh(0.24, 2.6, 1, 5))
    np.testing.assert_allclose(u[0], u[0].T, rtol=1e-8)
    assert abs(u[0][0, 2] / u[0][0, 1]) < 0.9                              # not a trivial symmetry


@pytest.mark.parametrize("profile", [halfspace_profile(BASE.material()), SAME], ids=["halfspace", "same layer"])
def test_one_layer_with_the_halfspace_properties_is_lamb(profile):
    u = LayeredGreen(profile).point(R, F)
    exact = lamb_green(R, F, BASE.material())
    keep = above_noise(R, F, 156.2, 0.08)
    assert np.abs(db(u, exact))[keep].max() < 0.2
    assert np.abs(np.angle(u / exact))[keep].max() < np.radians(1.0)
    # a rigid sleeper and its receivers, against the exact halfspace
    mesh = RectangleMesh(0.24, 2.6, 2, 12)
    layered = foundation_response(mesh, ground_model(profile), [0.0, 40.0, 100.0])
    lamb = foundation_response(mesh, ground_model(BASE.material(), "exact"), [0.0, 40.0, 100.0])
    assert np.abs(db(layered.compliance_m_per_n, lamb.compliance_m_per_n)).max() < 0.2
    points = [[3.0, 0.0], [0.0, 8.0]]
    assert np.abs(db(transfer_to_points(layered, points), transfer_to_points(lamb, points))).max() < 0.2


def test_undamped_layer_is_integrated_exactly_on_the_contour():
    # no damping: the poles lie on the real axis; the contour passes above them (outgoing waves)
    material = Layer(math.inf, 2000.0, 169.0, 305.0, 0.0).material()
    profile = LayeredSoil((Layer(0.8, 2000.0, 169.0, 305.0, 0.0),), Layer(math.inf, 2000.0, 169.0, 305.0, 0.0))
    u = LayeredGreen(profile).point(R, F[1:])
    exact = lamb_green(R, F[1:], material, damping=False)
    assert np.abs(db(u, exact)).max() < 0.2
    assert np.abs(np.angle(u / exact)).max() < np.radians(1.0)
    # and ground_model(...).undamped() of a damped profile is that undamped one
    undamped = ground_model(SAME).undamped().green.point(R, F[1:])
    assert np.abs(db(undamped, exact)).max() < 0.2


def test_a_thick_top_layer_is_the_top_material_as_a_halfspace():
    # 200 m of soft soil over a stiff base: near the surface the base is not felt
    top = Layer(200.0, 1800.0, 100.0, 200.0, 0.05)
    deep = LayeredSoil((top,), Layer(math.inf, 2200.0, 400.0, 800.0, 0.02))
    r = np.array([0.3, 1.0, 4.0, 10.0, 20.0])
    f = np.array([10.0, 40.0, 150.0])[:, None]
    u = LayeredGreen(deep).point(r, f)
    exact = lamb_green(r, f, top.material())
    keep = above_noise(r, f, top.c_rayleigh_m_s, 0.05)
    assert np.abs(db(u, exact))[keep].max() < 0.2
    # while a 1.5 m layer over the same base is something else
    thin = LayeredSoil((Layer(1.5, 1800.0, 100.0, 200.0, 0.05),), deep.halfspace)
    assert np.abs(db(LayeredGreen(thin).point(r, f), exact))[keep].max() > 1.0


def test_convergence_in_the_integration_parameters():
    r = np.array([0.1, 1.0, 3.0, 8.0])
    f = np.array([5.0, 60.0, 300.0])[:, None]
    base = LayeredGreen(SOFT).point(r, f)
    refined = [Quadrature(points_per_wavelength=28.0), Quadrature(xi_max=4.0, layer_decay=11.0),
               Quadrature(contour_height=3.5), Quadrature(panel_phase=6.0),
               Quadrature(layer_step_fraction=0.09)]
    changes = [np.abs(LayeredGreen(SOFT, quadrature=q).point(r, f) / base - 1).max() for q in refined]
    assert max(changes) < 2e-3, changes
    # coarser: the change grows (the defaults are not at a plateau of noise)
    coarse = np.abs(LayeredGreen(SOFT, quadrature=Quadrature(points_per_wavelength=10.0)).point(r, f)
                    / base - 1).max()
    assert coarse > changes[0]


def test_static_response_and_self_term():
    # f = 0: Boussinesq for the homogeneous profile; a stiff base under a soft layer lowers the
    # settlement far away (the base carries the load)
    r = np.array([0.5, 2.0, 10.0])
    static = LayeredGreen(SAME).point(r, 0.0)
    np.testing.assert_allclose(static.real, (1 - BASE.material().poisson_ratio)
                               / (2 * np.pi * BASE.shear_modulus_pa * r), rtol=2e-3)
    assert abs(static.imag).max() < 1e-6 * abs(static.real).max()
    soft = LayeredGreen(LayeredSoil((Layer(1.5, 2000.0, 100.0, 180.5, 0.08),), BASE)).point(r, 0.0).real
    top = (1 - 0.278) / (2 * np.pi * 2000.0 * 100.0**2 * r)
    assert soft[0] < top[0] and soft[-1] < 0.5 * top[-1]
    # the subdisk self-term is eq. 3 of the top material plus a correction that vanishes for equal layers
    green = LayeredGreen(SAME)
    from urva_exudyn.soil.greens import disk_compliance
    np.testing.assert_allclose(green.disk([0.0, 100.0], 0.03), disk_compliance(np.array([0.0, 100.0]), 0.03,
                                                                               green.surface), rtol=2e-3)


def test_tables_are_cached_and_bounded(monkeypatch):
    from urva_exudyn.soil import layered_green

    TABLES.clear()
    cached = LayeredGreen(SOFT).point(R[1:], F[1:])
    TABLES.clear()
    monkeypatch.setattr(layered_green, "CACHED_MATRIX_ENTRIES", 10)     # large matrices: row blocks
    np.testing.assert_array_equal(LayeredGreen(SOFT).point(R[1:], F[1:]), cached)
    monkeypatch.undo()
    TABLES.clear()
    green = LayeredGreen(SOFT)
    green.point(R[1:], F[1:])
    n = len(TABLES)
    assert n == F.size - 1
    green.point(R[1:], F[1:])                     # same frequencies and range: no new table
    assert len(TABLES) == n
    assert TABLES.total <= TABLES.max_size


def test_the_kernel_in_chunks_gives_the_tables_of_one_pass(monkeypatch):
    # static and dynamic frequencies, several table lengths; chunks of one and of a few frequencies
    from urva_exudyn.soil import layered_green

    f = np.concatenate([[0.0], np.linspace(1.0, 500.0, 40)])
    TABLES.clear()
    monkeypatch.setattr(layered_green, "KERNEL_CHUNK_VALUES", 2**40)
    one_pass = LayeredGreen(SOFT).point(R[:, None], f[None, :])
    one_pass_self = LayeredGreen(SOFT).disk(f, 0.05)
    for chunk in (1, 3000):
        TABLES.clear()
        monkeypatch.setattr(layered_green, "KERNEL_CHUNK_VALUES", chunk)
        # the same operations on the same values (to rounding: vectorised loops differ with the length)
        np.testing.assert_allclose(LayeredGreen(SOFT).point(R[:, None], f[None, :]), one_pass, rtol=0,
                                   atol=1e-12 * np.abs(one_pass).max())
        np.testing.assert_allclose(LayeredGreen(SOFT).disk(f, 0.05), one_pass_self, rtol=0,
                                   atol=1e-12 * np.abs(one_pass_self).max())
    TABLES.clear()


def test_layered_soil_file(tmp_path):
    path = tmp_path / "site.toml"
    path.write_text("""
[[layer]]
thickness_m = 1.5
density_kg_m3 = 1800.0
c_s_m_s = 100.0
c_p_m_s = 200.0
quality_factor = 20.0

[[layer]]
thickness_m = 3.0
density_kg_m3 = 1900.0
c_s_m_s = 150.0
poisson_ratio = 0.3
quality_factor = 25.0

[halfspace]
density_kg_m3 = 2000.0
c_s_m_s = 169.0
c_p_m_s = 305.0
quality_factor = 12.5
""")
    soil = load_soil(path)
    assert isinstance(soil, LayeredSoil) and len(soil.layers) == 2
    assert soil.layers[1].c_p_m_s == pytest.approx(150.0 * math.sqrt(1.4 / 0.4))
    assert soil.layers[0].loss_factor == pytest.approx(0.05)
    np.testing.assert_allclose(soil.depths_m, [1.5, 4.5])
    for text, message in (("[[layer]]\nthickness_m = 1\ndensity_kg_m3 = 1800\nc_s_m_s = 100\nc_p_m_s = 200\n",
                           "halfspace"),
                          ("[halfspace]\ndensity_kg_m3 = 2000\nc_s_m_s = 100\nc_p_m_s = 200\npoisson_ratio = 0.3\n",
                           "c_p_m_s or poisson_ratio"),
                          ("[halfspace]\ndensity_kg_m3 = 2000\nc_s_m_s = 180\nc_p_m_s = 200\n", "sqrt"),
                          ("[halfspace]\ndensity_kg_m3 = 2000\nc_s_m_s = 100\nc_p_m_s = 200\nq = 3\n", "unknown key")):
        bad = tmp_path / "bad.toml"
        bad.write_text(text)
        with pytest.raises(InputError, match=message) as caught:
            load_soil(bad)
        assert "bad.toml" in str(caught.value)


def test_layered_soil_through_propagate():
    # a small foundation, a static load and a pulse: the static settlement is the layered one
    t = np.arange(300) * 1e-3
    force = np.full((1, t.size), 1e4)
    motion = propagate(t, force, [0.0], SOFT, [[0.0, 3.0]], sleeper_width_m=0.33, sleeper_length_m=0.33,
                       frequency_max_hz=100.0)
    h0 = transfer_to_points(foundation_response(motion.mesh, ground_model(SOFT), [0.0]), [[0.0, 3.0]])[0, 0]
    np.testing.assert_allclose(motion.displacement_m[0], -1e4 * h0.real, rtol=1e-6)
    assert motion.model.green.name == "layered"
    with pytest.raises(InputError, match="layered"):
        ground_model(SOFT, "paper")


def test_a_scenario_takes_a_layered_soil_file_and_its_layer_values():
    from urva_exudyn.scenario import load_scenario

    scenario = load_scenario(None, ['soil="soft_layer_soil.toml"', "soil.layer[0].c_s_m_s=120"])
    assert isinstance(scenario.soil, LayeredSoil) and scenario.soil.layers[0].c_s_m_s == 120.0
    assert scenario.soil_model.ground(scenario.soil).green.name == "layered"
    with pytest.raises(InputError, match=r"soil.layer\[0\].c_s_m_s"):
        load_scenario(None, ['soil="soft_layer_soil.toml"', "soil.layer[0].c_s_m_s=-1"])


def test_falling_weight_check_on_a_layered_soil():
    from urva_exudyn.soil.falling_weight import falling_weight_check, half_sine_pulse

    pulse = half_sine_pulse(time_step_s=1e-3, duration_s=0.4)
    check = falling_weight_check(SOFT, pulse, distances_m=[3.0, 10.0, 20.0], frequency_max_hz=100.0)
    assert check.model.green.name == "layered"
    ratio = check.damping_ratio()
    assert np.all(ratio < 1.0) and ratio[-1] < ratio[0]        # material damping grows with distance


def test_transfer_and_mesh_study_commands_take_a_layered_soil(tmp_path):
    import csv
    import json

    from urva_exudyn.builtin import builtin_path
    from urva_exudyn.cli import main

    soil = str(builtin_path("soft_layer_soil.toml"))
    out = tmp_path / "tr"
    assert main(["transfer", "--size", "0.33", "0.33", "--receivers", "5,0", "--fmax", "100", "--step", "25",
                 "--soil", soil, "--out", str(out), "--quiet"]) == 0
    table = np.array(list(csv.reader(open(out / "transfer.csv")))[1:], dtype=float)
    model = ground_model(load_soil(soil))
    from urva_exudyn.soil import advise_mesh
    response = foundation_response(advise_mesh(0.33, 0.33, 100.0, model), model, table[:, 0])
    np.testing.assert_allclose(table[:, 1], np.abs(response.compliance_m_per_n), rtol=1e-8)
    np.testing.assert_allclose(table[:, 3], np.abs(transfer_to_points(response, [[5.0, 0.0]])[:, 0]), rtol=1e-8)
    assert main(["transfer", "--size", "0.33", "0.33", "--fmax", "100", "--soil", soil, "--green", "exact",
                 "--out", str(tmp_path / "bad"), "--quiet"]) == 2
    study = tmp_path / "study"
    assert main(["mesh-study", "--size", "0.33", "0.33", "--frequencies", "50", "--subdivisions", "2", "4",
                 "--soil", soil, "--out", str(study), "--quiet"]) == 0
    data = json.loads((study / "mesh_study.json").read_text())
    assert data["green"] == "layered" and data["soil"]["layers"][0]["c_s_m_s"] == 100.0
