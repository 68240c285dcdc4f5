"""Fixtures every test directory shares: PostgreSQL in a private schema, Redis, the service on
each backend, real Celery workers (helpers in :mod:`tests.utils`), and markers by place."""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.utils.services import (
    DEFAULT_DATABASE_URL,
    DEFAULT_REDIS_URL,
    ROOT,
    Worker,
    require_service,
    service_env,
)


def pytest_configure(config: pytest.Config) -> None:
    """Nothing a test runs may touch the per-user data directory: the default one (settings
    read without DOWNSWING_DATA_DIR) is a private temporary directory for the session."""
    import tempfile

    home = Path(tempfile.mkdtemp(prefix="downswing-xdg-"))
    os.environ["XDG_DATA_HOME"] = str(home)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Markers by place: tests/browser/ drive a browser, tests/service/ run real services and
    worker processes; both are slow.  (``-m "not slow"`` is the quick loop.)"""
    for item in items:
        place = item.path.relative_to(ROOT / "tests").parts[0]
        if place == "browser":
            item.add_marker(pytest.mark.browser)
            item.add_marker(pytest.mark.slow)
        elif place == "service":
            item.add_marker(pytest.mark.services)
            item.add_marker(pytest.mark.slow)


# -- PostgreSQL and Redis ------------------------------------------------------------------------
@pytest.fixture(scope="session")
def postgres_url() -> Iterator[str]:
    """A PostgreSQL URL whose tables live in a schema of their own, dropped at the end.

    A private schema (via ``search_path``) lets several test sessions share the ``test``
    database without seeing each other's rows.
    """
    import sqlalchemy as sa

    base = os.environ.get("DOWNSWING_TEST_DATABASE_URL", DEFAULT_DATABASE_URL)
    schema = f"t_{os.getpid()}_{secrets.token_hex(3)}"
    try:
        engine = sa.create_engine(base, connect_args={"connect_timeout": 3})
        with engine.begin() as conn:
            conn.execute(sa.text(f'CREATE SCHEMA "{schema}"'))
    except Exception as exc:  # noqa: BLE001 - any failure to connect means "not available"
        require_service("PostgreSQL", False, f"{base}: {type(exc).__name__}: {exc}".splitlines()[0])
    sep = "&" if "?" in base else "?"
    yield f"{base}{sep}options=-csearch_path%3D{schema}"
    with engine.begin() as conn:
        conn.execute(sa.text(f'DROP SCHEMA "{schema}" CASCADE'))
    engine.dispose()


@pytest.fixture(scope="session")
def redis_url() -> str:
    import redis

    url = os.environ.get("DOWNSWING_TEST_REDIS_URL", DEFAULT_REDIS_URL)
    try:
        redis.Redis.from_url(url, socket_connect_timeout=3).ping()
    except Exception as exc:  # noqa: BLE001
        require_service("Redis", False, f"{url}: {type(exc).__name__}: {exc}")
    return url


@pytest.fixture(params=["embedded", "postgres+redis"])
def backend_env(request, tmp_path) -> dict[str, str]:
    """Service environment on the laptop defaults and on PostgreSQL + Redis."""
    if request.param == "embedded":
        return service_env(tmp_path / "data")
    return service_env(
        tmp_path / "data",
        request.getfixturevalue("postgres_url"),
        request.getfixturevalue("redis_url"),
    )


@pytest.fixture
def start_worker(tmp_path) -> Iterator:
    """``start_worker(env, name=...)`` starts a worker and waits for it; all are stopped at the end."""
    workers: list[Worker] = []

    def start(env: dict[str, str], name: str = "w1", concurrency: int = 1) -> Worker:
        w = Worker(env, tmp_path / f"worker-{name}-{len(workers)}.log", name, concurrency)
        workers.append(w)
        return w.wait_ready()

    yield start
    for w in workers:
        if not w._fh.closed:
            w.stop()
