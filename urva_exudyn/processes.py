"""One local process pool, used by the sweeps and by the diagnosis.

:class:`ProcessPool` runs ``function(*arguments)`` for every task in spawned
worker processes, at most ``workers`` at a time, and calls ``on_done(index,
outcome)`` in the calling process as each one ends.  It is deliberately small
and strict about failure:

* a task that raises is a failed task (``outcome.ok`` false, the message in
  ``outcome.error``), not a broken pool;
* a worker that dies (killed, out of memory) fails only the task it was
  running, and a fresh worker takes the next one;
* on Linux every worker dies with the calling process, so a ``kill -9`` of a
  sweep leaves nothing computing; workers ignore Ctrl-C, which the caller
  handles: on any exit other than completion (Ctrl-C, SIGTERM, an error in
  ``on_done``) the running workers are terminated and joined;
* each worker runs its linear algebra on one thread (:data:`WORKER_THREADS`:
  ``OPENBLAS_NUM_THREADS`` and its kin set to 1 for the workers unless the
  caller's environment sets them): ``workers`` processes then fill as many
  cores, where the default of one BLAS thread per core in every process puts
  several threads on each core (``benchmarks/bench_worker_threads.py``);
* ``tasks_per_worker=1`` starts a fresh interpreter for every task (a sweep:
  whatever a case allocates goes back to the system when it ends, so memory
  per worker is that of one case); ``None`` keeps workers for the whole call
  (the diagnosis: many short pass-bys, the imports paid once per worker).

Functions and arguments must be picklable; the function is looked up by its
module and name in the worker.
"""
from __future__ import annotations

import collections
import contextlib
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from multiprocessing.connection import wait

__all__ = ["Outcome", "error_text", "ProcessPool", "TaskFailed", "run_tasks", "WORKER_THREADS"]

#: environment of the worker processes where the caller's does not set these: one thread each for the
#: linear algebra (OpenBLAS, OpenMP, MKL)
WORKER_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@dataclass(frozen=True)
class Outcome:
    """What one task gave: its return value, or the error that ended it.

    Attributes
    ----------
    value : object
        The task's return value (None when it failed).
    error : str or None
        ``"<Type>: <message>"`` of the exception it raised, or how its worker
        died; None when it succeeded.
    ok : bool
        True when the task succeeded (``error`` is None).
    """

    value: object = None
    error: str | None = None      # "<Type>: <message>", or how the worker died

    @property
    def ok(self) -> bool:
        """True when the task succeeded."""
        return self.error is None


def error_text(exc: BaseException) -> str:
    """``"<Type>: <message>"`` on one line (the message's whitespace collapsed).

    Parameters
    ----------
    exc : BaseException
        The exception.

    Returns
    -------
    str
        Its type name, then ``": "`` and its message when it has one.
    """
    message = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {message}" if message else type(exc).__name__


class ProcessPool:
    """Spawned worker processes that run tasks; see the module doc.

    Parameters
    ----------
    workers : int
        At most this many worker processes at a time (>= 1).
    tasks_per_worker : int or None
        Tasks a worker runs before it is replaced: 1 for a fresh process per
        task, None to keep the workers until :meth:`close`.

    Use it as a context manager, or call :meth:`close`; idle workers are kept
    between calls of :meth:`run`, so their imports are paid once.
    """

    def __init__(self, workers: int, *, tasks_per_worker: int | None = None):
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
        self.workers = workers
        self.tasks_per_worker = tasks_per_worker
        self._context = multiprocessing.get_context("spawn")
        self._idle: list[_Worker] = []

    def __enter__(self) -> "ProcessPool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Stop the idle workers."""
        while self._idle:
            self._idle.pop().stop()

    def run(self, function: Callable, tasks: Iterable[tuple], on_done: Callable[[int, Outcome], None]) -> None:
        """Run ``function(*task)`` for every task; ``on_done(index, outcome)`` as each one ends.

        Parameters
        ----------
        function : callable
            A module-level function (picklable by reference).
        tasks : iterable of tuple
            The positional arguments of each call.
        on_done : callable
            Called in this process with the task's index (its position in
            ``tasks``) and its :class:`Outcome`, in the order the tasks finish.
        """
        queue = collections.deque(enumerate(tasks))
        busy: dict = {}                 # connection -> (worker, task index)
        try:
            while queue or busy:
                while queue and len(busy) < self.workers:
                    worker = self._idle.pop() if self._idle else _Worker.start(self._context)
                    index, arguments = queue.popleft()
                    worker.connection.send((function, tuple(arguments)))
                    busy[worker.connection] = (worker, index)
                for connection in wait(list(busy)):
                    worker, index = busy.pop(connection)
                    try:
                        ok, payload = connection.recv()
                    except (EOFError, OSError):
                        outcome = Outcome(error=worker.death())
                        worker.stop()
                    else:
                        outcome = Outcome(value=payload) if ok else Outcome(error=payload)
                        worker.done += 1
                        if self.tasks_per_worker is not None and worker.done >= self.tasks_per_worker:
                            worker.stop()
                        else:
                            self._idle.append(worker)
                    on_done(index, outcome)
        finally:
            for worker, _ in busy.values():      # interrupted: nothing goes on computing
                worker.process.terminate()
                worker.stop()

    def map(self, function: Callable, tasks: Iterable[tuple]) -> list:
        """``[function(*task) for task in tasks]`` in the workers; the first failure raises
        :class:`TaskFailed`.

        Parameters
        ----------
        function : callable
            A module-level function (picklable by reference).
        tasks : iterable of tuple
            The positional arguments of each call.

        Returns
        -------
        list
            The return values, in the order of ``tasks``.

        Raises
        ------
        TaskFailed
            After every task has ended, when one or more failed; the message
            is the error of the first to fail.
        """
        results: dict[int, object] = {}
        errors: list[str] = []

        def done(index: int, outcome: Outcome) -> None:
            if outcome.ok:
                results[index] = outcome.value
            else:
                errors.append(outcome.error)

        self.run(function, tasks, done)
        if errors:
            raise TaskFailed(errors[0])
        return [results[i] for i in range(len(results))]


class TaskFailed(RuntimeError):
    """A task of :meth:`ProcessPool.map` raised or its worker died (the message says which)."""


def run_tasks(function: Callable, tasks: Iterable[tuple], on_done: Callable[[int, Outcome], None], *,
              workers: int, tasks_per_worker: int | None = None) -> None:
    """:meth:`ProcessPool.run` on a pool made for this call and closed after it.

    Parameters
    ----------
    function : callable
        A module-level function (picklable by reference).
    tasks : iterable of tuple
        The positional arguments of each call.
    on_done : callable
        ``on_done(index, outcome)``, called in this process as each task ends
        (``index``: its position in ``tasks``; ``outcome``: its :class:`Outcome`).
    workers : int
        At most this many worker processes at a time (>= 1).
    tasks_per_worker : int or None, optional
        Tasks a worker runs before it is replaced (1: a fresh process per
        task; None: keep the workers for the whole call).
    """
    with ProcessPool(workers, tasks_per_worker=tasks_per_worker) as pool:
        pool.run(function, tasks, on_done)


class _Worker:
    """One spawned process serving tasks over a pipe."""

    def __init__(self, process, connection):
        self.process, self.connection, self.done = process, connection, 0

    @classmethod
    def start(cls, context) -> "_Worker":
        mine, theirs = context.Pipe(duplex=True)
        process = context.Process(target=_serve, args=(theirs, os.getpid()), daemon=True, name="urva-worker")
        with _sigint_blocked(), _worker_environment():
            process.start()
        theirs.close()
        return cls(process, mine)

    def death(self) -> str:
        self.process.join(5)
        code = self.process.exitcode
        how = f"killed by signal {-code}" if code is not None and code < 0 else f"exit code {code}"
        return f"WorkerDied: the worker process ended without a result ({how}; out of memory?)"

    def stop(self) -> None:
        with contextlib.suppress(OSError):
            self.connection.send(None)
        self.process.join(5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self.connection.close()


def _serve(connection, parent_pid: int) -> None:
    """The body of a worker: run tasks until told to stop (None) or the pipe closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is the parent's to handle
    _die_with_parent(parent_pid)
    try:
        while True:
            try:
                message = connection.recv()
            except EOFError:
                return
            if message is None:
                return
            function, arguments = message
            try:
                reply = (True, function(*arguments))
            except Exception as exc:  # noqa: BLE001 - a failing task is reported, the worker goes on
                reply = (False, error_text(exc))
            connection.send(reply)
    finally:
        connection.close()


def _die_with_parent(parent_pid: int) -> None:
    """Linux: the kernel kills this process when its parent dies (PR_SET_PDEATHSIG)."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)
    if os.getppid() != parent_pid:
        os._exit(1)


@contextlib.contextmanager
def _worker_environment():
    """:data:`WORKER_THREADS` in this process's environment while a worker is spawned (it inherits the
    environment; numpy there reads it on import), where the caller has not set them."""
    added = {name: value for name, value in WORKER_THREADS.items() if name not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for name in added:
            os.environ.pop(name, None)


@contextlib.contextmanager
def _sigint_blocked():
    """Block SIGINT while a worker starts (it inherits the mask and never sees Ctrl-C); a Ctrl-C in
    that moment is delivered to this process right after."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
