"""Speed of the pass-by: the project's Exudyn solver beside a plain numpy baseline, and its cost with the track.

Rows, each timed in this process (CPU seconds from the static solve to the
end of the record, ``PassBy.cpu_time_s``, median of ``--repeat``); the peak
memory is that of a separate process running the case once (its peak
resident set, Exudyn's C++ memory and the imports included):

1. the all-fine reference pass-by (default scenario, 1 mm x 5 mm step,
   10 m/s, dt = 2e-5 s throughout) for urva-exudyn and for the numpy/scipy
   generalized-alpha baseline (``baseline_passby.py``), with the agreement of
   their peaks; and the floor of the project's route, Exudyn integrating the
   same track alone with the same steps, without vehicle or contact
   (:func:`track_alone`);
2. the cost against the track length, 15 to 160 sleepers (longer settle
   distances), with the default steps, on the full track and with the track
   window (``simulation.track_window_m = 6``);
3. the whole tram (3 bogies) at 8.3 m/s with the window.

    python benchmarks/bench_passby.py [--repeat 1] [--sleepers 15 20 41 80 160] [--skip-full-above 41]
"""
from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baseline_passby import baseline_passby  # noqa: E402
from passby_cases import REFERENCE_ALL_FINE, SCALING_SETTLE_M, WHOLE_TRAM, WINDOW  # noqa: E402

from urva_exudyn.passby import simulate  # noqa: E402
from urva_exudyn.scenario import load_scenario  # noqa: E402


def measured(function, overrides: list[str], repeat: int):
    """(result of the last run, median CPU s per simulated s, median us per step, peak RSS MiB of a separate run)."""
    scenario = load_scenario(None, overrides)
    rates, per_step = [], []
    for _ in range(repeat):
        result = function(scenario)
        steps = result.info["steps"] if hasattr(result, "info") else len(result.time_s) - 1
        rates.append(result.cpu_time_s / result.time_s[-1])
        per_step.append(1e6 * result.cpu_time_s / steps)
    return result, statistics.median(rates), statistics.median(per_step), peak_memory_mib(function, overrides)


def track_alone(scenario):
    """The floor of this route: Exudyn integrating the reference pass-by's track alone, no contact.

    The same ANCF track (``build_track``, same supports and dampers) and the
    same generalized-alpha settings, time step and number of steps as the
    pass-by, with a ballast force sensor per support as there; each contact
    wheel's static load is a constant coordinate load on the rail node nearest
    to its start, and there is neither vehicle nor Python callback.  Any contact
    implementation on this route costs at least this per step.

    Returns
    -------
    types.SimpleNamespace
        ``cpu_time_s`` (of ``SolveDynamic``), ``time_s`` (start and end) and ``info["steps"]``.
    """
    import time
    import types

    import exudyn as exu
    from exudyn.itemInterface import LoadCoordinate, MarkerNodeCoordinate, SensorObject

    from urva_exudyn.passby import dynamic_settings
    from urva_exudyn.passby_plan import plan_of_scenario, resolve_coarse_time_step
    from urva_exudyn.track import build_track, new_system
    from urva_exudyn.vehicle import static_solution

    settings = resolve_coarse_time_step(scenario.simulation, scenario.track, scenario.soil_model.frequency_max_hz)
    geometry, vehicle, _, _ = plan_of_scenario(scenario, settings, None, None)
    container, mbs = new_system()
    model = build_track(mbs, geometry.track, loss_factor_frequency_hz=settings.loss_factor_frequency_hz)
    loads = static_solution(vehicle).loads_n
    for body in vehicle.contact_bodies:
        node = int(np.argmin(np.abs(model.node_x_m - (geometry.x_reference_start_m + body.x_m))))
        marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=model.rail_nodes[node], coordinate=1))
        mbs.AddLoad(LoadCoordinate(markerNumber=marker, load=-loads[body.name]))
    for b in model.ballast_connectors:
        if b is not None:
            mbs.AddSensor(SensorObject(objectNumber=b, storeInternal=True, writeToFile=False,
                                       outputVariableType=exu.OutputVariableType.Force))
    mbs.Assemble()
    run = dynamic_settings(geometry.end_time_s, settings.time_step_s)
    started = time.process_time()
    mbs.SolveDynamic(run)
    cpu = time.process_time() - started
    return types.SimpleNamespace(cpu_time_s=cpu, time_s=np.array([0.0, run.timeIntegration.endTime]),
                                 info={"steps": int(run.timeIntegration.numberOfSteps)})


def peak_memory_mib(function, overrides: list[str]) -> float:
    """Peak resident memory (MiB) of a child process that imports the package and runs the case once."""
    child = subprocess.run([sys.executable, __file__, "--memory-of", function.__name__, json.dumps(overrides)],
                           capture_output=True, text=True, check=True)
    return float(child.stdout.strip().splitlines()[-1])


def _memory_child(name: str, overrides: list[str]) -> None:
    function = {"simulate": simulate, "baseline_passby": baseline_passby, "track_alone": track_alone}[name]
    function(load_scenario(None, overrides))
    # VmHWM, not ru_maxrss: Linux keeps ru_maxrss across fork and exec, so a child would report its parent's peak
    status = Path("/proc/self/status")
    if status.exists():
        for line in status.read_text().splitlines():
            if line.startswith("VmHWM:"):
                print(float(line.split()[1]) / 1024)
                return
    print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)


def row(name, sleepers, steps, rate, per_step, peak, extra="") -> str:
    return f"| {name} | {sleepers} | {steps} | {rate:.2f} | {per_step:.0f} | {peak:.0f} | {extra} |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--sleepers", type=int, nargs="*", default=sorted(SCALING_SETTLE_M))
    parser.add_argument("--skip-full-above", type=int, default=80,
                        help="solve the full track only up to this many sleepers (the window always)")
    parser.add_argument("--no-tram", action="store_true")
    parser.add_argument("--memory-of", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.memory_of:
        _memory_child(args.memory_of[0], json.loads(args.memory_of[1]))
        return
    print("| case | sleepers | steps | CPU s per simulated s | us per step | peak RSS MiB | note |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | --- |")

    ours, ours_rate, ours_step, ours_peak = measured(simulate, REFERENCE_ALL_FINE, args.repeat)
    base, base_rate, base_step, base_peak = measured(baseline_passby, REFERENCE_ALL_FINE, args.repeat)
    print(row("reference, all fine: urva-exudyn", ours.info["sleepers"], ours.info["steps"], ours_rate, ours_step,
              ours_peak, f"ratio to baseline {ours_rate / base_rate:.2f}"))
    print(row("reference, all fine: numpy baseline", ours.info["sleepers"], len(base.time_s) - 1, base_rate,
              base_step, base_peak, "1.00"))
    floor, floor_rate, floor_step, floor_peak = measured(track_alone, REFERENCE_ALL_FINE, args.repeat)
    print(row("reference, all fine: Exudyn track alone, no contact (floor)", ours.info["sleepers"],
              floor.info["steps"], floor_rate, floor_step, floor_peak, f"ratio to baseline {floor_rate / base_rate:.2f}"))
    worst = max(abs(np.max(np.abs(ours.bodies["motor_wheel"].acceleration_m_s2))
                    / np.max(np.abs(base.motor_acceleration_m_s2)) - 1),
                abs(ours.wheel("tyre").force_n.max() / base.contact_force_n[0].max() - 1),
                abs(ours.wheel("driving_wheel").force_n.max() / base.contact_force_n[1].max() - 1))

    per_step = {}
    for sleepers in args.sleepers:
        settle = SCALING_SETTLE_M.get(sleepers)
        if settle is None:
            continue
        case = [f"simulation.settle_distance_m={settle}"]
        if sleepers <= args.skip_full_above:
            full, rate, step, peak = measured(simulate, case, args.repeat)
            print(row("default steps, full track", full.info["sleepers"], full.info["steps"], rate, step, peak))
        win, rate, step, peak = measured(simulate, case + WINDOW, args.repeat)
        window = win.info.get("track_window")
        note = (f"window: {window['chunks']} chunks, at most {window['largest_window_sleepers']} sleepers"
                if window else "window covers the whole track")
        print(row("default steps, track window 6 m", win.info["sleepers"], win.info["steps"], rate, step, peak, note))
        per_step[sleepers] = step

    if not args.no_tram:
        tram, rate, step, peak = measured(simulate, WHOLE_TRAM + WINDOW, args.repeat)
        print(row("whole tram, 8.3 m/s, track window 6 m", tram.info["sleepers"], tram.info["steps"], rate, step,
                  peak, f"{len(tram.wheels)} contact wheels, {tram.time_s[-1]:.2f} s"))
        tram_rate = rate
    print()
    print(f"peaks, urva-exudyn against the baseline (all fine): worst {100 * worst:.3f} % (limit 0.5 %)")
    print(f"equal steps: urva-exudyn / baseline = {ours_rate / base_rate:.2f} (target <= 0.5: "
          f"{'met' if ours_rate <= 0.5 * base_rate else 'NOT met'}); the Exudyn track alone, without contact: "
          f"{floor_rate / base_rate:.2f}")
    if 20 in per_step and 80 in per_step:
        ratio = per_step[80] / per_step[20]
        print(f"track window: us per step for 80 sleepers / 20 sleepers = {ratio:.2f} (target <= 1.3: "
              f"{'met' if ratio <= 1.3 else 'NOT met'})")
    if not args.no_tram:
        print(f"whole tram: {tram_rate:.2f} CPU s per simulated s (target <= 10: "
              f"{'met' if tram_rate <= 10 else 'NOT met'})")


if __name__ == "__main__":
    main()
