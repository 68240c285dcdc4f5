"""Service settings, read from ``DOWNSWING_*`` environment variables (and a ``.env`` file in
the current directory).

Where the data lives does not depend on the directory a command runs from: the default data
directory is the per-user one (``platformdirs``: ``$XDG_DATA_HOME/downswing``, by default
``~/.local/share/downswing`` on Linux), and a relative ``DOWNSWING_DATA_DIR`` is made absolute
when the settings are read.  So ``downswing coach create`` run anywhere writes to the database
``downswing serve`` reads, and serve's children inherit the same absolute path.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import platformdirs
from pydantic import Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

APP_NAME = "downswing"
#: Where versions before 0.2 kept their data by default: ./data of the current directory.
OLD_DEFAULT_DATA_DIR = Path("data")


def default_data_dir() -> Path:
    """The per-user data directory (``$XDG_DATA_HOME/downswing`` on Linux)."""
    return Path(platformdirs.user_data_dir(APP_NAME, appauthor=False))


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="DOWNSWING_", env_file=".env", extra="ignore")

    data_dir: Path = Field(
        default_factory=default_data_dir,
        description="SQLite database, embedded broker and viewer-link key live here; "
        "default the per-user data directory",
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
        8080, description="port of the 3-D viewer (`downswing viewer`, or the one serve starts)"
    )
    viewer_public_url: str | None = Field(
        None,
        description="the viewer's address as browsers reach it, written into 3-D links "
        "(e.g. https://viewer.example.com); default http://<dashboard host>:<viewer_port>",
    )
    viewer_secret: SecretStr | None = Field(
        None,
        description="key that signs 3-D viewer links; the API processes and the viewer must "
        "share it. Default: generated once and kept in data_dir/viewer-secret",
    )
    viewer_link_ttl: float = Field(
        12 * 3600.0, gt=0, description="seconds a 3-D viewer link stays valid"
    )

    @field_validator("data_dir")
    @classmethod
    def _absolute(cls, value: Path) -> Path:
        return value.expanduser().absolute()

    @field_validator("viewer_public_url", "viewer_secret", mode="before")
    @classmethod
    def _blank_is_unset(cls, value: object) -> object:
        # docker-compose passes an unset ${VAR:-} as an empty string: that means "not set".
        return None if isinstance(value, str) and not value.strip() else value

    @field_validator("viewer_public_url")
    @classmethod
    def _http_url(cls, value: str | None) -> str | None:
        if value is None:
            return None
        if not value.startswith(("http://", "https://")):
            raise ValueError("must start with http:// or https://")
        return value.rstrip("/")

    @property
    def sqlalchemy_url(self) -> str:
        if self.database_url:
            return self.database_url
        return f"sqlite:///{(self.data_dir / 'downswing.sqlite').resolve()}"

    @property
    def broker_url(self) -> str:
        if self.redis_url:
            return self.redis_url
        # kombu's SQLAlchemy transport (see app/core/celery.py) on a SQLite file.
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


def abandoned_data_dir(settings: Settings, cwd: Path | None = None) -> Path | None:
    """``./data`` of the current directory if it holds a database of an earlier version (whose
    default it was) while these settings use another; None otherwise."""
    if settings.database_url or "data_dir" in settings.model_fields_set:
        return None
    old = ((cwd or Path.cwd()) / OLD_DEFAULT_DATA_DIR).absolute()
    if (old / "downswing.sqlite").is_file() and old != settings.data_dir:
        return old
    return None
