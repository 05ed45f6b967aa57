"""Worker processes with one BLAS thread each against OpenBLAS's default (one thread per core in every
process), measured in the same run on the same tasks, two local workers (``urva_exudyn.processes``):

(a) linear algebra: the inverse of a 1200 x 1200 matrix, the kind of work the soil's coupled
    foundations and the roughness estimate do;
(b) the worker task of a diagnosis: a pass-by of the short scenario (the leading wheel over the step,
    0.09 s) and its ground motion at 2 m and 8 m.

Each configuration runs the same tasks on a fresh pool (the default is obtained by setting
``OPENBLAS_NUM_THREADS`` to the number of cores in this process's environment, which the workers then
inherit); the table gives the median task wall time, the total, and the ratio to the default.

Run:  .venv/bin/python benchmarks/bench_worker_threads.py [--tasks 8] [--repeat 2]
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from urva_exudyn.processes import WORKER_THREADS, ProcessPool

SHORT = {"simulation.settle_distance_m": 0.3, "simulation.duration_s": 0.09}


def timed_inverse(matrix: np.ndarray) -> float:
    """Wall time of inverting ``matrix`` three times, s."""
    started = time.perf_counter()
    for _ in range(3):
        np.linalg.inv(matrix)
    return time.perf_counter() - started


def timed_passby(seed: int) -> float:
    """Wall time of a short pass-by and its ground motion at 2 m and 8 m, s."""
    from urva_exudyn.job import ground_motion
    from urva_exudyn.passby import simulate
    from urva_exudyn.scenario import load_scenario
    started = time.perf_counter()
    scenario = load_scenario(None, {**SHORT, "conditions.speed_m_s": 5.0 + 0.1 * seed})
    passby = simulate(scenario)
    x = scenario.conditions.step_position_m
    ground_motion(scenario, passby, receivers_xy_m=np.array([[x, 2.0], [x, 8.0]]))
    return time.perf_counter() - started


def run(function, tasks, threads: str | None) -> tuple[list[float], float]:
    """Task wall times and the total, with the workers' BLAS threads left to ``threads`` (None: the
    pool's own setting)."""
    saved = {name: os.environ.get(name) for name in WORKER_THREADS}
    if threads is not None:
        os.environ.update({name: threads for name in WORKER_THREADS})
    times = [0.0] * len(tasks)
    started = time.perf_counter()
    try:
        with ProcessPool(2) as pool:
            pool.run(function, tasks, lambda i, out: times.__setitem__(i, out.value if out.ok else float("nan")))
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
    return times, time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=8)
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    cores = str(os.cpu_count() or 1)
    rng = np.random.default_rng(0)
    matrix = rng.normal(size=(1200, 1200)) + 1200 * np.eye(1200)
    cases = {"(a) inverse 1200 x 1200": (timed_inverse, [(matrix,)] * args.tasks),
             "(b) short pass-by + ground": (timed_passby, [(k,) for k in range(args.tasks)])}
    print(f"{cores} cores, 2 workers, {args.tasks} tasks, best of {args.repeat}")
    print("| tasks | BLAS threads per worker | median task (s) | total (s) | total / default |")
    print("| --- | --- | ---: | ---: | ---: |")
    for label, (function, tasks) in cases.items():
        rows = {}
        for name, threads in ((f"{cores} (OpenBLAS default)", cores), ("1 (the pool's)", None)):
            best = min((run(function, tasks, threads) for _ in range(args.repeat)), key=lambda r: r[1])
            rows[name] = best
        default_total = next(iter(rows.values()))[1]
        for name, (times, total) in rows.items():
            print(f"| {label} | {name} | {statistics.median(times):.3f} | {total:.2f} | {total / default_total:.2f} |")


if __name__ == "__main__":
    main()
