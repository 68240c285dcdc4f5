"""initial schema: coaches, golfers, swings, jobs, results

Revision ID: 0001
Revises: 
Create Date: 2026-12-13 09:38:52.385582
"""
from collections.abc import Sequence

import sqlalchemy as sa
import sqlmodel
from alembic import op


revision: str = '0001'
down_revision: str | None = None
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    
    op.create_table('coach',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('name', sqlmodel.sql.sqltypes.AutoString(length=200), nullable=False),
    sa.Column('token_hash', sqlmodel.sql.sqltypes.AutoString(length=64), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('id')
    )
    with op.batch_alter_table('coach', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_coach_token_hash'), ['token_hash'], unique=True)

    op.create_table('golfer',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('coach_id', sa.Integer(), nullable=False),
    sa.Column('name', sqlmodel.sql.sqltypes.AutoString(length=200), nullable=False),
    sa.Column('handedness', sqlmodel.sql.sqltypes.AutoString(length=5), nullable=False),
    sa.Column('height_m', sa.Float(), nullable=False),
    sa.Column('mass_kg', sa.Float(), nullable=False),
    sa.Column('notes', sqlmodel.sql.sqltypes.AutoString(length=10000), nullable=False),
    sa.Column('parameters', sa.JSON(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['coach_id'], ['coach.id'], ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id')
    )
    with op.batch_alter_table('golfer', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_golfer_coach_id'), ['coach_id'], unique=False)

    op.create_table('swing',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('golfer_id', sa.Integer(), nullable=False),
    sa.Column('coach_id', sa.Integer(), nullable=False),
    sa.Column('recorded_on', sa.Date(), nullable=False),
    sa.Column('club', sqlmodel.sql.sqltypes.AutoString(length=40), nullable=False),
    sa.Column('label', sqlmodel.sql.sqltypes.AutoString(length=200), nullable=False),
    sa.Column('source', sqlmodel.sql.sqltypes.AutoString(length=8), nullable=False),
    sa.Column('n_samples', sa.Integer(), nullable=False),
    sa.Column('duration_s', sa.Float(), nullable=False),
    sa.Column('has_shoulder', sa.Boolean(), nullable=False),
    sa.Column('phi', sa.Float(), nullable=True),
    sa.Column('plane_residual_mm', sa.Float(), nullable=True),
    sa.Column('samples', sa.LargeBinary(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['coach_id'], ['coach.id'], ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['golfer_id'], ['golfer.id'], ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id')
    )
    with op.batch_alter_table('swing', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_swing_coach_id'), ['coach_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_swing_golfer_id'), ['golfer_id'], unique=False)

    op.create_table('job',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('swing_id', sa.Integer(), nullable=False),
    sa.Column('golfer_id', sa.Integer(), nullable=False),
    sa.Column('coach_id', sa.Integer(), nullable=False),
    sa.Column('kind', sqlmodel.sql.sqltypes.AutoString(length=16), nullable=False),
    sa.Column('options', sa.JSON(), nullable=False),
    sa.Column('status', sqlmodel.sql.sqltypes.AutoString(length=16), nullable=False),
    sa.Column('progress', sa.Float(), nullable=False),
    sa.Column('message', sqlmodel.sql.sqltypes.AutoString(length=500), nullable=False),
    sa.Column('error', sqlmodel.sql.sqltypes.AutoString(length=5000), nullable=True),
    sa.Column('cancel_requested', sa.Boolean(), nullable=False),
    sa.Column('attempts', sa.Integer(), nullable=False),
    sa.Column('task_id', sqlmodel.sql.sqltypes.AutoString(length=64), nullable=True),
    sa.Column('worker', sqlmodel.sql.sqltypes.AutoString(length=200), nullable=True),
    sa.Column('heartbeat_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('started_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('finished_at', sa.DateTime(timezone=True), nullable=True),
    sa.ForeignKeyConstraint(['coach_id'], ['coach.id'], ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['golfer_id'], ['golfer.id'], ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['swing_id'], ['swing.id'], ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id')
    )
    with op.batch_alter_table('job', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_job_coach_id'), ['coach_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_job_golfer_id'), ['golfer_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_job_status'), ['status'], unique=False)
        batch_op.create_index(batch_op.f('ix_job_swing_id'), ['swing_id'], unique=False)

    op.create_table('result',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('job_id', sa.Integer(), nullable=False),
    sa.Column('swing_id', sa.Integer(), nullable=False),
    sa.Column('golfer_id', sa.Integer(), nullable=False),
    sa.Column('coach_id', sa.Integer(), nullable=False),
    sa.Column('kind', sqlmodel.sql.sqltypes.AutoString(length=16), nullable=False),
    sa.Column('impact_speed', sa.Float(), nullable=True),
    sa.Column('summary', sa.JSON(), nullable=False),
    sa.Column('arrays', sa.LargeBinary(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['coach_id'], ['coach.id'], ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['golfer_id'], ['golfer.id'], ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['job_id'], ['job.id'], ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['swing_id'], ['swing.id'], ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id'),
    sa.UniqueConstraint('job_id')
    )
    with op.batch_alter_table('result', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_result_coach_id'), ['coach_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_result_golfer_id'), ['golfer_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_result_swing_id'), ['swing_id'], unique=False)




def downgrade() -> None:
    
    with op.batch_alter_table('result', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_result_swing_id'))
        batch_op.drop_index(batch_op.f('ix_result_golfer_id'))
        batch_op.drop_index(batch_op.f('ix_result_coach_id'))

    op.drop_table('result')
    with op.batch_alter_table('job', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_job_swing_id'))
        batch_op.drop_index(batch_op.f('ix_job_status'))
        batch_op.drop_index(batch_op.f('ix_job_golfer_id'))
        batch_op.drop_index(batch_op.f('ix_job_coach_id'))

    op.drop_table('job')
    with op.batch_alter_table('swing', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_swing_golfer_id'))
        batch_op.drop_index(batch_op.f('ix_swing_coach_id'))

    op.drop_table('swing')
    with op.batch_alter_table('golfer', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_golfer_coach_id'))

    op.drop_table('golfer')
    with op.batch_alter_table('coach', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_coach_token_hash'))

    op.drop_table('coach')

