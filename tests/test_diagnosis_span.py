"""The model simulates the whole span of every measured run, found from a coarse first alignment."""
from __future__ import annotations


import numpy as np
import pytest

from urva_exudyn.diagnosis import evaluator as E
from urva_exudyn.diagnosis.blind import TRIAL_OVERRIDES, virtual_campaign
from urva_exudyn.diagnosis.gap import gap_map, scalar_gap
from urva_exudyn.diagnosis.model import NONE
from urva_exudyn.measurement import Measurement, read_measurement
from urva_exudyn.scenario import load_scenario


@pytest.fixture(scope="module")
def long_campaign(tmp_path_factory):
    """Two runs 0.3 s long (settle 0.5 m), diagnosed with a base scenario whose own pass-by is 0.12 s."""
    base = load_scenario(None, TRIAL_OVERRIDES)
    long = load_scenario(None, {**TRIAL_OVERRIDES, "simulation.settle_distance_m": 0.5,
                                "simulation.duration_s": 0.3})
    folder = tmp_path_factory.mktemp("long")
    virtual_campaign(long, "none", {}, folder, rng=np.random.default_rng(5))
    m = read_measurement(folder, base_conditions=base.conditions)
    runs = tuple(r for r in m.runs if "kt145" in r.name)
    return base, Measurement(m.source, runs)


@pytest.mark.slow
def test_the_span_grows_to_cover_the_record_and_the_base_model_then_matches_it(long_campaign):
    base, m = long_campaign
    ev = E.Evaluator(m, base, workers=1)
    for i, run in enumerate(ev.runs):
        span = ev.spans[i]
        assert span.covers and span.iterations >= 2 and not span.limited
        assert span.measured_end_s - span.measured_start_s == pytest.approx(run.duration_s, abs=1e-6)
        a, _ = ev.aligned(NONE, {}, i)
        assert a.time_s.size == run.time_s.size          # the whole measured record is compared
    gaps = ev.gaps(NONE, {}, range(len(ev.runs)))
    assert scalar_gap(gaps) < 0.3                         # the same model: only noise is left
    assert gap_map(gaps).silent_share < 0.02


@pytest.mark.slow
def test_beyond_the_span_limit_the_rest_is_unsimulated_and_its_energy_counted(long_campaign, monkeypatch):
    base, m = long_campaign
    monkeypatch.setattr(E, "MAX_SPAN_S", 0.2)
    ev = E.Evaluator(m, base, workers=1)
    gaps = ev.gaps(NONE, {}, range(len(ev.runs)))
    for i, g in enumerate(gaps):
        assert ev.spans[i].limited and not ev.spans[i].covers
        assert ev.spans[i].end_s - ev.spans[i].start_s == pytest.approx(0.2, abs=1e-3)
        assert "unsimulated_after" in g.window_names
        assert g.windows[0].start_s == pytest.approx(ev.aligned(NONE, {}, i)[0].time_s[0])
    assert gap_map(gaps).silent_share > 0.0
    assert scalar_gap(gaps) > 0.3


@pytest.mark.slow
def test_a_soil_effect_s_points_made_in_the_workers_are_the_records_made_here(long_campaign):
    from urva_exudyn.diagnosis.effects import effect
    base, m = long_campaign
    damping = effect("soil_damping")
    points = [{"quality_factor": q, "q_exponent": n} for q, n in ((8.0, 0.0), (15.0, 0.3), (30.0, -0.2))]
    here = E.Evaluator(m, base, workers=1)
    there = E.Evaluator(m, base, workers=2)
    runs = range(len(m.runs))
    try:
        there.prefetch_points(damping, points, runs)                 # made in a worker, one task per point
        _assert_made_there_as_here(damping, points, runs, there, here, 1e-12)
    finally:
        there.close()


@pytest.mark.slow
def test_a_pass_by_effect_s_points_batched_in_the_workers_are_the_records_made_here(long_campaign):
    from urva_exudyn.diagnosis.effects import effect
    base, m = long_campaign
    stiffness = effect("track_stiffness")
    points = [{"pad_factor": p, "ballast_factor": b} for p, b in ((0.7, 1.0), (1.0, 0.8))]
    here = E.Evaluator(m, base, workers=1)
    there = E.Evaluator(m, base, workers=2)
    runs = range(len(m.runs))
    try:
        before = there.passby_count
        there.prefetch_many(stiffness, points, runs)                # four pass-bys in one batch
        assert there.passby_count - before == len(points) * len(m.runs)
        there.prefetch_many(stiffness, points, runs)                # made already: nothing new
        assert there.passby_count - before == len(points) * len(m.runs)
        _assert_made_there_as_here(stiffness, points, runs, there, here, 1e-9)
    finally:
        there.close()


def _assert_made_there_as_here(effect, points, runs, there, here, tolerance):
    """Every record of ``effect`` at ``points`` is in ``there``'s cache and equals the one ``here`` makes,
    to ``tolerance`` of its peak."""
    for values in points:
        for i in runs:
            assert there.models[i].has_record(effect.record_key(values))
            made, local = effect.apply(there.models[i], values), effect.apply(here.models[i], values)
            for name in local.signals:
                np.testing.assert_allclose(made.signals[name], local.signals[name], rtol=0,
                                           atol=tolerance * np.abs(local.signals[name]).max())


class _Model:
    """A run's record cache, as the evaluator sees it."""

    def __init__(self):
        self.records, self.passby_count = {}, 0

    def has_record(self, key):
        return key in self.records

    def store_record(self, key, record):
        self.records[key] = record


class _FailingPool:
    """Runs the tasks here; the task at ``fails`` fails, as a pass-by that does not converge does."""

    def __init__(self, fails):
        self.fails, self.calls = fails, 0

    def run(self, function, tasks, on_done):
        from urva_exudyn.processes import Outcome
        self.calls += 1
        for k, task in enumerate(tasks):
            on_done(k, Outcome(error="SolverError: no convergence") if k == self.fails else
                    Outcome(value=function(*task)))


def test_a_batch_keeps_what_it_made_and_leaves_a_failed_pass_by_to_its_evaluation():
    from dataclasses import dataclass

    from urva_exudyn.diagnosis.model import Effect, Parameter

    @dataclass(frozen=True)
    class Marked(Effect):
        name: str = "marked"
        needs_passby: bool = True
        parameters: tuple = (Parameter("a", 0.0, 10.0, 1.0, "-"),)

        def apply(self, model, values):
            return ("record", values["a"])

    ev = E.Evaluator.__new__(E.Evaluator)
    ev.models, ev.workers, ev._client, ev._pool = [_Model(), _Model()], 2, None, _FailingPool(fails=1)
    effect = Marked()
    ev.prefetch_many(effect, [{"a": 1.0}, {"a": 2.0}, {"a": 1.0}], [0, 1])
    made = {(i, v) for i, model in enumerate(ev.models) for v in model.records.values()}
    assert made == {(0, ("record", 1.0)), (0, ("record", 2.0)), (1, ("record", 2.0))}     # (1, a=1) failed
    assert [model.passby_count for model in ev.models] == [2, 1] and ev._pool.calls == 1
    ev.prefetch_many(effect, [{"a": 1.0}, {"a": 2.0}], [0, 1])      # one left: its evaluation makes it
    assert [model.passby_count for model in ev.models] == [2, 1] and ev._pool.calls == 1
    ev._pool.fails = None
    ev.prefetch_many(effect, [{"a": 1.0}, {"a": 3.0}], [0, 1])      # the one left and a new point
    assert ev.models[1].records[effect.record_key({"a": 1.0})] == ("record", 1.0)
    assert [model.passby_count for model in ev.models] == [3, 3] and ev._pool.calls == 2


def test_the_difference_map_makes_each_jacobian_s_points_at_once_and_scipy_s_iterates_stay():
    from types import SimpleNamespace

    from scipy.optimize import least_squares

    def residual(u):
        return np.array([u[0] - 0.3, 2.0 * (u[1] - 0.6), u[0] * u[1] - 0.2])

    plain = least_squares(residual, [0.5, 0.5], bounds=(0.0, 1.0), diff_step=1e-3)
    batches, calls, left = [], [], [5]

    def fun(u):
        if left[0] <= 0:
            raise StopIteration
        left[0] -= 1
        calls.append(tuple(u))
        return residual(u)

    ev = SimpleNamespace(prefetch_many=lambda effect, points, runs: batches.append([p["u"] for p in points]))
    batched = least_squares(residual, [0.5, 0.5], bounds=(0.0, 1.0), diff_step=1e-3,
                            workers=E.Evaluator.difference_map(ev, None, lambda u: {"u": tuple(u)}, [0]))
    np.testing.assert_array_equal(batched.x, plain.x)              # the same iterates, to the last digit
    assert batched.nfev == plain.nfev and len(batches) == plain.njev and all(len(b) == 2 for b in batches)
    batches.clear()
    map_like = E.Evaluator.difference_map(ev, None, lambda u: {"u": tuple(u)}, [0], lambda: left[0])
    with pytest.raises(StopIteration):                  # a budget of 5: f0, J (2 points), f1, one point of J
        least_squares(fun, [0.5, 0.5], bounds=(0.0, 1.0), diff_step=1e-3, workers=map_like)
    assert [len(b) for b in batches] == [2, 1]                      # no point made beyond the budget
    assert [p for b in batches for p in b] == calls[1:3] + calls[4:]  # the points scipy then evaluates


def _tenfold_but_two(x):
    if x == 2:
        raise RuntimeError("SolverError: the pass-by did not converge")
    return 10 * x


def test_on_a_dask_cluster_a_batch_keeps_what_it_made_too():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) \
            as cluster, distributed.Client(cluster) as client:
        ev = E.Evaluator.__new__(E.Evaluator)
        ev.workers, ev._client, ev._pool = 2, client, None
        assert ev._map_kept(_tenfold_but_two, [(1,), (2,), (3,)]) == [10, None, 30]
