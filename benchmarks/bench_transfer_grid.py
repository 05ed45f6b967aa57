"""The soil's transfer on its impulse response's grid against the record's grid
(``urva_exudyn.soil.propagate``, ``transfer_grid="response"`` and ``"record"``), measured in the same run.

A whole-pass-by force record (a wheel load moving at 6 m/s over a run of sleepers 0.6 m apart, with an
impact near the middle, 1 % noise, the static load), 0.1 ms steps, receivers at 2 m and 8 m from the
track beside the impact and at 20 m down the track; two grounds: a homogeneous soil with the paper's
Green's function (Cs 120 m/s, Q 12.5) and the same soil under a 0.9 m layer at 75 m/s (the layered
Green's function).  The table gives the median wall time of each grid (fresh caches each time), their
ratio, the FFT lengths, and the relative RMS difference of the velocity at each receiver.

Run:  .venv/bin/python benchmarks/bench_transfer_grid.py [--record-s 4] [--sleepers 60] [--repeat 1]
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from urva_exudyn.soil import ground_model, soil_from_speeds
from urva_exudyn.soil.layered import one_layer_profile
from urva_exudyn.soil.layered_green import TABLES
from urva_exudyn.soil.propagate import TAIL_S, TRANSFERS, propagate, response_samples

RECEIVERS = np.array([[12.0, 2.0], [12.0, 8.0], [32.0, 4.0]])


def forces(time_s: np.ndarray, sleeper_x: np.ndarray, speed_m_s: float = 6.0) -> np.ndarray:
    """Sleeper forces (N, down) of a passing wheel with an impact at 12 m, plus 1 % noise."""
    rng = np.random.default_rng(1)
    arrival = 0.1 + sleeper_x[:, None] / speed_m_s
    load = 4e4 * np.exp(-((time_s[None] - arrival) / 0.08) ** 2)
    impact = (2e3 * np.exp(-((time_s[None] - 0.1 - 12.0 / speed_m_s) / 0.002) ** 2)
              * np.exp(-(sleeper_x[:, None] - 12.0) ** 2))
    return 1e4 + load + impact + 400.0 * rng.standard_normal(load.shape)


def timed(time_s, force, sleeper_x, model, grid):
    TRANSFERS.clear()
    TABLES.clear()
    started = time.perf_counter()
    motion = propagate(time_s, force, sleeper_x, model, RECEIVERS, sleeper_width_m=0.26, sleeper_length_m=2.5,
                       transfer_grid=grid)
    return time.perf_counter() - started, motion


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--record-s", type=float, default=4.0)
    parser.add_argument("--sleepers", type=int, default=60)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    dt = 1e-4
    time_s = np.arange(int(round(args.record_s / dt))) * dt
    sleeper_x = np.arange(args.sleepers) * 0.6
    force = forces(time_s, sleeper_x)
    soil = soil_from_speeds(1800.0, 240.0, 120.0, loss_factor=0.08)
    grounds = {"paper's law": ground_model(soil, "paper"),
               "0.9 m layer at 75 m/s": ground_model(one_layer_profile(soil, 0.9, 75.0, 12.5))}
    print(f"{args.record_s:g} s record, {args.sleepers} sleepers, median of {args.repeat}")
    print(f"{'ground':24s} {'record s':>9s} {'response s':>10s} {'ratio':>6s} {'n_fft':>7s} {'n_resp':>7s}"
          "   velocity difference at 2 m / 8 m / 20 m")
    for name, model in grounds.items():
        runs = {grid: [timed(time_s, force, sleeper_x, model, grid) for _ in range(args.repeat)]
                for grid in ("record", "response")}
        median = {grid: statistics.median(t for t, _ in r) for grid, r in runs.items()}
        exact, fast = runs["record"][0][1], runs["response"][0][1]
        error = np.sqrt(np.mean((fast.velocity_m_s - exact.velocity_m_s) ** 2, axis=1)
                        / np.mean(exact.velocity_m_s ** 2, axis=1))
        r_max = (np.max(np.hypot(RECEIVERS[:, None, 0] - sleeper_x[None, :], RECEIVERS[:, None, 1]))
                 + 0.5 * np.hypot(0.26, 2.5))
        n_response = response_samples(r_max / model.slowest_speed_m_s + TAIL_S, dt)
        print(f"{name:24s} {median['record']:9.1f} {median['response']:10.1f} "
              f"{median['response'] / median['record']:6.2f} {exact.n_fft:7d} {n_response:7d}   "
              + " / ".join(f"{100 * e:.2f} %" for e in error))


if __name__ == "__main__":
    main()
