"""The service's commands: `downswing db upgrade`, `downswing coach create`, `downswing serve`."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import httpx

from tests.conftest import ROOT, service_env
from tests.service.conftest import Api, swing_csv

DOWNSWING = [sys.executable, "-c", "from app.cli import main; main()"]


def _run(args: list[str], env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(
        DOWNSWING + args,
        cwd=ROOT,
        env={**os.environ, **env},
        capture_output=True,
        text=True,
        timeout=120,
    )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_db_upgrade_and_coach_create_print_a_working_token(tmp_path):
    env = service_env(tmp_path / "data")
    r = _run(["db", "upgrade"], env)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "data" / "downswing.sqlite").exists()
    r = _run(["coach", "create", "Pete Cowen"], env)
    assert r.returncode == 0, r.stderr
    token = r.stdout.strip()  # stdout is the token alone: TOKEN=$(downswing coach create X)
    assert token.startswith("ds_") and "\n" not in token
    api = Api(env)
    me = api.request("GET", "/coaches/me", token)
    assert me.status_code == 200 and me.json()["name"] == "Pete Cowen"
    api.close()


def test_serve_starts_api_worker_and_viewer_and_prints_urls(tmp_path):
    port = _free_port()
    env = service_env(tmp_path / "data", DOWNSWING_VIEWER_PORT="0")
    token = _run(["coach", "create", "serve"], env).stdout.strip()
    log = open(tmp_path / "serve.log", "w+")
    proc = subprocess.Popen(
        DOWNSWING + ["serve", "--port", str(port)],
        cwd=ROOT,
        env={**os.environ, **env},
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    base = f"http://127.0.0.1:{port}/api/v1"
    try:
        deadline = time.monotonic() + 90
        while True:
            assert proc.poll() is None, open(tmp_path / "serve.log").read()
            try:
                if httpx.get(f"{base}/health", timeout=2).status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            assert time.monotonic() < deadline, open(tmp_path / "serve.log").read()
            time.sleep(0.3)
        out = open(tmp_path / "serve.log").read()
        assert f"http://127.0.0.1:{port}/api/v1" in out and f"http://127.0.0.1:{port}/" in out
        assert "viewer" in out
        # The worker it started runs a job.
        h = {"Authorization": f"Bearer {token}"}
        g = httpx.post(
            f"{base}/golfers", json={"name": "G", "height_m": 1.8, "mass_kg": 80}, headers=h
        ).json()
        s = httpx.post(
            f"{base}/golfers/{g['id']}/swings", files={"file": ("s.csv", swing_csv())}, headers=h
        ).json()
        job = httpx.post(
            f"{base}/swings/{s['id']}/jobs", json={"kind": "fit", "time_budget": 1}, headers=h
        ).json()
        deadline = time.monotonic() + 120
        while (status := httpx.get(f"{base}/jobs/{job['id']}", headers=h).json()["status"]) in (
            "queued",
            "running",
        ):
            assert time.monotonic() < deadline
            time.sleep(0.3)
        assert status == "succeeded", open(tmp_path / "serve.log").read()[-3000:]
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(40)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
    # The worker went down with it: nothing of the process group is left.
    time.sleep(0.5)
    try:
        os.killpg(proc.pid, 0)
        alive = True
    except ProcessLookupError:
        alive = False
    assert not alive, "serve left processes behind"
