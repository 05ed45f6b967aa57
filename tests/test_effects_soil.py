"""Soil damping laws (constant Q, frequency-independent attenuation, Q power law) and the soil effects.

The laws are checked against their closed forms and against the attenuation that the paper's
Green's function shows between two far-field distances; the ``soil_damping`` effect against
campaigns simulated with a soil whose law is set by hand (``effects_campaign``).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from urva_exudyn.errors import InputError
from urva_exudyn.soil import haeren_soil
from urva_exudyn.soil.greens import PAPER_CONSTANTS, attenuation_per_m, disk_propagation, material_damping
from urva_exudyn.soil.model import ground_model
from urva_exudyn.soil.reading import load_soil

F_HZ = np.array([0.0, 5.0, 31.5, 80.0, 250.0])


def test_default_soil_keeps_the_papers_constant_q_law_to_the_last_bit():
    soil = haeren_soil()
    assert soil.damping_law == "constant_q"
    r = np.array([[2.0], [8.0], [16.0]])
    expected = np.exp(-np.pi * soil.loss_factor * F_HZ * r / soil.c_rayleigh_m_s)
    assert np.array_equal(material_damping(r, F_HZ, soil), expected)


def test_power_law_q_reduces_to_constant_q_at_n_0_and_to_a_constant_attenuation_at_n_1():
    soil = haeren_soil()
    flat = dataclasses.replace(soil, damping_law="power_q", q_exponent=0.0)
    np.testing.assert_allclose(attenuation_per_m(F_HZ, flat), attenuation_per_m(F_HZ, soil), rtol=1e-14)
    f0 = 40.0
    n1 = dataclasses.replace(soil, damping_law="power_q", q_exponent=1.0, q_reference_hz=f0)
    alpha = math.pi * soil.loss_factor * f0 / soil.c_rayleigh_m_s
    constant = dataclasses.replace(soil, damping_law="constant_alpha", attenuation_per_m=alpha)
    np.testing.assert_allclose(attenuation_per_m(F_HZ, n1), alpha, rtol=1e-14)
    np.testing.assert_allclose(attenuation_per_m(F_HZ, constant), alpha, rtol=0)
    # Q(f) = Q0 (f / f0)^n
    half = dataclasses.replace(soil, damping_law="power_q", q_exponent=0.5, q_reference_hz=f0)
    np.testing.assert_allclose(half.quality_factor_at(F_HZ[1:]), soil.quality_factor * (F_HZ[1:] / f0) ** 0.5,
                               rtol=1e-12)


@pytest.mark.parametrize("law", [{"damping_law": "constant_alpha", "attenuation_per_m": 0.05},
                                 {"damping_law": "power_q", "q_exponent": 0.6, "loss_factor": 0.1}])
def test_the_greens_function_decays_between_two_far_field_distances_as_the_law_says(law):
    """|w(r2) / w(r1)| = sqrt(r1 / r2) exp(-alpha (r2 - r1)) in the far field (Table 1, eq. 6)."""
    soil = dataclasses.replace(haeren_soil(), **law)
    f = np.array([40.0, 80.0, 160.0])
    r0, r1, r2 = 0.1, 6.0, 14.0
    ratio = np.abs(disk_propagation(r2, f, r0, soil) / disk_propagation(r1, f, r0, soil))
    rbar = [r - (1 - 2 / np.pi) * r0 / (r / r0) ** 2 for r in (r1, r2)]
    spreading = np.sqrt(rbar[0] / rbar[1])
    assert np.all(r1 * f > PAPER_CONSTANTS.beta * soil.c_rayleigh_m_s)      # both far field
    alpha = soil.attenuation_rate_per_m(f)
    np.testing.assert_allclose(ratio, spreading * np.exp(-alpha * (r2 - r1)), rtol=1e-6)


def test_damping_law_is_read_from_a_soil_file_and_bad_values_name_the_key(tmp_path):
    base = "density_kg_m3 = 2000.0\nc_p_m_s = 305.0\nc_s_m_s = 169.0\nc_rayleigh_m_s = 156.0\n"
    path = tmp_path / "s.toml"
    path.write_text(base + 'quality_factor = 10.0\ndamping_law = "power_q"\nq_exponent = 0.4\nq_reference_hz = 30.0\n')
    soil = load_soil(path)
    assert (soil.damping_law, soil.loss_factor, soil.q_exponent, soil.q_reference_hz) == ("power_q", 0.1, 0.4, 30.0)
    path.write_text(base + 'damping_law = "constant_alpha"\nattenuation_per_m = 0.03\n')
    assert load_soil(path).attenuation_per_m == 0.03
    for text, key in (('damping_law = "viscous"\n', "damping_law"),
                      ('damping_law = "power_q"\nq_exponent = 1.5\n', "q_exponent"),
                      ('attenuation_per_m = 0.03\n', "attenuation_per_m"),        # belongs to constant_alpha
                      ('damping_law = "constant_alpha"\nattenuation_per_m = -1.0\n', "attenuation_per_m")):
        path.write_text(base + text)
        with pytest.raises(InputError, match=key):
            load_soil(path)
    with pytest.raises(InputError, match="q_reference_hz"):
        dataclasses.replace(haeren_soil(), q_reference_hz=0.0)


def test_exact_and_layered_greens_functions_refuse_a_law_other_than_constant_q():
    soil = dataclasses.replace(haeren_soil(), damping_law="constant_alpha", attenuation_per_m=0.05)
    for green in ("exact", "layered"):
        with pytest.raises(InputError, match="constant-Q"):
            ground_model(soil, green)
    assert ground_model(soil).green.name == "paper"


@pytest.mark.slow
@pytest.mark.parametrize("law, truth", [      # the power law: benchmarks/bench_effects_scale.py
    ({"damping_law": "constant_alpha", "attenuation_per_m": 0.04}, {"q_exponent": 1.0})])
def test_soil_damping_recovers_a_law_set_by_hand(tmp_path, law, truth):
    from effects_campaign import fit_on, model_scenario, write_campaign
    from urva_exudyn.diagnosis.effects import effect
    from urva_exudyn.diagnosis.effects_soil import SOIL_DAMPING_REFERENCE_HZ
    scenario = model_scenario()
    soil = dataclasses.replace(scenario.soil, **law)
    folder = write_campaign(tmp_path / "m", scenario, lambda s: (dataclasses.replace(s, soil=soil), {}))
    fit, std, _, _ = fit_on(folder, scenario, effect("soil_damping"))
    alpha_true = soil.attenuation_rate_per_m(SOIL_DAMPING_REFERENCE_HZ)
    alpha_fit = math.pi * SOIL_DAMPING_REFERENCE_HZ / (fit.parameters["quality_factor"] * soil.c_rayleigh_m_s)
    assert alpha_fit == pytest.approx(float(alpha_true), rel=0.05)
    for name, value in truth.items():
        assert abs(fit.parameters[name] - value) <= 3 * std[name], (fit.parameters, std)
    assert fit.heldout_gap_after < 0.3 * fit.heldout_gap_before


def test_a_fitted_parameter_at_a_search_limit_is_noted_but_not_at_a_value_the_effect_means():
    from urva_exudyn.diagnosis.effects import effect
    from urva_exudyn.diagnosis.fit import range_end_note
    layer = effect("soil_layer")
    inside = {"thickness_m": 1.5, "layer_c_s_m_s": 110.0, "layer_quality_factor": 12.5}
    assert range_end_note(layer, inside) == ""
    note = range_end_note(layer, {**inside, "thickness_m": 5.97, "layer_c_s_m_s": 160.0})
    assert "thickness_m = 5.97 (upper bound)" in note and "layer_c_s_m_s = 160 (upper bound)" in note
    assert "layer_quality_factor" not in note
    # natural ends: no softening (ratio 1), a full void (0.02), no gap (0), a frequency-independent attenuation (n = 1)
    void = {"sleeper_offset": 6, "count": 4, "stiffness_ratio": 1.0, "ballast_gap_m": 0.0}
    assert range_end_note(effect("voided_sleeper"), void) == ""
    assert "ballast_gap_m = 0.003 (upper bound)" in range_end_note(effect("voided_sleeper"), {**void, "ballast_gap_m": 3e-3})
    assert range_end_note(effect("soil_damping"), {"quality_factor": 20.0, "q_exponent": 1.0}) == ""


@pytest.mark.slow
def test_a_soil_damping_beyond_the_effect_s_range_is_fitted_at_its_end_and_says_so(tmp_path):
    """Q = 2 (the effect searches Q0 in 4-60): the fit ends at Q0 = 4, and its note says so."""
    from effects_campaign import fit_on, model_scenario, write_campaign
    from urva_exudyn.diagnosis.effects import effect
    scenario = model_scenario()
    soil = dataclasses.replace(scenario.soil, loss_factor=0.5)
    folder = write_campaign(tmp_path / "m", scenario, lambda s: (dataclasses.replace(s, soil=soil), {}))
    fit, _, _, _ = fit_on(folder, scenario, effect("soil_damping"))
    assert fit.parameters["quality_factor"] == pytest.approx(4.0, rel=0.05)
    assert "quality_factor" in fit.note and "(lower bound)" in fit.note, fit.note
    assert fit.heldout_gap_after < fit.heldout_gap_before


@pytest.mark.parametrize("name", ["soil_layer", "soil_damping"])
def test_a_start_search_on_the_response_grid_never_shares_records_with_the_fit(name):
    """The start search's records (transfer on the impulse response's grid) are cached apart from the
    fit's, whose key stays the plain ``record_key`` of the effect's name."""
    from urva_exudyn.diagnosis.effects import effect
    from urva_exudyn.diagnosis.model import record_key
    fitted = effect(name)
    search = dataclasses.replace(fitted, transfer_grid="response")
    values = {p.name: p.default for p in fitted.parameters}
    assert fitted.transfer_grid == "record"
    assert fitted.record_key(values) == record_key(name, fitted.check(values))
    assert search.record_key(values) != fitted.record_key(values)
