"""Fixtures for the browser tests: Debian's chromium via Playwright, a live service, a viewer.

The data are real: recordings and motions come from ``sim.simulate`` of the paper's G. M. Hunt
vector (docs/model.md, "Best-fit vectors"), sampled every 10 ms with 2 mm of measurement noise, as
docs/model.md, "Identification", describes synthetic recordings.  Fit and near-optimal results come from a real Celery
worker running ``sim.fit`` / ``sim.optimize`` on that recording.
"""

from __future__ import annotations

import os
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import numpy as np
import pytest

from tests.conftest import ROOT, Worker, require_service, service_env, settings_from

CHROMIUM = "/usr/bin/chromium"
# VISER.md: the flags that run WebGL 2 in software (SwiftShader) in headless Chromium here.
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
]
ARTIFACTS = ROOT / "artifacts"
# The paper's near-optimal G. M. Hunt (only tau_a1 and t_w free, section 3(b)): 57.21 m/s.
GMH_NEAR_OPTIMAL = {"tau_a1": 2712.0, "t_w": 0.1215}


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    return ARTIFACTS


@pytest.fixture(scope="session")
def browser() -> Iterator:
    require_service(
        "chromium", os.path.exists(CHROMIUM), f"{CHROMIUM} is missing (apt-get install -y chromium)"
    )
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        context = p.chromium.launch_persistent_context(
            profile,
            executable_path=CHROMIUM,
            headless=True,
            args=CHROMIUM_FLAGS,
            viewport={"width": 1024, "height": 720},  # smaller frames render faster in software
        )
        yield context
        context.close()


@pytest.fixture
def page(browser):
    page = browser.new_page()
    yield page
    page.close()


# -- real swing data ---------------------------------------------------------------------------
def gmh_histories() -> tuple[dict, dict, dict]:
    """(fitted-vector result, near-optimal result, recording columns) of G. M. Hunt from sim."""
    from sim.presets import preset
    from sim.simulate import simulate

    model, params = preset("gmh")
    best = simulate(model, params, sample=0.002).to_dict()
    optimal = simulate(model, {**params, **GMH_NEAR_OPTIMAL}, sample=0.002).to_dict()
    rec = simulate(model, params, sample=0.01).to_dict()["history"]
    rng = np.random.default_rng(5)
    # The recording stops before impact, as a real one does (docs/model.md, "Identification").
    keep = np.asarray(rec["t"]) < best["impact_time"] - 0.003
    cols = {"t": np.asarray(rec["t"])[keep]}
    for out, (y, z) in {"wrist": ("wrist_y", "wrist_z"), "club": ("head_y", "head_z")}.items():
        for axis, key in (("y", y), ("z", z)):
            cols[f"{out}_{axis}"] = np.asarray(rec[key])[keep] + rng.normal(0.0, 0.002, keep.sum())
    return best, optimal, cols


def recording_csv(cols: dict[str, np.ndarray]) -> str:
    names = ["t", "wrist_y", "wrist_z", "club_y", "club_z"]
    rows = [",".join(f"{cols[n][i]:.5f}" for n in names) for i in range(len(cols["t"]))]
    return "\n".join([",".join(names), *rows]) + "\n"


@pytest.fixture(scope="session")
def gmh() -> tuple[dict, dict, dict]:
    return gmh_histories()


# -- the viewer on its own ---------------------------------------------------------------------
def scene_of_gmh(gmh, title: str):
    """The viewer's scene of G. M. Hunt's fitted and near-optimal swings, under ``title``."""
    from app.viewer.scene import build_scene

    best, optimal, cols = gmh
    recording = {
        "t": cols["t"],
        "wrist": np.c_[cols["wrist_y"], cols["wrist_z"]],
        "club": np.c_[cols["club_y"], cols["club_z"]],
    }
    return build_scene(title, best["parameters"]["phi"], recording, best, optimal)


@pytest.fixture(scope="module")
def viewer(gmh, tmp_path_factory):
    from app.viewer.server import start_viewer

    scenes = {
        (1, 7): scene_of_gmh(gmh, "G. M. Hunt (paper's vector)")
    }  # (coach, swing): what the database would grant

    def load(grant):
        if (grant.coach_id, grant.swing_id) not in scenes:
            raise LookupError(f"swing {grant.swing_id} is not coach {grant.coach_id}'s")
        return scenes[grant.coach_id, grant.swing_id]

    settings = settings_from(service_env(tmp_path_factory.mktemp("viewer")))
    handle = start_viewer(
        settings,
        loader=load,
        still_granted=lambda g: (g.coach_id, g.swing_id) in scenes,
        port=0,
    )
    handle.scenes = scenes
    yield handle
    handle.stop()


def colour_pixels(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 30) -> int:
    """How many pixels of an RGB(A) image lie within ``tol`` of ``rgb`` in every channel."""
    return int((np.abs(img[..., :3].astype(int) - np.array(rgb)).max(axis=-1) <= tol).sum())


def wait_for(predicate, timeout: float = 20.0, what: str = "condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


# -- the whole service, served over HTTP with a real worker -------------------------------------
@dataclass
class Service:
    base: str
    settings: object
    token: str
    other_token: str
    golfer_id: int
    swing_id: int
    other_swing_id: int
    fit: dict | None
    optimize: dict | None
    app: object
    viewer: object  # the viewer service (app.viewer.server.ViewerHandle), here in-process

    def api(self, token: str | None = None) -> httpx.Client:
        return httpx.Client(
            base_url=self.base + "/api/v1",
            headers={"Authorization": f"Bearer {token or self.token}"},
            timeout=30,
        )


def _run_job(client: httpx.Client, swing_id: int, spec: dict, timeout: float) -> dict:
    job = client.post(f"/swings/{swing_id}/jobs", json=spec).raise_for_status().json()
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = client.get(f"/jobs/{job['id']}").raise_for_status().json()
        if job["status"] in ("succeeded", "failed", "cancelled"):
            break
        time.sleep(0.5)
    assert job["status"] == "succeeded", f"{spec['kind']} job did not succeed: {job}"
    return client.get(f"/jobs/{job['id']}/result").raise_for_status().json()["data"]


@pytest.fixture(scope="session")
def service(gmh, tmp_path_factory) -> Iterator[Service]:
    import uvicorn
    from sqlmodel import Session

    from app.crud import create_coach
    from app.db import get_engine
    from app.main import create_app
    from app.viewer.server import start_viewer

    tmp = tmp_path_factory.mktemp("service")
    env = service_env(tmp / "data")
    viewer = start_viewer(settings_from(env), port=0)
    env["DOWNSWING_VIEWER_PORT"] = str(viewer.port)  # where the dashboard's links point
    settings = settings_from(env)
    app = create_app(settings)
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning"))
    thread = threading.Thread(target=server.run, name="uvicorn", daemon=True)
    thread.start()
    wait_for(lambda: server.started, what="uvicorn to start")
    port = server.servers[0].sockets[0].getsockname()[1]
    base = f"http://127.0.0.1:{port}"
    with Session(get_engine(settings)) as s:
        _, token = create_coach(s, "Test Coach")
        _, other_token = create_coach(s, "Other Coach")

    _, _, cols = gmh
    csv = recording_csv(cols)
    swing_ids = []
    for tok in (token, other_token):
        with httpx.Client(
            base_url=base + "/api/v1", headers={"Authorization": f"Bearer {tok}"}
        ) as c:
            golfer = (
                c.post(
                    "/golfers",
                    json={
                        "name": "G. M. Hunt",
                        "handedness": "right",
                        "height_m": 1.83,
                        "mass_kg": 90,
                    },
                )
                .raise_for_status()
                .json()
            )
            swing = (
                c.post(
                    f"/golfers/{golfer['id']}/swings",
                    files={"file": ("gmh.csv", csv, "text/csv")},
                    data={"date": "2024-05-20", "club": "driver", "label": "synthetic GMH"},
                )
                .raise_for_status()
                .json()
            )
            swing_ids.append((golfer["id"], swing["id"]))

    worker = Worker(env, tmp / "worker.log").wait_ready()
    try:
        with httpx.Client(
            base_url=base + "/api/v1", headers={"Authorization": f"Bearer {token}"}
        ) as c:
            fit = _run_job(c, swing_ids[0][1], {"kind": "fit", "time_budget": 40}, timeout=90)
            optimize = _run_job(
                c,
                swing_ids[0][1],
                {"kind": "optimize", "free": "paper", "time_budget": 20},
                timeout=60,
            )
        yield Service(
            base,
            settings,
            token,
            other_token,
            swing_ids[0][0],
            swing_ids[0][1],
            swing_ids[1][1],
            fit,
            optimize,
            app,
            viewer,
        )
    finally:
        worker.stop()
        viewer.stop()
        server.should_exit = True
        thread.join(timeout=10)


@pytest.fixture
def logged_in(page, service):
    page.context.clear_cookies()  # the browser profile is shared: start every test logged out
    page.goto(service.base + "/dashboard/")
    page.fill("#token", service.token)
    page.click("form[action='/dashboard/login'] button[type=submit]")
    page.wait_for_url(service.base + "/dashboard/")
    return page
