"""Service settings, read from ``DOWNSWING_*`` environment variables (and a ``.env`` file)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="DOWNSWING_", env_file=".env", extra="ignore")

    data_dir: Path = Field(
        Path("data"), description="SQLite database and embedded broker live here"
    )
    database_url: str | None = Field(
        None, description="SQLAlchemy URL; default a SQLite file data_dir/downswing.sqlite"
    )
    redis_url: str | None = Field(
        None,
        description="Redis URL for the Celery broker and result store; default the embedded broker",
    )
    queue: str = Field(
        "downswing", description="Celery queue name (lets deployments share one Redis)"
    )
    admin_token: str | None = Field(None, description="bearer token that may create coaches")
    max_body_bytes: int = Field(5 * 1024 * 1024, description="largest request body accepted")
    auto_migrate: bool = Field(True, description="apply Alembic migrations when the API starts")
    job_soft_time_limit: float = Field(1800.0, description="seconds before a job is asked to stop")
    job_hard_time_limit: float = Field(
        1860.0, description="seconds before a job's process is killed"
    )
    job_max_attempts: int = Field(3, description="deliveries of one job before it is marked failed")
    heartbeat_interval: float = Field(5.0, description="seconds between a running job's heartbeats")
    stale_after: float = Field(
        20.0, description="a running job without heartbeat this long is re-queued"
    )
    viewer_port: int = Field(
        8080, description="port of the viser viewer started by `downswing serve`"
    )

    @property
    def sqlalchemy_url(self) -> str:
        if self.database_url:
            return self.database_url
        return f"sqlite:///{(self.data_dir / 'downswing.sqlite').resolve()}"

    @property
    def broker_url(self) -> str:
        if self.redis_url:
            return self.redis_url
        # kombu's SQLAlchemy transport (see worker/transport.py) on a SQLite file.
        return f"downswing-sqla+sqlite:///{(self.data_dir / 'broker.sqlite').resolve()}"

    @property
    def result_backend(self) -> str:
        if self.redis_url:
            return self.redis_url
        return f"db+sqlite:///{(self.data_dir / 'results.sqlite').resolve()}"

    @property
    def visibility_timeout(self) -> int:
        # Redis redelivers an unacknowledged message after this long: it must exceed the
        # longest job, or a slow job would be run twice at once.
        return int(2 * self.job_hard_time_limit) + 60


@lru_cache
def get_settings() -> Settings:
    return Settings()
