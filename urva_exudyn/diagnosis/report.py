"""The diagnosis of a measurement: where the gap lies, which effect explains it, how much it shrinks.

:func:`diagnose` reads nothing but the measurement and the base scenario; it
simulates the whole span of every run and aligns it (:mod:`.evaluator`), maps
the gap (:mod:`.gap`), fits every effect of the catalogue on some runs and
judges it on the others, then tries a second effect on top of the first
(:mod:`.fit`), and returns a :class:`Diagnosis`.  With ``out`` it writes
(atomically) ``diagnosis.json`` (``where``, ``ranking`` best
first of ``{effect, parameters, gap_before, gap_after, heldout_gap_after, wall_s}``,
``combination`` (the effects accepted together, their parameters and the
gap after each step), plus ``verdict``, ``after`` (the map with the accepted
effects), ``runs`` (with each run's simulated span) and ``timing``),
``report.md`` and the figures ``gap_map_before.png``, ``gap_map_after.png``
and ``overlay_<run>.png`` (measurement, base model and improved model for
every channel).

With ground sensors only (no vehicle sensor), the diagnosis still runs; the
report says which effects it cannot tell apart without a vehicle sensor
(:data:`NO_VEHICLE_SENSOR`), and ``rail_roughness`` falls back to band levels.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .align import DEFAULT_BAND_HZ
from .effects import CATALOGUE, EFFECTS
from .model import NONE, OnTop
from .fit import ROUGHNESS_WITHOUT_VEHICLE_SENSOR, COMBINE_CANDIDATES, DEFAULT_MAX_EVALUATIONS, Evaluator, Ranking, range_end_note, rank_effects, stage_ambiguity
from .gap import DEFAULT_BANDS_HZ, GapMap, gap_map, plot_gap_map
from .journal import Journal, code_version, fingerprint, journal_folder

__all__ = ["Diagnosis", "diagnose", "verdict_text", "write_diagnosis", "plot_overlay", "markdown_report",
           "NO_VEHICLE_SENSOR", "ROUGHNESS_WITHOUT_VEHICLE_SENSOR", "confused_with", "undetermined"]

#: what ground sensors alone cannot tell apart (said in the report when no run has a vehicle sensor)
NO_VEHICLE_SENSOR = (
    "No run has a vehicle sensor, so the gap's place on the path cannot be told from the source side: "
    "the source effects (wheel_flat, rail_roughness) and the track effects (voided_sleeper, track_stiffness) "
    "all change the force the sleepers put into the ground and may be told apart only by their time "
    "signature (a flat repeats every wheel revolution, a void acts where the wheels pass it, a stiffness "
    "change everywhere); the ground sensors do tell the soil effects (soil_damping, soil_layer) apart from "
    "them by the change from the nearest to the farthest sensor. An axle-box accelerometer on the motor wheel "
    "would separate source from track.")


def confused_with(name: str) -> str:
    """What an effect cannot be told apart from, and what would separate them (the effect's
    ``confused_with`` text; '' when it has none).

    Parameters
    ----------
    name : str
        The effect's name.

    Returns
    -------
    str
        The text.
    """
    return str(getattr(EFFECTS.get(name), "confused_with", "") or "")


@dataclass(frozen=True)
class Diagnosis:
    """Result of :func:`diagnose`.

    Attributes
    ----------
    where : GapMap
        The gap of the base model.
    ranking : Ranking
        The fitted effects, the decision and the combination.
    after : GapMap or None
        The gap with the accepted effects (None for ``none``).
    runs : tuple of str
        The runs' names.
    timing : dict
        ``wall_s``, ``base_and_alignment_s`` (s), ``passbys``, ``evaluations``.
    evaluator : Evaluator
        The runs against the model (alignment, spans, caches).
    """

    where: GapMap
    ranking: Ranking
    after: GapMap | None
    runs: tuple[str, ...]
    timing: dict = field(default_factory=dict)
    evaluator: object = field(default=None, repr=False, compare=False)

    @property
    def winner(self) -> str:
        """The accepted effect, or ``none``."""
        return self.ranking.winner

    def to_json(self) -> dict:
        """``diagnosis.json``: where, ranking, combination, verdict, after, runs, timing."""
        r = self.ranking
        best = r.fits[0]
        return {
            "where": self.where.to_json(),
            "ranking": [f.to_json() for f in r.fits],
            "combination": r.combination.to_json(),
            "verdict": {"effect": r.winner, "threshold_db": r.threshold_db, "noise_gap_db": r.noise_gap_db,
                        "heldout_gap_before": best.heldout_gap_before, "heldout_gap_after": best.heldout_gap_after,
                        "text": verdict_text(self)},
            "after": None if self.after is None else self.after.to_json(),
            "runs": {"all": list(self.runs), "fit": list(r.fit_runs), "heldout": list(r.heldout_runs),
                     "heldout_is_fit": r.heldout_is_fit,
                     "shift_s": None if self.evaluator is None else
                     {n: float(s) for n, s in zip(self.runs, self.evaluator.shift_s)},
                     "simulated_span": None if self.evaluator is None else
                     {n: (s.to_json() if s is not None else None) for n, s in zip(self.runs, self.evaluator.spans)},
                     "vehicle_sensor": None if self.evaluator is None else self.evaluator.has_vehicle_sensor},
            "timing": dict(self.timing),
        }


def diagnose(measurement, scenario=None, *, out: str | Path | None = None, effects=None,
             band_hz: tuple[float, float] = DEFAULT_BAND_HZ, bands_hz: tuple[float, float] = DEFAULT_BANDS_HZ,
             max_evaluations: int | None = DEFAULT_MAX_EVALUATIONS, plots: bool = True, progress: bool = False,
             scheduler: str | None = None, workers: int | None = None, whole_record: bool = True,
             combine: bool = True, candidates: int | None = COMBINE_CANDIDATES, resume: bool = True) -> Diagnosis:
    """Diagnose the gap between a measurement and the model (module docstring).

    With ``out``, the costly steps are kept in a journal beside it (``.<out name>.journal``) until the
    diagnosis is written: run again on the same measurement, scenario and options after an
    interruption, it goes on from the first step not finished (:mod:`urva_exudyn.diagnosis.journal`).

    Parameters
    ----------
    measurement : Measurement or path
        The measured runs (a folder of runs, one run, or a UFF file).
    scenario : Scenario or path, optional
        The base scenario (default: the built-in one).
    out : path, optional
        Write ``diagnosis.json``, ``report.md`` and the figures there.
    effects : sequence of str or Effect, optional
        The candidates (default: the whole catalogue).
    band_hz : (float, float)
        Comparison band of the alignment, Hz.
    bands_hz : (float, float)
        Range of the gap map's one-third-octave bands, Hz.
    max_evaluations : int, optional
        Model evaluations of each least-squares refinement.
    plots : bool
        Write the figures.
    progress : bool
        Show a progress bar.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:port``) for the pass-bys.
    workers : int, optional
        Local worker processes for the pass-bys (default: min(2, CPUs)).
    whole_record : bool
        Simulate the whole span of every run (default True).
    combine : bool
        Try a second effect on top of the first (forward selection).
    candidates : int, optional
        Runners-up tried on top of the winner (None: all).
    resume : bool
        Read back the steps an interrupted diagnosis into the same ``out`` left (False: start anew).

    Returns
    -------
    Diagnosis
        Where, which, the combination, timing.

    Raises
    ------
    InputError
        For a bad measurement or scenario, an unknown effect, an unreachable scheduler.
    """
    from ..measurement import Measurement, read_measurement
    from ..scenario import Scenario, load_scenario
    started = time.perf_counter()
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if not isinstance(measurement, Measurement):
        measurement = read_measurement(measurement, base_conditions=scenario.conditions)
    chosen = tuple(CATALOGUE if effects is None else (EFFECTS[e] if isinstance(e, str) else e for e in effects))
    ev = Evaluator(measurement, scenario, band_hz=band_hz, bands_hz=bands_hz, scheduler=scheduler,
                   workers=workers, whole_record=whole_record)
    if out is not None:
        key = fingerprint(code_version(), measurement.runs, scenario, chosen,
                          (band_hz, bands_hz, max_evaluations, whole_record, combine, candidates))
        ev.journal = Journal(journal_folder(out), key, resume=resume)
        if progress and ev.journal.found:
            print(f"resuming: {ev.journal.found} finished steps in {ev.journal.folder}", file=sys.stderr)
    t_base = time.perf_counter() - started
    all_runs = tuple(range(len(ev.runs)))
    base_gaps = ev.gaps(NONE, {}, all_runs)
    where = gap_map(base_gaps, ground_distance_m=ev.ground_distance_m())
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(chosen), desc="effects", unit="effect", leave=False)
    try:
        ranking = rank_effects(ev, chosen, max_evaluations=max_evaluations, progress=bar, combine=combine,
                               candidates=candidates)
        after = None
        improved = _improved(ranking)
        if improved is not None:
            after = gap_map(ev.gaps(*improved, all_runs), ground_distance_m=ev.ground_distance_m(),
                            noise_db=where.noise_gap_db)
    finally:
        ev.close()
        if bar is not None:
            bar.close()
    timing = {"wall_s": time.perf_counter() - started, "base_and_alignment_s": t_base,
              "passbys": ev.passby_count, "evaluations": ev.evaluations, "resumed_steps": ev.journal.resumed}
    result = Diagnosis(where=where, ranking=ranking, after=after, runs=tuple(r.name for r in ev.runs),
                       timing=timing, evaluator=ev)
    if out is not None:
        write_diagnosis(result, out, plots=plots)
        ev.journal.remove()
    return result


def _improved(ranking: Ranking):
    """(effect, values) of the accepted effects together, or None for ``none``."""
    if ranking.winner == "none":
        return None
    accepted = ranking.combination.effects or (ranking.fits[0],)
    first = accepted[0]
    if len(accepted) == 1:
        return ranking.effects[first.effect], first.parameters
    second = accepted[1]
    return OnTop.of(ranking.effects[first.effect], first.parameters, ranking.effects[second.effect]), second.parameters


def verdict_text(d: Diagnosis) -> str:
    """The verdict in words: where the gap lies, the share the model leaves silent, which effect (or pair)
    explains it with its parameters, what remains, what it cannot be told apart from, and, without a vehicle
    sensor, what ground sensors alone cannot tell.

    Parameters
    ----------
    d : Diagnosis
        The diagnosis.

    Returns
    -------
    str
        The text.
    """
    r = d.ranking
    cells = "; ".join(c.text() for c in d.where.top_cells[:3])
    text = f"The gap ({d.where.gap:.2f} dB over all runs) lies in {cells}. Along the path: {d.where.path['verdict']}."
    best = r.fits[0]
    text += f" {d.where.silent_text[0].upper()}{d.where.silent_text[1:]}."
    ambiguous = stage_ambiguity(r.fits, r.threshold_db)
    if r.winner == "none" and ambiguous is not None:
        first, rival = ambiguous
        text += (f" {first.effect} ({first.stage}) and {rival.effect} ({rival.stage}) both shrink the held-out gap "
                 f"(sensor-balanced: {first.decision_before:.2f} -> {first.decision_after:.2f} and "
                 f"{rival.decision_after:.2f} dB), within the threshold of {r.threshold_db:.2f} dB of each other, "
                 "and not as a pair: the gap is not pinned on one stage of the path (a model-form error of the "
                 "base model, which effects at every stage shrink in part, or effects at both stages); "
                 "the diagnosis is none.")
    elif r.winner == "none":
        runner = next((f for f in r.fits if f.effect != "none"), None)
        text += (f" No candidate effect shrinks the held-out gap by the threshold of {r.threshold_db:.2f} dB"
                 + (f" (best: {runner.effect}, {runner.heldout_gap_before:.2f} -> {runner.heldout_gap_after:.2f} dB)"
                    if runner else "") + ": the diagnosis is none.")
    else:
        params = _fmt_params(best)
        text += (f" It is best explained by {best.effect} ({EFFECTS[best.effect].description}), with {params or 'no parameter'},"
                 f" which shrinks the held-out gap from {best.heldout_gap_before:.2f} dB to "
                 f"{best.heldout_gap_after:.2f} dB (fitted runs: {best.gap_before:.2f} -> {best.gap_after:.2f} dB).")
        end = range_end_note(EFFECTS[best.effect], best.parameters)
        text += f" Its fit is {end}." if end else ""
        tie = r.combination.tie_break
        if tie:
            text += (f" It tied with {tie['rival']} at another stage of the path, and no pair passed; but on top of "
                     f"{tie['rival']} it still shrinks the held-out gap by the threshold "
                     f"({tie['rival_balanced_gap']:.2f} -> {tie['on_top_balanced_gap']:.2f} dB, sensor-balanced, "
                     f"against {tie['threshold_db']:.2f}), while {tie['rival']} on top of it does not: it explains "
                     f"what {tie['rival']} does, and more.")
        least = min((f for f in r.fits if f.effect != "none" and not f.vetoed), key=lambda f: f.decision_after)
        yielded = least if least is not best and least.at_range_end else None     # leading_fit passed it over
        if yielded is not None:
            text += (f" {yielded.effect} leaves less ({yielded.decision_after:.2f} against "
                     f"{best.decision_after:.2f} dB, sensor-balanced), but at the end of its range, within the "
                     f"threshold of {best.effect}, which is named as it fits inside its range.")
        combo = r.combination.effects
        if len(combo) > 1:
            second = combo[1]
            params2 = _fmt_params(second)
            text += (f" A second effect on top of it, {second.effect} ({params2 or 'no parameter'}), shrinks the "
                     f"held-out gap by the threshold again: {combo[0].decision_after:.2f} -> "
                     f"{second.decision_after:.2f} dB (sensor-balanced).")
        if d.after is not None:
            text += f" What remains lies in {d.after.top_cells[0].text()}."
        confusion = confused_with(best.effect)
        if confusion:
            text += f" It {confusion.rstrip('.')}."
    ev = d.evaluator
    if ev is not None and not ev.has_vehicle_sensor:
        text += " " + NO_VEHICLE_SENSOR
    return text


def undetermined(parameter, value: float, std: float | None) -> bool:
    """Whether +-2 standard deviations of a fitted parameter span at least its whole range (in the
    coordinates it is fitted in, log for a log parameter): the data do not determine it.

    Parameters
    ----------
    parameter : Parameter
        The effect's parameter.
    value : float
        Its fitted value (its unit).
    std : float or None
        Its standard deviation (its unit); None or not finite: False.

    Returns
    -------
    bool
        True when ``4 std`` is at least the range's width.
    """
    if std is None or not np.isfinite(std) or parameter.integer:
        return False
    return 4.0 * float(std) >= parameter.dvalue_du(value)


def _fmt_params(fit) -> str:
    """A fit's parameters as ``name = value +- std``, each std that spans its whole range flagged ('' when
    it has none)."""
    effect = EFFECTS.get(fit.effect)
    ranges = {p.name: p for p in getattr(effect, "parameters", ())}
    parts = []
    for name, value in fit.parameters.items():
        std = (fit.uncertainty or {}).get(name)
        text = f"{name} = {value:.4g}"
        if std is not None and np.isfinite(std):
            text += f" +- {std:.2g}"
            if name in ranges and undetermined(ranges[name], value, std):
                text += " (not determined: +-2 std span its whole range)"
        parts.append(text)
    return ", ".join(parts)


def write_diagnosis(d: Diagnosis, out: str | Path, *, plots: bool = True) -> None:
    """``diagnosis.json``, ``report.md`` and the figures, written atomically into ``out``.

    Parameters
    ----------
    d : Diagnosis
        The diagnosis.
    out : path
        The output folder.
    plots : bool
        Write the figures.
    """
    from ..files import atomic_output_dir, atomic_write_text, write_json
    with atomic_output_dir(out) as staging:
        write_json(staging / "diagnosis.json", d.to_json())
        figures = []
        if plots:
            plot_gap_map(d.where, staging / "gap_map_before.png", title="gap of the base model (dB, measured - model)")
            figures.append("gap_map_before.png")
            if d.after is not None:
                plot_gap_map(d.after, staging / "gap_map_after.png",
                             title=f"gap with {d.winner} (dB, measured - model)")
                figures.append("gap_map_after.png")
            for i, name in enumerate(d.runs):
                path = staging / f"overlay_{_safe(name)}.png"
                plot_overlay(d, i, path)
                figures.append(path.name)
        atomic_write_text(staging / "report.md", markdown_report(d, figures))


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def plot_overlay(d: Diagnosis, i: int, path) -> None:
    """Measurement, base model and improved model (the accepted effects) for every channel of run ``i``.

    Parameters
    ----------
    d : Diagnosis
        The diagnosis.
    i : int
        The run's index.
    path : path
        The PNG file.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ev = d.evaluator
    base, _ = ev.aligned(NONE, {}, i)
    improved = None
    accepted = _improved(d.ranking)
    if accepted is not None:
        improved, _ = ev.aligned(*accepted, i)
    names = list(base.meas)
    fig, axes = plt.subplots(len(names), 1, figsize=(9, 2.2 * len(names)), squeeze=False, sharex=True)
    for ax, n in zip(axes[:, 0], names):
        ax.plot(base.time_s, base.meas[n], color="k", lw=0.9, label="measured")
        ax.plot(base.time_s, base.sim[n], color="tab:blue", lw=0.8, label="base model")
        if improved is not None:
            ax.plot(improved.time_s, improved.sim[n], color="tab:red", lw=0.8, ls="--", label=f"with {d.winner}")
        ax.set_ylabel(f"{n}\n({base.quantities.get(n) or ''})", fontsize=7)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time on the simulation's clock (s)")
    fig.suptitle(f"run {d.runs[i]} (band {base.band_hz[0]:g}-{base.band_hz[1]:g} Hz)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _effect_times(fits) -> str:
    """'; each effect's fit: name s, ...' (slowest first), or '' when none was timed."""
    timed = sorted(((f.wall_s, f.effect) for f in fits if math.isfinite(f.wall_s)), reverse=True)
    return ("; each effect's fit: " + ", ".join(f"{name} {t:.0f} s" for t, name in timed)) if timed else ""


def markdown_report(d: Diagnosis, figures) -> str:
    """``report.md``: the verdict, where, which (the ranking and the combination), figures, cost.

    Parameters
    ----------
    d : Diagnosis
        The diagnosis.
    figures : sequence of str
        File names of the figures written next to it.

    Returns
    -------
    str
        The report in Markdown.
    """
    r = d.ranking
    lines = ["# Diagnosis of the gap between model and measurement", "", verdict_text(d), "",
             "## Where", "",
             f"Overall gap {d.where.gap:.2f} dB (energy-weighted RMS of the cell gaps, measured minus model; "
             f"sensor-balanced {d.where.balanced_gap:.2f} dB); noise floor estimate {d.where.noise_gap_db:.2f} dB. "
             f"{d.where.silent_text[0].upper()}{d.where.silent_text[1:]}.", "",
             "| sensor | gap (dB) | signed mean (dB) |", "| --- | --- | --- |"]
    for s, v in d.where.by_sensor.items():
        lines.append(f"| {s} | {v['gap_db']:.2f} | {v['signed_gap_db']:+.2f} |")
    lines += ["", "Cells holding most of the residual:", ""]
    lines += [f"- {c.text()}" for c in d.where.top_cells]
    ev = d.evaluator
    if ev is not None:
        lines += ["", "Simulated span of each run (s, on the simulation's clock; the measured record in brackets):", ""]
        for name, span in zip(d.runs, ev.spans):
            if span is not None:
                lines.append(f"- {name}: {span.start_s:.3f} to {span.end_s:.3f} "
                             f"[{span.measured_start_s:.3f} to {span.measured_end_s:.3f}]"
                             + (" (longer than the span limit: the model is silent on the rest)" if span.limited
                                else ""))
    lines += ["", f"Along the path: {d.where.path['verdict']}.", "", "## Which", "",
              f"Fitted on runs {', '.join(r.fit_runs)}; judged on {', '.join(r.heldout_runs)}"
              + (" (a single run: nothing held out)" if r.heldout_is_fit else "") + ". "
              f"An effect is accepted when it shrinks the held-out gap (sensor-balanced: every sensor weighs "
              f"the same) by at least {r.threshold_db:.2f} dB, a source effect only if it makes no "
              "matching sensor worse, and only if the best effect at another stage of the path leaves a gap "
              "larger by the threshold too (otherwise the two are accepted only together, as a pair, or the best "
              "alone if on top of its rival it still passes while the rival on top of it does not).", "",
              "| rank | effect | stage | parameters | gap fitted before -> after (dB) | held-out after (dB) | "
              "held-out balanced after (dB) | note |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for k, f in enumerate(r.fits, 1):
        params = _fmt_params(f)
        lines.append(f"| {k} | {f.effect} | {f.stage} | {params or '-'} | {f.gap_before:.2f} -> {f.gap_after:.2f} | "
                     f"{f.heldout_gap_after:.2f} | {f.decision_after:.2f} | {f.note or '-'} |")
    combo = r.combination
    if combo.steps:
        lines += ["", "Forward selection (held-out gap after each step, sensor-balanced):", ""]
        lines += [f"- {' + '.join(s['effects']) or 'base model'}: {s['heldout_balanced_gap']:.2f} dB"
                  for s in combo.steps]
        if len(combo.effects) > 1:
            details = ["; ".join(x for x in (_fmt_params(f), f.note) if x) for f in combo.effects]
            lines += [f"- accepted: {f.effect}" + (f" ({text})" if text else "")
                      for f, text in zip(combo.effects, details)]
        if combo.tried and len(combo.effects) < 2:
            best = combo.tried[0]
            lines.append(f"- no second effect shrinks it by {combo.threshold_db:.2f} dB again (best on top: "
                         f"{best.effect}, {best.decision_after:.2f} dB)")
    texts = [(f.effect, confused_with(f.effect)) for f in r.fits if f.effect != "none"]
    texts = [(n, t) for n, t in texts if t]
    if texts:
        lines += ["", "What each effect cannot be told apart from:", ""]
        lines += [f"- {n}: {t}" for n, t in texts]
    lines += ["", f"Verdict: **{r.winner}**" + (f" (with {' + '.join(combo.names)})" if len(combo.effects) > 1
                                                else "") + ".", "", "## Figures", ""]
    lines += [f"![{f}]({f})" for f in figures]
    lines += ["", f"Wall time {d.timing.get('wall_s', 0):.1f} s, {d.timing.get('passbys', 0)} pass-bys, "
                  f"{d.timing.get('evaluations', 0)} model evaluations" + _effect_times(r.fits) + ".", ""]
    return "\n".join(lines)
