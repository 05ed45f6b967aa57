"""The long runs: a 100 m rough-rail pass-by at 8.3 m/s (track window, output rate), CPU time and peak memory.

The rail is 10 dB above the ISO 3095 limit spectrum over the whole run (no
step); the fine step throughout (the wheels meet roughness everywhere), the
track window of 6 m, signals stored at 10 kHz.  Prints CPU s per simulated s,
us per step and the peak resident memory of this process.

    python benchmarks/bench_passby_long.py [--length 100]
"""
from __future__ import annotations

import argparse
import resource
import tempfile
from pathlib import Path

from urva_exudyn.passby import simulate
from urva_exudyn.scenario import load_scenario

MODELS = Path(__file__).resolve().parents[1] / "models"


def rough_scenario(folder: Path, length_m: float, extra: list[str]):
    """The default scenario without its step, on a rough rail, the record ``length_m`` of travel at 8.3 m/s."""
    text = (MODELS / "haeren_t2000.toml").read_text()
    for part in ("haeren_track.toml", "t2000_bogie.toml", "haeren_soil.toml"):
        text = text.replace(f'"{part}"', f'"{MODELS / part}"')
    path = folder / "rough.toml"
    path.write_text(text + f"""
[[irregularity]]
kind = "roughness_spectrum"
spectrum = "iso3095_2013"
level_offset_db = 10.0
seed = 2
x_start_m = -{length_m + 10.0}
x_end_m = {length_m + 10.0}
contact_filter_radius_m = 0.0055
""")
    return load_scenario(str(path), ["conditions.speed_m_s=8.3", "conditions.step_height_m=0",
                                     f"simulation.duration_s={length_m / 8.3}", *extra])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--length", type=float, default=100.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        scenario = rough_scenario(Path(folder), args.length, ["simulation.track_window_m=6",
                                                               "simulation.output_rate_hz=10000"])
        passby = simulate(scenario)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    window = passby.info.get("track_window", {})
    print("| case | travel m | sleepers | at most in window | steps | CPU s per simulated s | us per step | "
          "peak RSS MiB |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    print(f"| rough rail, 8.3 m/s, window 6 m, 10 kHz output | {passby.speed_m_s * passby.time_s[-1]:.1f} | "
          f"{passby.info['sleepers']} | {window.get('largest_window_sleepers', '-')} | {passby.info['steps']} | "
          f"{passby.cpu_time_s / passby.time_s[-1]:.2f} | {1e6 * passby.cpu_time_s / passby.info['steps']:.0f} | "
          f"{peak:.0f} |")


if __name__ == "__main__":
    main()
