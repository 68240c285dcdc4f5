"""ids never reused: SQLite tables become AUTOINCREMENT

On SQLite a plain INTEGER PRIMARY KEY hands the largest id out again once its row is deleted,
so a kept link or id could name another coach's swing.  AUTOINCREMENT keeps the highest id
ever used (in sqlite_sequence) and never goes below it.  SQLite cannot alter a table's key in
place: each table is rebuilt in batch mode (copy, drop, rename) with its rows, indexes and
foreign keys.  migrations/env.py switches foreign-key enforcement off around the migration, so
dropping the old tables cascades nothing.  PostgreSQL's sequences never reuse an id: nothing
to do there.

Revision ID: 0002
Revises: 0001
"""
from collections.abc import Sequence

from alembic import op

revision: str = "0002"
down_revision: str | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# Parents first: each copy then finds the rows its foreign keys name.
TABLES = ("coach", "golfer", "swing", "job", "result")


def _rebuild(autoincrement: bool) -> None:
    if op.get_bind().dialect.name != "sqlite":
        return
    for table in TABLES:
        with op.batch_alter_table(
            table, recreate="always", table_kwargs={"sqlite_autoincrement": autoincrement}
        ):
            pass


def upgrade() -> None:
    _rebuild(True)


def downgrade() -> None:
    _rebuild(False)
