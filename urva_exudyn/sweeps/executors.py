"""Where the cases run: a local process pool (:mod:`urva_exudyn.processes`) or a Dask cluster."""
from __future__ import annotations

import contextlib
import math
import os
import sys
import time
from collections.abc import Mapping

from ..errors import InputError
from ..processes import Outcome, error_text, run_tasks
from .spec import RESERVED_COLUMNS, Case, SweepSpec, resolve_function

__all__ = ["run_local", "CONNECT_TIMEOUT_S", "connect", "run_dask"]

#: how long :func:`connect` waits for a Dask scheduler by default, in s
CONNECT_TIMEOUT_S = 10.0

# -- running one case (in the worker) ------------------------------------------

def _scalar(value):
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()  # numpy scalars
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    raise TypeError(f"result values must be numbers, booleans, strings or None, got {type(value).__name__}")


def _peak_memory_mib() -> float | None:
    try:
        import resource
    except ImportError:  # not on this platform
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 1024.0 if sys.platform != "darwin" else peak / 2**20


def _run_one(function: str, scenario_path: str, overrides: dict) -> dict:
    """Run one case where it is called (a worker): never raises for an ordinary exception.

    Returns ``{"status", "results", "wall_time_s", "peak_memory_mib", "host", "pid"}``;
    ``status`` is ``"ok"`` or ``"error: <Type>: <message>"``.
    """
    start = time.perf_counter()
    results: dict = {}
    try:
        raw = resolve_function(function)(scenario_path, dict(overrides))
        if not isinstance(raw, Mapping):
            raise TypeError(f"the case function must return a dict of scalars, got {type(raw).__name__}")
        for key, value in raw.items():
            if not isinstance(key, str) or not key:
                raise TypeError(f"result names must be non-empty strings, got {key!r}")
            if key in RESERVED_COLUMNS or key in overrides:
                raise ValueError(f"result {key!r} has the name of a table column")
            results[key] = _scalar(value)
        status = "ok"
    except Exception as exc:  # noqa: BLE001 - a failing case is recorded, the sweep goes on
        status = f"error: {error_text(exc)}"
        results = {}
    return {"status": status, "results": results, "wall_time_s": time.perf_counter() - start,
            "peak_memory_mib": _peak_memory_mib(), "host": os.uname().nodename if hasattr(os, "uname")
            else "", "pid": os.getpid()}


def _failed(error: str) -> dict:
    return {"status": f"error: {error}", "results": {}, "wall_time_s": None, "peak_memory_mib": None}


def run_local(spec: SweepSpec, pending: list[Case], workers: int, on_done) -> None:
    """Every pending case in a fresh spawned process, ``workers`` at a time (:func:`run_tasks`);
    a process that dies fails its own case only.

    Parameters
    ----------
    spec : SweepSpec
        The sweep (case function and scenario).
    pending : list of Case
        The cases to run.
    workers : int
        Processes at a time (>= 1).
    on_done : callable
        ``on_done(case, outcome)``, called in this process as each case ends;
        ``outcome`` is a dict with ``status`` (``"ok"`` or ``"error: ..."``),
        ``results``, ``wall_time_s`` (s) and ``peak_memory_mib`` (MiB), and
        the worker's ``host`` and ``pid`` when the worker returned (not when
        it died).
    """
    def done(index: int, outcome: Outcome) -> None:
        on_done(pending[index], outcome.value if outcome.ok else _failed(outcome.error))

    run_tasks(_run_one, [(spec.function, str(spec.scenario), case.overrides) for case in pending], done,
              workers=workers, tasks_per_worker=1)


def _outcome(future) -> dict:
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - the worker itself died (memory, signal, lost)
        return _failed(f"{error_text(exc)} (the worker died: out of memory?)")


def connect(scheduler: str, timeout_s: float | None = None):
    """A ``dask.distributed.Client`` for a running scheduler; an InputError naming the address
    when dask is not installed or the scheduler cannot be reached within ``timeout_s``.

    Parameters
    ----------
    scheduler : str
        The scheduler address, e.g. ``tcp://host:8786``.
    timeout_s : float, optional
        How long to wait for the scheduler, in s (default :data:`CONNECT_TIMEOUT_S`).

    Returns
    -------
    dask.distributed.Client
        A client (not set as Dask's default).

    Raises
    ------
    InputError
        When dask.distributed is not installed, the address is empty, or the
        scheduler cannot be reached in time.
    """
    try:
        from dask.distributed import Client
    except ImportError:
        raise InputError("needs dask.distributed, which is not installed (pip install 'dask[distributed]')",
                         field="--scheduler", value=scheduler) from None
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise InputError("must be a scheduler address like tcp://host:8786", field="--scheduler",
                         value=scheduler)
    if timeout_s is None:
        timeout_s = CONNECT_TIMEOUT_S
    try:
        return Client(scheduler, timeout=timeout_s, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError for a bad address
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError(f"cannot reach the Dask scheduler within {timeout_s:g} s ({detail}); "
                         "is `dask scheduler` running there and the port open?",
                         field="--scheduler", value=scheduler) from None


def run_dask(spec: SweepSpec, pending: list[Case], client, on_done) -> None:
    """Every pending case as one task on a Dask cluster; ``on_done`` as each one completes.

    A case whose workers all die (after Dask's retries) is reported as
    failed (``KilledWorker``).  On any exception here (Ctrl-C included) the
    tasks not yet done are cancelled and the exception goes on.

    Parameters
    ----------
    spec : SweepSpec
        The sweep (case function and scenario).
    pending : list of Case
        The cases to run.
    client : dask.distributed.Client
        A client of the cluster (:func:`connect`).
    on_done : callable
        ``on_done(case, outcome)``, called in this process as each case ends
        (``outcome`` as for :func:`run_local`).
    """
    from dask.distributed import as_completed
    futures = {}
    try:
        for case in pending:
            future = client.submit(_run_one, spec.function, str(spec.scenario), case.overrides,
                                   key=f"urva-case-{case.case_id}-{time.time_ns()}", pure=False)
            futures[future] = case
        for future in as_completed(list(futures), loop=client.loop):
            case = futures.pop(future)
            on_done(case, _outcome(future))
            future.release()
    except BaseException:
        with contextlib.suppress(Exception):
            client.cancel(list(futures))
        raise
