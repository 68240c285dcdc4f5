"""sessions: recording sessions, the coach's club library, identified body versions

A swing gains its session, kind, known additions and resolved club; a job and a result may
belong to a session instead of a swing (a session-fit), and a result names the body version
it used.  New tables are AUTOINCREMENT on SQLite like the others (migration 0002).  The
altered ones are rebuilt in batch mode on SQLite, keeping AUTOINCREMENT; migrations/env.py
switches foreign-key enforcement off around the migration, so no rebuild cascades.

Revision ID: 0003_sessions
Revises: 0002
"""
from collections.abc import Sequence
from typing import Any

import sqlalchemy as sa
import sqlmodel
from alembic import op

revision: str = "0003_sessions"
down_revision: str | None = "0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

KEEP = {"sqlite_autoincrement": True}


def _rebuild() -> dict[str, Any]:
    """Batch options: on SQLite rebuild the table (keeping AUTOINCREMENT); PostgreSQL alters
    it in place."""
    if op.get_bind().dialect.name == "sqlite":
        return {"recreate": "always", "table_kwargs": KEEP}
    return {}


def _text(n: int) -> sa.types.TypeEngine:
    return sqlmodel.sql.sqltypes.AutoString(length=n)


def _link(name: str, target: str, ondelete: str) -> sa.Column:
    return sa.Column(
        name, sa.Integer(), sa.ForeignKey(target, ondelete=ondelete), nullable=True
    )


def _owner(name: str, target: str) -> sa.Column:
    return sa.Column(name, sa.Integer(), sa.ForeignKey(target, ondelete="CASCADE"), nullable=False)


def _add_link(b: object, table: str, name: str, target: str, ondelete: str) -> None:
    """A nullable link added in batch mode: the column, then its named foreign key."""
    b.add_column(sa.Column(name, sa.Integer(), nullable=True))  # type: ignore[attr-defined]
    b.create_foreign_key(  # type: ignore[attr-defined]
        f"fk_{table}_{name}", target, [name], ["id"], ondelete=ondelete
    )
    b.create_index(f"ix_{table}_{name}", [name], unique=False)  # type: ignore[attr-defined]


def _drop_link(b: object, table: str, name: str) -> None:
    b.drop_index(f"ix_{table}_{name}")  # type: ignore[attr-defined]
    b.drop_constraint(f"fk_{table}_{name}", type_="foreignkey")  # type: ignore[attr-defined]
    b.drop_column(name)  # type: ignore[attr-defined]


def _index(table: str, *columns: str) -> None:
    for c in columns:
        op.create_index(f"ix_{table}_{c}", table, [c], unique=False)


def upgrade() -> None:
    op.create_table(
        "swingsession",
        sa.Column("id", sa.Integer(), nullable=False),
        _owner("golfer_id", "golfer.id"),
        _owner("coach_id", "coach.id"),
        sa.Column("recorded_on", sa.Date(), nullable=False),
        sa.Column("label", _text(200), nullable=False),
        sa.Column("notes", _text(10000), nullable=False),
        sa.Column("fixed", sa.JSON(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id"),
        **KEEP,
    )
    _index("swingsession", "golfer_id", "coach_id")
    op.create_table(
        "libraryclub",
        sa.Column("id", sa.Integer(), nullable=False),
        _owner("coach_id", "coach.id"),
        sa.Column("name", _text(40), nullable=False),
        sa.Column("descriptor", sa.JSON(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id"),
        **KEEP,
    )
    _index("libraryclub", "coach_id")
    with op.batch_alter_table("swing", **_rebuild()) as b:
        _add_link(b, "swing", "session_id", "swingsession", "SET NULL")
        b.add_column(
            sa.Column("kind", _text(16), nullable=False, server_default=sa.text("'full'"))
        )
        b.add_column(
            sa.Column("additions", sa.JSON(), nullable=False, server_default=sa.text("'[]'"))
        )
        b.add_column(sa.Column("club_spec", sa.JSON(), nullable=True))
        _add_link(b, "swing", "club_id", "libraryclub", "SET NULL")
    with op.batch_alter_table("job", **_rebuild()) as b:
        b.alter_column("swing_id", existing_type=sa.Integer(), nullable=True)
        _add_link(b, "job", "session_id", "swingsession", "CASCADE")
    op.create_table(
        "bodyversion",
        sa.Column("id", sa.Integer(), nullable=False),
        _owner("golfer_id", "golfer.id"),
        _owner("coach_id", "coach.id"),
        _link("session_id", "swingsession.id", "SET NULL"),
        _link("job_id", "job.id", "SET NULL"),
        sa.Column("values", sa.JSON(), nullable=False),
        sa.Column("sigma", sa.JSON(), nullable=False),
        sa.Column("base", sa.JSON(), nullable=False),
        sa.Column("fixed", sa.JSON(), nullable=False),
        sa.Column("determined", sa.JSON(), nullable=False),
        sa.Column("not_determined", sa.JSON(), nullable=False),
        sa.Column("n_swings", sa.Integer(), nullable=False),
        sa.Column("rms_residual_mm", sa.Float(), nullable=True),
        sa.Column("noise_mm", sa.Float(), nullable=True),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id"),
        **KEEP,
    )
    _index("bodyversion", "golfer_id", "coach_id", "session_id", "job_id")
    with op.batch_alter_table("result", **_rebuild()) as b:
        b.alter_column("swing_id", existing_type=sa.Integer(), nullable=True)
        _add_link(b, "result", "session_id", "swingsession", "CASCADE")
        _add_link(b, "result", "body_version_id", "bodyversion", "SET NULL")


def downgrade() -> None:
    # A session's jobs and results have no swing: they go with the sessions.
    op.execute("DELETE FROM result WHERE swing_id IS NULL")
    op.execute("DELETE FROM job WHERE swing_id IS NULL")
    with op.batch_alter_table("result", **_rebuild()) as b:
        _drop_link(b, "result", "body_version_id")
        _drop_link(b, "result", "session_id")
        b.alter_column("swing_id", existing_type=sa.Integer(), nullable=False)
    op.drop_table("bodyversion")
    with op.batch_alter_table("job", **_rebuild()) as b:
        _drop_link(b, "job", "session_id")
        b.alter_column("swing_id", existing_type=sa.Integer(), nullable=False)
    with op.batch_alter_table("swing", **_rebuild()) as b:
        _drop_link(b, "swing", "club_id")
        _drop_link(b, "swing", "session_id")
        for name in ("club_spec", "additions", "kind"):
            b.drop_column(name)
    op.drop_table("libraryclub")
    op.drop_table("swingsession")
