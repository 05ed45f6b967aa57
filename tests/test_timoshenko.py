"""The Timoshenko rail (Exudyn's 3-node ObjectBeamGeometricallyExact2D) against analytic Timoshenko beam results."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from urva_exudyn.builtin import builtin_dir
from urva_exudyn.rail_theory import dispersion_frequencies_hz, green_function, pinned_pinned_frequency_hz
from urva_exudyn.track_receptance import receptance
from urva_exudyn.track import Rail, Support, linearised_matrices, load_track

MODELS = builtin_dir()
UIC60 = dict(youngs_modulus_pa=2.1e11, second_moment_m4=3.055e-5, area_m2=7.69e-3, density_kg_m3=7850.0)
TIMOSHENKO = dict(theory="timoshenko", shear_modulus_pa=8.1e10, shear_coefficient=0.4)


@pytest.fixture(scope="module")
def thompson():
    return load_track(MODELS / "thompson_standard_track.toml")


def rail_on_rigid_supports(track, count=40):
    """The track's rail on near-rigid, almost undamped supports: the rail's own pinned-pinned mode."""
    return track.with_sleeper_count(count).scaled(k_pad_n_per_m=1e4, k_ballast_n_per_m=1e4, c_pad_n_s_per_m=1e-3,
                                                  c_ballast_n_s_per_m=1e-3, pad_loss_factor=1e-6,
                                                  ballast_loss_factor=1e-6)


def test_analytic_timoshenko_pinned_pinned_frequency_of_uic60():
    """f from the Timoshenko frequency equation at k = pi/L: 1068.7 Hz for UIC 60 on 0.6 m (EB: 1422 Hz)."""
    rail = Rail(**UIC60, **TIMOSHENKO)
    k = np.pi / 0.6
    e, i, a, rho, g, kappa = 2.1e11, 3.055e-5, 7.69e-3, 7850.0, 8.1e10, 0.4
    # rho^2 I / (kappa G) w^4 - (rho A + rho I k^2 + E I rho / (kappa G) k^2) w^2 + E I k^4 = 0, lower root
    c4, c2, c0 = rho ** 2 * i / (kappa * g), -(rho * a + rho * i * k ** 2 + e * i * rho / (kappa * g) * k ** 2), e * i * k ** 4
    omega = np.sqrt((-c2 - np.sqrt(c2 ** 2 - 4 * c4 * c0)) / (2 * c4))
    assert rail.pinned_pinned_frequency_hz(0.6) == pytest.approx(omega / (2 * np.pi), rel=1e-12)
    assert rail.pinned_pinned_frequency_hz(0.6) == pytest.approx(1068.74, abs=0.01)
    assert Rail(**UIC60).pinned_pinned_frequency_hz(0.6) == pytest.approx(1422.4, abs=0.1)


@pytest.mark.parametrize("stiff", [True, False], ids=["rigid supports", "standard track"])
def test_exudyn_timoshenko_pinned_pinned_frequency_within_1_percent(thompson, stiff):
    """The first mid-span peak of the bending pass band (above 900 Hz) is the pinned-pinned mode."""
    track = rail_on_rigid_supports(thompson) if stiff else thompson      # 80 sleepers
    track = dataclasses.replace(track, elements_per_bay=4)
    curve = receptance(track, np.linspace(900, 1300, 801), "midspan")
    peak = curve.peaks_hz()[0]
    analytic = pinned_pinned_frequency_hz(thompson.rail, 0.6)
    assert peak == pytest.approx(analytic, rel=0.01)
    assert abs(peak / analytic - 1) < 0.002     # measured: 0.12 % (rigid) and 0.09 % (standard track)


def test_dispersion_of_a_free_timoshenko_beam():
    """A 6 m rail pinned at its ends: mode n is sin(n pi x / l), so its frequency is the free-beam dispersion
    curve at k = n pi / l; the first 15 modes (to 2.9 kHz) within 0.1 % with 60 elements (10 cm)."""
    span = 6.0
    rail = Rail(**UIC60, **TIMOSHENKO)
    pin = Support(0.0, 1e13, 0.0, 1e13, 0.0, 1e-3)
    track = load_track(MODELS / "thompson_standard_track.toml")
    track = dataclasses.replace(track, rail=rail, supports=(pin, dataclasses.replace(pin, position_m=span)),
                                default_support=pin, elements_per_bay=60, end_overhang_m=0.0, nominal_spacing_m=span)
    linear = linearised_matrices(track)
    omega2 = scipy.linalg.eigh(linear.stiffness, linear.mass, eigvals_only=True)
    numeric = np.sqrt(omega2[:15]) / (2 * np.pi)
    analytic = dispersion_frequencies_hz(rail, np.arange(1, 16) * np.pi / span)[:, 0]
    assert numeric == pytest.approx(analytic, rel=1e-3)
    euler_bernoulli = dispersion_frequencies_hz(Rail(**UIC60), np.arange(1, 16) * np.pi / span)[:, 0]
    assert euler_bernoulli[-1] / analytic[-1] > 1.3      # shear and rotary inertia matter at these wavenumbers


def test_euler_bernoulli_limit_of_infinite_shear_stiffness(thompson):
    """Shear stiffness x 1e3 and no rotary inertia: the Timoshenko track answers as the Euler-Bernoulli one,
    within 0.2 dB to 2 kHz for the two different finite elements (measured 0.08 dB, at the sharp Euler-Bernoulli
    pinned-pinned peak near 1.4 kHz), within 0.1 dB to 3 kHz for the infinite periodic track (0.06 dB, there)."""
    track = thompson.with_sleeper_count(30)
    f = np.geomspace(50, 2000, 60)
    eb = dataclasses.replace(track, rail=Rail(**UIC60, loss_factor=0.02))
    stiff = dataclasses.replace(track, rail=Rail(**UIC60, loss_factor=0.02, theory="timoshenko",
                                                 shear_modulus_pa=8.1e13, shear_coefficient=0.4,
                                                 rotary_inertia=False))
    level = {name: 20 * np.log10(receptance(t, f, "midspan").magnitude_m_per_n)
             for name, t in (("eb", eb), ("stiff", stiff), ("timoshenko", track))}
    assert np.max(np.abs(level["stiff"] - level["eb"])) < 0.2
    assert np.max(np.abs(level["timoshenko"] - level["eb"])) > 3.0     # the real shear stiffness is far from it
    # so does the infinite periodic track to 3 kHz, and the analytic Green's functions share the limit
    from urva_exudyn.receptance_periodic import periodic_receptance
    f = np.geomspace(50, 3000, 60)
    periodic = [20 * np.log10(periodic_receptance(t, f, "midspan").magnitude_m_per_n) for t in (eb, stiff)]
    assert np.max(np.abs(periodic[1] - periodic[0])) < 0.1
    x = np.array([0.0, 0.3, 1.0])
    g_eb = green_function(eb.rail, f, x)
    g_stiff = green_function(dataclasses.replace(stiff.rail, shear_modulus_pa=8.1e16), f, x)
    assert np.abs(g_stiff / g_eb - 1).max() < 1e-4


def test_green_function_solves_the_timoshenko_equations():
    """w(x) of the point force: the jump of the shear force is the force, psi(0) = 0 by symmetry, and the
    beam equations hold away from the force (finite differences)."""
    rail = Rail(**UIC60, **TIMOSHENKO, loss_factor=0.02)
    f = np.array([300.0, 2000.0])
    h = 1e-3
    x = 0.4 + h * np.arange(-3, 4)
    w = green_function(rail, f, x)
    omega = 2 * np.pi * f[:, None]
    kga = rail.shear_stiffness_n * (1 + 0.02j)
    ei = rail.bending_stiffness_n_m2 * (1 + 0.02j)
    m, rho_i = rail.mass_per_length_kg_m, rail.rotary_inertia_kg_m
    # eliminate psi: EI w'''' + (m EI / kGA + rho I) w'' omega^2 ... for a homogeneous Timoshenko beam:
    # EI w'''' + omega^2 (rho I + m EI / kGA) w'' - m omega^2 w + rho I m omega^4 / kGA w = 0
    d2 = (w[:, 4] - 2 * w[:, 3] + w[:, 2]) / h ** 2
    d4 = (w[:, 5] - 4 * w[:, 4] + 6 * w[:, 3] - 4 * w[:, 2] + w[:, 1]) / h ** 4
    residual = ei * d4 + omega[:, 0] ** 2 * (rho_i + m * ei / kga) * d2 - m * omega[:, 0] ** 2 * w[:, 3] \
        + rho_i * m * omega[:, 0] ** 4 / kga * w[:, 3]
    scale = np.abs(m * omega[:, 0] ** 2 * w[:, 3])
    assert np.all(np.abs(residual) < 1e-3 * scale)
    # the shear force kGA (w' - psi) jumps by -1 at the force: with psi(0) = 0, w'(0+) = -1 / (2 kGA)
    g0, g1, g2 = green_function(rail, f, [0.0, h, 2 * h]).T
    slope = (-3 * g0 + 4 * g1 - g2) / (2 * h)                 # one-sided, second order
    assert slope == pytest.approx(-1 / (2 * kga) * np.ones(2), rel=1e-3)


def test_contact_follows_the_timoshenko_rail_under_the_wheel(short_scenario):
    """After the static solve, the rail deflection the Hertz contact uses is Exudyn's own displacement field of
    the 3-node element at the wheel (not a Hermite interpolation), and the wheel loads carry the weight."""
    import exudyn as exu
    from urva_exudyn.passby import build_passby, solve_static

    scenario = short_scenario(extra={"track.rail.theory": "timoshenko", "track.rail.shear_modulus_pa": 8.1e10,
                                     "track.rail.shear_coefficient": 0.4, "track.supports.elements_per_bay": 4,
                                     "simulation.settle_distance_m": 0.45})
    pm = build_passby(scenario)
    solve_static(pm)
    model, mbs = pm.track_model, pm.mbs
    assert sum(pm.contact.force) == pytest.approx(pm.vehicle.weight_n(9.81), rel=1e-6)
    ends = model.interpolation.element_x_m
    for k, wheel in enumerate(pm.contact.wheels):
        x = wheel.x_start_m
        e = model.element_of(x)
        local = x - 0.5 * (ends[e] + ends[e + 1])         # the element's local axis runs from -L/2 to L/2
        exudyn_y = mbs.GetObjectOutputBody(model.elements[e], exu.OutputVariableType.Displacement,
                                           localPosition=[local, 0.0, 0.0])[1]
        assert pm.contact.rail_deflection[k] == pytest.approx(exudyn_y, rel=1e-9)
        assert pm.contact.rail_deflection[k] < -1e-4       # pressed down by tens of kN
        assert abs(local) > 0.01                          # the wheel is not on a node: the interpolation matters
