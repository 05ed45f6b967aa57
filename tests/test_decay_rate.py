"""Track decay rate (EN 15461 definition) against closed forms and the track's own receptance."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import scipy.signal

from urva_exudyn.builtin import builtin_dir
from urva_exudyn.cli import main
from urva_exudyn.track_decay import band_decay_rate, decay_rate_per_frequency, track_decay_rate
from urva_exudyn.errors import InputError
from urva_exudyn.receptance_periodic import periodic_receptance, periodic_transfer_receptance
from urva_exudyn.track import Rail, Support, load_track

MODELS = builtin_dir()
TIMOSHENKO = dict(theory="timoshenko", shear_modulus_pa=8.1e10, shear_coefficient=0.4)


@pytest.fixture(scope="module")
def haeren():
    return load_track(MODELS / "haeren_track.toml")


@pytest.fixture(scope="module")
def thompson():
    return load_track(MODELS / "thompson_standard_track.toml")


def with_rail(track, **changes):
    keep = {k: getattr(track.rail, k) for k in ("youngs_modulus_pa", "second_moment_m4", "area_m2", "density_kg_m3")}
    return dataclasses.replace(track, rail=Rail(**keep, **changes))


def test_a_single_decaying_wave():
    """A(x) = exp(-(alpha + i k) x) on 0..D: TDR = 8.686 alpha / (1 - exp(-2 alpha D)), its decay in dB/m
    (a slowly decaying wave cut short at D comes out too high)."""
    x = 0.01 * np.arange(3001)
    alpha = np.array([0.05, 0.2, 1.0])[:, None]
    transfer = np.exp(-(alpha + 7j) * x[None, :])
    exact = 8.686 * alpha[:, 0] / (1 - np.exp(-2 * alpha[:, 0] * x[-1]))
    assert decay_rate_per_frequency(x, transfer) == pytest.approx(exact, rel=1e-4)
    assert exact[0] > 1.04 * 8.686 * 0.05
    # one band of these three, averaged in energy
    tdr, tail = band_decay_rate([0, 0, 0], x, transfer)
    mean = np.mean(np.abs(transfer) ** 2, axis=0)
    weights = np.full(x.size, 0.01)
    weights[[0, -1]] = 0.005
    assert tdr[0] == pytest.approx(4.343 / np.sum(mean / mean[0] * weights), rel=1e-3)
    assert tail[0] == pytest.approx(10 * np.log10(mean[-1] / mean[0]))


def continuous_foundation_tdr(rail: Rail, k_foundation, frequency_hz, distance_m: float):
    """Closed form: EI w'''' + (k* - m w^2) w = F delta, k* = k (1 + i eta) per metre of rail.

    w = sum_r a_r exp(-b_r |x|) over the two roots of b^4 = -(k* - m w^2) / EI with Re b > 0, slope zero and
    shear jump under the force; int_0^D |w|^2 dx = sum_rs a_r conj(a_s) (1 - exp(-(b_r + conj b_s) D)) /
    (b_r + conj b_s); TDR = 4.343 |w(0)|^2 / int_0^D |w|^2 dx.
    """
    omega = 2 * np.pi * np.asarray(frequency_hz)
    ei = rail.bending_stiffness_n_m2
    q = (k_foundation - rail.mass_per_length_kg_m * omega ** 2) / ei
    first = (-q + 0j) ** 0.25                            # principal root: Re > 0
    second = np.where((1j * first).real > 0, 1j * first, -1j * first)    # the other root with Re > 0
    b = np.stack([first, second], axis=-1)
    # a1 b1 + a2 b2 = 0, a1 b1^3 + a2 b2^3 = -1 / (2 EI)
    a1 = -1 / (2 * ei) / (b[:, 0] ** 3 - b[:, 0] * b[:, 1] ** 2)
    a2 = -a1 * b[:, 0] / b[:, 1]
    a = np.stack([a1, a2], axis=-1)
    pair = b[:, :, None] + b[:, None, :].conj()
    integral = np.einsum("fr,fs,frs->f", a, a.conj(), (1 - np.exp(-pair * distance_m)) / pair).real
    return 4.343 * np.abs(a.sum(axis=1)) ** 2 / integral


def test_beam_on_a_continuous_elastic_foundation(haeren):
    """Supports every 5 cm (rigid pads, weightless sleepers, a lossy ballast spring of k L each) approximate
    a continuous foundation: the decay rate per frequency within 0.1 % of the closed form, 100 Hz to 2 kHz
    (measured: 5e-5)."""
    spacing, k_foundation, eta = 0.05, 1.0e8, 1.0
    support = Support(0.0, 1e13, 0.0, k_foundation * spacing, 0.0, 1e-6, ballast_loss_factor=eta)
    track = dataclasses.replace(haeren, supports=(support,), default_support=support, nominal_spacing_m=spacing)
    f = np.geomspace(100, 2000, 14)
    x = 0.025 * np.arange(401)                    # every half support, to 10 m
    transfer, residual = periodic_transfer_receptance(track, f, 0.0, x)
    closed = continuous_foundation_tdr(track.rail, k_foundation * (1 + 1j * eta), f, x[-1])
    assert decay_rate_per_frequency(x, transfer) == pytest.approx(closed, rel=1e-3)
    assert np.all(residual < 1e-10)


def test_stiffer_pad_raises_the_decay_rate_below_its_resonance(thompson):
    """300 MN/m pads let the rail decouple from the sleepers above ~490 Hz (the mid-span receptance peak);
    1000 MN/m pads hold it to ~830 Hz: in the bands between, the stiffer pad's decay rate is several times
    higher.  (Below 250 Hz it is the other way round: there the softer track's cut-off band lies.)"""
    soft = track_decay_rate(thompson, method="periodic", f_min_hz=400, f_max_hz=800, points_per_band=8)
    stiffer = thompson.scaled(k_pad_n_per_m=1000 / 300)
    stiff = track_decay_rate(stiffer, method="periodic", f_min_hz=400, f_max_hz=800, points_per_band=8)
    f = np.geomspace(300, 1500, 400)
    resonance = {name: periodic_receptance(t, f, "midspan").peaks_hz()[0] for name, t in
                 (("soft", thompson), ("stiff", stiffer))}
    assert resonance["soft"] < 520 and resonance["stiff"] > 800
    assert np.all(stiff.tdr_db_per_m > 2 * soft.tdr_db_per_m)


@pytest.mark.parametrize("theory", ["euler_bernoulli", "timoshenko"])
def test_pinned_pinned_dip_where_the_receptance_says(haeren, theory):
    """The decay rate dips where waves with nodes on the supports travel almost unhindered: at the
    pinned-pinned peak of the mid-span receptance (EB: 875 Hz, Timoshenko: 732 Hz), within 1 %, whether
    the force acts at mid-span or above a sleeper."""
    track = haeren if theory == "euler_bernoulli" else with_rail(haeren, **TIMOSHENKO)
    f = np.geomspace(500, 1200, 500)
    peak = periodic_receptance(track, f, "midspan").peaks_hz()[-1]
    assert peak == pytest.approx(track.rail.pinned_pinned_frequency_hz(0.72), rel=0.01)
    x = 0.18 * np.arange(167)
    for offset in (0.36, 0.0):
        tdr = decay_rate_per_frequency(x, periodic_transfer_receptance(track, f, offset, offset + x)[0])
        dips, _ = scipy.signal.find_peaks(-tdr, prominence=0.2)
        assert len(dips) >= 1
        assert np.min(np.abs(f[dips] / peak - 1)) < 0.01
    band = track_decay_rate(track, method="periodic", f_min_hz=500, f_max_hz=1250, points_per_band=12)
    holding = int(np.flatnonzero(band.centre_hz * 10 ** -0.05 <= peak)[-1])
    assert band.tdr_db_per_m[holding] < min(band.tdr_db_per_m[holding - 1], band.tdr_db_per_m[holding + 1])


def test_exudyn_and_periodic_decay_rates_agree(thompson):
    """The finite Exudyn track (absorbing ends) and the infinite periodic one give the same band decay rates
    (Euler-Bernoulli rail; within 2 % in every band to 3.15 kHz but the pinned-pinned one, 10 %)."""
    track = dataclasses.replace(with_rail(thompson, loss_factor=0.02), elements_per_bay=4)
    exudyn = track_decay_rate(track, method="exudyn", max_distance_m=20.0, points_per_band=6)
    periodic = track_decay_rate(track, method="periodic", max_distance_m=20.0, points_per_band=6)
    ratio = exudyn.tdr_db_per_m / periodic.tdr_db_per_m
    pinned = np.abs(exudyn.centre_hz - 1422) < 300
    assert np.all(np.abs(ratio[~pinned] - 1) < 0.02)
    assert np.all(np.abs(ratio[pinned] - 1) < 0.10)
    assert exudyn.band_hz[0] == 100 and exudyn.band_hz[-1] == 3150


def test_decay_rate_command_takes_both_rail_theories(tmp_path, thompson):
    out = tmp_path / "timoshenko"
    assert main(["decay-rate", str(MODELS / "thompson_standard_track.toml"), "--out", str(out), "--quiet",
                 "--method", "periodic"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "tdr.csv", "tdr.png"]
    assert (out / "tdr.csv").read_text().splitlines()[0] == "band_hz,tdr_db_per_m"
    table = np.loadtxt(out / "tdr.csv", delimiter=",", skiprows=1)
    assert table[0, 0] == 100 and table[-1, 0] == 3150 and np.all(table[:, 1] > 0)
    summary = json.loads((out / "summary.json").read_text())
    assert "Timoshenko" in summary["rail_theory"] and summary["method"] == "periodic"
    text = (MODELS / "haeren_track.toml").read_text()
    (tmp_path / "eb.toml").write_text(text)
    out = tmp_path / "eb"
    assert main(["decay-rate", str(tmp_path / "eb.toml"), "--out", str(out), "--quiet", "--fmax", "1000",
                 "--max-distance", "15", "--points-per-band", "4"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["method"] == "exudyn" and summary["rail_theory"].startswith("Euler-Bernoulli")
    assert summary["band_hz"][-1] == 1000


def test_decay_rate_refuses_an_irregular_track(haeren, tmp_path, capsys):
    text = (MODELS / "haeren_track.toml").read_text().replace(
        "# [[supports.override]]\n# index = 12\n# k_ballast_scale = 0.1",
        "[[supports.override]]\nindex = 12\nk_ballast_scale = 0.1")
    (tmp_path / "voided.toml").write_text(text)
    assert main(["decay-rate", str(tmp_path / "voided.toml"), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "identical supports" in capsys.readouterr().err
    with pytest.raises(InputError, match="exudyn or periodic"):
        track_decay_rate(haeren, method="modal")
