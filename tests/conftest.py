"""Shared test helpers: real services or a visible skip, and real Celery worker processes.

Tests that need a server (PostgreSQL, Redis, a browser, docker-compose) call
:func:`require_service`: without the server they skip and say why, but under
``DOWNSWING_REQUIRE_SERVICES=1`` (CI) they fail instead, so a missing server is never silent.
"""

from __future__ import annotations

import os
import secrets
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_DATABASE_URL = "postgresql+psycopg://postgres@127.0.0.1:5432/test"
DEFAULT_REDIS_URL = "redis://127.0.0.1:6379/0"


def services_required() -> bool:
    return os.environ.get("DOWNSWING_REQUIRE_SERVICES") == "1"


def require_service(name: str, available: bool, reason: str = "") -> None:
    """Skip (or, under DOWNSWING_REQUIRE_SERVICES=1, fail) when ``name`` is not available."""
    if available:
        return
    message = f"{name} not available" + (f": {reason}" if reason else "")
    if services_required():
        pytest.fail(message + " (DOWNSWING_REQUIRE_SERVICES=1)", pytrace=False)
    pytest.skip(message)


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


# -- service configurations ----------------------------------------------------------------------
def service_env(
    data_dir: Path, database_url: str | None = None, redis_url: str | None = None, **extra: str
) -> dict[str, str]:
    """DOWNSWING_* variables for one service instance (API settings and worker processes)."""
    env = {
        "DOWNSWING_DATA_DIR": str(data_dir),
        "DOWNSWING_ADMIN_TOKEN": "admin-" + secrets.token_hex(8),
        # A queue of its own, so concurrent test sessions on one Redis never take each other's jobs.
        "DOWNSWING_QUEUE": f"test-{os.getpid()}-{secrets.token_hex(3)}",
        "DOWNSWING_HEARTBEAT_INTERVAL": "1",
        "DOWNSWING_STALE_AFTER": "6",
        **extra,
    }
    if database_url:
        env["DOWNSWING_DATABASE_URL"] = database_url
    if redis_url:
        env["DOWNSWING_REDIS_URL"] = redis_url
    return env


def settings_from(env: dict[str, str]):
    from app.core.config import Settings

    return Settings(
        _env_file=None, **{k.removeprefix("DOWNSWING_").lower(): v for k, v in env.items()}
    )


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


# -- a real Celery worker process -----------------------------------------------------------------
class Worker:
    """``celery -A worker.celery_app worker`` in its own process group, logging to a file."""

    def __init__(
        self, env: dict[str, str], log: Path, name: str = "w1", concurrency: int = 1
    ) -> None:
        self.log = log
        self._fh = open(log, "ab")
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "celery",
                "-A",
                "worker.celery_app",
                "worker",
                "--loglevel=INFO",
                f"--concurrency={concurrency}",
                "-n",
                f"{name}@%h",
                "--without-gossip",
                "--without-mingle",
            ],
            cwd=ROOT,
            env={**os.environ, **env},
            stdout=self._fh,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # its own process group: kill() takes the pool children too
        )

    def wait_ready(self, timeout: float = 60) -> Worker:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(
                    f"worker exited with {self.proc.returncode}:\n{self.log.read_text()}"
                )
            if " ready." in self.log.read_text(errors="replace"):
                return self
            time.sleep(0.1)
        raise TimeoutError(f"worker not ready after {timeout} s:\n{self.log.read_text()}")

    def kill(self) -> None:
        """SIGKILL the whole worker (main process and pool): a machine that lost power."""
        os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait(10)
        self._fh.close()

    def pause(self) -> None:
        """SIGSTOP the whole worker: its job freezes wherever it is, still 'running'."""
        os.killpg(self.proc.pid, signal.SIGSTOP)

    def resume(self) -> None:
        os.killpg(self.proc.pid, signal.SIGCONT)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)  # warm shutdown; the main process stops its pool
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(10)
        self._fh.close()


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
