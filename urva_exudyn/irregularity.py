"""Rail-head and wheel geometry: the wheel-centre path over an irregular rail.

Paper section 4: the reference excitation is "a stepwise discontinuity of 1 mm
height by 5 mm length", and Figure 11 marks four contact phases of the
circular wheel with it: encounter, start of running-on, end of running-on,
departure.  This module turns rail-head and wheel geometry into the vertical
path of the wheel centre that the Hertz contact (``contact.py``) sees.

Conventions (SI units, vertical up):

* A rail profile is the height r(x) of the rail head above nominal, in m, as
  a function of the position x along the track.  Every profile is a small
  frozen dataclass with a vectorised ``height(x)`` and ``breakpoints(lo, hi)``
  (its corners and kinks, where the envelope must look exactly).  At a
  discontinuity the *upper* value is taken (the rail material includes the
  corner), so a wheel pivots on the corner itself.
* A wheel is described by its lower contour c(xi; x_c): the height of the
  wheel's boundary above the lowest point of the perfect circular wheel, at
  horizontal offset xi from the centre, when the centre is at x_c.  For a
  circle c = R - sqrt(R^2 - xi^2); a flat raises c over its chord.  The wheel
  rolls without slip in +x: a material point's angle from the downward
  vertical (positive towards +x) is psi(x_c) = psi(0) - x_c / R.
* The wheel-centre path is the envelope of the rigid wheel over the rigid
  rail, relative to a perfect wheel on a perfect rail:

      z_c(x_c) = max over xi of [ r(x_c + xi) - c(xi; x_c) ]

  and the contact point is x_c + xi at the maximum.  Positive z_c lifts the
  wheel.  The maximum is taken over a uniform grid of offsets
  (``candidate_spacing_m``) plus, exactly, the profile's breakpoints, the
  flat's two corners and xi = 0, so that piecewise-constant profiles (the
  step, a stepped joint without ramp) with a circular or flatted wheel are
  exact to round-off; elsewhere the grid error is at most
  spacing^2 / 8 * (|r''| + 1/R) (about 4e-9 m for 1e-4 m and a smooth rail).

Interpretation of the paper's step (documented here because the paper gives
only "1 mm height by 5 mm length"): a raised rectangular segment of height h
and length l on the rail head from x_s to x_s + l.  A wheel of radius R
touches the front corner when its centre is sqrt(2 R h - h^2) before it
(encounter), pivots on it until its centre is above it (start of running-on),
rolls on the top until x_s + l (end of running-on), pivots on the rear corner
and lands sqrt(2 R h - h^2) after it (departure); see
:func:`step_contact_phases`.  During a pivot on a corner at x_k the centre
follows the arc z_c = sqrt(R^2 - (x_k - x_c)^2) - (R - h).

Flat: depth d, exact chord 2 sqrt(2 R d - d^2) (the often quoted sqrt(8 R d)
is its first-order form), half angle alpha = arccos(1 - d / R).  On a smooth
rail the centre drops to -d when the flat is centred at the bottom, and
follows z_c = R (cos(alpha - |psi|) - 1) for |psi| < alpha, once per
revolution (every 2 pi R of travel).
"""
from __future__ import annotations

import array
import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from .errors import InputError
from .tomlio import Table

__all__ = [
    "RailProfile", "SmoothRail", "Step", "step_profile", "SteppedJoint", "DippedJoint", "Roughness",
    "SampledProfile", "ProfileSum", "read_profile_csv", "profile_from_table",
    "profiles_from_tables", "roughness_psd",
    "CircularWheel", "FlattedWheel", "Wheel",
    "StepContactPhases", "step_contact_phases",
    "CentrePath", "centre_path", "CentrePathTable", "tabulate_centre_path",
]

_EMPTY = np.empty(0)


def _bad(problem: str, field_name: str, value, source: str | None = None) -> InputError:
    return InputError(problem, source=source, field=field_name, value=value, has_value=True)


def _require_finite(name: str, value: float, *, positive: bool = False, nonzero: bool = False,
                    nonnegative: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
            or not math.isfinite(float(value)):
        raise _bad("must be a finite number", name, value)
    if positive and not value > 0:
        raise _bad("must be > 0", name, value)
    if nonnegative and not value >= 0:
        raise _bad("must be >= 0", name, value)
    if nonzero and value == 0:
        raise _bad("must be nonzero", name, value)


# ---------------------------------------------------------------------------
# Rail-head profiles
# ---------------------------------------------------------------------------

@runtime_checkable
class RailProfile(Protocol):
    """Height of the rail head above nominal (m) along the track."""

    def height(self, x: np.ndarray) -> np.ndarray:
        """Vectorised height r(x) in m; upper value at discontinuities."""

    def breakpoints(self, x_lo: float, x_hi: float) -> np.ndarray:
        """Sorted positions in [x_lo, x_hi] of corners, kinks and extrema."""


class _ProfileOps:
    """``a + b`` gives the sum of two profiles."""

    def __add__(self, other):
        if not isinstance(other, RailProfile):
            return NotImplemented
        return ProfileSum((self, other))

    def __radd__(self, other):
        if other == 0:           # lets sum([...]) work
            return self
        return NotImplemented


def _in_range(points, x_lo: float, x_hi: float) -> np.ndarray:
    points = np.asarray(points, dtype=float)
    return np.sort(points[(points >= x_lo) & (points <= x_hi)])


@dataclass(frozen=True)
class SmoothRail(_ProfileOps):
    """A perfect rail head: r(x) = 0."""

    def height(self, x):
        return np.zeros_like(np.asarray(x, dtype=float))

    def breakpoints(self, x_lo, x_hi):
        return _EMPTY


@dataclass(frozen=True)
class Step(_ProfileOps):
    """The paper's stepwise discontinuity (section 4): a raised rectangular segment.

    r(x) = height_m on [position_m, position_m + length_m] (closed: the wheel
    pivots on the corners), 0 elsewhere.  A negative height is a groove, open
    interval (the corners then belong to the nominal rail).
    """

    position_m: float
    height_m: float
    length_m: float

    def __post_init__(self):
        _require_finite("position_m", self.position_m)
        _require_finite("height_m", self.height_m, nonzero=True)
        _require_finite("length_m", self.length_m, positive=True)

    def height(self, x):
        x = np.asarray(x, dtype=float)
        a, b = self.position_m, self.position_m + self.length_m
        inside = (x >= a) & (x <= b) if self.height_m > 0 else (x > a) & (x < b)
        return np.where(inside, self.height_m, 0.0)

    def breakpoints(self, x_lo, x_hi):
        return _in_range([self.position_m, self.position_m + self.length_m], x_lo, x_hi)

    def contact_phases(self, radius_m: float) -> "StepContactPhases":
        """The four contact phases of a circular wheel of radius ``radius_m``."""
        return step_contact_phases(radius_m, self.height_m, self.length_m, self.position_m)


def step_profile(position_m: float, height_m: float, length_m: float) -> RailProfile:
    """The scenario's step (``[conditions]`` step_position_m, step_height_m, step_length_m).

    A zero height or a zero length means no step: a :class:`SmoothRail`.
    """
    if height_m == 0 or length_m == 0:
        _require_finite("position_m", position_m)
        return SmoothRail()
    return Step(position_m, height_m, length_m)


@dataclass(frozen=True)
class SteppedJoint(_ProfileOps):
    """A permanent height change ``height_m`` at ``position_m`` (a misaligned rail joint).

    Without ramp: r = 0 before, r = height_m after (upper value at the joint).
    With ``ramp_length_m`` > 0 the change is linear from position_m to
    position_m + ramp_length_m (a ground-off joint).
    """

    position_m: float
    height_m: float
    ramp_length_m: float = 0.0

    def __post_init__(self):
        _require_finite("position_m", self.position_m)
        _require_finite("height_m", self.height_m, nonzero=True)
        _require_finite("ramp_length_m", self.ramp_length_m, nonnegative=True)

    def height(self, x):
        x = np.asarray(x, dtype=float)
        h, x0 = self.height_m, self.position_m
        if self.ramp_length_m > 0:
            return h * np.clip((x - x0) / self.ramp_length_m, 0.0, 1.0)
        after = x >= x0 if h > 0 else x > x0
        return np.where(after, h, 0.0)

    def breakpoints(self, x_lo, x_hi):
        return _in_range([self.position_m, self.position_m + self.ramp_length_m], x_lo, x_hi)


@dataclass(frozen=True)
class DippedJoint(_ProfileOps):
    """A dip of ``depth_m`` (> 0, downwards) and total length ``length_m`` centred on ``position_m``.

    shape = "v": r = -depth (1 - |x - x0| / (L/2)) for |x - x0| <= L/2;
    shape = "cosine": r = -depth (1 + cos(2 pi (x - x0) / L)) / 2 for |x - x0| <= L/2.
    """

    position_m: float
    depth_m: float
    length_m: float
    shape: str = "cosine"

    def __post_init__(self):
        _require_finite("position_m", self.position_m)
        _require_finite("depth_m", self.depth_m, positive=True)
        _require_finite("length_m", self.length_m, positive=True)
        if self.shape not in ("v", "cosine"):
            raise _bad("must be one of v, cosine", "shape", self.shape)

    def height(self, x):
        u = (np.asarray(x, dtype=float) - self.position_m) / (0.5 * self.length_m)
        inside = np.abs(u) <= 1.0
        if self.shape == "v":
            depth = 1.0 - np.abs(u)
        else:
            depth = 0.5 * (1.0 + np.cos(np.pi * u))
        return np.where(inside, -self.depth_m * depth, 0.0)

    def breakpoints(self, x_lo, x_hi):
        half = 0.5 * self.length_m
        return _in_range([self.position_m - half, self.position_m, self.position_m + half], x_lo, x_hi)


def roughness_psd(n_cycles_per_m, psd_level_m3: float, slope: float,
                  reference_wavenumber_cycles_per_m: float = 1.0) -> np.ndarray:
    """One-sided roughness PSD S(n) = S0 (n / n0)^(-slope), in m^2/(cycle/m) = m^3."""
    n = np.asarray(n_cycles_per_m, dtype=float)
    return psd_level_m3 * (n / reference_wavenumber_cycles_per_m) ** (-slope)


@dataclass(frozen=True)
class Roughness(_ProfileOps):
    """Random rail-head roughness with a one-sided power-law PSD, reproducible from a seed.

    Parametrisation: S(n) = psd_level_m3 * (n / n0)^(-slope) in m^2/(cycle/m)
    for wavenumbers n (cycles/m) between 1/wavelength_max_m and
    1/wavelength_min_m, zero outside; n0 = reference_wavenumber_cycles_per_m.
    The variance is the integral of S over the band.

    Realisation by random-phase summation over the record L = x_end_m - x_start_m:
    r(x) = sum_k A_k cos(2 pi n_k (x - x_start) + phi_k) with n_k = k / L in the
    band, A_k = sqrt(2 S(n_k) / L) (deterministic amplitudes), phi_k uniform in
    [0, 2 pi) from ``numpy.random.default_rng(seed)``; evaluated by inverse FFT
    on ``sample_spacing_m`` (default wavelength_min_m / 20, so that linear
    interpolation between samples costs at most about 1.2 % of the shortest
    wavelength's amplitude) and linearly interpolated.  The profile is periodic
    with period L (seamless), so give x_start_m, x_end_m covering the track.
    """

    psd_level_m3: float
    slope: float
    seed: int
    wavelength_min_m: float
    wavelength_max_m: float
    x_start_m: float
    x_end_m: float
    reference_wavenumber_cycles_per_m: float = 1.0
    sample_spacing_m: float | None = None
    _x: np.ndarray = field(init=False, repr=False, compare=False)
    _r: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        _require_finite("psd_level_m3", self.psd_level_m3, positive=True)
        _require_finite("slope", self.slope)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise _bad("must be an integer >= 0", "seed", self.seed)
        _require_finite("wavelength_min_m", self.wavelength_min_m, positive=True)
        _require_finite("wavelength_max_m", self.wavelength_max_m, positive=True)
        _require_finite("x_start_m", self.x_start_m)
        _require_finite("x_end_m", self.x_end_m)
        _require_finite("reference_wavenumber_cycles_per_m", self.reference_wavenumber_cycles_per_m,
                        positive=True)
        if self.wavelength_max_m <= self.wavelength_min_m:
            raise _bad(f"must be > wavelength_min_m = {self.wavelength_min_m:g}", "wavelength_max_m",
                       self.wavelength_max_m)
        length = self.x_end_m - self.x_start_m
        if length < self.wavelength_max_m:
            raise _bad(f"the record x_end_m - x_start_m must be at least wavelength_max_m = "
                       f"{self.wavelength_max_m:g} m", "x_end_m", self.x_end_m)
        spacing = self.sample_spacing_m if self.sample_spacing_m is not None else self.wavelength_min_m / 20
        _require_finite("sample_spacing_m", spacing, positive=True)
        if spacing > self.wavelength_min_m / 4:
            raise _bad(f"must be <= wavelength_min_m / 4 = {self.wavelength_min_m / 4:g} m",
                       "sample_spacing_m", spacing)
        n_samples = int(math.ceil(length / spacing))
        if n_samples > 50_000_000:
            raise _bad(f"needs {n_samples} samples; shorten the record or raise sample_spacing_m",
                       "sample_spacing_m", spacing)
        k = np.arange(n_samples // 2 + 1)
        n = k / length
        band = (n >= 1.0 / self.wavelength_max_m) & (n <= 1.0 / self.wavelength_min_m)
        rng = np.random.default_rng(int(self.seed))
        phases = rng.uniform(0.0, 2.0 * np.pi, size=int(band.sum()))
        amplitude = np.sqrt(2.0 * self.psd(n[band]) / length)
        spectrum = np.zeros(k.size, dtype=complex)
        spectrum[band] = 0.5 * n_samples * amplitude * np.exp(1j * phases)
        r = np.fft.irfft(spectrum, n=n_samples)
        x = self.x_start_m + length * np.arange(n_samples + 1) / n_samples
        object.__setattr__(self, "_x", x)
        object.__setattr__(self, "_r", np.append(r, r[0]))

    def psd(self, n_cycles_per_m) -> np.ndarray:
        """The asked one-sided PSD in m^3 (zero outside the wavelength band)."""
        n = np.asarray(n_cycles_per_m, dtype=float)
        inside = (n >= 1.0 / self.wavelength_max_m) & (n <= 1.0 / self.wavelength_min_m)
        with np.errstate(divide="ignore"):
            s = roughness_psd(np.where(inside, n, 1.0), self.psd_level_m3, self.slope,
                              self.reference_wavenumber_cycles_per_m)
        return np.where(inside, s, 0.0)

    @property
    def rms_m(self) -> float:
        """RMS of the realisation (sqrt of the sum of A_k^2 / 2)."""
        return float(np.sqrt(np.mean(self._r[:-1] ** 2)))

    @property
    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """(x, r) of the realisation over one period (copies)."""
        return self._x.copy(), self._r.copy()

    def _wrap(self, x):
        length = self.x_end_m - self.x_start_m
        return self.x_start_m + np.mod(np.asarray(x, dtype=float) - self.x_start_m, length)

    def height(self, x):
        return np.interp(self._wrap(x), self._x, self._r)

    def breakpoints(self, x_lo, x_hi):
        spacing = self._x[1] - self._x[0]
        first = math.ceil((x_lo - self.x_start_m) / spacing - 1e-9)
        last = math.floor((x_hi - self.x_start_m) / spacing + 1e-9)
        if last < first:
            return _EMPTY
        return self.x_start_m + spacing * np.arange(first, last + 1)


@dataclass(frozen=True)
class SampledProfile(_ProfileOps):
    """Any sampled rail-head profile, linearly interpolated; end values held outside the samples."""

    x_m: np.ndarray
    height_m: np.ndarray
    source: str = "<array>"

    def __post_init__(self):
        x = np.asarray(self.x_m, dtype=float)
        r = np.asarray(self.height_m, dtype=float)
        if x.ndim != 1 or r.shape != x.shape or x.size < 2:
            raise InputError("x_m and height_m must be 1D of equal length >= 2", source=self.source)
        if not np.all(np.isfinite(x)) or not np.all(np.isfinite(r)):
            raise InputError("x_m and height_m must be finite (no NaN)", source=self.source)
        if np.any(np.diff(x) <= 0):
            raise InputError("x_m must be strictly increasing", source=self.source)
        x.setflags(write=False)
        r.setflags(write=False)
        object.__setattr__(self, "x_m", x)
        object.__setattr__(self, "height_m", r)

    def height(self, x):
        return np.interp(np.asarray(x, dtype=float), self.x_m, self.height_m)

    def breakpoints(self, x_lo, x_hi):
        lo = np.searchsorted(self.x_m, x_lo, side="left")
        hi = np.searchsorted(self.x_m, x_hi, side="right")
        return self.x_m[lo:hi]

    def __eq__(self, other):
        return (isinstance(other, SampledProfile) and np.array_equal(self.x_m, other.x_m)
                and np.array_equal(self.height_m, other.height_m))

    __hash__ = None


@dataclass(frozen=True)
class FadedProfile(_ProfileOps):
    """A rail profile faded in by a raised cosine from 0 at ``x_a_m`` to full at ``x_b_m``.

    A pass-by starts from the static equilibrium on a smooth rail, so a
    roughness over the whole track has to begin just after the wheels' start
    positions.
    """

    inner: RailProfile
    x_a_m: float
    x_b_m: float

    def __post_init__(self):
        _require_finite("x_a_m", self.x_a_m)
        _require_finite("x_b_m", self.x_b_m)
        if self.x_b_m <= self.x_a_m:
            raise _bad(f"must be > x_a_m = {self.x_a_m:g}", "x_b_m", self.x_b_m)

    def weight(self, x) -> np.ndarray:
        """The fade factor, 0 before ``x_a_m``, 1 after ``x_b_m``."""
        s = np.clip((np.asarray(x, dtype=float) - self.x_a_m) / (self.x_b_m - self.x_a_m), 0.0, 1.0)
        return 0.5 - 0.5 * np.cos(np.pi * s)

    def height(self, x):
        return self.weight(x) * self.inner.height(x)

    def breakpoints(self, x_lo, x_hi):
        own = np.array([self.x_a_m, self.x_b_m])
        return np.unique(np.concatenate([self.inner.breakpoints(x_lo, x_hi), own[(own >= x_lo) & (own <= x_hi)]]))


@dataclass(frozen=True)
class ProfileSum(_ProfileOps):
    """The sum of several rail profiles (e.g. a step on a rough rail)."""

    parts: tuple

    def __post_init__(self):
        flat = []
        for part in self.parts:
            if not isinstance(part, RailProfile):
                raise _bad("every part must be a rail profile", "parts", part)
            flat.extend(part.parts if isinstance(part, ProfileSum) else (part,))
        object.__setattr__(self, "parts", tuple(flat))

    def height(self, x):
        x = np.asarray(x, dtype=float)
        total = np.zeros_like(x)
        for part in self.parts:
            total = total + part.height(x)
        return total

    def breakpoints(self, x_lo, x_hi):
        if not self.parts:
            return _EMPTY
        return np.unique(np.concatenate([p.breakpoints(x_lo, x_hi) for p in self.parts]))


# -- readers --------------------------------------------------------------

def read_profile_csv(path: str | Path, *, position_m: float = 0.0, scale: float = 1.0) -> SampledProfile:
    """Read a sampled rail-head profile from a CSV with the columns ``x_m,height_m`` (SI units).

    ``position_m`` is added to x, ``scale`` multiplies the heights.  Errors
    (missing file, missing or unknown column, a non-number, NaN, fewer than
    two rows, x not strictly increasing) raise InputError naming the file, the
    line and the column.
    """
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("file not found", source=source) from None
    except OSError as exc:
        raise InputError(f"cannot read file ({exc.strerror})", source=source) from None
    rows = list(csv.reader(text.splitlines()))
    # skip blank and comment lines, keep 1-based line numbers
    numbered = [(i + 1, row) for i, row in enumerate(rows) if row and not row[0].lstrip().startswith("#")
                and any(cell.strip() for cell in row)]
    if not numbered:
        raise InputError("empty file: expected a header x_m,height_m and data rows", source=source)
    header_line, header = numbered[0]
    names = [cell.strip() for cell in header]
    for needed in ("x_m", "height_m"):
        if needed not in names:
            raise InputError(f"missing column {needed!r} (header is {','.join(names)}; expected x_m,height_m)",
                             source=source, line=header_line)
    unknown = [n for n in names if n not in ("x_m", "height_m")]
    if unknown:
        raise InputError(f"unknown column {unknown[0]!r} (allowed: x_m, height_m)", source=source,
                         line=header_line)
    ix, ih = names.index("x_m"), names.index("height_m")
    data = numbered[1:]
    if len(data) < 2:
        raise InputError("needs at least two data rows", source=source, line=header_line)
    values = np.empty((len(data), 2))
    lines = np.array([line for line, _ in data])
    for j, (line, row) in enumerate(data):          # file reading, not a hot path
        if len(row) != len(names):
            raise InputError(f"has {len(row)} fields, the header has {len(names)}", source=source, line=line)
        for col, (k, name) in enumerate(((ix, "x_m"), (ih, "height_m"))):
            try:
                values[j, col] = float(row[k])
            except ValueError:
                raise InputError("is not a number", source=source, line=line, field=name,
                                 value=row[k].strip(), has_value=True) from None
    bad = ~np.isfinite(values)
    if bad.any():
        j, col = np.argwhere(bad)[0]
        raise InputError("must be a finite number (NaN or inf found)", source=source, line=int(lines[j]),
                         field=("x_m", "height_m")[col], value=float(values[j, col]), has_value=True)
    steps = np.diff(values[:, 0])
    if np.any(steps <= 0):
        j = int(np.argmax(steps <= 0)) + 1
        raise InputError(f"x_m must be strictly increasing (previous row has {values[j - 1, 0]!r})",
                         source=source, line=int(lines[j]), field="x_m", value=float(values[j, 0]),
                         has_value=True)
    return SampledProfile(values[:, 0] + position_m, values[:, 1] * scale, source)


_KINDS = ("step", "stepped_joint", "dipped_joint", "roughness", "csv")


def profile_from_table(table: Table) -> RailProfile:
    """One ``[[irregularity]]`` entry of a scenario as a rail profile.

    Keys by ``kind`` (SI units):

    * ``step``: position_m, height_m (nonzero), length_m
    * ``stepped_joint``: position_m, height_m (nonzero), ramp_length_m (default 0)
    * ``dipped_joint``: position_m, depth_m, length_m, shape ("cosine" default, or "v")
    * ``roughness``: psd_level_m3, slope, seed, wavelength_min_m, wavelength_max_m,
      x_start_m, x_end_m, reference_wavenumber_cycles_per_m (default 1),
      sample_spacing_m (default wavelength_min_m / 20)
    * ``csv``: path (relative to the scenario file), position_m (added to x, default 0),
      scale (multiplies heights, default 1)
    """
    kind = table.string("kind", choices=_KINDS)

    def nonzero(key):
        value = table.number(key)
        if value == 0:
            raise table.error(key, "must be nonzero", value)
        return value

    if kind == "step":
        profile = Step(table.number("position_m"), nonzero("height_m"), table.positive("length_m"))
    elif kind == "stepped_joint":
        profile = SteppedJoint(table.number("position_m"), nonzero("height_m"),
                               table.nonnegative("ramp_length_m", 0.0))
    elif kind == "dipped_joint":
        profile = DippedJoint(table.number("position_m"), table.positive("depth_m"),
                              table.positive("length_m"), table.string("shape", "cosine", choices=("cosine", "v")))
    elif kind == "roughness":
        lam_min = table.positive("wavelength_min_m")
        lam_max = table.positive("wavelength_max_m")
        if lam_max <= lam_min:
            raise table.error("wavelength_max_m", f"must be > wavelength_min_m = {lam_min:g}", lam_max)
        x_start = table.number("x_start_m")
        x_end = table.number("x_end_m")
        if x_end - x_start < lam_max:
            raise table.error("x_end_m", f"must be >= x_start_m + wavelength_max_m = {x_start + lam_max:g}",
                              x_end)
        spacing = table.positive("sample_spacing_m") if table.has("sample_spacing_m") else None
        table.raw("sample_spacing_m", None)          # listed among the allowed keys
        if spacing is not None and spacing > lam_min / 4:
            raise table.error("sample_spacing_m", f"must be <= wavelength_min_m / 4 = {lam_min / 4:g}", spacing)
        profile = Roughness(table.positive("psd_level_m3"), table.number("slope"),
                            table.integer("seed", minimum=0), lam_min, lam_max, x_start, x_end,
                            table.positive("reference_wavenumber_cycles_per_m", 1.0), spacing)
    else:
        raw_path = table.string("path")
        base = Path(table.source).parent if table.source and Path(table.source).suffix else Path(".")
        path = Path(raw_path)
        if not path.is_absolute():
            path = base / path
        profile = read_profile_csv(path, position_m=table.number("position_m", 0.0),
                                   scale=table.number("scale", 1.0))
    table.finish()
    return profile


def profiles_from_tables(tables: list[Table]) -> RailProfile:
    """All ``[[irregularity]]`` entries of a scenario, summed (a smooth rail when there are none)."""
    profiles = [profile_from_table(t) for t in tables]
    if not profiles:
        return SmoothRail()
    return profiles[0] if len(profiles) == 1 else ProfileSum(tuple(profiles))


# ---------------------------------------------------------------------------
# Wheels
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class CircularWheel:
    """A perfectly circular wheel of radius ``radius_m``: c(xi) = R - sqrt(R^2 - xi^2)."""

    radius_m: float

    def __post_init__(self):
        _require_finite("radius_m", self.radius_m, positive=True)

    @property
    def max_lift_m(self) -> float:
        """Upper bound of the contour at xi = 0 (0 for a circle)."""
        return 0.0

    def contour(self, xi, x_centre):
        """Height (m) of the lower contour above the perfect wheel's lowest point, at offset xi."""
        xi = np.asarray(xi, dtype=float)
        r = self.radius_m
        return r - np.sqrt(np.maximum(r * r - xi * xi, 0.0))

    def corners(self, x_centre) -> np.ndarray:
        """Horizontal offsets of the contour's corners, shape (N, 0) for a circle."""
        return np.empty((np.size(x_centre), 0))


@dataclass(frozen=True)
class FlattedWheel:
    """A wheel of radius R with one flat of depth ``depth_m``, rolling without slip in +x.

    ``angle_rad`` is the angle of the flat's centre from the downward vertical
    (positive towards +x) when the wheel centre is at x = 0; at x_c it is
    psi(x_c) = angle_rad - x_c / R, so the flat is centred under the wheel
    at x_c = R (angle_rad + 2 pi k).  The flat is the exact chord of length
    2 sqrt(2 R d - d^2) (first order: sqrt(8 R d)), half angle
    alpha = arccos(1 - d / R).
    """

    radius_m: float
    depth_m: float
    angle_rad: float = 0.0

    def __post_init__(self):
        _require_finite("radius_m", self.radius_m, positive=True)
        _require_finite("depth_m", self.depth_m, positive=True)
        _require_finite("angle_rad", self.angle_rad)
        if self.depth_m >= 0.5 * self.radius_m:
            raise _bad(f"must be < radius_m / 2 = {0.5 * self.radius_m:g}", "depth_m", self.depth_m)

    @classmethod
    def from_length(cls, radius_m: float, length_m: float, angle_rad: float = 0.0) -> "FlattedWheel":
        """A flat given by its chord length: d = R - sqrt(R^2 - (length/2)^2)."""
        _require_finite("length_m", length_m, positive=True)
        if length_m >= math.sqrt(3.0) * radius_m:      # depth < R / 2
            raise _bad(f"must be < sqrt(3) radius_m = {math.sqrt(3.0) * radius_m:g}", "length_m", length_m)
        return cls(radius_m, radius_m - math.sqrt(radius_m ** 2 - 0.25 * length_m ** 2), angle_rad)

    @property
    def half_angle_rad(self) -> float:
        return math.acos(1.0 - self.depth_m / self.radius_m)

    @property
    def chord_m(self) -> float:
        """Exact chord length 2 sqrt(2 R d - d^2)."""
        return 2.0 * math.sqrt(2.0 * self.radius_m * self.depth_m - self.depth_m ** 2)

    @property
    def max_lift_m(self) -> float:
        return self.depth_m

    def flat_angle(self, x_centre) -> np.ndarray:
        """Angle psi of the flat's centre from the downward vertical, wrapped to [-pi, pi)."""
        psi = self.angle_rad - np.asarray(x_centre, dtype=float) / self.radius_m
        return np.mod(psi + np.pi, 2.0 * np.pi) - np.pi

    def bottom_positions(self, x_start: float, x_end: float) -> np.ndarray:
        """Wheel-centre positions in [x_start, x_end] at which the flat is centred under the wheel."""
        period = 2.0 * np.pi * self.radius_m
        x_first = self.radius_m * self.angle_rad
        k = np.arange(math.ceil((x_start - x_first) / period), math.floor((x_end - x_first) / period) + 1)
        return x_first + period * k

    def contour(self, xi, x_centre):
        """Lower contour above the perfect wheel's lowest point: the circle, or the chord where higher."""
        xi = np.asarray(xi, dtype=float)
        r, d = self.radius_m, self.depth_m
        psi = self.flat_angle(x_centre)
        cos_psi, sin_psi = np.cos(psi), np.sin(psi)
        circle = r - np.sqrt(np.maximum(r * r - xi * xi, 0.0))
        lower = cos_psi > 1e-9
        # chord line p . n = R - d with n = (sin psi, -cos psi): y = -(R - d - xi sin psi) / cos psi
        with np.errstate(divide="ignore", invalid="ignore"):
            chord = r - (r - d - xi * sin_psi) / np.where(lower, cos_psi, 1.0)
        return np.where(lower, np.maximum(circle, chord), circle)

    def corners(self, x_centre) -> np.ndarray:
        """Horizontal offsets (N, 2) of the flat's two corners; NaN where a corner is on the upper half."""
        psi = np.atleast_1d(self.flat_angle(x_centre))
        ends = psi[:, None] + np.array([-1.0, 1.0]) * self.half_angle_rad
        offsets = self.radius_m * np.sin(ends)
        return np.where(np.cos(ends) > 0, offsets, np.nan)


Wheel = CircularWheel | FlattedWheel


# ---------------------------------------------------------------------------
# Step contact phases (Figure 11)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class StepContactPhases:
    """Wheel-centre positions (m) of the four contact phases of Figure 11."""

    encounter_m: float
    running_on_start_m: float
    running_on_end_m: float
    departure_m: float

    def as_array(self) -> np.ndarray:
        return np.array([self.encounter_m, self.running_on_start_m, self.running_on_end_m, self.departure_m])

    def times_s(self, speed_m_s: float, x_start_m: float = 0.0) -> np.ndarray:
        """Times at which a wheel starting at ``x_start_m`` at speed ``speed_m_s`` reaches the phases."""
        return (self.as_array() - x_start_m) / speed_m_s


def step_contact_phases(radius_m: float, height_m: float, length_m: float,
                        position_m: float = 0.0) -> StepContactPhases:
    """Analytic phases of a circular wheel (radius R) over a raised step (h, l) at x_s (section 4).

    encounter x_s - sqrt(2 R h - h^2); start of running-on x_s (centre above the
    front corner); end of running-on x_s + l; departure x_s + l + sqrt(2 R h - h^2).
    """
    _require_finite("radius_m", radius_m, positive=True)
    _require_finite("height_m", height_m, positive=True)
    _require_finite("length_m", length_m, positive=True)
    if height_m >= radius_m:
        raise _bad(f"must be < radius_m = {radius_m:g}", "height_m", height_m)
    reach = math.sqrt(2.0 * radius_m * height_m - height_m ** 2)
    return StepContactPhases(position_m - reach, position_m, position_m + length_m,
                             position_m + length_m + reach)


# ---------------------------------------------------------------------------
# Wheel-centre path (envelope)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class CentrePath:
    """Wheel-centre offset z_m (m, up) over a perfect wheel on a perfect rail, and the contact point."""

    x_centre_m: np.ndarray
    z_m: np.ndarray
    contact_x_m: np.ndarray


def _candidates(profile: RailProfile, x_lo: float, x_hi: float, spacing: float) -> np.ndarray:
    grid = spacing * np.arange(math.floor(x_lo / spacing), math.ceil(x_hi / spacing) + 1)
    return np.union1d(grid, profile.breakpoints(x_lo, x_hi))


_BUDGET = 2_000_000   # elements of the (rows x candidates) work array per block


def _envelope_block(profile, wheel, xc, spacing):
    """Envelope for sorted centre positions ``xc`` (one block)."""
    radius = wheel.radius_m
    lo_x, hi_x = float(xc[0]), float(xc[-1])
    # exact candidates first: xi = 0 and the wheel's corners
    xi_extra = np.concatenate([np.zeros((xc.size, 1)), wheel.corners(xc)], axis=1)
    ok_extra = np.isfinite(xi_extra)
    xi_extra = np.where(ok_extra, xi_extra, 0.0)
    x_extra = xc[:, None] + xi_extra
    v_extra = profile.height(x_extra) - wheel.contour(xi_extra, xc[:, None])
    v_extra = np.where(ok_extra, v_extra, -np.inf)
    best_extra = np.argmax(v_extra, axis=1)
    rows_all = np.arange(xc.size)
    z = v_extra[rows_all, best_extra]
    contact = x_extra[rows_all, best_extra]
    # window half-width per row: an offset xi can beat the best exact candidate v only if
    # max r - (R - sqrt(R^2 - xi^2)) >= v (the wheel contour is never below the circle)
    reach_block = radius
    for _ in range(3):
        cand = _candidates(profile, lo_x - reach_block, hi_x + reach_block, spacing)
        r_max = float(profile.height(cand).max()) if cand.size else 0.0
        gap = np.maximum(r_max - z, 0.0) * 1.001 + 1e-12
        h = np.minimum(gap, radius)
        reach = np.sqrt(np.maximum(2.0 * radius * h - h * h, 0.0))
        new = float(reach.max())
        if new >= reach_block:
            break
        reach_block = new
    cand = _candidates(profile, lo_x - reach_block, hi_x + reach_block, spacing)
    if cand.size == 0:
        return z, contact
    r_cand = profile.height(cand)
    first = np.searchsorted(cand, xc - reach, side="left")
    last = np.searchsorted(cand, xc + reach, side="right")
    count = last - first
    busy = np.nonzero(count > 0)[0]
    if busy.size == 0:
        return z, contact
    width = int(count[busy].max())
    rows = max(1, _BUDGET // width)
    for start in range(0, busy.size, rows):
        sel = busy[start:start + rows]
        x = xc[sel]
        idx = first[sel, None] + np.arange(width)[None, :]
        valid = idx < last[sel, None]
        idx = np.minimum(idx, cand.size - 1)
        x_grid = cand[idx]
        value = r_cand[idx] - wheel.contour(x_grid - x[:, None], x[:, None])
        value = np.where(valid, value, -np.inf)
        best = np.argmax(value, axis=1)
        v = value[np.arange(sel.size), best]
        better = v > z[sel]
        z[sel[better]] = v[better]
        contact[sel[better]] = x_grid[np.arange(sel.size), best][better]
    return z, contact


def centre_path(profile: RailProfile, wheel: Wheel, x_centre_m, *,
                candidate_spacing_m: float = 1e-4, block: int = 4096) -> CentrePath:
    """Wheel-centre path z_c(x_c) of a (possibly flatted, rotating) wheel over a rail profile.

    z_c = max over xi of [r(x_c + xi) - c(xi; x_c)] (module docstring): the
    envelope of the rigid wheel contour over the rigid rail head, relative to a
    perfect wheel on a perfect rail, positive up; contact_x is where the maximum
    is attained (ties, e.g. a flat lying on a flat rail, go to xi = 0, then to
    the wheel's corners, then to the lowest x).  This is the rigid, quasi-static
    geometry: whether the wheel follows it (or loses contact after a flat or a
    step) is for the Hertz contact and the dynamics to say.
    Vectorised over x_c, in blocks of ``block`` positions.  The maximum is
    exact at the profile's breakpoints, the wheel's corners and xi = 0; between
    them it is taken on a grid of ``candidate_spacing_m`` (error at most
    spacing^2 / 8 * (|r''| + 1/R)).
    """
    _require_finite("candidate_spacing_m", candidate_spacing_m, positive=True)
    xc = np.asarray(x_centre_m, dtype=float)
    shape = xc.shape
    xc = xc.ravel()
    if not np.all(np.isfinite(xc)):
        raise _bad("must be finite", "x_centre_m", "contains NaN or inf")
    order = np.argsort(xc, kind="stable")
    xs = xc[order]
    z = np.empty(xs.size)
    contact = np.empty(xs.size)
    for start in range(0, xs.size, block):
        sl = slice(start, start + block)
        z[sl], contact[sl] = _envelope_block(profile, wheel, xs[sl], candidate_spacing_m)
    z_out = np.empty_like(z)
    c_out = np.empty_like(contact)
    z_out[order] = z
    c_out[order] = contact
    return CentrePath(xc.reshape(shape), z_out.reshape(shape), c_out.reshape(shape))


@dataclass(frozen=True, eq=False)
class CentrePathTable:
    """The wheel-centre path tabulated on a uniform grid, for fast interpolation in the contact law.

    z(x) is the piecewise-linear interpolant of the samples; its error against
    the exact envelope is at most dx^2/8 |z''| on smooth parts and
    dx/4 |jump of dz/dx| across a kink (an encounter or departure: slope jump
    sqrt(2 R h - h^2)/(R - h) ~ 0.077 for R = 0.34 m, h = 1 mm, i.e. 1.9e-7 m at dx = 1e-5 m).
    Outside [x_start_m, x_end_m] the end values are held.
    """

    x_start_m: float
    dx_m: float
    z_m: np.ndarray
    contact_x_m: np.ndarray

    @property
    def x_m(self) -> np.ndarray:
        return self.x_start_m + self.dx_m * np.arange(self.z_m.size)

    @property
    def x_end_m(self) -> float:
        return self.x_start_m + self.dx_m * (self.z_m.size - 1)

    def z_at(self, x) -> np.ndarray:
        """Interpolated z_c (m), vectorised."""
        u = np.clip((np.asarray(x, dtype=float) - self.x_start_m) / self.dx_m, 0.0, self.z_m.size - 1)
        i = np.minimum(u.astype(np.int64), self.z_m.size - 2)
        t = u - i
        return (1.0 - t) * self.z_m[i] + t * self.z_m[i + 1]

    def slope_at(self, x) -> np.ndarray:
        """dz_c/dx of the interpolant (segment slope; 0 outside the table)."""
        x = np.asarray(x, dtype=float)
        u = (x - self.x_start_m) / self.dx_m
        i = np.clip(np.floor(u).astype(np.int64), 0, self.z_m.size - 2)
        slope = (self.z_m[i + 1] - self.z_m[i]) / self.dx_m
        return np.where((u < 0) | (u > self.z_m.size - 1), 0.0, slope)

    def contact_x_at(self, x) -> np.ndarray:
        """Contact point x (m) at centre position x: the sample at or before x, shifted with the centre.

        Not interpolated: the contact point jumps (e.g. from under the centre
        to the step's front corner at encounter).
        """
        x = np.asarray(x, dtype=float)
        i = np.clip(np.floor((x - self.x_start_m) / self.dx_m + 1e-9).astype(np.int64), 0, self.z_m.size - 1)
        return self.contact_x_m[i] + (x - (self.x_start_m + self.dx_m * i))

    @property
    def interpolation_error_estimate_m(self) -> float:
        """A-posteriori bound of the linear-interpolation error, max (|d2z_i| + |d2z_i+1|) / 4.

        A kink of slope jump s inside a cell spreads s dx over the second
        differences of its two nodes and costs at most s dx / 4; a smooth part
        costs z'' dx^2 / 8, a quarter of this estimate.
        """
        if self.z_m.size < 4:
            return 0.0
        d2 = np.abs(np.diff(self.z_m, 2))
        return float(np.max(d2[:-1] + d2[1:]) / 4.0)

    def value(self, x: float) -> float:
        """Scalar z_c(x), no numpy overhead: for a per-step contact callback."""
        u = (x - self.x_start_m) / self.dx_m
        n = len(self._zlist) - 1
        if u <= 0.0:
            return self._zlist[0]
        if u >= n:
            return self._zlist[n]
        i = int(u)
        t = u - i
        return self._zlist[i] + t * (self._zlist[i + 1] - self._zlist[i])

    def __post_init__(self):
        # array.array: 8 bytes per sample, and indexing returns a Python float without numpy overhead
        object.__setattr__(self, "_zlist", array.array("d", np.asarray(self.z_m, dtype=float).tobytes()))


def tabulate_centre_path(profile: RailProfile, wheel: Wheel, x_start_m: float, x_end_m: float,
                         resolution_m: float = 1e-5, *, candidate_spacing_m: float | None = None
                         ) -> CentrePathTable:
    """Tabulate :func:`centre_path` on a uniform grid of ``resolution_m`` over [x_start_m, x_end_m].

    ``candidate_spacing_m`` is the envelope's offset grid (default 1e-4 m,
    see :func:`centre_path`).
    """
    for name, value in (("x_start_m", x_start_m), ("x_end_m", x_end_m)):
        _require_finite(name, value)
    _require_finite("resolution_m", resolution_m, positive=True)
    if x_end_m <= x_start_m:
        raise _bad(f"must be > x_start_m = {x_start_m:g}", "x_end_m", x_end_m)
    n = int(math.ceil((x_end_m - x_start_m) / resolution_m - 1e-9)) + 1
    if n > 20_000_000:
        raise _bad(f"gives {n} samples; use a coarser resolution or a shorter range", "resolution_m",
                   resolution_m)
    dx = (x_end_m - x_start_m) / (n - 1)
    spacing = candidate_spacing_m if candidate_spacing_m is not None else 1e-4
    x = x_start_m + dx * np.arange(n)
    path = centre_path(profile, wheel, x, candidate_spacing_m=spacing)
    return CentrePathTable(float(x_start_m), float(dx), path.z_m, path.contact_x_m)
