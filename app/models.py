"""SQLModel tables.  The schema itself is created only by the Alembic migrations in ``migrations/``.

Arrays are not stored as JSON: a swing's samples and a result's histories are one
``LargeBinary`` blob each, written by :mod:`app.arrays` (a compressed ``.npz`` of little-endian
float64 arrays).  Scalars that are queried or shown in lists (impact speed, parameters,
uncertainties) live in ordinary columns or a small JSON summary beside the blob.
"""

from __future__ import annotations

import datetime as dt
import enum
from typing import Any

from sqlalchemy import JSON, Column, DateTime, ForeignKey, Integer, LargeBinary
from sqlmodel import Field, SQLModel


def utcnow() -> dt.datetime:
    return dt.datetime.now(dt.UTC)


# SQLite reuses the largest rowid after a delete unless the table is AUTOINCREMENT: a link or
# id kept from a deleted swing would then name the next one.  PostgreSQL's sequences never
# hand an id out twice.  Migration 0002 made the tables so; every table declares it here.
NEVER_REUSE_IDS = {"sqlite_autoincrement": True}


def _fk(target: str) -> Any:
    return Field(
        sa_column=Column(
            Integer, ForeignKey(target, ondelete="CASCADE"), nullable=False, index=True
        )
    )


class JobStatus(enum.StrEnum):
    queued = "queued"
    running = "running"
    succeeded = "succeeded"
    failed = "failed"
    cancelled = "cancelled"


TERMINAL = (JobStatus.succeeded, JobStatus.failed, JobStatus.cancelled)


class Coach(SQLModel, table=True):
    __table_args__ = NEVER_REUSE_IDS

    id: int | None = Field(default=None, primary_key=True)
    name: str = Field(max_length=200)
    # Only the SHA-256 of the bearer token is kept: a leaked database gives no usable token.
    token_hash: str = Field(max_length=64, unique=True, index=True)
    created_at: dt.datetime = Field(default_factory=utcnow, sa_type=DateTime(timezone=True))


class Golfer(SQLModel, table=True):
    __table_args__ = NEVER_REUSE_IDS

    id: int | None = Field(default=None, primary_key=True)
    coach_id: int = _fk("coach.id")
    name: str = Field(max_length=200)
    handedness: str = Field(max_length=5)
    height_m: float
    mass_kg: float
    notes: str = Field(default="", max_length=10_000)
    # Shoulder-arm-club body parameters: the standard man scaled to this golfer.
    parameters: dict[str, float] = Field(default_factory=dict, sa_type=JSON)
    created_at: dt.datetime = Field(default_factory=utcnow, sa_type=DateTime(timezone=True))
    updated_at: dt.datetime = Field(default_factory=utcnow, sa_type=DateTime(timezone=True))


class Swing(SQLModel, table=True):
    __table_args__ = NEVER_REUSE_IDS

    id: int | None = Field(default=None, primary_key=True)
    golfer_id: int = _fk("golfer.id")
    coach_id: int = _fk("coach.id")
    recorded_on: dt.date
    club: str = Field(default="", max_length=40)
    label: str = Field(default="", max_length=200)
    source: str = Field(max_length=8)  # "csv", "json", "c3d" or "trc": how it was uploaded
    n_samples: int
    duration_s: float
    has_shoulder: bool
    phi: float | None = None
    plane_residual_mm: float | None = None
    # npz of t, wrist, club[, shoulder]: see app.arrays
    samples: bytes = Field(sa_type=LargeBinary)
    created_at: dt.datetime = Field(default_factory=utcnow, sa_type=DateTime(timezone=True))


class Job(SQLModel, table=True):
    __table_args__ = NEVER_REUSE_IDS

    id: int | None = Field(default=None, primary_key=True)
    swing_id: int = _fk("swing.id")
    golfer_id: int = _fk("golfer.id")
    coach_id: int = _fk("coach.id")
    kind: str = Field(max_length=16)
    options: dict[str, Any] = Field(default_factory=dict, sa_type=JSON)
    status: str = Field(default=JobStatus.queued, max_length=16, index=True)
    progress: float = 0.0
    message: str = Field(default="", max_length=500)
    error: str | None = Field(default=None, max_length=5000)
    cancel_requested: bool = False
    attempts: int = 0
    task_id: str | None = Field(default=None, max_length=64)
    worker: str | None = Field(default=None, max_length=200)
    heartbeat_at: dt.datetime | None = Field(default=None, sa_type=DateTime(timezone=True))
    created_at: dt.datetime = Field(default_factory=utcnow, sa_type=DateTime(timezone=True))
    started_at: dt.datetime | None = Field(default=None, sa_type=DateTime(timezone=True))
    finished_at: dt.datetime | None = Field(default=None, sa_type=DateTime(timezone=True))


class Result(SQLModel, table=True):
    __table_args__ = NEVER_REUSE_IDS

    id: int | None = Field(default=None, primary_key=True)
    job_id: int = Field(
        sa_column=Column(
            Integer, ForeignKey("job.id", ondelete="CASCADE"), nullable=False, unique=True
        )
    )
    swing_id: int = _fk("swing.id")
    golfer_id: int = _fk("golfer.id")
    coach_id: int = _fk("coach.id")
    kind: str = Field(max_length=16)
    impact_speed: float | None = None
    # The sim result without its arrays (parameters, uncertainties, gains, study tables ...).
    summary: dict[str, Any] = Field(default_factory=dict, sa_type=JSON)
    # The arrays (histories, residuals) as npz: see app.arrays
    arrays: bytes = Field(sa_type=LargeBinary)
    created_at: dt.datetime = Field(default_factory=utcnow, sa_type=DateTime(timezone=True))


class MarkerMapping(SQLModel, table=True):
    """A coach's saved marker mapping (his lab's labels): a :class:`sim.capture.MarkerMap`'s
    JSON, picked by id or name at upload."""

    __tablename__ = "marker_mapping"
    __table_args__ = NEVER_REUSE_IDS

    id: int | None = Field(default=None, primary_key=True)
    coach_id: int = _fk("coach.id")
    name: str = Field(max_length=64)
    # MarkerMap.to_json(): the slots (wrists, shoulders, club, hub, ball) and their labels
    labels: dict[str, Any] = Field(default_factory=dict, sa_type=JSON)
    created_at: dt.datetime = Field(default_factory=utcnow, sa_type=DateTime(timezone=True))
    updated_at: dt.datetime = Field(default_factory=utcnow, sa_type=DateTime(timezone=True))


class SwingCapture(SQLModel, table=True):
    """The whole capture (C3D or TRC) a swing was imported from: one per such swing.

    The swing's own samples are the downswing a fit takes; this row keeps every frame of the
    derived points (in the file's axes, m, NaN where not seen) and what was read off them, so
    that the segmentation can be shown, overridden and reset (docs/capture.md).
    """

    __tablename__ = "capture"
    __table_args__ = NEVER_REUSE_IDS

    id: int | None = Field(default=None, primary_key=True)
    swing_id: int = Field(
        sa_column=Column(
            Integer, ForeignKey("swing.id", ondelete="CASCADE"), nullable=False, unique=True
        )
    )
    coach_id: int = _fk("coach.id")
    format: str = Field(max_length=8)  # "c3d" or "trc"
    rate: float  # frame rate, Hz
    n_frames: int
    units: str = Field(max_length=8)  # the unit the file declared (points are stored in m)
    up_axis: str = Field(max_length=4)
    handedness: str = Field(max_length=5)
    dropped_frames: int  # frames with a derived point not seen, whole capture
    overridden: bool = False  # the segmentation was set by a person
    # npz of lab/<point> (frames, 3): see app.arrays
    points: bytes = Field(sa_type=LargeBinary)
    # Capture.to_json() without its arrays: source, mapping, labels used, frame, plane, dropped
    summary: dict[str, Any] = Field(default_factory=dict, sa_type=JSON)
    # The segmentation in use and the automatic one (top, impact, window, reasons)
    segmentation: dict[str, Any] = Field(default_factory=dict, sa_type=JSON)
    automatic: dict[str, Any] = Field(default_factory=dict, sa_type=JSON)
    created_at: dt.datetime = Field(default_factory=utcnow, sa_type=DateTime(timezone=True))
