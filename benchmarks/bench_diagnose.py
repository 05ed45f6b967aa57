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

``--reuse N`` measures instead what the effects' shared parts save: N
evaluations of ``track_stiffness`` (each a new pass-by of one run, at other
parameter values) with the soil transfer and the wheel-centre path kept
between pass-bys (the default), then N with both recomputed, in one process;
it prints the median time of an evaluation and the ratio.

``--soil-search EFFECT`` measures instead the start search of a soil effect
(``soil_layer``: 50 grid points on the two fitted runs, then its own
refinement; ``soil_damping``): with the grid's points made in the worker
processes, one task per point (``Evaluator.prefetch_points``), and all in the
main process, each from empty caches; it prints both wall times, the ratio
and whether the two found the same start.  With ``--compare grids`` it
times instead four of the grid's points with the soil transfer on the
record's grid and on its impulse response's grid (both in the workers; the
gap of each point on each grid), then the whole start search as the
diagnosis makes it (on the response's grid) and the gap of its start on the
record's grid (the model the fit uses).

``--compare batches`` (without ``--soil-search``) diagnoses the campaign twice,
from empty caches: with a fit's points made in batches for the workers (its
grid, its integer neighbours and each finite-difference Jacobian:
``Evaluator.prefetch_many``, the default) and one point at a time (the former
path); it prints both wall times, the ratio and how far the two diagnoses
differ.

    .venv/bin/python benchmarks/bench_diagnose.py [--effects soil_damping] [--record-s 3.4]
        [--catalogue soil_damping wheel_flat ...] [--workers 2] [--reuse 5] [--soil-search soil_layer]
        [--compare workers|grids|batches]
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
    parser.add_argument("--reuse", type=int, default=0, metavar="N",
                        help="time N track_stiffness evaluations with and without the kept transfers")
    parser.add_argument("--soil-search", default=None, metavar="EFFECT",
                        help="time a soil effect's start search with its points in the workers and without")
    parser.add_argument("--compare", choices=("workers", "grids", "batches"), default="workers",
                        help="what --soil-search compares: points in the workers or not; the soil "
                             "transfer on the response's grid or the record's; 'batches' (without "
                             "--soil-search): the whole diagnosis with a fit's points made in batches "
                             "and one point at a time")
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
        if args.reuse:
            reuse_table(measurement, scenario, args.reuse)
            return
        if args.soil_search:
            if args.compare == "grids":
                soil_grid_table(measurement, scenario, args.soil_search, args.workers)
            else:
                soil_search_table(measurement, scenario, args.soil_search, args.workers)
            return
        if args.compare == "batches":
            batches_table(measurement, scenario, args.catalogue, args.workers)
            return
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


def batches_table(measurement, scenario, catalogue, workers: int) -> None:
    """The whole diagnosis with a fit's points made in batches (a grid, integer neighbours, each
    finite-difference Jacobian: ``Evaluator.prefetch_many``) and one point at a time (the former path:
    only a soil effect's Jacobian points batched), from empty caches each; wall times, ratio, and how far
    the two diagnoses differ."""
    from urva_exudyn import passby_plan
    from urva_exudyn.diagnosis.evaluator import Evaluator
    from urva_exudyn.diagnosis.report import diagnose
    from urva_exudyn.soil import layered_green
    from urva_exudyn.soil.propagate import TRANSFERS

    batched = Evaluator.prefetch_many, Evaluator.difference_map
    rows = {}
    try:
        for label in ("one point at a time", "batches"):
            if label == "one point at a time":
                Evaluator.prefetch_many = Evaluator.prefetch_points      # a soil effect's points only
                Evaluator.difference_map = lambda self, *args: map
            else:
                Evaluator.prefetch_many, Evaluator.difference_map = batched
            for cache in (TRANSFERS, passby_plan.PATH_TABLES, layered_green.TABLES):
                cache.clear()
            started = time.perf_counter()
            d = diagnose(measurement, scenario, plots=False, effects=catalogue, workers=workers)
            rows[label] = (time.perf_counter() - started, d)
            print(f"{label}: {rows[label][0]:.0f} s, {d.winner}", flush=True)
    finally:
        Evaluator.prefetch_many, Evaluator.difference_map = batched
    base = rows["one point at a time"][0]
    print(f"diagnosis, {workers} workers, catalogue: {' '.join(catalogue or ['all'])}")
    print(f"{'':20s} {'wall (s)':>9s} {'ratio':>6s} {'pass-bys':>9s} {'evals':>6s} {'winner':16s} combination")
    for label, (wall, d) in rows.items():
        print(f"{label:20s} {wall:9.1f} {wall / base:6.2f} {d.timing['passbys']:9d} {d.timing['evaluations']:6d} "
              f"{d.winner:16s} {' + '.join(d.ranking.combination.names) or '-'}")
    one, many = (rows[k][1] for k in rows)
    fits = {f.effect: f for f in one.ranking.fits}
    worst = max(((abs(f.parameters[k] - fits[f.effect].parameters[k]) / max(abs(fits[f.effect].parameters[k]),
                                                                             1e-300), f"{f.effect}.{k}")
                 for f in many.ranking.fits for k in f.parameters), default=(0.0, "-"))
    gaps = max((abs(f.heldout_gap_after - fits[f.effect].heldout_gap_after) for f in many.ranking.fits
                if np.isfinite(f.heldout_gap_after) and np.isfinite(fits[f.effect].heldout_gap_after)), default=0.0)
    print(f"largest difference between the two: parameters {worst[0]:.1e} (relative, {worst[1]}), held-out gaps "
          f"{gaps:.1e} dB")


def reuse_table(measurement, scenario, repeats: int) -> None:
    """Median time of a track_stiffness evaluation of run 0, with the shared parts kept and recomputed."""
    from urva_exudyn import passby_plan
    from urva_exudyn.diagnosis.effects import effect
    from urva_exudyn.diagnosis.evaluator import Evaluator
    from urva_exudyn.diagnosis.model import NONE
    from urva_exudyn.soil.propagate import TRANSFERS

    ev = Evaluator(measurement, scenario, workers=1)
    ev.gaps(NONE, {}, [0])                              # spans, base pass-by, alignment (kept transfers filled)
    stiffness = effect("track_stiffness")
    kept_bytes, kept_tables = TRANSFERS.max_bytes, passby_plan.PATH_TABLES.max_size
    medians = {}
    for k, label in enumerate(("kept", "recomputed")):
        if label == "recomputed":
            TRANSFERS.max_bytes, passby_plan.PATH_TABLES.max_size = 0, 0      # keep none
            TRANSFERS.clear()
            passby_plan.PATH_TABLES.clear()
        times = []
        for j in range(repeats):
            values = {"pad_factor": 0.8 + 0.05 * j, "ballast_factor": 1.1 + 0.01 * k}   # always a new pass-by
            started = time.perf_counter()
            ev.gaps(stiffness, values, [0])
            times.append(time.perf_counter() - started)
        medians[label] = statistics.median(times)
    TRANSFERS.max_bytes, passby_plan.PATH_TABLES.max_size = kept_bytes, kept_tables
    ev.close()
    span = ev.spans[0].end_s - ev.spans[0].start_s
    print(f"track_stiffness evaluations of run 0 (span {span:.2f} s), median of {repeats}:")
    print(f"{'shared parts':14s} {'s per evaluation':>17s} {'ratio':>6s}")
    for label, value in medians.items():
        print(f"{label:14s} {value:17.2f} {value / medians['recomputed']:6.2f}")


def soil_search_table(measurement, scenario, name: str, workers: int) -> None:
    """Wall time of a soil effect's start search with the grid's points in the workers, and in this process."""
    from urva_exudyn.diagnosis.effects import effect
    from urva_exudyn.diagnosis.evaluator import Evaluator
    from urva_exudyn.diagnosis.fit import split_runs
    from urva_exudyn.diagnosis.model import NONE
    from urva_exudyn.soil import layered_green

    rows = {}
    for label in ("points in the workers", "all in this process"):
        layered_green.TABLES.clear()
        ev = Evaluator(measurement, scenario, workers=workers)
        fit_runs, _ = split_runs(ev.runs)
        ev.gaps(NONE, {}, range(len(ev.runs)))               # spans, base pass-bys, alignment: not timed
        if label == "all in this process":
            ev.prefetch_points = lambda *args, **kwargs: None
        started = time.perf_counter()
        start = effect(name).prepared(ev, fit_runs).start
        rows[label] = (time.perf_counter() - started, start)
        ev.close()
        print(f"{label}: {rows[label][0]:.1f} s", flush=True)
    spans = [s.end_s - s.start_s for s in ev.spans]
    base = rows["all in this process"][0]
    print(f"{name} start search on runs {fit_runs} (spans {min(spans):.2f}-{max(spans):.2f} s), {workers} workers:")
    print(f"{'':24s} {'wall (s)':>9s} {'ratio':>6s}")
    for label, (wall, _) in rows.items():
        print(f"{label:24s} {wall:9.1f} {wall / base:6.2f}")
    same = rows["points in the workers"][1] == rows["all in this process"][1]
    print(f"the same start: {same} ({rows['points in the workers'][1]})")


def soil_grid_table(measurement, scenario, name: str, workers: int, points: int = 4) -> None:
    """A soil effect's grid points with the transfer on the record's grid and on the response's (wall time
    and gap of each), then its whole start search as the diagnosis makes it (on the response's grid)."""
    import dataclasses

    from urva_exudyn.diagnosis.effects import effect
    from urva_exudyn.diagnosis.evaluator import Evaluator
    from urva_exudyn.diagnosis.fit import split_runs
    from urva_exudyn.diagnosis.gap import scalar_gap
    from urva_exudyn.diagnosis.model import NONE

    fitted = effect(name)
    ev = Evaluator(measurement, scenario, workers=workers)
    fit_runs, _ = split_runs(ev.runs)
    ev.gaps(NONE, {}, range(len(ev.runs)))               # spans, base pass-bys, alignment: not timed
    grid = fitted.coarse_grid(ev.models[fit_runs[0]])
    chosen = grid[:: max(1, len(grid) // points)][:points]
    rows = {}
    for label, variant in (("record grid", fitted), ("response grid", dataclasses.replace(fitted, transfer_grid="response"))):
        started = time.perf_counter()
        ev.prefetch_points(variant, chosen, fit_runs)
        gaps = [scalar_gap(ev.gaps(variant, p, fit_runs)) for p in chosen]
        rows[label] = ((time.perf_counter() - started) / len(chosen), gaps)
        print(f"{label}: {rows[label][0]:.1f} s per point, gaps {np.round(gaps, 2)}", flush=True)
    started = time.perf_counter()
    start = fitted.prepared(ev, fit_runs).start
    search = time.perf_counter() - started
    gap = scalar_gap(ev.gaps(fitted, start, fit_runs))      # on the record's grid: the fit's model
    ev.close()
    spans = [s.end_s - s.start_s for s in ev.spans]
    base = rows["record grid"][0]
    print(f"{name} on runs {fit_runs} (spans {min(spans):.2f}-{max(spans):.2f} s), {workers} workers, "
          f"{len(chosen)} of its {len(grid)} grid points:")
    print(f"{'':16s} {'s per point':>11s} {'ratio':>6s}   gap at each point (dB)")
    for label, (wall, gaps) in rows.items():
        print(f"{label:16s} {wall:11.1f} {wall / base:6.2f}   " + " ".join(f"{g:.2f}" for g in gaps))
    print(f"the whole start search on the response grid ({len(grid)} points and "
          f"{fitted.refine_evaluations} refinements): {search:.0f} s; start {start}, its gap on the record "
          f"grid {gap:.2f} dB")

if __name__ == "__main__":
    main()
