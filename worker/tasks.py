"""Celery tasks: thin, taking a job id only; the work is in :mod:`worker.runner`."""

from __future__ import annotations

from typing import Any

from celery import Task
from sqlalchemy.exc import OperationalError

from app.core.config import get_settings
from app.jobs import TASK_NAME
from worker.celery_app import celery_app
from worker.runner import JobRunner


@celery_app.task(
    name=TASK_NAME,
    bind=True,
    acks_late=True,
    # Only a database that is briefly away (restart, failover, SQLite lock timeout) is worth a
    # retry; anything sim raises is recorded on the job as its failure.
    autoretry_for=(OperationalError,),
    retry_backoff=2,
    retry_backoff_max=60,
    max_retries=5,
)
def run_job(self: Task[[int], dict[str, Any]], job_id: int) -> dict[str, Any]:
    task_id, worker = self.request.id, self.request.hostname
    if task_id is None or worker is None:  # the claim is made in the name of a delivery
        raise RuntimeError("run_job runs as a task delivered to a worker, not as a function")
    return JobRunner(get_settings(), job_id, task_id=task_id, worker=worker).run()
