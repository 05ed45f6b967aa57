"""Effects that act on the source (the vehicle and the wheel/rail contact): ``wheel_flat``,
``rail_roughness``, ``other_wheels``.

Part of the catalogue (:mod:`urva_exudyn.diagnosis.effects`, the public door:
``effects.effect(name)`` and ``effects.CATALOGUE``); the signatures and
parameters are documented there and in the README's diagnosis catalogue.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..rail_profile import FadedProfile, ProfileSum
from .align import fractional_shift
from .locate import (amplitude_misfit, delay_correlation, envelope, folded_peak_x_m, run_residual,
                     scanned_minima)
from .model import NONE, Effect, Parameter, record_key
from .roughness import estimate_roughness

__all__ = ["ROUGHNESS_SEED", "ROUGHNESS_PERIOD_M", "FADE_M", "FLAT_PROBE_DEPTH_M", "FLAT_PROBE_STEP_M",
           "FLAT_PROBE_REACH_M", "FLAT_PROBE_HALVINGS", "FLAT_PROBE_FINE_M", "FLAT_MIN_SCORE",
           "GROUP_GAP_M", "WheelFlat", "RailRoughness", "OtherWheels", "wheel_groups", "delayed"]

ROUGHNESS_SEED = 1
#: period of a roughness realisation, centred on the step: one rail, the same realisation in every run
ROUGHNESS_PERIOD_M = 128.0
#: roughness fades in over (a, b) m past the leading wheel's start (the static start needs a smooth rail)
FADE_M = (0.02, 0.12)

#: the flat's centre in each run is searched by simulating a flat of this depth (m) at trial centres
#: (:meth:`WheelFlat.prepared`), its size profiled out
FLAT_PROBE_DEPTH_M = 3e-4
#: that search: its step (m), its reach either side of the folded residual peak (m: the peak lies at an
#: edge of the flat's chord, up to 2.6 cm from the centre for 1 mm, or where its impact meets the step;
#: the halvings reach a step further), and halvings of the step after the scan (resolution
#: 2 cm / 2^3 = 2.5 mm): 11 pass-bys a run
FLAT_PROBE_STEP_M = 0.02
FLAT_PROBE_REACH_M = 0.04
FLAT_PROBE_HALVINGS = 3
#: then again at the depth of the fitted runs' profiled sizes (where the flat best fits the residual
#: depends on its depth by some millimetres): this step, twice this reach either side, one halving
#: (resolution 1.25 mm): 7 pass-bys a run
FLAT_PROBE_FINE_M = 0.0025
#: a run's impacts count as seen when the folded (residual / noise)^2 of the best phase, averaged over
#: the passes over it, reaches this (a 5-sigma peak per pass; white noise alone gives some 10-20 at the
#: best of a few hundred phases); below it, in a simulated span shorter than a wheel turn, the run's flat is
#: put where it strikes after the span (a longer span always holds an impact: the best phase is kept)
FLAT_MIN_SCORE = 25.0
#: contact wheels closer than this along the vehicle belong to one wheel group (a bogie), m
GROUP_GAP_M = 4.0


def _flat_radius_m(model) -> float:
    sc = model.scenario
    return sc.vehicle.leading_contact.wheel_radius_m or sc.conditions.wheel_radius_m


@dataclass(frozen=True)
class WheelFlat(Effect):
    """``wheel_flat``: a flat on the leading contact wheel, striking once per revolution, 2 pi R apart,
    all through the record.

    The flat's depth ``depth_m`` is shared by all runs; its phase is not (a
    wheel does not stop at the same angle every time): each run's impacts are
    located in that run's own residual (:meth:`prepared`), like its alignment
    shift, for the fitted and the held-out runs alike, in two steps:

    1. the residual folded over the period 2 pi R
       (:func:`~urva_exudyn.diagnosis.locate.folded_peak_x_m`, vehicle channels
       if there are any, else the ground channel nearest the track) gives the
       phase where it peaks once per revolution;
    2. that peak is not the flat's centre: the wheel's acceleration peaks at
       an edge of the chord, where it leaves or meets the rail again, which
       edge depending on speed and tyre, and where an impact meets the step
       the residual is that of the two together, not of the flat.  So the
       centre is searched around the peak (:data:`FLAT_PROBE_REACH_M`) with
       the model itself: a flat of :data:`FLAT_PROBE_DEPTH_M` simulated at
       trial centres, each compared with the residual on the vehicle channels
       (all ground channels without them: a soil effect, also unmodelled,
       leaves its own residual in the ground), the measurement aligned with
       the probe as in a gap (a run with a large unmodelled impact is aligned
       with the base model a fraction of a sample off), with its size profiled out
       (:func:`~urva_exudyn.diagnosis.locate.amplitude_misfit`, the white-noise
       likelihood), every :data:`FLAT_PROBE_STEP_M`, then the step halved
       around the least misfit (:func:`~urva_exudyn.diagnosis.locate.scanned_minima`),
       then again within :data:`FLAT_PROBE_FINE_M` at the depth of the
       fitted runs' profiled sizes (18 pass-bys a run).

    The profiled sizes of the fitted runs (their median, times the probe's
    depth) start the depth's fit (:attr:`depth_start_m`); the held-out runs'
    do not enter.  ``impact_offset_m`` (shared) is where the flat's centre
    meets the rail relative to the located one (near zero).  ``impact_x_m``
    (an instance field, not fitted) gives the phase instead: the first
    impact's position from the step, one value for every run or a mapping run
    name -> value (a virtual campaign's truth); a run with neither strikes
    first at the step.

    Attributes
    ----------
    phases_x_m : dict of str to float or None
        Run name -> the located centre of the run's first impact, m along the track, set by
        :meth:`prepared`.
    impact_x_m : float or dict of str to float or None
        Given phases (not fitted): the first impact's position from the step, m; one value for every
        run, or run name -> value.  When given, ``impact_offset_m`` is not applied.
    depth_start_m : float or None
        The depth the fit starts from (m), from the fitted runs' profiled sizes, set by :meth:`prepared`
        (None: the grid of depths).
    """

    name: str = "wheel_flat"
    stage: str = "source"
    needs_passby: bool = True
    parameters: tuple = (Parameter("depth_m", 5e-5, 1e-3, 3e-4, "m", log=True),
                         Parameter("impact_offset_m", -0.06, 0.06, 0.0, "m"))
    description: str = "a flat on the motor wheel: an impact once per revolution, all through the record"
    confused_with: str = ("cannot be told apart from a rail-head defect (a joint, a squat) struck by the "
                          "leading wheel when a run holds a single impact, nor, with ground sensors only, "
                          "from rail_roughness's band levels; separated by records longer than 2 pi R "
                          "(impacts that recur every wheel revolution, wherever the wheel is) and by an "
                          "axle-box accelerometer (the impact in the wheel, not in the ground)")
    phases_x_m: object = field(default=None, compare=False, repr=False)
    impact_x_m: object = field(default=None, compare=False)
    depth_start_m: object = field(default=None, compare=False)

    def prepared(self, ev, fit_runs):
        """Locate each run's impacts in its residual (all runs: the phase is each run's own nuisance;
        class docstring).

        Parameters
        ----------
        ev : Evaluator
            The evaluator holding the runs' models and measured records.
        fit_runs : sequence of int
            Indices of the runs the effect is fitted on (only their profiled sizes start the depth's fit;
            every run of ``ev`` is located, the held-out ones included).

        Returns
        -------
        WheelFlat
            A copy with :attr:`phases_x_m` set for every run with vehicle or ground channels, and
            :attr:`depth_start_m`.
        """
        phases, seen = {}, {}
        for i, model in enumerate(ev.models):
            res = run_residual(ev, i)
            radius = _flat_radius_m(model)
            channels = res.vehicle or res.ground[:1]
            if not channels:
                continue
            speed = None if res.vehicle else model.scenario.soil.c_rayleigh_m_s if hasattr(
                model.scenario.soil, "c_rayleigh_m_s") else None
            period = 2 * math.pi * radius
            x, score = folded_peak_x_m(model, res, channels, period, wave_speed_m_s=speed)
            start, end = model.lead_path_m
            if score < FLAT_MIN_SCORE and end - start < period - 0.2:
                x = end + 0.1       # nothing seen in a span shorter than a turn: the flat strikes after it
            else:
                seen[i] = (float(x), res, res.vehicle or res.ground)
            phases[model.run.name] = float(x)
        depth = None
        if seen:
            lo, hi = self.parameters[0].lower, self.parameters[0].upper
            found = self._probed_centres(ev, seen, FLAT_PROBE_DEPTH_M, FLAT_PROBE_STEP_M, FLAT_PROBE_REACH_M,
                                         FLAT_PROBE_HALVINGS)
            fitted = [found[i][2] for i in fit_runs if i in found and found[i][2] > 0.0]
            if fitted:
                depth = float(min(hi, max(lo, FLAT_PROBE_DEPTH_M * float(np.median(fitted)))))
                seen = {i: (found[i][0], res, channels) for i, (_, res, channels) in seen.items()}
                found = self._probed_centres(ev, seen, depth, FLAT_PROBE_FINE_M, 2 * FLAT_PROBE_FINE_M, 1)
                fitted = [found[i][2] for i in fit_runs if i in found and found[i][2] > 0.0]
                if fitted:
                    depth = float(min(hi, max(lo, depth * float(np.median(fitted)))))
            for i, (x, _, _) in found.items():
                phases[ev.models[i].run.name] = float(x)
        return dataclasses.replace(self, phases_x_m=phases, depth_start_m=depth)

    @staticmethod
    def _probed_centres(ev, seen, depth_m, step_m, reach_m, halvings):
        """Run index -> (centre, misfit, size) of the probe flat of ``depth_m`` that best explains the
        residual near ``seen``'s centres (class docstring, step 2)."""
        values = {"depth_m": depth_m, "impact_offset_m": 0.0}

        def evaluate(points):
            models = ev.models
            probe = WheelFlat(impact_x_m={models[i].run.name: x - models[i].scenario.conditions.step_position_m
                                          for i, x in points.items()})
            ev.prefetch(probe, values, list(points))
            out = {}
            for i in points:
                _, res, channels = seen[i]
                a, _ = ev.aligned(probe, values, i)     # the measurement aligned with the probe, as in a gap
                base = {c: np.interp(a.time_s, res.time_s, res.base[c]) for c in channels}
                out[i] = amplitude_misfit({c: a.meas[c] - base[c] for c in channels},
                                          {c: a.sim[c] - base[c] for c in channels}, res.noise)
            return out

        return scanned_minima(evaluate, {i: x for i, (x, _, _) in seen.items()}, step_m=step_m, reach_m=reach_m,
                              halvings=halvings)

    def first_impact_x_m(self, model) -> float:
        """The located (or given) centre of a run's first impact, m along the track.

        Parameters
        ----------
        model : RunModel
            The run's model.

        Returns
        -------
        float
            x, m.
        """
        given = self.impact_x_m
        if isinstance(given, dict) and model.run.name in given:
            return model.scenario.conditions.step_position_m + float(given[model.run.name])
        if isinstance(given, (int, float)):
            return model.scenario.conditions.step_position_m + float(given)
        if self.phases_x_m and model.run.name in self.phases_x_m:
            return float(self.phases_x_m[model.run.name])
        return model.scenario.conditions.step_position_m

    def _tag(self) -> str:
        given = self.impact_x_m
        items = sorted(given.items()) if isinstance(given, dict) else given
        phases = sorted(self.phases_x_m.items()) if self.phases_x_m else None
        return f"{items!r}/{phases!r}"

    def record_key(self, values):
        return record_key(f"{self.name}#{self._tag()}", self.check(values))

    def grid(self, model):
        """The located centres (offset 0) at the depth from the fitted runs' profiled sizes, or, without
        it, at 0.1, 0.3 and 0.6 mm.

        Parameters
        ----------
        model : RunModel
            The model of a fitted run (unused).

        Returns
        -------
        list of dict
            ``depth_m`` and ``impact_offset_m``, m.
        """
        if self.depth_start_m is not None:
            return [{"depth_m": float(self.depth_start_m), "impact_offset_m": 0.0}]
        return [{"depth_m": d, "impact_offset_m": 0.0} for d in (1e-4, 3e-4, 6e-4)]

    def passby_inputs(self, model, values):
        from ..wheel import FlattedWheel
        wheel = model.scenario.vehicle.leading_contact
        radius = _flat_radius_m(model)
        offset = values["impact_offset_m"] if self.impact_x_m is None else 0.0
        centre = self.first_impact_x_m(model) + offset
        return {"wheel_geometry": {wheel.name: FlattedWheel(radius, values["depth_m"], centre / radius)}}

    def _apply(self, model, values):
        return model.from_passby(model.passby(self.record_key(values), **self.passby_inputs(model, values)))

    def derived(self, values, model=None):
        """The flat's chord length and the wheel's circumference (m), and each run's first impact.

        Parameters
        ----------
        values : mapping of str to float
            ``depth_m`` (m) and ``impact_offset_m`` (m).
        model : RunModel, optional
            A run's model (its wheel radius R); without it nothing is derived.

        Returns
        -------
        dict
            ``length_m`` = 2 sqrt(2 R d - d^2) and ``period_m`` = 2 pi R (m), and with located phases
            ``first_impact_x_m[run]``: where the flat's centre first meets the rail, m from the step.
        """
        if model is None:
            return {}
        radius = _flat_radius_m(model)
        d = values["depth_m"]
        out = {"length_m": 2.0 * math.sqrt(max(2 * radius * d - d * d, 0.0)),
               "period_m": 2 * math.pi * radius}
        if self.phases_x_m:
            step = model.scenario.conditions.step_position_m
            for name, x in sorted(self.phases_x_m.items()):
                out[f"first_impact_x_m[{name}]"] = float(x + values["impact_offset_m"] - step)
        return out


@dataclass(frozen=True)
class RailRoughness(Effect):
    """``rail_roughness``: random rail-head roughness, PSD S0 n^-slope; its realisation estimated from the
    fitted runs' vehicle sensors (:mod:`~urva_exudyn.diagnosis.roughness`), predicted for the held-out runs.

    Without an estimate (no vehicle sensor in the fitted runs) a realisation drawn with ``seed`` over
    :data:`ROUGHNESS_PERIOD_M` centred on the step is used; with one, the likelihood sets S0 and the
    slope, and the fit does not refine them (:attr:`refine`).

    Attributes
    ----------
    seed : int
        Seed of the realisation used when there is no estimate (and for virtual measurements).
    estimate : RoughnessEstimate or None
        The realisation estimated from the fitted runs (:func:`estimate_roughness`), set by :meth:`prepared`.
    likelihood : dict or None
        Its maximum-likelihood ``psd_level_m3`` (m^3), ``slope`` (-) and ``noise_scale`` (-, one per noise
        band: :class:`~urva_exudyn.diagnosis.roughness.RoughnessEstimate`), with the standard deviations
        ``psd_level_m3_std`` and ``slope_std``, set by :meth:`prepared`.
    """

    name: str = "rail_roughness"
    stage: str = "source"
    needs_passby: bool = True
    parameters: tuple = (Parameter("psd_level_m3", 1e-9, 1e-6, 3e-8, "m^3", log=True),
                         Parameter("slope", 2.0, 4.0, 3.0, "-"))
    description: str = ("random rail-head roughness over the whole track (its realisation estimated from "
                        "the fitted runs' vehicle sensors)")
    confused_with: str = ("cannot be told apart from a wheel roughness or wheel flats with ground sensors "
                          "only (all raise the band levels alike; the realisation then falls back to band "
                          "levels), nor, in one short run, from a local rail defect; separated by an "
                          "axle-box accelerometer (the waveform, deconvolved into the rail's profile) and by a "
                          "direct roughness measurement of the rail head (EN 15610 trolley)")
    seed: int = ROUGHNESS_SEED
    estimate: object = field(default=None, compare=False, repr=False)
    likelihood: object = field(default=None, compare=False, repr=False)

    def prepared(self, ev, fit_runs):
        estimate = estimate_roughness(ev, fit_runs, fade_m=FADE_M)
        if estimate is None:
            return self
        bounds = {p.name: (p.lower, p.upper) for p in self.parameters}
        return dataclasses.replace(self, estimate=estimate, likelihood=estimate.hyperparameters(bounds))

    @property
    def refine(self):
        # with a measured realisation the gap barely depends on S0 and slope: the likelihood sets them
        return self.likelihood is None

    def own_uncertainty(self, values):
        if self.likelihood is None:
            return None
        return {p.name: self.likelihood[f"{p.name}_std"] for p in self.parameters}

    def grid(self, model):
        if self.likelihood is not None:
            return [{p.name: self.likelihood[p.name] for p in self.parameters}]
        return [{"psd_level_m3": s0, "slope": 3.0} for s0 in (1e-8, 1e-7)]

    def record_key(self, values):
        realisation = f"estimate {self.estimate.tag}" if self.estimate is not None else f"seed {self.seed}"
        return record_key(f"{self.name}#{realisation}", self.check(values))

    def passby_inputs(self, model, values):
        sc = model.scenario
        if self.estimate is not None:
            faded = self.estimate.profile(values["psd_level_m3"], values["slope"], self.likelihood["noise_scale"])
        else:
            from ..rail_profile import Roughness
            centre = sc.conditions.step_position_m
            rough = Roughness(values["psd_level_m3"], values["slope"], self.seed, 0.02, 2.0,
                              centre - ROUGHNESS_PERIOD_M / 2, centre + ROUGHNESS_PERIOD_M / 2)
            start = max(w.x_start_m for w in model.base_passby.wheels)
            faded = FadedProfile(rough, start + FADE_M[0], start + FADE_M[1])
        return {"profile": ProfileSum((sc.rail_profile(), faded))}

    def _apply(self, model, values):
        return model.from_passby(model.passby(self.record_key(values), **self.passby_inputs(model, values)))

    def derived(self, values, model=None):
        n = np.linspace(0.5, 50.0, 20000)
        s = values["psd_level_m3"] * n ** (-values["slope"])
        out = {"rms_m": float(np.sqrt(np.sum(s) * (n[1] - n[0])))}
        if self.estimate is not None:
            like = self.likelihood
            out.update({"estimated_rms_m": self.estimate.rms_m(values["psd_level_m3"], values["slope"],
                                                               like["noise_scale"]),
                        "estimated_from_channels": len(self.estimate.channels),
                        "estimated_stretch_m": self.estimate.length_m,
                        "noise_scale_likelihood": like["noise_scale_common"]})
            out.update({f"noise_scale_{lo:.0f}_{hi:.0f}_hz": scale
                        for (lo, hi), scale in zip(self.estimate.band_edges_hz, like["noise_scale"])})
        return out



def delayed(x: np.ndarray, delay_s: float, dt: float) -> np.ndarray:
    """``x(t - delay)`` on the same grid, zero before the record (band-limited phase shift).

    Parameters
    ----------
    x : numpy.ndarray
        Signals, time on the last axis.
    delay_s : float
        The delay, s.
    dt : float
        The time step, s.

    Returns
    -------
    numpy.ndarray
        The delayed signals: the whole-sample part of the delay by slicing (nothing wraps around,
        however long the delay), the fraction of a sample by a band-limited phase shift.
    """
    x = np.asarray(x, dtype=float)
    samples = delay_s / dt
    whole = int(math.floor(samples))
    out = np.zeros_like(x)
    n = x.shape[-1]
    if whole >= n:
        return out
    fraction = samples - whole
    y = fractional_shift(x, -fraction, axis=-1) if fraction > 1e-12 else x
    if whole >= 0:
        out[..., whole:] = y[..., :n - whole]
    else:
        out[..., :n + whole] = y[..., -whole:]
    return out


def wheel_groups(vehicle) -> list[tuple[float, ...]]:
    """The vehicle's wheel groups (bogies): contact wheels closer than :data:`GROUP_GAP_M`, front first.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    list of tuple of float
        Each group's wheel positions x_m (m, the vehicle's frame, +x forward), groups front first.
    """
    xs = sorted((b.x_m for b in vehicle.contact_bodies), reverse=True)
    groups: list[list[float]] = []
    for x in xs:
        if groups and groups[-1][-1] - x < GROUP_GAP_M:
            groups[-1].append(x)
        else:
            groups.append([x])
    return [tuple(g) for g in groups]


#: window of the energy envelopes that other_wheels correlates first (s)
ENVELOPE_WINDOW_S = 0.05


def _above_floor(energy: np.ndarray) -> np.ndarray:
    """The amplitude envelope of what rises above the energy envelope's median (the noise floor)."""
    return np.sqrt(np.maximum(energy - np.median(energy), 0.0))


#: spacings searched for further wheel groups (m): 1-40 m (a tram's bogies are 8-15 m apart), 5 cm steps
OTHER_WHEELS_SEARCH_M = np.arange(1.0, 40.0001, 0.05)
#: how many located spacings start the fit
OTHER_WHEELS_CANDIDATES = 3


@dataclass(frozen=True)
class OtherWheels(Effect):
    """``other_wheels``: the rest of the vehicle, ``count`` further wheel groups ``spacing_m`` apart.

    Group j (1 ... ``count``) passes ``j spacing_m`` behind the modelled vehicle
    with ``load_ratio`` times its force: by linear superposition (the soil stage
    is linear and time invariant, the track nearly so), the ground velocity
    becomes ``v(t) + load_ratio sum_j v(t - j spacing / speed)``.  Equal
    spacings fit a tram whose bogies are equally pitched (the example tram:
    9 m); the vehicle sensors are left as they are (the other groups reach them
    only through the car body, neglected).

    The fit starts where the residual points (:meth:`prepared`): the fitted
    runs' ground residuals are cross-correlated with their base events at the
    delays of spacings 1-40 m (:data:`OTHER_WHEELS_SEARCH_M`), first as
    energy envelopes (robust to a model-form error in the waveform), then as
    signals near each envelope peak; the peaks' amplitudes are the load ratios.
    When the scenario's vehicle is already a whole tram (two or more wheel
    groups, :func:`wheel_groups`), the base model holds the rest of that
    vehicle, and the effect is a further unit: its own located spacings, and
    the tram's length plus one bogie pitch (a second unit of the same tram),
    start the fit.

    Attributes
    ----------
    located : tuple of (float, float)
        Starting points located in the fitted runs' residuals, ``(spacing_m, load_ratio)`` pairs
        (m, -), set by :meth:`prepared`.
    """

    name: str = "other_wheels"
    stage: str = "source"
    needs_passby: bool = False
    parameters: tuple = (Parameter("spacing_m", 1.0, 40.0, 9.0, "m"),
                         Parameter("load_ratio", 0.2, 1.5, 1.0, "-"),
                         Parameter("count", 1, 3, 1, "groups", integer=True))
    description: str = "the rest of the tram: further wheel groups exciting the same track and ground"
    confused_with: str = ("cannot be told apart from a second vehicle or an echo in the ground (a buried "
                          "structure reflecting the event) arriving at the same delay, and with a single speed "
                          "a spacing from a delay; separated by runs at two speeds (a wheel group's delay "
                          "scales as 1/speed, an echo's does not) and by the vehicle's known bogie layout or "
                          "a wheel detector on the rail")
    located: tuple = field(default=(), compare=False)

    def prepared(self, ev, fit_runs):
        """Locate further wheel groups in the fitted runs' ground residuals (class docstring).

        Parameters
        ----------
        ev : Evaluator
            The evaluator holding the runs' models and measured records.
        fit_runs : sequence of int
            Indices of the runs the effect is fitted on (only their data enter).

        Returns
        -------
        OtherWheels
            A copy with :attr:`located` set, or itself when no fitted run has a ground sensor.
        """
        spacings = OTHER_WHEELS_SEARCH_M
        env_sum, sig_sum, used = np.zeros(spacings.size), np.zeros(spacings.size), 0
        for i in fit_runs:
            model = ev.models[i]
            res = run_residual(ev, i)
            if not res.ground:
                continue
            delays = spacings / max(model.speed_m_s, 1e-9)
            env = dataclasses.replace(res, residual={k: _above_floor(envelope(v, res.rate_hz, ENVELOPE_WINDOW_S))
                                                     for k, v in res.residual.items()},
                                      base={k: np.sqrt(envelope(v, res.rate_hz, ENVELOPE_WINDOW_S))
                                            for k, v in res.base.items()})
            env_sum += delay_correlation(env, res.ground, delays)
            sig_sum += delay_correlation(res, res.ground, delays)
            used += 1
        if not used:
            return self
        env_sum, sig_sum = env_sum / used, sig_sum / used
        located = []
        order = np.argsort(-env_sum)
        for k in order:
            s = spacings[k]
            if env_sum[k] <= 0 or any(abs(s - q) < 1.5 for q, _ in located):
                continue
            near = np.flatnonzero(np.abs(spacings - s) <= 0.75)
            best = near[int(np.argmax(sig_sum[near]))]
            ratio = float(np.clip(sig_sum[best], 0.2, 1.5)) if sig_sum[best] > 0 else 1.0
            located.append((float(spacings[best]), ratio))
            if len(located) >= OTHER_WHEELS_CANDIDATES:
                break
        groups = wheel_groups(ev.models[fit_runs[0]].scenario.vehicle)
        if len(groups) >= 2:
            pitch = (groups[0][0] - groups[-1][0]) / (len(groups) - 1)
            unit = groups[0][0] - groups[-1][-1] + pitch
            if 1.0 <= unit <= 40.0:
                located.append((float(unit), 1.0))
        return dataclasses.replace(self, located=tuple(located))

    def grid(self, model):
        if not self.located:
            return [{"spacing_m": s, "load_ratio": 1.0, "count": 1} for s in (2.0, 9.0, 12.0, 18.0)]
        points = [{"spacing_m": s, "load_ratio": a, "count": 1} for s, a in self.located]
        s, a = self.located[0]
        if 2 * s <= 40.0:
            points.append({"spacing_m": s, "load_ratio": a, "count": 2})
        return points

    def _apply(self, model, values):
        base = NONE.apply(model, {})
        dt = float(base.time_s[1] - base.time_s[0])
        signals = dict(base.signals)
        for s in model.ground_sensors:
            extra = sum(delayed(base.signals[s.name], j * values["spacing_m"] / max(model.speed_m_s, 1e-9), dt)
                        for j in range(1, int(values["count"]) + 1))
            signals[s.name] = base.signals[s.name] + values["load_ratio"] * extra
        return dataclasses.replace(base, signals=signals)

    def trailing_s(self, values, speed_m_s):
        """The last further group's delay behind the modelled vehicle.

        Parameters
        ----------
        values : mapping of str to float
            ``spacing_m`` (m) and ``count`` (groups).
        speed_m_s : float
            The run's speed, m/s.

        Returns
        -------
        float
            ``count spacing_m / speed``, s.
        """
        return int(values["count"]) * values["spacing_m"] / max(speed_m_s, 1e-9)

    def derived(self, values, model=None):
        """The further groups' positions behind the modelled vehicle and, for a run, the delay between groups.

        Parameters
        ----------
        values : mapping of str to float
            ``spacing_m`` (m), ``load_ratio`` (-), ``count`` (groups).
        model : RunModel, optional
            A run's model (its speed, m/s).

        Returns
        -------
        dict
            ``group_j_behind_m`` = j ``spacing_m`` (m) for j = 1 ... ``count``; with a model ``delay_s``
            = ``spacing_m`` / speed (s; group j arrives j times that later); when the effect was located
            (:meth:`prepared`), ``located_spacing_m``, the located spacing nearest the fitted one (m).  The
            gap's windows follow the modelled vehicle, so a further group that passes after it lies in the
            decay window, whose band energies hardly depend on when it passes: the gap can be flat in the
            spacing (within 0.03 dB over 11-16 m in a blind-trial campaign), and the located spacing, from
            the residual's envelope in time, is then the better estimate.
        """
        out = {f"group_{j}_behind_m": j * values["spacing_m"] for j in range(1, int(values["count"]) + 1)}
        if model is not None:
            out["delay_s"] = values["spacing_m"] / max(model.speed_m_s, 1e-9)
        if self.located:
            out["located_spacing_m"] = min((s for s, _ in self.located), key=lambda s: abs(s - values["spacing_m"]))
        return out
