"""Wall time of a four-run campaign diagnosis with long records (target: under 5 minutes on 2 cores).

Generates a virtual four-run campaign (the blind-trial generator: the four
standard runs, one hidden effect) whose records are ``--record-s`` long
(default 3.4 s: the leading wheel meets the step ``--settle-s`` after the
start), then diagnoses it with the built-in scenario with short records of
its own (0.12 s): the diagnosis has to find and simulate the whole span of
every run.  Prints a table: wall time, the time to find the spans and align
(base pass-bys included), pass-bys simulated, model evaluations, and the
ratio of the wall time to a baseline measured in the same run (the base
model of the four runs at their whole span, simulated in the same workers).

    .venv/bin/python benchmarks/bench_diagnose.py [--effects soil_damping] [--record-s 3.4]
        [--catalogue soil_damping wheel_flat ...] [--workers 2]
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

LIMIT_S = 300.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--effects", nargs="+", default=["soil_damping"], help="hidden effect of each campaign")
    parser.add_argument("--catalogue", nargs="+", default=None, help="effects diagnosed (default: all)")
    parser.add_argument("--record-s", type=float, default=3.4)
    parser.add_argument("--settle-s", type=float, default=0.5)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    from urva_exudyn.diagnosis.blind import TRIAL_OVERRIDES, generate_case
    from urva_exudyn.diagnosis.evaluator import Evaluator
    from urva_exudyn.diagnosis.model import NONE
    from urva_exudyn.diagnosis.report import diagnose
    from urva_exudyn.measurement import read_measurement
    from urva_exudyn.scenario import load_scenario

    scenario = load_scenario(None, TRIAL_OVERRIDES)
    rng = np.random.default_rng(7)
    root = Path(tempfile.mkdtemp(prefix="bench_diagnose_"))
    rows = []
    for k, name in enumerate(args.effects):
        folder = root / f"case_{k}"
        # the campaign's records: settle_s before the step at the slow speed, record_s long
        campaign = load_scenario(None, {**TRIAL_OVERRIDES, "simulation.settle_distance_m": 5.56 * args.settle_s,
                                        "simulation.duration_s": args.record_s})
        started = time.perf_counter()
        generate_case(campaign, folder, rng=rng, effect_name=name)
        print(f"campaign of {name} made in {time.perf_counter() - started:.0f} s", flush=True)
        measurement = read_measurement(folder / "measurement", base_conditions=scenario.conditions)
        started = time.perf_counter()
        ev = Evaluator(measurement, scenario, workers=args.workers)
        ev.gaps(NONE, {}, range(len(ev.runs)))
        ev.close()
        baseline = time.perf_counter() - started
        spans = [s.end_s - s.start_s for s in ev.spans]
        print(f"baseline (spans, base pass-bys, alignment, one gap) {baseline:.0f} s; spans "
              f"{min(spans):.2f}-{max(spans):.2f} s, {ev.passby_count} pass-bys", flush=True)
        started = time.perf_counter()
        d = diagnose(measurement, scenario, plots=False, effects=args.catalogue, workers=args.workers)
        wall = time.perf_counter() - started
        rows.append((name, d.winner, wall, d.timing["base_and_alignment_s"], baseline, d.timing["passbys"],
                     d.timing["evaluations"], min(spans), max(spans)))
    print(f"records {args.record_s:g} s, workers {args.workers}, catalogue: {' '.join(args.catalogue or ['all'])}")
    print(f"{'truth':16s} {'diagnosed':16s} {'wall (s)':>9s} {'spans+align (s)':>15s} {'baseline (s)':>12s} "
          f"{'ratio':>6s} {'pass-bys':>9s} {'evals':>6s} {'span (s)':>12s}")
    for name, winner, wall, align, base, passbys, evals, lo, hi in rows:
        print(f"{name:16s} {winner:16s} {wall:9.1f} {align:15.1f} {base:12.1f} {wall / base:6.1f} {passbys:9d} "
              f"{evals:6d} {lo:5.2f}-{hi:5.2f}")
    median = statistics.median(r[2] for r in rows)
    print(f"median wall time {median:.1f} s (limit {LIMIT_S:.0f} s): {'ok' if median < LIMIT_S else 'TOO SLOW'}")


if __name__ == "__main__":
    main()
