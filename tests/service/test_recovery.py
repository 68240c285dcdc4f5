"""Lost-job recovery (worker.recovery): which running jobs a worker's pass re-queues.

The start-up pass of a restarted worker re-queues the jobs its previous life held under the same
node name.  A job this very life has claimed before the pass runs (the pass is a thread, and a
busy or paused machine can run it late) must be left alone: re-queuing it would run it twice.
"""

from __future__ import annotations

import datetime as dt

from sqlmodel import Session

from app.core.celery import make_celery
from app.db import get_engine
from app.models import Job, JobStatus
from tests.utils.api import Api, swing_csv
from worker.recovery import requeue_lost

NODE = "w1@host"


def _running(api: Api, swing: dict, coach_id: int, worker: str, heartbeat: dt.datetime) -> int:
    with Session(get_engine(api.settings)) as s:
        row = Job(
            swing_id=swing["id"],
            golfer_id=swing["golfer_id"],
            coach_id=coach_id,
            kind="fit",
            options={"time_budget": 1.0},
            status=JobStatus.running,
            attempts=1,
            task_id=f"task-{worker}-{heartbeat.timestamp()}",
            worker=worker,
            heartbeat_at=heartbeat,
        )
        s.add(row)
        s.commit()
        return row.id


def _status(api: Api, job_id: int) -> str:
    with Session(get_engine(api.settings)) as s:
        return s.get(Job, job_id).status


def test_the_start_pass_requeues_only_what_a_previous_life_held(backend_env):
    api = Api(backend_env)
    token = api.coach()
    coach_id = api.request("GET", "/coaches/me", token).json()["id"]
    swing = api.upload_csv(token, api.golfer(token)["id"], swing_csv())
    now = dt.datetime.now(dt.UTC)
    started = now - dt.timedelta(seconds=2)  # this life's start, before its own claim below
    previous_life = _running(api, swing, coach_id, NODE, started - dt.timedelta(seconds=1))
    this_life = _running(api, swing, coach_id, NODE, now)
    other_alive = _running(api, swing, coach_id, "w2@host", now)
    stale = now - dt.timedelta(seconds=api.settings.stale_after + 5)
    other_dead = _running(api, swing, coach_id, "w3@host", stale)

    celery = make_celery(api.settings)
    requeued = requeue_lost(celery, api.settings, NODE, started)

    assert sorted(requeued) == sorted([previous_life, other_dead])
    assert _status(api, previous_life) == _status(api, other_dead) == JobStatus.queued
    assert _status(api, this_life) == _status(api, other_alive) == JobStatus.running
    # A later pass (no node: only stale heartbeats count) leaves the live claims alone too.
    assert requeue_lost(celery, api.settings) == []
    # Leave no job rows for other tests' workers on the shared test schema.
    assert api.request("DELETE", f"/swings/{swing['id']}", token).status_code == 204
    api.close()
