"""The effects at the scale of real track and trams, on short synthetic campaigns made independently.

Each campaign (``tests/effects_campaign.py``) has two runs (5.56 m/s nominal tyre, fitted; 8.33 m/s
resilient tyre, held out), simulated with a hand-built wheel, track, vehicle or soil at half the
diagnosis's time step, resampled to 2 kHz, with 1 % sensor noise.  The effect is prepared (located in
the residual) and fitted as the diagnosis fits it; the table gives the fitted parameters with their
standard deviations (the diagnosis's, :func:`~urva_exudyn.diagnosis.fit.calibrated_std`, and in brackets
the independent-cells ones it replaced, both from the same Jacobian) and the held-out gap.  Prints a
markdown table (the README's), then the coverage: how many of the parameters with a known true value
(the continuous ones of the effect that made the data) lie within +-2 standard deviations of it, by both.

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

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from effects_campaign import model_scenario, with_second_vehicle, write_campaign  # noqa: E402

from urva_exudyn.diagnosis import fit as fitting  # noqa: E402
from urva_exudyn.diagnosis.effects import effect  # noqa: E402
from urva_exudyn.diagnosis.evaluator import Evaluator  # noqa: E402
from urva_exudyn.measurement import read_measurement  # noqa: E402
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
    step = flat_sc.conditions.step_position_m
    yield "flat 0.30 mm, first impacts 7.50 / 6.95 m", flat_sc, flat, "wheel_flat", {}, lambda f: _flat_truth(f, step)
    yield ("flat 0.30 mm, ground sensors only", flat_sc, flat, "wheel_flat", {"vehicle": False},
           lambda f: _flat_truth(f, step))
    yield ("second bogie 2.6 m behind (two-vehicle pass-by)", model_scenario(**{"simulation.duration_s": 0.6}),
           lambda s: (dataclasses.replace(s, vehicle=with_second_vehicle(s.vehicle, 2.6)), {}), "other_wheels", {},
           lambda fit: {"spacing_m": 2.6, "load_ratio": 1.0})
    yield ("tram bogie 9 m behind (two-vehicle pass-by, 1.5 s records, 8.33 and 11.1 m/s)",
           model_scenario(**{"simulation.duration_s": 1.5}),
           lambda s: (dataclasses.replace(s, vehicle=with_second_vehicle(s.vehicle, 9.0)), {}), "other_wheels",
           {"runs": ((8.33, 1.45e8), (11.1, 1.3e7))}, lambda fit: {"spacing_m": 9.0, "load_ratio": 1.0})
    sc = model_scenario()
    x, L = sc.conditions.step_position_m, sc.track.nominal_spacing_m
    yield ("2 sleepers hanging, gap 1 mm", sc, lambda s: (_hand_void(s, [x, x + L], 1e-3, 1.0), {}), "voided_sleeper",
           {}, lambda fit: {"stiffness_ratio": 1.0, "ballast_gap_m": 1e-3})
    yield ("2 sleepers softened to 0.15", sc, lambda s: (_hand_void(s, [x, x + L], 0.0, 0.15), {}), "voided_sleeper",
           {}, lambda fit: {"stiffness_ratio": 0.15, "ballast_gap_m": 0.0})
    yield ("2 sleepers softened to 0.15, as track_stiffness", sc,
           lambda s: (_hand_void(s, [x, x + L], 0.0, 0.15), {}), "track_stiffness", {},
           lambda fit: {})                       # not the effect that made the data: no true value
    yield ("attenuation 0.04 1/m at every frequency", sc, lambda s: (dataclasses.replace(
        s, soil=dataclasses.replace(s.soil, damping_law="constant_alpha", attenuation_per_m=0.04)), {}),
           "soil_damping", {}, lambda fit: {       # alpha = pi f0 / (Q0 Cr) at any n: Q0 from the fitted alpha
               "quality_factor": fit.parameters["quality_factor"] * fit.derived["attenuation_per_m_at_f0"] / 0.04,
               "q_exponent": 1.0})
    yield ("Q(f) = 8 (f / 50 Hz)^0.5", sc, lambda s: (dataclasses.replace(s, soil=dataclasses.replace(
        s.soil, damping_law="power_q", loss_factor=1 / 8.0, q_exponent=0.5, q_reference_hz=50.0)), {}),
           "soil_damping", {}, lambda fit: {"quality_factor": 8.0, "q_exponent": 0.5})


def _flat_truth(fit, step_m):
    """Depth 0.3 mm; the offset that puts the fitted run's first impact at its true x = 7.50 m along the
    track (``first_impact_x_m`` is counted from the step)."""
    first = [v for k, v in fit.derived.items() if k.startswith("first_impact_x_m[run_v5.56")]
    out = {"depth_m": 3e-4}
    if first:
        out["impact_offset_m"] = fit.parameters["impact_offset_m"] - (first[0] + step_m - 7.5)
    return out


def fit_with_both_std(folder, scenario, name):
    """Prepare and fit effect ``name`` as the diagnosis does; (fit, calibrated std, independent-cells std),
    both from one Jacobian (SI units; the effect's own where it estimates them)."""
    ev = Evaluator(read_measurement(folder), scenario, workers=1)
    fit_runs, held = fitting.split_runs(ev.runs)
    prepared = effect(name).prepared(ev, fit_runs)
    fit = fitting.fit_effect(ev, prepared, fit_runs, held)
    own = prepared.own_uncertainty(fit.parameters)
    free = [p for p in prepared.parameters if not p.integer]
    if own is not None or not free:
        return fit, dict(own or {}), dict(own or {})
    jac, r, clusters, m_eff, bands = fitting._jacobian(ev, prepared, fit.parameters, fit_runs, free)
    new = fitting.calibrated_std(jac, r, clusters, m_eff, bands)
    try:
        old = np.sqrt(np.clip(np.diag(fitting.independent_covariance(jac, r, m_eff)), 0.0, None))
    except np.linalg.LinAlgError:
        old = np.full(len(free), math.inf)
    scale = [p.dvalue_du(fit.parameters[p.name]) for p in free]
    return (fit, {p.name: float(new[k] * scale[k]) for k, p in enumerate(free)},
            {p.name: float(old[k] * scale[k]) for k, p in enumerate(free)})


def _fmt(fit, std, former):
    parts = []
    for k, v in fit.parameters.items():
        s, f = std.get(k), former.get(k)
        parts.append(f"{k} {v:.4g}" + (f" ± {s:.2g}" if s is not None and math.isfinite(s) else "")
                     + (f" ({f:.2g})" if f is not None and math.isfinite(f) and f != s else ""))
    extra = {k: v for k, v in fit.derived.items() if k.startswith("first_impact") or k in ("hanging",)}
    parts += [f"{k} {v:.4g}" for k, v in extra.items()]
    return "; ".join(parts)


def _within(fit, std, true):
    """(within +-2 std, total) over the parameters with a true value; each one's distance in std."""
    inside, far = 0, {}
    for k, v in true.items():
        s = std.get(k, math.nan)
        z = abs(fit.parameters[k] - v) / s if s > 0 else (0.0 if fit.parameters[k] == v else math.inf)
        far[k] = z
        inside += int(z <= 2.0)
    return inside, len(true), far


def main(only: str = ""):
    rows, counts = [], {"calibrated": [0, 0], "independent": [0, 0]}
    for label, scenario, truth, name, options, true_values in cases():
        if only not in label:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            started = time.perf_counter()
            folder = write_campaign(Path(tmp) / "m", scenario, truth, **options)
            fit, std, former = fit_with_both_std(folder, scenario, name)
            wall = time.perf_counter() - started
        true = true_values(fit)
        distances = []
        for key, s in (("calibrated", std), ("independent", former)):
            inside, total, far = _within(fit, s, true)
            counts[key][0] += inside
            counts[key][1] += total
            distances.append(", ".join(f"{k} {z:.1f}" for k, z in far.items()) or "-")
        rows.append(f"| {label} | {name} | {_fmt(fit, std, former)} | {distances[0]} ({distances[1]}) | "
                    f"{fit.heldout_gap_before:.2f} -> {fit.heldout_gap_after:.2f} | {wall:.0f} |")
        print(rows[-1], flush=True)
    print("\n| truth | effect | fitted (± 1 std; independent-cells std) | off the truth, in std (independent) "
          "| held-out gap (dB) | wall (s) |\n| --- | --- | --- | --- | --- | ---: |")
    print("\n".join(rows))
    for key, (inside, total) in counts.items():
        print(f"coverage, {key} std: true value within +-2 std for {inside} of {total} parameters")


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
    import argparse
    parser = argparse.ArgumentParser(description="The effects at the scale of real track and trams, on short "
                                                 "synthetic campaigns made independently.")
    parser.add_argument("case", nargs="?", default="",
                        help="run only the cases whose label holds this text (all by default); 'cost': a hanging "
                             "sleeper's cost in the pass-by instead")
    args = parser.parse_args()
    if args.case == "cost":
        hanging_cost()
    else:
        main(args.case)
