"""Speed of the reference pass-by: the project's Exudyn solver against a plain numpy baseline.

The project's default solve takes fine steps (2e-5 s) only from 2 ms before
each wheel's encounter with the step to 20 ms after its departure, and 1e-4 s
elsewhere (``simulation.coarse_time_step_s``); the baseline and the second
project row take 2e-5 s throughout.  The peaks compared are those of the
default solve against the baseline.

Reference case: the default scenario (Haeren track, T2000 bogie, 1 mm x 5 mm
step, 10 m/s, dt = 2e-5 s), about 1 s of travel.  Both solvers run in this
process, one after the other, ``--repeat`` times; the table gives the median
CPU seconds per simulated second, their ratio, and the agreement of the peak
values (they must agree within 0.5 %).

    python benchmarks/bench_passby.py [--repeat 3]
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baseline_passby import baseline_passby  # noqa: E402

from urva_exudyn.scenario import load_scenario  # noqa: E402
from urva_exudyn.passby import simulate  # noqa: E402

REFERENCE = ["simulation.settle_distance_m=4.0", "simulation.decay_time_s=0.4"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    scenario = load_scenario(None, REFERENCE)
    all_fine = load_scenario(None, REFERENCE + ["simulation.coarse_time_step_s=0"])
    project, project_fine, baseline = [], [], []
    for _ in range(args.repeat):
        passby = simulate(scenario)
        project.append(passby.cpu_time_s / passby.time_s[-1])
        fine = simulate(all_fine)
        project_fine.append(fine.cpu_time_s / fine.time_s[-1])
        base = baseline_passby(scenario)
        baseline.append(base.cpu_time_s / base.time_s[-1])
    ours = statistics.median(project)
    ours_fine = statistics.median(project_fine)
    theirs = statistics.median(baseline)
    peaks = {
        "motor-wheel acceleration peak (m/s^2)": (np.max(np.abs(passby.bodies["motor_wheel"].acceleration_m_s2)),
                                                   np.max(np.abs(base.motor_acceleration_m_s2))),
        "tyre contact force peak (N)": (passby.wheel("tyre").force_n.max(), base.contact_force_n[0].max()),
        "driving-wheel contact force peak (N)": (passby.wheel("driving_wheel").force_n.max(),
                                                 base.contact_force_n[1].max()),
    }
    print(f"reference pass-by: {passby.time_s[-1]:.3f} s simulated, dt = {passby.time_step_s:g} s, "
          f"{passby.info['sleepers']} sleepers, {passby.info['coordinates']} Exudyn coordinates, "
          f"{passby.info['steps']} steps (all-fine: {fine.info['steps']}), median of {args.repeat}; "
          "CPU time from the static solve to the end of the record, the same span for both solvers")
    print()
    print("| solver | CPU s per simulated s | ratio to baseline |")
    print("| --- | ---: | ---: |")
    print(f"| urva-exudyn simulate, default (dt 2e-5 s at the impacts, 1e-4 s elsewhere) | {ours:.2f} | "
          f"{ours / theirs:.2f} |")
    print(f"| urva-exudyn simulate, dt 2e-5 s throughout | {ours_fine:.2f} | {ours_fine / theirs:.2f} |")
    print(f"| numpy/scipy generalized-alpha baseline | {theirs:.2f} | 1.00 |")
    print()
    print("| peak | urva-exudyn | baseline | difference |")
    print("| --- | ---: | ---: | ---: |")
    worst = 0.0
    for name, (a, b) in peaks.items():
        diff = a / b - 1
        worst = max(worst, abs(diff))
        print(f"| {name} | {a:.5g} | {b:.5g} | {100 * diff:+.3f} % |")
    print()
    print(f"peak agreement: {'OK' if worst < 0.005 else 'FAILS'} (worst {100 * worst:.3f} %, limit 0.5 %)")
    print(f"speed target (urva-exudyn at most as slow as the baseline): {'met' if ours <= theirs else 'NOT met'}")


if __name__ == "__main__":
    main()
