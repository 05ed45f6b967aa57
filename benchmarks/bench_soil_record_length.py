"""How long a pass-by record the soil stage needs for a frequency limit f_max (the basis of
``urva_exudyn.job.check_record_length``, which asks for T f_max >= 10).

One pass-by of the default scenario (leading wheel at the step after 0.3 m) is simulated for
2.5 s.  Its first T seconds are handed to the soil stage as a record of their own, and the ground
velocity at 2 m and 8 m is compared, on those T seconds, with that of the 2.5 s record: the
difference is what the padding after the shorter record (held, ramped to zero) puts in place of the
pass-by's own continuation.  Printed: the largest difference relative to the peak, per receiver.

Run:  .venv/bin/python benchmarks/bench_soil_record_length.py
"""
from __future__ import annotations

import dataclasses

import numpy as np

from urva_exudyn.job import ground_motion
from urva_exudyn.scenario import load_scenario
from urva_exudyn.passby import simulate

BASE = {"simulation.settle_distance_m": 0.3}
LONG_S = 2.5   # ten periods of the lowest limit: the reference passes the check itself
RECORDS_S = (0.09, 0.3)
LIMITS_HZ = (5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0)


def main() -> None:
    long = simulate(load_scenario(None, {**BASE, "simulation.duration_s": LONG_S}))
    print(f"default scenario, one {LONG_S} s pass-by; ground velocity on the first T s: T-second record "
          f"against the {LONG_S} s one")
    print("| T (s) | f_max (Hz) | T f_max | max error / peak, 2 m | 8 m |")
    print("| --- | --- | --- | --- | --- |")
    for duration in RECORDS_S:
        n = int(round(duration / long.time_step_s)) + 1
        short = dataclasses.replace(long, time_s=long.time_s[:n], sleeper_force_n=long.sleeper_force_n[:, :n])
        for limit in LIMITS_HZ:
            scenario = load_scenario(None, {**BASE, "soil_model.frequency_max_hz": limit})
            reference = ground_motion(scenario, long).velocity_m_s[:, :n]   # T f_max >= 12.5
            got = _unchecked_ground_motion(scenario, short).velocity_m_s
            error = np.max(np.abs(got - reference), axis=1) / np.max(np.abs(reference), axis=1)
            print(f"| {duration:g} | {limit:g} | {duration * limit:.2f} | {error[0]:.3f} | {error[1]:.3f} |")


def _unchecked_ground_motion(scenario, passby):
    """``ground_motion`` without the record-length check (this benchmark measures what it guards)."""
    import urva_exudyn.job as run_module
    check, run_module.check_record_length = run_module.check_record_length, lambda *args: None
    try:
        return ground_motion(scenario, passby)
    finally:
        run_module.check_record_length = check


if __name__ == "__main__":
    main()
