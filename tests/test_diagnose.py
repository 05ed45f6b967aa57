"""Diagnosis building blocks: band energies, gap cells, windows, split, parameters, superposition."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from urva_exudyn.diagnosis.effects import EFFECTS
from urva_exudyn.diagnosis.model import Parameter
from urva_exudyn.diagnosis.fit import decide, EffectFit, split_runs
from urva_exudyn.diagnosis.gap import (Window, band_energies, cells, gap_map, noise_gap_db, phase_windows,
                                      residual_vector, scalar_gap)
from urva_exudyn.metrics import third_octave_bands

RATE = 2000.0


def test_band_energy_of_a_sine_sits_in_its_band_and_sums_to_the_energy():
    t = np.arange(int(0.5 * RATE)) / RATE
    x = 3.0 * np.sin(2 * np.pi * 100.0 * t)
    bands = third_octave_bands(16, 500)
    e = band_energies(x[None], RATE, t, [Window("all", 0.0, 0.5)], bands)[0, 0]
    energy = np.sum(x * x) / RATE                       # 9/2 * 0.5 = 2.25
    assert e.sum() == pytest.approx(energy, rel=0.01)
    assert e[list(bands.nominal_hz).index(100.0)] / e.sum() > 0.95


def _run_gap(meas, sim, t, windows, bands):
    e = lambda x: band_energies(x, RATE, t, windows, bands)
    return cells("r", ["a", "b"], windows, bands, e(meas), e(sim), e(meas - sim))


def test_twice_the_amplitude_is_a_six_db_gap_everywhere():
    rng = np.random.default_rng(0)
    t = np.arange(400) / RATE
    sim = rng.normal(size=(2, t.size)) * np.array([[1.0], [1e-3]])   # units differ: weights per channel
    windows = phase_windows(t, [np.array([0.05, 0.052, 0.053, 0.055])])
    g = _run_gap(2.0 * sim, sim, t, windows, third_octave_bands(16, 500))
    assert [w.name for w in windows] == ["before", "contact_leading", "decay"]
    assert scalar_gap([g]) == pytest.approx(20 * np.log10(2.0), abs=0.05)
    assert scalar_gap([g], ["b"]) == pytest.approx(scalar_gap([g], ["a"]), abs=0.05)
    assert np.linalg.norm(residual_vector([g])) == pytest.approx(scalar_gap([g]), rel=1e-9)


def test_gap_map_names_the_cell_that_holds_the_gap_and_the_path():
    t = np.arange(400) / RATE
    rng = np.random.default_rng(1)
    sim = rng.normal(size=(2, t.size))
    meas = sim.copy()
    burst = (t > 0.12) & (t < 0.17)
    meas[1] += 3.0 * np.sin(2 * np.pi * 250.0 * t) * burst          # extra 250 Hz in the decay of sensor b
    windows = phase_windows(t, [np.array([0.05, 0.052, 0.053, 0.055])])
    g = _run_gap(meas, sim, t, windows, third_octave_bands(16, 500))
    m = gap_map([g], ground_distance_m={"b": 2.0})
    top = m.top_cells[0]
    assert (top.sensor, top.band_hz, top.window) == ("b", 250.0, "decay")
    assert top.gap_db > 6.0 and top.share > 0.3
    assert np.nansum(m.share) == pytest.approx(1.0)
    assert "250 Hz band, decay" in top.text()
    assert m.path["source_db"] < 0.5 < m.path["track_to_soil_db"]
    assert "track-to-soil" in m.path["verdict"]


def test_noise_gap_is_zero_without_pre_event_content_and_grows_with_it():
    t = np.arange(400) / RATE
    rng = np.random.default_rng(2)
    sim = np.where(t > 0.05, 1.0, 0.0) * rng.normal(size=(2, t.size))
    windows = phase_windows(t, [np.array([0.05, 0.052, 0.053, 0.055])])
    bands = third_octave_bands(16, 500)
    quiet = _run_gap(sim, sim, t, windows, bands)
    noisy = _run_gap(sim + 0.3 * rng.normal(size=sim.shape), sim, t, windows, bands)
    assert noise_gap_db([quiet]) == 0.0
    assert 0.1 < noise_gap_db([noisy]) < 3.0


def test_windows_keep_a_minimum_contact_length_and_skip_what_the_record_lacks():
    t = np.arange(300) / RATE                                     # 0.15 s
    lead = np.array([0.03, 0.0326, 0.0331, 0.0357])
    trail = np.array([0.2, 0.2026, 0.2031, 0.2057])                # after the record
    w = phase_windows(t, [lead, trail], min_window_s=0.02)
    assert [x.name for x in w] == ["before", "contact_leading", "decay"]
    assert w[1].end_s - w[1].start_s == pytest.approx(0.02)
    w2 = phase_windows(np.arange(1000) / RATE, [lead, trail])
    assert [x.name for x in w2] == ["before", "contact_leading", "between", "contact_trailing", "decay"]


def _run(name, speed, kt):
    return SimpleNamespace(name=name, conditions=SimpleNamespace(speed_m_s=speed, tyre_stiffness_n_per_m=kt))


def test_split_puts_every_speed_and_tyre_on_both_sides():
    runs = [_run("a", 8.33, 1.3e7), _run("b", 5.56, 1.45e8), _run("c", 5.56, 1.3e7), _run("d", 8.33, 1.45e8)]
    fit, held = split_runs(runs)
    fit_c = {(runs[i].conditions.speed_m_s, runs[i].conditions.tyre_stiffness_n_per_m) for i in fit}
    held_c = {(runs[i].conditions.speed_m_s, runs[i].conditions.tyre_stiffness_n_per_m) for i in held}
    assert fit_c == {(5.56, 1.3e7), (8.33, 1.45e8)} and held_c == {(5.56, 1.45e8), (8.33, 1.3e7)}
    assert split_runs(runs[:1]) == ((0,), (0,))


def test_parameters_map_to_unit_coordinates_and_back():
    p = Parameter("q", 4.0, 60.0, 12.5, "-", log=True)
    assert p.to_unit(4.0) == 0.0 and p.to_unit(60.0) == pytest.approx(1.0)
    assert p.from_unit(p.to_unit(12.5)) == pytest.approx(12.5)
    assert p.from_unit(0.5) == pytest.approx(np.sqrt(4.0 * 60.0))
    k = Parameter("k", -2, 2, 0, "sleepers", integer=True)
    assert k.from_unit(0.74) == 1.0


def test_catalogue_names_and_bad_parameters():
    assert set(EFFECTS) == {"wheel_flat", "rail_roughness", "voided_sleeper", "track_stiffness", "other_wheels",
                            "sleeper_coupling", "soil_layer", "soil_damping", "none"}
    assert {e.stage for e in EFFECTS.values()} == {"source", "track", "soil", "none"}
    from urva_exudyn.errors import InputError
    with pytest.raises(InputError, match="soil_damping.quality_factor"):
        EFFECTS["soil_damping"].check({"quality_factor": 1.0})
    with pytest.raises(InputError, match="unknown parameter"):
        EFFECTS["wheel_flat"].check({"depth": 1e-4})


def test_soil_layer_is_one_layer_over_the_base_soil():
    from urva_exudyn.soil import haeren_soil
    soil = haeren_soil()
    values = {"thickness_m": 1.5, "layer_c_s_m_s": 90.0, "layer_quality_factor": 20.0}
    profile = EFFECTS["soil_layer"].layered(soil, EFFECTS["soil_layer"].check(values))
    (layer,) = profile.layers
    assert (layer.thickness_m, layer.c_s_m_s, layer.loss_factor) == (1.5, 90.0, 0.05)
    assert layer.density_kg_m3 == soil.density_kg_m3
    assert layer.c_p_m_s / layer.c_s_m_s == pytest.approx(soil.c_p_m_s / soil.c_s_m_s, rel=1e-12)
    base = profile.halfspace
    assert (base.c_s_m_s, base.c_p_m_s, base.loss_factor) == (soil.c_s_m_s, soil.c_p_m_s, soil.loss_factor)


def _fit(name, held, stage="soil"):
    return EffectFit(name, stage, {}, {}, 4.0, held, 4.0, held, 1)


def test_an_effect_wins_only_when_no_effect_at_another_stage_explains_the_gap_within_the_threshold():
    from urva_exudyn.diagnosis.fit import stage_ambiguity
    none = _fit("none", 4.0, "none")
    rivals = [none, _fit("soil_layer", 2.0), _fit("track_stiffness", 2.5, "track")]
    _, winner, threshold = decide(rivals, 4.0, noise_db=0.3)
    assert threshold == pytest.approx(0.8) and winner == "none"
    best, rival = stage_ambiguity(rivals, threshold)
    assert (best.effect, rival.effect) == ("soil_layer", "track_stiffness")
    clear = [none, _fit("soil_layer", 2.0), _fit("track_stiffness", 3.0, "track")]
    assert decide(clear, 4.0, noise_db=0.3)[1] == "soil_layer" and stage_ambiguity(clear, 0.8) is None
    same_stage = [none, _fit("soil_layer", 2.0), _fit("soil_damping", 2.1)]     # one stage: named
    assert decide(same_stage, 4.0, noise_db=0.3)[1] == "soil_layer"


def test_a_rival_at_the_end_of_its_search_range_does_not_tie_the_best_effect():
    """A fit whose best value lies at a bound of its search stands in for something it cannot be: it
    rivals no effect at another stage; the next rival that is inside its range still does."""
    import dataclasses
    from urva_exudyn.diagnosis.fit import stage_ambiguity
    none = _fit("none", 4.0, "none")
    void = _fit("voided_sleeper", 1.85, "track")
    layer = dataclasses.replace(_fit("soil_layer", 2.56), at_range_end=True)
    assert decide([none, void, layer, _fit("soil_damping", 2.69)], 4.0, noise_db=0.3)[1] == "voided_sleeper"
    assert stage_ambiguity([none, void, layer, _fit("soil_damping", 2.5)], 0.8)[1].effect == "soil_damping"
    assert stage_ambiguity([none, void, dataclasses.replace(layer, at_range_end=False)], 0.8) is not None
    assert decide([none, layer, _fit("track_stiffness", 2.9, "track")], 4.0, noise_db=0.3)[1] == "none"


def test_a_fit_at_the_end_of_its_range_yields_to_one_at_its_stage_inside_its_range_within_the_threshold():
    """The seed-58 campaign of the whole-catalogue trial (balanced held-out gaps): a constant-Q damping
    explained as well by a layer at the ends of its range; only within one stage, only within the threshold."""
    import dataclasses
    from urva_exudyn.diagnosis.fit import leading_fit, stage_ambiguity
    none = _fit("none", 5.78, "none")
    layer = dataclasses.replace(_fit("soil_layer", 1.35), at_range_end=True)
    damping = _fit("soil_damping", 1.38)
    track = dataclasses.replace(_fit("track_stiffness", 4.49, "track"), at_range_end=True)
    ranked, winner, threshold = decide([none, layer, damping, track], 5.78, noise_db=0.21)
    assert threshold == pytest.approx(0.2 * 5.78) and winner == "soil_damping"
    assert [f.effect for f in ranked[:2]] == ["soil_damping", "soil_layer"]
    assert decide([none, layer, _fit("soil_damping", 1.35 + 1.2), track], 5.78, noise_db=0.21)[1] == "soil_layer"
    assert decide([none, dataclasses.replace(layer, at_range_end=False), damping], 5.78, 0.21)[1] == "soil_layer"
    assert leading_fit([none, layer, dataclasses.replace(damping, at_range_end=True)], 1.16) is layer
    # across stages nothing is swapped: a track fit inside its range still ties the layer's stage
    other = _fit("track_stiffness", 1.5, "track")
    assert leading_fit([none, layer, other], 1.16) is layer and stage_ambiguity([none, layer, other], 1.16)
    assert decide([none, layer, other], 5.78, noise_db=0.21)[1] == "none"


def _given_ranking(monkeypatch, stages, single, on_top):
    """rank_effects over effects whose fits are given (no model): ``single`` and ``on_top`` (fitted on
    top of the winner) are the held-out gaps by effect name, the base model's is 4 dB, the noise 0.3 dB;
    this checks the decision, not the physics."""
    from dataclasses import dataclass

    from urva_exudyn.diagnosis import fit
    from urva_exudyn.diagnosis.model import Effect, OnTop

    @dataclass(frozen=True)
    class Given(Effect):
        def prepared(self, ev, fit_runs):
            return self

    def given_fit(ev, effect, fit_runs, held_runs, *, max_evaluations=None, base=None, start=None):
        gap = on_top[effect.name] if isinstance(effect, OnTop) else single[effect.name]
        return EffectFit(effect.name, effect.stage, {}, {}, 4.0, gap, base["heldout"], gap, 1)

    def given_base(ev, fit_runs, held_runs, under=None):
        gap = 4.0 if under is None else single[under[0].name]
        return {"fit": gap, "heldout": gap, "balanced": gap, "by_sensor": {}}

    monkeypatch.setattr(fit, "fit_effect", given_fit)
    monkeypatch.setattr(fit, "_base_gaps", given_base)
    monkeypatch.setattr(fit, "noise_gap_db", lambda gaps: 0.3)
    monkeypatch.setattr(fit, "parameter_uncertainty", lambda *args, **kwargs: {})
    runs = [SimpleNamespace(name=f"r{k}", conditions=SimpleNamespace(speed_m_s=v, tyre_stiffness_n_per_m=t))
            for k, (v, t) in enumerate(((5.56, 1.45e8), (5.56, 1.3e7), (8.33, 1.45e8), (8.33, 1.3e7)))]
    ev = SimpleNamespace(runs=runs, gaps=lambda *args: [], journaled=lambda label, compute: compute())
    return fit.rank_effects(ev, [Given(name=n, stage=stage) for n, stage in stages.items()])


@pytest.mark.parametrize("pair_gap, accepted", [(1.0, True), (1.9, False)])
def test_two_stages_that_tie_are_named_only_together_as_a_pair(monkeypatch, pair_gap, accepted):
    """The stage rule's pair path in rank_effects: the best effect and its rival at another stage are
    tried as a pair (rival first on top); the pair is the answer if it passes the second threshold,
    else ``none``."""
    from urva_exudyn.diagnosis import fit

    ranking = _given_ranking(monkeypatch, {"soil_layer": "soil", "track_stiffness": "track", "soil_damping": "soil"},
                             {"soil_layer": 2.0, "track_stiffness": 2.5, "soil_damping": 3.6},  # layer, stiffness tie
                             {"track_stiffness": pair_gap, "soil_damping": 1.95,
                              "soil_layer": 2.2})            # the layer on top of the stiffness: 0.3 < 0.5
    assert ranking.threshold_db == pytest.approx(0.8)                     # 0.2 x 4 dB; the tie is 0.5 dB
    assert [f.effect for f in ranking.combination.tried][:1] == ["track_stiffness"]   # the rival first
    assert fit.threshold_db(2.0, 0.3) == pytest.approx(0.5)              # the second step's threshold
    if accepted:
        assert ranking.winner == "soil_layer"
        assert ranking.combination.names == ("soil_layer", "track_stiffness")
        assert ranking.combination.steps[-1]["heldout_gap"] == pytest.approx(1.0)
    else:
        assert ranking.winner == "none" and ranking.fits[0].effect == "none"
        assert ranking.combination.names == ()


@pytest.mark.parametrize("layer_on_top, winner", [(1.95, "soil_layer"), (2.05, "none")])
def test_a_tie_that_no_pair_resolves_goes_to_the_best_if_on_top_of_its_rival_it_still_passes(
        monkeypatch, layer_on_top, winner):
    """nested_tie_break: the stiffness on top of the layer adds too little (2.0 -> 1.9, threshold 0.5), so
    no pair; the layer on top of the stiffness (2.5 -> ...) must shrink it by threshold_db(2.5) = 0.5."""
    ranking = _given_ranking(monkeypatch, {"soil_layer": "soil", "track_stiffness": "track"},
                             {"soil_layer": 2.0, "track_stiffness": 2.5},
                             {"track_stiffness": 1.9, "soil_layer": layer_on_top})
    assert ranking.winner == winner
    tie = ranking.combination.tie_break
    if winner == "none":
        assert tie is None and ranking.combination.names == () and ranking.fits[0].effect == "none"
    else:
        assert ranking.combination.names == ("soil_layer",) and ranking.fits[0].effect == "soil_layer"
        assert tie == {"rival": "track_stiffness", "rival_balanced_gap": 2.5, "on_top_balanced_gap": 1.95,
                       "threshold_db": pytest.approx(0.5)}
        assert ranking.combination.to_json()["tie_break"]["rival"] == "track_stiffness"
        assert [s["effects"] for s in ranking.combination.steps] == [[], ["soil_layer"]]


def test_none_wins_when_no_effect_shrinks_the_heldout_gap_by_the_threshold():
    fits = [_fit("none", 4.0), _fit("soil_damping", 3.5), _fit("soil_layer", 3.9)]
    ranked, winner, threshold = decide(fits, 4.0, noise_db=0.3)
    assert winner == "none" and threshold == pytest.approx(0.8) and ranked[0].effect == "none"
    ranked, winner, _ = decide([_fit("none", 4.0), _fit("soil_damping", 1.0)], 4.0, noise_db=0.3)
    assert winner == "soil_damping"
    _, winner, _ = decide([_fit("none", 4.0), _fit("soil_damping", 1.0)], 4.0, noise_db=3.5)
    assert winner == "none"                       # the reduction is within the noise


def test_other_wheels_superposition_equals_propagating_the_superposed_sleeper_forces(short_scenario):
    """The linearity that other_wheels rests on, checked against the soil stage itself."""
    from urva_exudyn.passby import simulate
    from urva_exudyn.soil import propagate
    from urva_exudyn.diagnosis.effects_vehicle import delayed
    sc = short_scenario(simulation__duration_s=0.12, simulation__time_step_s=1e-4)
    pb = simulate(sc)
    rec = np.array([[7.2, 2.0], [7.2, 8.0]])
    dt = pb.time_s[1] - pb.time_s[0]
    delay, ratio = 0.0237, 0.8
    shift = int(round(delay / dt))
    forces = pb.sleeper_force_n
    shifted = np.concatenate([np.repeat(forces[:, :1], shift, axis=1), forces[:, :-shift]], axis=1)
    size = dict(sleeper_width_m=pb.track.sleeper_width_m, sleeper_length_m=pb.track.sleeper_length_m)
    direct = propagate(pb.time_s, forces + ratio * shifted, pb.sleeper_x_m, sc.soil, rec, **size).velocity_m_s
    g = propagate(pb.time_s, forces, pb.sleeper_x_m, sc.soil, rec, **size).velocity_m_s
    superposed = g + ratio * delayed(g, shift * dt, dt)
    for k in range(2):
        assert np.linalg.norm(superposed[k] - direct[k]) < 0.03 * np.linalg.norm(direct[k])


def test_a_trial_point_whose_passby_does_not_converge_is_left_out_not_fatal():
    from urva_exudyn.diagnosis import fit
    from urva_exudyn.errors import SolverError
    from urva_exudyn.processes import TaskFailed

    class Failing:
        def __init__(self, error):
            self.error = error

        def gaps(self, effect, values, runs, search=False):
            raise self.error

    solver = SolverError("the generalized-alpha solver did not converge", time_reached_s=0.006)
    assert fit._gaps_or_none(Failing(solver), None, {}, [0]) is None
    # from a worker process the error comes back as text
    assert fit._gaps_or_none(Failing(TaskFailed(f"SolverError: {solver}")), None, {}, [0]) is None
    with pytest.raises(TaskFailed):          # any other failure still stops the diagnosis
        fit._gaps_or_none(Failing(TaskFailed("ValueError: broken")), None, {}, [0])


def test_a_void_s_neighbours_are_one_sleeper_away_and_inside_the_ranges():
    from urva_exudyn.diagnosis.effects_track import VOID_OFFSET_RANGE, VoidedSleeper

    void = VoidedSleeper()
    values = void.check({"sleeper_offset": 0, "count": 2, "stiffness_ratio": 0.1})
    moves = {(v["sleeper_offset"], v["count"]) for v in void.neighbours(values)}
    # shifted by one, or one longer or shorter at either end; the continuous values kept
    assert moves == {(-1, 2), (1, 2), (-1, 3), (0, 3), (0, 1), (1, 1)}
    assert all(v["stiffness_ratio"] == 0.1 for v in void.neighbours(values))
    lo, hi = VOID_OFFSET_RANGE
    edge = void.neighbours({**values, "sleeper_offset": float(lo), "count": 4.0})
    assert {(v["sleeper_offset"], v["count"]) for v in edge} == {(lo + 1, 4), (lo, 3), (lo + 1, 3)}
    # the default: each integer parameter one step either way, inside its bounds
    wheels = EFFECTS["other_wheels"]
    assert [v["count"] for v in wheels.neighbours(wheels.check({"count": 1}))] == [2.0]
    assert EFFECTS["soil_damping"].neighbours(EFFECTS["soil_damping"].defaults()) == []


def test_the_integer_search_walks_from_a_void_s_far_end_to_the_whole_void(monkeypatch):
    from urva_exudyn.diagnosis import fit
    from urva_exudyn.diagnosis.effects_track import VoidedSleeper

    truth = (-1, 4)              # the grid found two sleepers from 0: the void's far end

    def gap(values):
        return 1.0 + (values["sleeper_offset"] - truth[0]) ** 2 + (values["count"] - truth[1]) ** 2

    monkeypatch.setattr(fit, "_gaps_or_none", lambda ev, effect, values, runs, search=False: values)
    monkeypatch.setattr(fit, "scalar_gap", gap)
    void = VoidedSleeper()
    start = void.check({"sleeper_offset": 0, "count": 2})
    ev = SimpleNamespace(prefetch_many=lambda effect, points, runs: None)       # no workers
    values, reached, left_out = fit._integer_search(ev, void, start, gap(start), [0])
    assert (values["sleeper_offset"], values["count"]) == truth and reached == 1.0 and left_out == 0
    # at most INTEGER_ROUNDS moves: one move stops on the way
    values, reached, _ = fit._integer_search(ev, void, start, gap(start), [0], rounds=1)
    assert (values["sleeper_offset"], values["count"]) == (-1, 3) and reached == 2.0
    # a move that changes nothing measurable is not taken (a further wheel group beyond the record's end)
    monkeypatch.setattr(fit, "scalar_gap", lambda values: 6.0 - 0.5 * fit.INTEGER_MIN_GAIN_DB)
    values, reached, _ = fit._integer_search(ev, void, start, 6.0, [0])
    assert values == start and reached == 6.0


def test_an_effect_s_evaluations_align_near_its_own_anchor_and_a_pair_starts_at_its_first_s():
    from urva_exudyn.diagnosis.evaluator import Evaluator
    from urva_exudyn.diagnosis.model import OnTop

    ev = Evaluator.__new__(Evaluator)            # the anchors only: no runs, no pass-by
    ev.shift_s, ev._anchors = [0.10, 0.20], {}
    void, flat = EFFECTS["voided_sleeper"], EFFECTS["wheel_flat"]
    assert ev.anchor_s(void, 1) == 0.20                       # not anchored: the base model's shift
    ev.set_anchor(void, 1, 0.2069)
    assert ev.anchor_s(void, 1) == 0.2069 and ev.anchor_s(void, 0) == 0.10 and ev.anchor_s(flat, 1) == 0.20
    pair = OnTop.of(void, void.defaults(), flat)
    assert ev.anchor_s(pair, 1) == 0.2069                     # the pair starts where its first effect's fit did
    ev.set_anchor(pair, 1, 0.2071)
    assert ev.anchor_s(pair, 1) == 0.2071 and ev.anchor_s(void, 1) == 0.2069


def test_the_verdict_says_why_a_fit_at_the_end_of_its_range_was_not_named():
    import dataclasses
    from types import SimpleNamespace

    from urva_exudyn.diagnosis.fit import Combination, Ranking
    from urva_exudyn.diagnosis.report import verdict_text
    none = _fit("none", 5.78, "none")
    layer = dataclasses.replace(_fit("soil_layer", 1.35), at_range_end=True)
    damping = dataclasses.replace(_fit("soil_damping", 1.38), parameters={"quality_factor": 5.06, "q_exponent": 0.15})
    ranked, winner, threshold = decide([none, layer, damping], 5.78, noise_db=0.21)
    ranking = Ranking(tuple(ranked), winner, threshold, 0.21, ("a",), ("b",), False, {}, Combination())
    cell = SimpleNamespace(text=lambda: "ground_vel_z_8m, 80 Hz band, decay: -8 dB")
    where = SimpleNamespace(top_cells=[cell], gap=7.0, path={"verdict": "it lies in the propagation"},
                            silent_text="no measured energy lies where the model predicts none")
    text = verdict_text(SimpleNamespace(ranking=ranking, where=where, after=None, evaluator=None))
    assert "best explained by soil_damping" in text
    assert ("soil_layer leaves less (1.35 against 1.38 dB, sensor-balanced), but at the end of its range, within "
            "the threshold of soil_damping, which is named as it fits inside its range.") in text


def test_the_verdict_says_how_a_tie_of_two_stages_was_broken():
    from types import SimpleNamespace

    from urva_exudyn.diagnosis.fit import Combination, Ranking
    from urva_exudyn.diagnosis.report import verdict_text
    fits = (_fit("sleeper_coupling", 2.05), _fit("wheel_flat", 2.61, "source"), _fit("none", 2.97, "none"))
    tie = {"rival": "wheel_flat", "rival_balanced_gap": 2.61, "on_top_balanced_gap": 1.69, "threshold_db": 0.52}
    ranking = Ranking(fits, "sleeper_coupling", 0.59, 0.21, ("a",), ("b",), False, {},
                      Combination((fits[0],), (), (), 0.5, tie))
    cell = SimpleNamespace(text=lambda: "ground_vel_z_8m, 80 Hz band, decay: -4 dB")
    where = SimpleNamespace(top_cells=[cell], gap=2.9, path={"verdict": "it lies in the source"},
                            silent_text="0.8 % of the measured energy lies where the model predicts none")
    text = verdict_text(SimpleNamespace(ranking=ranking, where=where, after=None, evaluator=None))
    assert "best explained by sleeper_coupling" in text and "the diagnosis is none" not in text
    assert ("It tied with wheel_flat at another stage of the path, and no pair passed; but on top of wheel_flat it "
            "still shrinks the held-out gap by the threshold (2.61 -> 1.69 dB, sensor-balanced, against 0.52), "
            "while wheel_flat on top of it does not: it explains what wheel_flat does, and more.") in text
