"""Sweeps: hashing, the sweep file, interruption and resume on a local pool and a Dask cluster.

The case function (tests/sweep_cases.py) sleeps 0.3 s and returns closed-form values of its
parameters, leaving one marker file per call, so the tests count computations across an
interrupted and a resumed run and compare the final table with an uninterrupted one.
"""
from __future__ import annotations

import argparse
import collections
import contextlib
import csv
import hashlib
import json
import math
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path


import pytest

from urva_exudyn.cli import main as cli_main
from urva_exudyn.errors import InputError

from urva_exudyn import sweeps as sw
from urva_exudyn.sweeps import cli as sweep_cli
from urva_exudyn.sweeps import runner as sweep_runner

TESTS = Path(__file__).resolve().parent
SCENARIO = "[a]\nx = 1\ny = 2\n"
SWEEP = """\
scenario = "scenario.toml"
[sweep]
name = "demo"
output = "out"
function = "sweep_cases:analytic"
[grid]
a.x = [1, 2, 3, 4]
a.y = [0.5, 2.0]
"""


def make_sweep(folder: Path, text: str = SWEEP, scenario: str = SCENARIO) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "scenario.toml").write_text(scenario)
    path = folder / "sweep.toml"
    path.write_text(text)
    return path


def calls_per_case(folder: Path) -> collections.Counter:
    """How often each case was computed, from the marker files of sweep_cases (by case id)."""
    digest = sw.scenario_hash(folder / "scenario.toml")
    counter = collections.Counter()
    for marker in (folder / "calls").glob("*.json"):
        counter[sw.case_id(digest, json.loads(marker.read_text()))] += 1
    return counter


def env_with_tests() -> dict:
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))


def _default_sigint() -> None:
    """In the child before exec: Ctrl-C at its default, as in a terminal.  A test run started in the
    background (``cmd &`` in a non-interactive shell) inherits SIGINT ignored, and Python then keeps it
    ignored, so the sweep would never see the Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def interrupt_after(command: list[str], cases_dir: Path, finished: int, sig: int, cwd: Path, total: int = 8) -> int:
    """Run ``command`` in its own process group; once ``finished`` case files exist, send ``sig``
    to the whole group (as a terminal's Ctrl-C or a kill of the job would); return the exit code.
    ``total``: the sweep's number of cases (some must be left when the signal lands)."""
    process = subprocess.Popen(command, cwd=cwd, env=env_with_tests(), start_new_session=True,
                               preexec_fn=_default_sigint, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True)
    deadline = time.monotonic() + 60
    try:
        while len(list(cases_dir.glob("*.json"))) < finished:
            assert process.poll() is None, f"sweep ended before it was interrupted: {process.stderr.read()}"
            assert time.monotonic() < deadline, "no case finished within 60 s"
            time.sleep(0.01)
        assert process.poll() is None, "the sweep finished before it could be interrupted"
        os.killpg(process.pid, sig)
        code = process.wait(timeout=30)
        left = total - len(list(cases_dir.glob("*.json")))
        assert left > 0, (f"all {total} cases were done after the signal (exit code {code}): was it "
                          f"ignored? {process.stderr.read()}")
        return code
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


# -- hashes --------------------------------------------------------------------

def test_case_id_is_sha256_of_the_documented_canonical_json():
    overrides = {"conditions.speed_m_s": 8.3, "a.list": [1, "x"], "b": True}
    # written out by hand from the module doc: sorted keys, no spaces, overrides then scenario
    text = '{"overrides":{"a.list":[1,"x"],"b":true,"conditions.speed_m_s":8.3},"scenario":"abc"}'
    assert sw.case_id("abc", overrides) == hashlib.sha256(text.encode()).hexdigest()[:16]
    assert sw.case_id("abc", dict(reversed(list(overrides.items())))) == sw.case_id("abc", overrides)
    assert sw.case_id("abd", overrides) != sw.case_id("abc", overrides)
    assert sw.case_id("abc", {**overrides, "b": False}) != sw.case_id("abc", overrides)
    assert sw.case_id("abc", {"x": 5}) != sw.case_id("abc", {"x": 5.0})  # TOML int and float differ


def test_case_ids_are_the_same_in_a_fresh_interpreter(tmp_path):
    path = make_sweep(tmp_path)
    here = [case.case_id for case in sw.load_sweep(path).cases]
    code = ("import sys, json; from urva_exudyn.sweeps import load_sweep; "
            "print(json.dumps([c.case_id for c in load_sweep(sys.argv[1]).cases]))")
    other = subprocess.run([sys.executable, "-c", code, str(path)], env={**env_with_tests(),
                           "PYTHONHASHSEED": "12345"}, capture_output=True, text=True, check=True)
    assert json.loads(other.stdout) == here
    assert len(set(here)) == 8


def test_scenario_hash_follows_content_and_part_files_not_paths(tmp_path):
    for name in ("one", "two"):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "scenario.toml").write_text('track = "track.toml"\n[conditions]\nspeed_m_s = 5.0\n')
        (folder / "track.toml").write_text('profile = "rough.csv"\n')
        (folder / "rough.csv").write_text("x_m,z_m\n0,0\n")
        (folder / "unrelated.txt").write_text("a")
    one, two = tmp_path / "one" / "scenario.toml", tmp_path / "two" / "scenario.toml"
    assert sw.scenario_hash(one) == sw.scenario_hash(two)  # same content elsewhere: same cases
    before = sw.scenario_hash(two)
    (tmp_path / "two" / "unrelated.txt").write_text("b")
    assert sw.scenario_hash(two) == before
    (tmp_path / "two" / "rough.csv").write_text("x_m,z_m\n0,0.001\n")  # a file named by a part file
    assert sw.scenario_hash(two) != before
    changed = sw.scenario_hash(two)
    (tmp_path / "two" / "scenario.toml").write_text('track = "track.toml"\n[conditions]\nspeed_m_s = 5.5\n')
    assert sw.scenario_hash(two) != changed


# -- the sweep file --------------------------------------------------------------

def test_grid_is_the_cartesian_product_in_file_order(tmp_path):
    spec = sw.load_sweep(make_sweep(tmp_path))
    assert spec.name == "demo" and spec.output == tmp_path / "out"
    assert spec.parameters == ("a.x", "a.y")
    assert [c.overrides for c in spec.cases] == [{"a.x": x, "a.y": y} for x in (1, 2, 3, 4)
                                                 for y in (0.5, 2.0)]
    assert [c.index for c in spec.cases] == list(range(8))
    # the same cases written as a nested table, quoted keys and reversed key order keep their ids
    other = make_sweep(tmp_path / "b", SWEEP.replace("[grid]\na.x = [1, 2, 3, 4]\na.y = [0.5, 2.0]",
                                                     '[grid]\n"a.y" = [0.5, 2.0]\n[grid.a]\nx = [1, 2, 3, 4]'))
    ids = {c.case_id: c.overrides for c in sw.load_sweep(other).cases}
    assert ids == {c.case_id: c.overrides for c in spec.cases}


def test_a_sweep_without_scenario_runs_on_the_built_in_scenario(tmp_path):
    from urva_exudyn.builtin import DEFAULT_SCENARIO_NAME, builtin_path
    path = tmp_path / "sweep.toml"
    path.write_text("[grid]\nconditions.speed_m_s = [5.0, 8.3]\n")
    spec = sw.load_sweep(path)
    assert spec.scenario == builtin_path(DEFAULT_SCENARIO_NAME).resolve()
    assert spec.scenario_hash == sw.scenario_hash(builtin_path(DEFAULT_SCENARIO_NAME))
    assert [c.overrides for c in spec.cases] == [{"conditions.speed_m_s": 5.0}, {"conditions.speed_m_s": 8.3}]


def test_listed_cases_combine_with_the_grid(tmp_path):
    text = SWEEP.replace("[grid]\na.x = [1, 2, 3, 4]\na.y = [0.5, 2.0]",
                         "[grid]\na.y = [0.5, 2.0]\n[[case]]\na.x = 1\n[[case]]\na.x = 7\nb.z = \"s\"\n")
    spec = sw.load_sweep(make_sweep(tmp_path, text))
    assert spec.parameters == ("a.y", "a.x", "b.z")
    assert [c.overrides for c in spec.cases] == [
        {"a.x": 1, "a.y": 0.5}, {"a.x": 1, "a.y": 2.0},
        {"a.x": 7, "b.z": "s", "a.y": 0.5}, {"a.x": 7, "b.z": "s", "a.y": 2.0}]
    only_cases = make_sweep(tmp_path / "c", SWEEP.split("[grid]")[0] + "[[case]]\n[[case]]\na.x = 2\n")
    assert [c.overrides for c in sw.load_sweep(only_cases).cases] == [{}, {"a.x": 2}]


BAD = [
    (SWEEP.replace("[sweep]", "[sweep]\nworkers = 3"), ["sweep.workers", "unknown key"]),
    (SWEEP + "extra = 1\n", ["grid.extra", "must be a list"]),
    ("scenario = \"scenario.toml\"\nsenario = 1\n[grid]\na.x = [1]\n", ["senario", "unknown key"]),
    (SWEEP.split("[grid]")[0] + "[grid]\n", ["grid", "empty"]),
    (SWEEP.split("[grid]")[0], ["no cases"]),
    (SWEEP.replace("a.x = [1, 2, 3, 4]", "a.x = 3"), ["grid.a.x", "must be a list", "3"]),
    (SWEEP.replace("a.x = [1, 2, 3, 4]", "a.x = []"), ["grid.a.x", "non-empty"]),
    (SWEEP.replace("a.x = [1, 2, 3, 4]", "a.x = [1, 2, 1]"), ["grid.a.x", "repeats the value 1"]),
    (SWEEP.replace("a.x = [1, 2, 3, 4]", "a.x = [1979-05-27]"), ["grid.a.x", "no dates"]),
    (SWEEP.replace("a.x = [1, 2, 3, 4]", "a.x = [nan]"), ["grid.a.x", "inf/nan"]),
    (SWEEP + "[[case]]\na.x = 1\n", ["case[0].a.x", "also a [grid] key"]),
    (SWEEP.split("[grid]")[0] + "[[case]]\na.x = 1\n[[case]]\na.x = 1\n", ["case 1", "repeats case 0"]),
    (SWEEP.replace("sweep_cases:analytic", "sweep_cases.analytic"), ["sweep.function", "ValueError", "sweep_cases.analytic"]),
    (SWEEP.replace("sweep_cases:analytic", "no_such_module_xyz:run"), ["sweep.function", "ModuleNotFoundError", "no_such_module_xyz"]),
    (SWEEP.replace("sweep_cases:analytic", "sweep_cases:missing"), ["sweep.function", "AttributeError", "missing"]),
    (SWEEP.replace("sweep_cases:analytic", "sweep_cases:NOT_A_FUNCTION"), ["sweep.function", "not callable"]),
    (SWEEP.replace('"scenario.toml"', '"nowhere.toml"'), ["scenario", "file not found"]),
    (SWEEP.replace('name = "demo"', "name = 5"), ["sweep.name", "must be a string"]),
    (SWEEP.replace("a.y", "status"), ["status", "table column"]),
    ("[grid\n", ["not valid TOML"]),
]


@pytest.mark.parametrize("text, expected", BAD, ids=[str(i) for i in range(len(BAD))])
def test_bad_sweep_files_are_one_clear_error(tmp_path, text, expected):
    path = make_sweep(tmp_path, text)
    with pytest.raises(InputError) as error:
        sw.run_sweep(path, quiet=True)
    message = str(error.value)
    assert str(path) in message or "--set" in message
    for part in expected:
        assert part in message, message
    assert not (tmp_path / "out").exists()


def test_case_function_check_stops_a_misspelt_key_before_anything_runs(tmp_path):
    path = make_sweep(tmp_path, SWEEP.replace("a.y = [0.5, 2.0]", "a.y = [0.5, 2.0]\nb.speed = [1.0]"))
    with pytest.raises(InputError, match="b.speed.*unknown scenario key"):
        sw.run_sweep(path, quiet=True, workers=1)
    assert not (tmp_path / "calls").exists() and not (tmp_path / "out").exists()


def test_bad_workers_and_unreachable_scheduler(tmp_path):
    path = make_sweep(tmp_path)
    for workers in (0, -2, 1.5):
        with pytest.raises(InputError, match="--workers"):
            sw.run_sweep(path, workers=workers, quiet=True)
    with pytest.raises(InputError, match="--workers.*own workers"):
        sw.run_sweep(path, workers=2, scheduler="tcp://127.0.0.1:1", quiet=True)
    pytest.importorskip("dask.distributed")
    with socket.socket() as probe:  # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    start = time.monotonic()
    with pytest.raises(InputError) as error:
        sw.run_sweep(path, scheduler=address, quiet=True, scheduler_timeout_s=1.0)
    assert time.monotonic() - start < 15
    assert f"--scheduler = '{address}'" in str(error.value) and "cannot reach" in str(error.value)
    assert not (tmp_path / "out").exists() and not (tmp_path / "calls").exists()


# -- running, interrupting, resuming ---------------------------------------------

def expected_row(overrides: dict) -> dict:
    """The table row of a case, written out from sweep_cases.analytic's formulas."""
    x, y = overrides["a.x"], overrides["a.y"]
    return {"a.x": str(x), "a.y": repr(y), "status": "ok", "sum": repr(x + y), "product": repr(x * y),
            "sin_x": repr(math.sin(x)), "x_is_int": "true", "label": f"x{x}", "scenario_lines": "3"}


def check_reference(result: sw.SweepResult, folder: Path) -> list[dict]:
    rows = read_csv(result.csv_path)
    spec = sw.load_sweep(folder / "sweep.toml")
    assert [row["case_id"] for row in rows] == [c.case_id for c in spec.cases]
    for row, case in zip(rows, spec.cases):
        assert {k: v for k, v in row.items() if k != "case_id"} == expected_row(case.overrides)
    assert (result.total, result.computed, result.skipped, result.failed) == (8, 8, 0, 0)
    assert calls_per_case(folder) == {c.case_id: 1 for c in spec.cases}
    return rows


def check_resumed(reference: sw.SweepResult, folder: Path, finished_at_kill: set[str],
                  interrupted_rows: list[dict], resumed: sw.SweepResult) -> None:
    ref_rows = read_csv(reference.csv_path)
    by_id = {row["case_id"]: row for row in ref_rows}
    # the table left by the interrupted run: only finished cases, each as in the full run
    assert {row["case_id"] for row in interrupted_rows} <= finished_at_kill
    assert all(by_id[row["case_id"]] == row for row in interrupted_rows)
    # resumed: finished cases not recomputed, the rest computed, the same table to the byte
    assert 3 <= len(finished_at_kill) < 8
    assert (resumed.skipped, resumed.computed, resumed.failed) == (len(finished_at_kill),
                                                                     8 - len(finished_at_kill), 0)
    calls = calls_per_case(folder)
    assert all(calls[cid] == 1 for cid in finished_at_kill), calls
    assert all(calls[row["case_id"]] >= 1 for row in ref_rows)
    assert resumed.csv_path.read_bytes() == reference.csv_path.read_bytes()
    if reference.table_format == "parquet":
        import pyarrow.parquet as pq
        assert pq.read_table(resumed.table_path).equals(pq.read_table(reference.table_path))
    # and a third start computes nothing
    again = sw.run_sweep(folder / "sweep.toml", quiet=True, workers=2)
    assert (again.skipped, again.computed) == (8, 0)
    assert calls_per_case(folder) == calls


def test_local_pool_ctrl_c_then_resume(tmp_path):
    reference = sw.run_sweep(make_sweep(tmp_path / "ref"), workers=2, quiet=True)
    check_reference(reference, tmp_path / "ref")
    if reference.table_format == "parquet":  # the binary twin holds the same table
        import pyarrow.parquet as pq
        table = pq.read_table(reference.table_path).to_pylist()
        assert [r["case_id"] for r in table] == [r["case_id"] for r in read_csv(reference.csv_path)]
        assert table[2]["a.y"] == 0.5 and table[2]["sin_x"] == math.sin(2) and table[0]["x_is_int"] is True

    folder = tmp_path / "run"
    make_sweep(folder)
    code = interrupt_after([sys.executable, "-m", "urva_exudyn.cli", "sweep", "sweep.toml", "--workers", "2",
                            "--quiet"], folder / "out" / "cases", 3, signal.SIGINT, folder)
    assert code == 130  # "interrupted; run it again to resume"
    finished = {p.stem for p in (folder / "out" / "cases").glob("*.json")}
    interrupted_rows = read_csv(folder / "out" / "results.csv")
    assert {row["case_id"] for row in interrupted_rows} == finished  # Ctrl-C writes the table out
    time.sleep(0.5)  # no orphaned worker goes on computing
    calls_at_kill = calls_per_case(folder)
    time.sleep(0.5)
    assert calls_per_case(folder) == calls_at_kill
    resumed = sw.run_sweep(folder / "sweep.toml", workers=2, quiet=True)
    check_resumed(reference, folder, finished, interrupted_rows, resumed)


def sweep_command(*options: str) -> list[str]:
    """The ``urva sweep sweep.toml --quiet`` command line, run with this interpreter."""
    return [sys.executable, "-m", "urva_exudyn.cli", "sweep", "sweep.toml", "--quiet", *options]


def check_complete(folder: Path) -> list[dict]:
    """Every case of the sweep in results.csv, ok, with the values of an uninterrupted run."""
    rows = read_csv(folder / "out" / "results.csv")
    spec = sw.load_sweep(folder / "sweep.toml")
    assert [row["case_id"] for row in rows] == [c.case_id for c in spec.cases]
    for row, case in zip(rows, spec.cases):
        assert {k: v for k, v in row.items() if k != "case_id"} == expected_row(case.overrides)
    return rows


@pytest.mark.slow
def test_local_sweep_kill_9_then_restart_recomputes_no_finished_case(tmp_path):
    """``urva sweep`` killed with SIGKILL (the sweep process alone) while two cases run, then started
    again: the running cases die with it, no finished case is computed again, and every case ends
    in results.csv."""
    if not sys.platform.startswith("linux"):
        pytest.skip("the pool's processes die with the sweep on Linux only (PR_SET_PDEATHSIG)")
    folder = tmp_path / "run"
    make_sweep(folder)
    process = subprocess.Popen(sweep_command("--workers", "2"), cwd=folder, env=env_with_tests(),
                               stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    try:  # kill -9 the sweep alone (not its group) while two cases are running
        while len(list((folder / "out" / "cases").glob("*.json"))) < 2 or \
                len(list((folder / "calls").glob("*.json"))) - len(list((folder / "calls").glob("*.done"))) < 2:
            assert process.poll() is None and time.monotonic() < deadline
            time.sleep(0.005)
        process.kill()
        process.wait()
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == -signal.SIGKILL
    finished = {p.stem for p in (folder / "out" / "cases").glob("*.json")}
    assert 2 <= len(finished) < 8
    done = len(list((folder / "calls").glob("*.done")))
    time.sleep(3 * float(os.environ.get("SWEEP_CASE_SECONDS", "0.3")) + 0.5)
    assert len(list((folder / "calls").glob("*.done"))) == done  # the running cases were killed too
    restarted = subprocess.run(sweep_command("--workers", "2"), cwd=folder, env=env_with_tests(),
                               capture_output=True, text=True, timeout=120)
    assert restarted.returncode == 0, restarted.stderr
    calls = calls_per_case(folder)
    assert all(calls[case_id] == 1 for case_id in finished), calls   # finished before the kill: not again
    check_complete(folder)
    summary = json.loads((folder / "out" / "sweep.json").read_text())
    assert (summary["skipped"], summary["computed"], summary["failed"]) == (len(finished), 8 - len(finished), 0)


DASK_SCRIPT = textwrap.dedent("""\
    import sys
    from dask.distributed import LocalCluster
    from urva_exudyn.sweeps import run_sweep
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp",
                      host="127.0.0.1", dashboard_address=None) as cluster:
        run_sweep(sys.argv[1], scheduler=cluster.scheduler_address, quiet=True)
""")


@pytest.fixture
def local_cluster():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        yield cluster


def test_dask_local_cluster_kill_then_resume(tmp_path, local_cluster):
    reference = sw.run_sweep(make_sweep(tmp_path / "ref"), scheduler=local_cluster.scheduler_address, quiet=True)
    check_reference(reference, tmp_path / "ref")

    folder = tmp_path / "run"
    make_sweep(folder)
    (folder / "run_on_dask.py").write_text(DASK_SCRIPT)
    code = interrupt_after([sys.executable, "run_on_dask.py", "sweep.toml"], folder / "out" / "cases",
                           3, signal.SIGKILL, folder)
    assert code == -signal.SIGKILL  # killed outright: no handler ran
    finished = {p.stem for p in (folder / "out" / "cases").glob("*.json")}
    interrupted_rows = read_csv(folder / "out" / "results.csv")
    resumed = sw.run_sweep(folder / "sweep.toml", scheduler=local_cluster.scheduler_address, quiet=True)
    check_resumed(reference, folder, finished, interrupted_rows, resumed)


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def wait_for_port(port: int, process: subprocess.Popen, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        assert process.poll() is None, "the Dask scheduler ended at start"
        with socket.socket() as probe:
            if probe.connect_ex(("127.0.0.1", port)) == 0:
                return
        assert time.monotonic() < deadline, f"no Dask scheduler on port {port} after {timeout_s} s"
        time.sleep(0.05)


def test_dask_worker_killed_mid_case_the_survivor_computes_it(tmp_path):
    """A real ``dask scheduler`` and two ``dask worker --nthreads 1`` processes; one worker is killed
    with SIGKILL while it computes a case.  The scheduler hands that case to the survivor, and the
    sweep (``urva sweep --scheduler``) ends with every case ok."""
    pytest.importorskip("dask.distributed")
    folder = tmp_path / "run"
    make_sweep(folder)
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = env_with_tests()
    processes: list[subprocess.Popen] = []

    def start(command: list[str], log: str, cwd: Path = tmp_path) -> subprocess.Popen:
        with open(tmp_path / log, "w") as handle:
            process = subprocess.Popen(command, cwd=cwd, env=env, stdout=handle, stderr=subprocess.STDOUT,
                                       start_new_session=True)
        processes.append(process)
        return process

    try:
        scheduler = start([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", str(port),
                           "--no-dashboard"], "scheduler.log")
        wait_for_port(port, scheduler, 30)
        workers = [start([sys.executable, "-m", "dask", "worker", address, "--nthreads", "1", "--no-nanny",
                          "--no-dashboard", "--host", "127.0.0.1", "--name", f"w{k}", "--death-timeout", "30",
                          "--local-directory", str(tmp_path / f"w{k}")], f"worker{k}.log") for k in range(2)]
        from dask.distributed import Client
        with Client(address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=30)
        pids = {w.pid: w for w in workers}
        sweep = start(sweep_command("--scheduler", address), "sweep.log", folder)
        deadline = time.monotonic() + 60
        killed = None
        while killed is None:  # the first case that a worker process is computing
            assert sweep.poll() is None and time.monotonic() < deadline, (tmp_path / "sweep.log").read_text()
            for marker in (folder / "calls").glob("*.json") if (folder / "calls").exists() else ():
                pid = int(marker.with_suffix(".pid").read_text())
                if pid in pids and not marker.with_suffix(".done").exists():
                    pids[pid].kill()
                    pids[pid].wait()
                    killed = marker
                    break
            time.sleep(0.01)
        assert not killed.with_suffix(".done").exists()       # it died computing the case
        assert sweep.wait(timeout=60) == 0, (tmp_path / "sweep.log").read_text()
    finally:
        for process in processes:
            if process.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(process.pid, signal.SIGKILL)
                process.wait()
    check_complete(folder)
    spec = sw.load_sweep(folder / "sweep.toml")
    case = next(c for c in spec.cases if c.overrides == json.loads(killed.read_text()))
    assert calls_per_case(folder) == {c.case_id: 2 if c is case else 1 for c in spec.cases}
    survivor = next(w.pid for w in workers if w.pid != int(killed.with_suffix(".pid").read_text()))
    record = json.loads((folder / "out" / "cases" / f"{case.case_id}.json").read_text())
    assert record["status"] == "ok" and record["pid"] == survivor


def test_failing_cases_are_recorded_then_retried(tmp_path):
    text = SWEEP.split("[grid]")[0] + textwrap.dedent("""\
        [[case]]
        a.x = 1
        a.y = 2
        [[case]]
        a.x = 2
        a.y = 3
        a.fail = true
        [[case]]
        a.x = 3
        a.y = 4
        """)
    path = make_sweep(tmp_path, text)
    parser = argparse.ArgumentParser()
    commands = parser.add_subparsers(dest="command")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--quiet", action="store_true")
    sweep_cli.register(commands, common)
    args = parser.parse_args(["sweep", str(path), "--workers", "2", "--quiet"])
    assert args.func is sweep_cli.run_command and args.workers == 2 and args.scheduler is None
    with pytest.raises(sweep_cli.CasesFailed, match="1 of 3 cases failed"):
        args.func(args)
    rows = read_csv(tmp_path / "out" / "results.csv")
    assert [row["status"] for row in rows] == ["ok", "error: ValueError: asked to fail at x=2", "ok"]
    assert rows[1]["sum"] == "" and rows[1]["a.fail"] == "true" and rows[2]["sum"] == "7"
    # a rerun retries the failed case only (it fails again: the function is deterministic)
    before = calls_per_case(tmp_path)
    result = sw.run_sweep(path, workers=1, quiet=True)
    assert (result.skipped, result.computed, result.failed) == (2, 0, 1)  # still failing: retried
    after = calls_per_case(tmp_path)
    assert sum(after.values()) - sum(before.values()) == 1
    assert "failed" in result.text() and "asked to fail" in result.text()


def test_result_that_is_not_a_scalar_fails_the_case(tmp_path):
    path = make_sweep(tmp_path, SWEEP.replace("sweep_cases:analytic", "sweep_cases:bad_result")
                      .replace("a.x = [1, 2, 3, 4]", "a.x = [1]"))
    result = sw.run_sweep(path, workers=1, quiet=True)
    assert result.failed == 2 and result.computed == 0
    assert all(row["status"].startswith("error: TypeError: result values must be numbers")
               for row in result.rows)


def test_table_formats_follow_what_is_installed(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_runner, "table_format", lambda: "csv")
    path = make_sweep(tmp_path, SWEEP.replace("a.x = [1, 2, 3, 4]", "a.x = [1, 2]"))
    result = sw.run_sweep(path, workers=2, quiet=True)
    assert result.table_format == "csv" and result.table_path is None
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["cases", "results.csv", "sweep.json"]
    assert "CSV only" in result.text()
    summary = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert summary["table_format"] == "csv" and summary["total"] == 4 and summary["computed"] == 4
    h5py = pytest.importorskip("h5py")
    monkeypatch.setattr(sweep_runner, "table_format", lambda: "hdf5")
    result = sw.run_sweep(path, workers=2, quiet=True)
    with h5py.File(result.table_path) as handle:
        group = handle["results"]
        assert json.loads(group.attrs["columns"]) == list(result.columns)
        assert list(group["a.x"][...]) == [1, 1, 2, 2]
        assert group["sin_x"][...].tolist() == [math.sin(1)] * 2 + [math.sin(2)] * 2
        assert [s.decode() for s in group["status"][...]] == ["ok"] * 4


def test_scheduler_without_dask_installed_is_one_clear_error(tmp_path, monkeypatch):
    path = make_sweep(tmp_path)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import now fails as if not installed
    with pytest.raises(InputError, match=r"--scheduler = 'tcp://127.0.0.1:8786'.*pip install 'dask\[distributed\]'"):
        sw.run_sweep(path, scheduler="tcp://127.0.0.1:8786", quiet=True)
    assert not (tmp_path / "out").exists()


def test_command_line_reports_bad_input_on_one_line_with_exit_code_2(tmp_path, capsys):
    path = make_sweep(tmp_path, SWEEP.replace("[sweep]", "[sweep]\noutptu = \"x\""))
    assert cli_main(["sweep", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "sweep.outptu" in err and "unknown key" in err
    assert cli_main(["sweep", str(make_sweep(tmp_path / "ok", SWEEP.replace("a.x = [1, 2, 3, 4]", "a.x = [1]"))),
                    "--workers", "2"]) == 0
    out = capsys.readouterr().out
    assert "2 cases, 2 computed, 0 skipped" in out and "results.csv" in out


def test_a_worker_that_dies_fails_its_own_case_only(tmp_path):
    text = SWEEP.replace("sweep_cases:analytic", "sweep_cases:dies").split("[grid]")[0] + \
        "[[case]]\na.x = 1\na.y = 2\n[[case]]\na.x = 2\na.y = 3\na.die = true\n[[case]]\na.x = 3\na.y = 4\n"
    result = sw.run_sweep(make_sweep(tmp_path, text), workers=2, quiet=True)
    assert (result.computed, result.failed) == (2, 1)
    assert [row["status"] for row in result.rows][0::2] == ["ok", "ok"]
    assert result.rows[1]["status"].startswith("error: WorkerDied") and "signal 9" in result.rows[1]["status"]
    assert [row["sum"] for row in result.rows[0::2]] == [3, 7]


def test_workers_run_one_blas_thread_unless_the_caller_says_otherwise(monkeypatch):
    """The pool's workers inherit OPENBLAS_NUM_THREADS=1 (and its kin) where the caller's environment
    has none, the caller's own value where it has one, and the caller's environment is left as it was."""
    import os

    from urva_exudyn.processes import WORKER_THREADS, ProcessPool

    def seen() -> dict:
        out = {}
        with ProcessPool(1) as pool:
            pool.run(os.getenv, [(name,) for name in WORKER_THREADS],
                     lambda i, outcome: out.__setitem__(list(WORKER_THREADS)[i], outcome.value))
        return out

    for name in WORKER_THREADS:
        monkeypatch.delenv(name, raising=False)
    assert seen() == WORKER_THREADS
    assert not any(name in os.environ for name in WORKER_THREADS)
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")
    assert seen()["OPENBLAS_NUM_THREADS"] == "3"
