"""The measured rail roughness: estimated from the vehicle sensors of the fitted runs.

A random roughness can only be compared with a measurement by its band
levels if its realisation is unknown, and in records of a metre of rail the
band levels of two realisations of one PSD differ by 2-7 dB: a model with the
right PSD but another realisation leaves most of the gap (measured with the
blind trial's campaigns: held-out gaps of 2.1-3.8 dB for six seeds against
3.0 dB without roughness).  But the rail is the same in every run, and the
motor-wheel acceleration is, to first order, a linear filter of the
roughness under the wheels (the axle-box method of roughness measurement).
So the realisation is estimated from the runs the effect is fitted on and
predicted for the runs it is judged on.

Forward model (linear, frequency domain, ``e^{i w t}``).  With the
roughness ``r`` under the leading wheel and the same roughness reaching a
wheel ``a_j`` metres behind it ``tau_j = a_j / v`` later, the contact forces
are (the receptance form of eq. 1, Thompson's moving-roughness model)

    P = (A_track + A_vehicle + A_hertz)^-1 z,   z_j = r e^{-i w tau_j},

``A_track`` the track receptance matrix between the contact points
(:func:`~urva_exudyn.track_receptance.receptance_matrix`, averaged over a sleeper
bay), ``A_vehicle`` the free vehicle's
(:func:`~urva_exudyn.vehicle.vehicle_matrices`), ``A_hertz`` the Hertz
springs linearised at the static loads, ``1 / (1.5 C_H^(2/3) Q^(1/3))``.  The
vertical displacement of a vehicle body is ``H_body P`` (``H`` the free
vehicle's receptance from the contact forces), its velocity and acceleration
``i w`` and ``-w^2`` times that: :func:`roughness_transfer`.  Tested against
the time-domain pass-by with a harmonic roughness.

Inverse (Bayesian, linear Gaussian).  The roughness over the stretch of rail
the runs cover (length ``L``) is a Fourier series
``r(x) = sum_k a_k cos(2 pi n_k (x - x_0)) + b_k sin(...)``, ``n_k = k / L``
within the effect's wavelengths (0.02-2 m), faded in after the wheels' start
(as the effect's profile).  Each vehicle channel's residual
``d = measured - base model`` (aligned, band-limited) is ``G c + noise``:
the columns of ``G`` are the channel's time response to each basis function
(the transfer applied by FFT to the basis function seen by the moving wheel,
on a grid of 8 s so that lightly damped modes ring out, then band-limited as
the data).  Noise: per channel the robust estimate
``1.4826 median|diff d| / sqrt 2`` of the sensor noise, times a scale ``s_b``
of each octave band ``b`` of the comparison band (with its tapers): the rows
of ``G`` and ``d`` are taken to the frequency domain (an orthonormal real
FFT), and each band's rows carry their own noise level.  What the base model
leaves in the residual besides roughness (model-form error) is far from
white: in a blind-trial campaign with pad, ballast and soil speeds a few %
off, the whitened residual's energy per sample was 34 000 below 10 Hz, 2 800
at 40-80 Hz and 7 at 320-640 Hz; one common scale (the former model, 5.3
there) put the low-frequency part down to long-wavelength roughness, and
the estimate came out 2.7 times too high and too steep (S0 1.07e-7 +-
0.24e-7 m^3 against 3.9e-8, slope 3.04 +- 0.08 against 2.76: 2.8 and 3.5
standard deviations off); with a scale per band, 4.66e-8 +- 1.1e-8 and
2.753 +- 0.080 (0.7 and 0.1 off; benchmarks/README).  Prior: the
coefficients independent, variance ``S(n_k) / L`` with the PSD
``S = S0 n^-slope`` (the random-phase model of
:class:`~urva_exudyn.rail_profile.Roughness`).  The posterior mean is

    c = (sum_b G_b^T G_b / s_b^2 + P^-1)^-1 sum_b G_b^T d_b / s_b^2,

and ``S0``, ``slope`` and the ``s_b`` are estimated by maximising the marginal
likelihood of the data (type-II maximum likelihood; first with one common
scale, from four starts, then with a scale per band from there), with standard
deviations from its Hessian: the effect's fitted values.  Only the fitted
runs' data enter; the held-out runs contribute no more than the extent of
rail they cover.

Limits: linear contact (the Hertz spring at the static load; near the step
the impact makes it nonlinear, which the estimate absorbs as a local error),
the track receptance averaged over a bay (no sleeper-passing modulation),
only vehicle sensors inform it (no vehicle sensor: no estimate, and the
effect falls back to a seeded random realisation), at most
:data:`MAX_STRETCH_M` of rail around the step.
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.fft import irfft, next_fast_len, rfft, rfftfreq
from scipy.linalg import solve_triangular
from scipy.linalg.lapack import dpotri
from scipy.optimize import minimize

from ..rail_profile import FadedProfile, SampledProfile, roughness_psd
from .align import DEFAULT_TAPER_OCTAVES, noise_std
from .model import NONE

__all__ = ["WAVELENGTH_M", "MAX_STRETCH_M", "MARGIN_M", "RING_OUT_S", "TRACK_FREQUENCIES", "BAY_POSITIONS",
           "NOISE_SCALE_BOUNDS", "NOISE_BAND_OCTAVES", "MIN_BAND_SAMPLES", "PROFILE_SPACING_M", "CHUNK", "roughness_transfer", "RoughnessEstimate",
           "estimate_roughness"]

#: wavelengths the roughness spans (m), as the effect's realisation
WAVELENGTH_M = (0.02, 2.0)
#: the longest stretch of rail estimated (m); beyond it, data are not used
MAX_STRETCH_M = 8.0
#: margin added to the runs' wheel paths (m)
MARGIN_M = 0.25
#: length of the time grid on which the basis responses are computed (s): lightly damped modes ring out
RING_OUT_S = 8.0
#: track receptance: frequencies (log-spaced) and positions per sleeper bay it is averaged over
TRACK_FREQUENCIES = 240
BAY_POSITIONS = 5
#: bounds of the noise scales s_b in the marginal likelihood
NOISE_SCALE_BOUNDS = (0.05, 1000.0)
#: width of the bands that carry their own noise scale, octaves
NOISE_BAND_OCTAVES = 1.0
#: the least number of data of a noise band: narrower bands are merged with the next (:func:`merged_bands`)
MIN_BAND_SAMPLES = 100
#: profile sample spacing (m)
PROFILE_SPACING_M = 1e-3
#: basis columns convolved at once (memory)
CHUNK = 64


def roughness_transfer(scenario, passby, frequency_hz, body: str, quantity: str = "acceleration") -> np.ndarray:
    """Response of ``body``'s vertical ``quantity`` per unit roughness under the leading wheel (module docstring).

    ``passby`` supplies the laid track and the wheels' static loads and Hertz
    constants; the vehicle is taken under ``scenario.conditions`` (tyre
    stiffness).

    Parameters
    ----------
    scenario : Scenario
        The run's scenario (vehicle, speed, tyre stiffness).
    passby : PassBy
        Its base pass-by (laid track, static wheel loads, Hertz constants).
    frequency_hz : array_like
        Frequencies, Hz (all > 0).
    body : str
        The vehicle body whose motion is returned.
    quantity : str
        "displacement", "velocity" or "acceleration".

    Returns
    -------
    numpy.ndarray
        Complex transfer, (m, m/s or m/s^2) per m of roughness, of the shape of ``frequency_hz``.
    """
    from ..track_receptance import receptance_matrix
    from ..vehicle import dof_receptance, vehicle_matrices, with_conditions
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    c = scenario.conditions
    vehicle = scenario.vehicle
    if vehicle.tyre is not None:
        vehicle = with_conditions(vehicle, tyre_stiffness_n_per_m=c.tyre_stiffness_n_per_m)
    m = vehicle_matrices(vehicle)
    contacts = list(vehicle.contact_bodies)
    wheels = [passby.wheel(b.name) for b in contacts]
    speed = c.speed_m_s
    # track receptance between the contact points, mid-record, averaged over a bay; smooth: log grid, interpolated
    x_mid = np.array([w.x_start_m for w in wheels]) + 0.5 * speed * float(passby.time_s[-1])
    f_track = np.geomspace(max(f.min(), 0.5), max(f.max(), 1.0), TRACK_FREQUENCIES)
    bay = passby.track.nominal_spacing_m
    track_c = np.mean([receptance_matrix(passby.track, x_mid + d, f_track)
                       for d in np.linspace(0.0, bay, BAY_POSITIONS, endpoint=False)], axis=0)
    log_f, log_fc = np.log(np.clip(f, f_track[0], f_track[-1])), np.log(f_track)
    track = np.empty((f.size,) + track_c.shape[1:], dtype=complex)
    for i in range(track_c.shape[1]):
        for j in range(track_c.shape[2]):
            track[:, i, j] = (np.interp(log_f, log_fc, track_c[:, i, j].real)
                              + 1j * np.interp(log_f, log_fc, track_c[:, i, j].imag))
    w = 2 * np.pi * f
    to_dofs = dof_receptance(vehicle, f)                                  # (f, dofs, contacts)
    vehicle_h = to_dofs[:, m.contact_mask, :]
    hertz = np.diag([1.0 / (1.5 * wh.hertz_constant ** (2 / 3) * wh.static_load_n ** (1 / 3)) for wh in wheels])
    lead = vehicle.leading_contact
    delay = (lead.x_m - np.array([b.x_m for b in contacts])) / speed
    z = np.exp(-1j * w[:, None] * delay[None])
    force = np.linalg.solve(track + vehicle_h + hertz[None], z[..., None])[..., 0]
    displacement = np.einsum("fc,fc->f", to_dofs[:, m.dofs.index((body, "vertical")), :], force)
    power = {"displacement": 0, "velocity": 1, "acceleration": 2}[quantity]
    return (1j * w) ** power * displacement


@dataclass(frozen=True, eq=False)
class RoughnessEstimate:
    """The roughness's posterior given the fitted runs (module docstring).

    For each noise band ``b``: ``gram[b]`` = G_b^T G_b, ``rhs[b]`` = G_b^T d_b, ``energy[b]`` =
    d_b^T d_b over all fitted channels (whitened by each channel's noise level, in the frequency
    domain), ``samples[b]`` the number of data; ``fade`` the fade-in of the effect's profile.

    Attributes
    ----------
    x_origin_m, length_m : float
        Start and length of the estimated stretch of rail, m.
    wavenumbers : numpy.ndarray
        Wavenumbers n_k of the Fourier series, cycles/m.
    gram, rhs : numpy.ndarray
        G_b^T G_b and G_b^T d_b (whitened), shapes (bands, 2K, 2K) and (bands, 2K).
    energy, samples : numpy.ndarray
        d_b^T d_b (whitened) and the number of data, per band.
    fade : (float, float)
        The profile's fade-in, m along the track.
    channels : tuple of str
        The channels used ("run/channel").
    band_edges_hz : numpy.ndarray
        (lower, upper) edge of each noise band, Hz, shape (bands, 2).
    """

    x_origin_m: float
    length_m: float
    wavenumbers: np.ndarray = field(repr=False)
    gram: np.ndarray = field(repr=False)
    rhs: np.ndarray = field(repr=False)
    energy: np.ndarray = field(repr=False)
    samples: np.ndarray = field(repr=False)
    fade: tuple[float, float]
    channels: tuple[str, ...]
    band_edges_hz: np.ndarray = field(repr=False)

    @property
    def tag(self) -> str:
        """A short digest of the data (cache key)."""
        return hashlib.sha1(np.ascontiguousarray(self.rhs).tobytes()).hexdigest()[:12]

    @property
    def bands(self) -> int:
        """Number of noise bands."""
        return int(self.energy.size)

    def prior_variance(self, psd_level_m3: float, slope: float) -> np.ndarray:
        """Prior variance S(n_k) / L of each coefficient (cosines, then sines), m^2.

        Parameters
        ----------
        psd_level_m3 : float
            S0, m^3.
        slope : float
            The PSD's slope (dimensionless).

        Returns
        -------
        numpy.ndarray
            Variances, m^2.
        """
        return np.tile(roughness_psd(self.wavenumbers, psd_level_m3, slope) / self.length_m, 2)

    def _weights(self, noise_scale) -> np.ndarray:
        """1 / s_b^2 of every band (one scale for all, or one per band)."""
        s = np.broadcast_to(np.asarray(noise_scale, dtype=float), (self.bands,))
        return 1.0 / s ** 2

    def coefficients(self, psd_level_m3: float, slope: float, noise_scale=1.0) -> np.ndarray:
        """Posterior mean of the Fourier coefficients (cosines, then sines), m.

        Parameters
        ----------
        psd_level_m3 : float
            S0, m^3.
        slope : float
            The PSD's slope.
        noise_scale : float or sequence of float
            Scale s_b of the channels' noise levels: one for every band, or one per band.

        Returns
        -------
        numpy.ndarray
            The coefficients, m.
        """
        w = self._weights(noise_scale)
        a = np.tensordot(w, self.gram, 1) + np.diag(1.0 / self.prior_variance(psd_level_m3, slope))
        return np.linalg.solve(a, np.tensordot(w, self.rhs, 1))

    def heights(self, x_m, coefficients: np.ndarray) -> np.ndarray:
        """The Fourier series at ``x_m``.

        Parameters
        ----------
        x_m : array_like
            Positions along the track, m.
        coefficients : numpy.ndarray
            Cosine then sine coefficients, m.

        Returns
        -------
        numpy.ndarray
            Heights, m.
        """
        phase = 2 * np.pi * (np.asarray(x_m, dtype=float)[:, None] - self.x_origin_m) * self.wavenumbers[None]
        k = self.wavenumbers.size
        return np.cos(phase) @ coefficients[:k] + np.sin(phase) @ coefficients[k:]

    def profile(self, psd_level_m3: float, slope: float, noise_scale=1.0) -> FadedProfile:
        """The estimated roughness as a rail profile (faded in like the effect's).

        Parameters
        ----------
        psd_level_m3, slope, noise_scale : float
            As for :meth:`coefficients`.

        Returns
        -------
        FadedProfile
            The profile, sampled every :data:`PROFILE_SPACING_M`.
        """
        x = self.x_origin_m + np.arange(0.0, self.length_m + PROFILE_SPACING_M / 2, PROFILE_SPACING_M)
        r = self.heights(x, self.coefficients(psd_level_m3, slope, noise_scale))
        return FadedProfile(SampledProfile(x, r, source="estimated roughness"), *self.fade)

    def neg_log_likelihood(self, log_psd: float, slope: float, log_scale) -> float:
        """-log p(d | S0, slope, s_b) up to a constant (Woodbury forms, module docstring).

        Parameters
        ----------
        log_psd : float
            log S0 (S0 in m^3).
        slope : float
            The PSD's slope.
        log_scale : float or sequence of float
            log s_b: one for every band, or one per band.

        Returns
        -------
        float
            The negative log-likelihood (inf where the posterior precision is not positive definite).
        """
        log_scale = np.broadcast_to(np.asarray(log_scale, dtype=float), (self.bands,))
        return self._objective(np.concatenate([[log_psd, slope], log_scale]))[0]

    def _objective(self, u: np.ndarray) -> tuple[float, np.ndarray]:
        """The negative log-likelihood at ``u`` = (log S0, slope, log s_1 ... log s_B) and its gradient.

        With ``A = sum_b w_b G_b^T G_b + P^-1`` (``w_b = s_b^-2``), ``mu = A^-1 sum_b w_b G_b^T d_b`` and
        ``Sigma = A^-1``: ``d/dw_b = (|d_b - G_b mu|^2 + tr(Sigma G_b^T G_b) - N_b / w_b) / 2`` and
        ``d/dp_k = (1 / p_k - (mu_k^2 + Sigma_kk) / p_k^2) / 2``, ``p_k`` the prior variances.
        """
        w = np.exp(-2.0 * u[2:])
        p = self.prior_variance(math.exp(u[0]), u[1])
        a = np.tensordot(w, self.gram, 1) + np.diag(1.0 / p)
        try:
            chol = np.linalg.cholesky(a)
        except np.linalg.LinAlgError:
            return math.inf, np.zeros(u.size)
        r = np.tensordot(w, self.rhs, 1)
        y = solve_triangular(chol, r, lower=True)
        mu = solve_triangular(chol, y, lower=True, trans="T")
        quadratic = float(w @ self.energy) - float(y @ y)
        log_det = float(np.sum(np.log(p))) + 2.0 * float(np.sum(np.log(np.diag(chol)))) - float(self.samples @ np.log(w))
        sigma, info = dpotri(chol, lower=True)           # A^-1 from its Cholesky factor (lower triangle)
        if info != 0:
            return math.inf, np.zeros(u.size)
        sigma = np.tril(sigma) + np.tril(sigma, -1).T
        misfit = self.energy - 2.0 * (self.rhs @ mu) + np.einsum("bij,i,j->b", self.gram, mu, mu)
        d_w = 0.5 * (misfit + np.einsum("bij,ij->b", self.gram, sigma) - self.samples / w)
        d_p = 0.5 * (1.0 / p - (mu ** 2 + np.diag(sigma)) / p ** 2)
        log_n = np.tile(np.log(self.wavenumbers), 2)
        grad = np.concatenate([[float(d_p @ p), float(d_p @ (-log_n * p))], d_w * (-2.0 * w)])
        return 0.5 * (quadratic + log_det), grad

    def hyperparameters(self, bounds: dict) -> dict:
        """Maximum-likelihood S0, slope and noise scales with standard deviations (module docstring).

        Parameters
        ----------
        bounds : dict
            (lower, upper) of ``psd_level_m3`` (m^3) and ``slope`` (the effect's parameter bounds).

        Returns
        -------
        dict
            ``psd_level_m3``, ``slope``, ``noise_scale`` (a tuple: one per band), ``noise_scale_common``
            (the one-scale fit's, the start) and the standard deviations ``psd_level_m3_std``,
            ``slope_std`` (inf at a bound).
        """
        lo_p, hi_p = (math.log(b) for b in bounds["psd_level_m3"])
        scale_box = tuple(math.log(b) for b in NOISE_SCALE_BOUNDS)
        box = [(lo_p, hi_p), tuple(bounds["slope"]), scale_box]
        bands = self.bands

        def common(u):
            f, g = self._objective(np.concatenate([u[:2], np.full(bands, u[2])]))
            return f, np.concatenate([g[:2], [g[2:].sum()]])

        starts = [(math.log(s0), sl, 0.0) for s0 in (1e-8, 1e-7) for sl in (2.5, 3.5)]
        first = min((minimize(common, np.clip(u0, [b[0] for b in box], [b[1] for b in box]), jac=True,
                              method="L-BFGS-B", bounds=box) for u0 in starts), key=lambda r: r.fun).x
        box_b = box[:2] + [scale_box] * bands
        u = minimize(self._objective, np.concatenate([first[:2], np.full(bands, first[2])]), jac=True,
                     method="L-BFGS-B", bounds=box_b).x
        std = _hessian_std(lambda v: self._objective(v)[1], u, box_b)
        return {"psd_level_m3": float(math.exp(u[0])), "slope": float(u[1]),
                "noise_scale": tuple(float(v) for v in np.exp(u[2:])), "noise_scale_common": float(math.exp(first[2])),
                "psd_level_m3_std": float(math.exp(u[0]) * std[0]), "slope_std": float(std[1])}

    def rms_m(self, psd_level_m3: float, slope: float, noise_scale=1.0) -> float:
        """RMS height of the posterior mean, m.

        Parameters
        ----------
        psd_level_m3, slope, noise_scale : float
            As for :meth:`coefficients`.

        Returns
        -------
        float
            The RMS, m.
        """
        c = self.coefficients(psd_level_m3, slope, noise_scale)
        return float(math.sqrt(0.5 * float(c @ c)))


def _hessian_std(gradient, u, box, h: float = 1e-3) -> np.ndarray:
    """Standard deviations from the Hessian of a negative log-likelihood, by central differences of its
    ``gradient`` (inf where a parameter sits at its bound or the Hessian is not positive definite)."""
    n = len(u)
    hess = np.empty((n, n))
    for i in range(n):
        e_i = np.eye(n)[i] * h
        hess[:, i] = (gradient(u + e_i) - gradient(u - e_i)) / (2 * h)
    hess = 0.5 * (hess + hess.T)
    try:
        cov = np.linalg.inv(hess)
        std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        if np.any(np.diag(cov) <= 0):
            raise np.linalg.LinAlgError
    except np.linalg.LinAlgError:
        return np.full(n, math.inf)
    at_bound = [min(abs(u[i] - box[i][0]), abs(u[i] - box[i][1])) < 1e-6 for i in range(n)]
    return np.where(at_bound, math.inf, std)


def estimate_roughness(ev, fit_runs, *, fade_m: tuple[float, float]) -> RoughnessEstimate | None:
    """The roughness posterior from the vehicle sensors of ``fit_runs`` (module docstring).

    Parameters
    ----------
    ev : Evaluator
        The runs against the model.
    fit_runs : sequence of int
        The fitted runs (only their data enter).
    fade_m : (float, float)
        The effect's fade-in past the leading wheel's start, m.

    Returns
    -------
    RoughnessEstimate or None
        The posterior; None when those runs have no vehicle sensor.
    """
    models = [ev.models[i] for i in fit_runs]
    if not any(m.body_sensors for m in models):
        return None
    lo = min(m.lead_path_m[0] for m in ev.models) - MARGIN_M
    hi = max(m.lead_path_m[1] for m in ev.models) + MARGIN_M
    step = models[0].scenario.conditions.step_position_m
    lo, hi = max(lo, step - MAX_STRETCH_M / 2), min(hi, step + MAX_STRETCH_M / 2)
    length = hi - lo
    k = np.arange(1, int(length / WAVELENGTH_M[0]) + 1)
    n = k / length
    n = n[(n >= 1.0 / WAVELENGTH_M[1]) & (n <= 1.0 / WAVELENGTH_M[0])]
    start = max(m.lead_path_m[0] for m in ev.models)        # every run starts on a smooth rail
    fade = (start + fade_m[0], start + fade_m[1])
    weight = FadedProfile(SampledProfile(np.array([lo, hi]), np.ones(2)), *fade).weight
    edges = noise_band_edges(ev.band_hz)
    gram = np.zeros((edges.size - 1, 2 * n.size, 2 * n.size))
    rhs = np.zeros((edges.size - 1, 2 * n.size))
    energy, samples, channels = np.zeros(edges.size - 1), np.zeros(edges.size - 1), []
    for i, model in zip(fit_runs, models):
        aligned, _ = ev.aligned(NONE, {}, i)
        for sensor in model.body_sensors:
            name = sensor.name
            if name not in aligned.meas or aligned.quantities.get(name) is None:
                continue
            g, d = _channel_system(model, aligned, sensor.body, aligned.quantities[name], name, n, lo, weight,
                                   (lo, hi))
            sigma = noise_std(aligned.meas[name])
            for b, (g_b, d_b) in enumerate(_banded_rows(g / sigma, d / sigma, aligned.rate_hz, edges)):
                gram[b] += g_b.T @ g_b
                rhs[b] += g_b.T @ d_b
                energy[b] += float(d_b @ d_b)
                samples[b] += d_b.size
            channels.append(f"{model.run.name}/{name}")
    if not channels:
        return None
    groups = merged_bands(samples)
    return RoughnessEstimate(lo, length, n, np.stack([gram[g].sum(axis=0) for g in groups]),
                             np.stack([rhs[g].sum(axis=0) for g in groups]),
                             np.array([energy[g].sum() for g in groups]), np.array([samples[g].sum() for g in groups]),
                             fade, tuple(channels), np.array([(edges[g[0]], edges[g[-1] + 1]) for g in groups]))


def merged_bands(samples: np.ndarray, minimum: int | None = None) -> list[list[int]]:
    """Adjacent noise bands grouped, from the lowest, until each group holds at least ``minimum`` data
    (default :data:`MIN_BAND_SAMPLES`); a short remainder joins the last group.  With fewer data a band's
    own noise scale can trade against the roughness it holds (a free scale per octave on records of 0.1 s
    put S0 4.6 times too high).

    Parameters
    ----------
    samples : numpy.ndarray
        Number of data in each band.
    minimum : int, optional
        The least number of data in a group.

    Returns
    -------
    list of list of int
        The bands of each group, ascending.
    """
    minimum = MIN_BAND_SAMPLES if minimum is None else minimum
    groups, current, held = [], [], 0
    for b, count in enumerate(samples):
        current.append(b)
        held += count
        if held >= minimum:
            groups.append(current)
            current, held = [], 0
    if current:
        if groups:
            groups[-1].extend(current)
        else:
            groups.append(current)
    return groups


def noise_band_edges(band_hz) -> np.ndarray:
    """Edges of the noise bands (Hz): :data:`NOISE_BAND_OCTAVES` wide, from the comparison band's lower
    edge to its upper one, each widened by the band's taper (where the data still hold content).

    Parameters
    ----------
    band_hz : (float, float)
        The comparison band, Hz.

    Returns
    -------
    numpy.ndarray
        The edges, Hz, ascending (the last band may be narrower).
    """
    lo, hi = band_hz[0] * 2.0 ** -DEFAULT_TAPER_OCTAVES, band_hz[1] * 2.0 ** DEFAULT_TAPER_OCTAVES
    count = max(1, math.ceil(math.log2(hi / lo) / NOISE_BAND_OCTAVES - 1e-9))
    edges = lo * 2.0 ** (NOISE_BAND_OCTAVES * np.arange(count + 1))
    edges[-1] = hi
    return edges


def _banded_rows(g: np.ndarray, d: np.ndarray, rate_hz: float, edges: np.ndarray):
    """The rows of (G, d) in the frequency domain, band by band: an orthonormal real FFT along the
    samples (real and imaginary parts as rows, interior bins times sqrt 2, so that energies and Gram
    matrices are those of the samples' over the whole spectrum), split at ``edges``."""
    m = d.size
    big_g, big_d = rfft(g, axis=0, norm="ortho"), rfft(d, norm="ortho")
    f = np.arange(big_d.size) * rate_hz / m
    scale = np.full(f.size, math.sqrt(2.0))
    scale[0] = 1.0
    if m % 2 == 0:
        scale[-1] = 1.0
    for b in range(edges.size - 1):
        sel = (f >= edges[b]) & (f < edges[b + 1]) if b < edges.size - 2 else (f >= edges[b]) & (f <= edges[b + 1])
        yield (np.concatenate([big_g[sel].real, big_g[sel].imag]) * np.tile(scale[sel], 2)[:, None],
               np.concatenate([big_d[sel].real, big_d[sel].imag]) * np.tile(scale[sel], 2))


def _channel_system(model, aligned, body, quantity, name, n, x_origin, weight, stretch):
    """(G, d) of one channel: the basis responses and the residual at the samples whose wheel is on the stretch."""
    from .align import band_gain
    rate = aligned.rate_hz
    t_end = float(aligned.time_s[-1])
    nt = round(t_end * rate) + 2
    n_fft = next_fast_len(nt + int(RING_OUT_S * rate))
    f = rfftfreq(n_fft, 1.0 / rate)
    transfer = np.zeros(f.size, dtype=complex)
    transfer[1:] = roughness_transfer(model.scenario, model.base_passby, f[1:], body, quantity)
    transfer *= band_gain(f, aligned.band_hz)
    t = np.arange(nt) / rate
    x0 = model.lead_path_m[0]
    x = x0 + model.speed_m_s * t
    x_at_samples = x0 + model.speed_m_s * aligned.time_s
    keep = (x_at_samples >= stretch[0]) & (x_at_samples <= stretch[1])
    g = np.empty((int(keep.sum()), 2 * n.size))
    fade = weight(x)
    for j0 in range(0, 2 * n.size, CHUNK):
        cols = np.arange(j0, min(j0 + CHUNK, 2 * n.size))
        k = cols % n.size
        phase = 2 * np.pi * (x[:, None] - x_origin) * n[k][None]
        basis = np.where(cols[None] < n.size, np.cos(phase), np.sin(phase)) * fade[:, None]
        response = irfft(rfft(basis, n_fft, axis=0) * transfer[:, None], n_fft, axis=0)[:nt]
        for c, column in zip(cols, response.T):
            g[:, c] = np.interp(aligned.time_s[keep], t, column)
    d = (aligned.meas[name] - aligned.sim[name])[keep]
    return g, d
