"""Re-publishing queued jobs whose broker message is gone.

The job table is the source of truth, the broker only a way to wake a worker.  A broker can
lose messages: a Redis without persistence that restarts comes back empty, a flush or an
eviction empties a queue, a worker can die holding a message the embedded broker never gives
back.  The job rows then say ``queued`` and no worker will ever hear of them.

:func:`reconcile` runs in every worker (every ``heartbeat_interval``, see
:mod:`worker.recovery`).  It compares the queued jobs with the messages the broker holds for this
deployment's queue and re-publishes a job only when

* it has been queued for longer than ``stale_after`` (the API sends a job's message right
  after writing its row: a younger job may still be on its way), and
* no message for it is waiting in the queue, nor was taken by a worker within the last
  ``stale_after`` (a worker claims a job as soon as it takes its message: one taken longer ago
  whose job is still queued died with its worker).

The re-publication is conditional on the row's ``task_id`` being the one read, so when several
workers reconcile at once only one of them sends.  A duplicate that slips through anyway (a
message consumed between the two reads) is harmless: only one delivery can claim the row
(:mod:`worker.runner`).  So each lost job is sent once, not once per pass or per worker.
"""

from __future__ import annotations

import datetime as dt
import json
import logging
import time
from typing import Any

from celery import Celery
from kombu.transport.redis import Channel as RedisChannel
from sqlalchemy import update
from sqlmodel import Session, col, select

from app.core.config import Settings
from app.crud import row_id
from app.db import get_engine
from app.jobs import job_id_of, new_task_id, send_job
from app.models import Job, JobStatus
from worker.lifecycle import stale_before

log = logging.getLogger(__name__)


def messages_in_broker(celery: Celery, queue: str, taken_within: float) -> set[int]:
    """Ids of the jobs that have a message in ``queue``: waiting, or taken by a worker less than
    ``taken_within`` seconds ago."""
    with celery.connection_for_write() as conn:
        conn.ensure_connection(max_retries=1, timeout=5)
        channel = conn.default_channel
        if isinstance(channel, RedisChannel):
            task_ids = _redis_task_ids(channel, queue, taken_within)
        else:
            task_ids = _sqlalchemy_task_ids(channel, queue, taken_within)
    return {job_id for job_id in map(job_id_of, task_ids) if job_id is not None}


def _task_id(message: dict[str, Any]) -> str | None:
    headers = message.get("headers") or {}
    return headers.get("id") or (message.get("properties") or {}).get("correlation_id")


def _redis_task_ids(channel: Any, queue: str, taken_within: float) -> list[str]:
    client = channel.client
    ids = []
    for key in {channel._q_for_pri(queue, pri) for pri in channel.priority_steps}:
        ids += [_task_id(json.loads(raw)) for raw in client.lrange(key, 0, -1)]
    # Taken but not yet acknowledged: kept by delivery tag, with the time it was taken.
    recent = client.zrangebyscore(channel.unacked_index_key, time.time() - taken_within, "+inf")
    if recent:
        for raw in client.hmget(channel.unacked_key, recent):
            if raw is None:
                continue
            message, _exchange, routing_key = json.loads(raw)
            if routing_key == queue:
                ids.append(_task_id(message))
    return [i for i in ids if i]


def _sqlalchemy_task_ids(channel: Any, queue: str, taken_within: float) -> list[str]:
    # kombu's SQL transport: a taken message stays in its table, invisible, stamped when sent.
    session = channel.session
    queue_cls, message_cls = channel.queue_cls, channel.message_cls
    try:
        row = session.query(queue_cls).filter(queue_cls.name == queue).first()
        if row is None:
            return []
        sent_after = dt.datetime.now() - dt.timedelta(seconds=taken_within)
        payloads = (
            session.query(message_cls.payload, message_cls.visible, message_cls.sent_at)
            .filter(message_cls.queue_id == row.id)
            .all()
        )
    finally:
        session.commit()
    ids = []
    for payload, visible, sent_at in payloads:
        if visible or (sent_at is not None and sent_at >= sent_after):
            ids.append(_task_id(json.loads(payload)))
    return [i for i in ids if i]


def reconcile(celery: Celery, settings: Settings) -> list[int]:
    """Re-publish the queued jobs whose message is gone, once each; returns their ids."""
    grace = settings.stale_after
    cutoff = stale_before(settings)
    with Session(get_engine(settings)) as s:
        queued = [
            (row_id(job), job.task_id)
            for job in s.exec(
                select(Job).where(col(Job.status) == JobStatus.queued, col(Job.created_at) < cutoff)
            ).all()
        ]
        s.commit()
    if not queued:
        return []
    present = messages_in_broker(celery, settings.queue, taken_within=grace)
    republished = []
    for job_id, old_task_id in queued:
        if job_id in present:
            continue
        task_id = new_task_id(job_id)
        with Session(get_engine(settings)) as s:
            sent = col(Job.task_id)
            same = sent.is_(None) if old_task_id is None else sent == old_task_id
            n = s.exec(
                update(Job)
                .where(col(Job.id) == job_id, col(Job.status) == JobStatus.queued, same)
                .values(task_id=task_id)
            ).rowcount
            s.commit()
        if n:  # this worker won the row: nobody else sends it
            send_job(celery, job_id, task_id)
            republished.append(job_id)
    if republished:
        log.warning("re-published queued jobs whose broker message was lost: %s", republished)
    return republished
