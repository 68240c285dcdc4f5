"""Apply the Alembic migrations programmatically (``downswing db upgrade``, API and worker start)."""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.config import Config

from app.core.config import Settings

_ROOT = Path(__file__).resolve().parent.parent


def alembic_config(settings: Settings) -> Config:
    cfg = Config(str(_ROOT / "alembic.ini"))
    cfg.set_main_option("script_location", str(_ROOT / "migrations"))
    return cfg


def current_revision(settings: Settings) -> str | None:
    """The revision the database is at (None: not migrated at all)."""
    from alembic.runtime.migration import MigrationContext

    from app.db import get_engine

    with get_engine(settings).connect() as connection:
        return MigrationContext.configure(connection).get_current_revision()


def upgrade(settings: Settings, revision: str = "head") -> None:
    from app.db import get_engine

    cfg = alembic_config(settings)
    with get_engine(settings).connect() as connection:
        cfg.attributes["connection"] = connection
        command.upgrade(cfg, revision)
