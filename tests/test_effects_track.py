"""The hanging sleeper (a ballast gap that closes under load) and the voided_sleeper effect.

The hanging ballast is checked against its definition and against the pass-by's own balance;
``voided_sleeper`` against campaigns simulated with a track whose supports are edited by hand
(``effects_campaign``): two adjacent sleepers softened (the hanging mode is measured in
``benchmarks/bench_effects_scale.py``: a slow fit whose effect on the ground is small).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from urva_exudyn.errors import InputError
from urva_exudyn.track import Support, hanging_ballast_force


def test_hanging_ballast_pushes_only_past_the_gap_and_never_pulls():
    f = hanging_ballast_force(1e-3)
    k, d = 1e8, 1e4
    assert f(None, 0.0, 0, -0.5e-3, -0.1, k, d, 0.0) == 0.0            # gap open
    assert f(None, 0.0, 0, -1.5e-3, 0.0, k, d, 0.0) == pytest.approx(-k * 0.5e-3)   # closed: compression
    assert f(None, 0.0, 0, -1.5e-3, 0.2, k, d, 0.0) == pytest.approx(min(0.0, -k * 0.5e-3 + d * 0.2))
    assert f(None, 0.0, 0, -1.01e-3, 10.0, k, d, 0.0) == 0.0           # lifting off fast: no pull
    with pytest.raises(InputError, match="ballast_gap_m"):
        Support(0.0, 1e8, 1e4, 1e8, 1e4, 100.0, ballast_gap_m=-1e-3)


def _hanging(scenario, positions_m, gap_m, ratio=1.0):
    tr = scenario.track
    sup = [dataclasses.replace(s, ballast_gap_m=gap_m, k_ballast_n_per_m=ratio * s.k_ballast_n_per_m,
                               c_ballast_n_s_per_m=ratio * s.c_ballast_n_s_per_m)
           if any(abs(s.position_m - x) < 1e-6 for x in positions_m) else s for s in tr.supports]
    return dataclasses.replace(scenario, track=dataclasses.replace(tr, supports=tuple(sup)))


def test_a_hanging_sleeper_carries_nothing_until_its_gap_closes(short_scenario):
    from urva_exudyn.passby import simulate
    sc = short_scenario(simulation__duration_s=0.12, simulation__time_step_s=1e-4)
    x = sc.conditions.step_position_m
    base = simulate(sc)
    j = int(np.argmin(np.abs(base.sleeper_x_m - x)))       # the pass-by lays its own sleepers around the step
    wide = simulate(_hanging(sc, [x], 5e-3))      # never closes under the 80 kN wheel (1.7 mm static deflection)
    tiny = simulate(_hanging(sc, [x], 1e-9))      # always closed: the base track
    assert np.max(np.abs(wide.sleeper_force_n[j])) == 0.0
    assert wide.static_ballast_force_n == pytest.approx(base.static_ballast_force_n, rel=1e-9)  # the weight
    np.testing.assert_allclose(tiny.sleeper_force_n, base.sleeper_force_n, atol=1e-4 * np.max(base.sleeper_force_n))
    others = np.delete(np.arange(base.sleeper_x_m.size), j)
    # at rest the neighbours carry the hanging sleeper's share: the ground still carries the whole weight
    total, total_base = wide.sleeper_force_n[others].sum(0), base.sleeper_force_n.sum(0)
    assert total[0] == pytest.approx(total_base[0], rel=1e-6)
    assert np.max(wide.sleeper_force_n[j - 1]) > 1.1 * np.max(base.sleeper_force_n[j - 1])


def test_a_pass_by_whose_hanging_sleepers_fail_a_fixed_step_converges_with_a_halved_one(monkeypatch):
    # a blind-trial campaign's trial point (three sleepers after the step's, ballast at 0.75 and hanging by
    # 0.78 mm, 5.56 m/s): where a gap closes, the ballast's stiffness and damping switch on at once, and
    # the fixed step of 0.1 ms failed at 0.5695 s; with hanging sleepers Exudyn may halve a step
    from urva_exudyn import passby
    from urva_exudyn.diagnosis.blind import TRIAL_OVERRIDES
    from urva_exudyn.errors import SolverError
    from urva_exudyn.scenario import load_scenario

    def scenario(time_step_s):
        sc = load_scenario(None, {**TRIAL_OVERRIDES, "simulation.settle_distance_m": 2.727133159861897,
                                  "simulation.duration_s": 1.356103515995534, "simulation.time_step_s": time_step_s,
                                  "conditions.speed_m_s": 5.56, "conditions.tyre_stiffness_n_per_m": 13e6})
        x, spacing = sc.conditions.step_position_m, sc.track.nominal_spacing_m
        return _hanging(sc, [x + spacing, x + 2 * spacing, x + 3 * spacing], 0.000779, 0.746658)

    settings = passby.dynamic_settings
    with monkeypatch.context() as fixed:
        fixed.setattr(passby, "dynamic_settings", lambda *a, **k: settings(*a, **{**k, "adaptive_step": False}))
        with pytest.raises(SolverError, match="did not converge"):
            passby.simulate(scenario(1e-4))
    pb = passby.simulate(scenario(1e-4))
    fine = passby.simulate(scenario(2.5e-5))
    np.testing.assert_allclose(pb.time_s, 1e-4 * np.arange(pb.time_s.size), rtol=0, atol=1e-9)   # its grid
    assert pb.time_s[-1] >= 1.356
    reference = np.array([np.interp(pb.time_s, fine.time_s, f) for f in fine.sleeper_force_n])
    # as close to the fine step as a pass-by whose fixed step converges (measured: 3.2e-3 of the peak, and
    # 3.3e-3 with a gap of 0.5 mm, which converges at the fixed step)
    assert np.abs(pb.sleeper_force_n - reference).max() < 1e-2 * np.abs(reference).max()


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["softened"])     # the hanging mode: benchmarks/bench_effects_scale.py
def test_voided_sleeper_finds_a_void_of_two_sleepers_set_by_hand(tmp_path, mode):
    from effects_campaign import fit_on, model_scenario, write_campaign
    from urva_exudyn.diagnosis.effects import effect
    scenario = model_scenario()
    x = scenario.conditions.step_position_m
    spacing = scenario.track.nominal_spacing_m
    gap, ratio = (1e-3, 1.0) if mode == "hanging" else (0.0, 0.15)
    folder = write_campaign(tmp_path / "m", scenario, lambda s: (_hanging(s, [x, x + spacing], gap, ratio), {}))
    fit, std, _, _ = fit_on(folder, scenario, effect("voided_sleeper"))
    p = fit.parameters
    assert (p["sleeper_offset"], p["count"]) == (0, 2), p
    assert fit.derived["hanging"] == (1.0 if mode == "hanging" else 0.0)
    truth = {"ballast_gap_m": gap, "stiffness_ratio": ratio}
    for name in ("ballast_gap_m", "stiffness_ratio") if mode == "hanging" else ("stiffness_ratio",):
        assert abs(p[name] - truth[name]) <= 3 * std[name], (p, std)
    assert fit.heldout_gap_after < fit.heldout_gap_before


def test_a_hanging_sleeper_is_read_from_a_track_file(tmp_path):
    from urva_exudyn.builtin import builtin_path
    from urva_exudyn.track import load_track
    text = builtin_path("haeren_track.toml").read_text()
    path = tmp_path / "t.toml"
    path.write_text(text + "\n[[supports.override]]\nindex = 3\nballast_gap_m = 0.002\n")
    track = load_track(path)
    assert [s.ballast_gap_m for s in track.supports[2:5]] == [0.0, 0.002, 0.0]
    path.write_text(text + "\n[[supports.override]]\nindex = 3\nballast_gap_m = -0.002\n")
    with pytest.raises(InputError, match="ballast_gap_m"):
        load_track(path)


def test_the_periodic_receptance_refuses_hanging_sleepers():
    from urva_exudyn.receptance_periodic import periodic_support
    from urva_exudyn.scenario import load_scenario
    track = load_scenario(None).track
    one = dataclasses.replace(track, supports=tuple(dataclasses.replace(s, ballast_gap_m=1e-3) if i == 5 else s
                                                    for i, s in enumerate(track.supports)))
    every = dataclasses.replace(track, supports=tuple(dataclasses.replace(s, ballast_gap_m=1e-3)
                                                      for s in track.supports),
                                default_support=dataclasses.replace(track.default_support, ballast_gap_m=1e-3))
    for t in (one, every):
        with pytest.raises(InputError):
            periodic_support(t)
