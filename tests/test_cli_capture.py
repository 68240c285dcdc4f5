"""``downswing import`` and ``downswing fit FILE.c3d``: real files, one-line errors, exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from sim.capture.synthetic import write_capture
from sim.cli import app
from sim.presets import preset

runner = CliRunner()


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("captures")
    model, params = preset("gmh")
    out = {}
    for name, kw in {
        "swing.c3d": {"rate": 240.0, "drop_fraction": 0.02},
        "lefty.trc": {"rate": 240.0, "left_handed": True, "up": "y"},
    }.items():
        write_capture(folder / name, model, params, seed=2, **kw)
        out[name] = folder / name
    return out


def test_import_writes_the_swing_and_fit_takes_it(files, tmp_path):
    out = tmp_path / "swing.json"
    result = runner.invoke(app, ["import", str(files["swing.c3d"]), "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["frame"]["handedness"] == "right" and report["frame"]["up_axis"] == "+z"
    assert report["segmentation"]["impact_reason"].startswith("the club face crosses")
    stored = json.loads(out.read_text())
    assert len(stored["lab"]["club"]) == stored["source"]["n_frames"]
    fitted = runner.invoke(app, ["fit", str(out), "--preset", "gmh", "--json"])
    assert fitted.exit_code == 0, fitted.output
    d = json.loads(fitted.stdout)
    assert (
        d["rms_residual_mm"] < 3.3
        and abs(d["capture"]["t_top"] - report["segmentation"]["t_top"]) < 0.01
    )


def test_fit_a_trc_capture_directly_left_handed(files):
    result = runner.invoke(
        app, ["fit", str(files["lefty.trc"]), "--left-handed", "--preset", "gmh"]
    )
    assert result.exit_code == 0, result.output
    assert "top" in result.stdout and "impact speed" in result.stdout
    wrong = runner.invoke(app, ["fit", str(files["lefty.trc"]), "--right-handed"])
    assert wrong.exit_code == 2
    assert "left-handed swing" in wrong.stderr and wrong.stderr.count("\n") == 1


def test_mapping_from_a_file_and_bad_inputs(files, tmp_path):
    mapping = tmp_path / "lab.json"
    mapping.write_text(
        json.dumps({"name": "lab", "left_wrist": "LWRA", "club": "ClubHead", "hub": "C7"})
    )
    out = tmp_path / "a.json"
    ok = runner.invoke(
        app, ["import", str(files["swing.c3d"]), "--mapping", str(mapping), "--out", str(out)]
    )
    assert ok.exit_code == 0, ok.output
    assert "mapping lab" in ok.stdout
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(files["swing.c3d"].read_bytes()[:600])
    bad_trc = tmp_path / "bad.trc"
    bad_trc.write_text(files["lefty.trc"].read_text().replace("DataRate", "Rate", 1))
    junk = tmp_path / "junk.c3d"
    junk.write_text("hello\n")
    cases = {
        cut: "truncated C3D",
        bad_trc: "field DataRate",
        junk: "not a C3D, TRC or CSV file",
    }
    for path, words in cases.items():
        target = tmp_path / "never.json"
        result = runner.invoke(app, ["import", str(path), "--out", str(target)])
        assert result.exit_code == 2, result.output
        assert words in result.stderr and result.stderr.count("\n") == 1, result.stderr
        assert not target.exists()
    unknown = runner.invoke(
        app, ["import", str(files["swing.c3d"]), "--mapping", "vicon", "--out", str(out)]
    )
    assert unknown.exit_code == 2 and "unknown mapping 'vicon'" in unknown.stderr
