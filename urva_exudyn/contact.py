"""Hertzian wheel/rail contact at points that move along the rail (paper section 2.1).

For each contact wheel w at x_w(t) = x_w0 + v t the interpenetration is

    d_w = u_rail(x_w) + z_c,w(x_w) - y_w

with u_rail the rail's vertical deflection under the wheel (N(x)^T q_e, the
rail element's own interpolation: Hermite on the nodal y and y' of the ANCF
rail, quadratic Lagrange on the nodal y of the Timoshenko rail; see
:class:`urva_exudyn.track.RailInterpolation`), z_c the wheel-centre
path over the rail-head and wheel geometry (:mod:`urva_exudyn.wheel`:
the envelope of the wheel over a step, a joint, roughness, a flat) and y_w the
wheel's vertical displacement, all vertical up and zero in the unloaded
reference state.  The Hertz law gives

    F_w = C_H max(0, d_w)^1.5                                   (contact force, >= 0)

which pushes the wheel up and, through the same shape functions N(x), the
rail down.  Contact is lost when d_w < 0 and found again when it is positive.

Exudyn route: a Python ``PreNewtonResidualUserFunction``
computes the forces before every residual evaluation and writes them into
``LoadCoordinate`` loads (one on the wheel, one on each rail coordinate the
wheel can pass over, keyed by its global coordinate index); a
``SystemJacobianUserFunction`` adds the contact
stiffness k = 1.5 C_H d^0.5 g g^T (g = dd/dq).  Per call the work is a few
scalar operations: element, shape functions and geometry are computed once per
time step, nothing is allocated.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from operator import mul

import numpy as np

from .errors import InputError

#: the paper's linearised Hertz stiffness at the static wheel load (appendix, k_Hz)
LINEARISED_HERTZ_STIFFNESS_N_PER_M = 1e9


def hertz_constant_from_linear_stiffness(static_load_n: float,
                                         linear_stiffness_n_per_m: float = LINEARISED_HERTZ_STIFFNESS_N_PER_M
                                         ) -> float:
    """C_H such that dF/dd = k_lin at F = static_load (the paper's k_Hz = 1e9 N/m).

    F = C d^1.5 and k = 1.5 C d^0.5 give d0 = 1.5 F0 / k and C = F0 / d0^1.5.
    """
    if static_load_n <= 0 or linear_stiffness_n_per_m <= 0:
        raise InputError("static load and linearised stiffness must be > 0", field="hertz",
                         value=(static_load_n, linear_stiffness_n_per_m))
    d0 = 1.5 * static_load_n / linear_stiffness_n_per_m
    return static_load_n / d0 ** 1.5


def hertz_constant_from_radii(wheel_radius_m: float, rail_crown_radius_m: float = 0.3,
                              youngs_modulus_pa: float = 210e9, poisson_ratio: float = 0.3) -> float:
    """C_H of Hertz theory for a wheel (rolling radius R_w) on a rail head of crown radius R_r.

    Steel on steel, E* = E / (2 (1 - nu^2)); the elliptical contact of two
    crossed cylinders is replaced by the sphere of the same Gaussian curvature,
    R_e = sqrt(R_w R_r), so F = (4/3) E* sqrt(R_e) d^1.5 (Johnson, Contact
    Mechanics, eq. 4.22 with the equivalent-radius approximation; exact for
    R_w = R_r, a few per cent off for the wheel/rail radius ratios of trams).
    """
    for name, value in (("wheel_radius_m", wheel_radius_m), ("rail_crown_radius_m", rail_crown_radius_m),
                        ("youngs_modulus_pa", youngs_modulus_pa)):
        if not value > 0:
            raise InputError("must be > 0", field=name, value=value)
    e_star = youngs_modulus_pa / (2 * (1 - poisson_ratio ** 2))
    return 4.0 / 3.0 * e_star * math.sqrt(math.sqrt(wheel_radius_m * rail_crown_radius_m))


def hertz_force(penetration_m, hertz_constant: float):
    """F = C_H max(0, d)^1.5, vectorised."""
    d = np.maximum(np.asarray(penetration_m, dtype=float), 0.0)
    return hertz_constant * d * np.sqrt(d)


@dataclass
class ContactWheel:
    """One contact wheel as the user functions see it (plain Python numbers and lists)."""

    name: str
    vertical_index: int            # global ODE2 index of the wheel's vertical displacement
    x_start_m: float               # wheel position at t = 0
    hertz_constant: float
    centre_path: object            # CentrePathTable (z_c(x) with a fast scalar .value())
    load: int                      # LoadCoordinate on the wheel


class MovingContact:
    """The Python side of the Hertz contact of several wheels on one rail (either rail theory).

    Built by :mod:`urva_exudyn.passby`; ``pre_newton`` and ``jacobian`` are
    registered with Exudyn, ``record`` is called after each step.  ``rail`` is
    the track model (:class:`urva_exudyn.track.TrackModel`, after
    ``read_indices``): its :meth:`vertical_interpolation` gives, at a wheel's
    x, the element, the rail coordinates and their weights; ``rail_loads``
    maps a global coordinate index to its ``LoadCoordinate``.
    """

    def __init__(self, wheels: list[ContactWheel], speed_m_s: float, rail, rail_loads: dict[int, int],
                 system_size: int):
        self.wheels = wheels
        self.speed = float(speed_m_s)
        self.rail = rail
        self._interpolation = rail.interpolation
        element_x = self._interpolation.element_x_m
        self._rail_from, self._rail_to = element_x[0], element_x[-1]
        self._element_x = element_x
        self.loads = dict(rail_loads)
        self.size = int(system_size)
        n = len(wheels)
        # per-wheel state, refreshed once per time step
        self._t = None
        self._element = [-1] * n
        self._shape = [()] * n
        self._dofs = [()] * n
        self._loads = [()] * n
        self._z = [0.0] * n
        self._x = [0.0] * n
        # last evaluated values (the converged ones once a step ends)
        self.force = [0.0] * n
        self.penetration = [0.0] * n
        self.rail_deflection = [0.0] * n
        self._active_loads: set[int] = set()
        self._plan: list = []
        self._overlap = False
        self.calls = 0
        self.static = False   # True during the static solve: wheels held at their t = 0 positions

    # -- geometry, once per time step --------------------------------------
    def _update_positions(self, t: float, mbs=None) -> None:
        """Element, shape functions, geometry and load plan of every wheel at time t.

        When a wheel moves to another element, the loads of the element it left
        are set to zero (through ``mbs``, when given).
        """
        self._t = t
        element_x = self._element_x
        plan = []
        for k, wheel in enumerate(self.wheels):
            x = wheel.x_start_m + self.speed * t
            if not self._rail_from <= x <= self._rail_to:
                raise InputError(f"wheel {wheel.name!r} left the rail (x = {x:.3f} m; rail "
                                 f"{self._rail_from:.3f} to {self._rail_to:.3f} m): lengthen the track or "
                                 "shorten the simulated time", field="simulation")
            e = self._element[k]
            if e < 0 or not element_x[e] <= x <= element_x[e + 1]:
                e, self._dofs[k], shape = self.rail.vertical_interpolation(x)
                self._element[k] = e
                self._loads[k] = tuple(self.loads.get(i) for i in self._dofs[k])
                if None in self._loads[k]:
                    raise InputError(f"wheel {wheel.name!r} at x = {x:.3f} m is outside the rail stretch prepared "
                                     "for contact loads", field="simulation")
            else:
                shape = self._interpolation.weights(e, x)
            self._shape[k] = shape
            self._z[k] = wheel.centre_path.value(x)
            self._x[k] = x
            plan.append((k, wheel.load, wheel.vertical_index, wheel.hertz_constant, self._z[k],
                         self._dofs[k], shape, self._loads[k]))
        active = {load for entry in plan for load in entry[-1]}
        self._overlap = len(active) < sum(len(entry[-1]) for entry in plan)   # two wheels on one element
        if mbs is not None:
            for load in self._active_loads - active:
                mbs.SetLoadParameter(load, "load", 0.0)
        self._active_loads = active
        self._plan = plan

    # -- Exudyn user functions ----------------------------------------------
    def pre_newton(self, mbs, t, newton_iteration, discontinuous_iteration) -> None:
        """Contact forces at the current coordinates, written into the loads."""
        self.calls += 1
        if self.static:
            t = 0.0
        if t != self._t:
            self._update_positions(t, mbs)
        q = mbs.systemData.GetODE2Coordinates(copy=False)
        set_load = mbs.SetLoadParameter
        force_out, penetration_out, deflection_out = self.force, self.penetration, self.rail_deflection
        shared = {} if self._overlap else None
        for k, wheel_load, iw, hertz, z, dofs, shape, loads in self._plan:
            u = sum(map(mul, shape, map(q.__getitem__, dofs)))      # n0 q0 + n1 q1 + ..., left to right
            d = u + z - q[iw]
            force = hertz * d * math.sqrt(d) if d > 0.0 else 0.0
            force_out[k], penetration_out[k], deflection_out[k] = force, d, u
            set_load(wheel_load, "load", force)
            if shared is None:
                for load, share in zip(loads, shape):
                    set_load(load, "load", -force * share)
            else:
                for load, share in zip(loads, shape):
                    shared[load] = shared.get(load, 0.0) - force * share
        if shared:
            for load, value in shared.items():
                set_load(load, "load", value)

    def jacobian(self, mbs, t, factor_ode2, factor_ode2_t, factor_ode1):
        """Contact stiffness, RHS convention: -factor * k g g^T, g = dd/dq = (N on the rail, -1 on the wheel)."""
        import exudyn as exu
        if self.static:
            t = 0.0
        if t != self._t:
            self._update_positions(t, mbs)
        triplets = []
        for k, wheel in enumerate(self.wheels):
            d = self.penetration[k]
            if d <= 0.0:
                continue
            stiffness = 1.5 * wheel.hertz_constant * math.sqrt(d)
            dofs = (*self._dofs[k], wheel.vertical_index)
            g = (*self._shape[k], -1.0)
            scale = -factor_ode2 * stiffness
            for r, gr in zip(dofs, g):
                for c, gc in zip(dofs, g):
                    triplets.append([r, c, scale * gr * gc])
        matrix = exu.MatrixContainer()
        if triplets:
            matrix.SetWithSparseMatrix(np.array(triplets), self.size, self.size, useDenseMatrix=False)
        else:
            matrix.Initialize(self.size, self.size, False)
        return matrix
