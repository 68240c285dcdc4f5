"""When a running job's worker counts as lost, and when a job is given up: the rules that the
runner (claiming a job), the recovery pass (re-queueing lost jobs) and the reconciler
(re-publishing lost messages) all apply.

* A ``running`` job whose heartbeat is older than ``stale_after`` has lost its worker; a
  ``queued`` job younger than ``stale_after`` may still have its message on the way.
* A job is claimed at most ``job_max_attempts`` times: one whose worker was lost that often is
  failed, with :func:`given_up`'s message, instead of being tried again.
"""

from __future__ import annotations

import datetime as dt

from sqlalchemy import ColumnElement, and_, or_
from sqlmodel import col

from app.core.config import Settings
from app.models import Job, JobStatus, utcnow


def stale_before(settings: Settings, now: dt.datetime | None = None) -> dt.datetime:
    """The cut-off: a heartbeat (or a queued job's creation) before it is ``stale_after`` old."""
    return (now or utcnow()) - dt.timedelta(seconds=settings.stale_after)


def worker_lost(settings: Settings, now: dt.datetime | None = None) -> ColumnElement[bool]:
    """The jobs ``running`` under a worker that is lost: no heartbeat for ``stale_after``."""
    heartbeat = col(Job.heartbeat_at)
    return and_(
        col(Job.status) == JobStatus.running,
        or_(heartbeat < stale_before(settings, now), heartbeat.is_(None)),
    )


def given_up(settings: Settings, attempts: int) -> str | None:
    """The error of a job whose worker was lost in each of its ``attempts`` claims, once they
    reach ``job_max_attempts``; None while it may be tried again."""
    if attempts < settings.job_max_attempts:
        return None
    return f"gave up after {attempts} attempts: the worker running it was lost each time"
