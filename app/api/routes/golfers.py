"""Golfers of the current coach: CRUD, his results, and his history across sessions."""

from __future__ import annotations

from fastapi import APIRouter, Query, Response, status
from sqlmodel import select

from app.api.deps import CoachDep, Id, Limit, Offset, SessionDep
from app.api.errors import answers, owned
from app.api.present import results_where
from app.api.routing import StrictRoute
from app.models import Golfer, Job, JobStatus, Result, Swing, utcnow
from app.schemas import (
    GolferCreate,
    GolferHistory,
    GolferPublic,
    GolferUpdate,
    ResultPublic,
    SessionPoint,
)

router = APIRouter(prefix="/golfers", tags=["golfers"], route_class=StrictRoute)

STRENGTHS = ("tau_smx", "tau_amx", "tau_wmx")


def body_parameters(height_m: float, mass_kg: float) -> dict[str, float]:
    """The paper's standard man (90 kg, 1.83 m) scaled to the golfer, as it scaled Bernard Hunt."""
    from sim.presets import standard_man

    return {k: float(v) for k, v in standard_man(height_m, mass_kg).items()}


@router.post(
    "",
    operation_id="create_golfer",
    status_code=status.HTTP_201_CREATED,
    response_model=GolferPublic,
    responses=answers(401, 413, 415, 422, 503),
    summary="Add a golfer; his body starts from the standard man scaled to him",
)
def create(body: GolferCreate, coach: CoachDep, session: SessionDep) -> Golfer:
    golfer = Golfer(
        coach_id=coach.id,
        parameters=body_parameters(body.height_m, body.mass_kg),
        **body.model_dump(),
    )
    session.add(golfer)
    session.commit()
    session.refresh(golfer)
    return golfer


@router.get(
    "",
    operation_id="list_golfers",
    response_model=list[GolferPublic],
    responses=answers(401, 422, 503),
    summary="The coach's golfers",
)
def list_(
    coach: CoachDep, session: SessionDep, offset: Offset = 0, limit: Limit = 100
) -> list[Golfer]:
    q = (
        select(Golfer)
        .where(Golfer.coach_id == coach.id)
        .order_by(Golfer.id)
        .offset(offset)
        .limit(limit)
    )
    return list(session.exec(q).all())


@router.get(
    "/{golfer_id}",
    operation_id="read_golfer",
    response_model=GolferPublic,
    responses=answers(401, 404, 422, 503),
    summary="A golfer",
)
def read(golfer_id: Id, coach: CoachDep, session: SessionDep) -> Golfer:
    return owned(session, Golfer, golfer_id, coach)


@router.patch(
    "/{golfer_id}",
    operation_id="update_golfer",
    response_model=GolferPublic,
    responses=answers(401, 404, 413, 415, 422, 503),
    summary="Update; a new height or mass rescales his body parameters",
)
def update(golfer_id: Id, body: GolferUpdate, coach: CoachDep, session: SessionDep) -> Golfer:
    golfer = owned(session, Golfer, golfer_id, coach)
    changes = body.model_dump(exclude_unset=True, exclude_none=True)
    for key, value in changes.items():
        setattr(golfer, key, value)
    if "height_m" in changes or "mass_kg" in changes:
        golfer.parameters = body_parameters(golfer.height_m, golfer.mass_kg)
    golfer.updated_at = utcnow()
    session.add(golfer)
    session.commit()
    session.refresh(golfer)
    return golfer


@router.delete(
    "/{golfer_id}",
    operation_id="delete_golfer",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=answers(401, 404, 422, 503),
    summary="Delete him with his swings, jobs and results",
)
def delete(golfer_id: Id, coach: CoachDep, session: SessionDep) -> Response:
    golfer = owned(session, Golfer, golfer_id, coach)
    session.delete(golfer)  # the foreign keys cascade to swings, jobs and results
    session.commit()
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.get(
    "/{golfer_id}/results",
    operation_id="list_golfer_results",
    response_model=list[ResultPublic],
    responses=answers(401, 404, 422, 503),
    summary="All results of his swings, newest first",
)
def results(
    golfer_id: Id,
    coach: CoachDep,
    session: SessionDep,
    kind: str | None = Query(None, pattern="^(fit|optimize|study)$"),
    include_arrays: bool = Query(False, description="include histories and residuals"),
) -> list[ResultPublic]:
    owned(session, Golfer, golfer_id, coach)
    return results_where(session, Result.golfer_id == golfer_id, kind, include_arrays)


@router.get(
    "/{golfer_id}/history",
    operation_id="read_golfer_history",
    response_model=GolferHistory,
    responses=answers(401, 404, 422, 503),
    summary="How his fitted strengths and speed change across sessions",
)
def history(golfer_id: Id, coach: CoachDep, session: SessionDep) -> GolferHistory:
    owned(session, Golfer, golfer_id, coach)
    rows = session.exec(
        select(Result, Swing)
        .join(Swing, Swing.id == Result.swing_id)
        .join(Job, Job.id == Result.job_id)
        .where(Result.golfer_id == golfer_id, Job.status == JobStatus.succeeded)
        .order_by(Swing.recorded_on, Swing.id, Result.id)
    ).all()
    latest_fit: dict[int, tuple[Result, Swing]] = {}
    latest_opt: dict[int, Result] = {}
    for result, swing in rows:  # ascending ids: the last one seen per swing is the latest
        if result.kind == "fit":
            latest_fit[swing.id] = (result, swing)
        elif result.kind == "optimize":
            latest_opt[swing.id] = result
    sessions = []
    for result, swing in latest_fit.values():
        s = result.summary
        params = s.get("parameters", {})
        opt = latest_opt.get(swing.id)
        sessions.append(
            SessionPoint(
                swing_id=swing.id,
                date=swing.recorded_on,
                club=swing.club,
                label=swing.label,
                fit_job_id=result.job_id,
                model=s.get("model", ""),
                impact_speed=result.impact_speed,
                rms_residual_mm=s.get("rms_residual_mm"),
                strengths={k: params.get(k) for k in STRENGTHS if k in params},
                parameters=params,
                uncertainties=s.get("uncertainties", {}),
                optimized_speed=opt.impact_speed if opt else None,
                gain_percent=opt.summary.get("gain_percent") if opt else None,
            )
        )
    return GolferHistory(golfer_id=golfer_id, sessions=sessions)
