"""An interrupted diagnosis resumes from its journal, and gives the diagnosis it would have given."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from urva_exudyn.diagnosis import fit as fitting
from urva_exudyn.diagnosis.blind import TRIAL_OVERRIDES, generate_case
from urva_exudyn.diagnosis.journal import Journal, fingerprint, journal_folder
from urva_exudyn.diagnosis.report import diagnose
from urva_exudyn.scenario import load_scenario


class _Anchored:
    """An evaluator's anchors, all a journal touches."""

    def __init__(self):
        self.kept = {}

    def anchors(self):
        return dict(self.kept)

    def restore_anchors(self, anchors):
        self.kept = dict(anchors)


def test_a_journal_reads_back_its_steps_with_their_anchors_and_discards_from_a_changed_one(tmp_path):
    calls = []

    def step(value):
        def compute():
            calls.append(value)
            ev.kept[("a", 0)] = float(value)     # a fit moves an anchor
            return value
        return compute

    ev = _Anchored()
    first = Journal(tmp_path / "j", "key")
    assert [first.step(label, step(v), ev) for label, v in (("one", 1), ("two", 2), ("three", 3))] == [1, 2, 3]
    ev = _Anchored()
    again = Journal(tmp_path / "j", "key")
    assert again.found == 3
    assert again.step("one", step(10), ev) == 1 and ev.kept == {("a", 0): 1.0}       # read back, anchors too
    assert again.step("other", step(20), ev) == 20                                    # changed: computed ...
    assert again.step("three", step(30), ev) == 30                                    # ... and all after it
    assert calls == [1, 2, 3, 20, 30] and again.resumed == 1
    (tmp_path / "j" / "step_0001.pkl").write_bytes(b"not a pickle")                   # unreadable: computed
    ev = _Anchored()
    third = Journal(tmp_path / "j", "key")
    assert [third.step(label, step(v), ev) for label, v in (("one", 0), ("other", 0), ("three", 40))] == [1, 0, 40]
    assert calls[-2:] == [0, 40]
    assert Journal(tmp_path / "j", "another key").found == 0                          # other inputs: anew
    assert Journal(tmp_path / "j", "another key", resume=False).found == 0


def test_a_fingerprint_follows_the_content_not_the_object():
    a = {"x": np.arange(3.0), "y": (1, "two", {3, 4})}
    b = {"y": (1, "two", {4, 3}), "x": np.arange(3.0)}
    assert fingerprint(a) == fingerprint(b)
    assert fingerprint(a) != fingerprint({**a, "x": np.arange(3.0) + 1e-12})
    assert fingerprint(a, 1) != fingerprint(a, 1.0)

    @dataclass
    class Read:
        folder: Path
        source: str
        data: np.ndarray
        line: int = field(default=0, compare=False)

    data = np.arange(4.0)
    assert fingerprint(Read(Path("m"), "m/a.toml", data, 3)) == fingerprint(Read(Path("/x/m"), "a.toml", data, 9))
    assert fingerprint(Read(Path("m"), "", data)) != fingerprint(Read(Path("m"), "", data[::-1]))


class _Stop(Exception):
    pass


@pytest.mark.slow
def test_an_interrupted_diagnosis_resumes_and_gives_the_same_diagnosis(tmp_path, monkeypatch):
    scenario = load_scenario(None, TRIAL_OVERRIDES)
    generate_case(scenario, tmp_path / "case", rng=np.random.default_rng(4), effect_name="soil_damping")
    options = dict(effects=["soil_damping", "sleeper_coupling"], max_evaluations=4, plots=False)
    whole = diagnose(tmp_path / "case" / "measurement", scenario, out=tmp_path / "whole", **options)
    assert not journal_folder(tmp_path / "whole").exists()                  # removed once written

    fitted = []
    former = fitting.fit_effect

    def stopped(ev, effect, *args, **kwargs):
        fitted.append(effect.name)
        if effect.name == "sleeper_coupling":
            raise _Stop
        return former(ev, effect, *args, **kwargs)

    monkeypatch.setattr(fitting, "fit_effect", stopped)
    with pytest.raises(_Stop):
        diagnose(tmp_path / "case" / "measurement", scenario, out=tmp_path / "d", **options)
    assert not (tmp_path / "d").exists()
    assert journal_folder(tmp_path / "d").is_dir()

    fitted.clear()
    monkeypatch.setattr(fitting, "fit_effect", lambda *a, **k: (fitted.append(a[1].name), former(*a, **k))[1])
    # read through another path: the same data, so the same journal
    resumed = diagnose(tmp_path / "case" / "sealed" / ".." / "measurement", scenario, out=tmp_path / "d", **options)
    assert "soil_damping" not in fitted and "sleeper_coupling" in fitted       # the first fit read back
    assert resumed.timing["resumed_steps"] >= 1
    assert not journal_folder(tmp_path / "d").exists()
    keep = ("where", "ranking", "combination", "verdict", "after")
    got, want = (json.loads((tmp_path / f / "diagnosis.json").read_text()) for f in ("d", "whole"))
    for entry in got["ranking"] + want["ranking"]:
        entry.pop("wall_s", None)
    assert {k: got[k] for k in keep} == {k: want[k] for k in keep}
