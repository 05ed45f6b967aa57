"""Effects that act on the track: ``voided_sleeper``, ``track_stiffness``.

Part of the catalogue (:mod:`urva_exudyn.diagnosis.effects`, the public door:
``effects.effect(name)`` and ``effects.CATALOGUE``); the signatures and
parameters are documented there and in the README's diagnosis catalogue.
Both need a new pass-by for each parameter set.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from .locate import located_x_m, run_residual
from .model import Effect, Parameter, record_key

__all__ = ["VOID_MAX_SLEEPERS", "VOID_OFFSET_RANGE", "VOID_MIN_PEAK", "HANGING_MIN_GAP_M", "VoidedSleeper", "TrackStiffness", "voided_track"]

#: the longest void, sleepers
VOID_MAX_SLEEPERS = 4
#: the void's first sleeper, counted from the sleeper at or just before the step: (lowest, highest)
VOID_OFFSET_RANGE = (-6, 6)
#: a void counts as hanging (for the report) with a gap of at least this, m
HANGING_MIN_GAP_M = 5e-5
#: a located void counts when the residual at the nearest ground sensor reaches this many noise levels
VOID_MIN_PEAK = 5.0


def _support_index(track, x_m: float) -> int | None:
    for i, s in enumerate(track.supports):
        if abs(s.position_m - x_m) < 1e-6:
            return i
    return None


def _step_sleeper(track, step_x_m: float) -> int:
    """Index on the sleeper grid of the sleeper at or just before the step."""
    return math.floor(step_x_m / track.nominal_spacing_m + 1e-9)


def voided_track(track, step_x_m: float, values):
    """The track with a void: ``count`` adjacent sleepers from ``sleeper_offset`` on, softened and/or hanging.

    Each voided sleeper's ballast stiffness and damping are multiplied by
    ``stiffness_ratio``, and its ``ballast_gap_m`` set (a hanging sleeper: the
    ballast touches only once the sleeper has moved down by the gap).  A
    sleeper of the grid that the track does not hold is added (with the track's
    default support).

    Parameters
    ----------
    track : Track
        The base track.
    step_x_m : float
        Position of the step, m (the offsets count from the sleeper at or just before it).
    values : dict
        ``sleeper_offset`` and ``count`` (integers), ``stiffness_ratio`` (dimensionless) and
        ``ballast_gap_m`` (m).

    Returns
    -------
    Track
        The voided track.
    """
    spacing = track.nominal_spacing_m
    first = _step_sleeper(track, step_x_m) + int(values["sleeper_offset"])
    r, gap = values["stiffness_ratio"], values.get("ballast_gap_m", 0.0)
    supports = list(track.supports)
    for k in range(first, first + int(values.get("count", 1))):
        x = k * spacing
        i = _support_index(track, x)
        template = supports[i] if i is not None else dataclasses.replace(
            track.default_support or supports[0], position_m=x)
        weak = dataclasses.replace(template, k_ballast_n_per_m=template.k_ballast_n_per_m * r,
                                   c_ballast_n_s_per_m=template.c_ballast_n_s_per_m * r,
                                   ballast_loss_factor=template.ballast_loss_factor * r, ballast_gap_m=gap)
        if i is not None:
            supports[i] = weak
        else:
            supports = sorted(supports + [weak], key=lambda s: s.position_m)
    return dataclasses.replace(track, supports=tuple(supports))


@dataclass(frozen=True)
class VoidedSleeper(Effect):
    """``voided_sleeper``: a run of 1-4 adjacent sleepers with a void under them, softened or hanging.

    ``sleeper_offset`` (integer) is the void's first sleeper, counted from the
    sleeper at or just before the step; ``count`` (integer, 1-4) its length in
    sleepers; ``stiffness_ratio`` multiplies their ballast stiffness and damping
    (softened support); ``ballast_gap_m`` > 0 makes them hang (a unilateral gap
    that closes under load: nonlinear, computed in the pass-by,
    :func:`urva_exudyn.track.hanging_ballast_force`).  The two modes: softened
    (gap 0, ratio < 1) and hanging (gap > 0, ratio about 1).

    The grid is centred where the residual points (:meth:`prepared`: the
    leading wheel's position at the largest residual, relative to noise, of
    the ground sensor nearest the track in the fitted runs, the ground waves'
    delay taken off; the step's sleeper when it points nowhere): every length
    1-4 softened and two sleepers hanging, plus two softened at the step.

    Attributes
    ----------
    located_offset : int or None
        The located void's centre, in sleepers from the sleeper at or just before the step, set by
        :meth:`prepared` (None: not located; the grid is centred on the step's sleeper).
    """

    name: str = "voided_sleeper"
    stage: str = "track"
    needs_passby: bool = True
    parameters: tuple = (Parameter("sleeper_offset", VOID_OFFSET_RANGE[0], VOID_OFFSET_RANGE[1], 0, "sleepers",
                                   integer=True),
                         Parameter("count", 1, VOID_MAX_SLEEPERS, 1, "sleepers", integer=True),
                         Parameter("stiffness_ratio", 0.02, 1.0, 0.1, "-", log=True,
                                   natural_ends=("lower", "upper")),
                         Parameter("ballast_gap_m", 0.0, 3e-3, 0.0, "m", natural_ends=("lower",)))
    description: str = "a void under 1-4 adjacent sleepers: weak ballast support or a hanging sleeper"
    confused_with: str = ("cannot be told apart from a global ballast softening (track_stiffness) with "
                          "ground sensors a few metres away opposite one point (a void of two sleepers under "
                          "the wheel and a softer ballast everywhere give nearly the same sleeper forces summed "
                          "over the track), nor a short deep void from a longer shallow one; separated "
                          "by a ground sensor near the void (its level falls off within a few sleepers of it), "
                          "by a sleeper accelerometer (a hanging sleeper moves several times as much as its "
                          "neighbours, and its motion is clipped when the gap closes), or by a receptance "
                          "measured over and away from it")
    located_offset: int | None = field(default=None, compare=False)

    def prepared(self, ev, fit_runs):
        """Where the residual points: the leading wheel's position at the nearest ground sensor's largest
        residual (the ground waves' delay taken off), as a sleeper offset from the step's.

        Parameters
        ----------
        ev : Evaluator
            The evaluator holding the runs' models and measured records.
        fit_runs : sequence of int
            Indices of the runs the effect is fitted on (only their data enter).

        Returns
        -------
        VoidedSleeper
            A copy with :attr:`located_offset` set, or itself when no residual peak reaches
            :data:`VOID_MIN_PEAK` noise levels.
        """
        best, offset = 0.0, None
        for i in fit_runs:
            model = ev.models[i]
            res = run_residual(ev, i)
            if not res.ground:
                continue
            soil = model.scenario.soil
            speed = getattr(soil, "c_rayleigh_m_s", None)
            x, peak = located_x_m(model, res, res.ground[:1], wave_speed_m_s=speed)
            if peak > best and math.isfinite(x):
                track = model.scenario.track
                k = round(x / track.nominal_spacing_m) - _step_sleeper(track, model.scenario.conditions.step_position_m)
                best, offset = peak, int(min(VOID_OFFSET_RANGE[1], max(VOID_OFFSET_RANGE[0], k)))
        if offset is None or best < VOID_MIN_PEAK:
            return self
        return dataclasses.replace(self, located_offset=offset)

    def grid(self, model):
        """Voids of 1-4 sleepers softened (ratio 0.1), centred where the residual points and one sleeper
        before, 2 hanging (gap 1 mm) centred there (the step's sleeper when it points nowhere), and 2
        softened at the step's if that differs: at most 10 pass-bys per fitted run (a pass-by of a whole
        record costs seconds).  The residual's peak lay at or past the void's far end in the campaigns
        looked at (a four-sleeper void from -1 located at +2, a one-sleeper void at +1 located at +2),
        hence the centres one sleeper before it too; the fit's integer search moves on from the best.

        Parameters
        ----------
        model : RunModel
            The model of a fitted run (unused: the offsets count in sleepers from the step's).

        Returns
        -------
        list of dict
            ``sleeper_offset`` and ``count`` (sleepers), ``stiffness_ratio`` (-), ``ballast_gap_m`` (m).
        """
        lo, hi = VOID_OFFSET_RANGE

        def first(centre, n):
            return min(hi, max(lo, centre - (n - 1) // 2))

        c = self.located_offset if self.located_offset is not None else 0
        starts = dict.fromkeys((first(c, n) - back, n) for n in range(1, VOID_MAX_SLEEPERS + 1) for back in (0, 1)
                               if first(c, n) - back >= lo)
        points = [{"sleeper_offset": a, "count": n, "stiffness_ratio": 0.1, "ballast_gap_m": 0.0} for a, n in starts]
        points.append({"sleeper_offset": first(c, 2), "count": 2, "stiffness_ratio": 1.0, "ballast_gap_m": 1e-3})
        points.append({"sleeper_offset": first(0, 2), "count": 2, "stiffness_ratio": 0.1, "ballast_gap_m": 0.0})
        return list({tuple(p.values()): p for p in points}.values())         # each point once

    def neighbours(self, values):
        """The voids one sleeper away from ``values``: shifted by one, or one longer or shorter at
        either end, inside the offset range and 1-4 sleepers (the other parameters as given).

        Parameters
        ----------
        values : mapping of str to float
            A full parameter set (SI units).

        Returns
        -------
        list of dict
            At most six neighbouring voids.
        """
        lo, hi = VOID_OFFSET_RANGE
        first, n = int(values["sleeper_offset"]), int(values["count"])
        moves = ((first - 1, n), (first + 1, n), (first - 1, n + 1), (first, n + 1), (first, n - 1),
                 (first + 1, n - 1))
        return [{**values, "sleeper_offset": float(a), "count": float(b)} for a, b in moves
                if lo <= a <= hi and 1 <= b <= VOID_MAX_SLEEPERS]

    def record_key(self, values):
        return record_key(self.name, self.check(values))

    def passby_inputs(self, model, values):
        sc = model.scenario
        track = voided_track(sc.track, sc.conditions.step_position_m, values)
        return {"scenario": dataclasses.replace(sc, track=track)}

    def _apply(self, model, values):
        return model.from_passby(model.passby(self.record_key(values), **self.passby_inputs(model, values)))

    def derived(self, values, model=None):
        """The void's first and last sleeper positions (m along the track) and whether it hangs (1: a gap of
        at least :data:`HANGING_MIN_GAP_M`) or not (0).

        Parameters
        ----------
        values : mapping of str to float
            Parameter values (SI units).
        model : RunModel, optional
            A run's model (its track's sleeper spacing and step position); without it only ``hanging``.

        Returns
        -------
        dict
            ``hanging`` (0 or 1), and with a model ``sleeper_x_m`` and ``last_sleeper_x_m`` (m).
        """
        out = {"hanging": 1.0 if values.get("ballast_gap_m", 0.0) >= HANGING_MIN_GAP_M else 0.0}
        if model is None:
            return out
        sc = model.scenario
        spacing = sc.track.nominal_spacing_m
        first = _step_sleeper(sc.track, sc.conditions.step_position_m) + int(values["sleeper_offset"])
        out.update({"sleeper_x_m": first * spacing, "last_sleeper_x_m": (first + int(values["count"]) - 1) * spacing})
        return out


@dataclass(frozen=True)
class TrackStiffness(Effect):
    """``track_stiffness``: railpad and ballast stiffness of every sleeper off their identified values (eq. 2).

    ``pad_factor`` and ``ballast_factor`` (0.5-2, log) multiply ``k_pad`` and
    ``k_ballast`` (damping kept).
    """

    name: str = "track_stiffness"
    stage: str = "track"
    needs_passby: bool = True
    parameters: tuple = (Parameter("pad_factor", 0.5, 2.0, 1.0, "-", log=True),
                         Parameter("ballast_factor", 0.5, 2.0, 1.0, "-", log=True))
    description: str = "railpad and ballast stiffness off their identified values"
    confused_with: str = ("cannot be told apart from a void of a few sleepers under the wheel "
                          "(voided_sleeper) with ground sensors opposite one point only, and a ballast factor "
                          "trades off against the soil's stiffness under the sleepers; separated by a "
                          "receptance (hammer test) at two or more places along the track, or ground "
                          "sensors at several positions along it")

    def grid(self, model):
        return [{"pad_factor": 1.0, "ballast_factor": 1.0}]

    def passby_inputs(self, model, values):
        sc = model.scenario
        track = sc.track.scaled(k_pad_n_per_m=values["pad_factor"], k_ballast_n_per_m=values["ballast_factor"])
        return {"scenario": dataclasses.replace(sc, track=track)}

    def _apply(self, model, values):
        return model.from_passby(model.passby(self.record_key(values), **self.passby_inputs(model, values)))
