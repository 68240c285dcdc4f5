"""Celery configuration.

Broker and result store: Redis when ``DOWNSWING_REDIS_URL`` is set.  Without it, an embedded
broker that needs no server: kombu's SQLAlchemy transport on a SQLite file
``DATA_DIR/broker.sqlite`` (and results in ``DATA_DIR/results.sqlite``).  Its trade-offs,
accepted for one laptop:

* workers poll the table (every 0.2 s, worker/transport.py) instead of being pushed
  messages: a little latency and idle load, nothing else;
* it is a file, so API and workers must share one machine (one filesystem), and writes queue
  up behind SQLite's single writer: fine for tens of uploads a second, not for a fleet;
* a message taken by a worker that then dies is not redelivered by the transport (it stays
  invisible in the table).  That is covered by the job table, the source of truth: every
  worker re-queues jobs whose heartbeat has stopped (``worker.recovery``), on both brokers.
"""

from __future__ import annotations

from celery import Celery
from kombu import Queue

import worker.transport  # noqa: F401  (registers the embedded broker's URL scheme)
from app.core.config import Settings, get_settings


def make_celery(settings: Settings) -> Celery:
    if settings.redis_url is None:
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        # Passed on to sqlalchemy.create_engine: wait for SQLite's lock instead of failing.
        transport_options = {"connect_args": {"timeout": 30}}
    else:
        transport_options = {"visibility_timeout": settings.visibility_timeout}

    celery = Celery(
        "downswing",
        broker=settings.broker_url,
        backend=settings.result_backend,
        include=["worker.tasks", "worker.recovery"],
    )
    celery.conf.update(
        task_queues=[Queue(settings.queue)],
        task_default_queue=settings.queue,
        broker_transport_options=transport_options,
        result_backend_transport_options=transport_options if settings.redis_url else {},
        broker_connection_retry_on_startup=True,
        task_serializer="json",
        result_serializer="json",
        accept_content=["json"],
        result_expires=24 * 3600,
        # A task is acknowledged when it finishes, not when it starts, and a worker process that
        # dies mid-task gives its message back: a killed worker does not lose the job.
        task_acks_late=True,
        task_reject_on_worker_lost=True,
        # Long numerical jobs: take one message at a time so others stay free for idle workers.
        worker_prefetch_multiplier=1,
        task_soft_time_limit=settings.job_soft_time_limit,
        task_time_limit=settings.job_hard_time_limit,
        task_track_started=True,
        broker_connection_timeout=5,
        worker_hijack_root_logger=False,
    )
    return celery


# The worker's app (``celery -A worker.celery_app worker``), configured from the environment.
celery_app = make_celery(get_settings())
