"""Blind trial over the effect catalogue: accuracy, held-out gap reduction, uncertainty coverage.

For every effect of the diagnosis's catalogue (and ``none``) ``--per-effect``
virtual four-run campaigns are made (the effect with random parameters; the
truth sealed away), diagnosed and scored.  By default the campaigns come from
a different model than the one that diagnoses them (``--mode
model_form_error``: railpad and ballast stiffness and soil speeds off by
2-5 %, exact Lamb soil) and have realistic records (``--realistic``: whole
vehicle, 1-2 % noise, drift on the ground channels, 4096 Hz, 1 us time
stamps); ``--mode inverse --no-realistic`` gives the inverse-crime trial.
Prints one row per case, then the top-1 accuracy, the median held-out
reduction and the uncertainty coverage (true value within +-2 reported
standard deviations, over the parameters of correctly named effects), for the
standard deviations the diagnosis reports
(:func:`~urva_exudyn.diagnosis.fit.calibrated_std`) and, from the same
Jacobian, for the independent-cells ones they replaced; each row gives how far
each true value lies from the fitted one, in reported (independent-cells)
standard deviations.
Exits 1 when fewer than 16 of 18 are named right or the median reduction is
below 0.6 (the targets for the full trial).

``--keep DIR`` keeps each campaign in its own folder with its score
(``scored.json``); the same command run again reads back the campaigns
already scored there and makes only the others, so a trial that was cut off
resumes (with the same options: a score made with others is refused).  A
campaign cut off in its diagnosis is made again in its folder, and its
diagnosis reads back the steps its journal kept
(:mod:`urva_exudyn.diagnosis.journal`); its row then says how many, its wall
time is the resumed run's, and where the winner's Jacobian was read back its
independent-cells standard deviations are missing ("-").

    python benchmarks/bench_blind_trial.py [--effects E ...] [--per-effect 2] [--seed 5]
        [--mode model_form_error|inverse] [--no-realistic] [--catalogue E ...] [--save DIR] [--keep DIR]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from urva_exudyn.diagnosis import fit as fitting
from urva_exudyn.diagnosis.blind import DRAW, MODES, TRIAL_OVERRIDES, CaseResult, TrialResult, blind_trial
from urva_exudyn.scenario import load_scenario

#: the independent-cells standard deviations of each parameter_uncertainty call, (effect name, {name: std})
FORMER: list = []
_calibrated = fitting.parameter_uncertainty


def _recording_uncertainty(ev, effect, values, fit_runs):
    """The diagnosis's parameter_uncertainty, recording the independent-cells std from the same Jacobian."""
    own = effect.own_uncertainty(values)
    free = [p for p in effect.parameters if not p.integer]
    if own is not None or not free:
        FORMER.append((effect.name, dict(own or {}), None))
        return _calibrated(ev, effect, values, fit_runs)
    jac, r, clusters, m_eff, bands = fitting._jacobian(ev, effect, values, fit_runs, free)
    new = fitting.calibrated_std(jac, r, clusters, m_eff, bands)
    try:
        old = np.sqrt(np.clip(np.diag(fitting.independent_covariance(jac, r, m_eff)), 0.0, None))
    except np.linalg.LinAlgError:
        old = np.full(len(free), math.inf)
    scale = {p.name: p.dvalue_du(values[p.name]) for p in free}
    FORMER.append((effect.name, {p.name: float(old[k] * scale[p.name]) for k, p in enumerate(free)},
                   {"jacobian": jac, "residual": r, "clusters": clusters, "effective_cells": m_eff, "bands": bands,
                    "names": [p.name for p in free], "values": [values[p.name] for p in free],
                    "dvalue_du": [scale[p.name] for p in free]}))
    return {p.name: float(new[k] * scale[p.name]) for k, p in enumerate(free)}


def _distances(case) -> str:
    """How far each true value lies from the fitted one, in reported standard deviations."""
    out = []
    for k, v in (case.truth_parameters or {}).items():
        std = (case.parameters_std or {}).get(k)
        if case.correct and k in case.parameters and std is not None and math.isfinite(std) and std > 0:
            out.append(f"{k} {abs(float(case.parameters[k]) - float(v)) / std:.1f}")
    return ", ".join(out) or "-"


#: a kept campaign's score (``--keep``): a trial run again reads it back instead of diagnosing anew
SCORED = "scored.json"
#: the one case of a kept campaign's folder (``blind_trial`` names its cases so)
CASE = "case_00"


def _campaign(scenario, args, effect: str, seed: int, kept: Path | None):
    """Make, diagnose and score one campaign; with ``kept``, in that folder, then its score written there."""
    started = time.perf_counter()
    FORMER.clear()
    if kept is not None and kept.exists() and not (kept / CASE / ".diagnosis.journal").is_dir():
        shutil.rmtree(kept)                      # cut off before its diagnosis kept a step: made anew
    with tempfile.TemporaryDirectory() as tmp:
        result = blind_trial(scenario, kept or tmp, effects=[effect], seed=seed, mode=args.mode,
                             realistic=not args.no_realistic,
                             diagnose_options={"effects": args.catalogue} if args.catalogue else None)
    case = result.cases[0]
    # the winner's std is the first one the diagnosis computes (the forward selection's come after)
    former = FORMER[0][1] if FORMER and FORMER[0][0] == case.diagnosed else {}
    if args.save and FORMER and FORMER[0][0] == case.diagnosed and FORMER[0][2] is not None:
        Path(args.save).mkdir(parents=True, exist_ok=True)
        truth = [float(case.truth_parameters.get(n, math.nan)) for n in FORMER[0][2]["names"]]
        np.savez(Path(args.save) / f"{effect}_seed{seed}.npz", truth=truth, **FORMER[0][2])
    wall = time.perf_counter() - started
    resumed = 0
    if kept is not None:
        timing = json.loads((kept / CASE / "diagnosis" / "diagnosis.json").read_text())["timing"]
        resumed = int(timing.get("resumed_steps", 0))
        partial = kept / (SCORED + ".partial")
        partial.write_text(json.dumps({"options": _options(args), "case": case.__dict__, "former_std": former,
                                       "wall_s": wall, "resumed_steps": resumed}, indent=1,
                                      default=lambda value: value.item()))
        partial.replace(kept / SCORED)
    return case, former, wall, resumed


def _options(args) -> dict:
    """The options a kept score was made with (a resumed trial must use the same)."""
    return {"mode": args.mode, "realistic": not args.no_realistic, "catalogue": args.catalogue}


def _read_scored(kept: Path, args):
    """A kept campaign's score (:func:`_campaign`): (case, former std, wall s, diagnosis steps read back).

    Raises SystemExit when it was made with other options than ``args``'s."""
    data = json.loads((kept / SCORED).read_text())
    if data.get("options") != _options(args):
        raise SystemExit(f"{kept / SCORED} was made with {data.get('options')}, not {_options(args)}: "
                         "use another --keep folder, or the same options")
    case = CaseResult(**{**data["case"], "combination": tuple(data["case"]["combination"])})
    return case, data["former_std"], data["wall_s"], data.get("resumed_steps", 0)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--effects", nargs="+", default=list(DRAW))
    parser.add_argument("--per-effect", type=int, default=2)
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--mode", choices=MODES, default="model_form_error")
    parser.add_argument("--no-realistic", action="store_true")
    parser.add_argument("--save", default=None,
                        help="folder: write each winner's Jacobian, residual and clusters (npz) for other estimates")
    parser.add_argument("--keep", default=None,
                        help="folder: keep each campaign (measurement, sealed truth, diagnosis) in a subfolder")
    parser.add_argument("--catalogue", nargs="+", default=None,
                        help="effects the diagnosis fits (default: all; a subset is faster, and says less)")
    args = parser.parse_args()
    scenario = load_scenario(None, TRIAL_OVERRIDES)
    print(f"mode {args.mode}, {'short' if args.no_realistic else 'realistic'} records, seed {args.seed}, "
          f"catalogue: {' '.join(args.catalogue or ['all'])}")
    print("| truth | diagnosed | combination | held-out gap before (dB) | after (dB) | reduction | "
          "true value off, in std (independent-cells std) | wall s |")
    print("| --- | --- | --- | ---: | ---: | ---: | --- | ---: |")
    fitting.parameter_uncertainty = _recording_uncertainty
    cases, former_cases = [], []
    for k, effect in enumerate(args.effects):
        for j in range(args.per_effect):
            seed = args.seed + 100 * j + k
            kept = Path(args.keep) / f"{effect}_seed{seed}" if args.keep else None
            resumed = kept is not None and (kept / SCORED).is_file()
            if resumed:
                case, former, wall, steps = _read_scored(kept, args)
            else:
                case, former, wall, steps = _campaign(scenario, args, effect, seed, kept)
            cases.append(case)
            former_cases.append(dataclasses.replace(case, parameters_std=former))
            print(f"| {effect} | {case.diagnosed} | {' + '.join(case.combination) or '-'} | "
                  f"{case.heldout_gap_before:.2f} | {case.heldout_gap_after:.2f} | {case.heldout_reduction:.2f} | "
                  f"{_distances(case)} ({_distances(former_cases[-1])}) | "
                  f"{wall:.0f}{' (read back)' if resumed else ''}"
                  f"{f' (resumed: {steps} diagnosis step(s) read back)' if steps else ''} |", flush=True)
    fitting.parameter_uncertainty = _calibrated
    trial = TrialResult(tuple(cases), tuple(args.effects), {})
    inside, total = trial.coverage
    before, before_total = TrialResult(tuple(former_cases), tuple(args.effects), {}).coverage
    named = sum(c.correct for c in cases)
    print()
    print(f"named right: {named} of {len(cases)} ({100 * trial.accuracy:.0f} %)")
    print(f"median held-out reduction (cases with an effect): {trial.median_reduction:.2f}")
    print(f"coverage: true value within +-2 sd for {inside} of {total} parameters of correctly named effects"
          + (f" ({100 * inside / total:.0f} %)" if total else ""))
    print(f"coverage with the independent-cells sd (the former estimate, same Jacobian): {before} of "
          f"{before_total}" + (f" ({100 * before / before_total:.0f} %)" if before_total else ""))
    full = len(cases) >= 18
    ok = trial.accuracy >= 16 / 18 and trial.median_reduction >= 0.6
    print("targets (16 of 18, median >= 0.6): " + ("met" if ok else "NOT met") + ("" if full else " (subset)"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
