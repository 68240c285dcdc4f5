"""``downswing session synth|fit|plan``: a session written, fitted and planned from the command
line; one-line errors with exit status 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from sim.cli import app

runner = CliRunner()


def run(*args: str) -> str:
    result = runner.invoke(app, list(args))
    assert result.exit_code == 0, result.output
    return result.stdout


@pytest.fixture(scope="module")
def session_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("session")
    text = run(
        "session",
        "synth",
        "--preset",
        "gmh",
        "--set",
        "I_s=0.488",
        "--protocol",
        "session-8",
        "--noise-mm",
        "3",
        "--seed",
        "4",
        "--out",
        str(out),
        "--json",
    )
    written = json.loads(text)
    assert len(written["swings"]) == 8
    return out


def test_synth_writes_recordings_and_a_manifest(session_dir: Path) -> None:
    manifest = json.loads((session_dir / "session.json").read_text())
    assert manifest["format"] == "downswing-session"
    kinds = [s["kind"] for s in manifest["swings"]]
    assert kinds.count("torso") == 2 and kinds.count("torso-arms") == 2 and kinds.count("full") == 4
    assert manifest["synthetic"]["golfer"]["body"]["I_s"] == pytest.approx(0.488)
    first = (session_dir / manifest["swings"][0]["file"]).read_text().splitlines()[0]
    assert first == "t,shoulder_y,shoulder_z"
    assert any(s["additions"] for s in manifest["swings"])
    assert {s["club"] for s in manifest["swings"] if s["kind"] == "full"} == {"paper-driver"}


def test_fit_json_and_human(session_dir: Path) -> None:
    out = json.loads(run("session", "fit", str(session_dir), "--json"))
    assert out["body"]["I_s"]["value"] == pytest.approx(0.488, rel=0.05)
    assert out["body_version"]["format"] == "downswing-body"
    assert set(out["strengths"]) == {"tau_smx", "tau_amx", "tau_wmx"}
    human = run("session", "fit", str(session_dir))
    assert "determined by the data" in human and "err %" in human  # the truth beside
    assert "fixed from the tables" in human


def test_plan_from_a_preset_and_from_a_session(session_dir: Path) -> None:
    empty = json.loads(run("session", "plan", "--preset", "gmh", "--json"))
    assert empty["meets_targets"] and empty["protocol"]
    assert empty["ranking"][0]["criterion"] <= empty["ranking"][-1]["criterion"]
    after = json.loads(run("session", "plan", str(session_dir), "--json"))
    assert after["current"]["I_a"] is not None
    human = run("session", "plan", "--preset", "gmh")
    assert "record next" in human and "recommended protocol" in human


def test_planned_protocol_and_protocol_files(tmp_path: Path) -> None:
    plan = tmp_path / "plan.json"
    plan.write_text(run("session", "plan", "--preset", "gmh", "--json"))
    out = json.loads(
        run("session", "synth", "--protocol", str(plan), "--out", str(tmp_path / "s"), "--json")
    )
    assert len(out["swings"]) == len(json.loads(plan.read_text())["protocol"])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["session", "fit", "/nonexistent"], "not a directory"),
        (["session", "synth", "--out", "x", "--set", "M_q=1"], "set.M_q"),
        (["session", "synth", "--out", "x", "--protocol", "nine-holes"], "nine-holes"),
        (["session", "synth", "--out", "x", "--set", "z2=0.5"], "set.z2"),
        (["session", "plan"], "give a session DIR or --preset"),
        (["session", "plan", "--preset", "lampsas"], "not a shoulder-arm-club golfer"),
        (["session", "synth", "--out", "x", "--noise-mm", "-1"], "noise-mm"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args: list[str], message: str, tmp_path: Path) -> None:
    result = runner.invoke(
        app, [a.replace("x", str(tmp_path / "x")) if a == "x" else a for a in args]
    )
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr


def test_bad_manifest_names_the_field(tmp_path: Path) -> None:
    (tmp_path / "session.json").write_text(
        json.dumps({"swings": [{"kind": "full", "file": "a.csv", "additions": [{"body": "grip"}]}]})
    )
    result = runner.invoke(app, ["session", "fit", str(tmp_path)])
    assert result.exit_code == 2
    assert "swings[0].additions[0].mass_kg" in result.stderr
