"""Running (or resuming) a sweep: :func:`run_sweep` (see :mod:`urva_exudyn.sweeps`)."""
from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..files import write_json
from .executors import connect, run_dask, run_local
from .spec import Case, load_sweep, resolve_function
from .table import read_done, table_format, write_table

__all__ = ["SweepResult", "run_sweep"]

#: the table is rewritten after a case unless the last rewrite was less than this many times its
#: own duration ago (a small table after every case; a huge one costs at most ~5 % of the time)
_TABLE_REWRITE_RATIO = 20.0


@dataclass(frozen=True)
class SweepResult:
    """What a sweep did and where its table is.

    Attributes
    ----------
    name : str
        The sweep's name.
    output : pathlib.Path
        Its output folder.
    csv_path : pathlib.Path
        ``output/results.csv``.
    table_path : pathlib.Path or None
        The Parquet or HDF5 twin of the CSV, None when CSV only.
    table_format : str
        ``"parquet"``, ``"hdf5"`` or ``"csv"``.
    columns : tuple of str
        The table's columns: ``case_id``, the parameters, ``status``, the results.
    rows : tuple of dict
        One per finished case (this call or an earlier one), in sweep order.
    total : int
        Cases in the sweep.
    computed : int
        Cases run in this call that finished ok.
    skipped : int
        Cases found finished ok from an earlier run.
    failed : int
        Cases run in this call that failed.
    wall_time_s : float
        Wall time of this call, in s.
    peak_memory_mib : float or None
        The largest peak resident memory of a worker in this call, in MiB
        (None when no case reported one).
    """

    name: str
    output: Path
    csv_path: Path
    table_path: Path | None          # the Parquet or HDF5 twin of the CSV, None if CSV only
    table_format: str                # "parquet", "hdf5" or "csv"
    columns: tuple[str, ...]
    rows: tuple[dict, ...]           # one per case, in sweep order
    total: int
    computed: int                    # cases run in this call that finished ok
    skipped: int                     # cases found finished ok from an earlier run
    failed: int                      # cases run in this call that raised
    wall_time_s: float
    peak_memory_mib: float | None    # the largest peak resident memory of a worker, this call

    def text(self) -> str:
        """A short human-readable summary."""
        table = f"{self.csv_path}" + (f" and {self.table_path} ({self.table_format})" if self.table_path
                                       else " (CSV only: neither pyarrow nor h5py is installed)")
        lines = [f"sweep {self.name}: {self.total} cases, {self.computed} computed, "
                 f"{self.skipped} skipped (already done), {self.failed} failed, {self.wall_time_s:.1f} s",
                 f"table: {table}"]
        if self.peak_memory_mib is not None:
            lines.append(f"largest worker peak memory: {self.peak_memory_mib:.0f} MiB")
        for row in self.rows:
            if row["status"] != "ok":
                lines.append(f"  case {row['case_id']}: {row['status']}")
        return "\n".join(lines)


# -- the sweep -----------------------------------------------------------------

@contextlib.contextmanager
def _sigterm_as_interrupt():
    """While a sweep runs in the main thread, SIGTERM stops it like Ctrl-C (workers stopped)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_sweep(sweep_path: str | Path, *, scheduler: str | None = None, workers: int | None = None,
          quiet: bool = False, scheduler_timeout_s: float | None = None) -> SweepResult:
    """Run (or resume) the sweep of a sweep file; see the module doc for the file and the outputs.

    ``scheduler``: a Dask scheduler address (``tcp://host:port``); None: a local process pool of
    ``workers`` processes (default: the CPU count).  Cases already finished ok (their case file
    exists) are skipped; every finished case is persisted at once.  SIGTERM stops the sweep like
    Ctrl-C (``KeyboardInterrupt``); once the cases have started, the table and ``sweep.json`` are
    written however their run ends.

    Parameters
    ----------
    sweep_path : str or pathlib.Path
        The sweep file.
    scheduler : str, optional
        A Dask scheduler address; None for the local process pool.
    workers : int, optional
        Processes of the local pool (>= 1; at most one per pending case); None
        for the CPU count.  Not allowed with ``scheduler``.
    quiet : bool, optional
        No progress bar.
    scheduler_timeout_s : float, optional
        How long to wait for the Dask scheduler, in s (default
        :data:`urva_exudyn.sweeps.executors.CONNECT_TIMEOUT_S`).

    Returns
    -------
    SweepResult
        The counts, the table's rows and where it is.

    Raises
    ------
    InputError
        When the sweep file is not valid (:func:`~urva_exudyn.sweeps.spec.load_sweep`), the case
        function's ``check`` refuses a case, ``workers`` is given with ``scheduler`` or is not an
        integer >= 1, or the scheduler cannot be reached.
    """
    start = time.perf_counter()
    spec = load_sweep(sweep_path)
    if workers is not None:
        if scheduler is not None:
            raise InputError("is for the local process pool; a Dask cluster has its own workers",
                             field="--workers", value=workers)
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise InputError("must be an integer >= 1", field="--workers", value=workers)
    check = getattr(resolve_function(spec.function), "check", None)
    if callable(check):
        for case in spec.cases:
            check(str(spec.scenario), dict(case.overrides))
    client = connect(scheduler, scheduler_timeout_s) if scheduler is not None else None

    fmt = table_format()
    done = read_done(spec)
    skipped = sum(1 for record in done.values() if record["status"] == "ok")
    pending = [case for case in spec.cases if done.get(case.case_id, {}).get("status") != "ok"]
    counts = {"computed": 0, "failed": 0}
    peaks: list[float] = []
    last_write = [0.0, 0.0]  # when the table was last written, and how long that took

    from tqdm import tqdm
    progress = tqdm(total=len(spec.cases), initial=skipped, disable=quiet, unit="case",
                    desc=f"sweep {spec.name}", dynamic_ncols=True)

    def on_done(case: Case, outcome: dict) -> None:
        clash = [key for key in outcome["results"] if key in spec.parameters]
        if clash and outcome["status"] == "ok":
            outcome = {**outcome, "results": {},
                       "status": f"error: ValueError: result {clash[0]!r} has the name of a parameter column"}
        record = {"case_id": case.case_id, "overrides": case.overrides, "status": outcome["status"],
                  "results": outcome["results"], "function": spec.function,
                  "scenario": str(spec.scenario), "scenario_hash": spec.scenario_hash,
                  "wall_time_s": outcome.get("wall_time_s"), "peak_memory_mib": outcome.get("peak_memory_mib"),
                  "host": outcome.get("host"), "pid": outcome.get("pid")}
        write_json(spec.output / "cases" / f"{case.case_id}.json", record)
        done[case.case_id] = record
        counts["computed" if record["status"] == "ok" else "failed"] += 1
        if record["peak_memory_mib"] is not None:
            peaks.append(record["peak_memory_mib"])
        progress.update(1)
        now = time.monotonic()
        if now - last_write[0] >= _TABLE_REWRITE_RATIO * last_write[1]:
            write_table(spec, done, fmt)
            last_write[:] = [time.monotonic(), time.monotonic() - now]

    spec.output.mkdir(parents=True, exist_ok=True)
    try:
        with _sigterm_as_interrupt():
            if pending and client is not None:
                run_dask(spec, pending, client, on_done)
            elif pending:
                run_local(spec, pending, min(workers or os.cpu_count() or 1, len(pending)), on_done)
    finally:
        progress.close()
        if client is not None:
            with contextlib.suppress(Exception):
                client.close()
        columns, rows = write_table(spec, done, fmt)
        wall = time.perf_counter() - start
        write_json(spec.output / "sweep.json", {
            "name": spec.name, "sweep_file": str(spec.source.resolve()), "scenario": str(spec.scenario),
            "scenario_hash": spec.scenario_hash, "function": spec.function,
            "executor": scheduler or f"local process pool ({workers or os.cpu_count()} workers)",
            "table_format": fmt, "total": len(spec.cases), "finished": len(rows),
            "computed": counts["computed"], "skipped": skipped, "failed": counts["failed"],
            "wall_time_s": wall, "peak_memory_mib": max(peaks) if peaks else None})
    twin = {"parquet": spec.output / "results.parquet", "hdf5": spec.output / "results.h5"}.get(fmt)
    return SweepResult(name=spec.name, output=spec.output, csv_path=spec.output / "results.csv",
                       table_path=twin, table_format=fmt, columns=tuple(columns), rows=tuple(rows),
                       total=len(spec.cases), computed=counts["computed"], skipped=skipped,
                       failed=counts["failed"], wall_time_s=wall,
                       peak_memory_mib=max(peaks) if peaks else None)
