"""Swings: uploaded recordings of a golfer, their jobs and results."""

from __future__ import annotations

import datetime as dt
from typing import Any

from fastapi import APIRouter, HTTPException, Query, Request, status
from sqlmodel import Session, col, select
from starlette.concurrency import run_in_threadpool

from app import arrays
from app.api.deps import CeleryDep, CoachDep, Id, Limit, Offset, SessionDep
from app.api.errors import answers, owned
from app.api.present import results_where, swing_detail
from app.api.routing import StrictRoute
from app.api.uploads import CSV_FORM, Upload, parse_upload
from app.jobs import send_job
from app.models import Coach, Golfer, Job, JobStatus, Result, Swing
from app.schemas import JobCreate, JobPublic, ResultPublic, SwingDetail, SwingJSON, SwingPublic

router = APIRouter(tags=["swings"], route_class=StrictRoute)

_UPLOAD_DOC = {
    "requestBody": {
        "required": True,
        "content": {"multipart/form-data": {"schema": CSV_FORM}},
    }
}
# Without a title, generated clients name both bodies after their operations.
_JSON_UPLOAD_DOC = {
    "requestBody": {
        "required": True,
        "content": {
            "application/json": {
                "schema": {k: v for k, v in SwingJSON.model_json_schema().items() if k != "title"}
            }
        },
    }
}


@router.post(
    "/golfers/{golfer_id}/swings",
    operation_id="upload_swing",
    status_code=status.HTTP_201_CREATED,
    response_model=SwingPublic,
    openapi_extra=_UPLOAD_DOC,
    responses=answers(401, 404, 413, 415, 422, 503),
    summary="Upload a CSV recording (multipart field `file`) with date, club and label",
)
async def upload_swing(
    golfer_id: Id, request: Request, coach: CoachDep, session: SessionDep
) -> Swing:
    # Clients of the first API sent JSON here too: still read, but documented at .../json.
    upload = await parse_upload(await request.body(), request.headers.get("content-type", ""))
    return await run_in_threadpool(store_swing, session, coach, golfer_id, upload)


@router.post(
    "/golfers/{golfer_id}/swings/json",
    operation_id="upload_swing_json",
    status_code=status.HTTP_201_CREATED,
    response_model=SwingPublic,
    openapi_extra=_JSON_UPLOAD_DOC,
    responses=answers(401, 404, 413, 415, 422, 503),
    summary="Upload a recording as JSON (sim's 2-D or 3-D form) with date, club and label",
)
async def upload_swing_json(
    golfer_id: Id, request: Request, coach: CoachDep, session: SessionDep
) -> Swing:
    # The body is read by app.api.uploads (a large one in a reader process), not by FastAPI.
    raw = await request.body()
    upload = await parse_upload(raw, request.headers.get("content-type", ""), json_only=True)
    return await run_in_threadpool(store_swing, session, coach, golfer_id, upload)


def store_swing(session: Session, coach: Coach, golfer_id: int, upload: Upload) -> Swing:
    """Store a read upload as a swing of the coach's golfer (404 for anyone else's)."""
    golfer = owned(session, Golfer, golfer_id, coach)
    recording, meta = upload.recording, upload.meta
    samples = {"t": recording.t, "wrist": recording.wrist, "club": recording.club}
    if recording.shoulder is not None:
        samples["shoulder"] = recording.shoulder
    _, blob = arrays.pack(samples)
    swing = Swing(
        golfer_id=golfer.id,
        coach_id=coach.id,
        recorded_on=meta.date or dt.date.today(),
        club=meta.club,
        label=meta.label,
        source=upload.source,
        n_samples=len(recording.t),
        duration_s=float(recording.t[-1] - recording.t[0]),
        has_shoulder=recording.shoulder is not None,
        phi=recording.phi,
        plane_residual_mm=recording.plane_residual_mm,
        samples=blob,
    )
    session.add(swing)  # one row, one commit: a rejected upload has written nothing
    session.commit()
    session.refresh(swing)
    return swing


@router.get(
    "/golfers/{golfer_id}/swings",
    operation_id="list_swings",
    response_model=list[SwingPublic],
    responses=answers(401, 404, 422, 503),
    summary="The golfer's swings, by date",
)
def list_(
    golfer_id: Id, coach: CoachDep, session: SessionDep, offset: Offset = 0, limit: Limit = 100
) -> list[Swing]:
    owned(session, Golfer, golfer_id, coach)
    q = (
        select(Swing)
        .where(Swing.golfer_id == golfer_id)
        .order_by(Swing.recorded_on, Swing.id)
        .offset(offset)
        .limit(limit)
    )
    return list(session.exec(q).all())


@router.get(
    "/swings/{swing_id}",
    operation_id="read_swing",
    response_model=SwingDetail,
    responses=answers(401, 404, 422, 503),
    summary="A swing with its samples",
)
def read(swing_id: Id, coach: CoachDep, session: SessionDep) -> SwingDetail:
    return swing_detail(owned(session, Swing, swing_id, coach))


@router.delete(
    "/swings/{swing_id}",
    operation_id="delete_swing",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=answers(401, 404, 422, 503),
    summary="Delete a swing with its jobs and results",
)
def delete(swing_id: Id, coach: CoachDep, session: SessionDep) -> None:
    session.delete(owned(session, Swing, swing_id, coach))  # cascades to its jobs and results
    session.commit()


@router.get(
    "/swings/{swing_id}/results",
    operation_id="list_swing_results",
    response_model=list[ResultPublic],
    responses=answers(401, 404, 422, 503),
    summary="Fits, near-optimal swings and studies of this swing, newest first",
)
def results(
    swing_id: Id,
    coach: CoachDep,
    session: SessionDep,
    kind: str | None = Query(None, pattern="^(fit|optimize|study)$"),
    include_arrays: bool = Query(True, description="include histories and residuals"),
) -> list[ResultPublic]:
    owned(session, Swing, swing_id, coach)
    return results_where(session, Result.swing_id == swing_id, kind, include_arrays)


@router.post(
    "/swings/{swing_id}/jobs",
    operation_id="create_job",
    status_code=status.HTTP_202_ACCEPTED,
    response_model=JobPublic,
    responses=answers(401, 404, 409, 413, 415, 422, 503),
    summary="Queue a fit, a near-optimal search or a study of this swing",
)
def create_job(
    swing_id: Id, spec: JobCreate, coach: CoachDep, session: SessionDep, celery: CeleryDep
) -> Job:
    swing = owned(session, Swing, swing_id, coach)
    options = spec.model_dump(exclude={"kind"}, exclude_none=True)
    if spec.kind != "fit":
        # Snapshot the fit it starts from, so the job does not change if newer fits arrive.
        options["fit"] = _fit_to_start_from(session, swing, options.pop("fit_job_id", None))
    job = Job(
        swing_id=swing.id,
        golfer_id=swing.golfer_id,
        coach_id=coach.id,
        kind=spec.kind,
        options=options,
        message="queued",
    )
    session.add(job)
    session.commit()
    session.refresh(job)
    try:
        job.task_id = send_job(celery, job.id)
    except Exception as exc:
        session.delete(job)
        session.commit()
        raise HTTPException(
            status.HTTP_503_SERVICE_UNAVAILABLE, f"the job queue is unavailable: {exc}"
        ) from exc
    session.add(job)
    session.commit()
    return job


@router.get(
    "/swings/{swing_id}/jobs",
    operation_id="list_swing_jobs",
    response_model=list[JobPublic],
    responses=answers(401, 404, 422, 503),
    summary="The swing's jobs, oldest first",
)
def list_jobs(swing_id: Id, coach: CoachDep, session: SessionDep) -> list[Job]:
    owned(session, Swing, swing_id, coach)
    return list(session.exec(select(Job).where(Job.swing_id == swing_id).order_by(Job.id)).all())


def _fit_to_start_from(session, swing: Swing, fit_job_id: int | None) -> dict[str, Any]:
    q = (
        select(Result)
        .join(Job, Job.id == Result.job_id)
        .where(Result.swing_id == swing.id, Result.kind == "fit", Job.status == JobStatus.succeeded)
    )
    if fit_job_id is not None:
        q = q.where(Result.job_id == fit_job_id)
    result = session.exec(q.order_by(col(Result.id).desc())).first()
    if result is None:
        if fit_job_id is not None:
            # A well-formed request that the stored jobs cannot satisfy: a conflict, not a 422.
            raise HTTPException(
                status.HTTP_409_CONFLICT,
                f"fit_job_id: job {fit_job_id} is not a succeeded fit of swing {swing.id}",
            )
        raise HTTPException(
            status.HTTP_409_CONFLICT,
            f"swing {swing.id} has no succeeded fit yet: queue a fit job first "
            "(or name one with fit_job_id)",
        )
    return {
        "job_id": result.job_id,
        "model": result.summary["model"],
        "parameters": result.summary["parameters"],
    }
