"""The whole capture behind a C3D or TRC swing: its segmentation with the reasons, the
dropped frames, and a coach's override of the top and impact (docs/capture.md)."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException, status

from app import crud
from app.api.deps import CoachDep, Id, SessionDep
from app.api.errors import answers, invalid, owned
from app.api.routing import StrictRoute
from app.models import Swing, SwingCapture
from app.schemas import CapturePublic, SegmentationPublic, SegmentationSet

router = APIRouter(tags=["captures"], route_class=StrictRoute)


def capture_public(row: SwingCapture) -> CapturePublic:
    """A stored capture as the API shows it (everything but the trajectories)."""
    summary = row.summary
    frame = summary["frame"]
    stated = summary["source"].get("stated") or {}
    return CapturePublic(
        swing_id=row.swing_id,
        format=row.format,
        rate=row.rate,
        n_frames=row.n_frames,
        duration_s=(row.n_frames - 1) / row.rate,
        units=row.units,
        up_axis=row.up_axis,
        up_reason=frame["up_reason"],
        handedness=row.handedness,
        handedness_reason=frame["handedness_reason"],
        mapping=summary["mapping"]["name"],
        labels_used=summary["labels_used"],
        segmentation=SegmentationPublic.model_validate(row.segmentation),
        automatic=SegmentationPublic.model_validate(row.automatic),
        overridden=row.overridden,
        dropped_frames=row.dropped_frames,
        dropped=summary["dropped"],
        filled=summary.get("report", {}).get("filled", []),
        club_found=summary.get("report", {}).get("club"),
        hub_estimate=summary.get("report", {}).get("hub"),
        phi=summary["plane"]["phi"],
        plane_residual_mm=summary["plane"]["plane_residual_mm"],
        stated_speed=stated.get("speed"),
        stated_s=stated.get("t"),
    )


def _capture(session: SessionDep, swing: Swing) -> SwingCapture:
    row = crud.capture_of(session, swing)
    if row is None:
        raise HTTPException(
            status.HTTP_404_NOT_FOUND,
            f"swing {swing.id} has no capture: it was uploaded as {swing.source.upper()}",
        )
    return row


@router.get(
    "/swings/{swing_id}/capture",
    operation_id="read_capture",
    response_model=CapturePublic,
    responses=answers(401, 404, 422, 503),
    summary="The whole capture of a C3D/TRC swing: segmentation, reasons, dropped frames",
)
def read(swing_id: Id, coach: CoachDep, session: SessionDep) -> CapturePublic:
    swing = owned(session, Swing, swing_id, coach)
    return capture_public(_capture(session, swing))


@router.put(
    "/swings/{swing_id}/segmentation",
    operation_id="set_segmentation",
    response_model=CapturePublic,
    responses=answers(401, 404, 413, 415, 422, 503),
    summary="Set the top and impact (s from the first frame): the swing is re-trimmed to them",
)
def set_(
    swing_id: Id, body: SegmentationSet, coach: CoachDep, session: SessionDep
) -> CapturePublic:
    from sim.capture import CaptureError

    swing = owned(session, Swing, swing_id, coach)
    row = _capture(session, swing)
    try:
        row = crud.set_segmentation(session, swing, row, body.top_s, body.impact_s)
    except CaptureError as exc:
        session.rollback()
        field = {"t_top": "top_s", "t_impact": "impact_s"}.get(exc.field or "")
        raise invalid(("body", field) if field else ("body",), str(exc), "segmentation") from None
    except LookupError as exc:
        raise HTTPException(status.HTTP_404_NOT_FOUND, str(exc)) from None
    return capture_public(row)


@router.delete(
    "/swings/{swing_id}/segmentation",
    operation_id="reset_segmentation",
    response_model=CapturePublic,
    responses=answers(401, 404, 422, 503),
    summary="Back to the automatic segmentation: the swing is re-trimmed to it",
)
def reset(swing_id: Id, coach: CoachDep, session: SessionDep) -> CapturePublic:
    swing = owned(session, Swing, swing_id, coach)
    try:
        return capture_public(crud.reset_segmentation(session, swing, _capture(session, swing)))
    except LookupError as exc:
        raise HTTPException(status.HTTP_404_NOT_FOUND, str(exc)) from None
