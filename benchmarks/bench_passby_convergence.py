"""What each solver setting of the pass-by costs in accuracy: peaks and sleeper forces against a fine reference.

Reference: the default scenario (settle 8 m, about 15 m of travel), dt = 1e-5 s
throughout, Newton to 1e-3 N, on the full track.  Each row changes one
setting from the defaults (dt = 2e-5 s at the impacts, 1e-4 s elsewhere,
Newton to 1 N, full track) and gives the largest relative difference of the
peaks (every body's acceleration, every contact force, the sleeper force),
the sleeper forces' RMS difference (all sleepers and times, over the RMS of
the reference's) and the CPU time per simulated second (this run).

    python benchmarks/bench_passby_convergence.py
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from urva_exudyn.passby import simulate  # noqa: E402
from urva_exudyn.scenario import load_scenario  # noqa: E402

BASE = ["simulation.settle_distance_m=8"]
REFERENCE = BASE + ["simulation.time_step_s=1e-5", "simulation.coarse_time_step_s=0",
                    "simulation.newton_absolute_tolerance_n=1e-3"]
ROWS = [
    ("defaults (dt 2e-5 s at the impacts, 1e-4 s elsewhere, Newton 1 N)", []),
    ("dt 2e-5 s throughout", ["simulation.coarse_time_step_s=0"]),
    ("dt 4e-5 s at the impacts", ["simulation.time_step_s=4e-5"]),
    ("coarse step 2e-4 s", ["simulation.coarse_time_step_s=2e-4"]),
    ("Newton tolerance 10 N", ["simulation.newton_absolute_tolerance_n=10"]),
    ("spectral radius 0.6", ["simulation.spectral_radius=0.6"]),
    ("track window 5 m", ["simulation.track_window_m=5"]),
    ("track window 6 m", ["simulation.track_window_m=6"]),
    ("track window 8 m", ["simulation.track_window_m=8"]),
]


def peaks(passby) -> dict:
    out = {f"{name} acceleration": np.abs(s.acceleration_m_s2).max() for name, s in passby.bodies.items()}
    out.update({f"{w.name} contact force": w.force_n.max() for w in passby.wheels})
    out["sleeper force"] = passby.sleeper_force_n.max()
    return out


def main() -> None:
    reference = simulate(load_scenario(None, REFERENCE))
    ref_peaks = peaks(reference)
    print(f"reference: dt 1e-5 s throughout, Newton 1e-3 N, full track ({reference.info['sleepers']} sleepers, "
          f"{reference.speed_m_s * reference.time_s[-1]:.1f} m of travel)")
    print()
    print("| setting | worst peak difference | where | sleeper forces, RMS difference | CPU s per simulated s |")
    print("| --- | ---: | --- | ---: | ---: |")
    for name, overrides in ROWS:
        passby = simulate(load_scenario(None, BASE + overrides))
        differences = {k: v / ref_peaks[k] - 1 for k, v in peaks(passby).items()}
        worst = max(differences, key=lambda k: abs(differences[k]))
        t = reference.time_s
        forces = np.array([np.interp(t, passby.time_s, f) for f in passby.sleeper_force_n])
        rms = np.sqrt(np.mean((forces - reference.sleeper_force_n) ** 2)) / np.sqrt(
            np.mean(reference.sleeper_force_n ** 2))
        print(f"| {name} | {100 * differences[worst]:+.3f} % | {worst} | {100 * rms:.3f} % | "
              f"{passby.cpu_time_s / passby.time_s[-1]:.2f} |")


if __name__ == "__main__":
    main()
