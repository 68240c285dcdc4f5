"""Alembic environment: the URL comes from the service settings (DOWNSWING_DATABASE_URL or the
SQLite default), the target metadata from app.models."""

from __future__ import annotations

from alembic import context
from sqlalchemy import text
from sqlmodel import SQLModel

import app.models  # noqa: F401  (registers the tables on SQLModel.metadata)
from app.core.config import get_settings
from app.db import get_engine

config = context.config
target_metadata = SQLModel.metadata
# Serialises concurrent upgrades (several api/worker containers starting at once) on PostgreSQL.
_PG_LOCK_ID = 0x646F776E  # "down"


def run_migrations_offline() -> None:
    context.configure(
        url=config.attributes.get("url") or get_settings().sqlalchemy_url,
        target_metadata=target_metadata,
        literal_binds=True,
        render_as_batch=True,
    )
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_online() -> None:
    connection = config.attributes.get("connection")
    if connection is None:
        with get_engine(get_settings()).connect() as connection:
            _run(connection)
    else:
        _run(connection)


def _run(connection) -> None:
    postgres = connection.dialect.name == "postgresql"
    sqlite = connection.dialect.name == "sqlite"
    if postgres:
        connection.execute(text("SELECT pg_advisory_lock(:k)"), {"k": _PG_LOCK_ID})
        connection.commit()
    if sqlite:
        # Batch migrations rebuild a table by dropping the old one: with foreign keys enforced
        # that drop would cascade to every child row.  The pragma only takes effect outside a
        # transaction, so it goes straight to the driver before Alembic begins one.
        _sqlite_pragma(connection, "PRAGMA foreign_keys=OFF")
    try:
        # render_as_batch lets later migrations alter columns on SQLite (copy-and-move).
        context.configure(
            connection=connection, target_metadata=target_metadata, render_as_batch=True
        )
        with context.begin_transaction():
            context.run_migrations()
        connection.commit()
    finally:
        if postgres:
            connection.execute(text("SELECT pg_advisory_unlock(:k)"), {"k": _PG_LOCK_ID})
            connection.commit()
        if sqlite:
            _sqlite_pragma(connection, "PRAGMA foreign_keys=ON")
    if sqlite:
        broken = connection.exec_driver_sql("PRAGMA foreign_key_check").fetchall()
        connection.commit()
        if broken:
            raise RuntimeError(f"migration left rows whose parent is missing: {broken[:5]}")


def _sqlite_pragma(connection, pragma: str) -> None:
    if connection.in_transaction():
        connection.commit()
    connection.connection.driver_connection.execute(pragma)


if context.is_offline_mode():
    run_migrations_offline()
else:
    run_migrations_online()
