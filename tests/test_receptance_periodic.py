"""The infinite periodically supported rail (Green's function + Floquet) against the finite Exudyn track,
hand formulas and Thompson's standard track."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from urva_exudyn.builtin import builtin_dir
from urva_exudyn.cli import main
from urva_exudyn.errors import InputError
from urva_exudyn.track_receptance import linearise_track, receptance
from urva_exudyn.receptance_periodic import (periodic_receptance, periodic_static_stiffness_n_per_m,
                                             periodic_transfer_receptance, support_dynamic_stiffness)
from urva_exudyn.track import Rail, load_track

MODELS = builtin_dir()
TIMOSHENKO = dict(theory="timoshenko", shear_modulus_pa=8.1e10, shear_coefficient=0.4)


def section(rail: Rail, **changes) -> Rail:
    """The same rail section with another theory or loss factor."""
    keep = {k: getattr(rail, k) for k in ("youngs_modulus_pa", "second_moment_m4", "area_m2", "density_kg_m3")}
    return Rail(**keep, **changes)


@pytest.fixture(scope="module")
def haeren():
    return load_track(MODELS / "haeren_track.toml")


@pytest.fixture(scope="module")
def thompson():
    return load_track(MODELS / "thompson_standard_track.toml")


def sharp(level_db: np.ndarray, frequency_hz: np.ndarray) -> np.ndarray:
    """Frequencies at a sharp feature: the level spans more than 3 dB within +-2 % in frequency there
    (a fraction of a per cent of frequency shift between two models then moves the level by decibels)."""
    log_f = np.log(frequency_hz)
    near = np.abs(log_f[:, None] - log_f[None, :]) <= np.log(1.02)
    spread = np.where(near, level_db[None, :], -np.inf).max(axis=1) + np.where(near, -level_db[None, :], -np.inf).max(axis=1)
    return spread > 3.0


CASES = {
    # rail theory and support damping; sleepers and rail elements per bay of the finite Exudyn track
    "euler_bernoulli-viscous": ("haeren", {}, 80, 4),
    "timoshenko-viscous": ("haeren", TIMOSHENKO, 80, 8),
    "euler_bernoulli-hysteretic": ("thompson", {"loss_factor": 0.02}, 160, 4),
    "timoshenko-hysteretic": ("thompson", {**TIMOSHENKO, "loss_factor": 0.02}, 80, 8),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_exudyn_track_agrees_with_the_infinite_periodic_track(request, case):
    """20 Hz to 3 kHz, above a sleeper and at mid-span: within 0.5 dB away from the sharp peaks (measured at most
    0.26 dB), with absorbing rail ends of 12 m on the finite track; the sharp features left out are few."""
    name, rail_changes, sleepers, per_bay = CASES[case]
    base = request.getfixturevalue(name)
    track = dataclasses.replace(base, rail=section(base.rail, **rail_changes))
    finite = dataclasses.replace(track, elements_per_bay=per_bay).with_sleeper_count(sleepers)
    linear = linearise_track(finite, absorbing_ends_m=12.0)
    f = np.geomspace(20, 3000, 300)
    for position in ("sleeper", "midspan"):
        exudyn = 20 * np.log10(receptance(linear, f, position).magnitude_m_per_n)
        periodic = 20 * np.log10(periodic_receptance(track, f, position).magnitude_m_per_n)
        away = ~sharp(periodic, f)
        assert away.mean() > 0.95
        assert np.max(np.abs(exudyn - periodic)[away]) < 0.5
        assert np.max(np.abs(exudyn - periodic)[f < 500]) < 0.05      # no sharp features down there


def test_reflections_of_a_finite_track_without_absorbing_ends(thompson):
    """With an undamped rail the free ends of an 80-sleeper track reflect above 1 kHz (several dB); the
    absorbing ends remove most of it: the periodic method is the reference that shows it."""
    track = dataclasses.replace(thompson, rail=section(thompson.rail, **TIMOSHENKO), elements_per_bay=4)
    f = np.geomspace(1500, 2500, 80)
    periodic = 20 * np.log10(periodic_receptance(track, f, "midspan").magnitude_m_per_n)
    error = {}
    for absorbing in (0.0, 12.0):
        linear = linearise_track(track.with_sleeper_count(80), absorbing_ends_m=absorbing)
        exudyn = 20 * np.log10(receptance(linear, f, "midspan").magnitude_m_per_n)
        error[absorbing] = np.percentile(np.abs(exudyn - periodic), 90)
    assert error[0.0] > 2.0
    assert error[12.0] < 0.5 * error[0.0]


def test_thompson_standard_track_by_hand(thompson):
    """Checks one can make with a calculator.

    * static stiffness (Euler-Bernoulli rail): a beam on the smeared series pad-ballast stiffness k = k_s / L,
      K = 2 k / beta, beta = (k / 4 EI)^(1/4): 110.6 MN/m (the periodic track: 111.0 MN/m above a sleeper);
      the Timoshenko rail is 5 % softer (shear deflection under the load);
    * 20-100 Hz: the beam on the smeared dynamic support stiffness s(omega) / L (pad in series with the sleeper
      mass on the ballast), alpha = 1 / (8 EI beta^3), beta^4 = (s / L - m omega^2) / (4 EI): within 1 dB;
    * the mid-span pinned-pinned peak at the Timoshenko frequency of the span (1068.7 Hz) within 0.3 %.
    """
    rail_eb = section(thompson.rail, loss_factor=0.02)
    eb = dataclasses.replace(thompson, rail=rail_eb)
    support = thompson.supports[0]
    ei = rail_eb.bending_stiffness_n_m2
    k_smeared = support.series_stiffness_n_per_m() / 0.6
    beta = (k_smeared / (4 * ei)) ** 0.25
    assert periodic_static_stiffness_n_per_m(eb) == pytest.approx(2 * k_smeared / beta, rel=0.01)
    timoshenko_static = periodic_static_stiffness_n_per_m(thompson)
    assert 0.9 < timoshenko_static / periodic_static_stiffness_n_per_m(eb) < 0.99

    f = np.array([20.0, 50.0, 100.0])
    omega = 2 * np.pi * f
    smeared = support_dynamic_stiffness(support, f) / 0.6 - rail_eb.mass_per_length_kg_m * omega ** 2
    beta = (smeared / (4 * ei * (1 + 0.02j))) ** 0.25
    hand = 1 / (8 * ei * (1 + 0.02j) * beta ** 3)
    for position in ("sleeper", "midspan"):
        value = periodic_receptance(thompson, f, position).value_m_per_n
        assert np.all(np.abs(20 * np.log10(np.abs(value / hand))) < 1.0)

    curve = periodic_receptance(thompson, np.linspace(950, 1200, 1001), "midspan")
    assert curve.peaks_hz()[0] == pytest.approx(thompson.rail.pinned_pinned_frequency_hz(0.6), rel=3e-3)


def test_support_dynamic_stiffness_limits(thompson):
    """s -> series stiffness at low frequency; -> the pad alone far above the sleeper resonance (sleeper blocked
    by its inertia, s = k_p* (k_b* - m w^2) / (k_p* + k_b* - m w^2) -> k_p*)."""
    support = thompson.supports[0]
    low, high = support_dynamic_stiffness(support, [1e-3, 2e5])
    series = 1 / (1 / (3e8 * (1 + 0.25j)) + 1 / (5e7 * (1 + 1j)))
    assert low == pytest.approx(series, rel=1e-6)
    assert high == pytest.approx(3e8 * (1 + 0.25j), rel=1e-3)


def test_transfer_receptance_is_reciprocal_and_matches_the_point_receptance(haeren):
    """u(x_b)/F(x_a) = u(x_a)/F(x_b), and the transfer function at the force is the direct receptance."""
    f = np.array([60.0, 400.0, 1500.0])
    ab = periodic_transfer_receptance(haeren, f, 0.18, [0.18, 2.34])[0]
    ba = periodic_transfer_receptance(haeren, f, 2.34, [0.18])[0]
    assert ab[:, 1] == pytest.approx(ba[:, 0], rel=1e-8)
    direct = periodic_receptance(haeren, f, 0.18).value_m_per_n
    assert ab[:, 0] == pytest.approx(direct, rel=1e-10)


def test_periodic_method_needs_a_regular_track(haeren):
    stiff_pad = dataclasses.replace(haeren.supports[3], k_pad_n_per_m=1e8)
    overridden = dataclasses.replace(haeren, supports=haeren.supports[:3] + (stiff_pad,) + haeren.supports[4:])
    with pytest.raises(InputError, match="identical supports; sleeper 3 differs"):
        periodic_receptance(overridden, [100.0])
    with pytest.raises(InputError, match="frequencies > 0"):
        periodic_receptance(haeren, [0.0, 10.0])


def test_receptance_command_periodic_and_both_theories(tmp_path):
    """--method periodic, --fmax 3000 and --points: the contract's files, plus mobility.csv = omega |H|."""
    track = MODELS / "thompson_standard_track.toml"
    out = tmp_path / "periodic"
    assert main(["receptance", str(track), "--out", str(out), "--quiet", "--method", "periodic",
                 "--fmin", "20", "--fmax", "3000", "--points", "120"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["mobility.csv", "receptance.csv", "receptance.png",
                                                     "summary.json"]
    rec = np.loadtxt(out / "receptance.csv", delimiter=",", skiprows=1)
    mob = np.loadtxt(out / "mobility.csv", delimiter=",", skiprows=1)
    assert (out / "mobility.csv").read_text().splitlines()[0] == "frequency_hz,magnitude_m_per_s_per_n,phase_rad"
    assert rec.shape == (120, 3) and rec[-1, 0] == pytest.approx(3000.0)
    assert mob[:, 1] == pytest.approx(2 * np.pi * rec[:, 0] * rec[:, 1], rel=1e-9)
    assert np.allclose(np.mod(mob[:, 2] - rec[:, 2] - np.pi / 2 + np.pi, 2 * np.pi) - np.pi, 0.0, atol=1e-9)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["method"] == "periodic" and "Timoshenko" in summary["rail_theory"]
    assert "hysteretic" in summary["damping"] and summary["sleeper_count"] is None
    assert 1055 < summary["peaks_midspan_hz"][-1] < 1075      # the pinned-pinned peak, sampled coarsely
    # the Euler-Bernoulli rail of the same track, through the Exudyn method
    text = track.read_text().replace('theory = "timoshenko"', 'theory = "euler_bernoulli"')
    text = "\n".join(line for line in text.splitlines() if not line.startswith(("shear_", "elements_per_bay")))
    (tmp_path / "eb.toml").write_text(text.replace("count = 80", "count = 40"))
    out = tmp_path / "eb"
    assert main(["receptance", str(tmp_path / "eb.toml"), "--out", str(out), "--quiet", "--fmax", "3000",
                 "--points", "60", "--absorbing-ends", "6"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rail_theory"].startswith("Euler-Bernoulli") and summary["absorbing_ends_m"] == 6.0
    assert summary["static_stiffness_sleeper_n_per_m"] == pytest.approx(111.0e6, rel=0.01)


@pytest.mark.parametrize("arguments,words", [
    (["--points", "1"], ["--points", "at least 2"]),
    (["--absorbing-ends", "-1"], ["--absorbing-ends", ">= 0"]),
])
def test_receptance_command_bad_options_exit_2(tmp_path, capsys, arguments, words):
    out = tmp_path / "out"
    assert main(["receptance", str(MODELS / "thompson_standard_track.toml"), "--out", str(out), "--quiet",
                 *arguments]) == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and all(w in err for w in words)


def test_periodic_method_refuses_an_undamped_track(haeren):
    """Without any damping the waves of the infinite track never decay: no ring is long enough."""
    from urva_exudyn.errors import SolverError
    with pytest.raises(SolverError, match="do not decay"):
        periodic_receptance(haeren.scaled(c_pad_n_s_per_m=0.0, c_ballast_n_s_per_m=0.0), [1500.0])
