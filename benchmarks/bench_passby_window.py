"""The track window against the full track for the whole tram: every peak, the sleeper forces, the cost.

The whole tram (3 bogies, 6 contact wheels) at 8.3 m/s over the 1 mm x 5 mm
step (``passby_cases.WHOLE_TRAM``), solved on the full track and with the
track window (W = 6 m, ``--window``), each with the impact reach
``simulation.track_window_impact_m`` given by ``--impact-reach`` (default:
the setting's default; 0: the window alone, as before the reach).  Prints
each body's acceleration peak and each contact-force peak of the window
against the full track, the sleeper forces' RMS difference (all sleepers and
times, over the RMS of the full track's) and the CPU s per simulated s.

    python benchmarks/bench_passby_window.py [--window 6] [--impact-reach 14 0]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from passby_cases import WHOLE_TRAM  # noqa: E402

from urva_exudyn.passby import simulate  # noqa: E402
from urva_exudyn.passby_plan import PassBySettings  # noqa: E402
from urva_exudyn.scenario import load_scenario  # noqa: E402


def differences(full, windowed) -> tuple[dict, float]:
    """(relative peak differences by name, sleeper-force RMS difference over the full track's RMS)."""
    peaks = {}
    for name, body in full.bodies.items():
        a = np.abs(body.acceleration_m_s2).max()
        peaks[f"{name} acceleration"] = np.abs(windowed.bodies[name].acceleration_m_s2).max() / a - 1
    for a, b in zip(full.wheels, windowed.wheels):
        peaks[f"{a.name} contact force"] = b.force_n.max() / a.force_n.max() - 1
    peaks["sleeper force"] = windowed.sleeper_force_n.max() / full.sleeper_force_n.max() - 1
    error = windowed.sleeper_force_n - full.sleeper_force_n
    return peaks, float(np.sqrt(np.mean(error ** 2)) / np.sqrt(np.mean(full.sleeper_force_n ** 2)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--window", type=float, default=6.0)
    parser.add_argument("--impact-reach", type=float, nargs="*", default=[PassBySettings().track_window_impact_m])
    args = parser.parse_args()
    full = simulate(load_scenario(None, WHOLE_TRAM))
    rate = full.cpu_time_s / full.time_s[-1]
    print(f"full track: {full.info['sleepers']} sleepers, {full.time_s[-1]:.2f} s, {rate:.2f} CPU s per simulated s")
    for reach in args.impact_reach:
        windowed = simulate(load_scenario(None, WHOLE_TRAM + [f"simulation.track_window_m={args.window}",
                                                              f"simulation.track_window_impact_m={reach}"]))
        peaks, rms = differences(full, windowed)
        window = windowed.info["track_window"]
        worst = max(peaks, key=lambda k: abs(peaks[k]))
        print()
        print(f"window {args.window:g} m, impact reach {reach:g} m: {window['chunks']} chunks, at most "
              f"{window['largest_window_sleepers']} sleepers, "
              f"{windowed.cpu_time_s / windowed.time_s[-1]:.2f} CPU s per simulated s")
        print("| peak | window against full track |")
        print("| --- | ---: |")
        for name, difference in peaks.items():
            print(f"| {name} | {100 * difference:+.3f} % |")
        print(f"worst peak: {worst} {100 * peaks[worst]:+.3f} % (limit 0.5 %); sleeper forces {100 * rms:.3f} % RMS "
              "(limit 1 %)")


if __name__ == "__main__":
    main()
