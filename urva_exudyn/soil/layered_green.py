"""Surface vertical Green's function of a layered halfspace, by wavenumber integration.

u_z(r, f) / P = (1 / 2 pi) int_0^inf F(k, omega) J0(k r) k dk, with F the
vertical surface flexibility of ``layered.py``.  How it is evaluated:

1. **Near-field subtraction.**  At large k the profile looks like its top
   material as a halfspace, g(k) = G1* k F(k) -> f(z), z = k_s1*^2 / k^2,
   f(z) = -z sqrt(1 - chi^2 z) / ((2 - z)^2 - 4 sqrt((1 - chi^2 z)(1 - z)))
   = sum c_n z^n (c_0 = 1 - nu; c_n from a Cauchy integral on |z| = 1/4).
   c_0 and the next ``expansion_terms`` powers are subtracted as
   c_0 + sum b_m psi_m(k), psi_m = (k/a) / ((k/a)^2 + 1)^(m + 1/2),
   a = |k_s1*|, whose transforms are closed forms: c_0 / r (Boussinesq) and
   a T_m(a r), T_1 = e^-x, T_2 = (1 + x) e^-x / 3, T_3 = (x^2 + 3x + 3) e^-x / 15.
   The remainder R = g - c_0 - sum b_m psi_m decays like (k_s1 / k)^8 and like
   exp(-2 k z_1) (z_1 the depth of the first interface): it is integrated up to
   k = max(3 k_s1, 8 / z_1).
2. **Scaled grids.**  Per frequency the remainder's transform is tabulated on
   r_i = i h, h = min(c_s,min / (20 f), z_1 / 8, r_max / 60), and the
   wavenumbers are k_j = kappa_j / h with one set of dimensionless nodes
   kappa_j for every frequency: the matrix J0(kappa_j i) is then the same for
   all frequencies (one per table length n, a power of two; cached), and a
   frequency costs the kernel at its n_k nodes and one matrix-vector product.
   The kernel (elementwise 2 x 2 block algebra with many temporaries) runs in
   chunks of :data:`KERNEL_CHUNK_VALUES` values, which stay in the processor's
   cache: 1.9-2.4 times faster than one pass over a block of frequencies, to
   rounding the same (``benchmarks/bench_soil_layered.py``, (c)).
3. **Contour.**  The path rises from k = 0 into the first quadrant
   (Im kappa = delta (1 - exp(-kappa / (2 delta))), delta = 2.5 / n, so that
   |J0| grows at most e^2.5 over the table) and comes back to the real axis
   beyond the surface-wave poles (kappa > 1.3 kappa_s,min) -- or, when every
   layer has a loss factor >= 0.03, soon after the region where the damping
   alone keeps the poles off the axis.  The poles (below the real axis
   with damping, on it without) are passed above, so an undamped profile is
   integrated exactly (outgoing waves), without an artificial damping.
   Gauss-Legendre panels of 8 nodes, each at most twice as wide as its
   distance to the nearest possible pole and at most 10 / n wide (J0(kappa i)
   changes its phase by at most 10 rad over a panel: error ~1e-7).
4. **Interpolation.**  The table is read with 4-point Lagrange
   interpolation (error ~1e-4 at 20 points per shear wavelength).
5. **Statics.**  f = 0 is evaluated at an imaginary frequency
   (k_s = 0.001 i / r_max, elastic moduli): no poles, screening error ~1e-3.

The subdisk's own compliance is eq. 3 for the top material plus the layering's
correction at r = 0, (1 / 2 pi) int (k F - k F_top) dk (it decays like exp(-2 k z_1)),
so that a profile whose layers all equal the halfspace gives the exact
halfspace's subdisk method (``lamb.py``, eq. 3 self-term) to integration accuracy.

Tables are cached per (profile, frequency, r range) in a bounded
least-recently-used cache (:data:`CACHE_VALUES` complex values, grown by ``prepare`` up to
:data:`PREPARED_VALUES_MAX`); Bessel
matrices of up to :data:`CACHED_MATRIX_ENTRIES` entries are cached (8 at
most, 128 MB each), larger ones are computed in row blocks at each use.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.special

from ..kept import Kept
from .greens import disk_compliance
from .layered import LayeredSoil
from .layered_stiffness import moduli, root, vertical_flexibility
from .params import Soil

__all__ = ["CACHE_VALUES", "PREPARED_VALUES_MAX", "KERNEL_CHUNK_VALUES", "SLOWEST_GROUP_FRACTION", "CACHED_MATRIX_ENTRIES", "Quadrature",
           "DEFAULT_QUADRATURE", "TABLES", "LayeredGreen"]

#: Bound on the complex values held by the table cache at first (128 MB).
CACHE_VALUES = 2**23
#: :meth:`LayeredGreen.prepare` grows the cache's bound up to this many values (512 MB) when the
#: frequencies asked for need more: tables made ahead and dropped before use would be made again
#: one block at a time, with the large Bessel matrices recomputed for each block
PREPARED_VALUES_MAX = 2**25
#: Slowest arrival for the padding of a record: this fraction of the slowest Rayleigh speed
#: (group velocities of a layered ground fall below its phase velocities).
SLOWEST_GROUP_FRACTION = 0.7
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)


@dataclass(frozen=True)
class Quadrature:
    """Integration parameters (module docstring); the defaults are the tested ones.

    Attributes
    ----------
    points_per_wavelength : float
        Table points per wavelength of the slowest shear wave: step
        h <= c_s,min / (points_per_wavelength f).
    layer_step_fraction : float
        Step h at most this fraction of the depth z_1 of the first interface.
    xi_max : float
        The remainder is integrated up to xi_max times the top material's k_s ...
    layer_decay : float
        ... or up to layer_decay / z_1, whichever is larger.
    contour_height : float
        Height of the contour above the real axis, delta = contour_height / n
        (n the table length): |J0| grows at most exp(contour_height).
    panel_phase : float
        Gauss-Legendre panels at most panel_phase / n wide (the phase change
        of J0(kappa i) over a panel, rad).
    expansion_terms : int
        Terms of the large-k expansion subtracted beyond Boussinesq's (at most 3).
    wave_region : float
        The contour comes back to the real axis beyond wave_region times the
        largest surface-wave wavenumber (kappa_s,min).
    """

    points_per_wavelength: float = 20.0
    layer_step_fraction: float = 0.125
    xi_max: float = 3.0
    layer_decay: float = 8.0
    contour_height: float = 2.5
    panel_phase: float = 10.0
    expansion_terms: int = 3
    wave_region: float = 1.3

    @property
    def kappa_max(self) -> float:
        """Upper end of the integral in dimensionless wavenumber kappa = k h."""
        return max(self.xi_max * 2 * math.pi / self.points_per_wavelength,
                   self.layer_decay * self.layer_step_fraction)

    @property
    def kappa_waves(self) -> float:
        """Largest dimensionless wavenumber of a pole or branch point."""
        return self.wave_region * 2 * math.pi / self.points_per_wavelength


DEFAULT_QUADRATURE = Quadrature()


@functools.lru_cache(maxsize=64)
def _expansion(chi: float, terms: int) -> np.ndarray:
    """c_0 ... c_terms of f(z) = sum c_n z^n (module docstring), chi = Cs/Cp."""
    n_points, radius = 64, 0.25
    z = radius * np.exp(2j * np.pi * np.arange(n_points) / n_points)
    d = (2 - z) ** 2 - 4 * np.sqrt((1 - chi**2 * z) * (1 - z))
    f = -z * np.sqrt(1 - chi**2 * z) / d
    coefficients = np.fft.fft(f) / n_points / radius ** np.arange(n_points)
    return coefficients[:terms + 1]


def _shape_coefficients(d: np.ndarray, terms: int) -> np.ndarray:
    """b_1..b_M with sum_m b_m psi_m = sum_n d_n (a/k)^(2n) + O((a/k)^(2M+2)); d (terms, ...)."""
    b = np.zeros_like(d)
    for n in range(1, terms + 1):
        acc = d[n - 1].copy()
        for m in range(1, n):
            acc = acc - b[m - 1] * scipy.special.binom(-(m + 0.5), n - m)
        b[n - 1] = acc
    return b


def _shapes(k, a, terms):
    x = k / a
    return [x / (x * x + 1) ** (m + 0.5) for m in range(1, terms + 1)]


def _shape_transforms(x, terms):
    e = np.exp(-x)
    out = [e, (1 + x) * e / 3, (x * x + 3 * x + 3) * e / 15]
    return out[:terms]


@functools.lru_cache(maxsize=16)
def _design(n: int, eta_design: float, q: Quadrature):
    """Dimensionless contour nodes, weights (Jacobian included), and the number of complex nodes first."""
    delta = q.contour_height / n
    kw = q.kappa_waves
    k_end = kw if eta_design == 0 else min(kw, 2 * delta / eta_design)
    w_j0 = q.panel_phase / n

    def height(x):
        taper = np.where(x <= k_end, 1.0, np.where(x >= 1.5 * k_end, 0.0,
                                                   0.5 * (1 + np.cos(2 * np.pi * (x - k_end) / k_end))))
        dtaper = np.where((x > k_end) & (x < 1.5 * k_end),
                          -0.5 * np.sin(2 * np.pi * (x - k_end) / k_end) * 2 * np.pi / k_end, 0.0)
        rise = 1 - np.exp(-x / (2 * delta))
        drise = np.exp(-x / (2 * delta)) / (2 * delta)
        return delta * rise * taper, delta * (drise * taper + rise * dtaper)

    edges = [0.0, 1e-6 * delta]
    while edges[-1] < q.kappa_max:
        x = edges[-1]
        im, _ = height(np.array(x))
        distance = float(im) + 0.5 * eta_design * x + max(0.0, x - kw)
        edges.append(min(x + min(w_j0, max(2 * distance, 1e-6 * delta)), q.kappa_max))
    edges = np.asarray(edges)
    lo, width = edges[:-1], np.diff(edges)
    x = (lo[:, None] + 0.5 * width[:, None] * (_GL_X[None, :] + 1)).ravel()
    w = (0.5 * width[:, None] * _GL_W[None, :]).ravel()
    im, dim = height(x)
    nodes, weights = x + 1j * im, w * (1 + 1j * dim)
    n_complex = int(np.count_nonzero(im > 0))
    order = np.argsort(im == 0, kind="stable")     # complex nodes first (they lie at small kappa)
    return nodes[order], weights[order], n_complex


@functools.lru_cache(maxsize=8)
def _bessel_matrix(n: int, eta_design: float, q: Quadrature):
    """J0(kappa_j i), i < n: (complex block, real block)."""
    nodes, _, n_c = _design(n, eta_design, q)
    i = np.arange(n, dtype=float)[:, None]
    return scipy.special.jv(0, i * nodes[None, :n_c]), scipy.special.j0(i * nodes[None, n_c:].real)


#: Bessel matrices up to this many entries are cached; larger ones (long ranges at high frequency
#: on soft soil) are computed block by block at each use, so memory stays bounded
CACHED_MATRIX_ENTRIES = 2**24


def _transform(n: int, eta_design: float, q: Quadrature, nodes, n_c):
    """x (n_f, n_k) -> (n, n_f): sum_j J0(kappa_j i) x_j, by the cached matrix or in row blocks."""
    if n * nodes.size <= CACHED_MATRIX_ENTRIES:
        j_c, j_r = _bessel_matrix(n, eta_design, q)
        return lambda x: j_c @ x[:, :n_c].T + _real_times_complex(j_r, x[:, n_c:].T)

    def blocks(x):
        out = np.empty((n, x.shape[0]), dtype=complex)
        step = max(1, 2**22 // nodes.size)
        for i0 in range(0, n, step):
            i = np.arange(i0, min(n, i0 + step), dtype=float)[:, None]
            out[i0:i0 + i.shape[0]] = (scipy.special.jv(0, i * nodes[None, :n_c]) @ x[:, :n_c].T
                                       + _real_times_complex(scipy.special.j0(i * nodes[None, n_c:].real),
                                                             x[:, n_c:].T))
        return out
    return blocks


def _real_times_complex(real: np.ndarray, x: np.ndarray) -> np.ndarray:
    """real @ x for a real matrix and a complex one, as one real product on x's (re, im) pairs:
    numpy's ``real @ x`` would copy ``real`` to complex and take four times the operations."""
    pairs = np.ascontiguousarray(x, dtype=np.complex128).view(np.float64)     # (k, 2 m): re, im pairs
    return (real @ pairs).view(np.complex128)


@dataclass
class _Table:
    step_m: float
    values: np.ndarray        # remainder transform at r_i = i step (1/m, times 1 / (2 pi G1*) later)
    g_top: complex            # G1* (normalisation)
    scale: float              # a = |k_s1*|
    c0: complex
    b: np.ndarray             # (terms,)
    self_correction: complex  # u - u_top at r = 0, in m/N


#: complex values per pass of the wavenumber kernel (:meth:`LayeredGreen._kernel_chunked`)
KERNEL_CHUNK_VALUES = 2**14

#: the tables kept in this process, bounded by their number of complex values
TABLES = Kept(CACHE_VALUES, size=lambda table: table.values.size)


def _r_bucket(r_max: float) -> float:
    return 2.0 ** math.ceil(math.log2(max(r_max, 4.0)))


@dataclass(frozen=True)
class LayeredGreen:
    """The layered halfspace's Green's function (module docstring) for the subdisk method.

    Implements :class:`urva_exudyn.soil.model.GreensFunction`.

    Attributes
    ----------
    profile : LayeredSoil
        Layers over a halfspace.
    damping : bool
        Use the loss factors (complex moduli).
    quadrature : Quadrature
        Integration parameters (default the tested ones).
    name : str
        "layered" (recorded in results).
    """

    profile: LayeredSoil
    damping: bool = True
    quadrature: Quadrature = field(default=DEFAULT_QUADRATURE)
    name: str = "layered"

    # -- the interface of ``model.GreensFunction``
    @property
    def surface(self) -> Soil:
        """The top material as a homogeneous halfspace (Cr of eq. 13)."""
        soil = self.profile.surface
        return soil if self.damping else _undamped_soil(soil)

    @property
    def mesh_speed_m_s(self) -> float:
        """Speed of the shortest wavelength (eq. 11): the slowest material's Rayleigh speed."""
        return self.profile.min_c_rayleigh_m_s

    @property
    def slowest_speed_m_s(self) -> float:
        """Slowest arrival for the padding of a record, m/s (``SLOWEST_GROUP_FRACTION`` of the slowest Cr)."""
        return SLOWEST_GROUP_FRACTION * self.profile.min_c_rayleigh_m_s

    def undamped(self) -> "LayeredGreen":
        """The same profile's Green's function without material damping."""
        return LayeredGreen(self.profile, False, self.quadrature)

    def prepare(self, frequency_hz, distance_max_m: float) -> None:
        """Tabulate every frequency at once (matrix-matrix products; cached).

        The cache's bound grows to hold them all, up to :data:`PREPARED_VALUES_MAX` values.

        Parameters
        ----------
        frequency_hz : array_like
            The frequencies that will be asked for, Hz.
        distance_max_m : float
            The largest distance that will be asked for, m.
        """
        f = np.unique(np.asarray(frequency_hz, dtype=float))
        if f.size:
            needed = self._table_values(f, float(distance_max_m))
            if needed > TABLES.max_size:
                TABLES.max_size = min(PREPARED_VALUES_MAX, needed)
            self._tables(f, float(distance_max_m))

    def point(self, distance_m, frequency_hz, radius_m=None):
        """u_z / P at distance r > 0 of a vertical point force (the subdisk's centre), m/N.

        Read from the cached tables (4-point Lagrange interpolation) plus the
        closed-form transforms of the subtracted terms (module docstring).

        Parameters
        ----------
        distance_m : array_like
            Distance r > 0 from the force, m.
        frequency_hz : array_like
            Frequency, Hz (>= 0); broadcast against ``distance_m``.
        radius_m : float, optional
            Subdisk radius, m; ignored (a point load).

        Returns
        -------
        numpy.ndarray
            Complex compliance, m/N, of the broadcast shape.
        """
        r, f = np.broadcast_arrays(np.asarray(distance_m, dtype=float),
                                   np.asarray(frequency_hz, dtype=float))
        if r.size == 0:
            return np.zeros(r.shape, dtype=complex)
        unique, inverse = np.unique(f, return_inverse=True)
        tables = self._tables(unique, float(r.max()))
        inverse = inverse.reshape(r.shape)
        step = np.array([t.step_m for t in tables])[inverse]
        width = max(t.values.size for t in tables)
        stacked = np.zeros((len(tables), width), dtype=complex)
        for i, t in enumerate(tables):
            stacked[i, :t.values.size] = t.values
        x = r / step
        i0 = np.clip(np.floor(x).astype(int) - 1, 0, None)
        s = x - i0
        weights = (-(s - 1) * (s - 2) * (s - 3) / 6, s * (s - 2) * (s - 3) / 2,
                   -s * (s - 1) * (s - 3) / 2, s * (s - 1) * (s - 2) / 6)
        flat, values = inverse * width + i0, stacked.ravel()
        remainder = sum(w * values[flat + j] for j, w in enumerate(weights))
        a = np.array([t.scale for t in tables])[inverse]
        c0 = np.array([t.c0 for t in tables])[inverse]
        g = np.array([t.g_top for t in tables])[inverse]
        terms = self.quadrature.expansion_terms
        b = np.array([t.b for t in tables])                     # (n_u, terms)
        near = c0 / r + remainder
        for m, shape in enumerate(_shape_transforms(a * r, terms)):
            near = near + b[inverse, m] * a * shape
        return near / (2 * np.pi * g)

    def disk(self, frequency_hz, radius_m):
        """Own compliance of a subdisk: eq. 3 of the top material plus the layering's correction at r = 0.

        Parameters
        ----------
        frequency_hz : array_like
            Frequency, Hz (>= 0).
        radius_m : float or array_like
            Subdisk radius, m.

        Returns
        -------
        numpy.ndarray
            Complex compliance, m/N.
        """
        f = np.asarray(frequency_hz, dtype=float)
        unique, inverse = np.unique(f, return_inverse=True)
        tables = self._tables(unique, 4.0)
        correction = np.array([t.self_correction for t in tables])[inverse.reshape(f.shape)]
        return disk_compliance(f, radius_m, self.surface) + correction

    # -- tables
    def _key(self):
        return (self.profile.key(), self.damping, self.quadrature)

    def _tables(self, frequency_hz: np.ndarray, r_max_m: float) -> list[_Table]:
        """The tables of these (distinct) frequencies covering r <= r_max_m (cached)."""
        bucket = _r_bucket(r_max_m)
        out, todo = [], []
        for k, f in enumerate(frequency_hz):
            found = None
            for b in (bucket * 2.0**j for j in range(6)):
                found = TABLES.get((self._key(), float(f), b))
                if found is not None:
                    break
            out.append(found)
            if found is None:
                todo.append(k)
        if todo:
            made = self._make_tables(np.asarray(frequency_hz)[todo], bucket)
            for k, t in zip(todo, made):
                TABLES.put((self._key(), float(frequency_hz[k]), bucket), t)
                out[k] = t
        return out

    def _table_sizes(self, frequency_hz, r_bucket: float) -> tuple[np.ndarray, np.ndarray]:
        """Values of each frequency's table (a power of two, at least 64), and their steps (m)."""
        steps = self._table_step_m(frequency_hz, r_bucket)
        sizes = np.ceil(r_bucket / steps).astype(int) + 4
        return 2 ** np.ceil(np.log2(np.maximum(sizes, 64))).astype(int), steps

    def _table_values(self, frequency_hz, r_max_m: float) -> int:
        """Complex values of the tables of these frequencies up to r_max_m."""
        return int(self._table_sizes(frequency_hz, _r_bucket(r_max_m))[0].sum())

    def _table_step_m(self, frequency_hz, r_bucket: float) -> np.ndarray:
        """The table step h of each frequency (module docstring, 2.), m."""
        q = self.quadrature
        f = np.asarray(frequency_hz, dtype=float)
        with np.errstate(divide="ignore"):
            wave = np.where(f > 0, self.profile.min_c_s_m_s / (q.points_per_wavelength * f), np.inf)
        depth = self.profile.depths_m[0] if self.profile.layers else np.inf
        return np.minimum(np.minimum(wave, q.layer_step_fraction * depth), r_bucket / 60.0)

    def _eta_design(self) -> float:
        return 0.03 if self.damping and self.profile.min_loss_factor >= 0.03 else 0.0

    def _make_tables(self, frequency_hz: np.ndarray, r_bucket: float) -> list[_Table]:
        q = self.quadrature
        n_bucket, steps = self._table_sizes(frequency_hz, r_bucket)
        eta = self._eta_design()
        tables: list = [None] * frequency_hz.size
        for n in np.unique(n_bucket):
            idx = np.flatnonzero(n_bucket == n)
            nodes, weights, n_c = _design(int(n), eta, q)
            transform = _transform(int(n), eta, q, nodes, n_c)
            block = max(1, 2**21 // nodes.size)
            for static in (True, False):
                chosen = idx[(frequency_hz[idx] == 0) == static]
                for start in range(0, chosen.size, block):
                    sub = chosen[start:start + block]
                    parts = self._kernel_chunked(frequency_hz[sub], steps[sub], nodes, weights, static)
                    values = transform(parts["weighted"]) / steps[sub][None, :]
                    for col, k in enumerate(sub):
                        tables[k] = _Table(float(steps[k]), values[:, col].copy(), parts["g_top"][col],
                                           float(parts["scale"][col]), parts["c0"], parts["b"][:, col],
                                           complex(parts["self"][col]))
        return tables

    def _kernel_chunked(self, frequency_hz, steps, nodes, weights, static: bool) -> dict:
        """:meth:`_kernel` in chunks of :data:`KERNEL_CHUNK_VALUES` values (its many elementwise
        temporaries then stay in the processor's cache), joined."""
        rows = max(1, KERNEL_CHUNK_VALUES // nodes.size)
        parts = [self._kernel(frequency_hz[i:i + rows], steps[i:i + rows], nodes, weights, static)
                 for i in range(0, frequency_hz.size, rows)]
        if len(parts) == 1:
            return parts[0]
        joined = {key: np.concatenate([p[key] for p in parts], axis=-1 if key == "b" else 0)
                  for key in ("weighted", "g_top", "scale", "b", "self")}
        joined["c0"] = parts[0]["c0"]
        return joined

    def _kernel(self, frequency_hz, steps, nodes, weights, static: bool) -> dict:
        """Remainder R at the nodes of each frequency, times the weights; and the per-frequency constants.

        ``static``: the frequencies are all 0, evaluated at an imaginary frequency with elastic
        moduli (module docstring, 5.)."""
        q = self.quadrature
        top = self.profile.media[0]
        damping = self.damping and not static
        if static:
            omega = np.full((frequency_hz.size, 1), -1j * 0.001 * top.c_s_m_s / (60.0 * steps.max()))
        else:
            omega = 2 * np.pi * frequency_hz[:, None]
        k = nodes[None, :] / steps[:, None]
        dk = weights[None, :] / steps[:, None]
        mu, ks2, kp2 = moduli(top, omega, damping)
        mu = np.broadcast_to(np.asarray(mu, dtype=complex), (frequency_hz.size, 1))
        g = mu * k * vertical_flexibility(k, omega, self.profile, damping=damping)     # G1* k F
        c = _expansion(top.c_s_m_s / top.c_p_m_s, q.expansion_terms)
        a = np.abs(root(ks2))                                                        # (n_f, 1)
        d = np.stack([c[n] * (ks2[:, 0] / a[:, 0] ** 2) ** n for n in range(1, q.expansion_terms + 1)])
        b = _shape_coefficients(d, q.expansion_terms)                                # (terms, n_f)
        subtracted = c[0] + sum(b[m][:, None] * s for m, s in enumerate(_shapes(k, a, q.expansion_terms)))
        # the top material's own kernel (Lamb), for the self-term correction
        alpha, beta = root(k * k - kp2), root(k * k - ks2)
        g_top = -ks2 * k * alpha / ((2 * k * k - ks2) ** 2 - 4 * k * k * alpha * beta)
        self_corr = np.sum(dk * (g - g_top), axis=1) / (2 * np.pi * mu[:, 0])
        return {"weighted": weights[None, :] * (g - subtracted), "g_top": mu[:, 0], "scale": a[:, 0],
                "c0": complex(c[0]), "b": b, "self": self_corr}


def _undamped_soil(soil: Soil) -> Soil:
    from dataclasses import replace
    return replace(soil, loss_factor=0.0)
