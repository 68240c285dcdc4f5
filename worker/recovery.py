"""Recovering jobs whose worker died, or whose broker message was lost.

Runs in every worker's main process.  When the worker is ready it re-queues jobs ``running``
under its own node name whose last heartbeat is older than its start (it was that worker, now
restarted: a job this worker has itself claimed since is left alone); then, every
``heartbeat_interval``, it

* re-queues ``running`` jobs whose heartbeat is older than ``stale_after`` (their worker was
  killed, its machine lost); a job re-queued more than ``job_max_attempts`` times is failed
  instead of looping;
* re-publishes ``queued`` jobs whose broker message is gone (:mod:`worker.reconciler`): a broker
  restarted empty, a message never sent, or one a dead worker took with it.

Duplicated messages are harmless: only one delivery can claim the row (see
:mod:`worker.runner`).
"""

from __future__ import annotations

import datetime as dt
import logging
import threading

from celery import Celery
from celery.signals import worker_ready, worker_shutdown
from celery.worker.consumer import Consumer
from sqlalchemy import and_, or_, update
from sqlmodel import Session, col, select

from app.core.config import Settings, get_settings
from app.crud import row_id
from app.db import get_engine
from app.jobs import new_task_id, send_job
from app.models import Job, JobStatus, utcnow
from worker.lifecycle import given_up, worker_lost
from worker.reconciler import reconcile

log = logging.getLogger(__name__)
_stop = threading.Event()


def requeue_lost(
    celery: Celery,
    settings: Settings,
    node: str | None = None,
    started: dt.datetime | None = None,
) -> list[int]:
    """Re-queue the running jobs whose worker is lost, once; a job that lost its worker
    ``job_max_attempts`` times is failed instead.  Returns the ids of the re-queued jobs.

    Lost: a heartbeat older than ``stale_after`` (:func:`worker.lifecycle.worker_lost`), or
    (given ``node`` and ``started``, the restarted worker's name and start) a job held under
    that name whose last heartbeat is older than the start: a previous life of this worker took
    it.  A claim by the present life writes its heartbeat after ``started``, so the first pass
    cannot mistake it, however late it runs.
    """
    now = utcnow()
    lost = worker_lost(settings, now)
    if node is not None and started is not None:
        lost = or_(
            lost,
            and_(
                col(Job.status) == JobStatus.running,
                col(Job.worker) == node,
                col(Job.heartbeat_at) < started,
            ),
        )
    requeued: list[tuple[int, str]] = []
    with Session(get_engine(settings)) as s:
        for job in s.exec(select(Job).where(lost)).all():
            job_id = row_id(job)
            task_id = new_task_id(job_id)
            error = given_up(settings, job.attempts)
            values: dict[str, object]
            if error is not None:
                values = {"status": JobStatus.failed, "finished_at": now, "error": error}
            else:
                values = {
                    "status": JobStatus.queued,
                    "task_id": task_id,
                    "message": "re-queued: its worker was lost",
                }
            # Conditional on the row being unchanged since we read it, against a racing worker.
            n = s.exec(
                update(Job)
                .where(
                    col(Job.id) == job_id,
                    col(Job.status) == JobStatus.running,
                    col(Job.task_id) == job.task_id,
                )
                .values(**values)
            ).rowcount
            s.commit()
            if n and values["status"] == JobStatus.queued:
                requeued.append((job_id, task_id))
    for job_id, task_id in requeued:
        send_job(celery, job_id, task_id)
    if requeued:
        log.warning("re-queued jobs %s", [job_id for job_id, _ in requeued])
    return [job_id for job_id, _ in requeued]


def _watch(celery: Celery, node: str, started: dt.datetime) -> None:
    settings = get_settings()
    mine: str | None = node  # at start: also the jobs this node name held before a restart
    while True:
        try:
            requeue_lost(celery, settings, mine, started)
        except Exception:
            log.exception("recovery pass failed")
        mine = None
        try:
            reconcile(celery, settings)
        except Exception as exc:  # noqa: BLE001 - broker or database away: the next pass retries
            log.warning("reconciling queued jobs with the broker failed: %r", exc)
        if _stop.wait(settings.heartbeat_interval):
            return


@worker_ready.connect
def _on_ready(sender: Consumer, **_kwargs: object) -> None:
    # worker_ready's sender is the worker's consumer: its app, and the node name it runs as.
    # The start is taken before the worker consumes anything: every claim of this life
    # heartbeats later.
    started = utcnow()
    threading.Thread(
        target=_watch,
        args=(sender.app, sender.hostname, started),
        name="downswing-recovery",
        daemon=True,
    ).start()


@worker_shutdown.connect
def _on_shutdown(**_kwargs: object) -> None:
    _stop.set()
