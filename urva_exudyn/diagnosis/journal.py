"""The journal of a diagnosis: its costly steps kept on disk, so that an interrupted one resumes.

A diagnosis of a campaign of 3.4 s records takes some 5-30 minutes on two cores.  With an output
folder, :func:`urva_exudyn.diagnosis.report.diagnose` keeps the result of each costly step (each
effect's start search and fit, the winner's Jacobian, each fit of the forward selection, the tie
break) in a journal beside the output folder, ``.<out name>.journal`` in its parent.  Run again on
the same measurement, scenario and options after an interruption (Ctrl-C, a lost session), it reads
the finished steps back instead of computing them, and goes on from the first one missing.  The
journal is removed once the diagnosis is written.

How it stays the same diagnosis:

- the journal is keyed by a fingerprint of the code (the package's own source files, and the versions
  of numpy, scipy and Exudyn), the measurement (every run's name, conditions, sensors, time axis and
  signals), the scenario and the diagnosis's options; another fingerprint starts it anew.  Where the
  inputs were read from is left out (the fields ``folder`` and ``source``, and those a dataclass
  leaves out of its comparisons, such as a sensor's line in its file): the same data read through
  another path resume;
- the steps come in the same order on every run (the diagnosis is deterministic), so step i of the
  resumed run is step i of the journal, and its label must match too; from the first mismatch on,
  the journal is discarded and the steps are computed;
- with each step the evaluator's alignment anchors are kept and restored
  (:meth:`~urva_exudyn.diagnosis.evaluator.Evaluator.set_anchor`): a fit can move them, and later
  steps align near them.

What a resumed run does not restore: the record caches (a later step that needs a record of an
earlier one simulates it again) and the timing of the steps read back (the report's wall time, pass-by
and evaluation counts are those of the resumed run; each effect's own wall time is the one it took).
Records are cached under parameter values rounded to 6 significant digits, so a record simulated
again may be at a value a few ulp from the cached one: the winner's standard deviations can then
differ from an uninterrupted run's in their trailing digits.
"""
from __future__ import annotations

import dataclasses
import hashlib
import importlib.metadata
import os
import pickle
import shutil
import tempfile
from pathlib import Path
from typing import Any, Callable

import numpy as np

__all__ = ["Journal", "NO_JOURNAL", "code_version", "fingerprint", "journal_folder"]

#: the journal's file layout; another version is started anew
JOURNAL_VERSION = 1
FINGERPRINT_FILE = "fingerprint.txt"


def journal_folder(out: str | Path) -> Path:
    """The journal of a diagnosis written to ``out``: ``.<out name>.journal`` beside it.

    Parameters
    ----------
    out : path
        The diagnosis's output folder.

    Returns
    -------
    pathlib.Path
        The journal's folder.
    """
    out = Path(out).resolve()
    return out.parent / f".{out.name}.journal"


#: dataclass fields that say where an input was read from, not what it holds (left out of fingerprints)
PROVENANCE_FIELDS = frozenset({"folder", "source"})


def _feed(h, value: Any) -> None:
    """Feed ``value`` into the hash ``h`` by its content (not by pickle: sets and the process's
    hash seed would change the bytes between runs)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        h.update(f"<{type(value).__qualname__}".encode())
        for f in dataclasses.fields(value):
            if f.compare and f.name not in PROVENANCE_FIELDS:
                h.update(f.name.encode())
                _feed(h, getattr(value, f.name))
    elif isinstance(value, np.ndarray):
        h.update(f"<array {value.dtype.str} {value.shape}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, dict) or hasattr(value, "items") and hasattr(value, "keys"):
        h.update(b"<map")
        for key in sorted(value.keys(), key=repr):
            _feed(h, key)
            _feed(h, value[key])
    elif isinstance(value, (set, frozenset)):
        h.update(b"<set")
        for item in sorted(value, key=repr):
            _feed(h, item)
    elif isinstance(value, (list, tuple)):
        h.update(f"<seq {len(value)}".encode())
        for item in value:
            _feed(h, item)
    else:
        h.update(f"<{type(value).__qualname__} {value!r}".encode())
    h.update(b">")


def code_version() -> tuple:
    """What the results depend on besides the inputs: a hash of the package's own source files
    (a development install changes without a new version number) and the versions of numpy,
    scipy and Exudyn.

    Returns
    -------
    tuple
        (source hash, numpy, scipy, exudyn versions).
    """
    import scipy
    package = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        h.update(path.relative_to(package).as_posix().encode())
        h.update(path.read_bytes())
    try:
        exu = importlib.metadata.version("exudyn")       # its metadata: the package is not imported here
    except importlib.metadata.PackageNotFoundError:
        exu = None
    return h.hexdigest(), np.__version__, scipy.__version__, exu


def fingerprint(*parts: Any) -> str:
    """A content hash of ``parts`` (dataclasses, arrays, mappings, sequences, numbers, strings, paths);
    dataclass fields of :data:`PROVENANCE_FIELDS` and those with ``compare=False`` are left out.

    Parameters
    ----------
    *parts
        What the journal's results depend on.

    Returns
    -------
    str
        The SHA-256 hex digest.
    """
    h = hashlib.sha256(f"urva-exudyn journal {JOURNAL_VERSION}".encode())
    for part in parts:
        _feed(h, part)
    return h.hexdigest()


class Journal:
    """The finished steps of one diagnosis, on disk (module docstring).

    Parameters
    ----------
    folder : path or None
        The journal's folder (None: keep nothing, compute every step).
    key : str
        The fingerprint of what the steps depend on (:func:`fingerprint`).
    resume : bool
        Read back the steps a former run with the same fingerprint left (False: start anew).
    """

    def __init__(self, folder: str | Path | None, key: str = "", *, resume: bool = True):
        self.folder = None if folder is None else Path(folder)
        self._next = 0
        self._kept = 0
        #: steps read back instead of computed
        self.resumed = 0
        if self.folder is None:
            self.found = 0
            return
        found = self.folder / FINGERPRINT_FILE
        if resume and found.is_file() and found.read_text().strip() == key:
            while (self.folder / self._name(self._kept)).is_file():
                self._kept += 1
        else:
            shutil.rmtree(self.folder, ignore_errors=True)
            self.folder.mkdir(parents=True)
            found.write_text(key + "\n")
        #: steps found in the journal when it was opened
        self.found = self._kept

    @staticmethod
    def _name(i: int) -> str:
        return f"step_{i:04d}.pkl"

    def step(self, label: str, compute: Callable[[], Any], ev) -> Any:
        """The result of the next step: read back when the journal holds it under ``label``, else
        ``compute()``, kept with the evaluator's anchors.

        Parameters
        ----------
        label : str
            What the step is (e.g. ``"fit wheel_flat"``): must match the journal's step at this place.
        compute : callable
            ``compute() -> result`` (picklable).
        ev : Evaluator
            Its anchors are kept with the result, and restored when it is read back.

        Returns
        -------
        object
            The step's result.
        """
        if self.folder is None:
            return compute()
        i, self._next = self._next, self._next + 1
        if i < self._kept:
            kept = self._read(i)
            if kept is not None and kept[0] == label:
                ev.restore_anchors(kept[2])
                self.resumed += 1
                return kept[1]
            self._discard_from(i)
        result = compute()
        self._write(i, (label, result, ev.anchors()))
        return result

    def _read(self, i: int):
        """Step ``i``'s (label, result, anchors), or None when it cannot be read back (written by other
        code of the same version: a class that changed since)."""
        try:
            with open(self.folder / self._name(i), "rb") as f:
                return pickle.load(f)
        except Exception:                # noqa: BLE001 - any unreadable step is computed again
            return None

    def _discard_from(self, i: int) -> None:
        for j in range(i, self._kept):
            (self.folder / self._name(j)).unlink(missing_ok=True)
        self._kept = i

    def _write(self, i: int, entry) -> None:
        fd, tmp = tempfile.mkstemp(prefix=".step-", dir=self.folder)
        try:
            with os.fdopen(fd, "wb") as f:
                pickle.dump(entry, f, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, self.folder / self._name(i))
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        self._kept = i + 1

    def remove(self) -> None:
        """Delete the journal (the diagnosis is written)."""
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)


#: the journal that keeps nothing (a diagnosis without an output folder)
NO_JOURNAL = Journal(None)
