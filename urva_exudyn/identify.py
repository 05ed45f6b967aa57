"""Track parameters from a measured receptance (paper section 2.2, eq. 1-2).

The railpad and ballast stiffness and damping (k_p, d_p, k_b, d_b; and
optionally the sleeper mass m) are fitted by bounded least squares
(``scipy.optimize.least_squares``, trust-region reflective) so that the
model's direct receptance (eq. 1, :mod:`urva_exudyn.track_receptance`) matches the
measured one:

* residuals: ln|H_model| - ln|H_measured| at every used frequency (a relative
  error, the same weight at 10 Hz and at 1500 Hz), plus the wrapped phase
  difference in radians when the measurement has a phase;
* unknowns: the logarithms of scale factors on the starting track's
  properties, bounded to a factor ``bound_factor`` either way, so the
  parameters stay positive and the problem is well scaled;
* uncertainty: the covariance s^2 (J^T J)^-1 of the log-parameters at the
  optimum (s^2 = residual sum of squares / (m - n)), turned into a standard
  deviation of each value by the delta method (std = value * std(ln value)).

A fit uses at most ``max_points`` log-spaced frequencies of the measurement
(200 by default: a finer grid does not move the optimum but costs one sparse
solve per frequency and evaluation); the reported residual is the RMS of the
residuals over all measured frequencies.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.optimize

from .csvfile import read_csv
from .errors import InputError
from .track_receptance import Receptance, linearise_track, receptance
from .track import Track

__all__ = ["RECEPTANCE_COLUMNS", "read_receptance_csv", "TrackIdentification", "identify_track"]

#: fitted quantity (the scale keyword of :func:`~urva_exudyn.track_receptance.receptance`) -> (Support field, JSON key)
_PARAMETERS = {
    "k_pad": ("k_pad_n_per_m", "k_pad_n_per_m"),
    "c_pad": ("c_pad_n_s_per_m", "c_pad_n_s_per_m"),
    "k_ballast": ("k_ballast_n_per_m", "k_ballast_n_per_m"),
    "c_ballast": ("c_ballast_n_s_per_m", "c_ballast_n_s_per_m"),
    "sleeper_mass": ("sleeper_mass_kg", "sleeper_mass_kg"),
}


#: the columns of a measured receptance: the required ones, then the optional phase
RECEPTANCE_COLUMNS = ("frequency_hz", "magnitude_m_per_n", "phase_rad")


def read_receptance_csv(path: str | Path) -> Receptance:
    """Read a measured receptance: ``frequency_hz,magnitude_m_per_n[,phase_rad]`` with a header line.

    The file follows the project's CSV rules (:mod:`urva_exudyn.csvfile`):
    columns in any order, other columns ignored with a warning naming them,
    a byte-order mark, CRLF line ends, ``#`` comments and blank lines
    accepted.  Errors name the file, the line and the column: a file that is
    not UTF-8 text or not comma-separated, a missing column, a value that is
    not a number, NaN, a non-positive magnitude or frequency, or a frequency
    that does not increase.  Without a phase column the phase is NaN and the
    fit uses the magnitude only.

    Parameters
    ----------
    path : str or Path
        The CSV file; frequency in Hz, magnitude in m/N, phase in rad.

    Returns
    -------
    Receptance
        The measured receptance (``position="measured"``), in m/N.

    Raises
    ------
    InputError
        Naming the file, the line and the column, for any of the problems above,
        or when the file has fewer than 3 data rows.
    """
    expected = "frequency_hz,magnitude_m_per_n[,phase_rad]"
    table = read_csv(path, expected)
    table.require(RECEPTANCE_COLUMNS[:2], expected)
    table.warn_unused(RECEPTANCE_COLUMNS, f"unknown columns (known: {', '.join(RECEPTANCE_COLUMNS)})")
    if len(table) < 3:
        raise InputError(f"has {len(table)} data rows; a fit needs at least 3", source=table.source)
    column = {name: table.numbers(name) for name in RECEPTANCE_COLUMNS if name in table.names}
    frequency, magnitude = column["frequency_hz"], column["magnitude_m_per_n"]
    for i in np.flatnonzero(frequency <= 0):
        raise table.error("must be > 0", i, field="frequency_hz", value=float(frequency[i]))
    for i in np.flatnonzero(np.diff(frequency) <= 0):
        raise table.error(f"must increase from row to row (previous row: {frequency[i]:g})", i + 1,
                          field="frequency_hz", value=float(frequency[i + 1]))
    for i in np.flatnonzero(magnitude <= 0):
        raise table.error("must be > 0", i, field="magnitude_m_per_n", value=float(magnitude[i]))
    if "phase_rad" in column:
        return Receptance(frequency_hz=frequency, value_m_per_n=magnitude * np.exp(1j * column["phase_rad"]),
                          position_m=np.nan, position="measured")
    return _MeasuredMagnitude(frequency_hz=frequency, value_m_per_n=magnitude.astype(complex),
                              position_m=np.nan, position="measured")


@dataclass(frozen=True)
class _MeasuredMagnitude(Receptance):
    """A measured receptance without phase (phase reported as NaN)."""

    @property
    def phase_rad(self) -> np.ndarray:
        return np.full(len(self.frequency_hz), np.nan)


def _has_phase(measured: Receptance) -> bool:
    return bool(np.all(np.isfinite(measured.phase_rad)))


@dataclass(frozen=True)
class TrackIdentification:
    """Result of :func:`identify_track`: fitted values, uncertainties, residual, fitted curve.

    Attributes
    ----------
    track : Track
        The starting track with every support's fitted properties scaled.
    values : dict of str to float
        JSON key (``k_pad_n_per_m``, ``c_pad_n_s_per_m``, ``k_ballast_n_per_m``,
        ``c_ballast_n_s_per_m``, optionally ``sleeper_mass_kg``) -> fitted value
        of the middle support, in the key's SI unit (N/m, N s/m, kg).
    std : dict of str to float
        The same keys -> one standard deviation, same units.
    start : dict of str to float
        The same keys -> starting value of the middle support, same units.
    residual : float
        RMS over all measured frequencies of ln|H_model/H_measured| (and of
        the wrapped phase difference in rad when ``used_phase``).
    fitted : Receptance
        The model's receptance with the fitted values, at the measured
        frequencies, in m/N.
    measured : Receptance
        The measured receptance, in m/N.
    used_phase : bool
        Whether the fit used the measured phase.
    iterations : int
        Model evaluations of the fit (those of the finite-difference Jacobian included).
    success : bool
        Whether ``scipy.optimize.least_squares`` reports convergence.
    message : str
        Its message, with the parameters that ended at a bound.
    """

    track: Track                   # the track with the fitted properties
    values: dict[str, float]       # JSON key -> fitted value (SI)
    std: dict[str, float]          # JSON key -> standard deviation (SI)
    start: dict[str, float]        # JSON key -> starting value
    residual: float                # RMS of the residuals over all measured frequencies
    fitted: Receptance
    measured: Receptance
    used_phase: bool
    iterations: int
    success: bool
    message: str

    def summary(self) -> dict:
        """``identified.json`` of the command-line contract."""
        out: dict = {}
        for key, value in self.values.items():
            out[key] = value
            out[f"{key}_std"] = self.std[key]
        out["residual"] = self.residual
        out["residual_definition"] = ("RMS over all measured frequencies of ln|H_model/H_measured|"
                                      + (" and of the wrapped phase difference (rad)" if self.used_phase else ""))
        out["start"] = self.start
        out["used_phase"] = self.used_phase
        out["evaluations"] = self.iterations
        out["converged"] = self.success
        out["solver_message"] = self.message
        out["sleeper_count"] = len(self.track.supports)
        return out

    def track_toml(self) -> str:
        """The starting track file's content with the fitted values (an updated track TOML)."""
        return _track_to_toml(self.track, note="identified by urva identify-track "
                                              f"(residual {self.residual:.4g})")

    def text(self) -> str:
        """The fitted values, their standard deviations and starting values, and the residual, as text."""
        lines = ["identified track parameters (value +- one standard deviation):"]
        for key, value in self.values.items():
            lines.append(f"  {key:22s} {value:12.5g} +- {self.std[key]:.3g}   (start {self.start[key]:.5g})")
        lines.append(f"  residual (RMS)         {self.residual:.4g}")
        return "\n".join(lines)


def identify_track(measured: Receptance, track: Track, *, position: str | float = "sleeper",
                   fit_sleeper_mass: bool = False, bound_factor: float = 20.0, max_points: int = 200,
                   progress: bool = False) -> TrackIdentification:
    """Fit k_pad, c_pad, k_ballast, c_ballast (and the sleeper mass) to ``measured``.

    ``track`` holds the starting values (and the layout of the model track);
    every support's property is scaled by the same factor, so per-sleeper
    overrides keep their ratios.  The model receptance is that of eq. 1 on
    the linearised track; the fit is the least-squares identification of the
    paper's section 2.2, which gives eq. 2 for Haeren.  See the module
    docstring for the method.

    Parameters
    ----------
    measured : Receptance
        The measured receptance (:func:`read_receptance_csv`), in m/N; its
        phase is fitted when it has one.
    track : Track
        The starting values and the layout of the model track.
    position : str or float, optional
        Where the receptance is taken: ``"sleeper"`` (above the middle
        sleeper), ``"midspan"`` (mid-bay after it), or a position along the
        track in m.
    fit_sleeper_mass : bool, optional
        Also fit the sleeper mass.
    bound_factor : float, optional
        Each property stays within a factor ``bound_factor`` of its starting
        value, either way (> 1).
    max_points : int, optional
        The fit uses at most this many log-spaced measured frequencies.
    progress : bool, optional
        Print a line every 10 model evaluations.

    Returns
    -------
    TrackIdentification
        Fitted values with standard deviations, the residual and both curves.

    Raises
    ------
    InputError
        When ``bound_factor`` is not > 1, when the starting pad or ballast
        damping is not > 0, or when ``position`` is not valid.
    """
    if bound_factor <= 1:
        raise InputError("must be > 1", field="bound_factor", value=bound_factor)
    names = ["k_pad", "c_pad", "k_ballast", "c_ballast"] + (["sleeper_mass"] if fit_sleeper_mass else [])
    for name in ("c_pad", "c_ballast"):
        if getattr(track.supports[0], _PARAMETERS[name][0]) <= 0:
            raise InputError("must be > 0 as a starting value for the fit", source=track.source,
                             field=f"supports.{_PARAMETERS[name][0]}", value=0.0)
    linear = linearise_track(track)
    use_phase = _has_phase(measured)
    fit_rows = _log_spaced_subset(measured.frequency_hz, max_points)
    fit_measured = _take(measured, fit_rows)

    def residuals(log_scales: np.ndarray, data: Receptance) -> np.ndarray:
        scales = dict(zip(names, np.exp(log_scales)))
        model = receptance(linear, data.frequency_hz, position, **scales)
        return _residual_vector(model, data, use_phase)

    counter = {"n": 0}

    def fun(log_scales):
        counter["n"] += 1
        if progress and counter["n"] % 10 == 0:
            print(f"  identify-track: {counter['n']} model evaluations", flush=True)
        return residuals(log_scales, fit_measured)

    bound = np.log(bound_factor)
    solution = scipy.optimize.least_squares(fun, np.zeros(len(names)), bounds=(-bound, bound),
                                            method="trf", x_scale=1.0, diff_step=1e-4)
    log_std = _log_parameter_std(solution)
    scales = dict(zip(names, np.exp(solution.x)))
    fitted_track = track.scaled(**{_PARAMETERS[n][0]: f for n, f in scales.items()})
    reference = track.supports[track.middle_support_index()]
    fitted_reference = fitted_track.supports[track.middle_support_index()]
    values, std, start = {}, {}, {}
    for name, sigma in zip(names, log_std):
        field, key = _PARAMETERS[name]
        values[key] = getattr(fitted_reference, field)
        std[key] = values[key] * sigma
        start[key] = getattr(reference, field)
    at_bound = np.isclose(np.abs(solution.x), bound, rtol=1e-3)
    message = solution.message
    if np.any(at_bound):
        message += "; at a bound: " + ", ".join(n for n, b in zip(names, at_bound) if b)
    full = residuals(solution.x, measured)
    fitted = receptance(linear, measured.frequency_hz, position, **scales)
    return TrackIdentification(track=fitted_track, values=values, std=std, start=start,
                               residual=float(np.sqrt(np.mean(full ** 2))), fitted=fitted, measured=measured,
                               used_phase=use_phase, iterations=counter["n"], success=bool(solution.success),
                               message=message)


def _residual_vector(model: Receptance, data: Receptance, use_phase: bool) -> np.ndarray:
    magnitude = np.log(model.magnitude_m_per_n) - np.log(data.magnitude_m_per_n)
    if not use_phase:
        return magnitude
    phase = np.angle(np.exp(1j * (model.phase_rad - data.phase_rad)))
    return np.concatenate([magnitude, phase])


def _log_parameter_std(solution) -> np.ndarray:
    """Standard deviation of the log-parameters from the Jacobian at the optimum."""
    jac = solution.jac
    dof = max(jac.shape[0] - jac.shape[1], 1)
    s2 = 2.0 * solution.cost / dof
    try:
        covariance = np.linalg.inv(jac.T @ jac) * s2
    except np.linalg.LinAlgError:
        return np.full(jac.shape[1], np.inf)
    return np.sqrt(np.clip(np.diag(covariance), 0.0, None))


def _log_spaced_subset(frequency_hz: np.ndarray, max_points: int) -> np.ndarray:
    if len(frequency_hz) <= max_points:
        return np.arange(len(frequency_hz))
    targets = np.geomspace(frequency_hz[0], frequency_hz[-1], max_points)
    return np.unique(np.searchsorted(frequency_hz, targets).clip(0, len(frequency_hz) - 1))


def _take(data: Receptance, rows: np.ndarray) -> Receptance:
    return dataclasses.replace(data, frequency_hz=data.frequency_hz[rows], value_m_per_n=data.value_m_per_n[rows])


def _track_to_toml(track: Track, note: str = "") -> str:
    """A track TOML file for ``track`` (regular layouts as spacing x count, others as positions)."""
    first = track.supports[0]
    positions = track.positions_m
    regular = np.allclose(positions, positions[0] + track.nominal_spacing_m * np.arange(len(positions))) \
        and abs(positions[0]) < 1e-12
    rail = track.rail
    lines = [f"# {note}" if note else "# track written by urva-exudyn", f"# starting file: {track.source}", "",
             "[rail]", f"youngs_modulus_pa = {rail.youngs_modulus_pa!r}",
             f"second_moment_m4 = {rail.second_moment_m4!r}", f"area_m2 = {rail.area_m2!r}",
             f"density_kg_m3 = {rail.density_kg_m3!r}", "", "[supports]",
             f"spacing_m = {track.nominal_spacing_m!r}"]
    if regular:
        lines.append(f"count = {len(positions)}")
    else:
        lines.append("positions_m = [" + ", ".join(repr(float(x)) for x in positions) + "]")
    lines += [f"elements_per_bay = {track.elements_per_bay}", f"end_overhang_m = {track.end_overhang_m!r}"]
    fields = ("k_pad_n_per_m", "c_pad_n_s_per_m", "k_ballast_n_per_m", "c_ballast_n_s_per_m", "sleeper_mass_kg")
    lines += [f"{f} = {float(getattr(first, f))!r}" for f in fields]
    for index, support in enumerate(track.supports):
        changed = {f: getattr(support, f) for f in fields if not np.isclose(getattr(support, f), getattr(first, f))}
        if changed or support.missing:
            lines += ["", "[[supports.override]]", f"index = {index}"]
            lines += [f"{f} = {float(v)!r}" for f, v in changed.items()]
            if support.missing:
                lines.append("missing = true")
    lines += ["", "[sleeper]", f"width_m = {track.sleeper_width_m!r}", f"length_m = {track.sleeper_length_m!r}", ""]
    return "\n".join(lines)
