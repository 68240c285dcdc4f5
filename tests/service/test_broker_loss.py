"""Queued jobs survive a broker that loses its messages: the job table is the source of truth.

A Redis without persistence, SIGKILLed and restarted empty, forgets every queued message.  The
workers' reconciler finds the queued jobs that no message names any more and publishes each
once; new jobs run meanwhile.
"""

from __future__ import annotations

import datetime as dt
import re
import shutil
import subprocess
from pathlib import Path

import pytest
import redis
from sqlmodel import Session

from app.core.celery import make_celery
from app.db import get_engine
from app.models import Job
from tests.utils.api import Api, swing_csv
from tests.utils.services import free_port, require_service, service_env
from tests.utils.wait import wait_for
from worker.reconciler import messages_in_broker, reconcile


class RedisServer:
    """A private ``redis-server`` without persistence, on a fixed port so it can come back."""

    def __init__(self, directory: Path) -> None:
        exe = shutil.which("redis-server")
        require_service("redis-server", exe is not None, "apt-get install redis-server")
        self.exe, self.dir, self.port = exe, directory, free_port()
        self.url = f"redis://127.0.0.1:{self.port}/0"
        self.proc: subprocess.Popen | None = None

    def start(self) -> RedisServer:
        self.proc = subprocess.Popen(
            [
                self.exe,
                "--port",
                str(self.port),
                "--bind",
                "127.0.0.1",
                "--save",
                "",
                "--appendonly",
                "no",
                "--dir",
                str(self.dir),
            ],
            stdout=subprocess.DEVNULL,
        )
        client = redis.Redis.from_url(self.url, socket_connect_timeout=1)

        def pong() -> bool:
            try:
                return bool(client.ping())
            except redis.ConnectionError:
                return False

        wait_for(
            pong,
            60,
            "redis-server to answer",
            alive=lambda: None if self.proc.poll() is None else "redis-server exited",
        )
        return self

    def kill(self) -> None:
        self.proc.kill()  # SIGKILL: no chance to save anything
        self.proc.wait(10)

    def client(self) -> redis.Redis:
        return redis.Redis.from_url(self.url)


@pytest.fixture
def private_redis(tmp_path):
    server = RedisServer(tmp_path).start()
    yield server
    if server.proc.poll() is None:
        server.kill()


def _old_queued_job(api: Api, swing: dict, age_s: float = 60) -> int:
    """A queued job row with no message anywhere: as a lost one looks."""
    with Session(get_engine(api.settings)) as s:
        row = Job(
            swing_id=swing["id"],
            golfer_id=swing["golfer_id"],
            coach_id=api.request("GET", "/coaches/me", api.token).json()["id"],
            kind="fit",
            options={"time_budget": 1.0},
            created_at=dt.datetime.now(dt.UTC) - dt.timedelta(seconds=age_s),
        )
        s.add(row)
        s.commit()
        return row.id


def test_reconcile_publishes_each_lost_job_once(backend_env):
    api = Api(backend_env)
    api.token = api.coach()
    swing = api.upload_csv(api.token, api.golfer(api.token)["id"], swing_csv())
    celery = make_celery(api.settings)
    lost = _old_queued_job(api, swing)
    young = _old_queued_job(api, swing, age_s=0)  # its message may still be on its way
    sent = api.job(api.token, swing["id"], kind="fit", time_budget=1.0)  # message in the queue
    assert messages_in_broker(celery, api.settings.queue, taken_within=6) == {sent["id"]}

    assert reconcile(celery, api.settings) == [lost]
    assert messages_in_broker(celery, api.settings.queue, taken_within=6) == {sent["id"], lost}
    # Every later pass, from this worker or another, finds the message and sends nothing.
    assert reconcile(celery, api.settings) == []
    assert reconcile(make_celery(api.settings), api.settings) == []
    assert young not in messages_in_broker(celery, api.settings.queue, taken_within=6)
    # Leave no queued rows for other tests' workers on the shared test schema.
    assert api.request("DELETE", f"/swings/{swing['id']}", api.token).status_code == 204
    api.close()


def test_jobs_queued_when_redis_restarts_empty_all_succeed(
    tmp_path, postgres_url, private_redis, start_worker
):
    env = service_env(tmp_path / "data", postgres_url, private_redis.url)
    api = Api(env)
    token = api.coach()
    swing = api.upload_csv(token, api.golfer(token)["id"], swing_csv())
    worker = start_worker(env)  # its start-up recovery pass is over once it is ready
    worker.pause()  # nobody consumes: the messages wait in Redis
    try:
        queued = [api.job(token, swing["id"], kind="fit", time_budget=1.0)["id"] for _ in range(3)]
        # Published: in Redis, but for the one the idle worker's blocking pop may have taken
        # into its socket just before it was paused (lost with Redis all the same).
        assert private_redis.client().llen(env["DOWNSWING_QUEUE"]) >= len(queued) - 1

        private_redis.kill()
        private_redis.start()  # empty: the three messages are gone
        assert private_redis.client().llen(env["DOWNSWING_QUEUE"]) == 0
        assert api.request("GET", f"/jobs/{queued[0]}", token).json()["status"] == "queued"
    finally:
        worker.resume()

    # New jobs run meanwhile, and the lost ones are published again by the running worker.
    fresh = api.job(token, swing["id"], kind="fit", time_budget=1.0)["id"]
    for job_id in [*queued, fresh]:
        done = api.wait(token, job_id, timeout=180)
        assert done["status"] == "succeeded", done
        assert done["attempts"] == 1
    # Each lost job was re-published once: no flood of duplicates.
    log = worker.log.read_text()
    republished = [
        int(i)
        for line in re.findall(
            r"re-published queued jobs whose broker message was lost: \[(.*)\]", log
        )
        for i in line.split(",")
    ]
    # (The one a paused worker had already read off its socket was not lost: it ran as sent.)
    ours = [i for i in republished if i in queued]
    assert len(ours) == len(set(ours)) >= len(queued) - 1, log[-3000:]
    api.close()
