"""The workers' Celery app (``celery -A worker.celery_app worker``), configured from the
environment by the factory the API uses too (:mod:`app.core.celery`).

Each pool process warms up as it starts, before it takes a job: it imports what a job runs
(the fit, the search, the studies, and scipy's optimisers beneath them) and loads every compiled
kernel from numba's cache (:func:`sim.warm_up`), so that no job, the first one included, pays
for imports or the compiler.  Celery waits for a starting pool process for
``worker_proc_alive_timeout`` (raised in :func:`app.core.celery.make_celery` to cover a cold
cache, which compiles).
"""

from __future__ import annotations

import logging
import os

from celery.signals import worker_process_init

from app.core.celery import make_celery
from app.core.config import get_settings

log = logging.getLogger(__name__)

celery_app = make_celery(get_settings(), include=["worker.tasks", "worker.recovery"])


@worker_process_init.connect
def warm_up(**_kwargs: object) -> None:
    """Ready this pool process for its first job (see the module's docstring)."""
    import sim
    import sim.fit
    import sim.optimize
    import sim.studies  # (imported for what importing costs: once, here)

    log.info("pool process %s: kernels ready in %.2f s", os.getpid(), sim.warm_up())
