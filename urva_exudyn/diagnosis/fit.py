"""Fit each effect of the catalogue on some runs, judge it on the others, rank, decide.

Split (:func:`split_runs`): runs are ordered by (speed, tyre stiffness, name);
with four runs or more, the runs at positions 1 and 2 of every four are
held out and the others fitted (four standard runs, two speeds x two tyre
stiffnesses: fitted on (slow, soft) and (fast, stiff), held out on (slow,
stiff) and (fast, soft), so that every speed and every tyre is on both
sides).  Two or three runs: the last one is held out.  One run: nothing can
be held out; the held-out gap is the fitted one (``heldout`` flags it).

The runs, their whole measured span and their alignment: :class:`~urva_exudyn.diagnosis.evaluator.Evaluator`.

Fit of one effect (:func:`fit_effect`):

1. its grid (:meth:`~urva_exudyn.diagnosis.effects.Effect.grid`: a few
   starting points; integer parameters such as a sleeper index start there)
   is evaluated on the fitted runs, each point with the runs aligned anew
   over the whole record, and the best point kept; its alignment anchors
   the evaluations that follow, which align within one sample of it
   (:meth:`~urva_exudyn.diagnosis.evaluator.Evaluator.set_anchor`: an effect
   that changes the record much moves the best shift, by 7 ms for a
   four-sleeper void);
2. from it (unless the effect estimates its parameters itself, ``refine`` False:
   ``rail_roughness`` with a measured realisation), the continuous parameters are refined by
   ``scipy.optimize.least_squares`` (trust region, bounds) on the cell
   residual vector (:func:`~urva_exudyn.diagnosis.gap.residual_vector`) in
   unit coordinates (log for log parameters), forward differences of step
   ``DIFF_STEP``, at most ``max_evaluations`` (default ``4 (n + 1)`` for n
   continuous parameters) model evaluations (each one
   simulation of every fitted run, pass-bys cached); the best evaluated
   point is the result.  The grid's points, each round's integer neighbours
   (step 3) and each Jacobian's points are made in one batch for the workers
   (:meth:`~urva_exudyn.diagnosis.evaluator.Evaluator.prefetch_many`), then
   evaluated in order: the same evaluations as one point at a time;
3. the integer parameters are searched next to the result
   (:meth:`~urva_exudyn.diagnosis.model.Effect.neighbours`: each one step
   either way; a void shifted by a sleeper, or one longer or shorter at
   either end), the continuous ones held: the fit moves to the best
   neighbour while one lowers the fitted runs' gap by at least
   ``INTEGER_MIN_GAIN_DB`` (at most ``INTEGER_ROUNDS`` moves), and after a
   move step 2 is repeated from there.
   A grid places a void where the residual points, which can be its far
   end (a four-sleeper void found as two, benchmarks/README); the grid alone
   never corrects that.  Not run from a given start (the backfit);
4. the runs aligned anew at the result (the held-out ones too: the base
   model's alignment is searched on every run as well), and the gap there on
   the fitted and on the held-out runs; an alignment 1 ms or more from the
   base model's is noted in the result (``REALIGNED_NOTE_MS``), and so is a continuous parameter
   at a bound that limits its search (:func:`range_end_note`).

Before its fit, each effect is :meth:`~urva_exudyn.diagnosis.effects.Effect.prepared`
on the fitted runs (``rail_roughness`` estimates the measured realisation
from their vehicle sensors); the held-out runs' data never enter a fit.

Decision (:func:`decide`): effects are ranked by their sensor-balanced
held-out gap (:func:`~urva_exudyn.diagnosis.gap.balanced_gap`: the RMS over
sensors of each sensor's gap, so that every sensor weighs the same and the
loudest cells cannot decide alone); the best is accepted only if it shrinks
that gap by at least

    threshold = max(MIN_REDUCTION_DB, MIN_RELATIVE_REDUCTION * G_base, NOISE_FACTOR * G_noise)

where ``G_noise`` (:func:`~urva_exudyn.diagnosis.gap.noise_gap_db`) is the gap
that the measurement's pre-event content alone, taken as noise, would leave
with a perfect model, and only if it agrees with "where": an effect acting
on the source is vetoed (:func:`vetoed`) when it makes a sensor that matches
without it (held-out gap at most ``MATCH_DB``) worse by more than
``max(VETO_MIN_DB, VETO_RELATIVE x its gap)``; and only if it names a stage of
the path (:func:`stage_ambiguity`): the best effect acting at another stage
(source, track, soil) must leave a balanced held-out gap larger by the
threshold as well (a rival whose fit lies at the end of its search range does
not count; nor does such a fit win where another at its stage, inside its
range, leaves a gap within the threshold of it: :func:`leading_fit`).  Otherwise the answer is ``none``, except that two effects
at different stages within the threshold of each other are accepted
together when the pair passes the forward selection's rule below, and the
best alone when no pair passes but, fitted on top of its rival, it still
shrinks the gap by the threshold (:func:`nested_tie_break`).  The stage
rule was added after a model-form-error campaign (exact Lamb soil, pad,
ballast and soil speeds 2-4 % off, no effect) was pinned on ``soil_layer``
(balanced held-out gap 1.71 -> 0.83 dB, at its bounds: 0.3 m, 160 m/s), with
``soil_damping`` (1.07 dB) and ``track_stiffness`` (1.23 dB) close behind; the
rule keeps that campaign at ``none`` by a narrow margin (0.40 dB against a
threshold of 0.5, ``tests/test_blind_trial_cases.py``).

Two effects at once (:func:`forward_selection`): after the winner, the next
``COMBINE_CANDIDATES`` effects of the ranking are each fitted on top of it
(:class:`~urva_exudyn.diagnosis.model.OnTop`, the winner's parameters fixed);
the best pair is accepted only if it shrinks the held-out gap again by the
threshold, the same rule applied to the gap the winner leaves, and is not
vetoed.  Fitted alone, the winner takes up part of the second effect's gap
too (a soil damping fitted to data that also hold a wheel flat's impacts
comes out too strong), which the second, fitted on top of it with the
winner fixed, cannot give back; so when the best pair falls short of the
threshold but reaches at least ``BACKFIT_SHARE`` of it, the winner is
refitted on top of the second from its own values (:func:`backfit`: one step
of coordinate descent towards the joint fit), and the pair is judged with
the better of the two.  A pair that passes without it is accepted as it is
(the winner's parameters those of its single fit), for time.  The stage
rule is not applied to the second step (measured: it cost a blind-trial
campaign its right answer, benchmarks/README).
``diagnosis.json`` keeps ``ranking`` (single effects) and adds
``combination``.

Uncertainty of the winner's parameters (:func:`parameter_uncertainty`): a
forward-difference Jacobian ``J`` of the residual vector ``r`` at the result
(one model evaluation at the result and one per continuous parameter, the
same as the former estimate took) and three
estimates in unit coordinates (log for log parameters), mapped back to the
parameters' units:

* independent cells (:func:`independent_covariance`):
  ``s^2 (J^T J)^-1``, ``s^2 = |r|^2 / (m_eff - n)`` with
  ``m_eff = (sum w)^2 / sum w^2`` the effective number of cells.  Right when
  the residual is white noise; far too small when it is model-form error
  (base parameters a few % off, another soil model), which is smooth across
  the bands and windows of a sensor, so that the cells of one sensor in one
  run err together (the former estimate: a blind trial in the
  model-form-error mode had 1 of 3 true values within +-2 of these standard
  deviations);
* correlated along the bands (:func:`band_effective_cells`): the same with
  ``m_eff`` replaced by ``m_eff (1 - rho) / (1 + rho)``, the effective sample
  size of a first-order autoregressive series, ``rho`` the residual's
  lag-one correlation between neighbouring bands (pooled over sensors,
  windows and runs; 0.7-0.9 on model-form error, about 0 on noise).  It
  scales with the size of what the fit left unexplained, so it also sees an
  error that all sensors share;
* cluster-robust (:func:`cluster_covariance`): the sandwich
  ``(J^T J)^-1 (sum_g J_g^T u_g u_g^T J_g) (J^T J)^-1`` over the G clusters
  (one per sensor per fitted run, the blocks in which the residual is
  correlated), with the clusters taken as independent of one another but any
  correlation allowed within one, and each cluster's residual ``r_g``
  corrected for its leverage, ``u_g = (I - H_gg)^(-1/2) r_g`` (the
  bias-reduced "CR2" form; the plain ``G / (G - 1)`` factor corrects only on
  average, and too little where a few clusters carry the fit).  It measures
  how much the sensors and runs disagree about the parameters, whatever the
  correlation within each, and is multiplied by ``t_{G-1} / 2``, the
  quantile of Student's t with G - 1 degrees of freedom at the normal's +-2
  (97.7 %) over 2 (7.0 for G = 2, 2.26 for 3, 1.32 for 6, 1.13 for 12): with
  few clusters the sandwich's own spread is large (it rests on G scores),
  and the factor makes +-2 of it the t interval, which holds the truth about
  95 % of the time when the clusters err independently.

The standard deviation reported is the largest of the three
(:func:`calibrated_std`), so never smaller than the former independent-cells
one: that one is right for white noise and a floor when the clusters happen
to agree (each of the others can then come out too small by chance).

Measured.  On a synthetic weighted least-squares problem shaped like the
diagnosis (``tests/test_fit_uncertainty.py``: blocks of 5 windows x 15
bands with energy-like weights, errors smooth across the bands of a block
plus white noise, blocks independent, 500 draws), +-2 reported standard
deviations hold the truth for 94 % of the parameters with 3 clusters, 96 %
with 6 and 95 % with 12 (the independent-cells ones for 39 %, 50 % and
54 %; the plain ``G / (G - 1)`` sandwich without the t factor for 64 %,
87 % and 90 %; without the band term, i.e. the larger of the
independent-cells one and the cluster term with its t factor, for 92 %, 94 %
and 94 %); on white noise alone for 99 % (the independent-cells ones 98 %).  On six blind-trial campaigns in the model-form-error mode (three
``soil_damping``, three ``track_stiffness``, 12 parameters;
``benchmarks/bench_blind_trial.py``), 10 of 12 true values within +-2 (the
independent-cells standard deviations: 4 of 12, the larger of them and the
cluster term 5 of 12; on the two campaigns first seen after the band term
was added, 4 of 4, 2 of 4 and 2 of 4); the two outside are the soil's Q0 (3.9
and 3.3 standard deviations off; 14 and 10 before), which the soil's
model-form error biases alike at every sensor, by a factor 2.6 in one case.

Limits.  The band term assumes the cells independent across windows,
sensors and runs once the correlation along the bands is counted; the
cluster term assumes the clusters independent.  An error that moves every
sensor's optimum the same way and leaves a small residual (presumably the
damping taking up a soil a few % off) is seen by neither and not counted:
90 % coverage is not reached on such data (10 of 12 above, 83 %; a sample
too small to say more, two thirds of it the one the band term was added on).
In the whole-catalogue blind trial (18 campaigns, seed 50, benchmarks/README)
18 of 20 parameters of correctly named effects lay within +-2 as run (90 %),
and 24 of 26 (92 %) with four campaigns re-decided on their kept fits; the
two outside are the soil's Q0 again (2.2 and 4.2 standard deviations off).
The diagnosis has few clusters: two fitted runs with three sensors make 6,
one fitted run with two ground sensors only 2, where the factor is 7 and
the cluster term says little.  With one cluster (one sensor, one run) the
cluster term is left out.

Effects that estimate their parameters themselves report their own
(:meth:`~urva_exudyn.diagnosis.model.Effect.own_uncertainty`):
``rail_roughness``'s come from the curvature of its marginal likelihood, whose
Gaussian model of the profile holds the correlation that the roughness
itself makes along the rail but, like the independent-cells estimate, not a
model-form error (e.g. a vehicle transfer a few % off); they are not
corrected here, since that likelihood couples all channels through the one
profile and has no per-cluster terms to form a sandwich from.  With one
noise scale per band they held the truth within +-2 for 4 of 4 parameters
in the two roughness campaigns of the whole-catalogue blind trial with
model-form error (2 of 4 with one noise scale for all bands): a sample too
small to call them calibrated.
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import norm as normal
from scipy.stats import t as student_t

from ..errors import SolverError
from ..processes import TaskFailed
from .effects import CATALOGUE
from .evaluator import Evaluator
from .model import DIFF_STEP, NONE, Effect, OnTop
from .gap import balanced_gap, noise_gap_db, residual_vector, scalar_gap, sensor_gaps

__all__ = ["MIN_REDUCTION_DB", "MIN_RELATIVE_REDUCTION", "NOISE_FACTOR", "MATCH_DB", "VETO_MIN_DB",
           "VETO_RELATIVE", "COMBINE_CANDIDATES", "ROUGHNESS_WITHOUT_VEHICLE_SENSOR", "DEFAULT_MAX_EVALUATIONS", "Evaluator", "split_runs",
           "EffectFit", "fit_effect", "parameter_uncertainty", "independent_covariance",
           "cluster_covariance", "band_effective_cells", "calibrated_std", "residual_clusters", "Ranking", "Combination", "threshold_db", "stage_ambiguity", "leading_fit", "nested_tie_break",
           "vetoed", "decide", "rank_effects", "forward_selection", "backfit", "BACKFIT_SHARE", "INTEGER_ROUNDS",
           "INTEGER_MIN_GAIN_DB", "REALIGNED_NOTE_MS", "RANGE_END_TOLERANCE", "range_end_note"]

MIN_REDUCTION_DB = 0.5
MIN_RELATIVE_REDUCTION = 0.2
NOISE_FACTOR = 1.0
#: a sensor whose held-out gap without any effect is at most this (dB) matches
MATCH_DB = 1.0
#: a source effect is vetoed when it makes a matching sensor worse by more than max(VETO_MIN_DB, VETO_RELATIVE x its gap)
VETO_MIN_DB = 0.3
VETO_RELATIVE = 0.5
#: the note of rail_roughness when no run has a vehicle sensor
ROUGHNESS_WITHOUT_VEHICLE_SENSOR = (
    "no vehicle sensor: the roughness realisation cannot be measured (axle-box method), so a seeded "
    "realisation of the fitted PSD stands in and only band levels can match, not waveforms")
#: the pair's first effect is refitted on top of the second (:func:`backfit`) when the second, on top of it,
#: falls short of the second threshold but reaches at least this share of it (a pair far from it is not worth
#: the refit; a pair that passes is accepted without it, for time: a pass-by winner's refit cost a campaign
#: 484 s against 180 s)
BACKFIT_SHARE = 0.5
#: forward selection fits this many runners-up of the single-effect ranking on top of the winner (None: all)
COMBINE_CANDIDATES = 3
#: model evaluations of the least-squares refinement: None = 4 (n_free + 1)
DEFAULT_MAX_EVALUATIONS = None
#: a fit's alignment this far (ms) from the base model's is noted in its result
REALIGNED_NOTE_MS = 1.0
#: the integer search moves at most this many times to a better neighbour (:func:`fit_effect`, step 3)
INTEGER_ROUNDS = 3
#: ... and only to one that lowers the fitted runs' gap by at least this, dB: a tenth of the decision's
#: smallest threshold (MIN_REDUCTION_DB), so that a move which changes nothing measurable is not taken (a
#: further wheel group beyond the record's end gained 0.0004 dB on a campaign with one)
INTEGER_MIN_GAIN_DB = 0.1 * MIN_REDUCTION_DB
#: a fitted continuous parameter this close to a bound of its search (unit coordinates) is noted as at the end
#: of its range (:func:`range_end_note`)
RANGE_END_TOLERANCE = 0.01


def split_runs(runs: Sequence) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(fitted, held-out) run indices (module docstring).

    Parameters
    ----------
    runs : sequence of Run
        The runs (their conditions and names).

    Returns
    -------
    (tuple of int, tuple of int)
        Indices of the fitted and of the held-out runs.
    """
    order = sorted(range(len(runs)), key=lambda i: (runs[i].conditions.speed_m_s,
                                                   runs[i].conditions.tyre_stiffness_n_per_m, runs[i].name))
    n = len(order)
    if n == 1:
        return (order[0],), (order[0],)
    if n < 4:
        return tuple(order[:-1]), (order[-1],)
    held = tuple(order[k] for k in range(n) if k % 4 in (1, 2))
    fit = tuple(order[k] for k in range(n) if k % 4 not in (1, 2))
    return fit, held


@dataclass(frozen=True)
class EffectFit:
    """One effect fitted: parameters, gaps before/after on the fitted and held-out runs.

    Attributes
    ----------
    effect, stage : str
        The effect's name and where on the path it acts.
    parameters, derived : mapping of str to float
        Fitted parameters and derived quantities (SI units).
    gap_before, gap_after : float
        Scalar gap (:func:`~urva_exudyn.diagnosis.gap.scalar_gap`) of the fitted runs without and with it, dB.
    heldout_gap_before, heldout_gap_after : float
        The same on the held-out runs, dB.
    evaluations : int
        Model evaluations the fit took.
    uncertainty : mapping of str to float, optional
        Standard deviations of the parameters (SI units), for the winner.
    note : str
        A remark (a veto, a fallback).
    heldout_balanced_before, heldout_balanced_after : float
        Sensor-balanced held-out gap (:func:`~urva_exudyn.diagnosis.gap.balanced_gap`) without and with it,
        dB: the decision's gap.
    heldout_by_sensor_before, heldout_by_sensor_after : mapping of str to float
        Held-out gap of each sensor without and with it, dB.
    vetoed : bool
        True when the effect acts on the source and makes a matching sensor worse (:func:`vetoed`).
    wall_s : float
        Wall time of its preparation and fit in :func:`rank_effects`, s (NaN elsewhere).
    at_range_end : bool
        True when a fitted continuous parameter lies at a bound that limits its search
        (:func:`range_end_note`): such a fit does not rival the best effect in :func:`stage_ambiguity`, and
        yields to a fit at its stage inside its range within the threshold (:func:`leading_fit`).
    """

    effect: str
    stage: str
    parameters: Mapping[str, float]
    derived: Mapping[str, float]
    gap_before: float
    gap_after: float
    heldout_gap_before: float
    heldout_gap_after: float
    evaluations: int
    uncertainty: Mapping[str, float] | None = None
    note: str = ""
    heldout_balanced_before: float = math.nan
    heldout_balanced_after: float = math.nan
    heldout_by_sensor_before: Mapping[str, float] = field(default_factory=dict)
    heldout_by_sensor_after: Mapping[str, float] = field(default_factory=dict)
    vetoed: bool = False
    wall_s: float = math.nan
    at_range_end: bool = False

    @property
    def heldout_reduction_db(self) -> float:
        """Held-out scalar gap before minus after, dB."""
        return self.heldout_gap_before - self.heldout_gap_after

    @property
    def decision_before(self) -> float:
        """The decision's held-out gap without the effect, dB (sensor-balanced; the scalar one if unknown)."""
        return self.heldout_gap_before if math.isnan(self.heldout_balanced_before) else self.heldout_balanced_before

    @property
    def decision_after(self) -> float:
        """The decision's held-out gap with the effect, dB."""
        return self.heldout_gap_after if math.isnan(self.heldout_balanced_after) else self.heldout_balanced_after

    def to_json(self) -> dict:
        """The fit as a JSON-ready dict (the keys of ``ranking`` in ``diagnosis.json``)."""
        out = {"effect": self.effect, "stage": self.stage, "parameters": dict(self.parameters),
               "gap_before": self.gap_before, "gap_after": self.gap_after,
               "heldout_gap_before": self.heldout_gap_before, "heldout_gap_after": self.heldout_gap_after,
               "heldout_reduction_db": self.heldout_reduction_db, "derived": dict(self.derived),
               "heldout_balanced_gap_before": self.decision_before,
               "heldout_balanced_gap_after": self.decision_after,
               "heldout_gap_by_sensor_before": dict(self.heldout_by_sensor_before),
               "heldout_gap_by_sensor_after": dict(self.heldout_by_sensor_after),
               "vetoed": self.vetoed, "at_range_end": self.at_range_end, "evaluations": self.evaluations}
        if math.isfinite(self.wall_s):
            out["wall_s"] = self.wall_s
        if self.uncertainty is not None:
            out["parameters_std"] = dict(self.uncertainty)
        if self.note:
            out["note"] = self.note
        return out


class _Budget(Exception):
    pass


def _did_not_converge(error: Exception) -> bool:
    """Whether a model evaluation failed because its pass-by did not converge (in this process,
    or in a worker, where the error comes back as text): such parameters lie outside the model."""
    return isinstance(error, SolverError) or (isinstance(error, TaskFailed)
                                              and str(error).startswith(SolverError.__name__))


def _gaps_or_none(ev: Evaluator, effect: Effect, values: Mapping[str, float], runs: Sequence[int], *,
                  search: bool = False):
    """``ev.gaps(...)``, or None when a pass-by of these parameters does not converge."""
    try:
        return ev.gaps(effect, values, runs, search=search)
    except (SolverError, TaskFailed) as error:
        if _did_not_converge(error):
            return None
        raise


def _base_gaps(ev: Evaluator, fit_runs, heldout_runs, under=None) -> dict:
    effect, values = under if under is not None else (NONE, {})
    held = ev.gaps(effect, values, heldout_runs)
    return {"fit": scalar_gap(ev.gaps(effect, values, fit_runs)), "heldout": scalar_gap(held),
            "balanced": balanced_gap(held), "by_sensor": sensor_gaps(held)}


def fit_effect(ev: Evaluator, effect: Effect, fit_runs: Sequence[int], heldout_runs: Sequence[int], *,
               max_evaluations: int | None = DEFAULT_MAX_EVALUATIONS, base: Mapping | None = None,
               start: Mapping[str, float] | None = None) -> EffectFit:
    """Fit ``effect`` on ``fit_runs`` and judge it on ``heldout_runs`` (module docstring).

    Parameters
    ----------
    ev : Evaluator
        The runs against the model.
    effect : Effect
        The effect (prepared on the fitted runs).
    fit_runs, heldout_runs : sequence of int
        Indices of the fitted and the held-out runs.
    max_evaluations : int, optional
        Model evaluations of the least-squares refinement (default ``4 (n + 1)``).
    base : mapping, optional
        The gaps without the effect (``fit``, ``heldout``, ``balanced``, ``by_sensor``; computed if not given).
    start : mapping, optional
        The one starting point (SI units), instead of the effect's grid.

    Returns
    -------
    EffectFit
        The fit, with ``vetoed`` set by :func:`vetoed`.
    """
    base = base or _base_gaps(ev, fit_runs, heldout_runs)
    evaluations_before = ev.evaluations
    best_values, best_gap = effect.defaults(), math.inf
    unconverged = 0
    if effect.parameters:
        points = [dict(start)] if start is not None else effect.grid(ev.models[fit_runs[0]])
        ev.prefetch_many(effect, points, fit_runs)            # the grid's pass-bys in one batch
        for point in points:
            gaps = _gaps_or_none(ev, effect, point, fit_runs, search=True)
            if gaps is None:          # a point outside the model (its pass-by does not converge): skipped
                unconverged += 1
                continue
            g = scalar_gap(gaps)
            if g < best_gap:
                best_values, best_gap = dict(point), g
        if math.isfinite(best_gap):
            _anchor(ev, effect, best_values, fit_runs)        # the refinement aligns near the best point's
        free = [p for p in effect.parameters if not p.integer] if effect.refine else []
        budget = 4 * (len(free) + 1) if max_evaluations is None else int(max_evaluations)
        if free:
            best_values, best_gap, left_out = _refined(ev, effect, free, best_values, best_gap, fit_runs, budget)
            unconverged += left_out
        if start is None and math.isfinite(best_gap):
            moved_values, moved_gap, left_out = _integer_search(ev, effect, best_values, best_gap, fit_runs)
            unconverged += left_out
            if moved_gap < best_gap:
                best_values, best_gap = moved_values, moved_gap
                _anchor(ev, effect, best_values, fit_runs)
                if free:
                    best_values, best_gap, left_out = _refined(ev, effect, free, best_values, best_gap, fit_runs,
                                                               budget)
                    unconverged += left_out
        if not math.isfinite(best_gap):
            best_values = effect.defaults()
    moved_ms, changed = _anchor(ev, effect, best_values, fit_runs)       # the result's own alignment
    if changed or not math.isfinite(best_gap):
        best_gap = scalar_gap(ev.gaps(effect, best_values, fit_runs))
    held_gaps = None
    try:
        moved_ms.update(_anchor(ev, effect, best_values, heldout_runs)[0])
        held_gaps = _gaps_or_none(ev, effect, best_values, heldout_runs)
    except (SolverError, TaskFailed) as error:
        if not _did_not_converge(error):
            raise
    notes = [f"{unconverged} trial point(s) left out: their pass-by did not converge"] if unconverged else []
    at_end = range_end_note(effect, best_values)
    notes.append(at_end)
    far = {name: ms for name, ms in moved_ms.items() if abs(ms) >= REALIGNED_NOTE_MS}
    if far:
        notes.append("aligned anew with it: " + ", ".join(f"{name} {ms:+.1f} ms" for name, ms in far.items()))
    if held_gaps is None:         # the fitted values lie outside the model for a held-out run: not judged
        held, balanced = math.inf, math.inf
        by_sensor = {k: math.inf for k in base["by_sensor"]}
        notes.append("a held-out run's pass-by did not converge at the fitted values: the effect is not judged")
    else:
        held, balanced, by_sensor = scalar_gap(held_gaps), balanced_gap(held_gaps), sensor_gaps(held_gaps)
    fit = EffectFit(effect=effect.name, stage=effect.stage, parameters=best_values,
                    derived=effect.derived(best_values, ev.models[fit_runs[0]]), gap_before=base["fit"],
                    gap_after=best_gap, heldout_gap_before=base["heldout"], heldout_gap_after=held,
                    evaluations=ev.evaluations - evaluations_before, heldout_balanced_before=base["balanced"],
                    heldout_balanced_after=balanced, heldout_by_sensor_before=dict(base["by_sensor"]),
                    heldout_by_sensor_after=by_sensor, note="; ".join(filter(None, notes)), at_range_end=bool(at_end))
    worse = vetoed(fit)
    if worse:
        veto = f"vetoed: it acts on the source but makes {worse} worse, which matches without it"
        fit = EffectFit(**{**fit.__dict__, "vetoed": True, "note": "; ".join(filter(None, (veto, fit.note)))})
    return fit


def range_end_note(effect: Effect, values: Mapping[str, float]) -> str:
    """The note for fitted parameters at the end of their search range ('' when none is).

    A continuous parameter within :data:`RANGE_END_TOLERANCE` of a bound that limits the search
    (:meth:`~urva_exudyn.diagnosis.model.Parameter.range_end`) says that the best value may lie beyond
    what the effect allows: the effect may stand in for a gap it does not model (measured: in the
    whole-catalogue blind trial's campaigns without an effect, ``soil_layer`` was the best effect twice,
    with a layer of about 6 m at 160 m/s, both at the ends of their ranges, taking up the base model's
    model-form error).  Such a fit does not rival the best effect in the stage rule
    (:func:`stage_ambiguity`); it can still be named itself (a track twice as stiff as identified is
    found at the end of ``track_stiffness``'s range, and the right answer is that effect).

    Parameters
    ----------
    effect : Effect
        The effect.
    values : mapping of str to float
        Its fitted values (SI units).

    Returns
    -------
    str
        ``"at the end of its range: thickness_m = 6 (upper), ...: ..."`` or ''.
    """
    ends = [(p, p.range_end(values[p.name], RANGE_END_TOLERANCE)) for p in effect.parameters if p.name in values]
    ends = [f"{p.name} = {values[p.name]:.4g} ({end} bound)" for p, end in ends if end]
    if not ends:
        return ""
    return ("at the end of its range: " + ", ".join(ends) + "; the best value may lie beyond it, and the effect "
            "may stand in for a gap it does not model (a model-form error of the base model)")


def _anchor(ev: Evaluator, effect: Effect, values: Mapping[str, float], runs: Sequence[int]) -> tuple[dict, bool]:
    """Search each run's alignment over the whole record with ``effect`` at ``values`` and anchor the
    effect's later evaluations there (:meth:`~urva_exudyn.diagnosis.evaluator.Evaluator.set_anchor`).

    Returns
    -------
    (dict, bool)
        Run name -> the anchor's distance from the base model's shift (ms), and whether an anchor moved
        (by half a sample or more: the effect's gaps there are new).
    """
    ev.prefetch(effect, values, runs)
    moved, changed = {}, False
    for i in runs:
        a, _ = ev.aligned(effect, values, i, search=True)
        changed |= abs(float(a.shift_s) - ev.anchor_s(effect, i)) * ev.runs[i].rate_hz >= 0.5
        ev.set_anchor(effect, i, a.shift_s)
        moved[ev.runs[i].name] = 1e3 * (float(a.shift_s) - ev.shift_s[i])
    return moved, changed


def _refined(ev: Evaluator, effect: Effect, free, values: Mapping[str, float], gap: float,
             fit_runs: Sequence[int], budget: int) -> tuple[dict, float, int]:
    """Step 2 of the fit (module docstring): least squares on the continuous parameters ``free`` from
    ``values``, at most ``budget`` model evaluations; the best point evaluated.

    Returns
    -------
    (dict, float, int)
        The best values, their gap on the fitted runs, and how many trial points were left out (their
        pass-by did not converge: the refinement stops there).
    """
    state = {"values": dict(values), "gap": gap, "left": budget, "unconverged": 0}
    fixed = dict(values)

    def values_of(u):
        return {**fixed, **{p.name: p.from_unit(x) for p, x in zip(free, u)}}

    def fun(u):
        if state["left"] <= 0:
            raise _Budget
        state["left"] -= 1
        v = values_of(u)
        gaps = _gaps_or_none(ev, effect, v, fit_runs)
        if gaps is None:      # the refinement left the model: keep the best point so far
            state["unconverged"] += 1
            raise _Budget
        g = scalar_gap(gaps)
        if g < state["gap"]:
            state["values"], state["gap"] = v, g
        return residual_vector(gaps)

    u0 = np.array([min(0.999, max(0.001, p.to_unit(values[p.name]))) for p in free])
    try:
        least_squares(fun, u0, bounds=(0.0, 1.0), diff_step=DIFF_STEP, method="trf", x_scale=1.0,
                      xtol=1e-3, ftol=1e-3, gtol=1e-6,
                      workers=ev.difference_map(effect, values_of, fit_runs, lambda: state["left"]))
    except _Budget:
        pass
    return state["values"], state["gap"], state["unconverged"]


def _integer_search(ev: Evaluator, effect: Effect, values: Mapping[str, float], gap: float,
                    fit_runs: Sequence[int], rounds: int | None = None) -> tuple[dict, float, int]:
    """Step 3 of the fit (module docstring): move to the best neighbour on the integer parameters
    (:meth:`~urva_exudyn.diagnosis.model.Effect.neighbours`) while it lowers the fitted runs' gap by at
    least :data:`INTEGER_MIN_GAIN_DB`, at most ``rounds`` moves (default :data:`INTEGER_ROUNDS`).

    Returns
    -------
    (dict, float, int)
        The values reached, their gap, and how many neighbours were left out (their pass-by did not
        converge).
    """
    values, unconverged, tried = dict(values), 0, set()
    for _ in range(INTEGER_ROUNDS if rounds is None else rounds):
        tried.add(effect.record_key(values))
        moved, best = None, gap
        points = [p for p in effect.neighbours(values) if effect.record_key(p) not in tried]
        ev.prefetch_many(effect, points, fit_runs)
        for point in points:
            key = effect.record_key(point)
            if key in tried:
                continue
            tried.add(key)
            gaps = _gaps_or_none(ev, effect, point, fit_runs, search=True)
            if gaps is None:
                unconverged += 1
                continue
            g = scalar_gap(gaps)
            if g < best:
                moved, best = point, g
        if moved is None or best > gap - INTEGER_MIN_GAIN_DB:
            break
        values, gap = moved, best
    return values, gap, unconverged


def vetoed(fit: EffectFit) -> str:
    """The matching sensors that a source effect makes worse ('' when none, or not a source effect).

    A sensor matches when its held-out gap without the effect is at most :data:`MATCH_DB`; it is made
    worse when its held-out gap grows by more than ``max(VETO_MIN_DB, VETO_RELATIVE x gap)``.

    Parameters
    ----------
    fit : EffectFit
        A fitted effect.

    Returns
    -------
    str
        The sensors with their gaps before -> after (dB), comma-separated; '' when not vetoed.
    """
    if fit.stage != "source":
        return ""
    worse = []
    for sensor, before in fit.heldout_by_sensor_before.items():
        after = fit.heldout_by_sensor_after.get(sensor, before)
        if before <= MATCH_DB and after - before > max(VETO_MIN_DB, VETO_RELATIVE * before):
            worse.append(f"{sensor} ({before:.2f} -> {after:.2f} dB)")
    return ", ".join(worse)


def independent_covariance(jacobian: np.ndarray, residual: np.ndarray, effective_cells: float) -> np.ndarray:
    """Covariance of least-squares parameters with the cells taken as independent: ``s^2 (J^T J)^-1``.

    ``s^2 = |r|^2 / max(m_eff - n, 1)`` (module docstring).

    Parameters
    ----------
    jacobian : numpy.ndarray
        ``J``, shape (m, n): d residual / d parameter at the result.
    residual : numpy.ndarray
        ``r``, shape (m,), at the result.
    effective_cells : float
        ``m_eff``, the effective number of independent cells.

    Returns
    -------
    numpy.ndarray
        The covariance, shape (n, n).

    Raises
    ------
    numpy.linalg.LinAlgError
        ``J^T J`` is singular.
    """
    jac, r = np.asarray(jacobian, dtype=float), np.asarray(residual, dtype=float)
    s2 = float(r @ r) / max(float(effective_cells) - jac.shape[1], 1.0)
    return s2 * np.linalg.inv(jac.T @ jac)


def cluster_covariance(jacobian: np.ndarray, residual: np.ndarray, clusters: np.ndarray) -> tuple[np.ndarray, int]:
    """Cluster-robust (sandwich) covariance of least-squares parameters, bias-reduced (CR2).

    ``(J^T J)^-1 (sum_g J_g^T u_g u_g^T J_g) (J^T J)^-1`` over the clusters g (the rows with one label), with
    ``u_g = (I - H_gg)^(-1/2) r_g`` and ``H_gg = J_g (J^T J)^-1 J_g^T`` the cluster's leverage: the fitted
    residual of a cluster is smaller than its error, by as much as the cluster pulls the fit towards
    itself, and this undoes it (exactly for independent, equal-variance errors; the plain
    ``G / (G - 1)`` factor does it only on average, and too little where a few clusters carry the fit).
    Rows whose residual and Jacobian are zero (cells of no weight) count in no cluster.

    Parameters
    ----------
    jacobian : numpy.ndarray
        ``J``, shape (m, n).
    residual : numpy.ndarray
        ``r``, shape (m,).
    clusters : numpy.ndarray
        Integer cluster label of each row, shape (m,).

    Returns
    -------
    (numpy.ndarray, int)
        The covariance, shape (n, n), and the number G of clusters (the covariance is NaN when G < 2).

    Raises
    ------
    numpy.linalg.LinAlgError
        ``J^T J`` is singular.
    """
    jac, r = np.asarray(jacobian, dtype=float), np.asarray(residual, dtype=float)
    labels = np.asarray(clusters)
    bread = np.linalg.inv(jac.T @ jac)
    live = (r != 0.0) | np.any(jac != 0.0, axis=1)
    names = np.unique(labels[live])
    if names.size < 2:
        return np.full_like(bread, np.nan), int(names.size)
    root = np.linalg.cholesky(bread)              # H_gg = (J_g L)(J_g L)^T with bread = L L^T
    scores = np.zeros((names.size, jac.shape[1]))
    for k, name in enumerate(names):
        rows = live & (labels == name)
        jg, rg = jac[rows], r[rows]
        u, sv, _ = np.linalg.svd(jg @ root, full_matrices=False)
        scale = 1.0 / np.sqrt(np.clip(1.0 - sv * sv, 1e-6, None)) - 1.0
        scores[k] = jg.T @ (rg + u @ (scale * (u.T @ rg)))
    return bread @ (scores.T @ scores) @ bread, int(names.size)


def band_effective_cells(residual: np.ndarray, bands: int, effective_cells: float) -> float:
    """The effective number of independent cells once the residual's correlation along the bands is counted.

    ``m_eff (1 - rho) / (1 + rho)``, the effective sample size of a first-order autoregressive series, with
    ``rho`` (clipped to [0, 1]) the lag-one correlation of the residual between neighbouring bands of one
    sensor, window and run, pooled over all of them.

    Parameters
    ----------
    residual : numpy.ndarray
        ``r``, shape (m,), laid out as :func:`~urva_exudyn.diagnosis.gap.residual_vector` (the bands the
        fastest index).
    bands : int
        Number of bands per sensor and window.
    effective_cells : float
        ``m_eff`` of the cells taken as independent.

    Returns
    -------
    float
        The effective number of cells, at most ``effective_cells``.
    """
    rows = np.asarray(residual, dtype=float).reshape(-1, int(bands))
    a, b = rows[:, :-1].ravel(), rows[:, 1:].ravel()
    norm = math.sqrt(float(a @ a) * float(b @ b))
    rho = min(max(float(a @ b) / norm, 0.0), 1.0) if norm > 0 else 0.0
    return float(effective_cells) * (1.0 - rho) / (1.0 + rho)


def calibrated_std(jacobian: np.ndarray, residual: np.ndarray, clusters: np.ndarray,
                   effective_cells: float, bands: int | None = None) -> np.ndarray:
    """Standard deviations of least-squares parameters for residuals correlated across cells (module docstring).

    Per parameter the largest of: the independent-cells one (:func:`independent_covariance`) with
    ``m_eff`` replaced by :func:`band_effective_cells` (when ``bands`` is given), and
    ``t_{G-1}(0.977) / 2`` times the cluster-robust one (:func:`cluster_covariance`; left out with fewer
    than two clusters).  Never below the independent-cells one with ``m_eff``.

    Parameters
    ----------
    jacobian : numpy.ndarray
        ``J``, shape (m, n).
    residual : numpy.ndarray
        ``r``, shape (m,).
    clusters : numpy.ndarray
        Integer cluster label of each row, shape (m,).
    effective_cells : float
        ``m_eff``, the effective number of cells taken as independent.
    bands : int, optional
        Number of bands per sensor and window (the residual's fastest index); None: the correlation along
        the bands is not estimated.

    Returns
    -------
    numpy.ndarray
        The standard deviations, shape (n,), in the Jacobian's parameter coordinates (inf where ``J^T J``
        is singular).
    """
    jac = np.asarray(jacobian, dtype=float)
    cells = effective_cells if bands is None else band_effective_cells(residual, bands, effective_cells)
    try:
        smooth = np.sqrt(np.clip(np.diag(independent_covariance(jac, residual, cells)), 0.0, None))
        robust, g = cluster_covariance(jac, residual, clusters)
    except np.linalg.LinAlgError:
        return np.full(jac.shape[1], math.inf)
    if g < 2:
        return smooth
    factor = float(student_t.ppf(normal.cdf(2.0), g - 1)) / 2.0
    return np.maximum(smooth, factor * np.sqrt(np.clip(np.diag(robust), 0.0, None)))


def residual_clusters(gaps: Sequence) -> np.ndarray:
    """Cluster label of each entry of :func:`~urva_exudyn.diagnosis.gap.residual_vector`: one per channel per run.

    Parameters
    ----------
    gaps : sequence of RunGap
        The runs' cells, in the order of the residual vector.

    Returns
    -------
    numpy.ndarray
        Integer labels, 0 for the first run's first channel, counting on over channels and runs.
    """
    labels, offset = [], 0
    for g in gaps:
        channel = np.arange(g.weight.shape[0])[:, None, None] + offset
        labels.append(np.broadcast_to(channel, g.weight.shape).ravel())
        offset += g.weight.shape[0]
    return np.concatenate(labels) if labels else np.zeros(0, dtype=int)


def _jacobian(ev: Evaluator, effect: Effect, values: Mapping[str, float], fit_runs: Sequence[int], free):
    """(J in unit coordinates, r, cluster labels, m_eff, bands per row) at ``values`` on the fitted runs."""
    steps, shifted = [], []
    for p in free:
        u = p.to_unit(values[p.name])
        steps.append(DIFF_STEP if u + DIFF_STEP <= 1.0 else -DIFF_STEP)
        shifted.append({**values, p.name: p.from_unit(u + steps[-1])})
    ev.prefetch_many(effect, [values, *shifted], fit_runs)        # the points in parallel
    gaps = ev.gaps(effect, values, fit_runs)
    r0 = residual_vector(gaps)
    jac = np.empty((r0.size, len(free)))
    for k, (h, v) in enumerate(zip(steps, shifted)):
        jac[:, k] = (residual_vector(ev.gaps(effect, v, fit_runs)) - r0) / h
    w = np.concatenate([g.weight.ravel() for g in gaps])
    m_eff = float(w.sum() ** 2 / max(np.sum(w * w), 1e-300))
    return jac, r0, residual_clusters(gaps), m_eff, int(gaps[0].weight.shape[-1])


def parameter_uncertainty(ev: Evaluator, effect: Effect, values: Mapping[str, float],
                          fit_runs: Sequence[int]) -> dict[str, float]:
    """Standard deviations of the continuous parameters, calibrated for residuals correlated across cells
    (:func:`calibrated_std`, module docstring), or the effect's own
    (:meth:`~urva_exudyn.diagnosis.model.Effect.own_uncertainty`) where it estimates them.

    The Jacobian takes one model evaluation per continuous parameter (forward differences of step
    ``DIFF_STEP`` in unit coordinates) besides the one at the result.  The estimate is the largest of the
    independent-cells one with the effective number of cells reduced by the residual's correlation along
    the bands (:func:`band_effective_cells`) and the cluster-robust one over the (run, sensor) blocks
    (:func:`residual_clusters`, :func:`cluster_covariance`) times ``t_{G-1} / 2``.  Limits (module
    docstring): an error that moves every sensor's optimum alike is not counted, and with few clusters
    the cluster term rests on few scores; 10 of 12 true values lay within +-2 on six blind-trial campaigns
    with model-form error.

    Parameters
    ----------
    ev : Evaluator
        The runs against the model.
    effect : Effect
        The fitted effect.
    values : mapping of str to float
        Its fitted parameters (SI units).
    fit_runs : sequence of int
        Indices of the fitted runs.

    Returns
    -------
    dict of str to float
        Parameter name -> standard deviation, in the parameter's unit (inf where the Jacobian is singular).
    """
    own = effect.own_uncertainty(values)
    if own is not None:
        return own
    free = [p for p in effect.parameters if not p.integer]
    if not free:
        return {}
    jac, r0, clusters, m_eff, bands = _jacobian(ev, effect, values, fit_runs, free)
    std = calibrated_std(jac, r0, clusters, m_eff, bands)
    return {p.name: float(std[k] * p.dvalue_du(values[p.name])) if math.isfinite(std[k]) else math.inf
            for k, p in enumerate(free)}


@dataclass(frozen=True)
class Combination:
    """The effects accepted together by forward selection, with the held-out gap after each step.

    Attributes
    ----------
    effects : tuple of EffectFit
        The accepted effects in the order accepted (empty for ``none``); the second one's fit is that on
        top of the first.
    steps : tuple of dict
        ``{"effects": [...], "heldout_gap": dB, "heldout_balanced_gap": dB}`` for the base model and after
        each accepted effect.
    tried : tuple of EffectFit
        The second effects fitted on top of the first, best first.
    threshold_db : float
        The reduction the second step had to reach, dB (NaN when none was tried).
    tie_break : dict or None
        When two stages tied and no pair passed, but the best effect on top of its rival still shrank
        the gap by the threshold (:func:`nested_tie_break`): ``{"rival", "rival_balanced_gap",
        "on_top_balanced_gap", "threshold_db"}`` (dB).  None otherwise.
    """

    effects: tuple = ()
    steps: tuple = ()
    tried: tuple = ()
    threshold_db: float = math.nan
    tie_break: Mapping | None = None

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the accepted effects."""
        return tuple(f.effect for f in self.effects)

    def to_json(self) -> dict:
        """``combination`` of ``diagnosis.json``."""
        return {"effects": [{"effect": f.effect, "parameters": dict(f.parameters),
                             **({"parameters_std": dict(f.uncertainty)} if f.uncertainty is not None else {}),
                             **({"note": f.note} if f.note else {})}
                            for f in self.effects],
                "steps": [dict(s) for s in self.steps],
                "second_threshold_db": None if math.isnan(self.threshold_db) else self.threshold_db,
                "tried": [{"effect": f.effect, "parameters": dict(f.parameters),
                           "heldout_balanced_gap_after": f.decision_after, "vetoed": f.vetoed} for f in self.tried],
                "tie_break": None if self.tie_break is None else dict(self.tie_break)}


@dataclass(frozen=True)
class Ranking:
    """Fitted effects best first (``none`` among them), the decision and its threshold.

    Attributes
    ----------
    fits : tuple of EffectFit
        Best first: the winner (or ``none``), then the others by held-out gap.
    winner : str
        The accepted effect, or ``none``.
    threshold_db : float
        The reduction of the held-out gap an effect must reach, dB.
    noise_gap_db : float
        The noise gap (:func:`~urva_exudyn.diagnosis.gap.noise_gap_db`), dB.
    fit_runs, heldout_runs : tuple of str
        Names of the fitted and held-out runs.
    heldout_is_fit : bool
        True when nothing could be held out (one run).
    effects : mapping of str to Effect
        The effects as fitted (:meth:`Effect.prepared` on the fitted runs), by name.
    combination : Combination
        The forward selection's result.
    """

    fits: tuple[EffectFit, ...]
    winner: str
    threshold_db: float
    noise_gap_db: float
    fit_runs: tuple[str, ...]
    heldout_runs: tuple[str, ...]
    heldout_is_fit: bool
    effects: Mapping[str, Effect] = field(default_factory=dict)
    combination: Combination = field(default_factory=Combination)


def threshold_db(base_heldout: float, noise_db: float) -> float:
    """The reduction an effect must reach: ``max(MIN_REDUCTION_DB, MIN_RELATIVE_REDUCTION G, NOISE_FACTOR G_noise)``.

    Parameters
    ----------
    base_heldout : float
        The decision's held-out gap of the base model, dB.
    noise_db : float
        The noise gap, dB.

    Returns
    -------
    float
        The threshold, dB.
    """
    return max(MIN_REDUCTION_DB, MIN_RELATIVE_REDUCTION * base_heldout, NOISE_FACTOR * noise_db)


def decide(fits: Sequence[EffectFit], base_heldout: float, noise_db: float) -> tuple[list[EffectFit], str, float]:
    """Rank by the decision's held-out gap (``none`` included at the base gap); the winner, or ``none``.

    The winner is the best effect that is not vetoed (:func:`vetoed`), ends inside its range where another
    does within the threshold (:func:`leading_fit`), and shrinks the held-out gap by at least
    :func:`threshold_db`.

    Parameters
    ----------
    fits : sequence of EffectFit
        The fits, ``none`` among them.
    base_heldout : float
        The decision's held-out gap of the base model, dB.
    noise_db : float
        The noise gap, dB.

    Returns
    -------
    (list of EffectFit, str, float)
        The fits best first (the winner, or ``none``, first), the winner's name and the threshold (dB).
    """
    threshold = threshold_db(base_heldout, noise_db)
    ranked = sorted(fits, key=lambda f: f.decision_after)
    best = leading_fit(fits, threshold)
    if (best is None or best.decision_before - best.decision_after < threshold
            or stage_ambiguity(fits, threshold) is not None):
        best = next(f for f in fits if f.effect == "none")
    return [best] + [f for f in ranked if f is not best], best.effect, threshold


def leading_fit(fits: Sequence[EffectFit], threshold: float) -> EffectFit | None:
    """The candidate for the winner: the effect (not ``none``, not vetoed) with the least sensor-balanced
    held-out gap, unless its fit ends at a limit of its search range (``at_range_end``) and another fit
    at the same stage of the path that ends inside its range leaves a gap within ``threshold`` of it:
    then the best such fit.

    A fit at the end of its range stands in for something its parametrisation cannot be (the report says
    so), the same reason it is no rival in :func:`stage_ambiguity`; an effect at the same stage that
    explains the gap as well from inside its range is the better answer.  Across stages nothing is
    swapped: the fit at its range end still points at its stage, and a rival at another stage within
    the threshold still leaves the answer at ``none`` (:func:`stage_ambiguity`).  Added after a
    whole-catalogue blind-trial campaign (a constant-Q soil damping, Q 6.13, seed 58) was named
    ``soil_layer`` at the ends of its range (5.99 m, 160 m/s: no layer, the base soil with the layer's
    Q, 6.13) by 0.03 dB over ``soil_damping`` (1.35 against 1.38 dB, threshold 1.16); it also turns the
    trial's other ``soil_damping`` campaign (seed 158, first seen after the rule was written: a layer at
    160 m/s, 0.85 against 1.02 dB, threshold 0.79), and no other of the 28 kept campaigns re-decided.

    Parameters
    ----------
    fits : sequence of EffectFit
        The fits, ``none`` among them.
    threshold : float
        The decision's threshold, dB.

    Returns
    -------
    EffectFit or None
        The candidate, None when no effect is left.
    """
    ranked = sorted((f for f in fits if f.effect != "none" and not f.vetoed), key=lambda f: f.decision_after)
    if not ranked:
        return None
    best = ranked[0]
    if best.at_range_end:
        inside = next((f for f in ranked[1:] if f.stage == best.stage and not f.at_range_end
                       and f.decision_after - best.decision_after < threshold), None)
        return inside or best
    return best


def stage_ambiguity(fits: Sequence[EffectFit], threshold: float) -> tuple[EffectFit, EffectFit] | None:
    """The best effect and its rival at another stage of the path, when the best passes the threshold
    against ``none`` but not against that rival; else None.

    "Which" must name a stage of the path (source, track, soil): when the best effect acting at
    another stage leaves a sensor-balanced held-out gap within ``threshold`` of the best's, the data
    do not tell the stages apart, and the gap is not pinned on one of them (:func:`rank_effects`
    then accepts the two only together, as a pair that passes the forward selection's rule).  A
    model-form error of the base model (stiffnesses a few per cent off, another soil law) is shrunk
    partly by effects at every stage alike; a real effect is explained far better at its own stage.
    A rival whose fit lies at the end of its search range (``at_range_end``, :func:`range_end_note`)
    is no rival: its best value lies beyond what it can be, so it stands in for something else.  Added
    after a whole-catalogue blind-trial campaign (a one-sleeper void, seed 53) whose void was found
    exactly (offset +1, one sleeper, stiffness ratio 0.10 against 0.117; sensor-balanced held-out gap
    3.90 -> 1.85 dB) but tied with a ``soil_layer`` at 160 m/s, the end of its range (2.56 dB, within
    the threshold of 0.78), and was named ``none``; re-decided on the kept fits of 23 campaigns, the
    rule changed that campaign alone (the next rival, ``soil_damping``, is 0.84 dB behind).

    Parameters
    ----------
    fits : sequence of EffectFit
        The fits, ``none`` among them.
    threshold : float
        The decision's threshold, dB.

    Returns
    -------
    (EffectFit, EffectFit) or None
        (best, rival) when ambiguous.
    """
    best = leading_fit(fits, threshold)
    if best is None or best.decision_before - best.decision_after < threshold:
        return None
    ranked = sorted((f for f in fits if f.effect != "none" and not f.vetoed), key=lambda f: f.decision_after)
    rival = next((f for f in ranked if f is not best and f.stage != best.stage and not f.at_range_end), None)
    if rival is None or rival.decision_after - best.decision_after >= threshold:
        return None
    return best, rival


def forward_selection(ev: Evaluator, ranking_fits: Sequence[EffectFit], effects: Mapping[str, Effect],
                      fit_runs: Sequence[int], held_runs: Sequence[int], threshold: float, noise_db: float = 0.0, *,
                      max_evaluations: int | None = DEFAULT_MAX_EVALUATIONS,
                      candidates: int | None = COMBINE_CANDIDATES) -> Combination:
    """After the best single effect, fit the next ones on top of it; accept the best pair only if it
    shrinks the held-out gap again by the threshold, the same rule (:func:`threshold_db`) applied to the gap
    left after the first effect, and at least ``threshold``'s noise part (and is not vetoed).

    Parameters
    ----------
    ev : Evaluator
        The runs against the model.
    ranking_fits : sequence of EffectFit
        The single-effect fits, the winner first.
    effects : mapping of str to Effect
        The prepared effects by name.
    fit_runs, held_runs : sequence of int
        Indices of the fitted and held-out runs.
    threshold : float
        The first step's threshold, dB (kept in the result; the second step's is
        ``threshold_db(gap after the first, noise_db)``).
    noise_db : float
        The noise gap, dB.
    max_evaluations : int, optional
        Model evaluations of each refinement.
    candidates : int, optional
        Fit only this many runners-up (by their single held-out gap) on top; None: all.

    Returns
    -------
    Combination
        The accepted effects and the gap after each step.
    """
    first = ranking_fits[0]
    base = {"effects": [], "heldout_gap": first.heldout_gap_before, "heldout_balanced_gap": first.decision_before}
    if first.effect == "none":
        return Combination((), (base,), ())
    steps = [base, {"effects": [first.effect], "heldout_gap": first.heldout_gap_after,
                    "heldout_balanced_gap": first.decision_after}]
    under = (effects[first.effect], dict(first.parameters))
    others = [f for f in ranking_fits[1:] if f.effect not in ("none", first.effect) and f.effect in effects]
    if candidates is not None:
        others = others[:candidates]
    start = ev.journaled(f"gaps of {first.effect}", lambda: _base_gaps(ev, fit_runs, held_runs, under))
    tried = []
    for f in others:
        top = OnTop.of(under[0], under[1], effects[f.effect])
        tried.append(ev.journaled(f"{f.effect} on top of {first.effect}",
                                  lambda top=top: fit_effect(ev, top, fit_runs, held_runs,
                                                             max_evaluations=max_evaluations, base=start)))
    tried.sort(key=lambda f: f.decision_after)
    accepted = [first]
    best = next((f for f in tried if not f.vetoed), None)
    second_threshold = threshold_db(first.decision_after, noise_db)
    if best is not None:
        refit = None
        if BACKFIT_SHARE * second_threshold <= first.decision_after - best.decision_after < second_threshold:
            refit = ev.journaled(f"{first.effect} refitted on top of {best.effect}",
                                 lambda: backfit(ev, effects, first, best, fit_runs, held_runs,
                                                 max_evaluations=max_evaluations))
        use_refit = refit is not None and refit.decision_after < best.decision_after
        pair = refit if use_refit else best                       # the fit whose gaps are the pair's
        if first.decision_after - pair.decision_after >= second_threshold:
            if use_refit:
                std = ev.journaled(f"uncertainty {first.effect} on top of {best.effect}",
                                   lambda: parameter_uncertainty(ev, OnTop.of(effects[best.effect], best.parameters,
                                                                              effects[first.effect]),
                                                                 refit.parameters, fit_runs))
                refitted = f"refitted on top of {best.effect} (one backfitting step)"
                accepted = [EffectFit(**{**refit.__dict__, "uncertainty": std,
                                         "note": "; ".join(filter(None, (refitted, refit.note)))})]
                under = (effects[first.effect], dict(refit.parameters))
            std = ev.journaled(f"uncertainty {best.effect} on top of {first.effect}",
                               lambda: parameter_uncertainty(ev, OnTop.of(under[0], under[1], effects[best.effect]),
                                                             best.parameters, fit_runs))
            accepted.append(EffectFit(**{**best.__dict__, "uncertainty": std}))
            steps.append({"effects": [first.effect, best.effect], "heldout_gap": pair.heldout_gap_after,
                          "heldout_balanced_gap": pair.decision_after})
    return Combination(tuple(accepted), tuple(steps), tuple(tried), second_threshold)


def backfit(ev: Evaluator, effects: Mapping[str, Effect], first: EffectFit, second: EffectFit,
            fit_runs: Sequence[int], held_runs: Sequence[int], *,
            max_evaluations: int | None = DEFAULT_MAX_EVALUATIONS) -> EffectFit | None:
    """One backfitting step of a pair: refit the first effect on top of the second at its fitted values.

    Forward selection fits the first effect alone, so it takes up part of the second's gap too (a soil
    damping fitted alone to data that also hold a wheel flat's impacts comes out too strong), and the
    second, fitted on top of it with the first held fixed, cannot give that part back.  Refitting the
    first on top of the second, from its own values, is one step of coordinate descent towards the
    pair's joint fit.

    Parameters
    ----------
    ev : Evaluator
        The runs against the model.
    effects : mapping of str to Effect
        The prepared effects by name.
    first : EffectFit
        The first effect's fit (alone).
    second : EffectFit
        The second effect's fit on top of the first.
    fit_runs, held_runs : sequence of int
        Indices of the fitted and held-out runs.
    max_evaluations : int, optional
        Model evaluations of the refinement.

    Returns
    -------
    EffectFit or None
        The first effect refitted on top of the second (its gaps are the pair's), or None when it has no
        continuous parameter or the refit is vetoed.
    """
    one, two = effects[first.effect], effects[second.effect]
    if not one.parameters or all(p.integer for p in one.parameters):
        return None
    refit = _fit_on_top(ev, two, second.parameters, one, fit_runs, held_runs, max_evaluations,
                        start=first.parameters)
    return None if refit.vetoed else refit


def _fit_on_top(ev: Evaluator, under: Effect, under_values: Mapping[str, float], top: Effect,
                fit_runs: Sequence[int], held_runs: Sequence[int], max_evaluations: int | None,
                start: Mapping[str, float] | None = None) -> EffectFit:
    """``top`` fitted on top of ``under`` at ``under_values``, its gaps before being ``under``'s."""
    return fit_effect(ev, OnTop.of(under, under_values, top), fit_runs, held_runs, max_evaluations=max_evaluations,
                      base=_base_gaps(ev, fit_runs, held_runs, (under, dict(under_values))), start=start)


def nested_tie_break(ev: Evaluator, effects: Mapping[str, Effect], best: EffectFit, rival: EffectFit,
                     fit_runs: Sequence[int], held_runs: Sequence[int], noise_db: float, *,
                     max_evaluations: int | None = DEFAULT_MAX_EVALUATIONS) -> dict | None:
    """Break a tie of two stages that no pair resolved: fit the best effect on top of its rival.

    The forward selection has fitted the rival on top of the best, and it did not shrink the gap by the
    second threshold: given the best, the rival adds nothing.  If the best, on top of the rival, still
    shrinks the rival's gap by the threshold (:func:`threshold_db` of the rival's gap), it explains what
    the rival does and more, and is named alone; else the tie stands (``none``).  A nested comparison of
    the two one-effect models, each against the pair.  Added after a whole-catalogue blind-trial
    campaign (a sleeper coupling, seed 156) tied with a 0.13 mm wheel flat that took up model-form error
    at the axle box: the flat on top of the coupling 2.05 -> 1.72 dB (threshold 0.5), the coupling on
    top of the flat 2.61 -> 1.69 dB (threshold 0.52); in three ``none`` campaigns tied between
    ``soil_damping`` and ``track_stiffness`` (seeds 50, 70, 170), the damping on top of the stiffness
    shrank the gap by 0.07-0.12 dB only, so they stay ``none``.  Costs one more fit, on a tie only.

    Parameters
    ----------
    ev : Evaluator
        The runs against the model.
    effects : mapping of str to Effect
        The prepared effects by name.
    best, rival : EffectFit
        The tied pair (:func:`stage_ambiguity`), each fitted alone.
    fit_runs, held_runs : sequence of int
        Indices of the fitted and held-out runs.
    noise_db : float
        The noise gap, dB.
    max_evaluations : int, optional
        Model evaluations of the refinement.

    Returns
    -------
    dict or None
        :attr:`Combination.tie_break` when the best passes on top of the rival, else None.
    """
    fit = _fit_on_top(ev, effects[rival.effect], rival.parameters, effects[best.effect], fit_runs, held_runs,
                      max_evaluations)
    threshold = threshold_db(rival.decision_after, noise_db)
    if fit.vetoed or rival.decision_after - fit.decision_after < threshold:
        return None
    return {"rival": rival.effect, "rival_balanced_gap": rival.decision_after,
            "on_top_balanced_gap": fit.decision_after, "threshold_db": threshold}


def _fit_alone(ev: Evaluator, effect: Effect, fit_runs, held_runs, max_evaluations, base) -> tuple[Effect, EffectFit]:
    """``effect`` prepared on the fitted runs and fitted alone, its wall time in the fit."""
    started = time.perf_counter()
    effect = effect.prepared(ev, fit_runs)
    fit = fit_effect(ev, effect, fit_runs, held_runs, max_evaluations=max_evaluations, base=base)
    if effect.name == "rail_roughness" and not ev.has_vehicle_sensor:
        fit = replace(fit, note="; ".join(n for n in (fit.note, ROUGHNESS_WITHOUT_VEHICLE_SENSOR) if n))
    return effect, replace(fit, wall_s=time.perf_counter() - started)


def _none_first(fits: Sequence[EffectFit]) -> list[EffectFit]:
    """The fits with ``none`` first, the others by their decision's held-out gap."""
    none = next(f for f in fits if f.effect == "none")
    return [none] + sorted((f for f in fits if f is not none), key=lambda f: f.decision_after)


def rank_effects(ev: Evaluator, effects: Sequence[Effect] = CATALOGUE, *,
                 max_evaluations: int | None = DEFAULT_MAX_EVALUATIONS, progress=None,
                 combine: bool = True, candidates: int | None = COMBINE_CANDIDATES) -> Ranking:
    """Fit every effect, rank by held-out gap, decide, then try a second effect on top (module docstring).

    Parameters
    ----------
    ev : Evaluator
        The runs against the model.
    effects : sequence of Effect
        The candidates.
    max_evaluations : int, optional
        Model evaluations of each refinement.
    progress : tqdm, optional
        Updated once per effect fitted.
    combine : bool
        Run the forward selection (:func:`forward_selection`).
    candidates : int, optional
        Runners-up fitted on top of the winner (None: all).

    Returns
    -------
    Ranking
        The fits best first, the decision, the combination.
    """
    fit_runs, held_runs = split_runs(ev.runs)
    base = _base_gaps(ev, fit_runs, held_runs)
    base_gaps = ev.gaps(NONE, {}, fit_runs) + ev.gaps(NONE, {}, held_runs)
    noise = noise_gap_db(base_gaps)
    fits = [EffectFit("none", "none", {}, {}, base["fit"], base["fit"], base["heldout"], base["heldout"], 0,
                      heldout_balanced_before=base["balanced"], heldout_balanced_after=base["balanced"],
                      heldout_by_sensor_before=dict(base["by_sensor"]),
                      heldout_by_sensor_after=dict(base["by_sensor"]))]
    prepared = {NONE.name: NONE}
    for e in effects:
        e, fit = ev.journaled(f"effect {e.name}",
                              lambda e=e: _fit_alone(ev, e, fit_runs, held_runs, max_evaluations, base))
        prepared[e.name] = e
        fits.append(fit)
        if progress is not None:
            progress.update(1)
    ranked, winner, threshold = decide(fits, base["balanced"], noise)
    ambiguous = stage_ambiguity(fits, threshold)
    if ambiguous is not None and combine:
        # the two stages together: the best, then its rival tried first on top of it
        best, rival = ambiguous
        ranked = [best, rival] + [f for f in ranked if f is not best and f is not rival]
    if winner != "none" or (ambiguous is not None and combine):
        top = ranked[0]
        std = ev.journaled(f"uncertainty {top.effect}",
                           lambda: parameter_uncertainty(ev, prepared[top.effect], top.parameters, fit_runs))
        ranked[0] = EffectFit(**{**top.__dict__, "uncertainty": std})
    combination = (forward_selection(ev, ranked, prepared, fit_runs, held_runs, threshold, noise,
                                     max_evaluations=max_evaluations, candidates=candidates)
                   if combine else Combination((ranked[0],) if winner != "none" else (), (), ()))
    if ambiguous is not None and combine:
        tie_break = None
        if len(combination.effects) < 2:
            tie_break = ev.journaled(f"tie break {ranked[0].effect} on top of {ranked[1].effect}",
                                     lambda: nested_tie_break(ev, prepared, ranked[0], ranked[1], fit_runs,
                                                              held_runs, noise, max_evaluations=max_evaluations))
        if len(combination.effects) == 2:
            winner = ranked[0].effect                  # accepted as a pair across the two stages
        elif tie_break is not None:
            winner = ranked[0].effect                  # alone: on top of its rival it still passes, not so the rival
            combination = Combination((ranked[0],), combination.steps[:2], combination.tried,
                                      combination.threshold_db, tie_break)
        else:
            ranked, winner = _none_first(ranked), "none"
            combination = Combination((), combination.steps[:1], combination.tried, combination.threshold_db)
    names = tuple(ev.runs[i].name for i in fit_runs), tuple(ev.runs[i].name for i in held_runs)
    return Ranking(tuple(ranked), winner, threshold, noise, names[0], names[1], set(fit_runs) == set(held_runs),
                   prepared, combination)
