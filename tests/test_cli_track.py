"""`urva receptance` and `urva identify-track`: the files of the contract, and bad input -> exit 2, nothing written."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from urva_exudyn.cli import main
from urva_exudyn.builtin import builtin_dir

MODELS = builtin_dir()


def short_track(tmp_path, extra: str = "", count: int = 20) -> Path:
    text = (MODELS / "haeren_track.toml").read_text().replace("count = 20 ", f"count = {count} ")
    path = tmp_path / "track.toml"
    path.write_text(text + extra)
    return path


def test_receptance_command_writes_the_contract(tmp_path):
    out = tmp_path / "out"
    code = main(["receptance", str(short_track(tmp_path)), "--out", str(out), "--quiet",
                 "--sleepers", "30", "--fmax", "1000"])
    assert code == 0
    assert sorted(p.name for p in out.iterdir()) == ["mobility.csv", "receptance.csv", "receptance.png", "summary.json"]
    header = (out / "receptance.csv").read_text().splitlines()[0]
    assert header == "frequency_hz,magnitude_m_per_n,phase_rad"
    data = np.loadtxt(out / "receptance.csv", delimiter=",", skiprows=1)
    assert data[0, 0] == pytest.approx(10.0) and data[-1, 0] == pytest.approx(1000.0)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["static_stiffness_n_per_m"] == pytest.approx(48.9e6, rel=3e-3)
    assert summary["peaks_hz"][0] == pytest.approx(71, abs=1.5)
    assert summary["sleeper_count"] == 30 and "extended" in summary["sleeper_count_reason"]
    assert data[0, 1] == pytest.approx(1 / summary["static_stiffness_n_per_m"], rel=0.1)


def test_receptance_midspan_option(tmp_path):
    out = tmp_path / "mid"
    assert main(["receptance", str(short_track(tmp_path)), "--out", str(out), "--quiet", "--as-given",
                 "--position", "midspan", "--fmin", "500", "--fmax", "1200"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["position"] == "midspan" and summary["sleeper_count"] == 20
    bays = summary["position_m"] / 0.72
    assert bays % 1 == pytest.approx(0.5) and abs(bays - 9.5) <= 1  # mid-span of a bay by the middle


@pytest.mark.parametrize("extra,words", [
    ("[[supports.override]]\nindex = 99\nmissing = true\n", ["supports.override[0].index", "no such sleeper"]),
    ("[extra]\nvalue = 1\n", ["extra", "unknown key"]),
])
def test_bad_track_exits_2_and_writes_nothing(tmp_path, capsys, extra, words):
    out = tmp_path / "out"
    code = main(["receptance", str(short_track(tmp_path, extra)), "--out", str(out), "--quiet"])
    assert code == 2
    assert not out.exists()
    assert not list(tmp_path.glob(".out.partial-*"))
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "track.toml" in err
    for word in words:
        assert word in err


def test_identify_track_command(tmp_path):
    from urva_exudyn.files import write_csv
    from urva_exudyn.track_receptance import default_frequencies_hz, receptance
    from urva_exudyn.track import load_track

    track_path = short_track(tmp_path, count=30)
    truth = load_track(track_path).scaled(k_pad_n_per_m=1.4, c_ballast_n_s_per_m=0.7)
    curve = receptance(truth, default_frequencies_hz(10, 1500, 40))
    write_csv(tmp_path / "measured.csv", curve.columns())
    out = tmp_path / "identified"
    code = main(["identify-track", str(tmp_path / "measured.csv"), "--track", str(track_path),
                 "--out", str(out), "--quiet", "--sleepers", "30"])
    assert code == 0
    result = json.loads((out / "identified.json").read_text())
    assert result["k_pad_n_per_m"] == pytest.approx(9e7 * 1.4, rel=1e-4)
    assert result["c_ballast_n_s_per_m"] == pytest.approx(4e4 * 0.7, rel=1e-4)
    assert {"k_pad_n_per_m_std", "c_pad_n_s_per_m_std", "k_ballast_n_per_m_std", "c_ballast_n_s_per_m_std",
            "residual"} <= set(result)
    assert (out / "identified.png").stat().st_size > 10_000
    assert load_track(out / "identified_track.toml").supports[0].k_pad_n_per_m == pytest.approx(1.26e8, rel=1e-4)


def test_identify_track_bad_csv_exits_2(tmp_path, capsys):
    (tmp_path / "bad.csv").write_text("frequency_hz,magnitude_m_per_n\n10,1e-8\n5,1e-8\n20,1e-8\n")
    out = tmp_path / "out"
    assert main(["identify-track", str(tmp_path / "bad.csv"), "--out", str(out), "--quiet"]) == 2
    assert not out.exists()
    assert "line 3" in capsys.readouterr().err
