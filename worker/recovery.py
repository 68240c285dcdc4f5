"""Recovering jobs whose worker died.

Runs in every worker's main process.  When the worker is ready it

* re-queues jobs ``running`` under its own node name (it was that worker, now restarted),
* re-sends jobs still ``queued`` from before it started (their message may have been lost
  with a dead worker, or never sent because the broker was down),

and then, every ``heartbeat_interval``, re-queues ``running`` jobs whose heartbeat is older than
``stale_after`` (their worker was killed, its machine lost).  A job re-queued more than
``job_max_attempts`` times is failed instead of looping.  Duplicated messages are harmless: only
one delivery can claim the row (see :mod:`worker.runner`).
"""

from __future__ import annotations

import datetime as dt
import logging
import threading

from celery.signals import worker_ready, worker_shutdown
from sqlalchemy import and_, or_, update
from sqlmodel import Session, select

from app.core.config import get_settings
from app.db import get_engine
from app.jobs import send_job
from app.models import Job, JobStatus, utcnow

log = logging.getLogger(__name__)
_stop = threading.Event()


def requeue_lost(celery, node: str | None, include_queued: bool) -> list[int]:
    """Re-queue lost jobs once; returns their ids."""
    settings = get_settings()
    now = utcnow()
    stale = now - dt.timedelta(seconds=settings.stale_after)
    lost = and_(
        Job.status == JobStatus.running, or_(Job.heartbeat_at < stale, Job.heartbeat_at.is_(None))
    )
    if node is not None:
        lost = or_(lost, and_(Job.status == JobStatus.running, Job.worker == node))
    requeued: list[int] = []
    with Session(get_engine(settings)) as s:
        for job in s.exec(select(Job).where(lost)).all():
            if job.attempts >= settings.job_max_attempts:
                values = dict(
                    status=JobStatus.failed,
                    finished_at=now,
                    error=f"gave up after {job.attempts} attempts: the worker running it "
                    "was lost each time",
                )
            else:
                values = dict(status=JobStatus.queued, message="re-queued: its worker was lost")
            # Conditional on the row being unchanged since we read it, against a racing worker.
            n = s.exec(
                update(Job)
                .where(
                    Job.id == job.id, Job.status == JobStatus.running, Job.task_id == job.task_id
                )
                .values(**values)
            ).rowcount
            s.commit()
            if n and values["status"] == JobStatus.queued:
                requeued.append(job.id)
        if include_queued:
            cutoff = now - dt.timedelta(seconds=1)
            requeued += s.exec(
                select(Job.id).where(Job.status == JobStatus.queued, Job.created_at < cutoff)
            ).all()
    for job_id in requeued:
        send_job(celery, job_id)
    if requeued:
        log.warning("re-queued jobs %s", requeued)
    return requeued


def _watch(celery, node: str) -> None:
    settings = get_settings()
    try:
        requeue_lost(celery, node, include_queued=True)
    except Exception:
        log.exception("recovery at start failed")
    while not _stop.wait(settings.heartbeat_interval):
        try:
            requeue_lost(celery, None, include_queued=False)
        except Exception:
            log.exception("recovery pass failed")


@worker_ready.connect
def _on_ready(sender, **_kwargs) -> None:
    threading.Thread(
        target=_watch, args=(sender.app, sender.hostname), name="downswing-recovery", daemon=True
    ).start()


@worker_shutdown.connect
def _on_shutdown(**_kwargs) -> None:
    _stop.set()
