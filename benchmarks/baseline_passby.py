"""A plain numpy/scipy generalized-alpha pass-by of the same model, written for the benchmark.

Same track (the ANCF rail linearised by Exudyn into M, K, D: the rail's
geometric nonlinearity is negligible at these deflections), same vehicle
(``urva_exudyn.vehicle.vehicle_matrices``), same Hertz law, same wheel-centre
path tables and the same pass-by geometry as :func:`urva_exudyn.passby.simulate`.
Chung-Hulbert generalized-alpha (alpha_m, alpha_f from the spectral radius),
fixed step, as lean as plain numpy/scipy allows: the effective matrix S of the
linear part, in reverse Cuthill-McKee order, factorised once as a band (LAPACK
dgbtrf) and solved in place (dgbtrs); the generalized-alpha history as one
in-place sparse product of [q; v; a] (no concatenation, no per-step arrays of
the system's size); the contact condensed onto the wheels: S^-1 between the
contact coordinates, cached per pair of rail elements under the wheels, gives
the 2 x 2 Newton on the penetrations (warm-started from the previous step),
and one more banded solve adds the contact forces.

It is a reference for speed and an independent implementation for the
peak values; it is not part of the package.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg.lapack import dgbtrf, dgbtrs
from scipy.sparse._sparsetools import csr_matvec
from scipy.sparse.csgraph import reverse_cuthill_mckee

from urva_exudyn.wheel import CircularWheel, step_contact_phases, tabulate_centre_path
from urva_exudyn.contact import hertz_constant_from_linear_stiffness
from urva_exudyn.track_receptance import linearise_track
from urva_exudyn.passby import plan_passby
from urva_exudyn.track import GRAVITY_M_S2, hermite_shape
from urva_exudyn.vehicle import static_solution, vehicle_matrices, with_conditions


@dataclass
class BaselineResult:
    time_s: np.ndarray
    motor_acceleration_m_s2: np.ndarray
    contact_force_n: np.ndarray      # (n_wheels, n_t)
    cpu_time_s: float


def baseline_passby(scenario, *, body: str = "motor_wheel") -> BaselineResult:
    c = scenario.conditions
    settings = scenario.simulation
    vehicle = with_conditions(scenario.vehicle, tyre_stiffness_n_per_m=c.tyre_stiffness_n_per_m,
                              wheel_radius_m=c.wheel_radius_m)
    contacts = vehicle.contact_bodies
    radius = c.wheel_radius_m
    phases = step_contact_phases(radius, c.step_height_m, c.step_length_m, c.step_position_m).as_array()
    geometry = plan_passby(scenario.track, [b.x_m for b in contacts], c.speed_m_s, c.step_position_m,
                           (c.step_position_m - phases[0], phases[3] - c.step_position_m), settings)
    track = geometry.track
    g = GRAVITY_M_S2

    # -- matrices: track (reduced vertical coordinates) and vehicle, block diagonal
    linear = linearise_track(track)
    mt, kt, dt_ = linear.matrices()
    vm = vehicle_matrices(vehicle, g)
    n_t, n_v = mt.shape[0], len(vm.dofs)
    M = sp.block_diag([mt, sp.csr_matrix(vm.M)]).tocsr()
    K = sp.block_diag([kt, sp.csr_matrix(vm.K)]).tocsr()
    D = sp.block_diag([dt_, sp.csr_matrix(vm.D)]).tocsr()
    unit_rail = np.zeros(n_t)
    unit_rail[linear.rail_dof[:, 0]] = 1.0
    rail_weight = -g * (linear.mass_rail @ unit_rail)          # consistent rail self-weight
    sleeper_weight = -g * (linear.mass_sleeper @ np.ones(n_t))
    f_ext = np.concatenate([rail_weight + sleeper_weight, vm.gravity_force_n])

    # -- contact data
    rigid = static_solution(vehicle, g)
    wheels = []
    for b in contacts:
        x0 = geometry.x_reference_start_m + b.x_m
        table = tabulate_centre_path(scenario.rail_profile(), CircularWheel(b.wheel_radius_m or radius),
                                         x0 - 0.01, x0 + c.speed_m_s * geometry.end_time_s + 0.01,
                                         settings.path_resolution_m)
        wheels.append({"x0": x0, "C": hertz_constant_from_linear_stiffness(rigid.loads_n[b.name],
                                                                             settings.hertz_stiffness_n_per_m),
                       "table": table, "dof": n_t + vm.index(b.name)})
    node_x = linear.node_x_m

    def coupling(x):
        """(dofs, weights) of d = z - c^T q: c = -N on the rail element's coordinates, +1 on the wheel."""
        e = min(max(int(np.searchsorted(node_x, x, side="right")) - 1, 0), len(node_x) - 2)
        dofs = np.concatenate([linear.rail_dof[e], linear.rail_dof[e + 1]])
        return dofs, -hermite_shape(x, node_x[e], node_x[e + 1])

    # -- generalized-alpha constants (Chung-Hulbert)
    rho = settings.spectral_radius
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    gamma = 0.5 - am + af
    beta = 0.25 * (1 - am + af) ** 2
    h = settings.time_step_s
    n_steps = max(1, int(math.ceil(geometry.end_time_s / h - 1e-9)))
    c0, c1, c2 = 1 / (beta * h * h), 1 / (beta * h), 1 / (2 * beta) - 1
    gv0, gv1, gv2 = gamma / (beta * h), 1 - gamma / beta, h * (1 - gamma / (2 * beta))

    started = time.process_time()
    # -- static equilibrium: K q = f_ext + sum_w c_w F_w, Newton on the wheels' penetrations
    pressed = static_solution(vehicle, g, support_stiffness_n_per_m=1e7)
    guess = np.zeros(n_t + n_v)
    for i, (name, dof) in enumerate(vm.dofs):
        guess[n_t + i] = pressed.vertical_m[name] if dof == "vertical" else pressed.pitch_rad[name]
    q_static = _static(K, f_ext, wheels, coupling, c.speed_m_s, guess)

    # -- the linear part in a banded order (reverse Cuthill-McKee), factorised once (LAPACK dgbtrf)
    S = ((1 - am) * c0 * M + (1 - af) * gv0 * D + (1 - af) * K).tocsr()
    order = reverse_cuthill_mckee(S, symmetric_mode=True)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    S = S[order][:, order].tocoo()
    kl = ku = int(np.max(np.abs(S.row - S.col)))
    n = S.shape[0]
    band = np.zeros((2 * kl + ku + 1, n), order="F")
    band[kl + ku + S.row - S.col, S.col] = S.data
    lu, pivots, info = dgbtrf(band, kl, ku, overwrite_ab=1)
    if info != 0:
        raise RuntimeError(f"baseline: banded factorisation failed (info {info})")
    # rhs = f_ext - B z, z = [q; v; a] (one sparse product from the three state vectors, no concatenation)
    b_q = -(1 - am) * c0 * M - (1 - af) * gv0 * D + af * K
    b_v = -(1 - am) * c1 * M + ((1 - af) * gv1 + af) * D
    b_a = ((1 - am) * (-c2) + am) * M + (1 - af) * gv2 * D
    B = sp.hstack([b_q[order][:, order], b_v[order][:, order], b_a[order][:, order]]).tocsr()
    minus_b = -B.data
    f_ext_p = np.ascontiguousarray(f_ext[order])
    z = np.zeros(3 * n)
    q, v, a = z[:n], z[n:2 * n], z[2 * n:]
    q[:] = q_static[order]
    rhs = np.zeros((n, 1), order="F")
    rhs_flat = rhs[:, 0]
    push = np.zeros((n, 1), order="F")            # S^-1 of the contact forces
    push_flat = push[:, 0]
    scratch = np.zeros(n)

    # -- contact: the rail coordinates of every element (permuted) and S^-1 restricted to the contact coordinates
    rail = rank[linear.rail_dof]                   # (n_nodes, 2) permuted indices of y, y'
    element_dofs = [[int(rail[e, 0]), int(rail[e, 1]), int(rail[e + 1, 0]), int(rail[e + 1, 1])]
                    for e in range(len(node_x) - 1)]
    x_nodes = [float(x) for x in node_x]
    last = len(x_nodes) - 2
    speed = c.speed_m_s
    for w in wheels:
        w["element"] = 0
        w["pdof"] = int(rank[w["dof"]])
    needed = sorted({i for dofs in element_dofs for i in dofs} | {w["pdof"] for w in wheels})
    unit = np.zeros((n, len(needed)), order="F")
    unit[needed, np.arange(len(needed))] = 1.0
    inverse, info = dgbtrs(lu, kl, ku, unit, pivots)
    where = {i: k for k, i in enumerate(needed)}
    local = inverse[needed, :]                     # S^-1 between contact coordinates
    coupling_w = np.zeros((len(wheels), 5 * len(wheels)))   # each wheel's d = z - w^T q over its 5 coordinates
    for k in range(len(wheels)):
        coupling_w[k, 5 * k + 4] = 1.0
    heights = np.zeros(len(wheels))
    blocks = {}
    start = None

    record_t = np.arange(n_steps + 1) * h
    record_a = np.zeros(n_steps + 1)
    record_f = np.zeros((len(wheels), n_steps + 1))
    motor = int(rank[n_t + vm.index(body)])
    record_f[:, 0] = [_hertz(w["C"], w["table"].value(w["x0"]) - _cq(coupling(w["x0"]), w["dof"], q_static))
                      for w in wheels]
    hertz = [w["C"] for w in wheels]
    gamma_h, one_gamma_h = gamma * h, (1 - gamma) * h
    for step in range(1, n_steps + 1):
        t_f = (step - af) * h
        rhs_flat[:] = f_ext_p
        csr_matvec(n, 3 * n, B.indptr, B.indices, minus_b, z, rhs_flat)
        dgbtrs(lu, kl, ku, rhs, pivots, overwrite_b=1)          # rhs <- q_free
        elements = []
        for k, w in enumerate(wheels):
            x = w["x0"] + speed * t_f
            e = w["element"]
            while e < last and x > x_nodes[e + 1]:
                e += 1
            w["element"] = e
            length = x_nodes[e + 1] - x_nodes[e]
            xi = (x - x_nodes[e]) / length
            xi2, xi3 = xi * xi, xi * xi * xi
            row = coupling_w[k]
            row[5 * k] = -(1 - 3 * xi2 + 2 * xi3)
            row[5 * k + 1] = -length * (xi - 2 * xi2 + xi3)
            row[5 * k + 2] = -(3 * xi2 - 2 * xi3)
            row[5 * k + 3] = -length * (xi3 - xi2)
            heights[k] = w["table"].value(x)
            elements.append(e)
        key = tuple(elements)
        block = blocks.get(key)
        if block is None:   # the wheels entered other elements: their coordinates and S^-1 between them
            dofs = np.array([i for k, e in enumerate(elements) for i in (*element_dofs[e], wheels[k]["pdof"])])
            columns = [where[int(i)] for i in dofs]
            block = blocks[key] = (dofs, (1 - af) * local[np.ix_(columns, columns)])
        dofs, local_block = block
        d_free = (heights - coupling_w @ ((1 - af) * rhs_flat[dofs] + af * q[dofs])).tolist()
        A = (coupling_w @ local_block @ coupling_w.T).tolist()
        force, start = _solve_contact_2(d_free, A, hertz, start)
        push_flat[:] = 0.0
        np.add.at(push_flat, dofs, np.dot(force, coupling_w))
        dgbtrs(lu, kl, ku, push, pivots, overwrite_b=1)         # push <- S^-1 c F
        rhs_flat += push_flat                                    # q_new
        # a_new = c0 (q_new - q) - c1 v - c2 a; v += h ((1 - gamma) a + gamma a_new); q = q_new
        np.subtract(rhs_flat, q, out=scratch)
        scratch *= c0
        np.multiply(v, c1, out=push_flat)
        scratch -= push_flat
        np.multiply(a, c2, out=push_flat)
        scratch -= push_flat                                     # scratch = a_new
        np.multiply(a, one_gamma_h, out=push_flat)
        v += push_flat
        np.multiply(scratch, gamma_h, out=push_flat)
        v += push_flat
        a[:] = scratch
        q[:] = rhs_flat
        record_a[step] = a[motor]
        record_f[:, step] = force
    return BaselineResult(record_t, record_a, record_f, time.process_time() - started)


def _hertz(C, d):
    return C * d * math.sqrt(d) if d > 0 else 0.0


def _cq(coupling_xy, wheel_dof, q):
    dofs, weights = coupling_xy
    return q[wheel_dof] + weights @ q[dofs]


def _solve_contact_2(d_free, A, C, start=None, tol=1e-13):
    """The same Newton iteration as :func:`_solve_contact`, in plain floats, from ``start`` (the previous step's
    penetrations; None: ``d_free``).  Returns (forces, penetrations)."""
    if len(d_free) != 2:
        d = _solve_contact(np.array(d_free), np.array(A), np.array(C))
        return list(np.array(C) * np.maximum(d, 0.0) ** 1.5), None
    d0, d1 = d_free if start is None else start
    (a00, a01), (a10, a11) = A
    c0, c1 = C
    for _ in range(50):
        p0, p1 = max(d0, 0.0), max(d1, 0.0)
        s0, s1 = math.sqrt(p0), math.sqrt(p1)
        f0, f1 = c0 * p0 * s0, c1 * p1 * s1
        r0 = d0 - d_free[0] + a00 * f0 + a01 * f1
        r1 = d1 - d_free[1] + a10 * f0 + a11 * f1
        if abs(r0) < tol and abs(r1) < tol:
            break
        k0, k1 = 1.5 * c0 * s0, 1.5 * c1 * s1
        j00, j01, j10, j11 = 1 + a00 * k0, a01 * k1, a10 * k0, 1 + a11 * k1
        det = j00 * j11 - j01 * j10
        d0 -= (j11 * r0 - j01 * r1) / det
        d1 -= (j00 * r1 - j10 * r0) / det
    p0, p1 = max(d0, 0.0), max(d1, 0.0)
    return [c0 * p0 * math.sqrt(p0), c1 * p1 * math.sqrt(p1)], (d0, d1)


def _solve_contact(d_free, A, C, tol=1e-14):
    """Penetrations d with d = d_free - A F(d), F = C max(0, d)^1.5; Newton from d_free."""
    d = d_free.copy()
    for _ in range(50):
        pos = np.maximum(d, 0.0)
        F = C * pos * np.sqrt(pos)
        r = d - d_free + A @ F
        if np.max(np.abs(r)) < tol:
            break
        J = np.eye(len(d)) + A * (1.5 * C * np.sqrt(pos))[None, :]
        d = d - np.linalg.solve(J, r)
    return d


def _static(K, f_ext, wheels, coupling, speed, vehicle_guess):
    """Full Newton on K q = f_ext + sum_w c_w F_w(q), from the wheels pressed into the undeformed rail."""
    q = vehicle_guess.copy()
    couplings = []
    for w in wheels:
        dofs, weights = coupling(w["x0"])
        vec = np.zeros(K.shape[0])
        vec[w["dof"]] = 1.0
        vec[dofs] += weights
        couplings.append((w, vec))
    for _ in range(100):
        residual = K @ q - f_ext
        jacobian = K.copy().tolil()
        for w, vec in couplings:
            d = w["table"].value(w["x0"]) - vec @ q
            pos = max(d, 0.0)
            residual -= vec * (w["C"] * pos * math.sqrt(pos))
            jacobian += sp.csr_matrix(1.5 * w["C"] * math.sqrt(pos) * np.outer(vec, vec))
        step = spla.spsolve(jacobian.tocsc(), residual)
        q -= step
        if np.max(np.abs(residual)) < 1e-6 * np.max(np.abs(f_ext)):
            return q
    raise RuntimeError("baseline static equilibrium did not converge")
