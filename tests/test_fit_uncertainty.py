"""Calibrated parameter uncertainties: the cluster-robust covariance against Monte Carlo on a problem whose
residual is correlated within (run, sensor) blocks, as model-form error makes it."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from urva_exudyn.diagnosis.fit import (band_effective_cells, calibrated_std, cluster_covariance,
                                       independent_covariance, parameter_uncertainty, residual_clusters)
from urva_exudyn.diagnosis.gap import RunGap, Window, residual_vector
from urva_exudyn.diagnosis.model import Parameter
from urva_exudyn.metrics import third_octave_bands

WINDOWS, BANDS = 5, 15          # cells of one sensor in one run: windows x one-third-octave bands


def test_cluster_covariance_is_the_sandwich_written_out():
    rng = np.random.default_rng(3)
    jac, r = rng.normal(size=(40, 2)), rng.normal(size=40)
    labels = np.repeat([7, 1, 4, 9], 10)
    jac[30:] = 0.0
    r[30:] = 0.0                                  # a cluster of cells without weight counts in none
    cov, g = cluster_covariance(jac, r, labels)
    bread = np.linalg.inv(jac.T @ jac)
    meat = np.zeros((2, 2))
    for k in (7, 1, 4):
        jg, rg = jac[labels == k], r[labels == k]
        lam, vec = np.linalg.eigh(np.eye(10) - jg @ bread @ jg.T)
        score = jg.T @ (vec @ ((vec.T @ rg) / np.sqrt(lam)))      # J_g^T (I - H_gg)^(-1/2) r_g
        meat += np.outer(score, score)
    assert g == 3
    np.testing.assert_allclose(cov, bread @ meat @ bread, rtol=1e-10)
    cov1, g1 = cluster_covariance(jac[:10], r[:10], labels[:10])
    assert g1 == 1 and np.isnan(cov1).all()
    # one cluster: nothing is known about the correlation, the independent-cells estimate is reported
    naive = np.sqrt(np.diag(independent_covariance(jac[:10], r[:10], 10.0)))
    np.testing.assert_allclose(calibrated_std(jac[:10], r[:10], labels[:10], 10.0), naive)


def test_band_effective_cells_of_a_first_order_autoregression():
    rng = np.random.default_rng(2)
    rho, rows, bands = 0.8, 4000, 16
    x = np.empty((rows, bands))
    x[:, 0] = rng.standard_normal(rows)
    for k in range(1, bands):
        x[:, k] = rho * x[:, k - 1] + np.sqrt(1 - rho * rho) * rng.standard_normal(rows)
    assert band_effective_cells(x.ravel(), bands, 1000.0) == pytest.approx(1000.0 * 0.2 / 1.8, rel=0.05)
    assert band_effective_cells(rng.standard_normal(rows * bands), bands, 1000.0) == pytest.approx(1000.0, rel=0.05)
    assert band_effective_cells(np.ones(4 * bands), bands, 1000.0) == 0.0      # one value repeated: no information


def _run_gap(name, channels, gap_db, weight):
    bands = third_octave_bands(16, 500)
    windows = tuple(Window(f"w{k}", 0.1 * k, 0.1 * k + 0.1) for k in range(gap_db.shape[1]))
    zero = np.zeros_like(gap_db)
    return RunGap(name, tuple(channels), windows, bands, zero, zero, zero, gap_db, weight, 0.0, 1.0)


def test_clusters_follow_the_residual_vector_one_per_sensor_per_run():
    bands = third_octave_bands(16, 500).centre_hz.size
    code = lambda run, n: (100 * run + np.arange(n))[:, None, None] * np.ones((n, 3, bands))
    gaps = [_run_gap("a", ["x", "y"], code(1, 2), np.ones((2, 3, bands))),
            _run_gap("b", ["x", "y", "z"], code(2, 3), np.ones((3, 3, bands)))]
    labels = residual_clusters(gaps)
    encoded = np.round(residual_vector(gaps) * np.sqrt(5 * 3 * bands)).astype(int)
    assert labels.shape == encoded.shape
    assert {(int(a), int(b)) for a, b in zip(labels, encoded)} == {(0, 100), (1, 101), (2, 200), (3, 201),
                                                                   (4, 202)}


def _coverage(clusters, correlated, white, draws, seed):
    """Linear weighted least squares shaped like the diagnosis, Monte Carlo over ``draws`` residuals.

    ``clusters`` (run, sensor) blocks of WINDOWS x BANDS cells with energy-like weights, two parameters whose
    sensitivities differ from block to block; the error of a cell (dB) is a block's smooth spectral error
    (Gaussian process over the bands, correlation length 4 bands, the same in every window up to a
    random gain: a mis-set base parameter) of RMS ``correlated``, independent between blocks, plus white
    noise of RMS ``white``.  Returns the share of draws x parameters within +-2 std for the
    independent-cells, the plain cluster-robust (CR1: ``G / (G - 1)``, no leverage correction, no t factor,
    written out here) and the calibrated standard deviations.
    """
    rng = np.random.default_rng(seed)
    cells = WINDOWS * BANDS
    band = np.arange(BANDS)
    kernel = np.exp(-0.5 * ((band[:, None] - band[None, :]) / 4.0) ** 2) + 1e-9 * np.eye(BANDS)
    chol = np.linalg.cholesky(kernel)
    design = []
    for _ in range(clusters):
        gain = rng.uniform(0.3, 1.5, 2) * rng.choice([-1.0, 1.0], 2)
        design.append(np.stack([gain[k] * np.outer(rng.uniform(0.5, 1.5, WINDOWS),
                                                   np.cos(np.pi * (k + 0.5) * band / BANDS + rng.uniform()))
                                .ravel() for k in range(2)], axis=1))
    x = np.concatenate(design)
    w = rng.lognormal(0.0, 1.0, x.shape[0])
    w /= w.sum()
    sw = np.sqrt(w)
    jac = sw[:, None] * x                         # d residual / d parameter, residual = sqrt(w) (error - x theta)
    labels = np.repeat(np.arange(clusters), cells)
    m_eff = 1.0 / float(np.sum(w * w))
    spectral = rng.standard_normal((draws, clusters, BANDS)) @ chol.T
    window_gain = 1.0 + 0.3 * rng.standard_normal((draws, clusters, WINDOWS))
    error = (correlated * (window_gain[..., None] * spectral[:, :, None, :]).reshape(draws, -1)
             + white * rng.standard_normal((draws, x.shape[0])))
    theta = np.linalg.lstsq(jac, (sw * error).T, rcond=None)[0].T        # estimates; the truth is 0
    residual = sw * error - theta @ jac.T
    bread = np.linalg.inv(jac.T @ jac)
    scores = np.einsum("dgc,gcn->dgn", residual.reshape(draws, clusters, cells), jac.reshape(clusters, cells, 2))
    plain_cov = clusters / (clusters - 1) * np.einsum("ij,dgj,dgk,kl->dil", bread, scores, scores, bread)
    plains = np.sqrt(np.einsum("dii->di", plain_cov))
    inside = {"independent": 0, "plain sandwich": 0, "calibrated": 0}
    for k in range(draws):
        naive = np.sqrt(np.diag(independent_covariance(jac, residual[k], m_eff)))
        plain = plains[k]
        new = calibrated_std(jac, residual[k], labels, m_eff, BANDS)
        assert np.all(new >= naive * (1 - 1e-12))  # never below the independent-cells estimate
        for key, sd in (("independent", naive), ("plain sandwich", plain), ("calibrated", new)):
            inside[key] += int(np.sum(np.abs(theta[k]) <= 2.0 * sd))
    return {key: v / (2 * draws) for key, v in inside.items()}


@pytest.mark.parametrize("clusters", [3, 6, 12])
def test_calibrated_std_covers_the_truth_where_the_independent_one_does_not(clusters):
    cover = _coverage(clusters, correlated=1.0, white=0.3, draws=500, seed=clusters)
    assert cover["independent"] < 0.6             # the former estimate: far too small
    assert cover["calibrated"] >= 0.90
    assert cover["calibrated"] <= 0.99            # not merely huge
    if clusters == 3:
        assert cover["plain sandwich"] < 0.85     # few clusters: the t factor is needed


def test_calibrated_std_on_white_noise_keeps_the_independent_coverage():
    cover = _coverage(6, correlated=0.0, white=1.0, draws=500, seed=11)
    assert 0.93 <= cover["independent"] <= 0.99   # about right for independent cells
    assert 0.93 <= cover["calibrated"] <= 0.995


def test_parameter_uncertainty_calls_the_calibrated_std_on_the_fit_s_jacobian():
    """The real path: one evaluation at the result and one per parameter; (run, sensor) clusters; SI units."""
    params = (Parameter("level", 1e-9, 1e-6, 3e-8, "m^3", log=True), Parameter("slope", 2.0, 4.0, 3.0, "-"))
    rng = np.random.default_rng(5)
    bands = third_octave_bands(16, 500).centre_hz.size
    shape = (3, 4, bands)
    sens = [rng.normal(size=(2,) + shape) for _ in range(2)]
    base = [rng.normal(size=shape) + rng.normal(size=(3, 1, 1)) * 3.0 for _ in range(2)]
    weights = [rng.uniform(0.1, 1.0, shape) for _ in range(2)]

    def gaps(effect, values, runs):                # gap linear in the unit coordinates
        u = np.array([p.to_unit(values[p.name]) for p in params])
        return [_run_gap(f"r{i}", ["a", "b", "c"], base[i] + np.tensordot(u, sens[i], 1), weights[i]) for i in runs]

    ev = SimpleNamespace(gaps=gaps, prefetch_many=lambda effect, points, runs: None)    # no workers
    effect = SimpleNamespace(parameters=params, own_uncertainty=lambda values: None)
    values = {"level": 2e-8, "slope": 2.7}
    std = parameter_uncertainty(ev, effect, values, [0, 1])
    g = gaps(effect, values, [0, 1])
    den = sum(float(x.sum()) for x in weights)
    jac = np.stack([np.concatenate([(np.sqrt(weights[i] / den) * sens[i][k]).ravel() for i in (0, 1)])
                    for k in range(2)], axis=1)
    w = np.concatenate([x.ravel() for x in weights])
    expected = calibrated_std(jac, residual_vector(g), np.repeat(np.arange(6), 4 * bands),
                              w.sum() ** 2 / np.sum(w * w), bands)
    for k, p in enumerate(params):
        assert std[p.name] == pytest.approx(expected[k] * p.dvalue_du(values[p.name]), rel=1e-6)
    naive = np.sqrt(np.diag(independent_covariance(jac, residual_vector(g), w.sum() ** 2 / np.sum(w * w))))
    assert std["slope"] > 2.0 * naive[1] * params[1].dvalue_du(2.7)   # the channels' offsets err together


def test_a_std_whose_two_sides_span_the_range_is_reported_undetermined():
    from urva_exudyn.diagnosis.report import _fmt_params, undetermined
    spacing = Parameter("spacing_m", 1.0, 40.0, 9.0, "m")
    assert undetermined(spacing, 13.4, 27.0) and undetermined(spacing, 13.4, 9.75)
    assert not undetermined(spacing, 13.4, 9.7) and not undetermined(spacing, 13.4, None)
    assert not undetermined(spacing, 13.4, float("inf"))
    q = Parameter("quality_factor", 5.0, 200.0, 30.0, "-", log=True)      # +-2 std in log units against ln 40
    assert undetermined(q, 30.0, 30.0 * np.log(40.0) / 4) and not undetermined(q, 30.0, 30.0 * 0.9 * np.log(40.0) / 4)
    fit = SimpleNamespace(effect="other_wheels", parameters={"spacing_m": 13.41, "load_ratio": 1.004, "count": 1},
                          uncertainty={"spacing_m": 27.2, "load_ratio": 0.107})
    text = _fmt_params(fit)
    assert text == ("spacing_m = 13.41 +- 27 (not determined: +-2 std span its whole range), "
                    "load_ratio = 1.004 +- 0.11, count = 1")
