"""captures: a coach's marker mappings, and the whole capture behind a C3D or TRC swing

``marker_mapping`` holds a coach's saved MarkerMap JSON; ``capture`` one row per swing imported
from a capture file: its format, rate, units, up axis and hand, every frame of the derived
points as an npz blob (app.arrays), the segmentation in use and the automatic one with their
reasons, whether a person set it, and the dropped frames.  Both tables are AUTOINCREMENT on
SQLite, as migration 0002 made the others (ids never reused).

Revision ID: 0004_captures
Revises: 0003_sessions
"""

from collections.abc import Sequence

import sqlalchemy as sa
import sqlmodel
from alembic import op

revision: str = "0004_captures"
down_revision: str | None = "0003_sessions"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "marker_mapping",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("coach_id", sa.Integer(), nullable=False),
        sa.Column("name", sqlmodel.sql.sqltypes.AutoString(length=64), nullable=False),
        sa.Column("labels", sa.JSON(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(["coach_id"], ["coach.id"], ondelete="CASCADE"),
        sa.PrimaryKeyConstraint("id"),
        sqlite_autoincrement=True,
    )
    with op.batch_alter_table("marker_mapping", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_marker_mapping_coach_id"), ["coach_id"], unique=False)

    op.create_table(
        "capture",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("swing_id", sa.Integer(), nullable=False),
        sa.Column("coach_id", sa.Integer(), nullable=False),
        sa.Column("format", sqlmodel.sql.sqltypes.AutoString(length=8), nullable=False),
        sa.Column("rate", sa.Float(), nullable=False),
        sa.Column("n_frames", sa.Integer(), nullable=False),
        sa.Column("units", sqlmodel.sql.sqltypes.AutoString(length=8), nullable=False),
        sa.Column("up_axis", sqlmodel.sql.sqltypes.AutoString(length=4), nullable=False),
        sa.Column("handedness", sqlmodel.sql.sqltypes.AutoString(length=5), nullable=False),
        sa.Column("dropped_frames", sa.Integer(), nullable=False),
        sa.Column("overridden", sa.Boolean(), nullable=False),
        sa.Column("points", sa.LargeBinary(), nullable=False),
        sa.Column("summary", sa.JSON(), nullable=False),
        sa.Column("segmentation", sa.JSON(), nullable=False),
        sa.Column("automatic", sa.JSON(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(["coach_id"], ["coach.id"], ondelete="CASCADE"),
        sa.ForeignKeyConstraint(["swing_id"], ["swing.id"], ondelete="CASCADE"),
        sa.PrimaryKeyConstraint("id"),
        sa.UniqueConstraint("swing_id"),
        sqlite_autoincrement=True,
    )
    with op.batch_alter_table("capture", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_capture_coach_id"), ["coach_id"], unique=False)


def downgrade() -> None:
    with op.batch_alter_table("capture", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_capture_coach_id"))
    op.drop_table("capture")
    with op.batch_alter_table("marker_mapping", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_marker_mapping_coach_id"))
    op.drop_table("marker_mapping")
