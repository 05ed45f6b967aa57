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
standard deviations, over the parameters of correctly named effects).
Exits 1 when fewer than 16 of 18 are named right or the median reduction is
below 0.6 (the targets for the full trial).

    python benchmarks/bench_blind_trial.py [--effects E ...] [--per-effect 2] [--seed 5]
        [--mode model_form_error|inverse] [--no-realistic] [--catalogue E ...]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time

from urva_exudyn.diagnosis.blind import DRAW, MODES, TRIAL_OVERRIDES, TrialResult, blind_trial
from urva_exudyn.scenario import load_scenario


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--effects", nargs="+", default=list(DRAW))
    parser.add_argument("--per-effect", type=int, default=2)
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--mode", choices=MODES, default="model_form_error")
    parser.add_argument("--no-realistic", action="store_true")
    parser.add_argument("--catalogue", nargs="+", default=None,
                        help="effects the diagnosis fits (default: all; a subset is faster, and says less)")
    args = parser.parse_args()
    scenario = load_scenario(None, TRIAL_OVERRIDES)
    print(f"mode {args.mode}, {'short' if args.no_realistic else 'realistic'} records, seed {args.seed}, "
          f"catalogue: {' '.join(args.catalogue or ['all'])}")
    print("| truth | diagnosed | combination | held-out gap before (dB) | after (dB) | reduction | wall s |")
    print("| --- | --- | --- | ---: | ---: | ---: | ---: |")
    cases = []
    for k, effect in enumerate(args.effects):
        for j in range(args.per_effect):
            started = time.perf_counter()
            with tempfile.TemporaryDirectory() as tmp:
                result = blind_trial(scenario, tmp, effects=[effect], seed=args.seed + 100 * j + k,
                                     mode=args.mode, realistic=not args.no_realistic,
                                     diagnose_options={"effects": args.catalogue} if args.catalogue else None)
            case = result.cases[0]
            cases.append(case)
            print(f"| {effect} | {case.diagnosed} | {' + '.join(case.combination) or '-'} | "
                  f"{case.heldout_gap_before:.2f} | {case.heldout_gap_after:.2f} | {case.heldout_reduction:.2f} | "
                  f"{time.perf_counter() - started:.0f} |", flush=True)
    trial = TrialResult(tuple(cases), tuple(args.effects), {})
    inside, total = trial.coverage
    named = sum(c.correct for c in cases)
    print()
    print(f"named right: {named} of {len(cases)} ({100 * trial.accuracy:.0f} %)")
    print(f"median held-out reduction (cases with an effect): {trial.median_reduction:.2f}")
    print(f"coverage: true value within +-2 sd for {inside} of {total} parameters of correctly named effects"
          + (f" ({100 * inside / total:.0f} %)" if total else ""))
    full = len(cases) >= 18
    ok = trial.accuracy >= 16 / 18 and trial.median_reduction >= 0.6
    print("targets (16 of 18, median >= 0.6): " + ("met" if ok else "NOT met") + ("" if full else " (subset)"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
