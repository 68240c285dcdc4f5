"""Turning stored rows back into API bodies."""

from __future__ import annotations

from typing import Any

from sqlmodel import Session, col, select

from app import arrays
from app.models import Result, Swing
from app.schemas import ResultPublic, SwingDetail, SwingPublic
from sim.jsonable import finite


def result_public(result: Result, include_arrays: bool) -> ResultPublic:
    data = arrays.unpack(result.summary, result.arrays) if include_arrays else result.summary
    return ResultPublic(
        id=result.id,
        job_id=result.job_id,
        swing_id=result.swing_id,
        golfer_id=result.golfer_id,
        kind=result.kind,
        impact_speed=result.impact_speed,
        created_at=result.created_at,
        data=data,
    )


def results_where(
    session: Session, owner: Any, kind: str | None, include_arrays: bool
) -> list[ResultPublic]:
    """Results matching ``owner`` (a column condition: one swing's, one golfer's), newest first."""
    q = select(Result).where(owner).order_by(col(Result.id).desc())
    if kind:
        q = q.where(Result.kind == kind)
    return [result_public(r, include_arrays) for r in session.exec(q).all()]


def swing_detail(swing: Swing) -> SwingDetail:
    data = arrays.load_arrays(swing.samples)
    recording: dict[str, list[float | None]] = {"t": data["t"].tolist()}
    for body in ("wrist", "club", "shoulder"):
        if body in data:
            # A marker not seen in a sample (a gap, NaN) is null.
            recording[f"{body}_y"] = finite(data[body][:, 0].tolist())
            recording[f"{body}_z"] = finite(data[body][:, 1].tolist())
    return SwingDetail(**SwingPublic.model_validate(swing).model_dump(), recording=recording)
