"""Swings: uploaded recordings of a golfer, their jobs and results."""

from __future__ import annotations

import datetime as dt
import json
from typing import Any

from fastapi import APIRouter, HTTPException, Query, Request, status
from pydantic import ValidationError
from sqlmodel import Session, col, select
from starlette.concurrency import run_in_threadpool
from starlette.datastructures import UploadFile
from starlette.formparsers import MultiPartException

from app import arrays
from app.api.deps import CeleryDep, CoachDep, Id, Limit, Offset, SessionDep
from app.api.errors import from_pydantic, invalid, owned
from app.api.present import results_where, swing_detail
from app.jobs import send_job
from app.models import Coach, Golfer, Job, JobStatus, Result, Swing
from app.schemas import (
    JobCreate,
    JobPublic,
    ResultPublic,
    SwingDetail,
    SwingJSON,
    SwingMeta,
    SwingPublic,
)

router = APIRouter(tags=["swings"])

_UPLOAD_DOC = {
    "requestBody": {
        "required": True,
        "description": "A CSV file (multipart field `file`, columns t,wrist_y,wrist_z,club_y,club_z"
        "[,shoulder_y,shoulder_z]) or a JSON body holding a sim recording (2-D or 3-D).",
        "content": {
            "application/json": {"schema": SwingJSON.model_json_schema()},
            "multipart/form-data": {
                "schema": {
                    "type": "object",
                    "required": ["file"],
                    "properties": {
                        "file": {"type": "string", "format": "binary"},
                        "date": {"type": "string", "format": "date"},
                        "club": {"type": "string", "maxLength": 40},
                        "label": {"type": "string", "maxLength": 200},
                    },
                }
            },
        },
    }
}


async def _parse_upload(request: Request) -> tuple[Any, SwingMeta, str]:
    """(recording, metadata, source) from either body form, or a 4xx naming what is wrong."""
    from sim.recording import Recording, RecordingError

    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype == "multipart/form-data":
        try:
            form = await request.form(max_files=1, max_fields=10)
        except MultiPartException as exc:
            raise invalid(("body",), f"malformed multipart body: {exc.message}") from exc
        upload = form.get("file")
        if not isinstance(upload, UploadFile):
            raise invalid(
                ("body", "file"), "a CSV file is required in the multipart field 'file'", "missing"
            )
        try:
            text = (await upload.read()).decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise invalid(
                ("body", "file"), f"the file is not UTF-8 text: {exc.reason} at byte {exc.start}"
            ) from exc
        # A form's blank field (an HTML date input left empty posts "date=") means "not given":
        # the default applies, as when the field is left out.
        meta_in = {
            k: v
            for k, v in form.items()
            if k in ("date", "club", "label") and isinstance(v, str) and v.strip()
        }
        unknown = sorted(set(form.keys()) - {"file", "date", "club", "label"})
        if unknown:
            raise invalid(
                ("body", unknown[0]), "unknown form field; expected file, date, club, label"
            )
        try:
            meta = SwingMeta.model_validate(meta_in)
        except ValidationError as exc:
            raise from_pydantic(exc) from exc
        parse, source, loc = (lambda: Recording.from_csv(text)), "csv", ("body", "file")
    elif ctype == "application/json":
        try:
            body = json.loads(await request.body())
        except (ValueError, UnicodeDecodeError) as exc:
            raise invalid(("body",), f"the body is not valid JSON: {exc}", "json_invalid") from exc
        try:
            upload_json = SwingJSON.model_validate(body)
        except ValidationError as exc:
            raise from_pydantic(exc) from exc
        meta = SwingMeta.model_validate(upload_json.model_dump(exclude={"recording"}))
        parse, source, loc = (
            (lambda: Recording.from_json(upload_json.recording)),
            "json",
            ("body", "recording"),
        )
    else:
        raise HTTPException(
            status.HTTP_415_UNSUPPORTED_MEDIA_TYPE,
            "send multipart/form-data with a CSV in field 'file', or application/json",
        )
    try:
        recording = parse()
    except RecordingError as exc:
        where = loc + tuple(x for x in (exc.row, exc.field) if x is not None)
        raise invalid(where, str(exc), "recording", row=exc.row, field=exc.field) from exc
    except (ValueError, TypeError, KeyError, IndexError) as exc:
        # A shape sim did not foresee: still the upload's fault, and still a 4xx.
        raise invalid(
            loc, f"not a valid recording: {exc}", "recording", row=None, field=None
        ) from exc
    return recording, meta, source


@router.post(
    "/golfers/{golfer_id}/swings",
    status_code=status.HTTP_201_CREATED,
    response_model=SwingPublic,
    openapi_extra=_UPLOAD_DOC,
    summary="Upload a recording (CSV file or JSON body) with date, club and label",
)
async def upload(golfer_id: Id, request: Request, coach: CoachDep, session: SessionDep) -> Swing:
    # Read and validate the body before touching the database, and do the database work off
    # the event loop: a transaction must never stay open across an await.
    recording, meta, source = await _parse_upload(request)
    return await run_in_threadpool(_store_swing, session, coach, golfer_id, recording, meta, source)


def _store_swing(
    session: Session, coach: Coach, golfer_id: int, recording: Any, meta: SwingMeta, source: str
) -> Swing:
    golfer = owned(session, Golfer, golfer_id, coach)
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
        source=source,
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


@router.get("/golfers/{golfer_id}/swings", response_model=list[SwingPublic])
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


@router.get("/swings/{swing_id}", response_model=SwingDetail, summary="A swing with its samples")
def read(swing_id: Id, coach: CoachDep, session: SessionDep) -> SwingDetail:
    return swing_detail(owned(session, Swing, swing_id, coach))


@router.delete("/swings/{swing_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete(swing_id: Id, coach: CoachDep, session: SessionDep) -> None:
    session.delete(owned(session, Swing, swing_id, coach))  # cascades to its jobs and results
    session.commit()


@router.get(
    "/swings/{swing_id}/results",
    response_model=list[ResultPublic],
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
    status_code=status.HTTP_202_ACCEPTED,
    response_model=JobPublic,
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


@router.get("/swings/{swing_id}/jobs", response_model=list[JobPublic])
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
            raise invalid(
                ("body", "fit_job_id"),
                f"job {fit_job_id} is not a succeeded fit of swing {swing.id}",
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
