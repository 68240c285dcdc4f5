"""The workers' Celery app (``celery -A worker.celery_app worker``), configured from the
environment by the factory the API uses too (:mod:`app.core.celery`)."""

from __future__ import annotations

from app.core.celery import make_celery
from app.core.config import get_settings

celery_app = make_celery(get_settings(), include=["worker.tasks", "worker.recovery"])
