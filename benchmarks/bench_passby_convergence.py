"""What each solver setting of the pass-by costs in accuracy: peaks and sleeper forces against a fine reference.

Reference: the default scenario (settle 8 m, about 15 m of travel), dt = 1e-5 s
throughout, Newton to 1e-3 N, on the full track.  Each row changes one
setting from the defaults (dt = 2e-5 s at the impacts, the coarse step
"auto" elsewhere: 1e-4 s here, Newton to 1 N, full track) and gives the largest relative difference of the
peaks (every body's acceleration, every contact force, the sleeper force),
the sleeper forces' RMS difference (all sleepers and times, over the RMS of
the reference's) and the CPU time per simulated second (this run).

The rows with "auto" are ``simulation.coarse_time_step_s = "auto"`` (the
default, :func:`urva_exudyn.passby_plan.auto_coarse_time_step`); the soil's
upper frequency changes the pass-by only through that step.  After the table, each
auto row against the fine step throughout (2e-5 s), directly.

    python benchmarks/bench_passby_convergence.py [--only auto]
"""
from __future__ import annotations

import argparse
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
    ("defaults (dt 2e-5 s at the impacts, coarse step auto: 1e-4 s elsewhere, Newton 1 N)", []),
    ("dt 2e-5 s throughout", ["simulation.coarse_time_step_s=0"]),
    ("dt 4e-5 s at the impacts", ["simulation.time_step_s=4e-5"]),
    ("coarse step 2e-4 s", ["simulation.coarse_time_step_s=2e-4"]),
    ("coarse step auto, soil 250 Hz (supports' 347 Hz: 1.4e-4 s)",
     ["simulation.coarse_time_step_s=auto", "soil_model.frequency_max_hz=250"]),
    ("coarse step auto, soil 1000 Hz (4e-5 s)",
     ["simulation.coarse_time_step_s=auto", "soil_model.frequency_max_hz=1000"]),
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


def differences(passby, reference, ref_peaks: dict) -> tuple:
    """(relative peak differences by name, sleeper-force RMS difference over the reference's RMS)."""
    out = {k: v / ref_peaks[k] - 1 for k, v in peaks(passby).items()}
    t = reference.time_s
    forces = np.array([np.interp(t, passby.time_s, f) for f in passby.sleeper_force_n])
    rms = np.sqrt(np.mean((forces - reference.sleeper_force_n) ** 2)) / np.sqrt(
        np.mean(reference.sleeper_force_n ** 2))
    return out, float(rms)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="run only the rows whose name holds this text (and the fine-throughout row)")
    args = parser.parse_args()
    rows = [r for r in ROWS if args.only is None or args.only in r[0] or r[0] == "dt 2e-5 s throughout"]
    reference = simulate(load_scenario(None, REFERENCE))
    ref_peaks = peaks(reference)
    print(f"reference: dt 1e-5 s throughout, Newton 1e-3 N, full track ({reference.info['sleepers']} sleepers, "
          f"{reference.speed_m_s * reference.time_s[-1]:.1f} m of travel)")
    print()
    print("| setting | worst peak difference | where | sleeper forces, RMS difference | CPU s per simulated s |")
    print("| --- | ---: | --- | ---: | ---: |")
    results = {}
    for name, overrides in rows:
        passby = simulate(load_scenario(None, BASE + overrides))
        results[name] = passby
        diff, rms = differences(passby, reference, ref_peaks)
        worst = max(diff, key=lambda k: abs(diff[k]))
        print(f"| {name} | {100 * diff[worst]:+.3f} % | {worst} | {100 * rms:.3f} % | "
              f"{passby.cpu_time_s / passby.time_s[-1]:.2f} |")
    fine = results.get("dt 2e-5 s throughout")
    if fine is not None:
        print()
        print("| auto against dt 2e-5 s throughout | coarse step s | worst peak difference | where | "
              "sleeper forces, RMS difference | CPU time ratio |")
        print("| --- | ---: | ---: | --- | ---: | ---: |")
        for name, passby in results.items():
            if "auto" not in name:
                continue
            diff, rms = differences(passby, fine, peaks(fine))
            worst = max(diff, key=lambda k: abs(diff[k]))
            step = passby.info["coarse_time_step_auto"]["coarse_time_step_s"]
            print(f"| {name} | {step if step is None else f'{step:.3g}'} | {100 * diff[worst]:+.4f} % | {worst} | "
                  f"{100 * rms:.4f} % | {passby.cpu_time_s / fine.cpu_time_s:.2f} |")


if __name__ == "__main__":
    main()
