"""Effects that act on the soil: ``sleeper_coupling``, ``soil_layer``, ``soil_damping``.

Part of the catalogue (:mod:`urva_exudyn.diagnosis.effects`, the public door:
``effects.effect(name)`` and ``effects.CATALOGUE``); the signatures and
parameters are documented there and in the README's diagnosis catalogue.
Each recomputes the soil stage of a run from its cached base pass-by
(``needs_passby`` False).
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..soil.foundation import MeshWarning
from ..soil.params import DEFAULT_Q_REFERENCE_HZ
from .model import DIFF_STEP, NONE, Effect, Parameter, SimRecord

__all__ = ["COUPLING_MESH", "LAYER_GRID", "LAYER_REFINE_EVALUATIONS", "SOIL_DAMPING_REFERENCE_HZ",
           "DAMPING_REFINE_EVALUATIONS", "searched_start", "SearchedSoilEffect",
           "SleeperCoupling", "SoilLayer", "SoilDamping"]

#: subdisks (n_x, n_y) per sleeper of the coarse coupled solve (see sleeper_coupling)
COUPLING_MESH = (1, 9)
#: f0 of the soil_damping effect's Q(f) = Q0 (f / f0)^n, Hz: inside the band that carries the ground's
#: energy, so that Q0 and n are nearly independent in the fit
SOIL_DAMPING_REFERENCE_HZ = DEFAULT_Q_REFERENCE_HZ
#: evaluations of soil_damping's own refinement from the best grid point: Q0 and n trade off along a
#: valley that the catalogue's common budget does not follow to its end (measured: n 0.87 instead of 1
#: after 12 evaluations, 1.00 after 30)
DAMPING_REFINE_EVALUATIONS = 20


@dataclass(frozen=True)
class SleeperCoupling(Effect):
    """``sleeper_coupling``: the sleepers' interaction through the soil, as the difference coupled -
    uncoupled on a coarse mesh (:data:`COUPLING_MESH`) added to the base ground motion; no parameter."""

    name: str = "sleeper_coupling"
    stage: str = "soil"
    needs_passby: bool = False
    parameters: tuple = ()
    description: str = "interaction of the sleepers through the soil"
    confused_with: str = ("cannot be told apart from a slightly stiffer or softer soil under the track "
                          "(a 1-2 dB change above 50 Hz), nor from the subdisk mesh's own error; separated by "
                          "ground sensors at 1 m and less from the sleeper ends and a finer mesh")

    def _apply(self, model, values):
        from ..soil.coupling import coupled_receiver_spectra
        from ..soil.foundation import RectangleMesh
        from ..soil.propagate import lowpass_taper, receiver_spectra, record_from_spectra
        pb = model.base_passby
        base = NONE.apply(model, {})
        if not model.ground_sensors:
            return base
        spectra = _force_spectra(model, pb)
        mesh = RectangleMesh(pb.track.sleeper_width_m, pb.track.sleeper_length_m, *COUPLING_MESH)
        f, fs = spectra.frequency_hz, spectra.spectra
        taper = lowpass_taper(f, model.scenario.soil_model.frequency_max_hz, 0.8)
        keep = np.flatnonzero(taper > 0)
        forces = fs[:, keep] * taper[keep]
        soil = dataclasses.replace(model.scenario.soil_model.ground(model.scenario.soil), coupling=False)
        coupled = coupled_receiver_spectra(f[keep], forces, pb.sleeper_x_m, soil, model.receivers_xy_m, mesh)
        single = receiver_spectra(f[keep], forces, pb.sleeper_x_m, soil, model.receivers_xy_m, mesh)
        diff = np.zeros((model.receivers_xy_m.shape[0], f.size), dtype=complex)
        diff[:, keep] = coupled - single
        omega = 2 * np.pi * f
        n = pb.time_s.size
        d_disp = record_from_spectra(diff, spectra.n_fft, n)
        d_vel = record_from_spectra(1j * omega * diff, spectra.n_fft, n)
        return _add_ground(model, base, d_disp, d_vel)


def _add_ground(model, base: SimRecord, d_disp, d_vel) -> SimRecord:
    signals = dict(base.signals)
    for i, s in enumerate(model.ground_sensors):
        signals[s.name] = base.signals[s.name] + (d_disp[i] if s.quantity == "displacement" else d_vel[i])
    return dataclasses.replace(base, signals=signals)


def _force_spectra(model, pb):
    from ..soil.greens import PAPER_CONSTANTS
    from ..soil.propagate import RAMP_S, TAIL_S, check_record, record_spectra
    t, forces, dt = check_record(pb.time_s, pb.sleeper_force_n)
    rec = model.receivers_xy_m
    r_max = (np.max(np.hypot(rec[:, None, 0] - pb.sleeper_x_m[None, :], np.abs(rec[:, None, 1])))
             + 0.5 * math.hypot(pb.track.sleeper_width_m, pb.track.sleeper_length_m))
    ground = model.scenario.soil_model.ground(model.scenario.soil)
    # padded for a wave as slow as 60 m/s of shear speed (or the soil's slowest arrival, if slower)
    slowest = min(ground.slowest_speed_m_s, PAPER_CONSTANTS.gamma * (60.0 * ground.surface.kappa))
    delay = r_max / slowest + TAIL_S
    return record_spectra(forces, dt, delay, RAMP_S)


def _base_mesh(model):
    """Subdivisions of the sleeper mesh advised for the base soil (eq. 11)."""
    from ..soil import advise_mesh
    track = model.base_passby.track
    options = model.scenario.soil_model
    mesh = advise_mesh(track.sleeper_width_m, track.sleeper_length_m, options.frequency_max_hz,
                       options.ground(model.scenario.soil))
    return mesh.n_x, mesh.n_y


def searched_start(ev, effect, fit_runs, points, evaluations: int) -> dict:
    """The best of ``points`` on the fitted runs, refined by bounded least squares for ``evaluations`` more.

    For soil effects, whose evaluations are cheap (the base pass-by is reused): their own start before
    the catalogue's common fit.

    Parameters
    ----------
    ev : Evaluator
        The runs against the model.
    effect : Effect
        The effect (every parameter continuous).
    fit_runs : sequence of int
        The fitted runs.
    points : list of dict
        Starting points.
    evaluations : int
        Model evaluations of the refinement.

    Returns
    -------
    dict
        The parameter values with the smallest gap seen.
    """
    from scipy.optimize import least_squares

    from .gap import residual_vector, scalar_gap

    ev.prefetch_points(effect, points, fit_runs)          # the points in parallel, where there are workers
    scored = sorted(((scalar_gap(ev.gaps(effect, p, fit_runs)), k, p) for k, p in enumerate(points)),
                    key=lambda x: x[:2])
    best = [scored[0][0], dict(scored[0][2])]
    left = [evaluations]

    def values_of(u):
        return {p.name: p.from_unit(x) for p, x in zip(effect.parameters, u)}

    def fun(u):
        if left[0] <= 0:
            raise StopIteration
        left[0] -= 1
        v = values_of(u)
        gaps = ev.gaps(effect, v, fit_runs)
        if scalar_gap(gaps) < best[0]:
            best[:] = [scalar_gap(gaps), v]
        return residual_vector(gaps)

    u0 = [min(0.999, max(0.001, p.to_unit(best[1][p.name]))) for p in effect.parameters]
    try:
        least_squares(fun, u0, bounds=(0.0, 1.0), diff_step=DIFF_STEP, method="trf", x_scale=1.0,
                      xtol=1e-3, ftol=1e-3, gtol=1e-6,
                      workers=ev.difference_map(effect, values_of, fit_runs, lambda: left[0]))
    except StopIteration:
        pass
    return dict(best[1])


@dataclass(frozen=True)
class SearchedSoilEffect(Effect):
    """A soil effect that searches its own start on the fitted runs before the catalogue's common fit:
    :meth:`coarse_grid`, then a bounded least-squares refinement of every parameter from its best point
    (:func:`searched_start`, :attr:`refine_evaluations` evaluations), affordable because a soil effect
    reuses the base pass-by.  The search computes the soil's transfer on its impulse response's own
    grid (``transfer_grid="response"`` of :func:`urva_exudyn.soil.propagate`: on a 4 s record, 0.17-0.22
    of the time and a velocity 0.05-0.6 % off); the common fit and every reported record use the
    scenario's model ("record").

    Attributes
    ----------
    start : dict or None
        The start found by :meth:`prepared` on the fitted runs (SI units, as the effect's parameters);
        None: not searched, the grid is :meth:`coarse_grid`.
    transfer_grid : {"record", "response"}
        Where the soil's transfer is computed ("response" only in the start search); part of the
        records' cache key.
    """

    #: evaluations of the refinement from the grid's best point
    refine_evaluations: ClassVar[int] = 20
    start: dict | None = field(default=None, compare=False)
    transfer_grid: str = "record"

    def coarse_grid(self, model):
        """The points searched first (each subclass its own).

        Parameters
        ----------
        model : RunModel
            A fitted run's model.

        Returns
        -------
        list of dict
            Parameter values (SI units).
        """
        raise NotImplementedError

    def prepared(self, ev, fit_runs):
        """The start of the fit, searched on the fitted runs (class docstring).

        Parameters
        ----------
        ev : Evaluator
            The evaluator holding the runs' models and measured records.
        fit_runs : sequence of int
            Indices of the runs the effect is fitted on (only their data enter).

        Returns
        -------
        SearchedSoilEffect
            A copy with :attr:`start` set, or itself when the first fitted run has no ground sensor.
        """
        model = ev.models[fit_runs[0]]
        if not model.ground_sensors:
            return self
        search = dataclasses.replace(self, transfer_grid="response")
        start = searched_start(ev, search, fit_runs, self.coarse_grid(model), self.refine_evaluations)
        return dataclasses.replace(self, start=start)

    def grid(self, model):
        return [dict(self.start)] if self.start is not None else self.coarse_grid(model)

    def record_key(self, values):
        key = super().record_key(values)
        return key if self.transfer_grid == "record" else key + (("transfer_grid", self.transfer_grid),)


#: the (thickness_m, layer_c_s_m_s) grid of soil_layer's own search, at the base soil's Q: the gap is
#: sharp in the layer's shear speed (15 m/s off: +3 to +6 dB in the blind trial's cases), hence 10 m/s steps
LAYER_GRID = tuple((h, c) for h in (0.5, 0.9, 1.6, 2.8, 5.0) for c in np.arange(65.0, 156.0, 10.0))
#: evaluations of soil_layer's own refinement from the best grid point: the gap's minimum is too narrow
#: for the grid and the catalogue's common budget alone
LAYER_REFINE_EVALUATIONS = 20


@dataclass(frozen=True)
class SoilLayer(SearchedSoilEffect):
    """``soil_layer``: one layer over the base soil (thickness, shear speed, Q), computed with the layered
    ground's exact Green's function on the base soil's sleeper mesh; its own start (:meth:`prepared`).

    Attributes
    ----------
    start : dict or None
        The start found by :meth:`prepared` on the fitted runs (``thickness_m`` in m, ``layer_c_s_m_s``
        in m/s, ``layer_quality_factor`` dimensionless); None: not searched, the grid is :meth:`coarse_grid`.
    """

    name: str = "soil_layer"
    stage: str = "soil"
    needs_passby: bool = False
    parameters: tuple = (Parameter("thickness_m", 0.3, 6.0, 1.5, "m", log=True),
                         Parameter("layer_c_s_m_s", 60.0, 160.0, 110.0, "m/s"),
                         Parameter("layer_quality_factor", 4.0, 60.0, 12.5, "-", log=True))
    description: str = "a layer over the base soil: dispersion, resonance and damping of a layered ground"
    confused_with: str = ("cannot be told apart from soil_damping when the layer keeps the base soil's shear "
                          "speed and differs in Q only, nor a thin slow layer from a thicker faster one with "
                          "two ground sensors; separated by a dispersion curve (SASW/MASW) or a falling-weight "
                          "transfer at several distances, and a borehole or cone test")
    refine_evaluations: ClassVar[int] = LAYER_REFINE_EVALUATIONS

    def coarse_grid(self, model):
        """:data:`LAYER_GRID` (thin slow and thick faster layers trade off: local minima), Q at the base soil's.

        Parameters
        ----------
        model : RunModel
            A fitted run's model (its soil's Q, clipped to the parameter's bounds 4-60).

        Returns
        -------
        list of dict
            ``thickness_m`` (m), ``layer_c_s_m_s`` (m/s), ``layer_quality_factor`` (-).
        """
        q = min(60.0, max(4.0, _quality(model.scenario.soil)))
        return [{"thickness_m": h, "layer_c_s_m_s": c, "layer_quality_factor": q} for h, c in LAYER_GRID]

    @staticmethod
    def layered(soil, values):
        """The base soil with the layer on top (:func:`urva_exudyn.soil.layered.one_layer_profile`).

        Parameters
        ----------
        soil : Soil
            The base soil (the half-space under the layer).
        values : dict
            ``thickness_m`` (m), ``layer_c_s_m_s`` (the layer's shear speed, m/s) and
            ``layer_quality_factor`` (its Q, dimensionless).

        Returns
        -------
        LayeredSoil
            The layered ground.
        """
        from ..soil.layered import one_layer_profile
        return one_layer_profile(soil, values["thickness_m"], values["layer_c_s_m_s"],
                                 values["layer_quality_factor"])

    def _apply(self, model, values):
        if not model.ground_sensors:
            return NONE.apply(model, {})
        soil = self.layered(model.scenario.soil, values)
        with warnings.catch_warnings():    # the base soil's mesh, coarser than eq. 11 advises for the layer
            warnings.simplefilter("ignore", MeshWarning)
            return model.from_passby(model.base_passby, soil, _base_mesh(model), self.transfer_grid)


def _quality(soil) -> float:
    """Q of a soil (of its surface material, for a layered one)."""
    surface = getattr(soil, "surface", soil)
    return surface.quality_factor


@dataclass(frozen=True)
class SoilDamping(SearchedSoilEffect):
    """``soil_damping``: another material damping of a homogeneous soil, Q(f) = Q0 (f / f0)^n.

    ``quality_factor`` is Q0 = Q at f0 = :data:`SOIL_DAMPING_REFERENCE_HZ` and
    ``q_exponent`` n: n = 0 is the paper's constant Q, n = 1 a
    frequency-independent attenuation exp(-alpha r) with alpha = pi f0 / (Q0 Cr)
    (reported as ``attenuation_per_m_at_f0``), values between them a Q that grows
    with frequency (:data:`urva_exudyn.soil.params.DAMPING_LAWS`).  A layered
    base soil takes constant Q only: every layer gets Q0, and n is left at 0.
    The paper's material damping is alpha = pi eta f / c with a constant loss
    factor eta = 1 / Q (section 3.1).

    Attributes
    ----------
    start : dict or None
        The start found by :meth:`prepared` on the fitted runs (``quality_factor`` and ``q_exponent``,
        dimensionless); None: not searched, the grid is :meth:`coarse_grid`.
    """

    name: str = "soil_damping"
    stage: str = "soil"
    needs_passby: bool = False
    parameters: tuple = (Parameter("quality_factor", 4.0, 60.0, 12.5, "-", log=True),
                         Parameter("q_exponent", -0.5, 1.0, 0.0, "-", natural_ends=("upper",)))
    description: str = ("another material damping of the soil: Q(f) = Q0 (f / f0)^n (n = 0 constant Q, "
                        "n = 1 a frequency-independent attenuation)")
    confused_with: str = ("cannot be told apart from soil_layer with the base soil's shear speed and another Q "
                          "(a layer thicker than the wavelengths that carry the gap), nor, by some 0.6 dB, from "
                          "a soil shear speed a few per cent off (in blind trials soils 3.6-4.7 % faster than "
                          "modelled gave Q0 8.2-8.3 and n 0.23-0.26 on top of the right effect), and with two "
                          "ground sensors a Q0 trades off against n; separated by ground sensors at three or more "
                          "distances (the slope of level against distance, band by band, gives alpha(f)) and a "
                          "dispersion curve from a surface-wave test")
    refine_evaluations: ClassVar[int] = DAMPING_REFINE_EVALUATIONS

    @staticmethod
    def coarse_grid(model):
        """Constant Q low and high, and a frequency-independent attenuation (n = 1).

        Parameters
        ----------
        model : RunModel
            A fitted run's model (unused: the points do not depend on the run).

        Returns
        -------
        list of dict
            ``quality_factor`` (Q0, -) and ``q_exponent`` (n, -): (6, 0), (25, 0), (12.5, 1).
        """
        return [{"quality_factor": 6.0, "q_exponent": 0.0}, {"quality_factor": 25.0, "q_exponent": 0.0},
                {"quality_factor": 12.5, "q_exponent": 1.0}]

    @staticmethod
    def damped(soil, values):
        """The base soil with the damping law of ``values`` (a layered one: constant Q0 in every layer).

        Parameters
        ----------
        soil : Soil or LayeredSoil
            The base soil.
        values : dict
            ``quality_factor`` (Q0, dimensionless) and ``q_exponent`` (n, dimensionless).

        Returns
        -------
        Soil or LayeredSoil
            The soil with ``damping_law = "power_q"``, Q0, n and f0 = :data:`SOIL_DAMPING_REFERENCE_HZ`.
        """
        eta = 1.0 / values["quality_factor"]
        if hasattr(soil, "with_loss_factor"):          # a layered soil: every layer's Q
            return soil.with_loss_factor(eta)
        n = float(values.get("q_exponent", 0.0))
        if n == 0.0:
            return dataclasses.replace(soil, loss_factor=eta, damping_law="constant_q")
        return dataclasses.replace(soil, loss_factor=eta, damping_law="power_q", q_exponent=n,
                                   q_reference_hz=SOIL_DAMPING_REFERENCE_HZ)

    def _apply(self, model, values):
        return model.from_passby(model.base_passby, self.damped(model.scenario.soil, values),
                                 transfer_grid=self.transfer_grid)

    def derived(self, values, model=None):
        """Q at 10, 50 and 100 Hz, and the attenuation alpha at f0 (1/m; for n = 1 it does not depend on frequency).

        Parameters
        ----------
        values : mapping of str to float
            ``quality_factor`` (Q0, -) and ``q_exponent`` (n, -).
        model : RunModel, optional
            A run's model: with a homogeneous base soil, its Rayleigh speed Cr (m/s) gives
            ``attenuation_per_m_at_f0`` = pi f0 / (Q0 Cr).

        Returns
        -------
        dict
            ``quality_factor_10hz``, ``quality_factor_50hz``, ``quality_factor_100hz`` (-), and with a model
            on a homogeneous soil ``attenuation_per_m_at_f0`` (1/m).
        """
        q0, n, f0 = values["quality_factor"], values.get("q_exponent", 0.0), SOIL_DAMPING_REFERENCE_HZ
        out = {f"quality_factor_{f:g}hz": float(q0 * (f / f0) ** n) for f in (10.0, 50.0, 100.0)}
        if model is not None and not hasattr(model.scenario.soil, "with_loss_factor"):
            c_r = model.scenario.soil.c_rayleigh_m_s
            out["attenuation_per_m_at_f0"] = float(math.pi * f0 / (q0 * c_r))
        return out
