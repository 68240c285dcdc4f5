"""Queueing jobs: the API writes the job row, then sends its id (never the object) to Celery."""

from __future__ import annotations

import uuid

from celery import Celery

TASK_NAME = "downswing.run_job"


def send_job(celery: Celery, job_id: int) -> str:
    """Send job ``job_id`` to the workers; returns the Celery task id (a new one each send)."""
    task_id = f"job-{job_id}-{uuid.uuid4().hex[:12]}"
    celery.send_task(
        TASK_NAME,
        args=[job_id],
        task_id=task_id,
        retry=True,
        retry_policy={"max_retries": 2, "interval_start": 0.2, "interval_step": 0.5},
    )
    return task_id
