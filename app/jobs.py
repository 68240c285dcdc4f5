"""Queueing jobs: the API writes the job row, then sends its id (never the object) to Celery."""

from __future__ import annotations

import re
import uuid

from celery import Celery

TASK_NAME = "downswing.run_job"
_TASK_ID = re.compile(r"job-(\d+)-[0-9a-f]+")


def new_task_id(job_id: int) -> str:
    """A fresh Celery task id for one sending of job ``job_id`` (it names the job)."""
    return f"job-{job_id}-{uuid.uuid4().hex[:12]}"


def job_id_of(task_id: str) -> int | None:
    """The job a task id of :func:`new_task_id` names; None for any other id."""
    match = _TASK_ID.fullmatch(task_id)
    return int(match.group(1)) if match else None


def send_job(celery: Celery, job_id: int, task_id: str | None = None) -> str:
    """Send job ``job_id`` to the workers; returns the Celery task id (a new one each send)."""
    task_id = task_id or new_task_id(job_id)
    celery.send_task(
        TASK_NAME,
        args=[job_id],
        task_id=task_id,
        retry=True,
        retry_policy={"max_retries": 2, "interval_start": 0.2, "interval_step": 0.5},
    )
    return task_id
