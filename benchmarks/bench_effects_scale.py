"""The effects at the scale of real track and trams, on short synthetic campaigns made independently.

Each campaign (``tests/effects_campaign.py``) has two runs (5.56 m/s nominal tyre, fitted; 8.33 m/s
resilient tyre, held out), simulated with a hand-built wheel, track, vehicle or soil at half the
diagnosis's time step, resampled to 2 kHz, with 1 % sensor noise.  The effect is prepared (located in
the residual) and fitted as the diagnosis fits it; the table gives the fitted parameters with their
standard deviations and the held-out gap.  Prints a markdown table (the README's).

    python benchmarks/bench_effects_scale.py [PART_OF_A_CASE_LABEL]
    python benchmarks/bench_effects_scale.py cost      # a hanging sleeper's cost in the pass-by
"""
from __future__ import annotations

import dataclasses
import math
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from effects_campaign import fit_on, model_scenario, with_second_vehicle, write_campaign  # noqa: E402

from urva_exudyn.diagnosis.effects import effect  # noqa: E402
from urva_exudyn.wheel import FlattedWheel  # noqa: E402


def _hand_void(s, positions, gap, ratio):
    tr = s.track
    sup = [dataclasses.replace(p, ballast_gap_m=gap, k_ballast_n_per_m=ratio * p.k_ballast_n_per_m,
                               c_ballast_n_s_per_m=ratio * p.c_ballast_n_s_per_m)
           if any(abs(p.position_m - x) < 1e-6 for x in positions) else p for p in tr.supports]
    return dataclasses.replace(s, track=dataclasses.replace(tr, supports=tuple(sup)))


def cases():
    first = {5.56: 7.5, 8.33: 6.95}
    flat_sc = model_scenario(**{"simulation.duration_s": 0.3})

    def flat(s):
        r = s.vehicle.leading_contact.wheel_radius_m
        return s, {"wheel_geometry": {s.vehicle.leading_contact.name: FlattedWheel(r, 3e-4, first[s.conditions.speed_m_s] / r)}}
    yield "flat 0.30 mm, first impacts 7.50 / 6.95 m", flat_sc, flat, "wheel_flat", {}
    yield "flat 0.30 mm, ground sensors only", flat_sc, flat, "wheel_flat", {"vehicle": False}
    yield ("second bogie 2.6 m behind (two-vehicle pass-by)", model_scenario(**{"simulation.duration_s": 0.6}),
           lambda s: (dataclasses.replace(s, vehicle=with_second_vehicle(s.vehicle, 2.6)), {}), "other_wheels", {})
    yield ("tram bogie 9 m behind (two-vehicle pass-by, 1.5 s records, 8.33 and 11.1 m/s)",
           model_scenario(**{"simulation.duration_s": 1.5}),
           lambda s: (dataclasses.replace(s, vehicle=with_second_vehicle(s.vehicle, 9.0)), {}), "other_wheels",
           {"runs": ((8.33, 1.45e8), (11.1, 1.3e7))})
    sc = model_scenario()
    x, L = sc.conditions.step_position_m, sc.track.nominal_spacing_m
    yield "2 sleepers hanging, gap 1 mm", sc, lambda s: (_hand_void(s, [x, x + L], 1e-3, 1.0), {}), "voided_sleeper", {}
    yield "2 sleepers softened to 0.15", sc, lambda s: (_hand_void(s, [x, x + L], 0.0, 0.15), {}), "voided_sleeper", {}
    yield ("2 sleepers softened to 0.15, as track_stiffness", sc,
           lambda s: (_hand_void(s, [x, x + L], 0.0, 0.15), {}), "track_stiffness", {})
    yield ("attenuation 0.04 1/m at every frequency", sc, lambda s: (dataclasses.replace(
        s, soil=dataclasses.replace(s.soil, damping_law="constant_alpha", attenuation_per_m=0.04)), {}),
           "soil_damping", {})
    yield ("Q(f) = 8 (f / 50 Hz)^0.5", sc, lambda s: (dataclasses.replace(s, soil=dataclasses.replace(
        s.soil, damping_law="power_q", loss_factor=1 / 8.0, q_exponent=0.5, q_reference_hz=50.0)), {}),
           "soil_damping", {})


def _fmt(fit, std):
    parts = []
    for k, v in fit.parameters.items():
        s = std.get(k)
        parts.append(f"{k} {v:.4g}" + (f" ± {s:.2g}" if s is not None and math.isfinite(s) else ""))
    extra = {k: v for k, v in fit.derived.items() if k.startswith("first_impact") or k in ("hanging",)}
    parts += [f"{k} {v:.4g}" for k, v in extra.items()]
    return "; ".join(parts)


def main(only: str = ""):
    rows = []
    for label, scenario, truth, name, options in cases():
        if only not in label:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            started = time.perf_counter()
            folder = write_campaign(Path(tmp) / "m", scenario, truth, **options)
            fit, std, _, _ = fit_on(folder, scenario, effect(name))
            wall = time.perf_counter() - started
        rows.append(f"| {label} | {name} | {_fmt(fit, std)} | {fit.heldout_gap_before:.2f} -> "
                     f"{fit.heldout_gap_after:.2f} | {wall:.0f} |")
        print(rows[-1], flush=True)
    print("\n| truth | effect | fitted (± 1 std) | held-out gap (dB) | wall (s) |\n| --- | --- | --- | --- | ---: |")
    print("\n".join(rows))


def hanging_cost(repeats: int = 5) -> None:
    """Cost of a pass-by with two hanging sleepers (a Python spring-force callback each) against the base
    pass-by, alternated in this process; prints the median ratio."""
    import statistics

    from urva_exudyn.passby import simulate
    sc = model_scenario()
    x, L = sc.conditions.step_position_m, sc.track.nominal_spacing_m
    hanging = _hand_void(sc, [x, x + L], 1e-3, 1.0)
    simulate(sc)
    ratios = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        simulate(sc)
        base = time.perf_counter() - t0
        t0 = time.perf_counter()
        simulate(hanging)
        ratios.append((time.perf_counter() - t0) / base)
    print(f"two hanging sleepers / base pass-by: median {statistics.median(ratios):.2f} "
          f"(range {min(ratios):.2f}-{max(ratios):.2f}, {repeats} pairs)")


if __name__ == "__main__":
    if sys.argv[1:] == ["cost"]:
        hanging_cost()
    else:
        main(sys.argv[1] if len(sys.argv) > 1 else "")
