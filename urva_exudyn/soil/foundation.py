"""Rigid rectangular foundations on the halfspace by subdisks (paper eq. 7-11, Table 2).

A rectangle ``length_x_m`` x ``length_y_m`` centred at the origin is split into
``n_x`` x ``n_y`` equal sub-rectangles; each is replaced by the subdisk of the
same area, radius dr = sqrt(dx dy / pi) (it reproduces the paper's Table 2).  The influence
matrix m_ij (eq. 7) holds the disk compliance (eq. 3) on its diagonal and the
disk Green's function (eq. 4, Table 1) elsewhere.  Rigidity (eq. 8) and force
balance (eq. 9) are solved as: m p = u0 1, sum p = P, i.e.
u0 / P = 1 / (1^T m^-1 1) -- the same solution as the paper's eq. 10, without
its divisions by m_i1.  The double symmetry of the rectangle is used: the
subdisk forces are symmetric about both axes, so only the representatives of
each orbit of the two reflections are unknowns (about a quarter of them).

Mesh convergence: the paper's method converges at first order in the cell
size.  For the sleeper (0.24 m x 2.6 m) on the Haeren soil, the advised mesh
(eq. 11 at 500 Hz, 6x49) and the twice-finer one agree closely in static
compliance but differ by several percent at 500 Hz.
``benchmarks/bench_soil_mesh.py`` measures it: the complex difference
|C - C_2x| / |C_2x| from 0 to 500 Hz for the default, ``self_term="cell"``
and ``richardson=True``, and the sequence of differences per halving (the
README's soil section gives the numbers).  Why, tested numerically by that
benchmark:

* the subdisk self-term (eq. 3 for the disk of equal area, static
  (1 - nu) / (4 G dr) = 0.443 (1 - nu) / (G sqrt(dx dy)) for a square cell)
  is not the mean displacement of a uniformly loaded cell (0.473 (1 - nu) /
  (G sqrt(dx dy)), closed form below, ``rectangle_mean_compliance``): 7 %
  too stiff.  A constant relative error on the self-term is a first-order
  error (the self-term's share of u0 scales with dr / L).  Replacing it
  (``self_term="cell"``) cures the static limit but removes only a small part
  of the difference at 500 Hz: it explains the statics, not the dynamics;
* the coupling terms carry the subdisk radius too: eq. 3 x eq. 4 of a disk
  of radius dr has the factor 1 / (1 + 0.74 i a0(dr)) and the phase offset
  r* = r - 2 dr / pi, both O(dr) (a0 = 0.48 on the advised sleeper mesh at
  500 Hz: 6 % in amplitude, 20 degrees in phase on every coupling term);
* and even a consistent discretisation (the r0 -> 0 point-load limit of
  eq. 3 x eq. 4, every term averaged exactly over both cells, i.e. Galerkin
  with uniformly loaded cells; ``bench_soil_mesh.py --galerkin``) converges
  at first order only: piecewise-constant pressures cannot follow the rigid
  foundation's 1 / sqrt(distance) edge singularity.

Since the error is first order with a clean rate (it halves with each
halving of the cells), ``richardson=True`` extrapolates to zero cell size
from the mesh and its twice-finer one: C = 2 C(h/2) - C(h), the same for the
subdisk forces and every transfer (the extrapolated response is that of a
source set made of the fine subdisks with weight 2 and the coarse ones with
weight -1).  Cost: the twice-finer mesh's solve (four times the subdisks)
and four times the receivers' sources.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse

from ..errors import InputError
from .greens import disk_compliance
from .model import GroundModel, PaperGreen, as_ground_model, mesh_speed_m_s
from .params import Soil

__all__ = ["CACHE_BLOCK_ELEMENTS", "MAX_ASPECT_RATIO", "CELLS_PER_WAVELENGTH", "rectangle_mean_compliance",
           "self_compliance", "MeshWarning", "RectangleMesh", "FoundationResponse", "foundation_response",
           "transfer_to_points", "mesh_problems", "check_mesh", "advise_mesh", "MeshStudy", "mesh_study"]


def rectangle_mean_compliance(length_x_m, length_y_m, soil: Soil):
    """Mean static displacement over a rectangle a x b under a uniform load P, per unit P (m/N).

    Boussinesq's point law w = P (1 - nu) / (2 pi G r) averaged over source and
    receiver points of the rectangle: with d = sqrt(a^2 + b^2),

        w / P = (1 - nu) / (2 pi G a^2 b^2) [2 a^2 b asinh(b/a) + 2 a b^2 asinh(a/b)
                                             + 2 (a^3 + b^3 - d^3) / 3]

    (the integral of (a - u)(b - v) / sqrt(u^2 + v^2) over [0, a] x [0, b],
    times 4).  For a square: 0.4732 (1 - nu) / (G a), against 0.4431 for
    the rigid disk of equal area (eq. 3) and 0.4405 for the rigid square
    (Gazetas).

    Parameters
    ----------
    length_x_m, length_y_m : float or array_like
        Sides a and b of the rectangle, m.
    soil : Soil
        The halfspace (G and nu, eq. 12 and 14).

    Returns
    -------
    numpy.ndarray
        Mean displacement per unit total force, m/N.
    """
    a = np.asarray(length_x_m, dtype=float)
    b = np.asarray(length_y_m, dtype=float)
    d = np.hypot(a, b)
    integral = (2 * a * a * b * np.arcsinh(b / a) + 2 * a * b * b * np.arcsinh(a / b)
                + 2 * (a**3 + b**3 - d**3) / 3)
    return (1 - soil.poisson_ratio) / (2 * np.pi * soil.shear_modulus_pa) * integral / (a * b) ** 2


def self_compliance(frequency_hz, mesh: "RectangleMesh", model: GroundModel):
    """Diagonal of the influence matrix (eq. 7), per frequency.

    ``model.self_term`` "paper": the Green's function's own subdisk compliance
    (eq. 3 for the subdisk of radius dr; with the layering's correction for a
    layered soil).  "cell": the mean static displacement of the uniformly
    loaded sub-rectangle on the surface material plus the dynamic (and
    layering) increment, C_cell(0) + (C(f) - C_disk(0)).

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies, Hz (>= 0).
    mesh : RectangleMesh
        The foundation's mesh (its subdisk radius and cell sides).
    model : GroundModel
        The soil model (its Green's function and ``self_term``).

    Returns
    -------
    numpy.ndarray
        A subdisk's own complex compliance per frequency, m/N.
    """
    dr = mesh.subdisk_radius_m
    own = model.green.disk(frequency_hz, dr)
    if model.self_term == "paper":
        return own
    surface = model.surface
    return (rectangle_mean_compliance(mesh.cell_x_m, mesh.cell_y_m, surface)
            + own - disk_compliance(0.0, dr, surface))


#: Elements of the temporaries of ``transfer_to_points`` (sized for the CPU cache).
CACHE_BLOCK_ELEMENTS = 2**15

#: The rules of section 3.1 / eq. 11.
MAX_ASPECT_RATIO = 4.0
CELLS_PER_WAVELENGTH = 12.0


class MeshWarning(UserWarning):
    """A foundation mesh that breaks the discretisation rules of eq. 11."""


@dataclass(frozen=True)
class RectangleMesh:
    """A rectangle length_x_m x length_y_m (centred at the origin) split into n_x x n_y cells.

    Attributes
    ----------
    length_x_m, length_y_m : float
        The foundation's sides along x and y, m.
    n_x, n_y : int
        Cells along x and along y (each replaced by its equal-area subdisk).

    Raises
    ------
    InputError
        A side that is not a finite length > 0, or a cell count that is not an integer >= 1.
    """

    length_x_m: float
    length_y_m: float
    n_x: int
    n_y: int

    def __post_init__(self):
        for name in ("length_x_m", "length_y_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError("must be a finite length > 0", field=name, value=value)
        for name in ("n_x", "n_y"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise InputError("must be an integer >= 1", field=name, value=value)

    @property
    def cell_x_m(self) -> float:
        """Side dx of a cell along x, m."""
        return self.length_x_m / self.n_x

    @property
    def cell_y_m(self) -> float:
        """Side dy of a cell along y, m."""
        return self.length_y_m / self.n_y

    @property
    def n_subdisks(self) -> int:
        """n_x n_y."""
        return self.n_x * self.n_y

    @property
    def subdisk_radius_m(self) -> float:
        """dr = sqrt(dx dy / pi), the radius of the equal-area subdisk (it reproduces the paper's Table 2)."""
        return math.sqrt(self.cell_x_m * self.cell_y_m / math.pi)

    @property
    def aspect_ratio(self) -> float:
        """Longer over shorter side of a sub-rectangle (must stay below 4, section 3.1)."""
        return max(self.cell_x_m, self.cell_y_m) / min(self.cell_x_m, self.cell_y_m)

    @property
    def equivalent_radius_m(self) -> float:
        """Radius of the disk with the foundation's area."""
        return math.sqrt(self.length_x_m * self.length_y_m / math.pi)

    def centres(self) -> np.ndarray:
        """Subdisk centres (x, y) in m, shape (n_x n_y, 2), index ix * n_y + iy."""
        x = (np.arange(self.n_x) + 0.5) * self.cell_x_m - 0.5 * self.length_x_m
        y = (np.arange(self.n_y) + 0.5) * self.cell_y_m - 0.5 * self.length_y_m
        gx, gy = np.meshgrid(x, y, indexing="ij")
        return np.column_stack([gx.ravel(), gy.ravel()])

    def orbits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Symmetry orbits under x -> -x and y -> -y.

        Returns (orbit of each subdisk (n,), representative subdisk of each
        orbit (n_q,), orbit sizes (n_q,)).
        """
        hx, hy = (self.n_x + 1) // 2, (self.n_y + 1) // 2
        ix, iy = np.meshgrid(np.arange(self.n_x), np.arange(self.n_y), indexing="ij")
        qx = np.minimum(ix, self.n_x - 1 - ix)
        qy = np.minimum(iy, self.n_y - 1 - iy)
        orbit = (qx * hy + qy).ravel()
        rep_x, rep_y = np.meshgrid(np.arange(hx), np.arange(hy), indexing="ij")
        representative = (rep_x * self.n_y + rep_y).ravel()
        sizes = np.bincount(orbit, minlength=hx * hy)
        return orbit, representative, sizes

    def ratio_lambda_dr(self, frequency_hz, soil):
        """lambda_r / dr = Cr / (f dr) (Table 2); Cr the mesh speed of a soil, profile or model.

        Parameters
        ----------
        frequency_hz : float or array_like
            Frequency f, Hz (> 0).
        soil : GroundModel, Soil or LayeredSoil
            The soil (its mesh speed, :func:`urva_exudyn.soil.model.mesh_speed_m_s`).

        Returns
        -------
        numpy.ndarray
            The ratio (dimensionless); eq. 11 asks for at least 12.
        """
        return mesh_speed_m_s(soil) / (np.asarray(frequency_hz, dtype=float) * self.subdisk_radius_m)

    def label(self) -> str:
        """"NXxNY", e.g. "6x49"."""
        return f"{self.n_x}x{self.n_y}"


def _frequencies(frequency_hz) -> np.ndarray:
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise InputError("must be finite frequencies >= 0 (a 1D list)", field="frequency_hz",
                         value=f.tolist() if f.size < 8 else f"{f.size} values")
    return f


@dataclass(frozen=True)
class FoundationResponse:
    """A rigid foundation's response per unit total vertical force, per frequency (eq. 7-10).

    Attributes
    ----------
    mesh : RectangleMesh
        The foundation and its subdisks.
    model : GroundModel
        The soil model that computed it.
    frequency_hz : numpy.ndarray
        (n_f,) frequencies, Hz.
    compliance_m_per_n : numpy.ndarray
        (n_f,) complex u0 / P, m/N (downward displacement per downward force).
    subdisk_force_fraction : numpy.ndarray
        (n_f, n_subdisks) complex P_i / P (summing to 1), subdisks in the order of ``mesh.centres()``.
    fine : FoundationResponse or None
        With ``richardson``: the response on the twice-finer mesh;
        ``compliance_m_per_n`` is then the extrapolation 2 C(h/2) - C(h), and
        ``subdisk_force_fraction`` this mesh's own.
    """

    mesh: RectangleMesh
    model: GroundModel
    frequency_hz: np.ndarray              # (n_f,)
    compliance_m_per_n: np.ndarray        # (n_f,) complex u0 / P
    subdisk_force_fraction: np.ndarray    # (n_f, n_subdisks) complex P_i / P (sums to 1)
    #: with richardson: the response on the twice-finer mesh; compliance_m_per_n is then
    #: the extrapolation 2 C(h/2) - C(h), subdisk_force_fraction stays this mesh's own
    fine: "FoundationResponse | None" = None

    @property
    def subdisk_centres_m(self) -> np.ndarray:
        """Subdisk centres (x, y) in m, relative to the foundation's centre."""
        return self.mesh.centres()


def foundation_response(mesh: RectangleMesh, soil, frequency_hz) -> FoundationResponse:
    """Solve the rigid foundation (eq. 7-10) at each frequency, using the rectangle's double symmetry.

    ``soil``: a :class:`~urva_exudyn.soil.model.GroundModel` (or a soil,
    meaning its default model): its Green's function couples the subdisks,
    its ``self_term`` gives the diagonal (``self_compliance``), and with
    ``richardson`` the result is extrapolated to zero cell size from this
    mesh and the twice-finer one (module docstring).  Vectorised over
    frequency in blocks of at most ``block_elements`` influence coefficients,
    so memory stays bounded for any mesh and grid.

    Parameters
    ----------
    mesh : RectangleMesh
        The foundation and its subdisks.
    soil : GroundModel, Soil or LayeredSoil
        The soil model (a soil or profile means its default model).
    frequency_hz : array_like
        Frequencies, Hz (finite, >= 0).

    Returns
    -------
    FoundationResponse
        Compliance u0 / P (m/N) and subdisk force fractions per frequency.

    Raises
    ------
    InputError
        Frequencies that are not a 1D list of finite values >= 0, or a bad soil.
    """
    model = as_ground_model(soil)
    if model.richardson:
        plain = GroundModel(model.green, model.self_term, False, model.coupling, model.block_elements)
        coarse = foundation_response(mesh, plain, frequency_hz)
        fine = foundation_response(RectangleMesh(mesh.length_x_m, mesh.length_y_m, 2 * mesh.n_x,
                                                 2 * mesh.n_y), plain, frequency_hz)
        return FoundationResponse(mesh, model, coarse.frequency_hz,
                                  2 * fine.compliance_m_per_n - coarse.compliance_m_per_n,
                                  coarse.subdisk_force_fraction, fine)
    f = _frequencies(frequency_hz)
    orbit, representative, sizes = mesh.orbits()
    n, n_q = mesh.n_subdisks, representative.size
    # distances on the regular grid depend only on the index offsets (|dix|, |diy|):
    # evaluate the Green's function once per offset and fold it into the reduced matrix
    # with a sparse count matrix (reduced[a, b] = sum over j in orbit b of m(rep_a, j)).
    ix, iy = np.divmod(np.arange(n), mesh.n_y)
    offset = (np.abs(ix[representative, None] - ix[None, :]) * mesh.n_y
              + np.abs(iy[representative, None] - iy[None, :]))            # (n_q, n)
    columns = (np.arange(n_q)[:, None] * n_q + orbit[None, :]).ravel()
    fold = scipy.sparse.csr_matrix((np.ones(n_q * n), (columns, offset.ravel())),
                                   shape=(n_q * n_q, n))                   # (n_q^2, n_offsets)
    ox, oy = np.divmod(np.arange(n), mesh.n_y)
    offset_distance = np.hypot(ox * mesh.cell_x_m, oy * mesh.cell_y_m)
    offset_distance[0] = 1.0                                               # self term, replaced
    dr = mesh.subdisk_radius_m
    compliance = np.empty(f.size, dtype=complex)
    fraction = np.empty((f.size, n), dtype=complex)
    step = max(1, model.block_elements // max(n, n_q * n_q))
    for start in range(0, f.size, step):
        fc = f[start:start + step, None]
        influence = np.array(np.broadcast_to(model.green.point(offset_distance, fc, dr),
                                             (fc.shape[0], n)))
        influence[:, 0] = self_compliance(fc[:, 0], mesh, model)          # (n_fc, n_offsets)
        reduced = (fold @ influence.T).T.reshape(-1, n_q, n_q)
        forces_per_unit_u0 = np.linalg.solve(reduced, np.ones((1, n_q, 1), dtype=complex))[..., 0]
        total = forces_per_unit_u0 @ sizes
        compliance[start:start + step] = 1.0 / total
        fraction[start:start + step] = (forces_per_unit_u0 / total[:, None])[:, orbit]
    return FoundationResponse(mesh, model, f, compliance, fraction)


def _points_inside(mesh: RectangleMesh, points_xy, centre_xy=(0.0, 0.0)) -> np.ndarray:
    """Mask of points strictly inside the foundation (points on its edge are outside)."""
    p = np.asarray(points_xy, dtype=float) - np.asarray(centre_xy, dtype=float)
    return (np.abs(p[..., 0]) < 0.5 * mesh.length_x_m) & (np.abs(p[..., 1]) < 0.5 * mesh.length_y_m)


def transfer_to_points(response: FoundationResponse, points_xy) -> np.ndarray:
    """Vertical displacement per unit force at surface points, shape (n_f, n_points), in m/N.

    u(x) / P = sum_i (P_i / P) G(|x - x_i|) with the subdisk force distribution
    of the rigid solve and the disk Green's function (eq. 3, 4, Table 1).
    Points are (x, y) relative to the foundation's centre and must lie outside
    it (a receiver inside a foundation is an InputError).  The Green's function
    is the response's model's (eq. 4, the exact or the layered halfspace).  A
    Richardson-extrapolated response (``response.fine``) gives
    2 u_fine - u_coarse.

    Parameters
    ----------
    response : FoundationResponse
        The rigid solve (:func:`foundation_response`).
    points_xy : array_like
        (n_points, 2) receivers (x, y), m, relative to the foundation's centre.

    Returns
    -------
    numpy.ndarray
        (n_f, n_points) complex displacement per unit force, m/N (downward per downward force).

    Raises
    ------
    InputError
        Points that are not an (n, 2) array of finite values, or a point inside the foundation.
    """
    points = np.asarray(points_xy, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or not np.all(np.isfinite(points)):
        raise InputError("must be an (n, 2) array of finite (x, y) in m", field="receivers",
                         value=points.shape)
    inside = _points_inside(response.mesh, points)
    if np.any(inside):
        k = int(np.flatnonzero(inside)[0])
        raise InputError(
            f"lies inside the foundation ({response.mesh.length_x_m:g} m x "
            f"{response.mesh.length_y_m:g} m centred at its position); receivers must be outside",
            field=f"receivers[{k}]", value=tuple(points[k].tolist()))
    if response.fine is not None:
        return 2 * transfer_to_points(response.fine, points) - _transfer(response, points)
    return _transfer(response, points)


def _transfer(response: FoundationResponse, points: np.ndarray) -> np.ndarray:
    """``transfer_to_points`` of the response's own mesh (checked points)."""
    mesh, green = response.mesh, response.model.green
    block_elements = response.model.block_elements
    centres = mesh.centres()
    f = response.frequency_hz
    n = mesh.n_subdisks
    dr = mesh.subdisk_radius_m
    out = np.empty((f.size, points.shape[0]), dtype=complex)
    # blocks small enough for the CPU cache: eq. 4 is a dozen elementwise passes, memory-bound
    # on large blocks (1.6x faster on 32k-element blocks than on 1M-element ones); the frequencies
    # outermost, so that a Green's function with tables per frequency (the layered one) makes each
    # frequency's table once, even when its cache cannot hold every frequency's
    block = max(1, min(block_elements, CACHE_BLOCK_ELEMENTS))
    point_step = max(1, min(points.shape[0], block // n))
    distances = np.maximum(np.linalg.norm(points[:, None, :] - centres[None], axis=-1), 1e-9 * dr)
    f_step = max(1, block // (point_step * n))
    for f0 in range(0, f.size, f_step):
        for p0 in range(0, points.shape[0], point_step):
            distance = distances[p0:p0 + point_step]
            fc = f[f0:f0 + f_step, None, None]
            if isinstance(green, PaperGreen):   # eq. 4 times the common eq. 3 factor, after the sum
                influence = green.propagation(distance, fc, dr)
                scale = green.disk(f[f0:f0 + f_step], dr)[:, None]
            else:
                influence = green.point(distance, fc, dr)
                scale = 1.0
            out[f0:f0 + f_step, p0:p0 + point_step] = scale * np.einsum(
                "fpj,fj->fp", influence, response.subdisk_force_fraction[f0:f0 + f_step])
    return out


# -- discretisation advisor (eq. 11) -------------------------------------------------------

def mesh_problems(mesh: RectangleMesh, frequency_max_hz: float, soil, *,
                  max_aspect_ratio: float = MAX_ASPECT_RATIO,
                  cells_per_wavelength: float = CELLS_PER_WAVELENGTH) -> list[str]:
    """What breaks the rules of section 3.1: aspect ratio < 4 and dr <= lambda_min / 12 (eq. 11).

    lambda_min = c / f_max with c the mesh speed of ``soil`` (a soil, profile or model: Cr of a
    homogeneous soil, the slowest material's Rayleigh speed of a layered one).

    Parameters
    ----------
    mesh : RectangleMesh
        The mesh to check.
    frequency_max_hz : float
        Highest frequency to be computed, Hz.
    soil : GroundModel, Soil or LayeredSoil
        The soil.
    max_aspect_ratio : float
        Upper bound (exclusive) of a cell's longer over shorter side (default 4).
    cells_per_wavelength : float
        Lower bound of lambda_min / dr (default 12).

    Returns
    -------
    list of str
        One sentence per broken rule (empty: the mesh is fine).
    """
    problems = []
    if mesh.aspect_ratio >= max_aspect_ratio:
        problems.append(f"sub-rectangles {mesh.cell_x_m:.4g} m x {mesh.cell_y_m:.4g} m have aspect "
                        f"ratio {mesh.aspect_ratio:.3g}, must be below {max_aspect_ratio:g}")
    ratio = float(mesh.ratio_lambda_dr(frequency_max_hz, soil))
    if ratio < cells_per_wavelength:
        lam = mesh_speed_m_s(soil) / frequency_max_hz
        problems.append(f"subdisk radius dr = {mesh.subdisk_radius_m:.4g} m gives lambda_min/dr = "
                        f"{ratio:.3g} at {frequency_max_hz:g} Hz (lambda_min = {lam:.4g} m), "
                        f"must be >= {cells_per_wavelength:g}")
    return problems


def check_mesh(mesh: RectangleMesh, frequency_max_hz: float, soil, *, strict: bool = False,
               **rules) -> list[str]:
    """Warn (MeshWarning), or raise InputError when ``strict``, if the mesh breaks eq. 11's rules.

    The message names the broken rules and the advised mesh (:func:`advise_mesh`).

    Parameters
    ----------
    mesh : RectangleMesh
        The mesh to check.
    frequency_max_hz : float
        Highest frequency to be computed, Hz.
    soil : GroundModel, Soil or LayeredSoil
        The soil.
    strict : bool
        Raise instead of warning.
    **rules
        ``max_aspect_ratio``, ``cells_per_wavelength`` (:func:`mesh_problems`).

    Returns
    -------
    list of str
        The broken rules (empty: the mesh is fine).

    Raises
    ------
    InputError
        With ``strict``, a mesh that breaks a rule (field ``subdivisions``).
    """
    problems = mesh_problems(mesh, frequency_max_hz, soil, **rules)
    if problems:
        advised = advise_mesh(mesh.length_x_m, mesh.length_y_m, frequency_max_hz, soil, **rules)
        text = (f"mesh {mesh.label()} of the {mesh.length_x_m:g} m x {mesh.length_y_m:g} m foundation: "
                + "; ".join(problems) + f" (advised: {advised.label()})")
        if strict:
            raise InputError(text, field="subdivisions", value=mesh.label())
        warnings.warn(text, MeshWarning, stacklevel=2)
    return problems


def advise_mesh(length_x_m: float, length_y_m: float, frequency_max_hz: float, soil, *,
                max_aspect_ratio: float = MAX_ASPECT_RATIO,
                cells_per_wavelength: float = CELLS_PER_WAVELENGTH) -> RectangleMesh:
    """The mesh with fewest subdisks that keeps aspect ratio < 4 and dr <= lambda_min / 12 (eq. 11).

    lambda_min = c / f_max, c the mesh speed of ``soil`` (Cr of a homogeneous
    soil, the slowest material's Rayleigh speed of a layered one).  Ties go
    to the squarer cells.

    Parameters
    ----------
    length_x_m, length_y_m : float
        The foundation's sides, m.
    frequency_max_hz : float
        Highest frequency to be computed, Hz.
    soil : GroundModel, Soil or LayeredSoil
        The soil.
    max_aspect_ratio : float
        Upper bound (exclusive) of a cell's longer over shorter side (default 4).
    cells_per_wavelength : float
        Lower bound of lambda_min / dr (default 12).

    Returns
    -------
    RectangleMesh
        The advised mesh (6x49 for the 0.24 m x 2.6 m sleeper on Haeren soil at 500 Hz).

    Raises
    ------
    InputError
        A frequency that is not finite and > 0, or a side that is not a finite length > 0.
    """
    if not (math.isfinite(frequency_max_hz) and frequency_max_hz > 0):
        raise InputError("must be a finite frequency > 0", field="frequency_max_hz",
                         value=frequency_max_hz)
    RectangleMesh(length_x_m, length_y_m, 1, 1)   # checks the lengths
    dr_max = mesh_speed_m_s(soil) / frequency_max_hz / cells_per_wavelength
    area_max = math.pi * dr_max**2 * (1 - 1e-12)
    best = None
    nx = 0
    while True:
        nx += 1
        dx = length_x_m / nx
        if best is not None and nx > best.n_subdisks:
            break
        ny_area = math.ceil(length_x_m * length_y_m / (nx * area_max))
        ny_aspect = math.floor(length_y_m / (max_aspect_ratio * dx)) + 1   # dy / dx < max
        ny = max(ny_area, ny_aspect, 1)
        if length_y_m / ny < dx / max_aspect_ratio * (1 + 1e-12) and ny > 1:
            if dx / (length_y_m / ny) >= max_aspect_ratio:
                continue                                                  # dx / dy too large
        candidate = RectangleMesh(length_x_m, length_y_m, nx, ny)
        if mesh_problems(candidate, frequency_max_hz, soil, max_aspect_ratio=max_aspect_ratio,
                         cells_per_wavelength=cells_per_wavelength):
            continue
        if (best is None or candidate.n_subdisks < best.n_subdisks
                or (candidate.n_subdisks == best.n_subdisks
                    and candidate.aspect_ratio < best.aspect_ratio)):
            best = candidate
    return best


# -- mesh study (Table 2, Figure 5) -------------------------------------------------------

@dataclass(frozen=True)
class MeshStudy:
    """Compliance of one foundation for several meshes and frequencies (Table 2, Figure 5).

    Attributes
    ----------
    length_x_m, length_y_m : float
        The foundation's sides, m.
    frequency_hz : numpy.ndarray
        (n_f,) frequencies, Hz.
    meshes : tuple of RectangleMesh
        (n_m,) the meshes, in the order given.
    ratio_lambda_dr : numpy.ndarray
        (n_f, n_m) lambda_r / dr (Table 2).
    compliance_m_per_n : numpy.ndarray
        (n_f, n_m) complex compliance u0 / P, m/N.
    relative_error : numpy.ndarray
        (n_f, n_m) |C - C_finest| / |C_finest| (Figure 5), dimensionless.
    reference_index : int
        Index of the finest mesh (most subdisks).
    """

    length_x_m: float
    length_y_m: float
    frequency_hz: np.ndarray             # (n_f,)
    meshes: tuple[RectangleMesh, ...]    # (n_m,)
    ratio_lambda_dr: np.ndarray          # (n_f, n_m)
    compliance_m_per_n: np.ndarray       # (n_f, n_m) complex
    relative_error: np.ndarray           # (n_f, n_m): |C - C_finest| / |C_finest|
    reference_index: int                 # the finest mesh (most subdisks)


def mesh_study(length_x_m: float, length_y_m: float, frequency_hz, meshes, soil) -> MeshStudy:
    """The paper's mesh-convergence study (section 3.1, Table 2 and Figure 5) for any rectangle.

    ``meshes``: (n_x, n_y) pairs.  The error of each foundation compliance is
    taken against the mesh with the most subdisks: |C - C_ref| / |C_ref|
    (complex difference, so amplitude and phase errors both count).

    Parameters
    ----------
    length_x_m, length_y_m : float
        The foundation's sides, m (the paper: 0.33 m x 0.33 m).
    frequency_hz : array_like
        Frequencies, Hz (>= 0; the paper: 1, 50, 100, 200 Hz).
    meshes : iterable of (int, int)
        (n_x, n_y) pairs (the paper: 2x2 to 10x10).
    soil : GroundModel, Soil or LayeredSoil
        The soil (the paper: Haeren's).

    Returns
    -------
    MeshStudy
        Ratios lambda_r / dr, compliances and relative errors per frequency and mesh.

    Raises
    ------
    InputError
        No mesh, a bad mesh, or frequencies that are not finite and >= 0.
    """
    f = _frequencies(frequency_hz)
    built = tuple(RectangleMesh(length_x_m, length_y_m, int(nx), int(ny)) for nx, ny in meshes)
    if not built:
        raise InputError("needs at least one subdivision", field="subdivisions", value=[])
    compliance = np.column_stack([foundation_response(m, soil, f).compliance_m_per_n
                                  for m in built])
    ratio = np.column_stack([m.ratio_lambda_dr(f, soil) for m in built])
    ref = int(np.argmax([m.n_subdisks for m in built]))
    error = np.abs(compliance - compliance[:, ref:ref + 1]) / np.abs(compliance[:, ref:ref + 1])
    return MeshStudy(float(length_x_m), float(length_y_m), f, built, ratio, compliance, error, ref)
