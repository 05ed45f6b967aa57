"""Cost of the track models: the finite Exudyn track and the infinite periodic one, both rail theories.

Baseline: the paper's model, the Euler-Bernoulli Haeren track of 80 sleepers (2 elements per bay) built
and linearised in Exudyn, its receptance at 400 frequencies (20 Hz - 3 kHz) above a sleeper.  Each case
is timed three times in this process; the table gives the median wall time and the ratio to the baseline,
and the largest level difference between the Exudyn and the periodic receptance (20 Hz - 3 kHz, above a
sleeper, with absorbing ends of 12 m).

    python benchmarks/bench_track_models.py
"""
from __future__ import annotations

import dataclasses
import statistics
import time

import numpy as np

from urva_exudyn.builtin import builtin_path
from urva_exudyn.track_decay import track_decay_rate
from urva_exudyn.track_receptance import linearise_track, receptance
from urva_exudyn.receptance_periodic import periodic_receptance
from urva_exudyn.track import Rail, load_track

FREQUENCIES = np.geomspace(20, 3000, 400)


def median_time(work, repeats: int = 3):
    times, result = [], None
    for _ in range(repeats):
        started = time.perf_counter()
        result = work()
        times.append(time.perf_counter() - started)
    return statistics.median(times), result


def main() -> None:
    haeren = load_track(builtin_path("haeren_track.toml"))
    section = {k: getattr(haeren.rail, k) for k in ("youngs_modulus_pa", "second_moment_m4", "area_m2",
                                                     "density_kg_m3")}
    timoshenko = dataclasses.replace(haeren, rail=Rail(**section, theory="timoshenko", shear_modulus_pa=8.1e10,
                                                       shear_coefficient=0.4))
    thompson = load_track(builtin_path("thompson_standard_track.toml"))

    def exudyn(track, per_bay, absorbing=0.0):
        linear = linearise_track(dataclasses.replace(track, elements_per_bay=per_bay).with_sleeper_count(80),
                                 absorbing_ends_m=absorbing)
        return receptance(linear, FREQUENCIES, "sleeper").value_m_per_n

    cases = [
        ("Exudyn, Euler-Bernoulli, 2 el./bay (baseline)", lambda: exudyn(haeren, 2), haeren),
        ("Exudyn, Euler-Bernoulli, 4 el./bay, absorbing ends", lambda: exudyn(haeren, 4, 12.0), haeren),
        ("Exudyn, Timoshenko, 8 el./bay, absorbing ends", lambda: exudyn(timoshenko, 8, 12.0), timoshenko),
        ("periodic, Euler-Bernoulli", lambda: periodic_receptance(haeren, FREQUENCIES).value_m_per_n, haeren),
        ("periodic, Timoshenko", lambda: periodic_receptance(timoshenko, FREQUENCIES).value_m_per_n, timoshenko),
        ("periodic, Thompson standard track (Timoshenko, loss factors)",
         lambda: periodic_receptance(thompson, FREQUENCIES).value_m_per_n, thompson),
    ]
    rows, baseline = [], None
    for name, work, track in cases:
        seconds, values = median_time(work)
        baseline = baseline or seconds
        reference = periodic_receptance(track, FREQUENCIES).value_m_per_n
        rows.append((name, seconds, seconds / baseline, np.max(np.abs(20 * np.log10(np.abs(values / reference))))))
    for name, work in (("decay rate, periodic, Thompson (16 bands)",
                        lambda: track_decay_rate(thompson, method="periodic")),
                       ("decay rate, Exudyn, Thompson (16 bands)", lambda: track_decay_rate(thompson))):
        seconds, _ = median_time(work, repeats=1 if "Exudyn" in name else 3)
        rows.append((name, seconds, seconds / baseline, float("nan")))
    print(f"{'case':62s} {'median s':>9s} {'ratio':>7s} {'max |dB| vs periodic':>21s}")
    for name, seconds, ratio, error in rows:
        print(f"{name:62s} {seconds:9.2f} {ratio:7.2f} {error:21.2f}")


if __name__ == "__main__":
    main()
