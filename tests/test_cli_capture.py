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
    """A speed stated at impact (here the model's own, as a launch monitor would give it) is
    kept with the capture, and the fit sets its head speed beside it: within 1 %, the
    tolerance of a fit's speed on this capture (the paper golfers' identification's)."""
    from sim.simulate import simulate

    model, params = preset("gmh")
    speed = simulate(model, params).impact_speed
    out = tmp_path / "swing.json"
    result = runner.invoke(
        app,
        ["import", str(files["swing.c3d"]), "--out", str(out), "--json"]
        + ["--stated-speed", f"{speed:.2f}"],
    )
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
    measured = d["measured"]
    assert measured["stated_speed"] == round(speed, 2) and measured["stated_time"] is None
    assert measured["fitted_at_stated"] == d["impact_speed"]
    assert abs(measured["stated_difference_percent"]) < 1.0
    human = runner.invoke(app, ["fit", str(out), "--preset", "gmh"])
    assert human.exit_code == 0, human.output
    assert f"stated {round(speed, 2):.2f} m/s at impact: the fit's head" in human.stdout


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


DATA = Path(__file__).parent / "data"


def test_import_the_real_gears_export_with_and_without_a_mapping(tmp_path):
    """No mapping: the file's MANUFACTURER names GEARS; the report says what was dropped
    and filled.  A mapping file naming Marker_2:2:1 exactly imports it too."""
    gears = DATA / "gears_tour_average_iron.c3d"
    out = tmp_path / "g.json"
    plain = runner.invoke(app, ["import", str(gears), "--out", str(out)])
    assert plain.exit_code == 0, plain.output
    assert "mapping gears" in plain.stdout
    assert "dropped Marker_0:0:0: jumps" in plain.stdout
    assert "filled RShoulderTop in frames 1-562: rigid-body fit" in plain.stdout
    assert json.loads(out.read_text())["report"]["club"]["head"][0] == "Marker_2:2:1"
    mapping = tmp_path / "gears.json"
    mapping.write_text(
        json.dumps(
            {
                "name": "by-hand",
                "left_wrist": "LWristTop",
                "right_wrist": "RWristTop",
                "left_shoulder": "LShoulderTop>LShoulderBack>BackLeft>BackTop",
                "right_shoulder": "RShoulderTop>RShoulderBack>BackRight>BackTop",
                "club": ["Marker_3:3:1", "Marker_2:2:1"],
            }
        )
    )
    named = runner.invoke(
        app, ["import", str(gears), "--mapping", str(mapping), "--out", str(out), "--json"]
    )
    assert named.exit_code == 0, named.output
    assert json.loads(named.stdout)["labels_used"]["club"] == ["Marker_3:3:1", "Marker_2:2:1"]


def test_import_the_real_hands_and_club_trc(tmp_path):
    meta = json.loads((DATA / "neal_TW_wiffle.json").read_text())
    out = tmp_path / "n.json"
    result = runner.invoke(
        app, ["import", str(DATA / "neal_TW_wiffle.trc"), "--out", str(out), "--json"]
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["mapping"]["name"] == "hands-club"
    assert abs(report["segmentation"]["t_impact"] - meta["events_s"]["I"]) < 0.005
    assert report["report"]["hub"]["sigma_mm"][0] > 0


def test_import_keeps_a_stated_speed_and_its_instant(tmp_path):
    """The sheet's stated club-head speed at its impact sample: kept with the capture, its
    instant carried to the recording's clock (from the segmented top) exactly; what cannot be
    a statement is a one-line error naming the field, exit 2, nothing written."""
    meta = json.loads((DATA / "neal_TW_wiffle.json").read_text())
    trc, out = str(DATA / "neal_TW_wiffle.trc"), tmp_path / "n.json"
    at = meta["events_s"]["I"]
    stated = ["--stated-speed", str(meta["club_head_speed_mps"]), "--stated-at", str(at)]
    result = runner.invoke(app, ["import", trc, "--out", str(out), *stated])
    assert result.exit_code == 0, result.output
    assert f"stated club-head speed 51.19 m/s at {at:.4f} s" in result.stdout
    stored = json.loads(out.read_text())
    assert stored["source"]["stated"] == {"speed": meta["club_head_speed_mps"], "t": at}
    top = stored["segmentation"]["t_top"]
    assert stored["recording"]["stated_time"] == pytest.approx(at - top, abs=1e-12)
    for args, field in (
        (["--stated-speed", "0"], "stated_speed"),
        (["--stated-speed", "150"], "stated_speed"),
        (["--stated-at", "2.0"], "t_stated"),
        (["--stated-speed", "50", "--stated-at", "99"], "t_stated"),
        (["--stated-speed", "50", "--stated-at", "0.5"], "t_stated"),
    ):
        bad = tmp_path / "bad.json"
        refused = runner.invoke(app, ["import", trc, "--out", str(bad), *args])
        assert refused.exit_code == 2, (args, refused.output)
        assert f"field {field}" in refused.stderr and refused.stderr.count("\n") == 1
        assert not bad.exists()


def test_synth_a_realistic_capture_and_import_it(tmp_path):
    """--realistic: the trail shoulder occluded for 85 % of the capture, filled on import;
    --hands-only: no shoulders, the hub from the hands' arc; options apply to --capture."""
    path = tmp_path / "real.c3d"
    made = runner.invoke(app, ["synth", "-p", "gmh", "--capture", str(path), "--realistic"])
    assert made.exit_code == 0, made.output
    out = tmp_path / "real.json"
    result = runner.invoke(app, ["import", str(path), "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    (fill,) = json.loads(result.stdout)["report"]["filled"]
    assert fill["label"] == "RSHO" and fill["from"] == ["CLAV", "STRN", "T10"]
    hands = tmp_path / "hands.trc"
    made = runner.invoke(
        app,
        [
            "synth",
            "-p",
            "lampsas",
            "--capture",
            str(hands),
            "--hands-only",
            "--hub-travel-cm",
            "12",
        ],
    )
    assert made.exit_code == 0, made.output
    result = runner.invoke(app, ["import", str(hands), "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["report"]["hub"]["sigma_mm"][0] > 0
    wrong = runner.invoke(app, ["synth", "-p", "gmh", "--realistic"])
    assert wrong.exit_code == 2 and "apply to --capture" in wrong.stderr
    bad = runner.invoke(
        app, ["synth", "-p", "gmh", "--capture", str(path), "--occlude-shoulder", "1.5"]
    )
    assert bad.exit_code == 2 and "--occlude-shoulder" in bad.stderr
