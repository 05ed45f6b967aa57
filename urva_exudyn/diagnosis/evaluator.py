"""The runs of a measurement against the model: the whole measured span, alignment, gaps of any effect.

:class:`Evaluator` holds one :class:`~urva_exudyn.diagnosis.model.RunModel`
per measured run and evaluates the gap (:mod:`~urva_exudyn.diagnosis.gap`) of
any effect, or combination of effects, on any of them.

The whole measured record (:meth:`Evaluator.fit_spans`).  The scenario's own
``[simulation]`` settings give a first, often shorter, pass-by.  Each run is
aligned with it (a coarse first alignment: the shift searched over the whole
record); that places the measured record on the simulation's clock,
``[t0 - shift, t1 - shift]``.  Where the pass-by does not cover it, the run's
scenario gets a new ``simulation.settle_distance_m`` (the travel before the
leading wheel meets the step: the settle follows from the record's start)
and ``simulation.duration_s`` (the decay follows from the record's end), each
with :data:`SPAN_MARGIN_S` to spare, and is simulated again; the alignment is
searched again over the whole record against the new pass-by.  This repeats
(at most :data:`SPAN_ITERATIONS` times) until the span covers the record.

Span limit: a pass-by is at most :data:`MAX_SPAN_S` long.  A longer record
is simulated from :data:`LIMITED_SETTLE_S` before the leading wheel meets the
step, for ``MAX_SPAN_S``; outside that span the model is silent (zero), and
the gap map gets the windows ``unsimulated_before`` / ``unsimulated_after``
over the rest: measured energy there is gap, never dropped
(:attr:`~urva_exudyn.diagnosis.gap.GapMap.silent_share`).

Every later evaluation aligns within one sample of an anchor: the run's
shift, or the one its effect's fit found (:meth:`Evaluator.set_anchor`; the
fit searches the alignment over the whole record at its grid points and at
its result, :func:`~urva_exudyn.diagnosis.fit.fit_effect`, since an effect
that changes the record much can move the best shift by many samples: 6.9 ms
for a four-sleeper void on a campaign 17 dB off the base model).  The
base pass-bys of all runs are simulated in parallel (worker processes, or a
Dask cluster given by ``scheduler``), as are the pass-bys of an effect on
several runs (:meth:`Evaluator.prefetch`) and those of several parameter
points at once, a fit's grid or a finite-difference Jacobian
(:meth:`Evaluator.prefetch_many`, :meth:`Evaluator.difference_map`), so that
no worker waits for another's slower run.
"""
from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping, Sequence

import numpy as np

from .align import DEFAULT_BAND_HZ, align_run
from .gap import DEFAULT_BANDS_HZ, RunGap, run_gap
from .journal import NO_JOURNAL
from .model import NONE, Effect, RunModel, SimRecord, base_passby_job, records_job

__all__ = ["Evaluator", "MAX_SPAN_S", "SPAN_MARGIN_S", "SPAN_ITERATIONS", "LIMITED_SETTLE_S", "COVER_SAMPLES", "Span",
           "padded_record"]

#: the longest pass-by simulated for one run, in s (a longer record: the rest gets unsimulated windows)
MAX_SPAN_S = 6.0
#: simulated beyond each end of the measured record, in s
SPAN_MARGIN_S = 0.05
#: a pass-by that misses at most this many samples of the measured record at an end covers it (zeros there)
COVER_SAMPLES = 2
#: at most this many re-simulations while the span and the alignment settle
SPAN_ITERATIONS = 3
#: a record longer than MAX_SPAN_S is simulated from this long before the leading wheel meets the step, in s
LIMITED_SETTLE_S = 0.5


@dataclasses.dataclass(frozen=True)
class Span:
    """The span a run's pass-by simulates, on the simulation's clock.

    Attributes
    ----------
    start_s, end_s : float
        First and last simulated time, in s.
    measured_start_s, measured_end_s : float
        The measured record's ends on the simulation's clock, in s.
    limited : bool
        True when the record is longer than :data:`MAX_SPAN_S` and the model is silent on part of it.
    iterations : int
        Pass-bys simulated to find the span (1: the scenario's own covered the record).
    """

    start_s: float
    end_s: float
    measured_start_s: float
    measured_end_s: float
    limited: bool
    iterations: int

    @property
    def covers(self) -> bool:
        """True when the simulated span covers the measured record."""
        return self.start_s <= self.measured_start_s + 1e-9 and self.end_s >= self.measured_end_s - 1e-9

    def to_json(self) -> dict:
        """The span as a dict of floats (s) and flags."""
        return {**dataclasses.asdict(self), "covers": self.covers}


def padded_record(record: SimRecord, start_s: float, end_s: float) -> SimRecord:
    """``record`` extended with zeros (the model silent) to cover ``[start_s, end_s]`` on its own grid.

    Parameters
    ----------
    record : SimRecord
        A simulated record on a uniform grid.
    start_s, end_s : float
        The span to cover, in s on the record's clock.

    Returns
    -------
    SimRecord
        The same record where it already covers the span; otherwise a longer
        one, zero outside the simulated samples.
    """
    t = np.asarray(record.time_s, dtype=float)
    dt = float(t[1] - t[0])
    before = max(0, int(math.ceil((t[0] - start_s) / dt - 1e-9)))
    after = max(0, int(math.ceil((end_s - t[-1]) / dt - 1e-9)))
    if before == 0 and after == 0:
        return record
    time_s = t[0] + dt * np.arange(-before, t.size + after)
    signals = {k: np.concatenate([np.zeros(before), np.asarray(v, dtype=float), np.zeros(after)])
               for k, v in record.signals.items()}
    return dataclasses.replace(record, time_s=time_s, signals=signals)


class Evaluator:
    """The runs of a measurement against the model: whole-record spans, alignment, gaps, caches.

    Parameters
    ----------
    measurement : Measurement
        The measured runs.
    scenario : Scenario
        The base scenario (each run's conditions and sensors are applied to it).
    band_hz : (float, float)
        Comparison band of the alignment, in Hz.
    bands_hz : (float, float)
        Range of the one-third-octave bands of the gap map, in Hz.
    rate_hz : float, optional
        Common sample rate of the comparison, in Hz (default: each run's own).
    workers : int, optional
        Worker processes for the pass-bys (default: min(2, CPUs)); 1 simulates in this process.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:port``): the pass-bys go to its cluster instead.
    whole_record : bool
        Simulate the whole span of every measured run (module docstring); False keeps the scenario's
        own pass-by, the measurement cut to the overlap.

    Raises
    ------
    InputError
        From the alignment (a channel silent in the band) or from ``scheduler`` (unreachable).
    """

    def __init__(self, measurement, scenario, *, band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
                 bands_hz: tuple[float, float] = DEFAULT_BANDS_HZ, rate_hz: float | None = None,
                 workers: int | None = None, scheduler: str | None = None, whole_record: bool = True):
        self.measurement = measurement
        self.runs = tuple(measurement.runs)
        self.band_hz, self.bands_hz = band_hz, bands_hz
        self.rate_hz = rate_hz
        self.workers = int(workers if workers is not None else min(2, os.cpu_count() or 1))
        self.scheduler = scheduler
        self._client = None
        if scheduler is not None:
            from ..sweeps.executors import connect
            self._client = connect(scheduler)
        self._pool = None
        self.evaluations = 0
        self._aligned: dict = {}
        self._anchors: dict = {}
        #: where the costly steps of a diagnosis are kept (:mod:`urva_exudyn.diagnosis.journal`)
        self.journal = NO_JOURNAL
        self.models = [RunModel(r, scenario) for r in self.runs]
        self.shift_s = [0.0] * len(self.runs)
        self.spans: list[Span | None] = [None] * len(self.runs)
        self._simulate_base(range(len(self.runs)))
        for i in range(len(self.runs)):
            self.shift_s[i] = self._search_shift(i)
        if whole_record:
            self.fit_spans()
        else:
            for i in range(len(self.runs)):
                self.spans[i] = self._span_of(i, iterations=1, limited=False)
        self.models = tuple(self.models)

    # -- the whole measured span
    def _search_shift(self, i: int) -> float:
        rec = NONE.apply(self.models[i], {})
        a = align_run(self.runs[i], rec.time_s, rec.signals, sim_quantities=rec.quantities,
                      band_hz=self.band_hz, rate_hz=self.rate_hz)
        return float(a.shift_s)

    def _simulated_s(self, i: int) -> tuple[float, float]:
        t = self.models[i].base_passby.time_s
        return float(t[0]), float(t[-1])

    def _measured_s(self, i: int) -> tuple[float, float]:
        run = self.runs[i]
        return float(run.time_s[0]) - self.shift_s[i], float(run.time_s[-1]) - self.shift_s[i]

    def _span_of(self, i: int, *, iterations: int, limited: bool) -> Span:
        (a, b), (m0, m1) = self._simulated_s(i), self._measured_s(i)
        return Span(a, b, m0, m1, limited, iterations)

    def fit_spans(self) -> None:
        """Find every run's simulated span and alignment (module docstring): re-simulate the runs whose
        pass-by does not cover the measured record, re-align, repeat."""
        todo = list(range(len(self.runs)))
        iterations = {i: 1 for i in todo}
        limited = {i: False for i in todo}
        for _ in range(SPAN_ITERATIONS):
            changed = []
            for i in todo:
                target = self._target_span(i)
                if target is None:
                    continue
                start, duration, limited[i] = target
                model = self.models[i]
                sim = model.scenario.simulation
                settle = max(0.0, sim.settle_distance_m - model.speed_m_s * start)
                moved = (sim.settle_distance_m - settle) / max(model.speed_m_s, 1e-12)   # the new clock's 0 on the old
                new = dataclasses.replace(model.scenario, simulation=dataclasses.replace(
                    sim, settle_distance_m=settle, duration_s=duration + max(0.0, start - moved)))
                counted = model.passby_count
                self.models[i] = RunModel(self.runs[i], new)
                self.models[i].passby_count = counted          # the coarse pass-bys count too
                self.shift_s[i] += moved
                iterations[i] += 1
                changed.append(i)
            if not changed:
                break
            self._simulate_base(changed)
            for i in changed:
                self.shift_s[i] = self._search_shift(i)
            todo = changed
        for i in range(len(self.runs)):
            self.spans[i] = self._span_of(i, iterations=iterations[i], limited=limited[i])

    def _target_span(self, i: int):
        """(start on the current clock, duration, limited) of the pass-by run i needs, or None when the
        current one covers the record."""
        (a, b), (m0, m1) = self._simulated_s(i), self._measured_s(i)
        tolerance = COVER_SAMPLES / self.runs[i].rate_hz
        if a <= m0 + tolerance and b >= m1 - tolerance:
            return None
        start, end = m0 - SPAN_MARGIN_S, m1 + SPAN_MARGIN_S
        limited = end - start > MAX_SPAN_S
        if limited:
            phases = self.models[i].base_passby.phase_times_s(self.models[i].scenario.vehicle.leading_contact.name)
            encounter = float(phases[0]) if phases is not None else a
            start = max(start, encounter - LIMITED_SETTLE_S)
            end = start + MAX_SPAN_S
            if abs(start - a) < 0.5 * SPAN_MARGIN_S and abs(end - b) < 0.5 * SPAN_MARGIN_S:
                return None
        return start, end - start, limited

    # -- parallel pass-bys
    def _map(self, function, tasks: list[tuple]) -> list:
        if self._client is not None:
            futures = [self._client.submit(function, *task, pure=False) for task in tasks]
            return self._client.gather(futures)
        if self.workers < 2 or len(tasks) < 2:
            return [function(*task) for task in tasks]
        return self._local_pool().map(function, tasks)

    def _local_pool(self):
        if self._pool is None:
            from ..processes import ProcessPool
            self._pool = ProcessPool(self.workers)
        return self._pool

    def _map_kept(self, function, tasks: list[tuple]) -> list:
        """:meth:`_map`, with None in place of a task that failed (not raised: a batch made ahead of
        its evaluations meets the error again where the record is made alone)."""
        if self._client is not None:
            futures = [self._client.submit(function, *task, pure=False) for task in tasks]
            self._client.gather(futures, errors="skip")
            return [f.result() if f.status == "finished" else None for f in futures]
        out = [None] * len(tasks)

        def keep(index, outcome):
            if outcome.ok:
                out[index] = outcome.value

        self._local_pool().run(function, tasks, keep)
        return out

    def _simulate_base(self, runs) -> None:
        runs = [i for i in runs if not self.models[i].has_passby(("none",))]
        for i, pb in zip(runs, self._map(base_passby_job, [(self.models[i],) for i in runs])):
            self.models[i].store_passby(("none",), pb)

    def _missing(self, effect: Effect, points: Sequence[Mapping[str, float]], runs: Sequence[int]) -> dict:
        """Record key -> (values, the runs without that record), for each distinct point."""
        todo = {}
        for values in points:
            key = effect.record_key(values)
            missing = tuple(i for i in dict.fromkeys(runs) if not self.models[i].has_record(key))
            if missing and key not in todo:
                todo[key] = (dict(values), missing)
        return todo

    def prefetch(self, effect: Effect, values: Mapping[str, float], runs: Sequence[int]) -> None:
        """Simulate the missing pass-bys of a pass-by effect for several runs at once (worker processes
        or the Dask cluster).

        Parameters
        ----------
        effect : Effect
            The effect (nothing is done unless it needs a pass-by).
        values : mapping of str to float
            Its parameter values (SI units).
        runs : sequence of int
            Indices of the runs.
        """
        if not effect.needs_passby or (self.workers < 2 and self._client is None):
            return
        self._make_passbys(effect, [values], runs, keep_going=False)

    def _make_passbys(self, effect: Effect, points: Sequence[Mapping[str, float]], runs: Sequence[int], *,
                      keep_going: bool) -> None:
        """The missing pass-bys of a pass-by effect at ``points`` on ``runs``, in the workers (at least two,
        or a Dask cluster), stored in the runs' caches; ``keep_going``: a failed one is left out, not raised."""
        tasks = {(key, i): ((self.models[i],), effect, values)
                 for key, (values, missing) in self._missing(effect, points, runs).items() for i in missing}
        if len(tasks) < 2 and self._client is None:
            return
        ensure = getattr(effect, "ensure_inner", None)      # a combination: the first effect's pass-by, once
        if ensure is not None:
            for i in dict.fromkeys(i for _, i in tasks):
                ensure(self.models[i])
        records = (self._map_kept if keep_going else self._map)(records_job, list(tasks.values()))
        for (key, i), record in zip(tasks, records):
            if record is not None:
                self.models[i].store_record(key, record[0])
                self.models[i].passby_count += 1

    def prefetch_many(self, effect: Effect, points: Sequence[Mapping[str, float]], runs: Sequence[int]) -> None:
        """Make the missing records of ``effect`` at several parameter points on ``runs`` at once, ahead of
        their evaluations (a fit's grid, a finite-difference Jacobian): every missing pass-by in one batch
        for the workers (or the Dask cluster), so that no worker waits for the slowest run of a point; a
        soil effect through :meth:`prefetch_points`.  A pass-by that fails here is left to the evaluation,
        which makes it again and meets the error there; the records are those the evaluations would make.

        Parameters
        ----------
        effect : Effect
            The effect.
        points : sequence of mapping
            Parameter values (SI units), one set per point.
        runs : sequence of int
            Indices of the runs.
        """
        if self.workers < 2 and self._client is None:
            return
        if not effect.needs_passby:
            self.prefetch_points(effect, points, runs)
            return
        self._make_passbys(effect, points, runs, keep_going=True)

    def difference_map(self, effect: Effect, values_of, runs: Sequence[int], left=None):
        """A map-like callable for ``scipy.optimize.least_squares(..., workers=...)``: the points of a
        finite-difference Jacobian made at once (:meth:`prefetch_many`), then evaluated one by one in
        their order, as scipy's own ``map`` would.

        Parameters
        ----------
        effect : Effect
            The effect fitted.
        values_of : callable
            The refinement's coordinates ``x`` -> parameter values (SI units), as its residual function
            maps them.
        runs : sequence of int
            Indices of the runs the residual function evaluates.
        left : callable, optional
            ``left()`` -> evaluations left in the refinement's budget: no more points than that are made.

        Returns
        -------
        callable
            ``map_like(function, xs)`` -> ``[function(x) for x in xs]``.
        """
        def map_like(function, xs):
            xs = list(xs)
            n = len(xs) if left is None else max(0, min(len(xs), int(left())))
            self.prefetch_many(effect, [values_of(x) for x in xs[:n]], runs)
            return [function(x) for x in xs]

        return map_like

    def prefetch_points(self, effect: Effect, points: Sequence[Mapping[str, float]], runs: Sequence[int]) -> None:
        """Make the missing records of an effect that reuses the base pass-by (a soil effect) at several
        parameter points at once: one task per point with all of ``runs`` (so that they share the soil's
        tables in one process), in the worker processes or the Dask cluster.

        Parameters
        ----------
        effect : Effect
            The effect (nothing is done if it needs a pass-by of its own: :meth:`prefetch`).
        points : sequence of mapping
            Parameter values (SI units), one set per point.
        runs : sequence of int
            Indices of the runs.
        """
        if effect.needs_passby or (self.workers < 2 and self._client is None):
            return
        todo = self._missing(effect, points, runs)
        if len(todo) < 2 and self._client is None:
            return
        tasks = [(tuple(self.models[i] for i in missing), effect, values) for values, missing in todo.values()]
        for (key, (_, missing)), records in zip(todo.items(), self._map(records_job, tasks)):
            for i, record in zip(missing, records):
                self.models[i].store_record(key, record)

    def close(self) -> None:
        """Stop the worker processes (and leave the Dask cluster)."""
        if self._pool is not None:
            self._pool.close()
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None

    # -- gaps
    def anchor_s(self, effect: Effect, i: int) -> float:
        """The shift that ``effect``'s evaluations of run ``i`` align near: the first of its
        :attr:`~urva_exudyn.diagnosis.model.Effect.alignment_keys` anchored (:meth:`set_anchor`), else the
        run's shift.

        Parameters
        ----------
        effect : Effect
            The effect.
        i : int
            The run's index.

        Returns
        -------
        float
            The shift, s.
        """
        for key in effect.alignment_keys:
            shift = self._anchors.get((key, i))
            if shift is not None:
                return shift
        return self.shift_s[i]

    def set_anchor(self, effect: Effect, i: int, shift_s: float) -> None:
        """Anchor ``effect``'s later evaluations of run ``i`` at ``shift_s`` (s; its first alignment key).

        Parameters
        ----------
        effect : Effect
            The effect.
        i : int
            The run's index.
        shift_s : float
            The shift, s.
        """
        self._anchors[(effect.alignment_keys[0], i)] = float(shift_s)

    def anchors(self) -> dict:
        """A copy of every anchor set so far (:meth:`set_anchor`), for :meth:`restore_anchors`.

        Returns
        -------
        dict
            (alignment key, run index) -> shift, s.
        """
        return dict(self._anchors)

    def restore_anchors(self, anchors: Mapping) -> None:
        """Make ``anchors`` (from :meth:`anchors`) the anchors set so far.

        Parameters
        ----------
        anchors : mapping
            (alignment key, run index) -> shift, s.
        """
        self._anchors = dict(anchors)

    def journaled(self, label: str, compute):
        """``compute()``, or its result read back from :attr:`journal` (:meth:`Journal.step`).

        Parameters
        ----------
        label : str
            What the step is.
        compute : callable
            ``compute() -> result``.

        Returns
        -------
        object
            The step's result.
        """
        return self.journal.step(label, compute, self)

    def aligned(self, effect: Effect, values: Mapping[str, float], i: int, *, search: bool = False):
        """The run ``i`` aligned with ``effect`` at ``values``, and the simulation's contact phase times.

        Parameters
        ----------
        effect : Effect
            The effect (``NONE``: the base model).
        values : mapping of str to float
            Its parameter values (SI units).
        i : int
            The run's index.
        search : bool
            Search the shift over the whole record (default: within one sample of the effect's anchor,
            :meth:`anchor_s`).

        Returns
        -------
        (Aligned, tuple)
            The aligned record (the simulation zero-padded over the measured span it does not simulate)
            and the contact phase times of the wheels, leading wheel first (s, simulation's clock).
        """
        anchor = None if search else self.anchor_s(effect, i)
        key = (effect.record_key(values), i, anchor)
        if key in self._aligned:
            return self._aligned[key]
        rec = effect.apply(self.models[i], values)
        m0, m1 = self._measured_s(i)
        rec = padded_record(rec, m0, m1)
        run = self.runs[i]
        options = dict(band_hz=self.band_hz, rate_hz=self.rate_hz)
        if not search:
            options.update(expected_shift_s=anchor, max_shift_s=1.0 / run.rate_hz)
        a = align_run(run, rec.time_s, rec.signals, sim_quantities=rec.quantities, **options)
        self._aligned[key] = (a, rec.phase_times_s)
        return self._aligned[key]

    def simulated_span_s(self, i: int) -> tuple[float, float]:
        """First and last simulated time of run ``i`` (s, simulation's clock).

        Parameters
        ----------
        i : int
            Index of the run.

        Returns
        -------
        (float, float)
            The first and last time of the run's base pass-by, s.
        """
        return self._simulated_s(i)

    def gap_of(self, effect: Effect, values: Mapping[str, float], i: int, *, search: bool = False) -> RunGap:
        """The cells of run ``i`` with ``effect`` at ``values`` (:func:`~urva_exudyn.diagnosis.gap.run_gap`).

        Parameters
        ----------
        effect : Effect
            The effect.
        values : mapping of str to float
            Its parameter values (SI units).
        i : int
            The run's index.
        search : bool
            Align over the whole record (:meth:`aligned`).

        Returns
        -------
        RunGap
            The run's cells, with windows outside the simulated span named ``unsimulated_*``.
        """
        a, phases = self.aligned(effect, values, i, search=search)
        return run_gap(a, phases, run=self.runs[i].name, bands_hz=self.bands_hz,
                       simulated_s=self._simulated_s(i))

    def gaps(self, effect: Effect, values: Mapping[str, float], runs: Sequence[int], *,
             search: bool = False) -> list[RunGap]:
        """:meth:`gap_of` for several runs (their pass-bys first simulated in parallel); counts one evaluation.

        Parameters
        ----------
        effect : Effect
            The effect.
        values : mapping of str to float
            Its parameter values (SI units).
        runs : sequence of int
            Indices of the runs.
        search : bool
            Align over the whole record (:meth:`aligned`).

        Returns
        -------
        list of RunGap
            One per run, in the order given.
        """
        self.evaluations += 1
        self.prefetch(effect, values, runs)
        return [self.gap_of(effect, values, i, search=search) for i in runs]

    def ground_distance_m(self) -> dict:
        """Distance from the track centreline (m) of every ground sensor, by name."""
        return {s.name: abs(s.y_m) for r in self.runs for s in r.sensors if s.on_ground}

    @property
    def has_vehicle_sensor(self) -> bool:
        """True when some run has a sensor on a vehicle body."""
        return any(not s.on_ground for r in self.runs for s in r.sensors)

    @property
    def passby_count(self) -> int:
        """Pass-bys simulated so far, over all runs."""
        return sum(m.passby_count for m in self.models)
