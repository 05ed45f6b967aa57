"""Fixtures shared by the test modules: short scenarios and short records.

A full pass-by of the default scenario simulates about 0.4 s; most checks need
only the leading wheel meeting the step.  ``short_scenario`` gives the default
scenario with the leading wheel meeting the step after 0.3 m of travel and the
record ending soon after, which keeps a pass-by to about a second of CPU.
"""
from __future__ import annotations

import os

# One BLAS thread per test process, set before numpy is first imported: the suite runs in two
# processes on two cores (-n 2), and OpenBLAS's threads of one process spin while the other holds
# the cores (measured with four busy processes on two cores: a roughness likelihood took 93 s with
# OpenBLAS's default threads and 1.1 s with one).
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import pytest  # noqa: E402

from urva_exudyn.scenario import load_scenario  # noqa: E402

#: the leading wheel meets the step after 0.3 m; the record stops 90 ms after the start
SHORT_RECORD = {"simulation.settle_distance_m": 0.3, "simulation.duration_s": 0.09}


def set_arguments(overrides: dict) -> list[str]:
    """``{"a.b": 1}`` -> ``["--set", "a.b=1"]`` for the command line."""
    out = []
    for key, value in overrides.items():
        out += ["--set", f"{key}={value}"]
    return out


@pytest.fixture(scope="session")
def short_record() -> dict:
    """The overrides of a short record (a copy: tests may extend it)."""
    return dict(SHORT_RECORD)


@pytest.fixture(scope="session")
def short_scenario():
    """``short_scenario(path=None, **overrides)``: a scenario (the default when no path) with a short record.

    ``overrides`` are dotted scenario keys with ``__`` for the dots
    (``simulation__duration_s=0.12``) or a dict passed as ``extra``.
    """
    def make(path=None, extra: dict | None = None, **overrides):
        values = dict(SHORT_RECORD)
        values.update(extra or {})
        values.update({key.replace("__", "."): value for key, value in overrides.items()})
        return load_scenario(path, values)
    return make
