"""Parametric sweeps: a grid or a list of scenario variations, run in parallel, resumable.

A sweep runs one *case function* once per parameter combination and collects
the scalars it returns in one table.  The cases run on a local process pool
(default) or on a Dask distributed cluster given by its scheduler address, so
that a study that outgrows one machine runs on an existing cluster.

The sweep file (``SWEEP.toml``)
-------------------------------
::

    scenario = "haeren_t2000.toml"   # relative to this file; default: the built-in scenario

    [sweep]                          # all optional
    name = "speed_and_wheel"         # default: the file name without .toml
    output = "results"               # folder, relative to this file; default: "<file stem>_results"
    function = "urva_exudyn.job:run_case"   # the case function, "module:function" (this default)

    [grid]                           # Cartesian product of the lists (last key varies fastest)
    conditions.speed_m_s = [4.17, 5.56, 8.33]
    conditions.tyre_stiffness_n_per_m = [1.45e8, 1.3e7]

    [[case]]                         # and/or explicit cases: one table of overrides each
    conditions.step_height_m = 0.001

    [[case]]
    conditions.step_height_m = 0.002
    track.supports.k_pad_n_per_m = 1.2e8

Keys are dotted scenario keys, as ``urva run --set`` takes them (nested TOML
tables ``[grid.conditions]`` are read as the same dotted keys).  With only
``[grid]`` the cases are the grid points; with only ``[[case]]`` they are the
listed cases (an empty ``[[case]]`` is the scenario as it is); with both, every
listed case is combined with every grid point (a key may not be in both).
Unknown keys, an empty grid, a grid value that is not a non-empty list, two
identical cases and a case function that cannot be imported are
:class:`~urva_exudyn.errors.InputError`\\ s naming the file, the field and the
value.  If the case function has a callable attribute ``check``,
``check(scenario_path, overrides)`` is called for every case before anything
runs, so that a misspelt scenario key stops the sweep at once instead of
failing every case.

The case function
-----------------
``run_case(scenario_path: str, overrides: dict[str, value]) -> dict[str, scalar]``,
importable by name on every worker (it is resolved there from its
``"module:function"`` name, nothing is pickled but the name and the
parameters).  ``scenario_path`` is the absolute path of the scenario: on a
Dask cluster the scenario, its part files and the package must be readable
at the same paths on every worker (shared file system or the same checkout).
Result values must be numbers, booleans, strings or None (NaN is stored as
empty).  An exception in a case does not stop the sweep: the case's
``status`` column holds ``error: <Type>: <message>``.

Cases, hashes and resume
------------------------
Each case is keyed by :func:`case_id`: the first 16 hex digits of the SHA-256
of the JSON text ``{"overrides": {...}, "scenario": "<scenario hash>"}``
written with sorted keys, separators ``(",", ":")``, ASCII only; the scenario
hash (:func:`scenario_hash`) is the SHA-256 of the scenario file's bytes and of
every file that the scenario (recursively, through ``.toml`` part files)
names by a relative path.  So a case keeps its id when the sweep file is
reordered, renamed or extended, and gets a new one when the scenario, a part
file or a value changes.  Note that TOML's ``5`` and ``5.0`` are different
values (an integer and a float) and so different cases.

Every finished case is written at once, atomically, to
``output/cases/<case_id>.json`` (parameters, status, results, wall time and the
worker's peak memory), and the table is rebuilt from those files as cases
finish (after every case, unless rewriting a huge table would cost more than
about 5 % of the time; always at the end): ``output/results.csv`` (one row
per finished case, in the order of the sweep definition: ``case_id``, the
parameters, ``status``, the result scalars), plus ``output/results.parquet``
if pyarrow is importable, else ``output/results.h5`` if h5py is, else CSV only;
each through a temporary file and a rename.  ``output/sweep.json`` summarises
the run.  A sweep that is killed or interrupted (Ctrl-C, SIGTERM) loses at
most the cases that were running; started again, it skips every case whose
file says ``ok`` (for the same case function) and computes the rest, failed
cases included, so that after a fix a rerun retries exactly those.  The final
table is then identical to that of an uninterrupted run (for a deterministic
case function): it holds no timing, only parameters and results.

Memory per worker
-----------------
The local pool starts a fresh process for every case (``multiprocessing``'s
``spawn``, at most ``workers`` at a time): whatever a case allocates (an Exudyn system, its
solution) is returned to the system when the case ends, so a worker's memory
is that of one case, and a long sweep does not grow.  The price is one
interpreter start and one import of the case function's module per case
(a fraction of a second).  A process that dies (killed, out of memory) fails
its own case only; on Linux the pool processes die with the sweep process, so
a ``kill -9`` of the sweep leaves nothing computing.  On a Dask cluster the workers are long-lived and
the cluster bounds them: start them as ``dask worker SCHEDULER --nthreads 1
--memory-limit 1.5GiB`` so that the nanny restarts a worker that outgrows the
bound.  A worker that dies while it computes a case (killed, or restarted by
its nanny) does not fail the case: the scheduler gives it to another worker,
up to ``distributed.scheduler.allowed-failures`` (3) more times; a case that
kills every worker it runs on is then recorded as failed (``error:
KilledWorker: ...``), and a rerun of the sweep retries it.  So a case can be
computed more than once on a cluster (also when its worker dies after
finishing it, before the result was gathered).  The peak resident memory of the
worker process is recorded per case (``peak_memory_mib`` in the case files,
the maximum in ``sweep.json``).
"""
from .runner import SweepResult, run_sweep
from .spec import Case, SweepSpec, case_id, load_sweep, scenario_hash

__all__ = ["Case", "SweepResult", "SweepSpec", "case_id", "load_sweep", "run_sweep", "scenario_hash"]
